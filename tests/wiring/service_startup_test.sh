#!/usr/bin/env bash
# Start-up contract of one service (issue 2): --help, a bad configuration exits 2 and
# names the key, a good one joins the domain and heartbeats (seen through vfctl), and
# SIGTERM stops it with exit 0.
# usage: service_startup_test.sh SERVICE_BINARY GOOD_CONFIG VFCTL NAME
set -u
bin=$1 config=$2 vfctl=$3 name=$4
tmp=$(mktemp -d)
pid=""
cleanup() { [ -n "$pid" ] && kill -9 "$pid" 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$bin" --help | grep -q -- "--config FILE" || fail "--help does not show usage"

# expect_bad CONTENT KEY_OR_TEXT: the service refuses the file, exit 2, message names it.
expect_bad() {
  printf '%s' "$1" > "$tmp/bad.json"
  out=$("$bin" --config "$tmp/bad.json" 2>&1); rc=$?
  [ $rc -eq 2 ] || fail "config '$1': exit $rc, expected 2 (output: $out)"
  grep -qF -- "$2" <<<"$out" || fail "config '$1': message does not name '$2': $out"
  echo "ok: rejected ($2)"
}
expect_bad '{"dds": {"domain_id": 3,,}}' "malformed JSON at line 1"
expect_bad '{"dds": {"domian_id": 3}}' "dds.domian_id: unknown key"
expect_bad '{"heartbeat": {"period_s": 100}}' "heartbeat.period_s: value 100 is out of range"
expect_bad '{"log": {"level": 5}}' "log.level: expected a string"
expect_bad '{"dds": {"domain_id": -1}}' "dds.domain_id"
out=$("$bin" --config "$tmp/missing.json" 2>&1); [ $? -eq 2 ] || fail "missing file not exit 2"
grep -q "cannot open" <<<"$out" || fail "missing file message: $out"
"$bin" --check-config --config "$config" >/dev/null || fail "good config rejected by --check-config"

"$bin" --config "$config" > "$tmp/log" 2>&1 &
pid=$!
# Alone, a service may be DEGRADED (intent-estimator without an EMG stream): up is enough.
"$vfctl" status --expect "$name" --allow-degraded --wait 15 > "$tmp/status" || { cat "$tmp/status" "$tmp/log"; fail "no RUNNING or DEGRADED heartbeat from $name"; }
grep "^$name " "$tmp/status"
# Heartbeats keep coming at about 1 Hz: three more within 5 s.
"$vfctl" echo avf/heartbeat --count 3 --timeout 5 > "$tmp/hb" || fail "fewer than 3 heartbeats in 5 s"
grep -c "\"name\":\"$name\"" "$tmp/hb" | grep -q 3 || fail "heartbeats not from $name: $(cat "$tmp/hb")"

start=$(date +%s%N)
kill -TERM "$pid"
for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.05; done
kill -0 "$pid" 2>/dev/null && fail "still running 2.5 s after SIGTERM"
wait "$pid"; rc=$?
pid=""
stop_ms=$(( ($(date +%s%N) - start) / 1000000 ))
[ $rc -eq 0 ] || { cat "$tmp/log"; fail "exit code $rc after SIGTERM"; }
echo "ok: $name stopped with exit 0 in ${stop_ms} ms after SIGTERM"
[ "$stop_ms" -le 1000 ] || echo "note: stop took longer than the 1 s target (loaded machine?)"
echo "1 passed, 0 failed"
