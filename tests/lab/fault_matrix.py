#!/usr/bin/env python3
"""The fault matrix's figures (tests/lab/fault_matrix.sh; docs/reliability.md, "Fault matrix").

Per cell (one fault in one guided Task 1 trial), from the session database, the logs and
the times the harness recorded:
  ticks to SAFE    robot-driver's missed ticks up to and including the one that entered SAFE
                   (RobotState k carries tick k-1's mode and missed bits), against
                   missed_ticks_to_safe
  |f| at release   |applied f_ve| release_time_s after the SAFE entry (the driver's ramp ends)
  to RUNNING       from the kill (or the SIGCONT) to vfctl status seeing the process RUNNING;
                   for a kill also to its "ready:" log line
  step at re-engagement
                   the commanded |f_ve| of the first engaged FixtureCommand after an outage of
                   the fixture (controller restarted, or disengaged) against D*|v| (the
                   fixture starts with no elastic force, so only its damping acts: D =
                   max(d_n, d_b), v the tool tip's velocity of that tick), and the largest
                   per-tick step of the applied force after the fault against the driver's
                   rate limit * period
  samples lost     per stream with seq (topic x writer): the samples the seq numbers say were
                   published in the trial and are not in the database, against the logger's
                   gap rows of the trial; for a drop, the samples robot-driver discarded
                   (its reply) against the ticks that missed that input
  trial outcome    the trials row, who stopped it, its FAULT ticks
Python standard library only.
"""
import argparse
import datetime
import json
import math
import os
import re
import sqlite3
import sys

SEQ_TABLES = ["robot_state", "fixture_command", "fixture_state", "hand_wrench", "pedal", "activation",
              "emg_frame", "muscle_drive"]
MISSED_COMMAND, MISSED_WRENCH = 1, 2
IDLE, ACTIVE, SAFE, FAULT = 0, 1, 2, 3
MODE = {IDLE: "IDLE", ACTIVE: "ACTIVE", SAFE: "SAFE", FAULT: "FAULT"}


def norm(a, b, c):
    return math.sqrt((a or 0.0) ** 2 + (b or 0.0) ** 2 + (c or 0.0) ** 2)


def driver_config(path):
    c = json.load(open(path))["robot_driver"]
    safety = c.get("safety", {})
    return {"missed_ticks_to_safe": int(c.get("missed_ticks_to_safe", 20)),
            "release_time_s": float(safety.get("release_time_s", 0.05)),
            "period_s": float(c.get("period_s", 0.001)),
            "f_ve_rate_limit": float(safety.get("f_ve_rate_limit", 500.0))}


def log_ready_after(log_path, t_ns):
    """Wall time [ns] of the first "ready:" line after the supervisor's restart marker
    that follows t_ns, or None."""
    if not os.path.exists(log_path):
        return None
    day = datetime.datetime.fromtimestamp(t_ns / 1e9).date()
    after_restart = False
    marker = re.compile(r"^---- avf-supervisor: (\d{4}-\d\d-\d\d \d\d:\d\d:\d\d) restart")
    line_time = re.compile(r"^\[(\d\d):(\d\d):(\d\d)\.(\d{3})\] \[[^]]+\] \[info\] ready:")
    for line in open(log_path, errors="replace"):
        m = marker.match(line)
        if m:
            t = datetime.datetime.strptime(m.group(1), "%Y-%m-%d %H:%M:%S").timestamp()
            after_restart = t + 1 >= t_ns / 1e9
            continue
        m = line_time.match(line)
        if after_restart and m:
            h, mi, s, ms = (int(g) for g in m.groups())
            t = datetime.datetime.combine(day, datetime.time(h, mi, s, ms * 1000)).timestamp()
            if t * 1e9 >= t_ns:
                return int(t * 1e9)
    return None


