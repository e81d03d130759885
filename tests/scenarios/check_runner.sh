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
has() { if grep -qxF -- "$3" "$2"; then ok "$1: $3"; else bad "$1: no line '$3' in:"; sed 's/^/      /' "$2"; fi; }
# lacks NAME FILE TEXT: TEXT appears nowhere in FILE
lacks() { if grep -qF -- "$3" "$2"; then bad "$1: '$3' should not appear"; else ok "$1: no '$3'"; fi; }

# ---- the passing fixtures ---------------------------------------------------------------
"$AH" test runner --filter pass_ -j 1 --verbose >"$TMP/p1" 2>"$TMP/p1.err"; rc=$?
expect_rc "pass -j 1" 0 $rc
has "pass" "$TMP/p1" "17 passed, 0 failed"
has "pass" "$TMP/p1" "6 scenarios, 2 skipped"
has "pass" "$TMP/p1" "PASS all_forms: distance_m = 1014.58 (expected 1014.58 ± 1)"
has "pass" "$TMP/p1" "PASS all_forms: fuel_energy_J = 2.14941e+06 (expected <= 1 x other = 2.74563e+06; ratio 0.782849)"
has "pass" "$TMP/p1" "PASS all_forms: never supercharges (holds at all 1950 steps)"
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
has "fail" "$TMP/f" "1 passed, 9 failed"
has "fail: wrong value" "$TMP/f" "FAIL wrong_expectation: fuel_energy_J = 2.74563e+06 (expected 9.9e+07 ± 5 %)"
has "fail: wrong value" "$TMP/f" "    why: a deliberately wrong value"
has "fail: the right one passes" "$TMP/f" "PASS wrong_expectation: distance_m = 1014.58 (expected 1014.58 ± 1)"
has "fail: unknown field" "$TMP/f" "FAIL unknown_field: runner/fail_unknown_field.lua: expect.fuel_energy: unknown summary field 'fuel_energy' (did you mean 'fuel_energy_J'?)"
has "fail: bad spec" "$TMP/f" "FAIL bad_spec: runner/fail_bad_spec.lua: expect.distance_m: give either a value (with abs/rel) or a range (min/max), not both"
has "fail: strategy error" "$TMP/f" "FAIL strategy_error: at t = 12.000 s the strategy failed: runner/fail_strategy_error.lua:6: deliberate strategy failure"
has "fail: does not parse" "$TMP/f" "FAIL fail_syntax_error.lua: runner/fail_syntax_error.lua:2: '}' expected near ']'"
has "fail: missing compare" "$TMP/f" "FAIL missing_compare: fuel_energy_J = 2.74563e+06 (expected a comparison with no_such_scenario.lua, which did not run: cannot open 'runner/no_such_scenario.lua' (compare, relative to the scenario's directory): No such file or directory)"
has "fail: predicate" "$TMP/f" "FAIL predicate_fails: never moves (fails first at t = 11.1 s, step 111 of 1950: 0.104167)"
if grep -qF "FAIL predicate_fails: a check that raises: the check raised an error: runner/fail_predicate_fails.lua:6: the series has no column 'no_such_column'" "$TMP/f"
then ok "fail: a check that raises"; else bad "fail: a check that raises"; fi
has "fail: worker killed" "$TMP/f" "FAIL worker_killed: stopped after 0.5 s of wall time (--timeout)"
if command -v xmllint >/dev/null 2>&1; then
    if xmllint --noout "$TMP/f.xml"; then ok "junit with failures: well-formed"; else bad "junit with failures: xmllint"; fi
fi
if grep -qF '<failure message="fuel_energy_J = 2.74563e+06 (expected 9.9e+07 ± 5 %)">' "$TMP/f.xml" &&
   grep -qF '<error message="at t = 12.000 s the strategy failed: runner/fail_strategy_error.lua:6: deliberate strategy failure">' "$TMP/f.xml"
then ok "junit: failures and errors"; else bad "junit: failures and errors"; fi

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
