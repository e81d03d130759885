#!/bin/bash
# check_sweep.sh AIRHYBRID SOURCE_DIR — `airhybrid sweep` (docs/studies.md): the rows are the
# same bytes for any -j, any sharding (merged) and any resume, also after a kill -9 of the
# sweep; the number of points and the study line come from the study, not the program's own
# output (36 = 6 x 3 x 2 levels of scenarios/studies/quick.lua); bad command lines and shard
# sets are refused with their messages; a merge of different studies is refused.
set -u
AH=$1
SRC=$2
STUDY=$SRC/scenarios/studies/quick.lua
TMP=${TMPDIR:-/tmp}/ah_check_sweep.$$
mkdir -p "$TMP" || exit 2
trap 'rm -rf "$TMP"' EXIT
cd "$TMP" || exit 2
failed=0
ok() { echo "ok    $1"; }
bad() { echo "FAIL  $1"; failed=1; }
same() { if cmp -s "$2" "$3"; then ok "$1"; else bad "$1: $2 and $3 differ"; diff "$2" "$3" | head -n 6; fi; }
# msg NAME WANT_RC TEXT CMD...: exit status and a fixed text on stderr
msg() {
    name=$1 want_rc=$2 want=$3
    shift 3
    "$@" >"$TMP/out" 2>&1
    rc=$?
    if [ $rc -ne "$want_rc" ]; then bad "$name: exit status $rc, expected $want_rc: $(head -c 300 "$TMP/out")"
    elif ! grep -qF -- "$want" "$TMP/out"; then bad "$name: no '$want' in: $(head -c 400 "$TMP/out")"
    else ok "$name"; fi
}

"$AH" sweep "$STUDY" -j 1 --out one.csv --quiet || bad "-j 1 ran with failures"
# the file: a study line, a header, 36 rows numbered 1..36 in order, every one ok
rows=$(grep -vc '^#' one.csv)
[ "$rows" = 37 ] && ok "36 rows and a header" || bad "$rows lines of header and rows, expected 37"
if awk -F, 'NR > 2 && $1 != NR - 2 { exit 1 }' one.csv; then ok "rows in id order"; else bad "rows out of order"; fi
[ "$(grep -c ',ok$' one.csv)" = 36 ] && ok "every point ok" || bad "not every point is ok"
head -n 1 one.csv | grep -qE '^# airhybrid sweep: study quick, 36 points, hash [0-9a-f]{16}$' &&
    ok "the study line" || bad "study line: $(head -n 1 one.csv)"
# the factors as the study wrote them: the 13th point is the third volume, first pressure, decel
# (the first factor varies slowest); its initial pressure is 0.8 x 1.5 MPa
sed -n 15p one.csv | grep -q '^13,paper_hybrid,0.09,1500000,1200000,decel,strategy,' &&
    ok "point 13's factors" || bad "point 13: $(sed -n 15p one.csv)"

"$AH" sweep "$STUDY" -j 2 --out two.csv --quiet
same "-j 2 = -j 1" one.csv two.csv
for k in 1 2 3; do "$AH" sweep "$STUDY" -j 2 --shard $k/3 --out shard$k.csv --quiet; done
"$AH" sweep --merge merged.csv shard2.csv shard3.csv shard1.csv 2>/dev/null
same "3 shards merged = one run" one.csv merged.csv
# resume after a partial last line (as a kill -9 leaves it)
head -c 2500 one.csv >cut.csv
"$AH" sweep "$STUDY" --resume --out cut.csv -j 2 --quiet
same "resume of a cut file = one run" one.csv cut.csv
"$AH" sweep "$STUDY" --resume --out cut.csv -j 2 --quiet
same "resume of a finished file changes nothing" one.csv cut.csv

# kill -9 during a longer sweep (dt 0.1 s), then --resume: the same file as an undisturbed run
"$AH" sweep "$STUDY" --set dt=0.1 -j 2 --out slow_ref.csv --quiet
"$AH" sweep "$STUDY" --set dt=0.1 -j 2 --out killed.csv --quiet &
pid=$!
for _ in $(seq 1 200); do
    n=$(grep -c ',ok$' killed.csv 2>/dev/null || true)
    [ "${n:-0}" -ge 4 ] && break
    sleep 0.05
done
kill -9 $pid 2>/dev/null
wait $pid 2>/dev/null
before=$(grep -c ',ok$' killed.csv)
if [ "$before" -ge 36 ]; then echo "note  the sweep ended before the kill; the resume is trivial"; fi
"$AH" sweep "$STUDY" --set dt=0.1 --resume -j 2 --out killed.csv --quiet
same "kill -9 at $before points, then resume = an undisturbed run" slow_ref.csv killed.csv
if cmp -s one.csv slow_ref.csv; then bad "--set dt=0.1 changed nothing"; else ok "--set reaches every point"; fi

# refused
msg "existing output" 2 "one.csv exists: --resume continues it" "$AH" sweep "$STUDY" --out one.csv
msg "shard 3/2" 2 "--shard 3/2 is not allowed: K/N with whole numbers 1 <= K <= N" \
    "$AH" sweep "$STUDY" --shard 3/2
msg "shard 0/0" 2 "--shard 0/0 is not allowed" "$AH" sweep "$STUDY" --shard 0/0
msg "merge, a shard missing" 2 "12 of the 36 points are missing, the first point 3 (shard 3/3, not given)" \
    "$AH" sweep --merge m2.csv shard1.csv shard2.csv
msg "merge, a shard twice" 2 "shard 1/3 is given twice" \
    "$AH" sweep --merge m3.csv shard1.csv shard1.csv shard2.csv shard3.csv
