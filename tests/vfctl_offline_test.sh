#!/usr/bin/env bash
# vfctl's offline modes on files: fit a path to a demonstration of a circle, replay a
# trajectory against it, and check the figures; bad files are refused with a reason.
# usage: vfctl_offline_test.sh VFCTL
set -u
vfctl=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; echo "0 passed, 1 failed"; exit 1; }

# A 5 cm circle traced in 6 s at 1 kHz in the drawing plane z = 0, tool axis +z, with a
# second of rest at the start (duplicate samples).
awk 'BEGIN { print "t,x,y,z,ax,ay,az"; pi = atan2(0, -1);
  for (k = 0; k <= 7000; k++) { t = k / 1000; th = (t < 1) ? 0 : 2 * pi * (t - 1) / 6 * 0.97;
    printf "%.4f,%.9f,%.9f,0,0,0,1\n", t, 0.05 * cos(th), 0.05 * sin(th) } }' > "$tmp/demo.csv"
out=$("$vfctl" path fit "$tmp/demo.csv" -o "$tmp/path.json" --name circle) || fail "fit refused: $out"
echo "$out"
len=$(sed -n 's/.*length \([0-9.e-]*\) m.*/\1/p' <<<"$out")
# Arc of 0.97 turns of a 5 cm circle: 0.97 * 2 pi * 0.05 = 0.304734 m.
awk -v l="$len" 'BEGIN { exit !(l > 0.3042 && l < 0.3052) }' || fail "length $len, expected 0.3047 m"
grep -q '"name": "circle"' "$tmp/path.json" || fail "metadata missing"

# Trajectory: 100 ms on the path at angle 0.5 rad, then 3 mm radially outward (+e_b for a
# counter-clockwise circle with e_n = +z), at rest.
awk 'BEGIN { print "t,x,y,z,vx,vy,vz,fx,fy,fz,gamma";
  for (k = 0; k < 400; k++) { r = (k < 100) ? 0.05 : 0.053;
    printf "%.3f,%.9f,%.9f,0,0,0,0,0,0,0,0.1\n", k / 1000, r * cos(0.5), r * sin(0.5) } }' > "$tmp/traj.csv"
echo '{"k_b": 1500, "delta_bar_b": 0.0015, "f_rate_max": 500, "gamma_threshold": 0.5}' > "$tmp/params.json"
"$vfctl" fixture replay --path "$tmp/path.json" --params "$tmp/params.json" "$tmp/traj.csv" -o "$tmp/out.csv" \
  || fail "replay refused"
head -1 "$tmp/out.csv" | grep -q '^t,s,sdot,xd_x,xd_y,xd_z,dev_t,dev_n,dev_b,delta_n,delta_b,f_x,f_y,f_z,f_t,f_n,f_b,engaged' \
  || fail "output header: $(head -1 "$tmp/out.csv")"
[ "$(wc -l < "$tmp/out.csv")" -eq 401 ] || fail "expected 400 output rows"
# Last row: dev_b = 3 mm, corridor 1.5 mm: f_b = -1500 * 0.0015 = -2.25 N, engaged.
tail -1 "$tmp/out.csv" | awk -F, '{ if ($9 < 0.00299 || $9 > 0.00301) { print "dev_b " $9; exit 1 }
  if ($17 < -2.26 || $17 > -2.24) { print "f_b " $17; exit 1 } if ($18 != 1) { print "not engaged"; exit 1 } }' \
  || fail "replayed force"
echo "ok: replay gives dev_b = 3 mm and f_b = -2.25 N"

# Refusals with reasons.
printf 't,x,y\n0,0,0\n' > "$tmp/bad.csv"
msg=$("$vfctl" path fit "$tmp/bad.csv" -o "$tmp/x.json" 2>&1) && fail "accepted a demo without axis columns"
grep -q "missing column 'z'" <<<"$msg" || fail "message: $msg"
awk 'BEGIN { print "t,x,y,z,ax,ay,az"; for (k = 0; k < 100; k++) print k/1000 ",0.01,0.02,0.03,0,0,1" }' > "$tmp/still.csv"
msg=$("$vfctl" path fit "$tmp/still.csv" -o "$tmp/x.json" 2>&1) && fail "accepted a demonstration that never moves"
echo "ok: refused: $msg"
[ ! -e "$tmp/x.json" ] || fail "a refused fit wrote a file"
echo '{"k_b": -3}' > "$tmp/badparams.json"
msg=$("$vfctl" fixture replay --path "$tmp/path.json" --params "$tmp/badparams.json" "$tmp/traj.csv" -o "$tmp/o.csv" 2>&1) \
  && fail "accepted k_b = -3"
grep -q "k_b" <<<"$msg" || fail "message: $msg"
echo "1 passed, 0 failed"
