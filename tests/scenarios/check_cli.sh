#!/usr/bin/env bash
# check_cli.sh AIRHYBRID SOURCE_DIR — the command line as a user meets it (registered with
# ctest): --version and bare `airhybrid`; write errors on standard output (a full disk,
# /dev/full) fail every command with a message; relative --cycles DIR is relative to the
# working directory; `run` of a file that holds a list of scenarios says what it holds; a
# scenario that does not load is a FAIL of `airhybrid test` with its file:line.  Each check
# names the defect it guards against.  Prints one line per check; exits 1 if any failed.
set -u
AH=$1
SRC=$2
TMP=$(mktemp -d "${TMPDIR:-/tmp}/ah_check_cli.XXXXXX") || exit 2
trap 'rm -rf "$TMP"' EXIT
failed=0
ok() { echo "ok    $1"; }
bad() { echo "FAIL  $1"; failed=1; }
expect_rc() { if [ "$3" -eq "$2" ]; then ok "$1: exit status $2"; else bad "$1: exit status $3, expected $2"; fi; }
has() { if grep -qF -- "$3" "$2"; then ok "$1: '$3'"; else bad "$1: no '$3' in:"; sed 's/^/      /' "$2" | head -20; fi; }
lacks() { if grep -qF -- "$3" "$2"; then bad "$1: '$3' should not appear"; else ok "$1: no '$3'"; fi; }
short=$SRC/tests/scenarios/runner/pass_all_forms.lua

# ---- --version: the version and the git revision (issue: only "0.1.0")
"$AH" --version >"$TMP/v" 2>&1; expect_rc "--version" 0 $?
if grep -qE '^airhybrid [0-9]+\.[0-9]+\.[0-9]+ \(git [0-9a-f]{7,}(-dirty)?|^airhybrid [0-9]+\.[0-9]+\.[0-9]+ \(git unknown\)' "$TMP/v"
then ok "--version: version and revision"; else bad "--version: $(cat "$TMP/v")"; fi

# ---- bare airhybrid: the short usage, no run, no ./report/ (issue: it ran the comparison and
# wrote ./report/ into the working directory)
mkdir "$TMP/bare"
(cd "$TMP/bare" && "$AH" >"$TMP/bare.out" 2>&1); expect_rc "bare airhybrid" 2 $?
has "bare airhybrid" "$TMP/bare.out" "usage: airhybrid COMMAND [options]"
has "bare airhybrid" "$TMP/bare.out" "\`airhybrid run\` runs the paper's comparison."
if [ -e "$TMP/bare/report" ]; then bad "bare airhybrid wrote ./report"; else ok "bare airhybrid: no ./report"; fi
"$AH" --help >"$TMP/help" 2>&1
lacks "--help lists no engine option" "$TMP/help" "--displacement"

# ---- write errors on standard output (issue: exit 0 with stdout on a full disk)
if [ -w /dev/full ]; then
    "$AH" run "$short" --no-correct >/dev/full 2>"$TMP/e1"; expect_rc "run table into /dev/full" 1 $?
    has "run table into /dev/full" "$TMP/e1" "airhybrid run: cannot write the output: No space left on device"
    "$AH" cycle-info nedc >/dev/full 2>"$TMP/e2"; expect_rc "cycle-info into /dev/full" 1 $?
    has "cycle-info into /dev/full" "$TMP/e2" "airhybrid cycle-info: cannot write the output"
    echo 'print("hello")' >"$TMP/p.lua"
    "$AH" lua "$TMP/p.lua" >/dev/full 2>"$TMP/e3"; expect_rc "lua print into /dev/full" 1 $?
    has "lua print into /dev/full" "$TMP/e3" "airhybrid lua: cannot write the output"
    "$AH" test "$short" >/dev/full 2>"$TMP/e4"; expect_rc "test into /dev/full" 1 $?
    has "test into /dev/full" "$TMP/e4" "airhybrid test: cannot write the output"
    "$AH" --version >/dev/full 2>"$TMP/e5"; expect_rc "--version into /dev/full" 1 $?
fi

