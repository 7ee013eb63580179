#!/usr/bin/env python3
"""The figures of a soak run (tests/lab/soak.sh): loop timing per process from the
heartbeats experiment-logger recorded, RSS / file descriptors / threads per process from
the /proc samples, the session database's size, lost samples (gaps table, trial
summaries, overflow events), SAFE/FAULT ticks and diagnostics. Prints a markdown table;
--check asserts the bounds below (exit 1 naming each one broken); --write-doc replaces
the "### Last run" part of docs/reliability.md's "## Soak" section with the table.

Standard library only.
"""
import argparse
import csv
import datetime
import json
import math
import os
import sqlite3
import sys

# ---- The bounds (--check). Each comes from what the design promises, not from a run:
#      see docs/reliability.md "## Soak" for the reasoning.
PERIOD_US = 1000.0            # robot-driver's period_s (configs/robot-driver.json)
MISSED_TICKS_TO_SAFE = 20     # robot-driver's missed_ticks_to_safe
# A wake-up later than the watchdog's horizon (20 periods) is a stall of the kind the
# watchdog exists for: in a normal run 99 % of the seconds must stay below it.
LATE_MAX_P99_US = MISSED_TICKS_TO_SAFE * PERIOD_US
# At most 1 % of a second's ticks late by more than a period (an overrun: the tick ran
# with a command a period old), in 99 % of the seconds.
OVERRUNS_P99_PER_S = 10
# RSS after warm-up (the first trial: every history has reached its depth, every code
# path of a trial has allocated what it keeps) may still grow by what is bounded
# but filled slowly: the transient-local CommandReply / SessionCommand histories (256
# samples, 0.15 MB each), SQLite's page cache (2 MiB per connection, the logger's), the
# telemetry readers' histories (depth 2000: 2.9 MB of heartbeats at most), and malloc's
# arenas keeping freed blocks. 8 MiB covers all of them; a leak of one small object per
# tick (1 kHz) passes it within a few minutes.
RSS_GROWTH_KB = 8 * 1024
# Topics whose every sample must be in the database: the control topics, the stream
# topics and FixtureState ("the logger loses no sample under normal load").
NO_LOSS = ("robot_state", "fixture_command", "hand_wrench", "fixture_state",
           "emg_frame", "activation", "pedal", "muscle_drive")
LOSS_WORDS = ("skipped", "dropped", "missing", "missed", "lost", "overflow", "rejected", "late",
              "fail", "error", "kept_last", "stale", "timeout", "discarded")
LOOP_PROCESSES = ("robot-driver", "myo-bridge")
PROCESS_ORDER = ("avf-supervisor", "robot-driver", "fixture-controller", "path-server", "myo-bridge",
                 "intent-estimator", "experiment-logger", "sim-operator")


def quantile(values, q):
    """Linear interpolation between order statistics (numpy's default)."""
    if not values:
        return float("nan")
    v = sorted(values)
    pos = q * (len(v) - 1)
    lo = int(math.floor(pos))
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)


def fmt(x, digits=0):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:.{digits}f}"


def slope_per_min(points):
    """Least-squares slope of (t_s, value) in value per minute."""
    if len(points) < 3:
        return float("nan")
    n = len(points)
    mt = sum(t for t, _ in points) / n
    mv = sum(v for _, v in points) / n
    den = sum((t - mt) ** 2 for t, _ in points)
    return 60.0 * sum((t - mt) * (v - mv) for t, v in points) / den if den > 0 else float("nan")


def read_samples(path):
    procs, marks, load, dbsize = {}, {}, [], []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            t = float(r["t_s"])
            name = r["name"]
            if name == "mark":
                marks.setdefault(r["extra"], t)
            elif name == "loadavg":
                load.append((t, [float(x) for x in r["extra"].split()]))
            elif name == "database":
                dbsize.append((t, int(r["extra"])))
            else:
                procs.setdefault(name, []).append(
                    (t, int(r["pid"]), int(r["rss_kb"]), int(r["hwm_kb"]), int(r["fds"]), int(r["threads"]),
                     int(r.get("anon_kb") or 0), int(r.get("file_kb") or 0), int(r.get("shmem_kb") or 0)))
    return procs, marks, load, dbsize


