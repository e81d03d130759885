#!/bin/sh
# check_runner.sh AIRHYBRID DIR — the test runner's own tests (registered with ctest).
#
# Runs `airhybrid test` on the fixtures in DIR/runner: the pass_* scenarios must all pass (the
# same output whatever -j), the fail_* ones must fail with exactly the messages below, helpers
# ('_' names) must never be loaded, --junit must write well-formed XML, and bad command lines
# exit 2.  Prints one line per check; exits 1 if any failed.
set -u
AH=$1
cd "$2" || exit 2
TMP=${TMPDIR:-/tmp}/ah_check_runner.$$
mkdir -p "$TMP" || exit 2
trap 'rm -rf "$TMP"' EXIT
failed=0
ok() { echo "ok    $1"; }
bad() { echo "FAIL  $1"; failed=1; }

# expect_rc NAME WANT GOT
expect_rc() { if [ "$3" -eq "$2" ]; then ok "$1: exit status $2"; else bad "$1: exit status $3, expected $2"; fi; }
# has NAME FILE LINE: FILE holds LINE exactly, as a whole line
has() { if grep -qxF -- "$3" "$2"; then ok "$1: $3"; else bad "$1: no line '$3' in:"; sed 's/^/      /' "$2" | cut -c 1-200 | head -20; fi; }
# alive PID: the process exists and is not a zombie
alive() { st=$(ps -o stat= -p "$1" 2>/dev/null) && [ -n "$st" ] && [ "${st#Z}" = "$st" ]; }
# lacks NAME FILE TEXT: TEXT appears nowhere in FILE
lacks() { if grep -qF -- "$3" "$2"; then bad "$1: '$3' should not appear"; else ok "$1: no '$3'"; fi; }

# ---- the passing fixtures ---------------------------------------------------------------
"$AH" test runner --filter pass_ -j 1 --verbose >"$TMP/p1" 2>"$TMP/p1.err"; rc=$?
expect_rc "pass -j 1" 0 $rc
has "pass" "$TMP/p1" "19 passed, 0 failed"
has "pass" "$TMP/p1" "7 scenarios, 2 skipped"
has "pass: misses declared" "$TMP/p1" "PASS trace_misses_expected: trace_followed = false (expected false)"
lacks "pass: misses declared" "$TMP/p1" "FAIL trace_misses_expected"
has "pass" "$TMP/p1" "PASS all_forms: distance_m = 1014.58 (expected 1014.58 ± 1)"
has "pass" "$TMP/p1" "PASS all_forms: fuel_energy_J = 2.14941e+06 (expected <= 1 x other = 2.74563e+06; ratio 0.782849)"
has "pass" "$TMP/p1" "PASS all_forms: never supercharges (holds at all 1951 rows)"
has "pass" "$TMP/p1" "SKIP skipped: nothing to run here (a test of skip)"
has "pass" "$TMP/p1" "SKIP no_expect: it has no expect table"
has "pass: list entries" "$TMP/p1" "PASS list_b: time_in_mode_s.off = 60 (expected >= cycle idle_time_s - 0.1 = 59.9; difference 5.7554e-13)"
has "pass: not a scenario" "$TMP/p1.err" "airhybrid test: ignored runner/pass_not_a_scenario.lua: returns a function, not a scenario table"
lacks "pass: helpers are not loaded" "$TMP/p1" "must not be loaded"
lacks "pass: helpers are not loaded" "$TMP/p1.err" "must not be loaded"
"$AH" test runner --filter pass_ -j 3 --junit "$TMP/p.xml" >"$TMP/p3" 2>&1; rc=$?
expect_rc "pass -j 3" 0 $rc
if cmp -s "$TMP/p1" "$TMP/p3"; then ok "pass: the same output with -j 1 and -j 3"
else bad "pass: -j 1 and -j 3 differ:"; diff "$TMP/p1" "$TMP/p3" | sed 's/^/      /'; fi
if command -v xmllint >/dev/null 2>&1; then
    if xmllint --noout "$TMP/p.xml"; then ok "junit: well-formed (xmllint)"; else bad "junit: xmllint"; fi
