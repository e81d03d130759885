/* svg_compact.c — consecutive stroked paths of one style folded into one (svg_compact.h).
 * No physics; the figures' bytes only. */
#include "svg_compact.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The parts of one path line: [style, style_end) is the style's value, [d, d_end) the path
 * data, [tail, tail_end) what follows the data's closing quote (transform and "/>"). */
typedef struct {
    const char *style, *style_end, *d, *d_end, *tail, *tail_end;
} path_line;

static int parse_path(const char *s, const char *end, path_line *p)
{
    static const char head[] = "<path style=\"", mid[] = "\" d=\"";
    size_t hl = sizeof head - 1, ml = sizeof mid - 1;
    if ((size_t)(end - s) < hl || memcmp(s, head, hl) != 0) return 0;
    p->style = s + hl;
    p->style_end = memchr(p->style, '"', (size_t)(end - p->style));
    if (!p->style_end || (size_t)(end - p->style_end) < ml || memcmp(p->style_end, mid, ml))
        return 0;
    p->d = p->style_end + ml;
    p->d_end = memchr(p->d, '"', (size_t)(end - p->d));
    if (!p->d_end || p->d == p->d_end) return 0;
    p->tail = p->d_end + 1;
    p->tail_end = end;
    if ((size_t)(end - p->tail) < 2 || memcmp(end - 2, "/>", 2) != 0) return 0;
    return 1;
}

/* A vertex of a stroked path's data: its coordinates and their text as cairo wrote them. */
typedef struct {
    double x, y;
    const char *text; /* "x y" */
    size_t len;
} vertex;

/* The next command of path data [p, end): its letter in *cmd ('\0' at the end) and, for M
 * and L, its vertex in *v; returns where the next command starts, or NULL when the data is
 * not of the M/L x y form cairo writes (another command, a number missing). */
static const char *next_vertex(const char *p, const char *end, char *cmd, vertex *v)
{
    while (p < end && *p == ' ') p++;
    if (p >= end) {
        *cmd = '\0';
        return p;
    }
    *cmd = *p++;
    if (*cmd != 'M' && *cmd != 'L') return NULL;
    while (p < end && *p == ' ') p++;
    char *e1, *e2;
    double x = strtod(p, &e1);
    if (e1 == p || e1 >= end || *e1 != ' ') return NULL;
    double y = strtod(e1 + 1, &e2);
    if (e2 == e1 + 1 || e2 > end) return NULL;
    *v = (vertex){x, y, p, (size_t)(e2 - p)};
    return e2;
}

/* Full opacity in every opacity the style sets. */
static int opaque(const path_line *p)
{
    for (const char *q = p->style; q + 8 <= p->style_end; q++)
        if (memcmp(q, "opacity:", 8) == 0 && !(q[8] == '1' && (q[9] == ';' || q[9] == '"')))
            return 0;
    return 1;
}

static int starts(const path_line *p, const char *prefix)
{
    size_t n = strlen(prefix);
    return (size_t)(p->style_end - p->style) >= n && memcmp(p->style, prefix, n) == 0;
}

/* A stroke only, at full opacity: folding such paths changes no pixel. */
static int stroke_only(const path_line *p)
{
    return starts(p, "fill:none;") && opaque(p);
}

/* An opaque fill, no stroke, whose data is one axis-aligned rectangle (cairo writes it as
 * M and four L, back to the start): its box in r = {x0, y0, x1, y1}. */
static int fill_rect(const path_line *p, double r[4])
{
    if (!starts(p, " stroke:none;fill-rule:nonzero;fill:") || !opaque(p)) return 0;
    double x[5], y[5];
    const char *q = p->d;
    for (int k = 0; k < 5; k++) {
        char cmd;
        vertex v;
        q = next_vertex(q, p->d_end, &cmd, &v);
        if (!q || cmd != (k ? 'L' : 'M')) return 0;
        x[k] = v.x;
        y[k] = v.y;
    }
    char cmd;
    vertex v;
    if (!next_vertex(q, p->d_end, &cmd, &v) || cmd != '\0' || x[4] != x[0] || y[4] != y[0])
        return 0;
    for (int k = 0; k < 4; k++)
        if (x[k] != x[k + 1] && y[k] != y[k + 1]) return 0;
    r[0] = r[2] = x[0];
    r[1] = r[3] = y[0];
    for (int k = 1; k < 4; k++) {
        if (x[k] < r[0]) r[0] = x[k];
        if (x[k] > r[2]) r[2] = x[k];
        if (y[k] < r[1]) r[1] = y[k];
        if (y[k] > r[3]) r[3] = y[k];
    }
    return 1;
}