# ---- relative --cycles DIR: relative to the working directory (issue: resolved against the
# library's lua/airhybrid/, a Lua traceback from cycle-info, 34 failures from test)
mkdir -p "$TMP/work/data" "$TMP/work/s"
printf 'time_s,speed_kmh\n0,0\n10,36\n20,36\n30,0\n' >"$TMP/work/data/mini.csv"
(cd "$TMP/work" && "$AH" cycle-info mini --cycles data --json >"$TMP/ci" 2>&1); expect_rc "cycle-info --cycles data" 0 $?
has "cycle-info --cycles data" "$TMP/ci" '"duration_s": 30'
cat >"$TMP/work/s/mini.lua" <<'LUA'
local airhybrid = require "airhybrid"
local P = airhybrid.presets
return { name = "mini", engine = P.conventional_engine(), vehicle = P.vehicle(), cycle = "mini",
         strategy = airhybrid.strategies.paper_conventional(), dt = 0.1,
         expect = { duration_s = { 30, abs = 1e-9 } } }
LUA
(cd "$TMP/work" && "$AH" test s --cycles data >"$TMP/t" 2>&1); expect_rc "test --cycles data" 0 $?
has "test --cycles data" "$TMP/t" "1 passed, 0 failed"
(cd "$TMP/work" && AH_CYCLES_DIR=data "$AH" test s >"$TMP/t2" 2>&1); expect_rc "test, AH_CYCLES_DIR=data" 0 $?