class Trial:
    def __init__(self, con, trial):
        self.con, self.trial = con, trial
        self.rs = con.execute(
            "SELECT id, recv_ns, writer, seq, mode, missed_inputs, applied_f_ve_0, applied_f_ve_1, applied_f_ve_2, "
            "tip_velocity_0, tip_velocity_1, tip_velocity_2 FROM robot_state WHERE trial = ? ORDER BY id",
            (trial,)).fetchall()
        self.fc = con.execute("SELECT id, recv_ns, writer, seq, f_ve_0, f_ve_1, f_ve_2, engaged FROM fixture_command "
                              "WHERE trial = ? ORDER BY id", (trial,)).fetchall()

    def streams(self, table):
        """{writer: [(seq, recv_ns)] sorted by seq}, writers in the order first heard."""
        try:
            rows = self.con.execute("SELECT writer, seq, recv_ns FROM %s WHERE trial = ? ORDER BY id" % table,
                                    (self.trial,)).fetchall()
        except sqlite3.Error:
            return {}
        # A writer whose seq starts again (the driver's tick after robot-driver's restart)
        # is a new stream from there on.
        out, last, part = {}, {}, {}
        for w, s, r in rows:
            if w in last and s < last[w] - 1000:
                part[w] = part.get(w, 0) + 1
            last[w] = s
            out.setdefault((w, part.get(w, 0)), []).append((s, r))
        for w in out:
            out[w].sort()
        return out


def samples_lost(con, tr):
    """Per table with seq: (missing by seq, gap rows' count, any estimated gap)."""
    res = {}
    for table in SEQ_TABLES:
        streams = tr.streams(table)
        if not streams:
            continue
        missing = 0
        for rows in streams.values():
            seqs = sorted(set(s for s, _ in rows))
            missing += (seqs[-1] - seqs[0] + 1) - len(seqs)
        # A publisher restarted within the trial: its successor continues the numbering
        # (the driver's tick) or starts again (estimated by the logger).
        order = sorted(streams, key=lambda w: min(r for _, r in streams[w]))
        for a, b in zip(order, order[1:]):
            last, first = max(s for s, _ in streams[a]), min(s for s, _ in streams[b])
            if first > last + 1:
                missing += first - last - 1
        g = con.execute("SELECT COALESCE(SUM(count), 0), COALESCE(MAX(estimated), 0), COUNT(*) FROM gaps "
                        "WHERE trial = ? AND table_name = ?", (tr.trial, table)).fetchone()
        res[table] = (missing, int(g[0]), bool(g[1]), int(g[2]))
    return res


