#!/bin/sh
# check_set.sh AIRHYBRID SCENARIOS_DIR — `--set PATH=VALUE` (docs/scripting.md, "Overrides").
#
# An override must change the run exactly as editing the file would: the JSON of `run --set`
# is compared byte for byte with the JSON of an edited copy of the scenario (the copy is made
# by text substitution, not by the program), for a scenario field, a strategy parameter, a
# list element, a boolean in a section the file leaves out, and the cycle.  `test --set`
# applies it too.  Prints one line per check; exits 1 if any failed.
set -u
AH=$1
SRC=$2
TMP=${TMPDIR:-/tmp}/ah_check_set.$$
mkdir -p "$TMP" || exit 2
trap 'rm -rf "$TMP"' EXIT
failed=0
ok() { echo "ok    $1"; }
bad() { echo "FAIL  $1"; failed=1; }

# same NAME EDIT SET...: the JSON of paper_hybrid.lua with the overrides equals that of the copy
# edited by the sed expression EDIT
same() {
    name=$1 edit=$2
    shift 2
    sed "$edit" "$SRC/paper_hybrid.lua" >"$TMP/edited.lua"
    if cmp -s "$SRC/paper_hybrid.lua" "$TMP/edited.lua"; then
        bad "$name: the edit changed nothing (the test itself is broken)"
        return
    fi
    "$AH" run --dt 1 --no-correct "$TMP/edited.lua" --json >"$TMP/want.json" 2>"$TMP/want.err" ||
        { bad "$name: the edited copy did not run: $(cat "$TMP/want.err")"; return; }
    "$AH" run --dt 1 --no-correct "$SRC/paper_hybrid.lua" "$@" --json >"$TMP/got.json" \
        2>"$TMP/got.err" || { bad "$name: run --set failed: $(cat "$TMP/got.err")"; return; }
    "$AH" run --dt 1 --no-correct "$SRC/paper_hybrid.lua" --json >"$TMP/plain.json" 2>/dev/null
    if ! cmp -s "$TMP/want.json" "$TMP/got.json"; then
        bad "$name: the JSON differs from the edited copy's:"
        diff "$TMP/want.json" "$TMP/got.json" | head -n 10 | sed 's/^/      /'
    elif cmp -s "$TMP/plain.json" "$TMP/got.json"; then
        bad "$name: the override changed nothing in the result"
    else
        ok "$name: byte-identical to the edited file"
    fi
}

same "tank.volume" 's/tank = P.tank(),/tank = (function() local t = P.tank(); t.volume = 0.08; return t end)(),/' \
    --set tank.volume=0.08
same "strategy parameter" 's/paper_hybrid { braking = "decel" }/paper_hybrid { braking = "decel", fill_target = 0.3 }/' \
    --set strategy.fill_target=0.3
same "two overrides, the later wins" 's/vehicle = P.vehicle(),/vehicle = (function() local v = P.vehicle(); v.mass = 1200; return v end)(),/' \
    --set vehicle.mass=1500 --set vehicle.mass=1200
same "a list element" 's/vehicle = P.vehicle(),/vehicle = (function() local v = P.vehicle(); v.gear_ratios[2] = 9.5; return v end)(),/' \
    --set 'vehicle.gear_ratios[2]=9.5'
same "a section the file leaves out" 's/dt = 0.1,/dt = 0.1, driveline = { fuel_cutoff = false },/' \
    --set driveline.fuel_cutoff=false
same "the cycle by name" 's/cycle = airhybrid.cycles.nedc(),/cycle = "ece15",/' --set cycle=ece15
same "a quoted string" 's/name = "paper_hybrid",/name = "1.5",/' --set 'name="1.5"'
same "the strategy by name" 's/strategy = airhybrid.strategies.paper_hybrid { braking = "decel" },/strategy = airhybrid.strategies.ecms(),/' \
    --set strategy=ecms

# bad overrides: the field's own message, located at the override (exit 1), or a usage error
# for bad syntax (exit 2)
msg() {
    name=$1 want_rc=$2 want=$3
    shift 3
    "$AH" run --dt 1 "$SRC/paper_hybrid.lua" "$@" >"$TMP/out" 2>&1
    rc=$?
    if [ $rc -ne "$want_rc" ]; then bad "$name: exit status $rc, expected $want_rc"
    elif ! grep -qF -- "$want" "$TMP/out"; then bad "$name: no '$want' in: $(cat "$TMP/out")"
    else ok "$name: $want"; fi
}
msg "typo in a field" 1 "--set tank.volme=0.08: unknown field 'tank.volme' (did you mean 'volume'?)" \
    --set tank.volme=0.08
msg "typo in a section" 1 "--set tnak.volume=0.08: unknown field 'tnak' (did you mean 'tank'?)" \
    --set tnak.volume=0.08
msg "out of range" 1 "--set tank.volume=-1: tank.volume = -1 m^3 is not allowed: a plausible value lies between 0.0001 and 10 m^3" \
    --set tank.volume=-1
msg "wrong type" 1 "--set vehicle.mass=heavy: vehicle.mass must be a number (kg), not the string \"heavy\"" \
    --set vehicle.mass=heavy
msg "typo in a strategy parameter" 1 "--set strategy.fill_targt=0.6: paper_hybrid has no parameter 'fill_targt' (did you mean 'fill_target'?)" \
    --set strategy.fill_targt=0.6
msg "a bad strategy parameter" 1 "--set strategy.braking=foo: paper_hybrid: braking = \"foo\" is not allowed: \"decel\" or \"friction\"" \
    --set strategy.braking=foo
msg "not a table" 1 "--set name.x=1: name is \"paper_hybrid\", not a table with fields" --set name.x=1
msg "beyond a list" 1 "--set vehicle.gear_ratios[9]=3: vehicle.gear_ratios[9] is beyond the end of the list (5 entries)" \
    --set 'vehicle.gear_ratios[9]=3'
msg "no value" 2 "--set 'tank.volume' has no '='" --set tank.volume
msg "bad path" 2 "'tank..volume' is not a field path" --set tank..volume=1
msg "bad index" 2 "an index is [N] with N a whole number from 1" --set 'vehicle.gear_ratios[0]=1'

# `test --set`: the override reaches the runner's scenarios (a dt of 0 fails validation)
"$AH" test "$SRC/paper_hybrid.lua" --set dt=0 -j 1 >"$TMP/t" 2>&1
if grep -qF -- "--set dt=0: dt = 0 s is not allowed" "$TMP/t"; then ok "test --set"
else bad "test --set: $(cat "$TMP/t")"; fi

exit $failed
