#!/bin/sh
# check_long_functions.sh — the long-function checker (long_functions.c, docs/layout.md) on
# made-up files whose answers are known by construction: a function is counted from the line
# that names it to its closing brace, so gen NAME N writes one of exactly N lines.  It must
# report an unmarked function of 101 lines (and exit 1), pass one of 100, accept a LONG:
# comment with a reason right above, refuse a bare LONG: tag, and not count tables, structs
# or braces inside strings, characters and comments.
#
# usage: check_long_functions.sh LONG_FUNCTIONS
set -u
bin=$1
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail=0
ok() { echo "ok   - $1"; }
bad() { echo "FAIL - $1"; fail=1; }

# gen NAME N: "int NAME(void)", "{", N - 3 body lines, "}"
gen() {
    printf 'int %s(void)\n{\n' "$1"
    i=3
    while [ "$i" -lt "$2" ]; do printf '    x++;\n'; i=$((i + 1)); done
    printf '}\n'
}
# expect NAME STATUS TEXT FILE...: the checker's exit status and a line of its output
expect() {
    what=$1 want=$2 text=$3
    shift 3
    out=$("$bin" "$@" 2>&1)
    got=$?
    if [ "$got" != "$want" ]; then
        bad "$what: exit status $got, expected $want"
        printf '%s\n' "$out" | sed 's/^/     /'
    elif [ -n "$text" ] && ! printf '%s\n' "$out" | grep -qF -- "$text"; then
        bad "$what: no \"$text\" in"
        printf '%s\n' "$out" | sed 's/^/     /'
    else
        ok "$what"
    fi
}

{ echo 'static int x;'; gen too_long 101; } >"$dir/unmarked.c"
expect "an unmarked function of 101 lines is reported" 1 \
    "$dir/unmarked.c:2: too_long: 101 lines without a LONG: comment saying why" "$dir/unmarked.c"

gen just_fits 100 >"$dir/fits.c"
expect "a function of 100 lines passes" 0 "every function over 100 lines in 1 files" "$dir/fits.c"

{ echo '/* Parses the options.'; echo ' * LONG: one switch over the option ids, two lines a case */'
  gen parse 150; } >"$dir/marked.c"
expect "a LONG: comment with a reason right above passes" 0 "" "$dir/marked.c"
expect "--list shows the marked one" 0 "$dir/marked.c:3: parse: 150 lines (LONG: marked)" \
    --list "$dir/marked.c"

{ echo '/* LONG: */'; gen tag_only 120; echo '/* LONG: why */'; gen one_word 120; } >"$dir/bare.c"
expect "a bare LONG: tag is no reason" 1 "2 functions over 100 lines" "$dir/bare.c"

{ echo '/* LONG: a reason, but not right above the function */'; echo 'static int y;'
  gen separated 120; } >"$dir/apart.c"
expect "a LONG: comment separated by a declaration does not mark it" 1 \
    "$dir/apart.c:3: separated: 120 lines without" "$dir/apart.c"

{ echo 'static const int table[] = {'
  i=0; while [ $i -lt 200 ]; do echo "    $i,"; i=$((i + 1)); done
  echo '};'
  echo 'struct big {'
  i=0; while [ $i -lt 150 ]; do echo "    int f$i;"; i=$((i + 1)); done
  echo '};'
  echo 'enum { A, B };'
} >"$dir/tables.c"
expect "tables, structs and enums are not functions" 0 "" "$dir/tables.c"

# braces inside a string, a character and comments do not end the function early: tricky
# is 60 lines, the function after it 101 and named on line 62 (K&R: the type on line 61)
{ printf 'int tricky(void)\n{\n'
  printf '    const char *s = "}}} {";\n    char c = '"'"'}'"'"';\n    /* } */\n    // }\n'
  i=7; while [ $i -lt 60 ]; do echo '    x++;'; i=$((i + 1)); done
  echo '}'
  echo 'static int'
  gen after 101 | sed 's/^int after/after/'
} >"$dir/tricky.c"
expect "braces in strings and comments do not count; the line of the name" 1 \
    "$dir/tricky.c:62: after: 101 lines without" "$dir/tricky.c"
expect "--list --limit 50 shows tricky at 60 lines" 1 "$dir/tricky.c:1: tricky: 60 lines" \
    --list --limit 50 "$dir/tricky.c"
expect "a bad --limit is refused" 2 "--limit x is not allowed" --limit x "$dir/tricky.c"
expect "no file: usage" 2 "usage: long_functions" --list

[ "$fail" = 0 ] && echo "check_long_functions: all passed" || echo "check_long_functions: FAILED"
exit "$fail"