def at(series, t):
    """The first sample at or after t (the sampler writes a sample right after a mark)."""
    for s in series:
        if s[0] >= t - 1e-6:
            return s
    return series[-1] if series else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--db", required=True)
    ap.add_argument("--samples", required=True)
    ap.add_argument("--status")
    ap.add_argument("--minutes", type=float, default=0)
    ap.add_argument("--trials", type=int, default=0)
    ap.add_argument("--aborted", type=int, default=0)
    ap.add_argument("--domain", default="?")
    ap.add_argument("--left", default="")
    ap.add_argument("--warm-trials", type=int, default=1)
    ap.add_argument("--fifo", action="store_true")
    ap.add_argument("--stalls", nargs="*", default=[], help="stall_probe.py outputs, one per CPU")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--write-doc")
    a = ap.parse_args()

    procs, marks, load, dbsize = read_samples(a.samples)
    t_start, t_end = marks.get("start"), marks.get("end")
    t_warm = marks.get("warm", t_start)
    con = sqlite3.connect(f"file:{a.db}?mode=ro", uri=True, timeout=10)
    tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    bad = []

    def check(ok, what):
        if not ok:
            bad.append(what)

    out = []
    wall = (t_end - t_start) if t_start and t_end else 0
    trials = con.execute("SELECT id, task, condition, outcome, start_ns, end_ns, summary FROM trials ORDER BY id").fetchall()
    completed = sum(1 for t in trials if t[3] == "completed")
    trial_s = [(t[5] - t[4]) / 1e9 for t in trials if t[5]]
    loads = [v[0] for _, v in load if t_start <= _ <= (t_end or _)] or [v[0] for _, v in load]
    out.append(f"Run: {wall / 60:.1f} min of trials on DDS domain {a.domain}"
               f"{' (robot-driver and fixture-controller SCHED_FIFO, --fifo)' if a.fifo else ' (normal scheduling, as configs/ ship)'}, "
               f"warm-up {a.warm_trials} trial{'s' if a.warm_trials > 1 else ''}, {len(trials)} trials "
               f"({completed} completed, {len(trials) - completed} not), trial {fmt(min(trial_s, default=None))}-"
               f"{fmt(max(trial_s, default=None))} s wall; load average (1 min) over the run "
               f"{fmt(min(loads, default=None), 1)}-{fmt(max(loads, default=None), 1)}, mean "
               f"{fmt(sum(loads) / len(loads) if loads else None, 1)} on {os.cpu_count()} cores.")
    out.append("")
    check(len(trials) >= 1, "no trial ran")
    check(completed == len(trials) and a.aborted == 0,
          f"{len(trials) - completed} of {len(trials)} trials not completed ({a.aborted} aborted by the time-out)")

    # ---- Loop timing from the heartbeats.
    hb = {}
    if "heartbeat" in tables:
        for name, pid, stamp, ticks, overruns, late_max, late_mean, counters, state in con.execute(
                "SELECT name, pid, stamp_ns, loop_ticks, loop_overruns, loop_late_max_us, loop_late_mean_us, counters, state "
                "FROM heartbeat ORDER BY id"):
            hb.setdefault(name, []).append((pid, stamp, ticks or 0, overruns or 0, late_max, late_mean,
                                            json.loads(counters or "[]"), state))
    out.append("| process | heartbeats | loop ticks | overruns | overruns/s p50 / p99 / max | late max/s [us] p50 / p99 / max | late mean/s [us] p50 / p99 / max |")
    out.append("|---|---|---|---|---|---|---|")
    timing = {}
    for name in LOOP_PROCESSES:
        rows = hb.get(name, [])
        per_s_over, late_max, late_mean = [], [], []
        ticks = overruns = 0
        for prev, cur in zip(rows, rows[1:]):
            if cur[0] != prev[0] or cur[2] < prev[2]:
                continue  # a restarted process: its counters start again
            dt = cur[2] - prev[2]
            if dt <= 0:
                continue  # the loop did not tick (lockstep idle, or before its start)
            ticks += dt
            overruns += cur[3] - prev[3]
            per_s_over.append(cur[3] - prev[3])
            if cur[4] is not None:
                late_max.append(cur[4])
            if cur[5] is not None:
                late_mean.append(cur[5])
        q = lambda v: " / ".join(fmt(quantile(v, p)) for p in (0.5, 0.99, 1.0))
        out.append(f"| {name} | {len(rows)} | {ticks} | {overruns} | {q(per_s_over)} | {q(late_max)} | {q(late_mean)} |")
        timing[name] = (per_s_over, late_max, ticks)
    rd = timing.get("robot-driver", ([], [], 0))
    check(rd[2] > 0, "no robot-driver heartbeat with loop ticks in the database")
    if rd[0]:
        p99o, p99l = quantile(rd[0], 0.99), quantile(rd[1], 0.99)
        check(p99o <= OVERRUNS_P99_PER_S,
              f"robot-driver: overruns per second p99 {p99o:.1f} > {OVERRUNS_P99_PER_S} (1 % of the 1000 ticks)")
        check(p99l <= LATE_MAX_P99_US,
              f"robot-driver: worst wake-up per second p99 {p99l:.0f} us > {LATE_MAX_P99_US:.0f} us "
              f"({MISSED_TICKS_TO_SAFE} periods, the watchdog's horizon)")
    out.append("")

    # fixture-controller runs on RobotState (no periodic loop of its own): its lateness is
    # what the driver counts of its commands.
    def counter_series(name, key):
        res = []
        for pid, stamp, _, _, _, _, counters, _ in hb.get(name, []):
            for c in counters:
                if c.get("name") == key:
                    res.append((pid, stamp, c.get("value", 0)))
        return res

    def per_beat(series):
        d = []
        for prev, cur in zip(series, series[1:]):
            if cur[0] == prev[0] and cur[2] >= prev[2]:
                d.append(cur[2] - prev[2])
        return d

    out.append("| robot-driver counter | total over the run | per second p50 / p99 / max |")
    out.append("|---|---|---|")
    driver_counts = {}
    for key in ("late_commands", "missed_commands", "rejected_commands", "safe_mode_entries", "fault_entries",
                "late_hand_wrenches", "missed_hand_wrenches", "backend_failures"):
        d = per_beat(counter_series("robot-driver", key))
        driver_counts[key] = sum(d)
        out.append(f"| {key} | {sum(d)} | {' / '.join(fmt(quantile(d, p)) for p in (0.5, 0.99, 1.0))} |")
    out.append("")

    # Where losses come from: every other heartbeat counter of a drop, skip or loss that
    # moved over the run.
    moved = []
    for name in PROCESS_ORDER:
        keys = []
        for _, _, _, _, _, _, counters, _ in hb.get(name, []):
            for c in counters:
                if c.get("name") not in keys:
                    keys.append(c.get("name"))
        for key in keys:
            if name == "robot-driver" and key in driver_counts:
                continue
            if not any(w in key for w in LOSS_WORDS):
                continue
            d = sum(per_beat(counter_series(name, key)))
            if d:
                moved.append(f"{name} {key} +{d}")
    out.append("Counters of drops, skips and losses that moved during the run: " + (", ".join(moved) or "none") + ".")
    out.append("")

    # ---- Memory, descriptors, threads.
    out.append("| process | restarts | RSS start / after warm-up / end [MiB] | RSS growth after warm-up [MiB] | RSS slope, 2nd half [KiB/min] | peak RSS [MiB] | end: anon / file / shmem [MiB] | fds start / after warm-up / end | threads start / end |")
    out.append("|---|---|---|---|---|---|---|---|---|")
    restarts = {}
    if a.status and os.path.exists(a.status):
        for p in json.load(open(a.status))["processes"]:
            restarts[p["name"]] = p.get("restarts", 0)
    for name in sorted(procs, key=lambda n: PROCESS_ORDER.index(n) if n in PROCESS_ORDER else 99):
        s = [x for x in procs[name] if t_start is None or t_end is None or t_start - 1 <= x[0] <= t_end + 30]
        if not s:
            continue
        s0, sw, se = at(s, t_start), at(s, t_warm), at(s, t_end)
        mib = lambda kb: kb / 1024.0
        half = [(t, rss) for t, pid, rss, *_ in s if t >= (t_warm + t_end) / 2 and pid == se[1]]
        pids = sorted({x[1] for x in s})
        growth = se[2] - sw[2]
        out.append(f"| {name} | {restarts.get(name, 0)}{' (pids ' + ','.join(map(str, pids)) + ')' if len(pids) > 1 else ''} | "
                   f"{mib(s0[2]):.1f} / {mib(sw[2]):.1f} / {mib(se[2]):.1f} | {mib(growth):+.2f} | "
                   f"{fmt(slope_per_min(half))} | {mib(max(x[3] for x in s)):.1f} | "
                   f"{mib(se[6]):.1f} / {mib(se[7]):.1f} / {mib(se[8]):.1f} | "
                   f"{s0[4]} / {sw[4]} / {se[4]} | {s0[5]} / {se[5]} |")
        if len(pids) == 1 and t_warm != t_start:
            check(growth <= RSS_GROWTH_KB,
                  f"{name}: RSS grew {mib(growth):.1f} MiB after warm-up (bound {mib(RSS_GROWTH_KB):.0f} MiB)")
            check(se[4] == sw[4], f"{name}: {sw[4]} open file descriptors after warm-up, {se[4]} at the end")
        check(restarts.get(name, 0) == 0, f"{name}: restarted {restarts.get(name, 0)} times by the supervisor")
    check(not a.left.strip(), f"processes left after the stop: {a.left.strip()}")
    out.append("")

    # ---- The database.
    db_final = os.path.getsize(a.db)
    d0, dw, de = at(dbsize, t_start), at(dbsize, t_warm), at(dbsize, t_end)
    rate = (de[1] - dw[1]) / ((de[0] - dw[0]) / 60) if de and dw and de[0] > dw[0] else float("nan")
    rows = {}
    for t in NO_LOSS + ("heartbeat",):
        if t in tables:
            rows[t] = con.execute(f"SELECT COUNT(*) FROM {t}").fetchone()[0]
    out.append(f"Session database: {d0[1] / 2**20:.1f} MiB at the start (.sqlite + -wal), "
               f"{dw[1] / 2**20:.1f} after warm-up, {de[1] / 2**20:.1f} at the end, {db_final / 2**20:.1f} MiB "
               f"closed (checkpointed); {rate / 2**20:.1f} MiB per minute of trials. Rows: "
               + ", ".join(f"{t} {n}" for t, n in rows.items()) + ".")
    out.append("")

    # ---- Lost samples.
    gaps = {}
    if "gaps" in tables:
        for table, reason, n, c in con.execute(
                "SELECT table_name, reason, COUNT(*), SUM(count) FROM gaps GROUP BY table_name, reason"):
            gaps.setdefault(table, []).append(f"{c} in {n} ({reason})")
    summary_missing = {}
    for t in trials:
        for table, s in json.loads(t[6] or "{}").get("topics", {}).items():
            summary_missing[table] = summary_missing.get(table, 0) + (s.get("missing") or 0) + (s.get("overflow") or 0)
    overflow = con.execute("SELECT COUNT(*), COALESCE(SUM(value), 0) FROM events WHERE kind = 'overflow'").fetchone()
    lost_line = "; ".join(f"{t}: {', '.join(g)}" for t, g in sorted(gaps.items())) or "none"
    out.append(f"Lost samples (gaps table, whole session): {lost_line}. In the trial summaries: "
               + (", ".join(f"{t} {n}" for t, n in sorted(summary_missing.items()) if n) or "0 missing everywhere")
               + f". Queue overflow events: {overflow[0]} ({overflow[1]} rows).")
    for table in NO_LOSS:
        check(table not in gaps, f"{table}: samples lost: {', '.join(gaps.get(table, []))}")
        check(summary_missing.get(table, 0) == 0, f"{table}: {summary_missing.get(table)} missing in the trial summaries")
    check(overflow[0] == 0, f"{overflow[0]} queue overflow events ({overflow[1]} rows dropped)")

    # ---- SAFE / FAULT and diagnostics.
    safe = fault = 0
    if "robot_state" in tables:
        safe, fault = con.execute("SELECT COALESCE(SUM(mode = 2), 0), COALESCE(SUM(mode = 3), 0) FROM robot_state").fetchone()
    diags = []
    if "diagnostic" in tables:
        diags = con.execute("SELECT source, level, code, COUNT(*) FROM diagnostic WHERE level >= 1 "
                            "GROUP BY source, level, code ORDER BY COUNT(*) DESC").fetchall()
    out.append(f"SAFE ticks {safe}, FAULT ticks {fault} (robot_state); safe_mode_entries "
               f"{driver_counts.get('safe_mode_entries', 0)}, fault_entries {driver_counts.get('fault_entries', 0)}. "
               "Warnings and errors: " + (", ".join(f"{s} {'WARN' if l == 1 else 'ERROR'} {c} x{n}" for s, l, c, n in diags) or "none") + ".")
    # Each SAFE entry against the machine's stalls: the watchdog acts after
    # MISSED_TICKS_TO_SAFE ticks without a command, so a stall of a CPU that long (less
    # the half period a tick waits) stops fixture-controller or the chain to it, and
    # SAFE is what the design promises then. Such an entry is listed, not a failure; one
    # no stall explains is.
    stalls, probes = read_stalls(a.stalls)
    entries = safe_entries(con) if "robot_state" in tables else []
    unexplained, explained = [], []
    for recv_ns, seq in entries:
        why = stall_near(stalls, recv_ns)
        (explained if why else unexplained).append((recv_ns, seq, why))
    if probes:
        out.append("Stalls of the machine (stall_probe.py, " + "; ".join(probes) + "): " +
                   (", ".join(f"CPU {c} {n} of {STALL_MIN_MS:.0f} ms or more (longest {m:.0f} ms)"
                              for c, n, m in stall_summary(stalls)) or f"none of {STALL_MIN_MS:.0f} ms or more") + ".")
    for recv_ns, seq, why in explained + unexplained:
        out.append(f"SAFE entry at tick {seq} ({clock_text(recv_ns)}): " +
                   (f"inside a stall of the machine, CPU {why[0]} {why[1]:.0f} ms" if why else "no stall of the machine explains it"))
    check(fault == 0, f"robot_state: {fault} FAULT ticks")
    check(driver_counts.get("fault_entries", 0) == 0, f"robot-driver: {driver_counts.get('fault_entries')} FAULT entries")
    check(not unexplained, f"robot-driver: {len(unexplained)} SAFE entries that no stall of the machine explains "
                           f"({safe} SAFE ticks, {len(explained)} entries inside stalls)")
    check(driver_counts.get("safe_mode_entries", 0) == len(entries),
          f"robot-driver counted {driver_counts.get('safe_mode_entries')} SAFE entries, robot_state shows {len(entries)}")

    table = "\n".join(out)
    print(table)
    if a.write_doc:
        write_doc(a.write_doc, table, a.minutes)
    if a.check:
        print()
        for b in bad:
            print("FAIL: " + b)
        print("soak: every bound held" if not bad else f"soak: {len(bad)} bounds broken")
        return 1 if bad else 0
    return 0