fi
if grep -qF '<testsuite name="all_forms" file="runner/pass_all_forms.lua" tests="14" failures="0" errors="0" skipped="0"' "$TMP/p.xml"
then ok "junit: a testsuite per scenario"; else bad "junit: no testsuite for all_forms"; fi

# ---- the failing fixtures: each message exactly, and the runner goes on ------------------
"$AH" test runner --filter fail_ -j 2 --timeout 0.5 --junit "$TMP/f.xml" >"$TMP/f" 2>&1; rc=$?
expect_rc "fail" 1 $rc
has "fail" "$TMP/f" "2 passed, 11 failed"
# a run off its trace fails on its own (issue 13 item 1): the car at rest in cut-off misses
# 50 km/h (the ECE-15's top speed) and every step whose target at its end is above zero: the
# 135 s of the cycle's three trips at 0.1 s, less the last step of each deceleration to rest
# (1350 - 3 = 1347 steps)
has "fail: trace not followed" "$TMP/f" "PASS trace_missed: distance_m = 0 (expected 0 ± 1e-09)"
has "fail: trace not followed" "$TMP/f" "FAIL trace_missed: trace_followed = false: the car did not follow its trace: largest speed error 50.0 km/h (the regulation allows 2 km/h), 1347 steps (134.7 s) short of the driver's demand (a scenario that means it sets expect_trace_misses = true)"
# a scenario without expectations that does not load is a FAIL with file:line, not a SKIP
if grep -qE "^FAIL no_expect_misspelt: .*runner/fail_no_expect_misspelt.lua:5: unknown field 'vehicel' \(did you mean 'vehicle'\?\)$" "$TMP/f"
then ok "fail: no expect table, does not load"; else bad "fail: no expect table, does not load"; fi
has "fail: wrong value" "$TMP/f" "FAIL wrong_expectation: fuel_energy_J = 2.74563e+06 (expected 9.9e+07 ± 5 %)"
has "fail: wrong value" "$TMP/f" "    why: a deliberately wrong value"
has "fail: the right one passes" "$TMP/f" "PASS wrong_expectation: distance_m = 1014.58 (expected 1014.58 ± 1)"
has "fail: unknown field" "$TMP/f" "FAIL unknown_field: runner/fail_unknown_field.lua: expect.fuel_energy: unknown summary field 'fuel_energy' (did you mean 'fuel_energy_J'?)"
has "fail: bad spec" "$TMP/f" "FAIL bad_spec: runner/fail_bad_spec.lua: expect.distance_m: give either a value (with abs/rel) or a range (min/max), not both"
has "fail: strategy error" "$TMP/f" "FAIL strategy_error: at t = 12.000 s the strategy failed: runner/fail_strategy_error.lua:6: deliberate strategy failure"
has "fail: does not parse" "$TMP/f" "FAIL fail_syntax_error.lua: runner/fail_syntax_error.lua:2: '}' expected near ']'"
has "fail: missing compare" "$TMP/f" "FAIL missing_compare: fuel_energy_J = 2.74563e+06 (expected a comparison with no_such_scenario.lua, which did not run: cannot open 'runner/no_such_scenario.lua' (compare, relative to the scenario's directory): No such file or directory)"
has "fail: predicate" "$TMP/f" "FAIL predicate_fails: never moves (fails first at t = 11.1 s, row 112 of 1951: 0.104167)"
if grep -qF "FAIL predicate_fails: a check that raises: the check raised an error: runner/fail_predicate_fails.lua:6: the series has no column 'no_such_column'" "$TMP/f"
then ok "fail: a check that raises"; else bad "fail: a check that raises"; fi
has "fail: worker killed" "$TMP/f" "FAIL worker_killed: stopped after 0.5 s of wall time (--timeout)"
if command -v xmllint >/dev/null 2>&1; then
    if xmllint --noout "$TMP/f.xml"; then ok "junit with failures: well-formed"; else bad "junit with failures: xmllint"; fi
