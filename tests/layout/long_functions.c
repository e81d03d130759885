/* long_functions.c — lists every function definition of the given C files that spans more
 * than LIMIT lines (from the line of its name to its closing brace) without a marker comment
 * directly above it saying why it stays long:
 *
 *     LONG: one switch over the option ids; each case is two lines
 *
 * (the word LONG, a colon and a reason of at least three words, anywhere in the comment that
 * ends right above the function's first line).  Exit 1 when it finds one, so that a long function cannot appear
 * unnoticed (docs/layout.md); --list prints every long function, marked or not.
 *
 * A small scanner, not a parser: it skips comments, string and character literals and
 * preprocessor lines, counts braces, and takes a '{' at file scope whose header ends in ')'
 * as a function body (a struct, enum or initialiser header ends in a name or '=').
 *
 * Usage: long_functions [--list] [--limit N] FILE.c...
 */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEFAULT_LIMIT 100
#define MIN_REASON_WORDS 3 /* "LONG: one switch over the option ids" */

typedef struct {
    const char *path;
    const char *text;
    size_t len;
} source;

static char *read_all(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap + 1);
    size_t got;
    while (buf && (got = fread(buf + n, 1, cap - n, f)) > 0) {
        n += got;
        if (n == cap) {
            char *bigger = realloc(buf, 2 * cap + 1);
            if (!bigger) {
                free(buf);
                buf = NULL;
                break;
            }
            buf = bigger;
            cap *= 2;
        }
    }
    if (ferror(f)) {
        free(buf);
        buf = NULL;
    }
    fclose(f);
    if (buf) buf[n] = '\0';
    *len = n;
    return buf;
}

/* A copy of the text with comments, literals and preprocessor lines blanked to spaces (line
 * breaks kept, so that offsets and line numbers stay), and a mask of the comment bytes. */
static char *blank(const source *s, char *is_comment)
{
    char *out = malloc(s->len + 1);
    if (!out) return NULL;
    memcpy(out, s->text, s->len + 1);
    memset(is_comment, 0, s->len);
    int line_start = 1;
    for (size_t i = 0; i < s->len;) {
        char c = s->text[i];
        if (c == '/' && s->text[i + 1] == '*') {
            size_t j = i + 2;
            while (j < s->len && !(s->text[j] == '*' && s->text[j + 1] == '/')) j++;
            j = j < s->len ? j + 2 : s->len;
            for (size_t k = i; k < j; k++) {
                is_comment[k] = 1;
                if (out[k] != '\n') out[k] = ' ';
            }
            i = j;
            continue;
        }
        if (c == '/' && s->text[i + 1] == '/') {
            while (i < s->len && s->text[i] != '\n') is_comment[i] = 1, out[i++] = ' ';
            continue;
        }
        if (c == '"' || c == '\'') {
            size_t j = i + 1;
            while (j < s->len && s->text[j] != c && s->text[j] != '\n') j += s->text[j] == '\\' ? 2 : 1;
            if (j < s->len && s->text[j] == c) j++;
            for (size_t k = i; k < j && k < s->len; k++)
                if (out[k] != '\n') out[k] = ' ';
            i = j;
            line_start = 0;
            continue;
        }
        if (line_start && c == '#') {
            /* a directive, with its continuation lines */
            while (i < s->len && !(s->text[i] == '\n' && s->text[i - 1] != '\\')) {
                if (out[i] != '\n') out[i] = ' ';
                i++;
            }
            continue;
        }
        if (c == '\n') line_start = 1;
        else if (!isspace((unsigned char)c)) line_start = 0;
        i++;
    }
    return out;
}

static int line_of(const char *text, size_t off)
{
    int n = 1;
    for (size_t i = 0; i < off; i++) n += text[i] == '\n';
    return n;
}

/* The comment that ends right above offset start (only white space between): LONG: in it
 * with a reason after the colon. */