static int same_key(const path_line *a, const path_line *b)
{
    size_t sa = (size_t)(a->style_end - a->style), sb = (size_t)(b->style_end - b->style);
    size_t ta = (size_t)(a->tail_end - a->tail), tb = (size_t)(b->tail_end - b->tail);
    return sa == sb && ta == tb && memcmp(a->style, b->style, sa) == 0 &&
           memcmp(a->tail, b->tail, ta) == 0;
}



static double seg_dist2(const vertex *a, const vertex *b, const vertex *p)
{
    double dx = b->x - a->x, dy = b->y - a->y, l2 = dx * dx + dy * dy;
    double t = l2 > 0.0 ? ((p->x - a->x) * dx + (p->y - a->y) * dy) / l2 : 0.0;
    t = t < 0.0 ? 0.0 : t > 1.0 ? 1.0 : t;
    double ex = a->x + t * dx - p->x, ey = a->y + t * dy - p->y;
    return ex * ex + ey * ey;
}

/* Writes subpath v[0..n) to out as "M v0 L v1 ... ", leaving out every vertex whose removal
 * moves no dropped vertex further than tol from the line drawn (a greedy pass: each run of
 * dropped vertices lies within tol of the segment between the vertices kept around it). */
static char *put_subpath(char *out, const vertex *v, size_t n, double tol)
{
    double tol2 = tol * tol;
    size_t a = 0;
    out += sprintf(out, "M %.*s ", (int)v[0].len, v[0].text);
    for (size_t i = 1; i < n; i++) {
        int keep = i == n - 1;
        if (!keep)
            for (size_t k = a + 1; k <= i && !keep; k++)
                keep = seg_dist2(&v[a], &v[i + 1], &v[k]) > tol2;
        if (keep) {
            out += sprintf(out, "L %.*s ", (int)v[i].len, v[i].text);
            a = i;
        }
    }
    return out;
}

/* Rewrites path data d[0..len) of M and L commands only into out (never longer), each
 * subpath simplified to within tol user units; returns the new length, or 0 when the data
 * holds anything else (curves, closes) and is to be copied as it is. */
static size_t simplify_data(const char *d, size_t len, char *out, vertex **buf, size_t *cap,
                            double tol)
{
    size_t n = 0;
    char *o = out;
    const char *p = d, *end = d + len;
    for (;;) {
        char cmd;
        vertex v;
        if (!(p = next_vertex(p, end, &cmd, &v)) || (cmd == 'L' && n == 0)) return 0;
        if (cmd == '\0') break;
        if (cmd == 'M' && n) {
            o = put_subpath(o, *buf, n, tol);
            n = 0;
        }
        if (n == *cap) {
            size_t nc = *cap ? 2 * *cap : 256;
            vertex *nb = realloc(*buf, nc * sizeof *nb);
            if (!nb) return 0;
            *buf = nb;
            *cap = nc;
        }
        (*buf)[n++] = v;
    }
    if (n) o = put_subpath(o, *buf, n, tol);
    return (size_t)(o - out) <= len ? (size_t)(o - out) : 0;
}