"$AH" sweep "$STUDY" --set dt=0.5 --shard 3/3 --out other3.csv --quiet
msg "merge of different studies" 2 "other3.csv is a shard of another study" \
    "$AH" sweep --merge m4.csv shard1.csv shard2.csv other3.csv
[ -e m2.csv ] || [ -e m3.csv ] || [ -e m4.csv ] && bad "a refused merge wrote its output" || ok "refused merges write nothing"
msg "resume of another study" 2 "was written by another study" \
    "$AH" sweep "$STUDY" --set dt=0.5 --resume --out one.csv
msg "no study" 2 "no study file given" "$AH" sweep
# issue 16: a factor path that names no field is refused with the study, naming the study file
# and the factor, before any point runs and before the output or the Slurm scripts exist (it
# was a message naming the base scenario, as if a point had failed)
sed -e "s|\"\.\./paper_hybrid\.lua\"|\"$SRC/scenarios/paper_hybrid.lua\"|" \
    -e 's|"tank\.volume"|"tank.volme"|g' "$STUDY" >volme.lua
msg "a factor that names no field" 2 \
    "airhybrid sweep: volme.lua: factors[1].path: unknown field 'tank.volme' in scenario paper_hybrid (did you mean 'tank.volume'?)" \
    "$AH" sweep volme.lua --out volme.csv
[ -e volme.csv ] && bad "the refused study wrote its output" || ok "the refused study wrote nothing"
msg "a factor that names no field, --slurm" 2 "volme.lua: factors[1].path: unknown field 'tank.volme'" \
    env PATH=/nonexistent "$AH" sweep volme.lua --slurm volme_slurm
[ -e volme_slurm ] && bad "the refused study wrote Slurm scripts" || ok "the refused study wrote no Slurm scripts"
# issue 16: a bad entry of the study's set, or a --set of the command line that cannot apply,
# failed all 36 points and wrote the CSV; now refused before any point runs, nothing written
sed -e "s|\"\.\./paper_hybrid\.lua\"|\"$SRC/scenarios/paper_hybrid.lua\"|" \
    -e 's|"dt=1"|"dt=x1"|' "$STUDY" >badset.lua
msg "a bad entry of the study's set" 2 \
    "airhybrid sweep: badset.lua: set[1]: 'dt=x1' cannot apply to scenario paper_hybrid: dt must be a number (s), not \"x1\"" \
    "$AH" sweep badset.lua --out badset.csv
[ -e badset.csv ] && bad "the refused set wrote its output" || ok "the refused set wrote nothing"
msg "a --set that cannot apply" 2 \
    "airhybrid sweep: --set dt=x1: cannot apply to scenario paper_hybrid of the study $STUDY: dt must be a number (s), not \"x1\"" \
    "$AH" sweep "$STUDY" --set dt=x1 --out badcli.csv
[ -e badcli.csv ] && bad "the refused --set wrote its output" || ok "the refused --set wrote nothing"
# --slurm with no sbatch on the PATH: --submit refused before anything is written
msg "--submit without sbatch" 2 "--submit needs Slurm's sbatch, which is not on the PATH" \
    env PATH=/nonexistent "$AH" sweep "$STUDY" --slurm slurm_dir --submit
[ -e slurm_dir ] && bad "--submit without sbatch wrote files" || ok "--submit without sbatch wrote nothing"
msg "--slurm without sbatch writes the scripts and says so" 0 "sbatch is not on the PATH here" \
    env PATH=/nonexistent "$AH" sweep "$STUDY" --slurm slurm_dir --shards 4
grep -q '^#SBATCH --array=1-4$' slurm_dir/sweep.sbatch && ok "the job array" || bad "no --array=1-4"
grep -q -- '--shard "$SLURM_ARRAY_TASK_ID/4"' slurm_dir/sweep.sbatch && ok "the shard of each task" ||
    bad "no --shard \$SLURM_ARRAY_TASK_ID/4"

# JSON and the report
"$AH" sweep "$STUDY" --resume --out one.csv --json one.json --report rep --quiet 2>/dev/null
grep -q '"id": 36,' one.json && grep -q '"braking": "friction",' one.json && ok "--json" ||
    bad "--json: no id 36 or braking friction"
for f in index.html heat_map.png pareto.svg main_effect_tank_volume.png; do
    [ -s "rep/$f" ] && ok "report: $f" || bad "report: no $f"
done

# names of the longest kind (63 bytes: AH_STUDY_NAME_MAX - 1): the heat map's title, three of
# them and a unit, is over the 200 bytes PLplot takes; it is fitted to the page (the report
# failed after every point ran: "the figure title is longer than 200 bytes")
L63a=$(printf 'a%.0s' $(seq 63)) L63b=$(printf 'b%.0s' $(seq 63)) L63c=$(printf 'c%.0s' $(seq 63))
cat >long_names.lua <<EOF
return {
    scenarios = { "$SRC/scenarios/paper_hybrid.lua" },
    set = { "dt=1", "allow_coarse_dt=true" },
    factors = {
        { path = "tank.volume", name = "$L63a", levels = { 0.05, 0.1 } },
        { path = "tank.max_pressure", name = "$L63b", levels = { 2.2e6, 2.5e6 } },
    },
    outputs = { { name = "$L63c", field = "fuel_energy_J" } },
    report = { heatmap = { x = "$L63a", y = "$L63b", output = "$L63c" } },
}
EOF
"$AH" sweep long_names.lua --out long.csv --report long_rep --quiet >long.out 2>&1
rc=$?
if [ $rc -eq 0 ] && [ -s long_rep/heat_map.png ]; then ok "63-byte names: the report and its heat map"
else bad "63-byte names: exit status $rc: $(head -c 300 long.out)"; fi
exit $failed
