#!/bin/sh
# check_correction.sh AIRHYBRID DIR — `airhybrid test` and the SAE J1711 correction (issue 13):
# the fixtures in DIR pass (their bounds are derived in _cars.lua); the corrected fuel energy
# a test sees is the one `airhybrid run --json` gives, byte for byte, and the least-squares
# line through the three runs' (tank energy change, fuel energy), computed here with awk,
# read at zero change; the reruns are made only where something reads the figure (each load
# of a fixture prints one line).  Prints one line per check; exits 1 if any failed.
set -u
AH=$1
cd "$2" || exit 2
TMP=${TMPDIR:-/tmp}/ah_check_correction.$$
mkdir -p "$TMP" || exit 2
trap 'rm -rf "$TMP"' EXIT
failed=0
ok() { echo "ok    $1"; }
bad() { echo "FAIL  $1"; failed=1; }
has() { if grep -qxF -- "$3" "$2"; then ok "$1: $3"; else bad "$1: no line '$3' in:"; sed 's/^/      /' "$2" | head -40; fi; }
# loads NAME FILE TEXT N: TEXT is printed N times in FILE
# field NAME FILE: a top-level number of `run --json`'s summary (one field a line, jansson)
field() { sed -n "s/^  \"$1\": \([^,]*\),\{0,1\}\$/\1/p" "$2"; }
loads() { n=$(grep -cxF -- "$3" "$2"); if [ "$n" -eq "$4" ]; then ok "$1: $4 load(s)"; else bad "$1: $n loads, expected $4"; fi; }

"$AH" test . -j 2 >"$TMP/out" 2>&1; rc=$?
if [ $rc -eq 0 ]; then ok "the fixtures pass"; else bad "the fixtures: exit status $rc"; cat "$TMP/out"; fi
has "fixtures" "$TMP/out" "6 scenarios, 0 skipped"
has "fixtures" "$TMP/out" "16 passed, 0 failed"
# the run and the correction's two reruns where the figure is read, one load where it is not
loads "read by a check function" "$TMP/out" "    | loaded late.lua" 3
loads "read by another file's compare" "$TMP/out" "    | loaded plain.lua" 3
loads "read by nothing" "$TMP/out" "    | loaded uncorrected.lua" 1

# the figure the test printed (%.17g) against `run --json` (jansson writes 17 digits)
seen=$(sed -n 's/^    | corrected_fuel_energy_J //p' "$TMP/out")
"$AH" run identity.lua --json >"$TMP/run.json" 2>"$TMP/run.err" || bad "run identity.lua failed"
want=$(field corrected_fuel_energy_J "$TMP/run.json")
if [ -n "$seen" ] && awk -v a="$seen" -v b="$want" 'BEGIN { exit !(a + 0 == b + 0) }'; then
    ok "the test's figure is run --json's: $seen"
else
    bad "the test saw '$seen', run --json gives '$want'"
fi
# the fit itself: the runs from 1.0, 1.1 and 0.9 MPa (0.1 MPa above and below, both within
# the tank's [0.2, 2.512] MPa), F = a + b N by least squares, read at N = 0
for p in 1.0e6 1.1e6 0.9e6; do
    "$AH" run identity.lua --json --no-correct --set tank.pressure=$p >"$TMP/p.json"
    echo "$(field tank_energy_change_J "$TMP/p.json") $(field fuel_energy_J "$TMP/p.json")"
done >"$TMP/nf"
fit=$(awk '{ N[NR] = $1; F[NR] = $2; mn += $1 / 3; mf += $2 / 3 }
    END { for (i = 1; i <= 3; i++) { sxx += (N[i] - mn) ^ 2; sxy += (N[i] - mn) * (F[i] - mf) }
          printf "%.17g", mf - sxy / sxx * mn }' "$TMP/nf")
# awk's doubles, summed in the same order: the same to rounding (1e-9 relative is far wider)
if awk -v a="$want" -v b="$fit" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 1e-9 * b) }'
then ok "run --json's figure is the fit through the three runs: $fit"
else bad "run --json gives $want, the fit of the three runs is $fit"; cat "$TMP/nf"; fi
exit $failed
