#!/usr/bin/env bash
# vfctl's offline modes on files: fit a path to a demonstration of a circle, replay a
# trajectory against it, and check the figures; the replay's clutch decides as
# intent-estimator's (threshold, hysteresis, dwell from its configuration); bad files and
# bad command lines are refused with a reason (exit 2 for the command line).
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
echo '{"k_b": 1500, "delta_bar_b": 0.0015, "f_rate_max": 500}' > "$tmp/params.json"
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

# The clutch: gamma 0.1, then 0.4 from t = 100 ms (above the estimator's 0.3, below the
# 0.5 the replay once used) with a 20 ms dip to 0.28 at t = 200 ms, then 0.1 from 300 ms.
# The tool stays on the path at rest. Column 19 is the fixture state (3 WIDENING: clutch
# open), column 20 the clutch decision.
awk 'BEGIN { print "t,x,y,z,vx,vy,vz,fx,fy,fz,gamma";
  for (k = 0; k < 400; k++) { g = (k < 100 || k >= 300) ? 0.1 : (k >= 200 && k < 220) ? 0.28 : 0.4;
    printf "%.3f,%.9f,%.9f,0,0,0,0,0,0,0,%.2f\n", k / 1000, 0.05 * cos(0.5), 0.05 * sin(0.5), g } }' > "$tmp/gamma.csv"
state_at() { awk -F, -v r="$(( $2 + 2 ))" 'NR == r { print $19 }' "$1"; }
open_at() { awk -F, -v r="$(( $2 + 2 ))" 'NR == r { print $20 }' "$1"; }
replay() { "$vfctl" fixture replay --path "$tmp/path.json" "$@" "$tmp/gamma.csv" -o "$tmp/clutch.csv"; }
# The source tree's configs/intent-estimator.json: one threshold 0.3, no dwell (the
# paper's gamma_bar). Open at 0.4, closed in the dip, as the live chain decides.
out=$(replay) || fail "replay with the default estimator configuration: $out"
echo "$out"
[ "$(state_at "$tmp/clutch.csv" 50)" = 1 ] || fail "t = 50 ms, gamma 0.1: state $(state_at "$tmp/clutch.csv" 50), expected 1 ENGAGED"
[ "$(state_at "$tmp/clutch.csv" 150)" = 3 ] \
  || fail "t = 150 ms, gamma 0.4 >= threshold_open 0.3: state $(state_at "$tmp/clutch.csv" 150), expected 3 WIDENING (clutch open)"
[ "$(state_at "$tmp/clutch.csv" 210)" != 3 ] || fail "t = 210 ms, gamma 0.28 < 0.3 without hysteresis: clutch still open"
[ "$(open_at "$tmp/clutch.csv" 150)" = 1 ] && [ "$(open_at "$tmp/clutch.csv" 210)" = 0 ] || fail "clutch_open column"
echo "ok: replay opens the clutch at gamma 0.4 and closes it in the dip (threshold 0.3, as intent-estimator)"
# Hysteresis: closes below 0.25, so the dip to 0.28 keeps it open.
echo '{"intent": {"processing": {"threshold_open": 0.3, "threshold_close": 0.25}}}' > "$tmp/hyst.json"
replay --estimator-config "$tmp/hyst.json" > /dev/null || fail "replay with hysteresis refused"
for k in 150 210 250; do
  [ "$(state_at "$tmp/clutch.csv" $k)" = 3 ] || fail "hysteresis 0.3/0.25, t = $k ms: state $(state_at "$tmp/clutch.csv" $k), expected 3"
done
[ "$(state_at "$tmp/clutch.csv" 350)" != 3 ] || fail "hysteresis: still open at gamma 0.1"
echo "ok: hysteresis 0.3/0.25 holds the clutch open through the dip to 0.28"
# Dwell: one threshold, min_dwell_s 0.15: the dip 100 ms after opening is held open, the
# drop to 0.1 at 300 ms (200 ms after opening) closes it at once.
echo '{"intent": {"processing": {"min_dwell_s": 0.15}}}' > "$tmp/dwell.json"
replay --estimator-config "$tmp/dwell.json" > /dev/null || fail "replay with a dwell refused"
[ "$(state_at "$tmp/clutch.csv" 210)" = 3 ] || fail "dwell 0.15 s, t = 210 ms: state $(state_at "$tmp/clutch.csv" 210), expected 3"
[ "$(open_at "$tmp/clutch.csv" 299)" = 1 ] && [ "$(open_at "$tmp/clutch.csv" 300)" = 0 ] || fail "dwell: not closed at 300 ms"
echo "ok: a 150 ms dwell holds the clutch open through the dip, closes it at 300 ms"
# The replay's old fixed threshold is refused with where the clutch is configured now.
echo '{"gamma_threshold": 0.5}' > "$tmp/oldparams.json"
msg=$(replay --params "$tmp/oldparams.json" 2>&1) && fail "accepted gamma_threshold"
grep -q "threshold_open" <<<"$msg" || fail "message: $msg"
echo '{"intent": {"processing": {"threshold_open": 0.3, "threshold_close": 0.4}}}' > "$tmp/badclutch.json"
msg=$(replay --estimator-config "$tmp/badclutch.json" 2>&1) && fail "accepted threshold_close > threshold_open"
grep -q "threshold_close" <<<"$msg" || fail "message: $msg"
echo "ok: refused: $msg"