# A stall of a CPU at least this long can, alone, starve fixture-controller's answers
# for MISSED_TICKS_TO_SAFE ticks (each tick waits half a period for its command).
STALL_MIN_MS = (MISSED_TICKS_TO_SAFE - 5) * PERIOD_US / 1e3


def read_stalls(files):
    """[(cpu, start_ns, end_ns, late_ms)] and one "how it ran" text per probe."""
    stalls, probes = [], []
    for f in files:
        try:
            lines = open(f).read().splitlines()
        except OSError:
            continue
        cpu = "?"
        for line in lines:
            if line.startswith("#"):
                probes.append(line.lstrip("# "))
                cpu = line.split()[2].rstrip(",")
                continue
            end_ns, late_ms = line.split()
            stalls.append((cpu, int(end_ns) - int(float(late_ms) * 1e6), int(end_ns), float(late_ms)))
    return stalls, probes


def safe_entries(con):
    """[(recv_ns, seq)] of each robot_state row that enters SAFE (the row before, by seq of
    the same writer, was not SAFE)."""
    rows = con.execute("SELECT writer, seq, mode, recv_ns FROM robot_state ORDER BY writer, seq").fetchall()
    out, prev = [], None
    for w, seq, mode, recv in rows:
        if mode == 2 and (prev is None or prev[0] != w or prev[2] != 2):
            out.append((recv, seq))
        prev = (w, seq, mode)
    return out


