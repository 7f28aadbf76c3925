#!/bin/sh
# require.sh: runs a test command that needs optional tools or files.
#
#   require.sh [-p PATH HINT]... [-c COMMAND HINT]... -- COMMAND ARGS...
#
# -p: PATH must exist (a file or a folder); -c: COMMAND must be on PATH. When
# one is missing the test does not run: under CI=true that is a failure (exit
# 1, with the hint saying what to install); elsewhere it prints SKIP and exits
# 77, which ctest shows as "Skipped" (SKIP_RETURN_CODE 77), never "Passed".
# Everything present: COMMAND runs and its status is the test's.
missing=""
hint=""
while [ $# -gt 0 ]; do
  case $1 in
  -p) [ -e "$2" ] || { missing="$2"; hint="$3"; break; }; shift 3 ;;
  -c) command -v "$2" >/dev/null 2>&1 || { missing="$2"; hint="$3"; break; }; shift 3 ;;
  --) shift; break ;;
  *) echo "require.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
if [ -n "$missing" ]; then
  if [ "${CI:-}" = "true" ]; then
    echo "FAIL: $missing not found (CI=true: a missing tool fails the test): $hint" >&2
    exit 1
  fi
  echo "SKIP: $missing not found: $hint"
  exit 77
fi
[ $# -gt 0 ] || { echo "require.sh: no command after --" >&2; exit 2; }
exec "$@"
