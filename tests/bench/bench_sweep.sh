#!/bin/bash
# bench_sweep.sh AIRHYBRID — the benchmark of `airhybrid sweep` (not a test; docs/studies.md,
# "Speed"): the per-point overhead beyond the simulation (1000 points of a one-step scenario,
# -j 1: everything a point costs there is overhead, against `airhybrid run` of the same
# scenario as a process), the -j 2 / -j 1 ratio, and points per second for the NEDC at dt 1 s
# and 0.1 s.  Run on an idle machine; the figures are wall times.
set -euo pipefail
AH=$(realpath "$1")
D=$(cd "$(dirname "$0")/sweep" && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
wall() { local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null 2>&1 || true; t1=$(date +%s.%N); echo "$t1 - $t0" | bc -l; }
n=1000
# verdict VALUE OP TARGET: "met" or "MISSED" (bc: 1 when the comparison holds)
verdict() { if [ "$(echo "$1 $2 $3" | bc -l)" = 1 ]; then echo "met"; else echo "MISSED"; fi; }
t=$(wall "$AH" sweep "$D/overhead.lua" -j 1 --out "$T/o1.csv" --quiet)
ms=$(echo "$t * 1000 / $n" | bc -l)
printf "per point, one-step scenario, -j 1, wall:  %.3f ms (%d points in %.2f s; target <= 1 ms: %s)\n" \
    "$ms" $n "$t" "$(verdict "$ms" "<=" 1)"
# CPU time (user + sys of the sweep and its workers): what a loaded machine does not stretch
TIMEFORMAT='%U %S'
cpu=$( { time "$AH" sweep "$D/overhead.lua" -j 1 --out - --quiet >/dev/null 2>&1; } 2>&1 )
cms=$(echo "(${cpu% *} + ${cpu#* }) * 1000 / $n" | bc -l)
printf "per point, one-step scenario, -j 1, CPU:   %.3f ms (target <= 1 ms: %s)\n" "$cms" \
    "$(verdict "$cms" "<=" 1)"
r=$(wall "$AH" run "$D/tiny_scenario.lua" --no-correct)
printf "the same scenario as a process (run):      %.3f ms (what a shell loop pays per point)\n" \
    "$(echo "$r * 1000" | bc -l)"
# the points: 400 at dt 1 s and at dt 0.1 s (sweep/nedc_many.lua), so that each sweep lasts
# well over the fixed start of some 10-25 ms (0.35 s and 2.4 s of CPU at -j 1 since issue 18;
# 40 points at dt 0.1 s, 0.26 s, gave 1.70-1.78 where 400 give 1.95: the start, not the
# workers)
for dt in 1 0.1; do
    study=nedc_many.lua np=400
    set_dt=(--set dt=$dt --set allow_coarse_dt=true)
    t1=$(wall "$AH" sweep "$D/$study" "${set_dt[@]}" -j 1 --out "$T/n1_$dt.csv" --quiet)
    t2=$(wall "$AH" sweep "$D/$study" "${set_dt[@]}" -j 2 --out "$T/n2_$dt.csv" --quiet)
    cmp -s "$T/n1_$dt.csv" "$T/n2_$dt.csv" || echo "the -j 1 and -j 2 files differ!"
    ratio=$(echo "$t1 / $t2" | bc -l)
    printf "NEDC dt %-4s s, %3d points: -j 1 %6.1f points/s, -j 2 %6.1f points/s, ratio %.2f (target >= 1.8 on 2 idle cores: %s)\n" \
        "$dt" "$np" "$(echo "$np / $t1" | bc -l)" "$(echo "$np / $t2" | bc -l)" "$ratio" \
        "$(verdict "$ratio" ">=" 1.8)"
done
echo "(wall times: on a loaded machine the -j 2 ratio and the wall overhead are not meaningful)"
