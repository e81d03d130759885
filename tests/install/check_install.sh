#!/bin/sh
# check_install.sh PREFIX — checks an installed airhybrid (cmake --install build --prefix
# PREFIX) works on its own: run from a directory with nothing of the project in it, the
# program finds its Lua library beside it (AIRHYBRID_PATH first, LUA_PATH for a program with
# none beside it), runs an installed scenario, tests one, and the man page renders and names
# every command of --help.  CI runs it with the source and build trees
# moved away (.ci/run), so nothing can come from them.
set -eu
P=$1
bin="$P/bin/airhybrid"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
unset AIRHYBRID_PATH LUA_PATH LUA_PATH_5_4 2>/dev/null || true

fail() { echo "check_install: $*" >&2; exit 1; }

[ -x "$bin" ] || fail "$bin is not installed"
[ -f "$P/share/airhybrid/lua/airhybrid/init.lua" ] || fail "the Lua library is not installed"
[ -f "$P/share/airhybrid/lua/airhybrid/types/airhybrid.lua" ] || fail "the LuaLS annotations are not installed"

"$bin" run "$P/share/airhybrid/scenarios/paper_hybrid.lua" --json >run.json ||
    fail "airhybrid run of the installed paper_hybrid.lua failed"
grep -q '"distance_m": 11013' run.json || fail "run.json has no NEDC distance: $(head -c 300 run.json)"

"$bin" test "$P/share/airhybrid/scenarios/paper_conventional.lua" >test.txt ||
    { cat test.txt; fail "airhybrid test of the installed paper_conventional.lua failed"; }
grep -q ' 0 failed' test.txt || fail "airhybrid test: $(tail -n 1 test.txt)"

# the search order (docs/install.md, "Where the library is found"): AIRHYBRID_PATH before the
# library beside the program; a program with no library beside it finds one through LUA_PATH,
# and without any says so, naming AIRHYBRID_PATH
mkdir -p alt lonely
w=$(pwd -P) # the library directory is reported resolved
cp -R "$P/share/airhybrid/lua/airhybrid" alt/
cp "$bin" lonely/airhybrid
cat >where.lua <<'LUA'
print((debug.getinfo(require("airhybrid").tunable, "S").source:gsub("^@", "")))
LUA
got=$(AIRHYBRID_PATH="$work/nothing:$work/alt" "$bin" lua --trust where.lua) ||
    fail "AIRHYBRID_PATH: airhybrid lua failed"
[ "$got" = "$w/alt/airhybrid/init.lua" ] || fail "AIRHYBRID_PATH not taken first: $got"
got=$("$bin" lua --trust where.lua)
[ "$got" = "$(cd "$P/share/airhybrid/lua" && pwd -P)/airhybrid/init.lua" ] ||
    fail "not the library beside the program: $got"
got=$(LUA_PATH="$work/alt/?.lua;$work/alt/?/init.lua;;" lonely/airhybrid lua --trust where.lua) ||
    fail "LUA_PATH: airhybrid lua failed"
[ "$got" = "$w/alt/airhybrid/init.lua" ] || fail "LUA_PATH not taken: $got"
if lonely/airhybrid lua --trust where.lua >lonely.out 2>&1; then
    fail "a program with no library found one: $(cat lonely.out)"
fi
grep -q AIRHYBRID_PATH lonely.out ||
    fail "no library: the message does not name AIRHYBRID_PATH: $(cat lonely.out)"

page="$P/share/man/man1/airhybrid.1"
[ -f "$page" ] || fail "the man page is not installed"
MANPAGER=cat MANWIDTH=100 man -l "$page" >man.txt 2>man.err || fail "man -l: $(cat man.err)"
[ -s man.err ] && fail "man -l warns: $(cat man.err)"
for c in $("$bin" --help | awk '/^Commands:/ {on = 1; next} on && /^$/ {exit} on {print $1}'); do
    grep -q "airhybrid $c" man.txt || fail "the man page does not describe '$c'"
    # every option of the command's help is in the page
    for o in $("$bin" "$c" --help 2>&1 | grep -o -- '--[a-z][a-z0-9-]*' | sort -u); do
        grep -q -- "$o" man.txt || fail "the man page does not list '$c $o'"
    done
done
echo "check_install: $P: run, test and man page OK"
