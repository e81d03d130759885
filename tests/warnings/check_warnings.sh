#!/bin/sh
# check_warnings.sh AIRHYBRID DIR SCENARIOS — the implausible-consumption warning (issue 13
# item 7) from `airhybrid run`, `airhybrid test` and airhybrid.run alike: on stderr, naming
# the scenario, the value (the summary's own, above the bound idling.lua derives) and the
# threshold; and no warning for the paper's conventional car.  Prints one line per check;
# exits 1 if any failed.
set -u
AH=$1
DIR=$2
SC=$3
TMP=${TMPDIR:-/tmp}/ah_check_warnings.$$
mkdir -p "$TMP" || exit 2
trap 'rm -rf "$TMP"' EXIT
failed=0
ok() { echo "ok    $1"; }
bad() { echo "FAIL  $1"; failed=1; }
has() { if grep -qxF -- "$3" "$2"; then ok "$1: $3"; else bad "$1: no line '$3' in:"; sed 's/^/      /' "$2" | head -20; fi; }
none() { if grep -qi "warning" "$2"; then bad "$1: a warning:"; sed 's/^/      /' "$2"; else ok "$1: no warning"; fi; }

"$AH" run "$DIR/idling.lua" --json >"$TMP/run.json" 2>"$TMP/run.err" || bad "run idling.lua failed"
l100=$(sed -n 's/^  "fuel_consumption_l_per_100km": \([^,]*\),\{0,1\}$/\1/p' "$TMP/run.json")
if awk -v x="$l100" 'BEGIN { exit !(x >= 800) }'; then ok "idling: $l100 L/100 km >= 800 (the bound)"
else bad "idling: $l100 L/100 km, expected >= 800"; fi
v=$(awk -v x="$l100" 'BEGIN { printf "%.4g", x }')
msg="a fuel consumption of $v L/100 km is not plausible for a car (above 100 L/100 km): check the units of the scenario's fields"
has "run" "$TMP/run.err" "airhybrid run: warning: $DIR/idling.lua: $msg"

"$AH" test "$DIR/idling.lua" >"$TMP/test.out" 2>"$TMP/test.err"; rc=$?
if [ $rc -eq 0 ]; then ok "test idling.lua passes"; else bad "test idling.lua: exit status $rc"; cat "$TMP/test.out"; fi
has "test" "$TMP/test.err" "airhybrid test: warning: $DIR/idling.lua (idling): $msg"
"$AH" test "$DIR/idling.lua" --no-fork >"$TMP/nf.out" 2>"$TMP/nf.err"
has "test --no-fork" "$TMP/nf.err" "airhybrid test: warning: $DIR/idling.lua (idling): $msg"

"$AH" lua "$DIR/_lua_run.lua" "$DIR" >"$TMP/lua.out" 2>"$TMP/lua.err" || { bad "_lua_run.lua failed"; cat "$TMP/lua.err"; }
has "airhybrid.run" "$TMP/lua.out" "lua_run: ok"
has "airhybrid.run" "$TMP/lua.err" "airhybrid.run: warning: idling: $msg"
if [ "$(grep -c warning "$TMP/lua.err")" -eq 1 ]; then ok "airhybrid.run: paper_conventional gives none"
else bad "airhybrid.run: more than the one warning:"; cat "$TMP/lua.err"; fi

# a normal run: 26 MJ over the NEDC's 11 km, about 8 L/100 km
"$AH" run "$SC/paper_conventional.lua" --json >/dev/null 2>"$TMP/conv.err"
none "run paper_conventional" "$TMP/conv.err"
"$AH" test "$SC/paper_conventional.lua" >/dev/null 2>"$TMP/convt.err"
none "test paper_conventional" "$TMP/convt.err"
exit $failed
