#!/bin/sh
# Logged signals in `airhybrid run --csv` (docs/scripting.md, "Logged signals"): the columns
# after the built-in ones are the strategy's names in sorted order; each row's values are those
# its step logged (signals_series.lua logs step_end = s.t + s.dt, so it equals time_s, and
# k = the step); a step that logged no value has an empty field; a strategy that logs nothing
# writes the built-in header alone.
# usage: check_csv.sh AIRHYBRID DIR
set -u
bin=$1
dir=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
ok() { echo "ok    $1"; }
bad() { echo "FAIL  $1"; fail=1; }

"$bin" run "$dir/signals_series.lua" --csv "$tmp/s.csv" >/dev/null 2>"$tmp/err" || bad "the run failed: $(cat "$tmp/err")"
head -n 1 "$tmp/s.csv" | grep -q ',tank_exergy_rate_W,k,sometimes,step_end$' &&
    ok "the header ends with the signals, sorted: k,sometimes,step_end" ||
    bad "header: $(head -n 1 "$tmp/s.csv" | tr ',' '\n' | tail -n 4 | tr '\n' ' ')"
# a row at t = 0 (the initial state, before any decision) has its signal fields empty
n=$(awk -F, 'NR > 1 && $1 != 0' "$tmp/s.csv" | wc -l)
[ "$n" -eq 60 ] && ok "60 step rows" || bad "$n step rows, not 60"
awk -F, 'NR > 1 && $1 == 0 && ($NF != "" || $(NF - 1) != "" || $(NF - 2) != "") { exit 1 }' \
    "$tmp/s.csv" && ok "a row at t = 0, if any, has no logged values" || bad "values at t = 0"
# every step row: step_end (last field) = time_s (first), k = the step (time_s / 0.5 - 1);
# sometimes empty at odd steps >= 10
awk -F, 'NR > 1 && $1 != 0 {
    k = int($1 / 0.5 + 0.5) - 1
    if ($NF != $1 || $(NF - 2) != k) { print "row " NR ": " $1 " " $(NF - 2) " " $NF; exit 1 }
    want = (k < 10 || k % 2 == 0) ? -k : ""
    if ($(NF - 1) != want "") { print "row " NR ": sometimes = [" $(NF - 1) "]"; exit 1 }
}' "$tmp/s.csv" >"$tmp/awk" && ok "each row holds its step's values, empty where none was logged" ||
    bad "$(cat "$tmp/awk")"
# a strategy without signals: the header of before (no extra column)
"$bin" run "$dir/../bad/cases/_base.lua" --csv "$tmp/b.csv" >/dev/null 2>&1
head -n 1 "$tmp/b.csv" | grep -q ',tank_exergy_rate_W$' && ok "no signals: the built-in header" ||
    bad "no-signal header: $(head -n 1 "$tmp/b.csv" | tr ',' '\n' | tail -n 2 | tr '\n' ' ')"
# the run report: the signals in its timeseries.csv and the figure signals.png (only for a
# strategy that logs some)
"$bin" run "$dir/signals_series.lua" --report "$tmp/rep" >/dev/null 2>"$tmp/err" || bad "report: $(cat "$tmp/err")"
head -n 1 "$tmp/rep/timeseries.csv" | grep -q ',k,sometimes,step_end$' &&
    ok "the report's timeseries.csv has the signals" || bad "the report's CSV has no signal columns"
[ -s "$tmp/rep/signals.png" ] && [ -s "$tmp/rep/signals.svg" ] && grep -q 'signals.png' "$tmp/rep/report.html" &&
    ok "the report has signals.png and shows it" || bad "no signals figure: $(ls "$tmp/rep" | tr '\n' ' ')"
"$bin" run "$dir/../bad/cases/_base.lua" --report "$tmp/rep2" >/dev/null 2>&1
[ -e "$tmp/rep2/report.html" ] && [ ! -e "$tmp/rep2/signals.png" ] &&
    ok "no signals: no signals figure" || bad "a report without signals: $(ls "$tmp/rep2" | tr '\n' ' ')"
exit $fail
