#!/bin/sh
# Mutation testing (docs/testing.md): tests/mutation/run.sh [--only ID] [-j N] [--list]
# Needs python3; never run in CI.  Every option is described by --help.
here=$(dirname "$0")
command -v python3 >/dev/null 2>&1 || { echo "tests/mutation/run.sh needs python3" >&2; exit 2; }
exec python3 "$here/mutate.py" "$@"