def analyse(cell, con, cfg, logs):
    tr = Trial(con, cell["trial"])
    t_fault = cell["t_fault_ns"]
    r = {"cell": cell["cell"], "fault": cell["fault"], "target": cell["target"]}
    if not tr.rs:
        r["error"] = "no robot_state rows in trial %d" % cell["trial"]
        return r
    # The fault's tick: for a drop, the first tick robot-driver discarded (its reply);
    # else the driver's first state the logger received after the fault.
    m = re.search(r"discarded (\d+) (\w+) samples of ticks (\d+)\.\.(\d+)", cell.get("reply") or "")
    drv = tr.rs[0][2]
    if m:
        r["discarded"], k_f, k_last = int(m.group(1)), int(m.group(3)), int(m.group(4))
    else:
        after = [row for row in tr.rs if row[1] >= t_fault]
        if not after:
            after = tr.rs[-1:]
        k_f, drv = after[0][3], after[0][2]
        k_last = None
    # The driver stream in use at the fault, by seq.
    rows = sorted((row for row in tr.rs if row[2] == drv), key=lambda x: x[3])
    by_seq = {row[3]: row for row in rows}
    later = [row for row in rows if row[3] >= k_f]
    r["fault_tick"] = k_f
    # Ticks to SAFE.
    first_missed = next((row for row in later if row[5] & MISSED_COMMAND), None)
    first_safe = next((row for row in later if row[4] == SAFE), None)
    r["safe"] = first_safe is not None
    if first_safe is not None and first_missed is not None and first_missed[3] <= first_safe[3]:
        # The ticks in a row without their command that ended in SAFE.
        k = first_safe[3]
        while k in by_seq and by_seq[k][5] & MISSED_COMMAND:
            k -= 1
        r["ticks_to_safe"] = first_safe[3] - k
        rel = int(round(cfg["release_time_s"] / cfg["period_s"]))
        r["release_ticks"] = rel
        at = by_seq.get(first_safe[3] + rel)
        r["f_at_release"] = norm(*at[6:9]) if at else None
        r["f_at_safe"] = norm(*by_seq[first_safe[3] - 1][6:9]) if first_safe[3] - 1 in by_seq else None
        exit_row = next((row for row in later if row[3] > first_safe[3] and row[4] != SAFE), None)
        r["safe_ticks"] = (exit_row[3] - first_safe[3]) if exit_row else None
        r["safe_exit_mode"] = MODE.get(exit_row[4]) if exit_row else "still SAFE"
    r["missed_command_ticks"] = sum(1 for row in later[:5000] if row[5] & MISSED_COMMAND)
    run = longest = 0  # the longest run of consecutive ticks without their command
    for row in later:
        run = run + 1 if row[5] & MISSED_COMMAND else 0
        longest = max(longest, run)
    r["missed_command_run"] = longest
    r["missed_wrench_ticks"] = sum(1 for row in later[:5000] if row[5] & MISSED_WRENCH)
    modes = [row[4] for row in tr.rs]
    r["fault_ticks"] = sum(1 for x in modes if x == FAULT)
    r["safe_entries"] = sum(1 for a, b in zip(modes, modes[1:]) if b == SAFE and a != SAFE)
    r["modes_after"] = sorted(set(MODE.get(row[4], "?") for row in later[:5000]))
    # Largest per-tick step of the applied force from the fault on (consecutive ticks).
    step, prev = 0.0, None
    for row in later:
        f = (row[6] or 0.0, row[7] or 0.0, row[8] or 0.0)
        if prev is not None and row[3] == prev[0] + 1:
            step = max(step, norm(f[0] - prev[1][0], f[1] - prev[1][1], f[2] - prev[1][2]))
        prev = (row[3], f)
    r["applied_step_max"] = step
    r["applied_step_bound"] = cfg["f_ve_rate_limit"] * cfg["period_s"]
    # Re-engagement of the fixture after the fault: the first engaged command whose
    # predecessor (by seq) was disengaged, from another writer, or missing.
    params = con.execute("SELECT d_n, d_b FROM fixture_parameters WHERE request_id = 0 ORDER BY id DESC LIMIT 1"
                         ).fetchone()
    d = max(params) if params else None
    fc = {}
    for row in tr.fc:
        fc.setdefault(row[3], row)  # first received per seq
    # The predecessor is the nearest earlier command recorded: a hole in the record (the
    # logger's outage) is not a re-engagement, a disengaged one or another writer's is.
    seqs = sorted(fc)
    prev = None
    for s in seqs:
        row = fc[s]
        p, prev = prev, row
        if s < k_f or p is None:
            continue
        if row[7] == 1 and (p[7] == 0 or p[2] != row[2]):
            # The tick's velocity (or the nearest recorded tick's, within 5 ticks).
            v = next((by_seq[x] for x in (s, s - 1, s + 1, s - 2, s + 2, s - 3, s + 3, s - 4, s + 4, s - 5, s + 5)
                      if x in by_seq), None)
            vel = norm(*v[9:12]) if v else None
            r["reengage_tick"] = s
            # Its force against D*v, and the step the driver sees from the command before
            # (a disengaging fixture ramps down, a restarted one starts anew).
            r["reengage_step"] = norm(row[4] - p[4], row[5] - p[5], row[6] - p[6])
            r["reengage_f"] = norm(*row[4:7])
            r["reengage_bound"] = d * vel if (d is not None and vel is not None) else None
            break
    # Samples lost, and what the logger's gap rows say.
    r["samples"] = samples_lost(con, tr)
    if m:
        bit = MISSED_COMMAND if m.group(2) == "fixture_command" else MISSED_WRENCH if m.group(2) == "hand_wrench" else 0
        window = [row for row in rows if k_f + 1 <= row[3] <= k_last + 1]  # state k+1 carries tick k
        r["window_missed"] = sum(1 for row in window if bit and row[5] & bit) if bit else None
    # Time to RUNNING.
    t0 = cell.get("t_cont_ns") or t_fault
    if cell.get("t_running_ns"):
        r["to_running_s"] = (cell["t_running_ns"] - t0) / 1e9
    r["running_state"] = cell.get("running_state")
    if cell["fault"] == "kill":
        ready = log_ready_after(os.path.join(logs, cell["target"] + ".log"), t_fault)
        r["to_ready_log_s"] = (ready - t_fault) / 1e9 if ready else None
    t = con.execute("SELECT outcome, start_ns, end_ns FROM trials WHERE id = ?", (cell["trial"],)).fetchone()
    r["outcome"] = t[0] if t else None
    r["outcome_by"] = cell.get("outcome_by")
    r["trial_s"] = (t[2] - t[1]) / 1e9 if t and t[2] else None
    return r


def fmt(x, spec="%.2f", none="—"):
    return none if x is None else spec % x


