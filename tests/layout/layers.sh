#!/usr/bin/env bash
# The layout's rules (docs/layout.md), checked on the source tree so that they stay true:
#  1. every quoted #include resolves to a header of the same folder of src/ or of a folder
#     below it (base < engine < drive < optimize < report < script < study < cli), so the
#     arrows point down and no include circle can join files of different folders;
#  2. only src/script/ includes the Lua headers;
#  3. base/, engine/, drive/ and optimize/ do no I/O: no stdio streams, no file or descriptor
#     calls, no process-wide mutable state (file-scope variables that are not const).
# Usage: layers.sh SRC_DIR   (exit 1 with one line per violation)
set -u
src=${1:-$(dirname "$0")/../../src}
order=(base engine drive optimize report script study cli)
rank() { local i; for i in "${!order[@]}"; do [ "${order[$i]}" = "$1" ] && echo "$i" && return; done; echo -1; }
bad=0
fail() { echo "layers: $*"; bad=1; }

for f in "$src"/*/*.[ch]; do
    dir=$(basename "$(dirname "$f")")
    r=$(rank "$dir")
    [ "$r" -ge 0 ] || { fail "$f: folder '$dir' is not a layer (${order[*]})"; continue; }
    while IFS= read -r line; do
        n=${line%%:*}; h=${line#*:}
        h=${h#*\"}; h=${h%%\"*}
        found=""
        for d in "${order[@]}"; do
            if [ -f "$src/$d/$h" ]; then found=$d; break; fi
        done
        if [ -z "$found" ]; then fail "$f:$n: \"$h\" is not a header of src/"; continue; fi
        hr=$(rank "$found")
        [ "$hr" -le "$r" ] || fail "$f:$n: includes $found/$h, a layer above $dir/"
    done < <(grep -n '^[[:space:]]*#[[:space:]]*include[[:space:]]*"' "$f")
    if [ "$dir" != script ] && grep -nE '^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"](lua|lauxlib|lualib)\.h[>"]' "$f"; then
        fail "$f: includes a Lua header outside src/script/"
    fi
    case $dir in
    base|engine|drive|optimize)
        # snprintf/vsnprintf into a caller's buffer are allowed (error messages); streams are not
        if grep -nE '\b(FILE|fopen|fdopen|freopen|fclose|fprintf|printf|vfprintf|fputs|puts|fputc|putchar|fwrite|fread|fgets|getchar|perror|open|creat|read|write|unlink|rename|mkdir|opendir|system|popen|fork|exec[lv]p?e?)[[:space:]]*\(' "$f" |
            grep -vE '^[0-9]+:[[:space:]]*(/?\*|//)'; then
            fail "$f: I/O in a pure layer ($dir/)"
        fi
        if grep -nE '\bstdout\b|\bstderr\b|\bstdin\b' "$f"; then fail "$f: a standard stream in a pure layer ($dir/)"; fi
        # file-scope mutable variables: 'static TYPE name [= ...];' at column 0 without const
        if grep -nE '^static[[:space:]]+[^(]*[^)][[:space:]]*(=[^;]*)?;[[:space:]]*(/\*.*)?$' "$f" | grep -v 'const'; then
            fail "$f: mutable file-scope state in a pure layer ($dir/)"
        fi
        ;;
    esac
done
[ "$bad" = 0 ] && echo "layers: src/ follows the layout rules ($(ls "$src"/*/*.[ch] | wc -l) files)"
exit "$bad"
