# Shared by the logger's wiring tests (sourced). Provides: a scratch directory with a
# logger configuration, start/stop helpers, condition waits (never a fixed sleep as an
# assertion) and sqlite3 queries.
# Expects: logger vfctl publisher src set by the caller.
set -u
tmp=$(mktemp -d)
logger_pid="" pub_pid=""
cleanup() {
  [ -n "$pub_pid" ] && kill -9 "$pub_pid" 2>/dev/null
  [ -n "$logger_pid" ] && kill -9 "$logger_pid" 2>/dev/null
  [ -n "${KEEP_TMP:-}" ] && echo "kept $tmp" || rm -rf "$tmp"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$tmp"/logger*.log "$tmp"/pub.log; do [ -f "$f" ] && { echo "--- $f"; tail -30 "$f"; }; done
  exit 1
}
ok() { echo "ok: $*"; }

cat > "$tmp/logger.json" <<JSON
{
  "log": {"level": "info"},
  "logger": {"database_dir": "sessions", "tasks_dir": "$src/configs/tasks", "batch_period_s": 0.1}
}
JSON
sessions="$tmp/sessions"

start_logger() {  # start_logger LOGFILE
  "$logger" --config "$tmp/logger.json" >> "$1" 2>&1 &
  logger_pid=$!
  "$vfctl" status --expect experiment-logger --wait 20 > "$tmp/status" || { cat "$tmp/status"; fail "no RUNNING heartbeat from experiment-logger"; }
}
start_publisher() {  # start_publisher TASK OFFSET [MARKS]
  "$publisher" "$src/configs/tasks/task$1.json" --offset "$2" --speed 0.02 --marks "${3:-0}" > "$tmp/pub.log" 2>&1 &
  pub_pid=$!
}
stop_publisher() {
  kill -TERM "$pub_pid"; wait "$pub_pid"; pub_pid=""
}
q() { sqlite3 -batch -noheader "$db" "$1"; }
# wait_for SECONDS DESCRIPTION COMMAND...: polls COMMAND every 0.1 s until it succeeds.
wait_for() {
  local limit=$1 what=$2; shift 2
  local end=$(( $(date +%s) + limit ))
  while ! "$@" >/dev/null 2>&1; do
    [ "$(date +%s)" -ge "$end" ] && fail "timed out after ${limit} s waiting for: $what"
    sleep 0.1
  done
}
at_least() {  # at_least N SQL: the query's number is >= N
  local v; v=$(q "$2") || return 1
  [ -n "$v" ] && [ "$v" -ge "$1" ]
}
# near VALUE EXPECTED TOLERANCE: |VALUE - EXPECTED| <= TOLERANCE (floats, python)
near() { python3 -c "import math,sys; v=float('$1'); sys.exit(0 if math.isfinite(v) and abs(v-($2))<=($3) else 1)"; }