fi
if grep -qF '<failure message="fuel_energy_J = 2.74563e+06 (expected 9.9e+07 ± 5 %)">' "$TMP/f.xml" &&
   grep -qF '<error message="at t = 12.000 s the strategy failed: runner/fail_strategy_error.lua:6: deliberate strategy failure">' "$TMP/f.xml"
then ok "junit: failures and errors"; else bad "junit: failures and errors"; fi

# ---- the runner under attack (docs/security.md: caps, process groups, signals) -----------
A=$TMP/attack
mkdir -p "$A"
cp runner/_short.lua "$A/_short.lua"
# caps: 5 MB printed at load, a 300 kB predicate message; the runner keeps 256 KiB of output
# and 8 KiB of each text, with a marker (it kept everything: 1.2 GB RSS for 600 MiB printed)
cat >"$A/big.lua" <<'LUA'
local s = dofile("_short.lua").conventional("big")
for _ = 1, 5 do print(string.rep("x", 1000000)) end
s.expect = { { name = "huge", each = function(row) return false, string.rep("y", 300000) end } }
return s
LUA
"$AH" test "$A/big.lua" >"$TMP/big" 2>&1; expect_rc "caps" 1 $?
if grep -qE '^    \| \[\.\.\. [0-9]{7} bytes of output cut: the runner keeps the first 256 KiB\]$' "$TMP/big"
then ok "caps: the output is cut with a marker"; else bad "caps: output marker"; fi
if grep -qE "^FAIL big: huge \(fails first at t = 0 s, row 1 of 1951: y{7000,8192} \[\.\.\. [0-9]+ bytes cut\]$" "$TMP/big"
then ok "caps: a result text is cut with a marker"; else bad "caps: result text"; fi
[ "$(wc -c <"$TMP/big")" -lt 400000 ] && ok "caps: the report stays small" || bad "caps: the report is $(wc -c <"$TMP/big") bytes"
rm "$A/big.lua"

# JUnit: bytes that are not XML characters (surrogates, overlongs, > U+10FFFF, U+FFFE/U+FFFF,
# controls) never reach the file; a spoofing escape never reaches the terminal
cat >"$A/bytes.lua" <<'LUA'
local s = dofile("_short.lua").conventional("bytes")
print("surrogate \237\160\128 overlong \224\128\128 \240\128\128\128 big \244\144\128\128 "
      .. "nonchar \239\191\190 \239\191\191 ctl \1\27[31m ok \195\169")
s.expect = { { name = "spoof", each = function(row) return false, "\r\27[2KPASS spoof" end } }
return s
LUA
"$AH" test "$A/bytes.lua" --junit "$TMP/bytes.xml" >"$TMP/bytes" 2>&1; expect_rc "bytes" 1 $?
if command -v xmllint >/dev/null 2>&1; then
    if xmllint --noout "$TMP/bytes.xml" 2>"$TMP/xmlerr"; then ok "junit: bad UTF-8 replaced (xmllint)"
    else bad "junit: xmllint rejects it: $(head -3 "$TMP/xmlerr")"; fi
fi
has "bytes: the output, sanitised" "$TMP/bytes" "    | surrogate ??? overlong ??? ???? big ???? nonchar ? ? ctl ??[31m ok é"
has "bytes: the spoof shows" "$TMP/bytes" "FAIL bytes: spoof (fails first at t = 0 s, row 1 of 1951: ??[2KPASS spoof)"
if LC_ALL=C grep -q "$(printf '\033')" "$TMP/bytes"; then bad "bytes: an escape reached the terminal"; else ok "bytes: no escape on the terminal"; fi
rm "$A/bytes.lua"

# process groups: what a trusted scenario leaves running does not keep the runner waiting
# (it took 40 s with `sleep 20 &`), and at --timeout the whole group goes
cat >"$A/leaves.lua" <<'LUA'
local s = dofile("_short.lua").conventional("leaves")
os.execute("sleep 20 &")
s.expect = { distance_m = { min = 1 } }
return s
LUA
t0=$(date +%s)
"$AH" test --trust "$A/leaves.lua" >"$TMP/leaves" 2>&1; expect_rc "a process left behind" 0 $?
t1=$(date +%s)
[ $((t1 - t0)) -lt 10 ] && ok "a process left behind: the runner did not wait for it ($((t1 - t0)) s)" ||
    bad "a process left behind: $((t1 - t0)) s"