# ---- run of a file of many scenarios runs each (it said "engine is missing", then only what
# the file holds): one table per scenario in file order, --json an array of the summaries,
# and each summary that of the same scenario run from a file of its own
L=$TMP/list
mkdir -p "$L"
cp "$SRC/tests/scenarios/runner/pass_list.lua" "$SRC/tests/scenarios/runner/_short.lua" "$L/"
"$AH" run "$L/pass_list.lua" >"$TMP/l" 2>&1; expect_rc "run a list" 0 $?
if [ "$(grep '^Energy balance: ' "$TMP/l" | tr '\n' ' ')" = "Energy balance: list_a Energy balance: list_b " ]
then ok "run a list: one table per scenario, in file order"; else bad "run a list: the tables"; sed 's/^/      /' "$TMP/l" | head; fi
"$AH" run "$L/pass_list.lua" --json >"$TMP/lj" 2>"$TMP/lj.err"; expect_rc "run a list --json" 0 $?
printf 'return dofile("pass_list.lua")[2]\n' >"$L/second.lua"
"$AH" run "$L/second.lua" --json >"$TMP/l2" 2>&1; expect_rc "run one of a list" 0 $?
if python3 - "$TMP/lj" "$TMP/l2" <<'PY'
import json, sys
a = json.load(open(sys.argv[1]))
one = json.load(open(sys.argv[2]))
assert isinstance(a, list) and [s["scenario"] for s in a] == ["list_a", "list_b"], a
assert a[0]["has_tank"] is False and a[1]["has_tank"] is True
assert a[1] == one, "entry 2 differs from the same scenario in a file of its own"
PY
then ok "run a list --json: an array in file order, entry 2 = the scenario from its own file"
else bad "run a list --json"; fi
"$AH" run "$L/pass_list.lua" --csv "$TMP/l.csv" >"$TMP/lc" 2>&1; expect_rc "run a list --csv" 2 $?
has "run a list --csv" "$TMP/lc" "airhybrid run: --csv writes the output of one scenario, and $L/pass_list.lua holds a list of 2; give the scenario you want a file of its own beside the list, holding \`return dofile(\"pass_list.lua\")[K]\` for the K-th, and run that, or run the list without --csv"
[ -e "$TMP/l.csv" ] && bad "run a list --csv: a file was written" || ok "run a list --csv: nothing written"
# a list's entries are a report's runs (up to 8: a comparison), one time series each
"$AH" run "$L/pass_list.lua" --report "$TMP/lr" >"$TMP/lrep" 2>&1; expect_rc "run a list --report" 0 $?
if [ -s "$TMP/lr/timeseries_list_a.csv" ] && [ -s "$TMP/lr/timeseries_list_b.csv" ] && [ -s "$TMP/lr/modes.png" ]
then ok "run a list --report: one report of both entries"; else bad "run a list --report: $(ls "$TMP/lr" 2>&1 | tr '\n' ' ')"; fi
printf 'local l = dofile("pass_list.lua")\nlocal out = {}\nfor i = 1, 9 do out[i] = l[1 + i %% 2] end\nreturn out\n' >"$L/nine.lua"
"$AH" run "$L/nine.lua" --report "$TMP/l9" >"$TMP/l9.out" 2>&1; expect_rc "run a list of 9 --report" 2 $?
has "run a list of 9 --report" "$TMP/l9.out" "airhybrid run: --report compares up to 8 runs, and $L/nine.lua holds a list of 9 (with the other scenarios, 9)"
[ -e "$TMP/l9" ] && bad "run a list of 9 --report: a report was written" || ok "run a list of 9 --report: nothing written"
# a directory is a suite (as `airhybrid test DIR` finds it, '_' files skipped): its scenarios
# in path order, side by side when three or more, and one report of them (issue 13.6: N runs
# compared "from a list of scenarios or a suite"; a directory was "cannot read")
S3=$TMP/suite3
mkdir -p "$S3/sub"
cp "$SRC/tests/scenarios/runner/_short.lua" "$S3/"
cp "$SRC/tests/scenarios/runner/_short.lua" "$S3/sub/"
printf 'return dofile("_short.lua").conventional("suite_a")\n' >"$S3/a.lua"
printf 'return dofile("_short.lua").hybrid("suite_c")\n' >"$S3/sub/c.lua"
printf 'return dofile("_short.lua").conventional("suite_b")\n' >"$S3/b.lua"
"$AH" run "$S3" --no-correct --report "$TMP/s3r" >"$TMP/s3" 2>&1; expect_rc "run a suite" 0 $?
if [ "$(grep '^Energy balance: ' "$TMP/s3" | tr '\n' ' ')" = "Energy balance: suite_a Energy balance: suite_b Energy balance: suite_c " ]
then ok "run a suite: one table per scenario, in path order"; else bad "run a suite: the tables"; sed 's/^/      /' "$TMP/s3" | head; fi
has "run a suite" "$TMP/s3" "The 3 runs side by side (savings against the first)"
has "run a suite" "$TMP/s3" "Fuel saving of suite_b against suite_a: 0.00 %"
if [ -s "$TMP/s3r/timeseries_suite_a.csv" ] && [ -s "$TMP/s3r/timeseries_suite_c.csv" ] && [ -s "$TMP/s3r/efficiency_map_suite_b.png" ]
then ok "run a suite --report: one report of the three"; else bad "run a suite --report: $(ls "$TMP/s3r" 2>&1 | tr '\n' ' ')"; fi
# a name whose label cut (22 characters in the mode strip's legend of three runs or more)
# falls inside a two-byte character: the cut is on a character boundary, marked with an
# ellipsis (it cut a byte of the u-umlaut, and the whole report failed: "the label is not
# valid UTF-8")
U3=$TMP/suite_utf8
mkdir -p "$U3"
cp "$SRC/tests/scenarios/runner/_short.lua" "$U3/"
printf 'return dofile("_short.lua").conventional("suite_a")\n' >"$U3/a.lua"
printf 'return dofile("_short.lua").conventional("suite_b")\n' >"$U3/b.lua"
printf 'return dofile("_short.lua").hybrid("suite_xxxxxxxxxxxxxxx\303\274_long")\n' >"$U3/c.lua"
"$AH" run "$U3" --no-correct --report "$TMP/u3r" >"$TMP/u3" 2>&1; expect_rc "run three with a UTF-8 name --report" 0 $?
lacks "run three with a UTF-8 name --report" "$TMP/u3" "not valid UTF-8"
has "run three with a UTF-8 name --report: the name whole in a caption" "$TMP/u3r/report.html" "Time spent by suite_xxxxxxxxxxxxxxx$(printf '\303\274')_long in each cell"
"$AH" run "$S3" --no-correct --json >"$TMP/s3.json" 2>/dev/null
if python3 - "$TMP/s3.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
f = [s["fuel_energy_J"] for s in d["scenarios"]]
assert [s["scenario"] for s in d["scenarios"]] == ["suite_a", "suite_b", "suite_c"]
assert d["fuel_saving_vs_first"] == [(f[0] - x) / f[0] for x in f], d["fuel_saving_vs_first"]
PY
then ok "run a suite --json: the savings against the first, (E_1 - E_k) / E_1"
else bad "run a suite --json"; fi
mkdir -p "$TMP/nosuite"
"$AH" run "$TMP/nosuite" >"$TMP/ns" 2>&1; expect_rc "run an empty directory" 2 $?
has "run an empty directory" "$TMP/ns" "airhybrid run: the directory $TMP/nosuite holds no scenario (*.lua)"
# a failing entry is named by its place in the list; the others still run
printf 'local l = dofile("pass_list.lua")\nl[2].dt = -1\nreturn l\n' >"$L/bad_second.lua"
"$AH" run "$L/bad_second.lua" >"$TMP/lb" 2>&1; expect_rc "run a list, one bad" 1 $?
has "run a list, one bad" "$TMP/lb" "airhybrid run: $L/bad_second.lua, scenario 2 of 2: "
has "run a list, one bad" "$TMP/lb" "dt = -1 s is not allowed"