def row_md(r):
    if "error" in r:
        return "| %s | %s |" % (r["cell"], r["error"]) + " |" * 7
    fault = {"kill": "SIGKILL", "stop": "SIGSTOP 2 s", "drop": "200 ms lost"}[r["fault"]]
    safe = "%d" % r["ticks_to_safe"] if "ticks_to_safe" in r else "no SAFE"
    if "ticks_to_safe" in r and r.get("safe_ticks") is not None:
        safe += " (%d ticks SAFE, then %s)" % (r["safe_ticks"], r["safe_exit_mode"])
    if "ticks_to_safe" not in r:
        safe += " (%s; %d ticks missed the command, at most %d in a row)" % (
            "/".join(r["modes_after"]), r["missed_command_ticks"], r["missed_command_run"])
    frel = fmt(r.get("f_at_release"), "%.3f N") if "ticks_to_safe" in r else "—"
    if "ticks_to_safe" in r and r.get("safe_ticks") is not None and r["safe_ticks"] <= r["release_ticks"]:
        frel += " (SAFE left before)"
    if r["fault"] == "drop":
        run = "— (not stopped)"
    else:
        run = fmt(r.get("to_running_s"), "%.1f s") + ("" if r.get("running_state") == "RUNNING" else " " + str(r.get("running_state")))
        if r.get("to_ready_log_s") is not None:
            run += " (ready %.2f s)" % r["to_ready_log_s"]
    if "reengage_f" in r:
        ok = r["reengage_bound"] is not None and r["reengage_f"] <= r["reengage_bound"] * 1.05 + 0.01
        step = "\\|f\\| %.3f N vs D·v %s%s, step %.3f N" % (r["reengage_f"], fmt(r["reengage_bound"], "%.3f N"),
                                                         "" if ok else " **over**", r["reengage_step"])
    else:
        step = "stayed engaged"
    step += "; applied ≤ %.3f N/tick" % r["applied_step_max"]
    lost = []
    for t, (miss, g, est, ng) in r["samples"].items():
        if miss or g:
            mark = "~" if est else ""
            lost.append("%s %d (gaps %s%d%s)" % (t, miss, mark, g, "" if est or miss == g else " **≠**"))
    if r["fault"] == "drop":
        lost.insert(0, "driver discarded %s, ticks missing it %s" % (r.get("discarded"), fmt(r.get("window_missed"), "%d")))
    outcome = "%s (%s)" % (r["outcome"], "by the operator" if r["outcome_by"] == "operator" else "aborted by the harness")
    if r["fault_ticks"]:
        outcome += ", **FAULT %d ticks**" % r["fault_ticks"]
    return "| %s %s | %s | %s | %s | %s | %s | %s |" % (
        fault, r["target"], safe, frel, run, step, "; ".join(lost) or "none", outcome)


HEADER = ("| fault | ticks to SAFE | \\|f\\| at SAFE + release | to RUNNING | force step at re-engagement | "
          "samples lost (gap rows) | trial |\n|---|---|---|---|---|---|---|")


def check(r, cfg):
    """The bounds every cell must meet; a list of failures."""
    bad = []
    if "error" in r:
        return [r["error"]]
    if r["fault_ticks"]:
        bad.append("FAULT on %d ticks" % r["fault_ticks"])
    if "ticks_to_safe" in r:
        if r["ticks_to_safe"] != cfg["missed_ticks_to_safe"]:
            bad.append("SAFE after %d missed ticks, not %d" % (r["ticks_to_safe"], cfg["missed_ticks_to_safe"]))
        lasted = r.get("safe_ticks") is None or r["safe_ticks"] > r["release_ticks"]
        if lasted and (r.get("f_at_release") is None or r["f_at_release"] > 1e-9):
            bad.append("|f| %s N at SAFE + release time, not 0" % r.get("f_at_release"))
    # The watchdog: SAFE exactly when missed_ticks_to_safe ticks in a row lacked their command.
    if r["missed_command_run"] >= cfg["missed_ticks_to_safe"] and "ticks_to_safe" not in r:
        bad.append("no SAFE after %d ticks in a row without a command" % r["missed_command_run"])
    if r["missed_command_run"] < cfg["missed_ticks_to_safe"] and r["safe"]:
        bad.append("SAFE with at most %d ticks in a row without a command" % r["missed_command_run"])
    if r["fault"] != "drop":
        lim = 10.0
        if r.get("to_running_s") is None or r["to_running_s"] > lim or r.get("running_state") != "RUNNING":
            bad.append("%s not RUNNING within %.0f s (%s, %s)" % (r["target"], lim, r.get("to_running_s"),
                                                                  r.get("running_state")))
    if r["applied_step_max"] > r["applied_step_bound"] + 1e-9:
        bad.append("applied force step %.4f N > %.4f N" % (r["applied_step_max"], r["applied_step_bound"]))
    for t, (miss, g, est, _) in r["samples"].items():
        if not est and miss != g:
            bad.append("%s: %d samples missing by seq, gap rows %d" % (t, miss, g))
    if r["fault"] == "drop" and r["target"] != "pedal":
        if r.get("discarded") != r.get("window_missed"):
            bad.append("discarded %s but %s ticks missed it" % (r.get("discarded"), r.get("window_missed")))
    if r["outcome"] != "completed" or r["outcome_by"] != "operator":
        bad.append("trial %s (%s)" % (r["outcome"], r["outcome_by"]))
    return bad