void ah_svg_merge_strokes(char *text, size_t *len, size_t *merged)
{
    static const char head[] = "<path style=\"", mid[] = "\" d=\"";
    char *out = text;        /* the write position: never ahead of the read position */
    const char *in = text, *end = text + *len;
    path_line open = {0};    /* the last path written, while it may take more data */
    char *open_d_end = NULL; /* where its data ends (its closing quote) in the output */
    size_t folded = 0, cap = 0, scap = 0;
    vertex *verts = NULL;
    char *scratch = NULL;
    int open_kind = 0;                    /* 1 strokes, 2 rectangles */
    double (*boxes)[4] = NULL;            /* the open path's rectangles */
    size_t nbox = 0, boxcap = 0;
    while (in < end) {
        const char *nl = memchr(in, '\n', (size_t)(end - in));
        const char *le = nl ? nl : end, *next = nl ? nl + 1 : end;
        path_line p;
        double box[4];
        int kind = !parse_path(in, le, &p) ? 0 : stroke_only(&p) ? 1 : fill_rect(&p, box) ? 2 : 0;
        if (!kind) {
            size_t n = (size_t)(next - in);
            memmove(out, in, n);
            out += n;
            open_d_end = NULL;
            in = next;
            continue;
        }
        /* the data, simplified to within 0.2 user units (0.27 pixels at 96 dpi) */
        size_t dl = (size_t)(p.d_end - p.d);
        if (dl + 1 > scap) {
            char *ns = realloc(scratch, dl + 1);
            if (ns) scratch = ns, scap = dl + 1;
        }
        const char *d = p.d;
        size_t sl = kind == 1 && scratch && scap >= dl + 1
                        ? simplify_data(p.d, dl, scratch, &verts, &cap, 0.2) : 0;
        if (sl) d = scratch, dl = sl;
        size_t tl = (size_t)(p.tail_end - p.tail);
        char *dst;
        /* a rectangle joins the open path only when it overlaps none of its rectangles:
         * one nonzero-filled path of disjoint rectangles paints their union */
        int joins = open_d_end && open_kind == kind && same_key(&open, &p);
        for (size_t k = 0; joins && kind == 2 && k < nbox; k++)
            joins = !(box[0] < boxes[k][2] && boxes[k][0] < box[2] && box[1] < boxes[k][3] &&
                      boxes[k][1] < box[3]);
        if (!joins) nbox = 0;
        if (kind == 2) {
            if (nbox == boxcap) {
                size_t nc = boxcap ? 2 * boxcap : 64;
                double (*nb)[4] = realloc(boxes, nc * sizeof *nb);
                if (!nb) joins = 0, nbox = 0;
                else boxes = nb, boxcap = nc;
            }
            if (nbox < boxcap) memcpy(boxes[nbox++], box, sizeof box);
        }
        open_kind = kind;
        if (joins) {
            /* the new data goes where the open path's closing quote was; its tail follows */
            dst = open_d_end;
            if (dst[-1] != ' ') *dst++ = ' ';
            folded++;
        } else {
            size_t hl = sizeof head - 1, ml = sizeof mid - 1;
            size_t stl = (size_t)(p.style_end - p.style);
            dst = out;
            memmove(dst, head, hl);
            memmove(dst + hl, p.style, stl);
            open.style = dst + hl;
            open.style_end = dst + hl + stl;
            dst += hl + stl;
            memmove(dst, mid, ml);
            dst += ml;
        }
        memmove(dst, d, dl);
        dst += dl;
        open_d_end = dst;
        *dst++ = '"';
        memmove(dst, p.tail, tl);
        open.tail = dst;
        open.tail_end = dst + tl;
        dst += tl;
        if (nl) *dst++ = '\n';
        out = dst;
        in = next;
    }
    free(verts);
    free(scratch);
    free(boxes);
    *len = (size_t)(out - text);
    if (merged) *merged = folded;
}

ah_status ah_svg_compact_file(const char *path, char *err, size_t errsz)
{
    FILE *f = fopen(path, "rb");
    if (!f) return ah_errf(AH_ERR_IO, err, errsz, "cannot read %s: %s.", path, strerror(errno));
    char *buf = NULL;
    size_t len = 0, cap = 0;
    for (;;) {
        if (cap - len < 65536) {
            size_t nc = cap ? 2 * cap : 1 << 20;
            char *nb = realloc(buf, nc);
            if (!nb) {
                free(buf);
                fclose(f);
                return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory compacting %s.", path);
            }
            buf = nb;
            cap = nc;
        }
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) break;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(buf);
        return ah_errf(AH_ERR_IO, err, errsz, "cannot read %s.", path);
    }
    ah_svg_merge_strokes(buf, &len, NULL);
    f = fopen(path, "wb");
    int ok = f && fwrite(buf, 1, len, f) == len;
    if (f && fclose(f) != 0) ok = 0;
    free(buf);
    if (!ok) return ah_errf(AH_ERR_IO, err, errsz, "cannot write %s.", path);
    return AH_OK;
}
