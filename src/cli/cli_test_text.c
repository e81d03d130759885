/* cli_test_text.c — the test runner's small helpers and the one sanitising of every text it
 * prints (terminal) or writes (JUnit XML): scenario texts are untrusted (see cli_test.h). */
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli_test.h"
#include "text.h"

double ah_tr_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

char *ah_tr_strdup(const char *s)
{
    char *d = strdup(s ? s : "");
    if (!d) {
        fprintf(stderr, "airhybrid test: out of memory\n");
        exit(2);
    }
    return d;
}

void ah_tr_buf_add(ah_tr_buf *b, const char *s, size_t n)
{
    if (b->n + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->n + n + 1) cap *= 2;
        char *p = realloc(b->p, cap);
        if (!p) {
            fprintf(stderr, "airhybrid test: out of memory\n");
            exit(2);
        }
        b->p = p;
        b->cap = cap;
    }
    memcpy(b->p + b->n, s, n);
    b->n += n;
    b->p[b->n] = '\0';
}

json_t *ah_tr_jstr(const char *s)
{
    json_t *j = json_string(s ? s : "");
    if (j) return j;
    char *c = ah_tr_strdup(s);
    for (char *p = c; *p; p++)
        if ((unsigned char)*p >= 0x80) *p = '?';
    j = json_string(c);
    free(c);
    return j;
}

const char *ah_tr_jget_str(const json_t *o, const char *key)
{
    const json_t *v = o ? json_object_get(o, key) : NULL;
    return v && json_is_string(v) ? json_string_value(v) : NULL;
}

void ah_tr_message_text(const char *msg, int verbose, ah_tr_buf *out)
{
    const char *tb = msg ? strstr(msg, "\nstack traceback:") : NULL;
    if (!msg) msg = "(no message)";
    size_t n = tb && !verbose ? (size_t)(tb - msg) : strlen(msg);
    ah_tr_buf_add(out, msg, n);
}

/* A string of j cut to cap bytes at a UTF-8 character boundary, with the marker. */
static json_t *capped(const char *s, size_t n, size_t cap)
{
    size_t keep = cap;
    while (keep > 0 && ((unsigned char)s[keep] & 0xC0) == 0x80) keep--;
    char marker[64];
    int m = snprintf(marker, sizeof marker, " [... %zu bytes cut]", n - keep);
    char *t = malloc(keep + (size_t)m + 1);
    if (!t) return NULL;
    memcpy(t, s, keep);
    memcpy(t + keep, marker, (size_t)m + 1);
    json_t *j = json_stringn_nocheck(t, keep + (size_t)m);
    free(t);
    return j;
}

void ah_tr_cap_strings(json_t *j, size_t cap)
{
    if (json_is_object(j)) {
        const char *k;
        json_t *v;
        json_object_foreach(j, k, v)
        {
            if (json_is_string(v) && json_string_length(v) > cap) {
                json_t *c = capped(json_string_value(v), json_string_length(v), cap);
                if (c) json_object_set_new(j, k, c);
            } else {
                ah_tr_cap_strings(v, cap);
            }
        }
    } else if (json_is_array(j)) {
        size_t i;
        json_t *v;
        json_array_foreach(j, i, v)
        {
            if (json_is_string(v) && json_string_length(v) > cap) {
                json_t *c = capped(json_string_value(v), json_string_length(v), cap);
                if (c) json_array_set_new(j, i, c);
            } else {
                ah_tr_cap_strings(v, cap);
            }
        }
    }
}

void ah_tr_put_terminal(FILE *f, const char *s, size_t n)
{
    const unsigned char *p = (const unsigned char *)s, *e = p + n;
    while (p < e) {
        unsigned long cp;
        int len = ah_utf8_decode(p, (size_t)(e - p), &cp);
        int ok = len > 0 && (cp >= 0x20 || cp == '\t' || cp == '\n') && cp != 0x7F &&
                 !(cp >= 0x80 && cp <= 0x9F) && cp != 0xFFFE && cp != 0xFFFF;
        if (ok) {
            fwrite(p, 1, (size_t)len, f);
            p += len;
        } else {
            fputc('?', f);
            p += len > 0 ? len : 1;
        }
    }
}

void ah_tr_put_xml(FILE *f, const char *s)
{
    const unsigned char *p = (const unsigned char *)(s ? s : "");
    size_t n = strlen((const char *)p);
    const unsigned char *e = p + n;
    while (p < e) {
        switch (*p) {
        case '&': fputs("&amp;", f); p++; continue;
        case '<': fputs("&lt;", f); p++; continue;
        case '>': fputs("&gt;", f); p++; continue;
        case '"': fputs("&quot;", f); p++; continue;
        case '\'': fputs("&apos;", f); p++; continue;
        default: break;
        }
        unsigned long cp;
        int len = ah_utf8_decode(p, (size_t)(e - p), &cp);
        /* XML 1.0's Char: tab, newline, CR, U+0020-U+D7FF, U+E000-U+FFFD, U+10000-U+10FFFF */
        int ok = len > 0 && (cp == 0x9 || cp == 0xA || cp == 0xD || (cp >= 0x20 && cp <= 0xD7FF) ||
                             (cp >= 0xE000 && cp <= 0xFFFD) || cp >= 0x10000);
        if (ok) {
            fwrite(p, 1, (size_t)len, f);
            p += len;
        } else {
            fputc('?', f);
            p += len > 0 ? len : 1;
        }
    }
}
