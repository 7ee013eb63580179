#!/usr/bin/env python3
"""The platform's own stalls, for the soak (tests/lab/soak.sh --fifo): a probe thread
that runs SCHED_FIFO at a priority above every process of the lab, pinned to one CPU,
sleeps 1 ms at a time and writes every wake-up later than --threshold-ms as one line
"end_wall_ns late_ms" (end: the wall clock, as experiment-logger's recv_ns, when the
late wake-up came). Nothing of the lab can delay it on its CPU, so what it records is
the machine itself: the hypervisor taking the CPU away, or the kernel not preempting.
soak_report.py reads these lines to tell a SAFE entry that a stall of the machine
explains (robot-driver's watchdog acting as it should) from one the lab caused.

usage: stall_probe.py --cpu N --out FILE [--priority 90] [--threshold-ms 5]
Runs until SIGTERM. The first line says how it runs ("# cpu 0 SCHED_FIFO 90" or why
not: without SCHED_FIFO the probe measures its own scheduling too, and says so).
"""
import argparse
import os
import signal
import sys
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cpu", type=int, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--priority", type=int, default=90)
    ap.add_argument("--threshold-ms", type=float, default=5.0)
    a = ap.parse_args()
    if a.cpu < 0 or a.cpu >= os.cpu_count() or not 1 <= a.priority <= 99 or a.threshold_ms <= 0:
        sys.exit("stall_probe: --cpu must be a CPU of this machine, --priority in [1, 99], --threshold-ms > 0")
    out = open(a.out, "w", buffering=1)
    how = f"# cpu {a.cpu}"
    try:
        os.sched_setaffinity(0, {a.cpu})
    except OSError as e:
        how += f" (not pinned: {e.strerror})"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(a.priority))
        how += f" SCHED_FIFO {a.priority}"
    except OSError as e:
        how += f" normal scheduling (SCHED_FIFO refused: {e.strerror}): its own scheduling counts too"
    out.write(how + f", threshold {a.threshold_ms} ms\n")
    running = True

    def stop(*_):
        nonlocal running
        running = False

    signal.signal(signal.SIGTERM, stop)
    period = 0.001
    threshold = a.threshold_ms / 1e3
    prev = time.monotonic()
    while running:
        time.sleep(period)
        now = time.monotonic()
        late = now - prev - period
        if late > threshold:
            out.write(f"{time.time_ns()} {late * 1e3:.2f}\n")
        prev = now
    out.close()


if __name__ == "__main__":
    main()