def write_doc(path, clock, table):
    """Replaces only this clock's block of the "## Fault matrix" section (between its markers)."""
    begin, end = "<!-- fault-matrix:%s begin -->" % clock, "<!-- fault-matrix:%s end -->" % clock
    text = open(path).read()
    block = begin + "\n" + table + "\n" + end
    if begin in text and end in text:
        a, b = text.index(begin), text.index(end) + len(end)
        text = text[:a] + block + text[b:]
    else:
        if "## Fault matrix" not in text:
            text = text.rstrip("\n") + "\n\n## Fault matrix\n"
        # At the end of the section (before the next "## " heading, or at the end of the file).
        a = text.index("## Fault matrix")
        nxt = text.find("\n## ", a + 3)
        insert = len(text) if nxt < 0 else nxt + 1
        text = text[:insert].rstrip("\n") + "\n\n" + block + "\n" + ("\n" + text[insert:] if nxt >= 0 else "")
    tmp = path + ".fault_matrix.tmp"
    open(tmp, "w").write(text)
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cells", nargs="+", help="cells.jsonl of one or more runs of the same clock")
    ap.add_argument("--db-dir", default=".")
    ap.add_argument("--logs", default=".")
    ap.add_argument("--config", required=True, help="robot-driver's configuration of the run")
    ap.add_argument("--clock", default="lockstep")
    ap.add_argument("--wall-seconds", type=int, default=0)
    ap.add_argument("--scheduling", default="normal scheduling, as configs/ ship",
                    help="how the control threads ran, for the title")
    ap.add_argument("--markdown")
    ap.add_argument("--json")
    ap.add_argument("--write-doc")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    cfg = driver_config(a.config)
    cells = [json.loads(line) for f in a.cells for line in open(f) if line.strip()]
    results, failures, failed_cells = [], [], set()
    for c in cells:
        db = c.get("db") or os.path.join(a.db_dir, c["session"] + ".sqlite")
        con = sqlite3.connect("file:%s?mode=ro" % db, uri=True)
        r = analyse(c, con, cfg, c.get("logs") or a.logs)
        r["wall_s"] = c.get("wall_s")
        results.append(r)
        for b in check(r, cfg):
            failures.append("%s: %s" % (c["cell"], b))
            failed_cells.add(c["cell"])
    stamp = datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
    title = ("**%s clock** (%s; %s; %d cells, %d s of wall clock for the run; missed_ticks_to_safe %d, "
             "release %.0f ms, rate limit %.3f N/tick)" % (
                 "Lockstep" if a.clock == "lockstep" else "Real time", stamp, a.scheduling, len(results),
                 a.wall_seconds,
                 cfg["missed_ticks_to_safe"], 1e3 * cfg["release_time_s"], cfg["f_ve_rate_limit"] * cfg["period_s"]))
    table = title + "\n\n" + HEADER + "\n" + "\n".join(row_md(r) for r in results)
    if failures:
        table += "\n\nOutside the bounds (`fault_matrix.py --check`):\n" + "\n".join("- " + f for f in failures)
    print(table)
    if a.markdown:
        open(a.markdown, "w").write(table + "\n")
    if a.json:
        json.dump(results, open(a.json, "w"), indent=1, default=str)
    if a.write_doc:
        write_doc(a.write_doc, a.clock, table)
        print("fault_matrix: table written into %s (%s block)" % (a.write_doc, a.clock))
    if a.check:
        failed = len(failed_cells)
        if failed:
            print("%d passed, %d failed" % (len(results) - failed, failed))
            return 1
        print("%d passed, 0 failed" % len(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
