#!/bin/sh
# One command-line case of an example tool (examples/CMakeLists.txt, capstep_cli_test):
#   cli_case.sh EXIT STREAM REGEX COMMAND [ARGS...]
# passes when COMMAND exits with EXIT and its STREAM (stdout or stderr) matches the extended
# regular expression REGEX (grep -E); prints both streams on a failure.
expected_exit=$1
stream=$2
regex=$3
shift 3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$@" >"$dir/stdout" 2>"$dir/stderr" </dev/null
status=$?
command="$*"
fail() {
  echo "cli_case: $1" >&2
  echo "--- command: $command" >&2
  echo "--- stdout:" >&2
  cat "$dir/stdout" >&2
  echo "--- stderr:" >&2
  cat "$dir/stderr" >&2
  exit 1
}
[ "$status" -eq "$expected_exit" ] || fail "exit status $status, expected $expected_exit"
grep -Eq -- "$regex" "$dir/$stream" || fail "$stream does not match '$regex'"
echo "cli_case: exit $status, $stream matches '$regex'"
