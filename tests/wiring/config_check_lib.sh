# Sourced by config_check_test.sh and config_check_services_test.sh. The caller defines
# `tmp` (a scratch directory), `fail MESSAGE` (exits) and a counter `passed`.

# refused_by NAME EXECUTABLE CONFIG TEXT...: `EXECUTABLE --check-config` and a real start
# on CONFIG both exit 2 with the same message, which holds every TEXT.
refused_by() {
  local name=$1 exe=$2 cfg=$3
  shift 3
  "$exe" --check-config --config "$cfg" > "$tmp/check.out" 2> "$tmp/check.err"; local rc_check=$?
  # A start that is not refused would run: the timeout ends it (exit 124).
  timeout 20 "$exe" --config "$cfg" > "$tmp/start.out" 2> "$tmp/start.err"; local rc_start=$?
  [ $rc_check -eq 2 ] || fail "$name: --check-config exit $rc_check, expected 2: $(cat "$tmp/check.out" "$tmp/check.err")"
  [ $rc_start -eq 2 ] || fail "$name: start exit $rc_start, expected 2: $(tail -5 "$tmp/start.err")"
  cmp -s "$tmp/check.err" "$tmp/start.err" ||
    fail "$name: check and start differ:$(printf '\n  check: %s' "$(cat "$tmp/check.err")")$(printf '\n  start: %s' "$(cat "$tmp/start.err")")"
  for text in "$@"; do
    grep -qF -- "$text" "$tmp/check.err" || fail "$name: message does not name '$text': $(cat "$tmp/check.err")"
  done
  echo "ok: $name refused by check and start alike: $(grep -m1 -F -- "$1" "$tmp/check.err" | sed 's/^ *//')"
  passed=$((passed + 1))
}