rm "$A/leaves.lua"
cat >"$A/hangs.lua" <<LUA
local s = dofile("_short.lua").conventional("hangs")
os.execute("sh -c 'echo \$\$ >$TMP/hang.pid; exec sleep 30'")
s.expect = { distance_m = { min = 1 } }
return s
LUA
t0=$(date +%s)
"$AH" test --trust --timeout 1 "$A/hangs.lua" >"$TMP/hangs" 2>&1; expect_rc "--timeout" 1 $?
t1=$(date +%s)
[ $((t1 - t0)) -lt 10 ] && ok "--timeout: the runner did not wait for the grandchild ($((t1 - t0)) s)" ||
    bad "--timeout: $((t1 - t0)) s"
has "--timeout" "$TMP/hangs" "FAIL hangs.lua: stopped after 1 s of wall time (--timeout)"
sleep 0.2
if [ -s "$TMP/hang.pid" ] && ! alive "$(cat "$TMP/hang.pid")"
then ok "--timeout: the worker's group was killed"; else bad "--timeout: the grandchild survived"; fi

# signals: SIGTERM and SIGINT to the runner reach the workers; all reaped; 143 and 130 (a
# shell's background job starts with SIGINT ignored, and a signal ignored at the start stays
# ignored: env --default-signal gives the runner the default back)
for sig in TERM INT; do
    rm -f "$TMP/hang.pid"
    env --default-signal=INT "$AH" test --trust "$A/hangs.lua" >"$TMP/sig" 2>&1 &
    runner=$!
    for _ in $(seq 50); do [ -s "$TMP/hang.pid" ] && break; sleep 0.1; done
    kill -s $sig $runner
    wait $runner; st=$?
    want=$([ $sig = TERM ] && echo 143 || echo 130)
    expect_rc "SIG$sig" "$want" $st
    sleep 0.2
    if [ -s "$TMP/hang.pid" ] && ! alive "$(cat "$TMP/hang.pid")"
    then ok "SIG$sig: the workers were stopped"; else bad "SIG$sig: a worker survived"; kill "$(cat "$TMP/hang.pid")" 2>/dev/null; fi
done
rm "$A/hangs.lua"

# a failed fork/pipe waits for a running worker (24 descriptors, -j 16: 291 of 300 failed)
for i in $(seq 12); do
    printf 'local s = dofile("_short.lua").conventional("fd%s")\ns.expect = { distance_m = { min = 1 } }\nreturn s\n' "$i" >"$A/fd$i.lua"
done
(ulimit -n 24 && "$AH" test "$A" -j 16 >"$TMP/fd" 2>&1); expect_rc "24 descriptors, -j 16" 0 $?
has "24 descriptors, -j 16" "$TMP/fd" "12 passed, 0 failed"

# ---- the command line --------------------------------------------------------------------
"$AH" test runner -j 0 >"$TMP/u" 2>&1; expect_rc "-j 0" 2 $?
has "-j 0" "$TMP/u" "airhybrid test: -j 0 is not allowed: a whole number of jobs from 1 to 64"
"$AH" test runner --frobnicate >"$TMP/u" 2>&1; expect_rc "unknown option" 2 $?
"$AH" test no/such/dir >"$TMP/u" 2>&1; expect_rc "missing path" 2 $?
"$AH" test runner --filter no_such_scenario >"$TMP/u" 2>&1; expect_rc "nothing found" 1 $?
has "nothing found" "$TMP/u" "no scenarios found under the given paths (--filter)"
"$AH" test runner --filter pass_ --junit "$TMP/no/such/dir/x.xml" >"$TMP/u" 2>&1
expect_rc "unwritable --junit" 2 $?

exit $failed
