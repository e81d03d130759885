#!/bin/sh
# The program does not link PLplot: plot_dl.c loads it when the first figure is drawn, so a
# run that draws none does not map PLplot's dozen libraries at start-up (docs/performance.md).
# Fails when the binary's load list names PLplot or one of the libraries only it brings.
# Usage: start_libs.sh BINARY
bin=$1
[ -x "$bin" ] || { echo "start_libs: no program $bin"; exit 2; }
libs=$(ldd "$bin") || { echo "start_libs: ldd $bin failed"; exit 2; }
bad=$(printf '%s\n' "$libs" | grep -E 'libplplot|libqhull|libfreetype|libshp|libcsiro|libltdl')
if [ -n "$bad" ]; then
    echo "start_libs: $bin loads PLplot at start-up:"
    printf '%s\n' "$bad"
    exit 1
fi
echo "start_libs: $(printf '%s\n' "$libs" | wc -l) libraries at start, none of them PLplot's"