# The command line: a bad domain, an unknown command or option, a missing argument exit 2
# with a message; --help exits 0.
usage_error() {  # usage_error WHAT ARGS...: vfctl ARGS must exit 2 and say something
  local what=$1; shift
  msg=$("$vfctl" "$@" 2>&1); rc=$?
  [ $rc -eq 2 ] || fail "$what: exit $rc, expected 2 ($msg)"
  [ -n "$msg" ] || fail "$what: no message"
}
usage_error "--domain abc" --domain abc topics
usage_error "--domain 233" --domain 233 topics
usage_error "--domain -1" --domain -1 topics
msg=$(AVF_DOMAIN_ID=x "$vfctl" topics 2>&1); [ $? -eq 2 ] || fail "AVF_DOMAIN_ID=x accepted"
grep -q "AVF_DOMAIN_ID" <<<"$msg" || fail "message: $msg"
usage_error "no command"
usage_error "unknown command" frobnicate
usage_error "unknown option" status --frob
usage_error "echo without a topic" echo
usage_error "unknown topic" echo avf/nosuch --count 1
usage_error "--count 0" echo avf/heartbeat --count 0
usage_error "--wait -1" status --wait -1
usage_error "task 4" trial start --subject s --task 4 --condition vf
usage_error "condition" trial start --subject s --task 1 --condition maybe
usage_error "no --subject" trial start --task 1 --condition vf
usage_error "outcome" trial stop --outcome later
usage_error "calibrate 0 s" emg calibrate rest --seconds 0
usage_error "record what" path record pause
usage_error "fit without -o" path fit "$tmp/demo.csv"
usage_error "fit --smoothing 0" path fit "$tmp/demo.csv" -o "$tmp/x.json" --smoothing 0
usage_error "replay without --path" fixture replay "$tmp/gamma.csv" -o "$tmp/x.csv"
usage_error "export without --csv" export s1
"$vfctl" --help > "$tmp/help" || fail "--help exit $?"
grep -q "replay" "$tmp/help" || grep -q "fixture" "$tmp/help" || fail "--help lists no command"
"$vfctl" fixture replay --help | grep -q -- "--estimator-config" || fail "fixture replay --help"
[ "$("$vfctl" --domain 232 topics | wc -l)" -gt 10 ] || fail "--domain 232 topics"
echo "ok: command-line errors exit 2 with a message"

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

# Issue 15, item 7: the fit is bounded. Positions drawn at random in a 10 cm cube (the
# tip "travels" kilometres): refused at once naming max_length (it once ran past 90 s and
# 4.7 GB); a file over 256 MiB is refused before it is read.
awk 'BEGIN { print "t,x,y,z,ax,ay,az"; srand(2);
  for (k = 0; k < 200000; k++) printf "%.4f,%.9f,%.9f,%.9f,0,0,1\n", k / 1000, rand() * 0.1, rand() * 0.1, rand() * 0.1 }' \
  > "$tmp/random.csv"
start=$(date +%s.%N)
msg=$(timeout 60 "$vfctl" path fit "$tmp/random.csv" -o "$tmp/x.json" 2>&1) && fail "accepted a random demonstration"
secs=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')
grep -q "(max_length): are the positions in metres" <<<"$msg" || fail "random demonstration: $msg"
awk -v s="$secs" 'BEGIN { exit !(s < 10) }' || fail "the random demonstration took $secs s to refuse"
echo "ok: refused in $secs s: $msg"
truncate -s 300M "$tmp/huge.csv"
msg=$("$vfctl" path fit "$tmp/huge.csv" -o "$tmp/x.json" 2>&1) && fail "accepted a 300 MB file"
grep -q "the file has 314572800 bytes, more than the 268435456 bytes this reader accepts" <<<"$msg" || fail "huge: $msg"
echo "ok: refused: $msg"
rm -f "$tmp/huge.csv" "$tmp/random.csv"

