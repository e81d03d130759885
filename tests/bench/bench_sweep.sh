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
t=$(wall "$AH" sweep "$D/overhead.lua" -j 1 --out "$T/o1.csv" --quiet)
printf "per point, one-step scenario, -j 1:   %.3f ms (%d points in %.2f s)\n" \
    "$(echo "$t * 1000 / $n" | bc -l)" $n "$t"
# CPU time (user + sys of the sweep and its workers): what a loaded machine does not stretch
TIMEFORMAT='%U %S'
cpu=$( { time "$AH" sweep "$D/overhead.lua" -j 1 --out - --quiet >/dev/null 2>&1; } 2>&1 )
printf "per point, one-step scenario, -j 1:   %.3f ms of CPU\n" \
    "$(echo "(${cpu% *} + ${cpu#* }) * 1000 / $n" | bc -l)"
r=$(wall "$AH" run "$D/tiny_scenario.lua" --no-correct)
printf "the same scenario as a process (run): %.3f ms\n" "$(echo "$r * 1000" | bc -l)"
for dt in 1 0.1; do
    set_dt=(--set dt=$dt --set allow_coarse_dt=true)
    t1=$(wall "$AH" sweep "$D/nedc.lua" "${set_dt[@]}" -j 1 --out "$T/n1_$dt.csv" --quiet)
    t2=$(wall "$AH" sweep "$D/nedc.lua" "${set_dt[@]}" -j 2 --out "$T/n2_$dt.csv" --quiet)
    cmp -s "$T/n1_$dt.csv" "$T/n2_$dt.csv" || echo "the -j 1 and -j 2 files differ!"
    printf "NEDC dt %-4s s: -j 1 %6.1f points/s, -j 2 %6.1f points/s, ratio %.2f\n" "$dt" \
        "$(echo "40 / $t1" | bc -l)" "$(echo "40 / $t2" | bc -l)" "$(echo "$t1 / $t2" | bc -l)"
done
