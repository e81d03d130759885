/* test_svg_compact.c — the SVG compaction (src/report/svg_compact.c) on hand-written
 * cairo-style lines: which paths fold, into what text, and the 0.2-unit simplification of
 * strokes, with the kept vertices derived by hand. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "svg_compact.h"

#define STROKE "fill:none;stroke-width:1;stroke:rgb(0%,0%,0%);stroke-opacity:1;"
#define GREY "fill:none;stroke-width:1;stroke:rgb(50%,50%,50%);stroke-opacity:1;"
#define HALF "fill:none;stroke-width:1;stroke:rgb(0%,0%,0%);stroke-opacity:0.5;"
#define RED " stroke:none;fill-rule:nonzero;fill:rgb(100%,0%,0%);fill-opacity:1;"

static char *run(const char *in, size_t *merged)
{
    size_t len = strlen(in);
    char *buf = malloc(len + 1);
    memcpy(buf, in, len + 1);
    ah_svg_merge_strokes(buf, &len, merged);
    buf[len] = '\0';
    return buf;
}

static void expect(const char *in, const char *want, size_t want_merged)
{
    size_t merged = 99;
    char *got = run(in, &merged);
    if (strcmp(got, want) != 0) fail_msg("got\n%s\nwanted\n%s", got, want);
    assert_int_equal(merged, want_merged);
    free(got);
}

/* Three dashes of one style and transform are one path; a different style, a different
 * transform and any other line each close it. */
static void test_strokes_fold(void **state)
{
    (void)state;
    expect("<g>\n"
           "<path style=\"" STROKE "\" d=\"M 0 0 L 3 0 \" transform=\"matrix(1,0,0,-1,0,600)\"/>\n"
           "<path style=\"" STROKE "\" d=\"M 6 0 L 9 0 \" transform=\"matrix(1,0,0,-1,0,600)\"/>\n"
           "<path style=\"" STROKE "\" d=\"M 12 0 L 15 0 \" transform=\"matrix(1,0,0,-1,0,600)\"/>\n"
           "<path style=\"" STROKE "\" d=\"M 0 1 L 3 1 \" transform=\"matrix(1,0,0,-1,0,500)\"/>\n"
           "<path style=\"" GREY "\" d=\"M 0 2 L 3 2 \" transform=\"matrix(1,0,0,-1,0,500)\"/>\n"
           "</g>\n"
           "<path style=\"" GREY "\" d=\"M 0 3 L 3 3 \" transform=\"matrix(1,0,0,-1,0,500)\"/>\n",
           "<g>\n"
           "<path style=\"" STROKE "\" d=\"M 0 0 L 3 0 M 6 0 L 9 0 M 12 0 L 15 0 \" transform=\"matrix(1,0,0,-1,0,600)\"/>\n"
           "<path style=\"" STROKE "\" d=\"M 0 1 L 3 1 \" transform=\"matrix(1,0,0,-1,0,500)\"/>\n"
           "<path style=\"" GREY "\" d=\"M 0 2 L 3 2 \" transform=\"matrix(1,0,0,-1,0,500)\"/>\n"
           "</g>\n"
           "<path style=\"" GREY "\" d=\"M 0 3 L 3 3 \" transform=\"matrix(1,0,0,-1,0,500)\"/>\n",
           2);
}

/* Translucent strokes would darken where two of them cross once folded into one: kept. */
static void test_translucent_kept(void **state)
{
    (void)state;
    const char *in = "<path style=\"" HALF "\" d=\"M 0 0 L 3 0 \"/>\n"
                     "<path style=\"" HALF "\" d=\"M 1 0 L 4 0 \"/>\n";
    expect(in, in, 0);
}

/* Rectangles of one fill fold while they do not overlap; one that overlaps starts a new
 * path; a fill that is not a rectangle (a triangle) is left alone. */
static void test_rectangles(void **state)
{
    (void)state;
    expect("<path style=\"" RED "\" d=\"M 0 0 L 0 5 L 2 5 L 2 0 L 0 0 \"/>\n"
           "<path style=\"" RED "\" d=\"M 2 0 L 2 5 L 4 5 L 4 0 L 2 0 \"/>\n"
           "<path style=\"" RED "\" d=\"M 3 1 L 3 2 L 5 2 L 5 1 L 3 1 \"/>\n"
           "<path style=\"" RED "\" d=\"M 9 0 L 9 5 L 10 0 L 9 0 \"/>\n",
           "<path style=\"" RED "\" d=\"M 0 0 L 0 5 L 2 5 L 2 0 L 0 0 M 2 0 L 2 5 L 4 5 L 4 0 L 2 0 \"/>\n"
           "<path style=\"" RED "\" d=\"M 3 1 L 3 2 L 5 2 L 5 1 L 3 1 \"/>\n"
           "<path style=\"" RED "\" d=\"M 9 0 L 9 5 L 10 0 L 9 0 \"/>\n",
           1);
}

/* The simplification, by hand: from (0,0), the segment to (3,0.1) passes 0.033 and 0.067
 * from (1,0) and (2,0) (both dropped); the segment to (4,5) would pass 0.78 from (1,0), so
 * (3,0.1) stays, and the last vertex always does.  A one-step spike (1,10) is 10 from any
 * chord: kept with its neighbours.  Each subpath on its own. */
static void test_simplify(void **state)
{
    (void)state;
    expect("<path style=\"" STROKE "\" d=\"M 0 0 L 1 0 L 2 0 L 3 0.1 L 4 5 \"/>\n"
           "<path style=\"" GREY "\" d=\"M 0 0 L 1 0 L 1 10 L 2 0 M 5 5 L 6 5 L 7 5 \"/>\n",
           "<path style=\"" STROKE "\" d=\"M 0 0 L 3 0.1 L 4 5 \"/>\n"
           "<path style=\"" GREY "\" d=\"M 0 0 L 1 0 L 1 10 L 2 0 M 5 5 L 7 5 \"/>\n",
           0);
    /* the tolerance is 0.2 units of distance: a vertex 0.3 from its chord stays, one 0.1
     * from it goes (0.3 is inside a tolerance read as 0.2 squared units, 0.45) */
    expect("<path style=\"" STROKE "\" d=\"M 0 0 L 1 0.3 L 2 0 \"/>\n"
           "<path style=\"" GREY "\" d=\"M 0 0 L 1 0.1 L 2 0 \"/>\n",
           "<path style=\"" STROKE "\" d=\"M 0 0 L 1 0.3 L 2 0 \"/>\n"
           "<path style=\"" GREY "\" d=\"M 0 0 L 2 0 \"/>\n",
           0);
    /* data with a curve is copied as it is */
    const char *curve = "<path style=\"" STROKE "\" d=\"M 0 0 C 1 1 2 2 3 3 L 4 4 L 5 5 \"/>\n";
    expect(curve, curve, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_strokes_fold),
        cmocka_unit_test(test_translucent_kept),
        cmocka_unit_test(test_rectangles),
        cmocka_unit_test(test_simplify),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
