#!/usr/bin/env python3
"""The simulated lab's report: the paper's objective metrics, free motion against the
virtual fixture, from a session database of experiment-logger (docs/logger.md).

usage: sim_lab_report.py SESSION.sqlite REPORT.md [--clock C] [--wall-seconds S]
Prints the table and writes it, with the per-topic sample counts, as markdown.
Exit 1 if the database has no completed trial or a metric is not finite."""
import argparse
import json
import math
import sqlite3
import sys

# (task, metric, label, scale, unit); the errors in mm as in the paper.
ROWS = [
    (1, "tracking_error_mean", "tracking error, mean", 1e3, "mm"),
    (1, "tracking_error_median", "tracking error, median", 1e3, "mm"),
    (1, "tracking_error_iqr", "tracking error, IQR", 1e3, "mm"),
    (1, "tracking_error_max", "tracking error, max", 1e3, "mm"),
    (1, "force_n_mean_abs", "mean abs(f_n), normal", 1.0, "N"),
    (1, "force_b_mean_abs", "mean abs(f_b), binormal", 1.0, "N"),
    (2, "target_error_b_mean_abs", "target error abs(x_b), mean", 1e3, "mm"),
    (2, "target_error_b_median_abs", "target error abs(x_b), median", 1e3, "mm"),
    (2, "target_error_b_iqr", "target error x_b, IQR", 1e3, "mm"),
    (2, "targets_marked", "targets marked", 1.0, ""),
    (2, "force_n_mean_abs", "mean abs(f_n), normal", 1.0, "N"),
    (2, "force_b_mean_abs", "mean abs(f_b), binormal", 1.0, "N"),
    (3, "tracking_error_mean", "tracking error, mean", 1e3, "mm"),
    (3, "tracking_error_median", "tracking error, median", 1e3, "mm"),
    (3, "tracking_error_max", "tracking error, max", 1e3, "mm"),
    (3, "target_error_b_mean_abs", "target error abs(x_b), mean", 1e3, "mm"),
    (3, "targets_marked", "targets marked", 1.0, ""),
    (3, "force_n_mean_abs", "mean abs(f_n), normal", 1.0, "N"),
    (3, "force_b_mean_abs", "mean abs(f_b), binormal", 1.0, "N"),
]
# Metrics where smaller is better (the improvement is (free - vf) / free).
LOWER_IS_BETTER = lambda name: name.startswith(("tracking_error", "target_error"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("db")
    ap.add_argument("report")
    ap.add_argument("--clock", default="?")
    ap.add_argument("--wall-seconds", type=float, default=float("nan"))
    a = ap.parse_args()
    try:
        con = sqlite3.connect(f"file:{a.db}?mode=ro", uri=True)
        trials = con.execute(
            "SELECT id, subject, task, condition, outcome, start_ns, end_ns, summary FROM trials ORDER BY id").fetchall()
        metrics = {}
        for trial, name, value in con.execute("SELECT trial, name, value FROM metrics"):
            metrics[(trial, name)] = value
        gaps = con.execute("SELECT table_name, reason, SUM(count) FROM gaps GROUP BY table_name, reason").fetchall()
    except sqlite3.Error as e:
        print(f"sim_lab_report: {a.db}: {e}", file=sys.stderr)
        return 1
    done = [t for t in trials if t[4] == "completed"]
    if not done:
        print(f"sim_lab_report: {a.db}: no completed trial", file=sys.stderr)
        return 1

    # Mean over subjects of each (task, condition, metric).
    def value(task, cond, name):
        vs = [metrics.get((t[0], name)) for t in done if t[2] == task and t[3] == cond]
        vs = [v for v in vs if v is not None]
        return sum(vs) / len(vs) if vs else None

    bad = []
    lines = []
    subjects = sorted({t[1] for t in done})
    lines.append(f"# Simulated lab: free motion vs the adaptive virtual fixture\n")
    lines.append(f"Session database `{a.db}`; subjects {', '.join(subjects)}; clock {a.clock}; "
                 f"wall time of the whole run {a.wall_seconds:.0f} s.\n")
    lines.append("| task | metric | free | VF | change |")
    lines.append("|---|---|---|---|---|")
    for task, name, label, scale, unit in ROWS:
        f, v = value(task, "free", name), value(task, "vf", name)
        if f is None and v is None:
            continue
        for x in (f, v):
            if x is not None and not math.isfinite(x):
                bad.append(f"task {task} {name}")
        fmt = (lambda x: "—" if x is None else f"{x * scale:.2f} {unit}".strip())
        change = ""
        if f is not None and v is not None and f != 0 and unit:
            if LOWER_IS_BETTER(name):  # the relative improvement, as the paper reports it
                r = (f - v) / abs(f) * 100.0
                change = f"{r:.0f} % lower" if r >= 0 else f"{-r:.0f} % higher"
            else:
                change = f"{(v - f) / abs(f) * 100.0:+.0f} %"
        lines.append(f"| {task} | {label} | {fmt(f)} | {fmt(v)} | {change} |")
    lines.append("")
    lines.append("## Trials\n")
    lines.append("| trial | subject | task | condition | outcome | simulated s | wall s | RobotState rows | in contact |")
    lines.append("|---|---|---|---|---|---|---|---|---|")
    for t in trials:
        n = metrics.get((t[0], "samples"))
        c = metrics.get((t[0], "contact_samples"))
        wall = (t[6] - t[5]) / 1e9 if t[6] else float("nan")
        sim = n / 1000.0 if n else float("nan")
        lines.append(f"| {t[0]} | {t[1]} | {t[2]} | {t[3]} | {t[4] or 'running'} | {sim:.1f} | {wall:.1f} | "
                     f"{int(n) if n else 0} | {100.0 * c / n if n and c is not None else 0:.0f} % |")
    lines.append("")
    lines.append("## Samples received vs expected, per topic (all trials)\n")
    totals = {}
    for t in trials:
        try:
            topics = json.loads(t[7] or "{}").get("topics", {})
        except json.JSONDecodeError:
            topics = {}
        for table, s in topics.items():
            r = totals.setdefault(table, [0, 0, 0])
            r[0] += int(s.get("rows", 0))
            r[1] += int(s.get("missing", 0))
            r[2] += int(s.get("gaps", 0))
    lines.append("| topic table | received | expected | missing | gaps |")
    lines.append("|---|---|---|---|---|")
    for table in sorted(totals):
        rows, missing, ngaps = totals[table]
        lines.append(f"| {table} | {rows} | {rows + missing} | {missing} | {ngaps} |")
    if gaps:
        lines.append("")
        lines.append("Gaps by reason: " + ", ".join(f"{g[0]} {g[1]} {g[2]}" for g in gaps))
    text = "\n".join(lines) + "\n"
    with open(a.report, "w") as f:
        f.write(text)
    print(text)
    if bad:
        print("sim_lab_report: not finite: " + ", ".join(bad), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
