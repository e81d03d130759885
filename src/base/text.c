/* text.c — text utilities (see text.h). */
#include "text.h"

#include <ctype.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

size_t ah_edit_distance(const char *a, const char *b)
{
    enum { L = 64 };
    size_t na = strlen(a), nb = strlen(b);
    if (na >= L || nb >= L) return SIZE_MAX;
    size_t d[L + 1][L + 1];
    for (size_t i = 0; i <= na; i++) d[i][0] = i;
    for (size_t j = 0; j <= nb; j++) d[0][j] = j;
    for (size_t i = 1; i <= na; i++)
        for (size_t j = 1; j <= nb; j++) {
            int ai = tolower((unsigned char)a[i - 1]), bj = tolower((unsigned char)b[j - 1]);
            size_t v = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < v) v = d[i][j - 1] + 1;
            if (d[i - 1][j - 1] + (ai != bj) < v) v = d[i - 1][j - 1] + (ai != bj);
            if (i > 1 && j > 1 && ai == tolower((unsigned char)b[j - 2]) &&
                tolower((unsigned char)a[i - 2]) == bj && d[i - 2][j - 2] + 1 < v)
                v = d[i - 2][j - 2] + 1;
            d[i][j] = v;
        }
    return d[na][nb];
}

int ah_ends_with(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && memcmp(s + a - b, suf, b) == 0;
}

int ah_ends_with_nocase(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    if (a < b) return 0;
    for (size_t i = 0; i < b; i++)
        if (tolower((unsigned char)s[a - b + i]) != tolower((unsigned char)suf[i])) return 0;
    return 1;
}

static int is_digit(char c)
{
    return c >= '0' && c <= '9';
}

static int equals_nocase(const char *s, const char *e, const char *word)
{
    size_t n = strlen(word);
    if ((size_t)(e - s) != n) return 0;
    for (size_t i = 0; i < n; i++)
        if (tolower((unsigned char)s[i]) != word[i]) return 0;
    return 1;
}

/* The grammar is checked here, before strtod, so that strtod's extras (hex, "inf", "nan",
 * leading blanks) are refused; if strtod then stops early the locale is not "C". */
ah_num_result ah_parse_decimal(const char *s, size_t n, double *x)
{
    const char *e = s + n;
    if (s == e) return AH_NUM_EMPTY;
    const char *p = s;
    if (*p == '+' || *p == '-') p++;
    if (equals_nocase(p, e, "nan") || equals_nocase(p, e, "inf") || equals_nocase(p, e, "infinity"))
        return AH_NUM_NONFINITE;
    size_t digits = 0;
    for (; p < e && is_digit(*p); p++) digits++;
    if (p < e && *p == '.')
        for (p++; p < e && is_digit(*p); p++) digits++;
    if (digits == 0) return AH_NUM_BAD;
    if (p < e && (*p == 'e' || *p == 'E')) {
        p++;
        if (p < e && (*p == '+' || *p == '-')) p++;
        size_t exp_digits = 0;
        for (; p < e && is_digit(*p); p++) exp_digits++;
        if (exp_digits == 0) return AH_NUM_BAD;
    }
    if (p != e) return AH_NUM_BAD;
    if (n > AH_NUM_MAX_LEN) return AH_NUM_LONG;
    char buf[AH_NUM_MAX_LEN + 1];
    memcpy(buf, s, n);
    buf[n] = '\0';
    char *stop;
    double val = strtod(buf, &stop);
    if (stop != buf + n) return AH_NUM_LOCALE;
    if (!isfinite(val)) return AH_NUM_NONFINITE; /* overflow such as 1e999 */
    *x = val;
    return AH_NUM_OK;
}

int ah_utf8_decode(const unsigned char *p, size_t n, unsigned long *cp)
{
    if (n == 0) return 0;
    unsigned c = p[0];
    int len;
    unsigned long v, min;
    if (c < 0x80) {
        *cp = c;
        return 1;
    } else if ((c & 0xE0) == 0xC0) {
        len = 2, v = c & 0x1F, min = 0x80;
    } else if ((c & 0xF0) == 0xE0) {
        len = 3, v = c & 0x0F, min = 0x800;
    } else if ((c & 0xF8) == 0xF0) {
        len = 4, v = c & 0x07, min = 0x10000;
    } else {
        return 0; /* a continuation byte, or F8-FF */
    }
    if ((size_t)len > n) return 0;
    for (int i = 1; i < len; i++) {
        if ((p[i] & 0xC0) != 0x80) return 0;
        v = (v << 6) | (p[i] & 0x3F);
    }
    if (v < min || v > 0x10FFFF || (v >= 0xD800 && v <= 0xDFFF)) return 0;
    *cp = v;
    return len;
}

int ah_utf8_valid(const char *s, size_t n)
{
    const unsigned char *p = (const unsigned char *)s;
    unsigned long cp;
    for (size_t i = 0; i < n;) {
        int l = ah_utf8_decode(p + i, n - i, &cp);
        if (l == 0) return 0;
        i += (size_t)l;
    }
    return 1;
}

char *ah_utf8_shorten(char *out, size_t outsz, const char *s, size_t max_chars)
{
    static const char ellipsis[] = "\xE2\x80\xA6"; /* U+2026 */
    if (outsz == 0) return out;
    size_t n = strlen(s), chars = 0, keep = 0, i = 0;
    /* keep: where the first max_chars - 1 characters end; i: the first max_chars */
    while (i < n && chars < max_chars) {
        size_t l = 1;
        while (i + l < n && ((unsigned char)s[i + l] & 0xC0) == 0x80) l++;
        if (chars + 1 < max_chars) keep = i + l;
        i += l;
        chars++;
    }
    int cut = i < n;
    size_t len = cut ? keep : n;
    size_t room = outsz - 1 - (cut ? sizeof ellipsis - 1 : 0);
    if (outsz - 1 < (cut ? sizeof ellipsis - 1 : 0)) room = 0, cut = 0;
    if (len > room) { /* the buffer is the tighter limit: back off to a character boundary */
        len = room;
        while (len > 0 && ((unsigned char)s[len] & 0xC0) == 0x80) len--;
    }
    memcpy(out, s, len);
    if (cut) memcpy(out + len, ellipsis, sizeof ellipsis - 1), len += sizeof ellipsis - 1;
    out[len] = '\0';
    return out;
}

void ah_utf8_trim_partial(char *s)
{
    size_t n = strlen(s), i = n, k = 0;
    while (i > 0 && k < 3 && ((unsigned char)s[i - 1] & 0xC0) == 0x80) i--, k++;
    if (i == 0) return;
    unsigned char c = (unsigned char)s[i - 1];
    size_t need = (c & 0xE0) == 0xC0 ? 2 : (c & 0xF0) == 0xE0 ? 3 : (c & 0xF8) == 0xF0 ? 4 : 1;
    if (c >= 0x80 && n - (i - 1) < need) s[i - 1] = '\0';
}
