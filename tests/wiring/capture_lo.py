#!/usr/bin/env python3
"""An eavesdropper on the loopback interface, for tests/wiring/dds_security_test.sh.

Captures every frame on an interface (a raw AF_PACKET socket: root) for some seconds and
counts the frames that contain each byte pattern given, the RTPS frames (those that carry
the "RTPS" protocol header), and the IPv4 multicast frames the interface sent out
(destination MAC 01:00:5e: on a bridge's port, what the bridge forwarded to that host).
Prints one JSON line.

usage: capture_lo.py --seconds S [--iface lo] --pattern NAME=HEX [--pattern NAME=HEX ...]
"""
import argparse
import json
import select
import socket
import sys
import time

ETH_P_ALL = 0x0003


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, required=True)
    ap.add_argument("--iface", default="lo")
    ap.add_argument("--pattern", action="append", default=[], help="NAME=HEX")
    ap.add_argument("--ready-file", help="touched once the socket listens")
    a = ap.parse_args()
    if not 0 < a.seconds < 600:
        print("capture_lo: --seconds in (0, 600)", file=sys.stderr)
        return 2
    patterns = {}
    for p in a.pattern:
        name, _, hexed = p.partition("=")
        try:
            patterns[name] = bytes.fromhex(hexed)
        except ValueError:
            print(f"capture_lo: pattern {p!r} is not NAME=HEX", file=sys.stderr)
            return 2
        if not name or len(patterns[name]) < 4:
            print(f"capture_lo: pattern {p!r}: a name and at least 4 bytes", file=sys.stderr)
            return 2
    try:
        s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
        s.bind((a.iface, 0))
    except OSError as e:
        print(f"capture_lo: cannot capture on {a.iface}: {e} (needs root)", file=sys.stderr)
        return 1
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
    if a.ready_file:
        open(a.ready_file, "w").close()
    hits = {name: 0 for name in patterns}
    frames = rtps = nbytes = multicast_out = 0
    end = time.monotonic() + a.seconds
    while True:
        left = end - time.monotonic()
        if left <= 0:
            break
        r, _, _ = select.select([s], [], [], left)
        if not r:
            continue
        data, addr = s.recvfrom(65535)
        # Loopback shows each frame twice (outgoing and incoming): count it once.
        if addr[2] == socket.PACKET_OUTGOING:
            if a.iface != "lo" and data[:3] == b"\x01\x00\x5e":
                multicast_out += 1
            continue
        frames += 1
        nbytes += len(data)
        if b"RTPS" in data:
            rtps += 1
        for name, pat in patterns.items():
            if pat in data:
                hits[name] += 1
    print(json.dumps({"iface": a.iface, "seconds": a.seconds, "frames": frames, "rtps_frames": rtps,
                      "bytes": nbytes, "multicast_out": multicast_out, "hits": hits}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