static int marked(const source *s, const char *is_comment, size_t start)
{
    size_t i = start;
    while (i > 0 && isspace((unsigned char)s->text[i - 1])) i--;
    if (i == 0 || !is_comment[i - 1]) return 0;
    size_t end = i;
    while (i > 0 && (is_comment[i - 1] || isspace((unsigned char)s->text[i - 1]))) i--;
    for (size_t k = i; k + 5 < end; k++)
        if (strncmp(s->text + k, "LONG:", 5) == 0) {
            /* a reason, not a bare tag: MIN_REASON_WORDS words of letters after the colon,
             * before the comment ends ("*" and "/" of the comment's markers do not count) */
            int words = 0, in_word = 0;
            for (size_t r = k + 5; r < end; r++) {
                int letter = isalpha((unsigned char)s->text[r]) != 0;
                words += letter && !in_word;
                in_word = letter;
            }
            return words >= MIN_REASON_WORDS;
        }
    return 0;
}

/* Walks the file scope: 0, or the number of unmarked long functions. */
static int scan(const source *s, int limit, int list)
{
    char *is_comment = malloc(s->len + 1);
    char *code = is_comment ? blank(s, is_comment) : NULL;
    if (!code) {
        fprintf(stderr, "long_functions: %s: out of memory\n", s->path);
        free(is_comment);
        return 1;
    }
    int found = 0, depth = 0;
    size_t head = 0; /* where the current file-scope declaration starts */
    for (size_t i = 0; i < s->len; i++) {
        char c = code[i];
        if (depth == 0 && c == ';') head = i + 1;
        if (c == '}' && --depth == 0) head = i + 1;
        if (c != '{') continue;
        if (depth++ > 0) continue;
        size_t k = i;
        while (k > head && isspace((unsigned char)code[k - 1])) k--;
        if (k == head || code[k - 1] != ')') continue; /* struct, enum, initialiser */
        /* the function's name: the identifier before the header's first '(' */
        size_t start = head;
        while (start < k && isspace((unsigned char)code[start])) start++;
        const char *paren = memchr(code + start, '(', k - start);
        size_t ne = (size_t)(paren - code), nb;
        while (ne > start && isspace((unsigned char)code[ne - 1])) ne--;
        nb = ne;
        while (nb > start && (isalnum((unsigned char)code[nb - 1]) || code[nb - 1] == '_')) nb--;
        size_t close = i + 1;
        for (int d = 1; close < s->len && d > 0; close++)
            d += code[close] == '{' ? 1 : code[close] == '}' ? -1 : 0;
        /* from the line that names it to the line of its closing brace */
        int first = line_of(s->text, nb), last = line_of(s->text, close - 1);
        int lines = last - first + 1;
        if (lines > limit) {
            int ok = marked(s, is_comment, start);
            if (list || !ok)
                printf("%s:%d: %.*s: %d lines%s\n", s->path, first, (int)(ne - nb), code + nb, lines,
                       ok ? " (LONG: marked)" : " without a LONG: comment saying why");
            found += !ok;
        }
    }
    free(code);
    free(is_comment);
    return found;
}

int main(int argc, char **argv)
{
    int limit = DEFAULT_LIMIT, list = 0, bad = 0, files = 0;
    for (int a = 1; a < argc; a++) {
        if (strcmp(argv[a], "--list") == 0) {
            list = 1;
            continue;
        }
        if (strcmp(argv[a], "--limit") == 0) {
            char *end = NULL;
            long v = a + 1 < argc ? strtol(argv[a + 1], &end, 10) : 0;
            if (a + 1 >= argc || *end != '\0' || v < 1 || v > 100000) {
                fprintf(stderr, "long_functions: --limit %s is not allowed: a whole number of "
                                "lines from 1 to 100000\n",
                        a + 1 < argc ? argv[a + 1] : "(missing)");
                return 2;
            }
            limit = (int)v;
            a++;
            continue;
        }
        source s = {argv[a], NULL, 0};
        char *text = read_all(argv[a], &s.len);
        if (!text) {
            fprintf(stderr, "long_functions: cannot read %s\n", argv[a]);
            return 2;
        }
        s.text = text;
        bad += scan(&s, limit, list);
        free(text);
        files++;
    }
    if (files == 0) {
        fprintf(stderr, "usage: long_functions [--list] [--limit N] FILE.c...\n");
        return 2;
    }
    if (bad) {
        printf("long_functions: %d function%s over %d lines without a LONG: comment above\n", bad,
               bad == 1 ? "" : "s", limit);
        return 1;
    }
    printf("long_functions: every function over %d lines in %d files says why (LONG:)\n", limit,
           files);
    return 0;
}
