#!/bin/sh
# mkman.sh BINARY OUT VERSION — writes the man page airhybrid.1 from the program's own help:
# `BINARY --help` for the synopsis, the description and the global options, and
# `BINARY COMMAND --help` for each command that help lists under "Commands:".  The build runs
# it after every link of the program (CMakeLists.txt), so the page is always the help of the
# binary beside it.  The help texts are laid out for an 80-column terminal already; they are
# kept as they are (no-fill), with the option names in bold.
set -eu
bin=$1
out=$2
version=$3
tmp="$out.tmp.$$"
trap 'rm -f "$tmp"' EXIT

# roff-escapes help text on stdin: backslashes, leading dots and quotes, minus signs; then
# bolds the words that start with -- or a single-letter option.
roff() {
    sed -e 's/\\/\\e/g' -e 's/^\([.'"'"']\)/\\\&\1/' -e 's/-/\\-/g' \
        -e 's/\(^\|[ ,[(|]\)\(\\-\\-[A-Za-z0-9][A-Za-z0-9\\/-]*\)/\1\\fB\2\\fR/g' \
        -e 's/\(^\|[ ,[(]\)\(\\-[A-Za-z]\)\([ ,]\)/\1\\fB\2\\fR\3/g'
}

help=$("$bin" --help 2>&1) || true
commands=$(printf '%s\n' "$help" |
    awk '/^Commands:/ {on = 1; next} on && /^$/ {exit} on && /^  [a-z]/ {print $1}')
summary=$(printf '%s\n' "$help" | awk 'NR > 2 && /^$/ {exit} NR > 2 {printf "%s ", $0}' |
    sed 's/ *$//')

{
    printf '.TH AIRHYBRID 1 "" "airhybrid %s" "User Commands"\n' "$version"
    printf '.SH NAME\nairhybrid \\- %s\n' \
        "$(printf '%s' "$summary" | sed 's/^A /a /; s/\. .*$//; s/-/\\-/g')"
    printf '.SH SYNOPSIS\n.B airhybrid\n.I COMMAND\n[\\fIoptions\\fR]\n'
    for c in $commands; do
        # the first line of the command's help: "usage: airhybrid CMD ARGS"
        args=$("$bin" "$c" --help 2>&1 | sed -n '1s/^usage: airhybrid [^ ]* *//p' | roff)
        printf '.br\n.B airhybrid %s\n%s\n' "$c" "$args"
    done
    printf '.SH DESCRIPTION\n.nf\n'
    printf '%s\n' "$help" | sed '1,2d' | roff
    printf '.fi\n.SH COMMANDS\n'
    for c in $commands; do
        printf '.SS "airhybrid %s"\n.nf\n' "$c"
        "$bin" "$c" --help 2>&1 | roff || true
        printf '.fi\n'
    done
    cat <<'TAIL'
.SH ENVIRONMENT
.TP
.B AIRHYBRID_PATH
directories (separated by colons) searched first for the Lua library (each holding
\fBairhybrid/init.lua\fR).
.TP
.B LUA_PATH
the usual Lua search path; a template ending in \fB?.lua\fR or \fB?/init.lua\fR whose
directory holds \fBairhybrid/init.lua\fR is used next.  Otherwise the library is found
beside the program, in \fB../share/airhybrid/lua\fR.
.TP
.B AH_CYCLES_DIR
the default data directory of \fBairhybrid test\fR.
.SH FILES
.TP
.I PREFIX/share/airhybrid/lua
the Lua half of the module, the shipped strategies and the LuaLS annotations
.TP
.I PREFIX/share/airhybrid/scenarios
the shipped scenarios (examples; what \fBairhybrid test\fR runs with no PATH)
.SH SEE ALSO
.BR lua (1),
.BR luarocks (1);
the documents in \fIPREFIX/share/doc/airhybrid\fR.
TAIL
} >"$tmp"
mv "$tmp" "$out"
trap - EXIT
