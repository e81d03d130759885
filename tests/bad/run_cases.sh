#!/usr/bin/env bash
# run_cases.sh — the bad-input corpus (tests/bad/cases, docs/security.md): every *.lua there
# with an "-- expect-exit: N" header is a case.  Its header says how to run it and what must
# come out:
#   -- command: lua                  airhybrid COMMAND (default: run)
#   -- args: --time-budget 0.5       options before the file
#   -- expect-exit: 1                the exit status
#   -- expect-message: TEXT          a fixed string that stdout or stderr must contain (any number)
#   -- expect-regex: RE              an extended regular expression that must match
#   -- expect-absent: TEXT           a fixed string that must not appear
# Each case runs from the cases directory with its file name as the argument, with a wall-time
# limit that only a hung program reaches.  Files starting with '_' are helpers.
#
# usage: run_cases.sh AIRHYBRID CASES_DIR [MIN_CASES]
set -u
bin=$1
dir=$2
min=${3:-40}
pass=0
fail=0
for f in "$dir"/*.lua; do
    name=$(basename "$f" .lua)
    case $name in _*) continue ;; esac
    want=$(sed -n 's/^-- expect-exit: *//p' "$f" | head -n 1)
    [ -n "$want" ] || continue
    cmd=$(sed -n 's/^-- command: *//p' "$f" | head -n 1)
    args=$(sed -n 's/^-- args: *//p' "$f" | head -n 1)
    # shellcheck disable=SC2086 # args is a list of words
    out=$(cd "$dir" && timeout 120 "$bin" "${cmd:-run}" $args "$name.lua" 2>&1)
    got=$?
    ok=1
    why=""
    if [ "$got" != "$want" ]; then
        ok=0
        why="exit status $got, expected $want"
    fi
    while IFS= read -r m; do
        if ! grep -qF -- "$m" <<<"$out"; then
            ok=0
            why="${why:+$why; }no \"$m\""
        fi
    done < <(sed -n 's/^-- expect-message: *//p' "$f")
    while IFS= read -r m; do
        if ! grep -qE -- "$m" <<<"$out"; then
            ok=0
            why="${why:+$why; }nothing matches /$m/"
        fi
    done < <(sed -n 's/^-- expect-regex: *//p' "$f")
    while IFS= read -r m; do
        if grep -qF -- "$m" <<<"$out"; then
            ok=0
            why="${why:+$why; }\"$m\" must not appear"
        fi
    done < <(sed -n 's/^-- expect-absent: *//p' "$f")
    if [ $ok = 1 ]; then
        pass=$((pass + 1))
        echo "ok    $name"
    else
        fail=$((fail + 1))
        echo "FAIL  $name: $why"
        printf '%s\n' "$out" | head -n 12 | sed 's/^/      | /'
    fi
done
echo "$pass passed, $fail failed"
if [ $((pass + fail)) -lt "$min" ]; then
    echo "only $((pass + fail)) cases: at least $min expected"
    exit 1
fi
[ $fail = 0 ]
