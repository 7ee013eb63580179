#!/usr/bin/env bash
# `vfctl path import` of real path files over DDS into a running path-server (issue 15:
# anything over 4 KiB was refused, the string bound of SessionCommand.text; a task path
# is ~450 KB). The command carries the whole file on the "stream" QoS profile (reliable,
# synchronous publication): a ~200 KB and a ~2 MB file are imported, the library holds
# them bit for bit (the table as written) under the names of their metadata; a file
# over the 16 MiB bound is refused naming it, nothing sent; path-server stays RUNNING.
# usage: path_import_wiring_test.sh BIN_DIR SOURCE_DIR
set -u
bin=$1 src=$2
qos=$src/configs/qos/avf_qos.xml
export FASTDDS_DEFAULT_PROFILES_FILE=$qos
vfctl=$bin/vfctl
tmp=$(mktemp -d)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2> /dev/null; done; rm -rf "$tmp"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$tmp"/*.log; do echo "--- $f"; tail -15 "$f"; done; echo "0 passed, 1 failed"; exit 1; }

cat > "$tmp/path-server.json" <<JSON
{"dds": {"profiles_file": "$qos"}, "path_server": {"library_dir": "$tmp/paths"}}
JSON
"$bin/avf-path-server" --config "$tmp/path-server.json" > "$tmp/path-server.log" 2>&1 &
server=$!
pids+=("$server")
"$vfctl" status --expect path-server --wait 20 > /dev/null || fail "path-server not RUNNING"

# Path files of real size, fitted offline from a 60 s demonstration of a 5 cm circle at
# 1 kHz: the default table (0.2 mm, ~450 KB) trimmed to ~200 KB by a coarser table, and a
# fine one (50 um, ~2 MB).
awk 'BEGIN { print "t,x,y,z,ax,ay,az"; pi = atan2(0, -1); srand(4);
  for (k = 0; k < 60000; k++) { th = 2 * pi * 0.97 * k / 60000;
    printf "%.4f,%.9f,%.9f,%.9f,0,0,1\n", k / 1000, 0.05 * cos(th) + (rand() - 0.5) * 2e-4,
           0.05 * sin(th) + (rand() - 0.5) * 2e-4, (rand() - 0.5) * 2e-4 } }' > "$tmp/demo.csv"
"$vfctl" path fit "$tmp/demo.csv" -o "$tmp/circle200k.json" --name circle-200k --table-step 0.00045 > /dev/null \
  || fail "fit 200 KB"
"$vfctl" path fit "$tmp/demo.csv" -o "$tmp/circle2m.json" --name circle-2m --table-step 0.00005 > /dev/null \
  || fail "fit 2 MB"

import() {  # import FILE NAME: over DDS, then the library's copy must hold the same table
  local file=$1 name=$2 size start out secs
  size=$(stat -c %s "$file")
  start=$(date +%s.%N)
  out=$("$vfctl" path import "$file" 2>&1) || fail "import of $size bytes: $out"
  secs=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
  echo "ok: $size bytes imported over DDS in $secs s: $out"
  local copy
  copy=$(grep -l "\"name\": \"$name\"" "$tmp"/paths/*.path.json | head -1)
  [ -n "$copy" ] || fail "no $name in the library: $(ls "$tmp/paths")"
  python3 - "$file" "$copy" <<'PY' || fail "the library's copy of $name differs"
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
assert a["table"] == b["table"], "table"
assert a["spline"] == b["spline"], "spline"
assert a["length"] == b["length"], "length"
print(f"  library copy: {len(b['table']['s'])} table samples, length {b['length']:.6f} m, identical")
PY
}
s200=$(stat -c %s "$tmp/circle200k.json")
[ "$s200" -gt 180000 ] && [ "$s200" -lt 260000 ] || fail "the ~200 KB file has $s200 bytes"
import "$tmp/circle200k.json" circle-200k
import "$tmp/circle2m.json" circle-2m

"$vfctl" path list > "$tmp/list.out" || fail "path list"
grep -q "circle-200k" "$tmp/list.out" && grep -q "circle-2m" "$tmp/list.out" || fail "path list: $(cat "$tmp/list.out")"

truncate -s 17M "$tmp/huge.json"
msg=$("$vfctl" path import "$tmp/huge.json" 2>&1) && fail "a 17 MB file was accepted"
grep -q "more than the 16777216 bytes (16 MiB) a path file may have; nothing was sent" <<<"$msg" || fail "huge: $msg"
echo "ok: refused: $msg"
"$vfctl" status --expect path-server --wait 5 > /dev/null || fail "path-server not RUNNING after the imports"
kill -TERM "$server"
wait "$server" || fail "path-server exit code $? after SIGTERM"
echo "1 passed, 0 failed"
