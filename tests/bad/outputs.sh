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

# ---- output nodes that are not regular files (issue 11 item 6): written through, never replaced
ln -s "$work/linked_target.csv" "$work/link.csv"
"$bin" run "$scenario" --csv "$work/link.csv" >/dev/null 2>&1
st=$?
[ $st = 0 ] && [ -L "$work/link.csv" ] && [ -f "$work/linked_target.csv" ] &&
    cmp -s "$work/linked_target.csv" "$work/run1.csv"
check "--csv onto a symlink writes its target and keeps the link (status $st)" $?
ln -s /dev/null "$work/null"
"$bin" run "$scenario" --csv "$work/null" >/dev/null 2>&1
st=$?
[ $st = 0 ] && [ -L "$work/null" ] && [ -c /dev/null ] && [ -z "$(ls "$work" | grep '\.tmp')" ]
check "--csv onto a link to /dev/null writes through it (status $st)" $?
mkfifo "$work/fifo"
cat "$work/fifo" >"$work/from_fifo.csv" &
reader=$!
"$bin" run "$scenario" --csv "$work/fifo" >/dev/null 2>&1
st=$?
wait $reader
[ $st = 0 ] && [ -p "$work/fifo" ] && cmp -s "$work/from_fifo.csv" "$work/run1.csv"
check "--csv into a FIFO streams the rows and keeps the FIFO (status $st)" $?

# ---- a signal during a run removes the temporaries (issue 12 item 6)
for sig in TERM INT; do
    mkdir -p "$work/sig_$sig"
    # a background job of a script has SIGINT ignored, and an ignored signal stays ignored
    # across exec: the child restores the default first
    ( trap - INT; exec "$bin" run "$scenario" --dt 0.0002 --csv "$work/sig_$sig/out.csv" \
        >/dev/null 2>&1 ) &
    pid=$!
    for _ in $(seq 50); do
        ls "$work/sig_$sig" | grep -q '\.tmp' && break
        sleep 0.1
    done
    sleep 0.3
    kill -$sig $pid
    wait $pid
    st=$?
    [ -z "$(ls "$work/sig_$sig")" ] && { [ $st = 130 ] || [ $st = 143 ]; }
    check "SIG$sig during run --csv leaves nothing behind (status $st)" $? \
        "$(ls "$work/sig_$sig")"
done

# ---- the output interval (issue 11 item 9): every N steps, every T seconds
"$bin" run "$scenario" --json --csv "$work/every10.csv" --output-every 10 >/dev/null 2>&1
st=$?
full=$(($(wc -l <"$work/run1.csv") - 1))
thin=$(($(wc -l <"$work/every10.csv") - 1))
# rows 0, 10, 20, ... of the full series, byte for byte
awk 'NR == 1 || (NR - 2) % 10 == 0' "$work/run1.csv" >"$work/every10_expected.csv"
[ $st = 0 ] && [ $thin = $(((full + 9) / 10)) ] && cmp -s "$work/every10.csv" "$work/every10_expected.csv"
check "--output-every 10 keeps every 10th row of the full series ($thin of $full)" $?
"$bin" run "$scenario" --json --csv "$work/every1s.csv" --output-every 1s >/dev/null 2>&1
st=$?
# the first row, then the first row at or after each whole second
awk -F, 'NR == 1 { print; next } { t = $1 + 0; if (!seen || t >= next_t - 1e-9) { print; seen = 1; next_t = (int(t + 1e-9) + 1) } }' \
    "$work/run1.csv" >"$work/every1s_expected.csv"
[ $st = 0 ] && cmp -s "$work/every1s.csv" "$work/every1s_expected.csv"
check "--output-every 1s keeps one row per second" $? "$(diff "$work/every1s.csv" "$work/every1s_expected.csv" | head -3)"
out=$("$bin" run "$scenario" --output-every 0x10 2>&1)
[ $? = 2 ] && grep -q "output-every 0x10 is not allowed" <<<"$out"
check "--output-every refuses hexadecimal" $? "$out"

[ $fail = 0 ] && echo "all output checks passed"
exit $fail
