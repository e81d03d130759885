#!/bin/sh
# check_install.sh PREFIX — checks an installed airhybrid (cmake --install build --prefix
# PREFIX) works on its own: run from a directory with nothing of the project in it, the
# program finds its Lua library beside it, runs an installed scenario, tests one, and the man
# page renders and names every command of --help.  CI runs it with the source and build trees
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
