/* text.h — small text utilities shared by every layer: the edit distance of the "did you
 * mean" suggestions, suffix tests, the one grammar of numbers written as text (command
 * line and CSV files alike), and UTF-8 checks and cuts that never split a character. */
#ifndef AH_TEXT_H
#define AH_TEXT_H

#include <stddef.h>

/* Optimal-string-alignment distance between a and b, ignoring ASCII case: Levenshtein plus
 * adjacent transpositions, the commonest typing slips; for the "did you mean" of unknown
 * fields, options, modes and columns.  SIZE_MAX when either string has 64 bytes or more. */
size_t ah_edit_distance(const char *a, const char *b);

/* 1 when s ends with suf: byte for byte, or ignoring ASCII case (".CSV" ends with ".csv"). */
int ah_ends_with(const char *s, const char *suf);
int ah_ends_with_nocase(const char *s, const char *suf);

/* The number grammar of every number read as text: a plain decimal,
 * [+-]digits[.digits][(e|E)[+-]digits] with at least one digit before the exponent and '.'
 * the only decimal point whatever the locale.  strtod's extras are refused: hexadecimal,
 * "inf", "nan", blanks.  Values that overflow to infinity are AH_NUM_NONFINITE. */
typedef enum {
    AH_NUM_OK,
    AH_NUM_EMPTY,     /* nothing there */
    AH_NUM_BAD,       /* not the grammar above */
    AH_NUM_NONFINITE, /* nan, inf, or beyond the range of a double (1e999) */
    AH_NUM_LONG,      /* more than AH_NUM_MAX_LEN characters */
    AH_NUM_LOCALE     /* the grammar is right but strtod stopped early: a non-"C" locale */
} ah_num_result;

#define AH_NUM_MAX_LEN 63

/* Parses the n bytes at s (no terminator needed); *x is set only on AH_NUM_OK. */
ah_num_result ah_parse_decimal(const char *s, size_t n, double *x);

/* The UTF-8 sequence at p (n bytes available): its length 1-4 with the code point in *cp, or
 * 0 when it is not well-formed (RFC 3629: no overlong forms, no surrogates U+D800-U+DFFF,
 * nothing above U+10FFFF, no truncated sequence). */
int ah_utf8_decode(const unsigned char *p, size_t n, unsigned long *cp);

/* 1 when the n bytes at s are well-formed UTF-8 throughout (ah_utf8_decode's rules). */
int ah_utf8_valid(const char *s, size_t n);

/* s (well-formed UTF-8) cut to at most max_chars (>= 1) characters for a label: s itself when it is
 * short enough, else its first max_chars - 1 characters and "…" (U+2026), never a partial
 * character; always terminated within outsz bytes (cut earlier, on a character boundary, when
 * outsz is the tighter limit).  Returns out. */
char *ah_utf8_shorten(char *out, size_t outsz, const char *s, size_t max_chars);

/* Removes a character cut short at the end of s (what snprintf leaves when it truncates
 * UTF-8 text to its buffer); well-formed text is left as it is. */
void ah_utf8_trim_partial(char *s);

#endif