def stall_near(stalls, recv_ns):
    """(cpu, ms) of a stall of STALL_MIN_MS or more that overlaps the 200 ms before the
    logger received the SAFE state (or ends within 50 ms after: the logger may have been
    on the stalled CPU), else None."""
    best = None
    for cpu, start, end, late in stalls:
        if late >= STALL_MIN_MS and start <= recv_ns + 50_000_000 and end >= recv_ns - 200_000_000:
            if best is None or late > best[1]:
                best = (cpu, late)
    return best


def stall_summary(stalls):
    by = {}
    for cpu, _, _, late in stalls:
        if late >= STALL_MIN_MS:
            n, m = by.get(cpu, (0, 0.0))
            by[cpu] = (n + 1, max(m, late))
    return [(c, n, m) for c, (n, m) in sorted(by.items())]


def clock_text(ns):
    return datetime.datetime.utcfromtimestamp(ns / 1e9).strftime("%H:%M:%S.%f")[:-3] + " UTC"


def write_doc(path, table, minutes):
    """Replaces the text under "### Last run" of "## Soak" (up to the next heading of level
    2 or 3 or the end), reading the file just before writing: other sections are edited at
    the same time by others and stay as they are."""
    with open(path) as f:
        text = f.read()
    head = "## Soak\n"
    i = text.find("\n" + head)
    if i < 0:
        print(f"soak_report: no '## Soak' section in {path}: not written", file=sys.stderr)
        return
    start = text.find("\n### Last run", i + 1)
    section_end = text.find("\n## ", i + 1)
    if section_end < 0:
        section_end = len(text)
    if start < 0 or start > section_end:
        print(f"soak_report: no '### Last run' under '## Soak' in {path}: not written", file=sys.stderr)
        return
    body_start = text.find("\n", start + 1) + 1
    nxt = [j for j in (text.find("\n### ", body_start - 1), text.find("\n## ", body_start - 1)) if j >= 0]
    body_end = min(nxt) + 1 if nxt else len(text)
    import time
    body = (f"\n`tests/lab/soak.sh --minutes {minutes:g}`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}:\n\n"
            + table + "\n\n")
    with open(path, "w") as f:
        f.write(text[:body_start] + body + text[body_end:])
    print(f"soak_report: written into {path} (## Soak, ### Last run)")


if __name__ == "__main__":
    sys.exit(main())
