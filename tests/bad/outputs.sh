#!/usr/bin/env bash
# outputs.sh — what a run leaves behind (docs/security.md): the same inputs give byte-identical
# JSON and CSV on every run, and the test runner's report is the same for any -j; output
# going into a closed pipe ends the program quietly (SIGPIPE, or exit status 1 with a message),
# never a crash; an unwritable output path is refused before the simulation starts, and a
# failed run leaves neither a truncated file nor a temporary behind.
#
# usage: outputs.sh AIRHYBRID SOURCE_DIR
set -u
bin=$1
src=$2
scenario=$src/scenarios/paper_hybrid.lua
work=$(mktemp -d /tmp/ah_outputs_XXXXXX)
trap 'rm -rf "$work"' EXIT
fail=0
check() { # check NAME CONDITION-STATUS [detail]
    if [ "$2" = 0 ]; then
        echo "ok    $1"
    else
        echo "FAIL  $1${3:+: $3}"
        fail=1
    fi
}

# ---- determinism: two runs, byte for byte
for i in 1 2; do
    "$bin" run "$scenario" --json --csv "$work/run$i.csv" >"$work/run$i.json" 2>"$work/run$i.err"
    check "run $i of $(basename "$scenario") succeeds" $? "$(head -c 400 "$work/run$i.err")"
done
cmp -s "$work/run1.json" "$work/run2.json"
check "the summary JSON is byte-identical across runs" $?
cmp -s "$work/run1.csv" "$work/run2.csv"
check "the time-series CSV is byte-identical across runs" $?
[ "$(wc -l <"$work/run1.csv")" -gt 10000 ]
check "the CSV has a row per step" $?
if grep -qiE '(^|[,:] *)-?(nan|inf)' "$work/run1.csv" "$work/run1.json"; then r=1; else r=0; fi
check "no NaN or infinity in the outputs" $r

# ---- the test runner: the same report for any number of jobs (when the command exists)
if "$bin" test --help >/dev/null 2>&1; then
    "$bin" test -j 1 "$src/scenarios" >"$work/j1.txt" 2>&1
    s1=$?
    "$bin" test -j 2 "$src/scenarios" >"$work/j2.txt" 2>&1
    s2=$?
    [ $s1 = $s2 ] && cmp -s "$work/j1.txt" "$work/j2.txt"
    check "airhybrid test -j 1 and -j 2 print the same report" $? \
        "$(diff "$work/j1.txt" "$work/j2.txt" | head -5)"
fi

# ---- pipes: a reader that goes away early
"$bin" run "$scenario" --json 2>"$work/pipe.err" | head -c 1 >/dev/null
st=${PIPESTATUS[0]}
[ "$st" = 0 ] || [ "$st" = 141 ] || { [ "$st" = 1 ] && grep -q . "$work/pipe.err"; }
check "--json into a closed pipe: quiet end (status $st)" $?
"$bin" run "$scenario" --csv - 2>"$work/pipe2.err" | head -n 1 >/dev/null
st=${PIPESTATUS[0]}
[ "$st" = 0 ] || [ "$st" = 141 ] || { [ "$st" = 1 ] && grep -q . "$work/pipe2.err"; }
check "--csv - into a closed pipe: quiet end (status $st)" $?

# ---- unwritable paths: refused before the simulation, nothing left behind
cat >"$work/slow.lua" <<EOF
local s = dofile("$scenario")
local step = s.strategy.step
s.strategy = function(st) print("the simulation ran") return step(st) end
return s
EOF
out=$("$bin" run --trust "$work/slow.lua" --csv "$work/no/such/dir/out.csv" 2>&1)
st=$?
[ $st = 2 ] && grep -q "cannot write '$work/no/such/dir/out.csv'" <<<"$out" &&
    ! grep -q "the simulation ran" <<<"$out"
check "an unwritable --csv path is refused before the run (status $st)" $? "$out"
mkdir "$work/adir"
out=$("$bin" run "$scenario" --csv "$work/adir" 2>&1)
st=$?
[ $st = 2 ]
check "--csv naming a directory is refused (status $st)" $? "$out"
# a run that fails midway keeps the old file and leaves no temporary
printf 'old\n' >"$work/keep.csv"
cat >"$work/fails.lua" <<EOF
local s = dofile("$scenario")
s.strategy = function(st) if st.step == 100 then error("stop here") end return "off", 1 end
return s
EOF
"$bin" run --trust "$work/fails.lua" --csv "$work/keep.csv" >/dev/null 2>&1
st=$?
[ $st = 1 ] && [ "$(cat "$work/keep.csv")" = old ] && [ -z "$(ls "$work" | grep '\.tmp')" ]
check "a failed run leaves the old CSV and no temporary (status $st)" $?

[ $fail = 0 ] && echo "all output checks passed"
exit $fail
