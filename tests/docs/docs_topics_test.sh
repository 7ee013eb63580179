#!/usr/bin/env bash
# docs/topics.md must list exactly the topics vfctl knows (topics.hpp), with the same
# type and QoS profile.
set -u
vfctl=$1 doc=$2
expected=$("$vfctl" topics | awk '{print $1" "$2" "$3}' | sort)
documented=$(grep -E '^\| `avf/' "$doc" | awk -F'|' '{gsub(/[ `]/,"",$2); gsub(/[ `]/,"",$3); gsub(/ /,"",$4); print $2" "$3" "$4}' | sort)
if [ "$expected" != "$documented" ]; then
  echo "docs/topics.md disagrees with topics.hpp:"
  diff <(echo "$expected") <(echo "$documented")
  echo "0 passed, 1 failed"
  exit 1
fi
echo "$(echo "$expected" | wc -l) topics documented"
echo "1 passed, 0 failed"
