#!/bin/bash
# check_optimum.sh AIRHYBRID SOURCE_DIR — "optimum" points of `airhybrid sweep` (docs/studies.md):
# tests/study/optimum.lua runs the paper's rules and the DP optimum on 2 x 2 tank designs.
# What must hold, whatever the numbers:
# - the DP's fuel is at most the rules' on every design point: the programme minimises over
#   all mode and gear sequences of its grid, the rules' among them, up to the grid's
#   interpolation error, which docs/model.md section 9 bounds by the prediction-replay
#   difference (0.01-0.3 %): so fuel(optimum) <= corrected fuel(rules) x 1.003, and the
#   optimum's own |replay - prediction| <= 0.3 %;
# - the optimum meets its end constraint (charge-sustaining: the tank ends at least at its
#   initial 2 MPa, scenarios/paper_hybrid.lua's tank.pressure), where the rules need not;
# - the optimum of a point is the one `airhybrid optimize` gives with the same overrides;
# - the rows are the same bytes for -j 1, -j 2 and two shards merged.
set -u
AH=$1
SRC=$2
STUDY=$SRC/tests/study/optimum.lua
TMP=${TMPDIR:-/tmp}/ah_check_optimum.$$
mkdir -p "$TMP" || exit 2
trap 'rm -rf "$TMP"' EXIT
cd "$TMP" || exit 2
failed=0
ok() { echo "ok    $1"; }
bad() { echo "FAIL  $1"; failed=1; }
same() { if cmp -s "$2" "$3"; then ok "$1"; else bad "$1: $2 and $3 differ"; diff "$2" "$3" | head -n 6; fi; }

"$AH" sweep "$STUDY" -j 1 --out one.csv --quiet || bad "-j 1: exit status $?"
[ "$(grep -vc '^#' one.csv)" = 9 ] && ok "8 rows and a header" || bad "$(grep -vc '^#' one.csv) lines"
[ "$(grep -c ',ok$' one.csv)" = 8 ] && ok "every point ok" || bad "not every point ok: $(grep -v ',ok$' one.csv | tail -n +3 | head -n 2)"
want='id,scenario,tank.volume,tank.max_pressure,run,fuel_energy_J,corrected_fuel_energy_J,'
want+='tank_final_pressure_Pa,charge_balance,optimum.predicted_fuel_energy_J,'
want+='optimum.replay_difference,status'
[ "$(sed -n 2p one.csv)" = "$want" ] && ok "the header" || bad "header: $(sed -n 2p one.csv)"
# the run varies fastest: odd ids the strategy, even ids the optimum of the same design
awk -F, 'NR > 2 && $5 != (($1 % 2) ? "strategy" : "optimum") { exit 1 }' one.csv &&
    ok "strategy and optimum rows alternate" || bad "the run column: $(cut -d, -f1,5 one.csv | tr '\n' ' ')"
awk -F, 'NR > 2 { if ($5 == "strategy") { rf = $7; v = $3; p = $4; next }
                  if (!($6 <= rf * 1.003)) { print "optimum " $6 " J > rules " rf " J at " v " m^3, " p " Pa"; bad = 1 } }
         END { exit bad }' one.csv && ok "fuel(optimum) <= corrected fuel(rules) x 1.003 on every design" ||
    bad "the optimum burns more than the rules"
awk -F, 'NR > 2 && $5 == "optimum" {
             d = $11 < 0 ? -$11 : $11
             if ($10 == "" || d > 0.003) { print "replay difference " $11 " at id " $1; bad = 1 }
             if (!($8 >= 2e6)) { print "end pressure " $8 " Pa < 2e6 at id " $1; bad = 1 } }
         NR > 2 && $5 == "strategy" && ($10 != "" || $11 != "") { print "optimum fields on strategy id " $1; bad = 1 }
         END { exit bad }' one.csv && ok "the optimum's end constraint and its prediction within 0.3 %" ||
    bad "optimum rows"
# the J1711 correction: a charge-sustaining run (|balance| <= 1 %) is its own correction
awk -F, 'NR > 2 && $9 >= -0.01 && $9 <= 0.01 && $7 != $6 { exit 1 }' one.csv &&
    ok "corrected fuel = fuel when charge-sustaining" || bad "corrected fuel of a charge-sustaining run"
# the sixth point (0.1 m^3, 2 MPa) as `airhybrid optimize` computes it: the same replayed fuel
"$AH" optimize "$SRC/scenarios/paper_hybrid.lua" --set dt=1 --set allow_coarse_dt=true \
    --set tank.volume=0.1 --set tank.max_pressure=2000000 --grid 101 --json > opt.json
fuel=$(sed -n 's/^ *"replay_fuel_energy_J": *\([^,]*\),*$/\1/p' opt.json)
row=$(awk -F, '$1 == 6 { print $6 }' one.csv)
awk -v a="$fuel" -v b="$row" 'BEGIN { exit !(a != "" && a == b + 0) }' &&
    ok "point 6 = airhybrid optimize with the same overrides ($row J)" || bad "point 6: $row J, optimize: $fuel J"
# the replay ends charge-sustaining, so its corrected fuel is its fuel (it was null in optimize)
cor=$(sed -n 's/^ *"corrected_fuel_energy_J": *\([^,]*\),*$/\1/p' opt.json)
awk -v a="$cor" -v b="$row" 'BEGIN { exit !(a != "null" && a != "" && a == b + 0) }' &&
    ok "optimize --json: the replay's corrected fuel = its fuel" || bad "optimize --json: corrected $cor, fuel $row"

# the optimum's report: its exergy figure needs the run's dead state (it was NaN, and the
# report refused to draw: "series 0 ("exergy"): y[0] is -nan")
if "$AH" optimize "$SRC/scenarios/paper_hybrid.lua" --set dt=1 --set allow_coarse_dt=true \
    --grid 51 --report optrep > /dev/null 2> optrep.err && [ -s optrep/report.html ] &&
    [ -s optrep/tank_state.png ]; then ok "optimize --report writes the report"
else bad "optimize --report: $(cat optrep.err)"; fi

"$AH" sweep "$STUDY" -j 2 --out two.csv --quiet
same "-j 2 = -j 1" one.csv two.csv
for k in 1 2; do "$AH" sweep "$STUDY" -j 1 --shard $k/2 --out shard$k.csv --quiet; done
"$AH" sweep --merge merged.csv shard2.csv shard1.csv 2>/dev/null
same "2 shards merged = one run" one.csv merged.csv
exit $failed