# Item 9: numbers are decimal and lines are the file's; messages quote input escaped.
printf 't,x,y,z,ax,ay,az\n0,0x10,0,0,0,0,1\n' > "$tmp/hex.csv"
msg=$("$vfctl" path fit "$tmp/hex.csv" -o "$tmp/x.json" 2>&1) && fail "accepted 0x10"
grep -q "line 2, column 'x': '0x10' is not a decimal number" <<<"$msg" || fail "hex: $msg"
printf 't,x,y,z,ax,ay,az\n0,\001\033[2J\377,0,0,0,0,1\n' > "$tmp/binary.csv"
msg=$("$vfctl" path fit "$tmp/binary.csv" -o "$tmp/x.json" 2>&1) && fail "accepted binary"
LC_ALL=C grep -q '[^ -~]' <<<"$msg" && fail "raw bytes in the message: $(od -c <<<"$msg" | head -3)"
grep -qF "'\x01\x1b[2J\xff' is not a decimal number" <<<"$msg" || fail "binary: $msg"
echo "ok: refused with the input escaped: $msg"
echo '{"processing": {}}' > "$tmp/emg.json"
{ echo "# avf-emg-recording v1; sample_rate_hz=200"; echo "t,seq,ch0,ch1,ch2,ch3,ch4,ch5,ch6,ch7"
  awk 'BEGIN { for (k = 0; k < 1000; k++) printf "%.3f,%d,1,2,3,4,5,6,7,8\n", k * 0.005, k }'
  echo "5.000,1000,1,2,3,4,5,6,7,300"; } > "$tmp/emg_range.csv"
msg=$("$vfctl" emg process "$tmp/emg_range.csv" --config "$tmp/emg.json" -o "$tmp/emg_out.csv" 2>&1) \
  && fail "emg process accepted 300"
grep -q "line 1003, column 'ch7': 300 is not an integer in \[-128, 127\]" <<<"$msg" || fail "emg range: $msg"
echo "ok: $msg"
sed 's/^5.000,1000,1,2,3,4,5,6,7,300$/5.000,1000,0x10,2,3,4,5,6,7,8/' "$tmp/emg_range.csv" > "$tmp/emg_hex.csv"
msg=$("$vfctl" emg process "$tmp/emg_hex.csv" --config "$tmp/emg.json" -o "$tmp/emg_out.csv" 2>&1) \
  && fail "emg process accepted 0x10"
grep -q "line 1003, column 'ch0': '0x10' is not a decimal number" <<<"$msg" || fail "emg hex: $msg"
echo "ok: $msg"

# Item 9: a replayed trajectory holds physical values, in time order; the line is named.
replay_refused() {  # replay_refused WHAT SED-EXPRESSION EXPECTED
  sed "$2" "$tmp/traj.csv" > "$tmp/badtraj.csv"
  msg=$("$vfctl" fixture replay --path "$tmp/path.json" "$tmp/badtraj.csv" -o "$tmp/o.csv" 2>&1) && fail "replay accepted $1"
  grep -qF "$3" <<<"$msg" || fail "$1: $msg"
  echo "ok: refused $1: $msg"
}
replay_refused "gamma = 5" '51s/,0.1$/,5/' "badtraj.csv: line 51, column 'gamma': 5 is outside [0, 1]"
replay_refused "f = 1e300" '61s/,0,0,0,0.1$/,1e300,0,0,0.1/' "line 61, column 'fx,fy,fz': |f| = 1e+300 N, more than 200 N"
replay_refused "|v| = 50 m/s" '71s/,0,0,0,0,0,0,0.1$/,50,0,0,0,0,0,0.1/' "line 71, column 'vx,vy,vz': |v| = 50 m/s, more than 5 m/s"
replay_refused "time backwards" '81s/^0.079,/0.001,/' "line 81, column 't': time goes backwards (0.001 s after 0.078 s)"
[ ! -e "$tmp/o.csv" ] || fail "a refused replay wrote its output"

# Item 9: a path file beyond the 16 MiB bound is refused by vfctl before anything is sent
# (no DDS needed); path-server applies the same bound (tests/wiring/path_import_wiring_test.sh).
truncate -s 17M "$tmp/huge.json"
msg=$("$vfctl" path import "$tmp/huge.json" 2>&1) && fail "path import accepted 17 MB"
grep -q "has 17825792 bytes, more than the 16777216 bytes (16 MiB) a path file may have; nothing was sent" <<<"$msg" \
  || fail "path import: $msg"
echo "ok: refused: $msg"
echo "1 passed, 0 failed"
