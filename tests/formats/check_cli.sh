#!/bin/sh
# check_cli.sh AIRHYBRID FORMATS_DIR — `airhybrid cycle-info --export` and reading back, and
# the samples through the program: for each format, the NEDC written by --export and read
# again has the NEDC's duration, distance and wheel energy (--json, to 1e-12 relative), and a
# scenario driven over a sample file (cycle = "ece15.vdri", ...) gives the same summary as
# over the original.
set -eu
bin=$1
dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "check_cli: $*" >&2; exit 1; }

fields() { # the three numbers of a cycle-info --json
    sed -n 's/^ *"\(duration_s\|distance_m\|traction_energy_J\)": \([^,]*\),*$/\1 \2/p' "$1"
}
same() { # same A B: the numbers of two files agree to 1e-12 relative
    fields "$1" >"$work/a"
    fields "$2" >"$work/b"
    [ "$(wc -l <"$work/a")" = 3 ] || fail "$1: $(cat "$1")"
    paste "$work/a" "$work/b" | awk -v A="$1" -v B="$2" '
        { d = $2 - $4; if (d < 0) d = -d; m = $4 < 0 ? -$4 : $4
          if ($1 != $3 || d > 1e-12 * m) { print A ": " $1 " " $2 " but " B ": " $4; bad = 1 } }
        END { exit bad }' || fail "the numbers differ"
}

"$bin" cycle-info nedc --json >"$work/nedc.json"
for f in airhybrid fastsim fastsim-legacy vecto sumo; do
    "$bin" cycle-info nedc --export "$f" "$work/nedc_$f.csv" >/dev/null
    "$bin" cycle-info "$work/nedc_$f.csv" --json >"$work/back_$f.json"
    same "$work/back_$f.json" "$work/nedc.json"
done

# a scenario over each sample: the summary is the original's
cat >"$work/_s.lua" <<'LUA'
local airhybrid = require "airhybrid"
local P = airhybrid.presets
return function(cycle)
    return { name = "formats", engine = P.engine(), tank = P.tank(), vehicle = P.vehicle(),
             cycle = cycle, strategy = airhybrid.strategies.paper_hybrid(), dt = 0.1 }
end
LUA
for s in ece15_grade.csv ece15_fastsim.csv ece15_fastsim_legacy.csv ece15.vdri ece15_sumo.txt; do
    cp "$dir/$s" "$work/"
    printf 'return dofile("_s.lua")("%s")\n' "$work/$s" >"$work/run_$s.lua"
    "$bin" run "$work/run_$s.lua" --json | grep -E '"(distance_m|fuel_energy_J|wheel_positive_energy_J)"' \
        >"$work/sum_$s" || fail "airhybrid run over $s failed"
done
for s in ece15_fastsim.csv ece15_fastsim_legacy.csv ece15.vdri ece15_sumo.txt; do
    # SI formats are read to the bit; km/h, % and degrees to an ulp, which may move the last
    # printed digit of a sum: compare to 1e-12 relative
    paste "$work/sum_ece15_grade.csv" "$work/sum_$s" | tr -d '",' | awk -v S="$s" '
        { d = $2 - $4; if (d < 0) d = -d; m = $2 < 0 ? -$2 : $2
          if ($1 != $3 || d > 1e-12 * m + 1e-300) { print S ": " $0; bad = 1 } }
        END { exit bad }' || fail "a run over $s differs from the run over the original"
done
echo "check_cli: export, read back and runs over the samples agree"