# ---- a cycle file is relative to the file that names it (it was relative to the working
# directory, then to the top scenario): a base in a subdirectory, loaded with dofile, names
# trip.csv beside itself; three trip.csv of different lengths tell which one was read
R=$TMP/rel
mkdir -p "$R/top/sub" "$R/cwd"
printf 'time_s,speed_kmh\n0,0\n10,20\n20,0\n' >"$R/top/sub/trip.csv"   # 20 s: the base's
printf 'time_s,speed_kmh\n0,0\n15,20\n30,0\n' >"$R/top/trip.csv"       # 30 s: the top's
printf 'time_s,speed_kmh\n0,0\n20,20\n40,0\n' >"$R/cwd/trip.csv"       # 40 s: the cwd's
cat >"$R/top/sub/base.lua" <<'LUA'
local airhybrid = require "airhybrid"
local P = airhybrid.presets
return { name = "rel", engine = P.conventional_engine(), vehicle = P.vehicle(), cycle = "trip.csv",
         strategy = airhybrid.strategies.paper_conventional(), dt = 0.1 }
LUA
printf 'return dofile("sub/base.lua")\n' >"$R/top/via_base.lua"
printf 'local s = dofile("sub/base.lua")\ns.cycle = "trip.csv"\nreturn s\n' >"$R/top/own.lua"
cat >"$R/top/sub/base_csv.lua" <<'LUA'
local s = dofile("base.lua")
s.cycle = require("airhybrid").cycles.csv("trip.csv")
return s
LUA
printf 'return dofile("sub/base_csv.lua")\n' >"$R/top/via_csv.lua"
printf 'return { dofile("sub/base.lua") }\n' >"$R/top/list.lua"
for c in via_base:20 own:30 via_csv:20 list:20; do
    f=${c%%:*} want=${c##*:}
    got=$(cd "$R/cwd" && "$AH" run "../top/$f.lua" --json 2>"$TMP/rel.err" |
          python3 -c 'import json,sys; j=json.load(sys.stdin); j=j[0] if isinstance(j,list) else j; print(round(j["duration_s"]))' 2>/dev/null)
    if [ "$got" = "$want" ]; then ok "cycle path: $f.lua reads the $want s trip.csv"
    else bad "cycle path: $f.lua read a cycle of '$got' s, not the $want s one: $(head -c 300 "$TMP/rel.err")"; fi
done

# ---- the progress line: on a terminal's stderr for a run longer than about a second (it ran
# 90 s in silence), never elsewhere, not with --quiet.  The run's length is CPU time, which
# a loaded machine only stretches: each of its 2000 steps spins until os.clock has moved by
# 1 ms, so the run takes at least 2 s of wall time whatever the load.
P=$TMP/prog
mkdir -p "$P"
cat >"$P/slow.lua" <<'LUA'
local airhybrid = require "airhybrid"
local P = airhybrid.presets
return { name = "slow", engine = P.conventional_engine(), vehicle = P.vehicle(), dt = 0.1,
         cycle = { time = { 0, 100, 200 }, speed = { 0, 10, 0 } },
         strategy = function(s)
             local t = os.clock()
             while os.clock() < t + 1e-3 do end
             if s.speed < 0.01 and s.target_speed < 0.01 then return "idle", 1 end
             return "conventional", 2
         end }
LUA
if command -v script >/dev/null 2>&1; then
    script -qec "'$AH' run '$P/slow.lua'" /dev/null >"$P/tty" 2>&1; expect_rc "progress on a tty" 0 $?
    if grep -qE $'\r  slow +[0-9]+ %  [0-9.]+ of 200\.0 s simulated  about [0-9]+ s left' "$P/tty"
    then ok "progress on a tty: percent, simulated time, time left"; else bad "progress on a tty: no line in:"; head -c 600 "$P/tty" | cat -v | sed 's/^/      /'; fi
    if grep -qF $'\r\033[KEnergy balance: slow' "$P/tty"
    then ok "progress on a tty: cleared before the table"; else bad "progress on a tty: not cleared before the table"; fi
    script -qec "'$AH' run '$P/slow.lua' --quiet" /dev/null >"$P/ttyq" 2>&1; expect_rc "progress --quiet" 0 $?
    lacks "progress --quiet" "$P/ttyq" "s simulated"
    has "progress --quiet" "$P/ttyq" "Energy balance: slow"
else
    bad "progress: no 'script' (util-linux/bsdutils) to make a terminal"
fi
"$AH" run "$P/slow.lua" >"$P/out" 2>"$P/err"; expect_rc "progress, not a tty" 0 $?
lacks "progress, not a tty: stderr" "$P/err" "simulated"
lacks "progress, not a tty: stdout" "$P/out" "simulated"

# ---- the table's by-mode rows (issue 13.6: the split was in the JSON only, and
# docs/validation.md quoted one computed by hand): one row per mode that ran with its time,
# fuel (g and MJ) and distance; the rows add up to the "all modes" row to their rounding
# (half a last digit per row), that row is the JSON's totals, and each row is its mode's
# entry of time_in_mode_s, fuel_energy_in_mode_J and distance_in_mode_m
"$AH" run "$SRC/scenarios/paper_hybrid.lua" --no-correct >"$TMP/bym" 2>&1; expect_rc "run: by mode" 0 $?
"$AH" run "$SRC/scenarios/paper_hybrid.lua" --no-correct --json >"$TMP/bym.json" 2>/dev/null
has "run: by mode" "$TMP/bym" "By mode"
awk '
    FNR == NR {   # the JSON: totals and the three by-mode objects, one key a line
        if ($0 ~ /"(duration_s|fuel_energy_J|distance_m|fuel_mass_kg)":/) { k = $1; gsub(/[":,]/, "", k); v = $2; gsub(/,/, "", v); tot[k] = v }
        if ($0 ~ /"(time_in_mode_s|fuel_energy_in_mode_J|distance_in_mode_m)": \{/) { obj = $1; gsub(/[":]/, "", obj); next }
        if (obj != "" && $0 ~ /}/) { obj = ""; next }
        if (obj != "") { k = $1; gsub(/[":]/, "", k); v = $2; gsub(/,/, "", v); bym[obj, k] = v }
        next
    }
    /^By mode/ { on = 1; next }
    on && $1 == "all" { at = $3; ag = $5; ae = $7; ad = $9; on = 0; done = 1; next }
    on {
        n++; st += $2; sg += $4; se += $6; sd += $8
        if (sprintf("%.1f", bym["time_in_mode_s", $1]) != $2 ||
            sprintf("%.3f", bym["fuel_energy_in_mode_J", $1] / 1e6) != $6 ||
            sprintf("%.3f", bym["distance_in_mode_m", $1] / 1e3) != $8) { print "row " $1 " is not its JSON entry: " $0; bad = 1 }
    }
    END {
        if (!done || n < 5) { print "no all-modes row or fewer than 5 modes (" n ")"; exit 1 }
        if (sprintf("%.1f", tot["duration_s"]) != at || sprintf("%.1f", tot["fuel_mass_kg"] * 1e3) != ag ||
            sprintf("%.3f", tot["fuel_energy_J"] / 1e6) != ae || sprintf("%.3f", tot["distance_m"] / 1e3) != ad) {
            print "the all-modes row " at " " ag " " ae " " ad " is not the JSON totals"; bad = 1 }
        d1 = st - at; d2 = sg - ag; d3 = se - ae; d4 = sd - ad
        if (d1 < 0) d1 = -d1; if (d2 < 0) d2 = -d2; if (d3 < 0) d3 = -d3; if (d4 < 0) d4 = -d4
        if (d1 > 0.05 * (n + 1) + 1e-9 || d2 > 0.05 * (n + 1) + 1e-9 || d3 > 0.0005 * (n + 1) + 1e-9 || d4 > 0.0005 * (n + 1) + 1e-9) {
            print "the rows add up to " st " s " sg " g " se " MJ " sd " km, not " at " " ag " " ae " " ad; bad = 1 }
        exit bad
    }' "$TMP/bym.json" "$TMP/bym" >"$TMP/bym.chk" 2>&1
if [ $? -eq 0 ]; then ok "run: the by-mode rows add up to the all-modes row, which is the JSON's totals"
else bad "run: by mode: $(cat "$TMP/bym.chk")"; sed 's/^/      /' "$TMP/bym" | sed -n '9,22p'; fi

# ---- the tank's exergy in the tables (issue 13: the JSON's tank_initial/final_exergy_J and
# exergy_charge_balance were in no table): in the one-run table, the two-run table of the
# paper's comparison and the N-run table, each printed value is its JSON field over 1e6 (MJ)
# or times 100 (%) to the printed precision (half a unit of its last digit), the balance is
# (X_end - X_start) / fuel energy recomputed here from the JSON's own fields, and a
# conventional car shows no exergy (no rows alone, "-" beside others)
X=$TMP/exergy
mkdir -p "$X"
"$AH" run "$SRC/scenarios/paper_hybrid.lua" --no-correct >"$X/one" 2>&1; expect_rc "run: exergy rows" 0 $?
"$AH" run "$SRC/scenarios/paper_hybrid.lua" --no-correct --json >"$X/one.json" 2>/dev/null
"$AH" run "$SRC/scenarios/paper_conventional.lua" --no-correct >"$X/conv" 2>&1
(cd "$X" && "$AH" run --no-correct --no-report >"$X/two" 2>&1 && "$AH" run --no-correct --no-report --json >"$X/two.json" 2>/dev/null)
N3="$SRC/scenarios/paper_conventional.lua $SRC/scenarios/paper_hybrid.lua $SRC/scenarios/paper_hybrid_friction_braking.lua"
"$AH" run $N3 --no-correct >"$X/three" 2>&1
"$AH" run $N3 --no-correct --json >"$X/three.json" 2>/dev/null
lacks "run: a conventional car's table has no exergy" "$X/conv" "xergy"
if python3 - "$X" <<'PY' >"$X/chk" 2>&1
import json, re, sys
d = sys.argv[1]
def close(text, value, what):
    # the printed text is `value` rounded to its own last digit
    dec = len(text.split(".")[1]) if "." in text else 0
    if abs(float(text) - value) > 0.5 * 10 ** -dec * (1 + 1e-9):
        raise SystemExit("%s: printed %s, the JSON gives %.9g" % (what, text, value))
def balance(s):
    x = (s["tank_final_exergy_J"] - s["tank_initial_exergy_J"]) / s["fuel_energy_J"]
    assert abs(x - s["exergy_charge_balance"]) <= 1e-12 * abs(x), (x, s["exergy_charge_balance"])
    return 100 * x
def row(text, label):
    m = [l for l in text.splitlines() if l.startswith("  " + label)]
    if len(m) != 1: raise SystemExit("%d rows '%s'" % (len(m), label))
    return m[0][2 + len(label):].split()
# one run: "Exergy at start / end  A / B MJ", "Exergy charge balance  +C %"
t, s = open(d + "/one").read(), json.load(open(d + "/one.json"))
a, slash, b, unit = row(t, "Exergy at start / end")
assert slash == "/" and unit == "MJ", (slash, unit)
close(a, s["tank_initial_exergy_J"] / 1e6, "one run, start")
close(b, s["tank_final_exergy_J"] / 1e6, "one run, end")
c = row(t, "Exergy charge balance")
assert c[1] == "%", c
close(c[0], balance(s), "one run, balance")
assert balance(s) < 0 < s["charge_balance"]  # the hot tank: more energy, less exergy
# side by side: each column its run's value, "-" for the car without a tank
for name, cols in (("two", 3), ("three", 3)):
    t, j = open(d + "/" + name).read(), json.load(open(d + "/" + name + ".json"))["scenarios"]
    rows = {"Tank exergy at start (MJ)": lambda s: s["tank_initial_exergy_J"] / 1e6,
            "Tank exergy at end (MJ)": lambda s: s["tank_final_exergy_J"] / 1e6,
            "Exergy charge balance (% fuel energy)": balance}
    for label, f in rows.items():
        v = row(t, label)[:len(j)]
        for k, s in enumerate(j):
            if not s["has_tank"]:
                assert v[k] == "-", (name, label, v)
            else:
                close(v[k], f(s), "%s runs, %s, %s" % (name, label, s["scenario"]))
    assert not j[0]["has_tank"] and j[1]["has_tank"], name
print("ok")
PY
then ok "run: the exergy rows are the JSON's fields, the balance (X_end - X_start) / fuel"
else bad "run: exergy rows: $(cat "$X/chk")"; fi

# ---- pv: --help lists only what pv takes (it listed --json, which pv refuses); --reference
# beside a cycle that takes no tank air drew one curve twice
"$AH" pv --help >"$TMP/pvh" 2>&1
lacks "pv --help" "$TMP/pvh" "--json"
"$AH" pv undercharge --reference --out "$TMP/u.svg" >"$TMP/pvr" 2>&1; expect_rc "pv undercharge --reference" 2 $?
has "pv undercharge --reference" "$TMP/pvr" "airhybrid pv: --reference: without --charging-close the undercharge cycle exchanges no air with the tank and is the atmospheric cycle itself"

exit $failed
