/* test_text.c — base/text.c's UTF-8 checks and cuts: labels cut to a number of characters
 * never split one, mark the cut with U+2026, and stop at the buffer's end on a boundary.
 * Every expected string is written out by hand ("\xC3\xBC" is u-umlaut, 2 bytes; "\xE2\x82\xAC"
 * the euro sign, 3 bytes; "\xF0\x9F\x9A\x97" a car, 4 bytes). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

#include "text.h"

#define ELLIPSIS "\xE2\x80\xA6"

static void test_valid(void **state)
{
    (void)state;
    assert_true(ah_utf8_valid("abc", 3));
    assert_true(ah_utf8_valid("M\xC3\xBCnchen \xE2\x82\xAC \xF0\x9F\x9A\x97", 17));
    assert_true(ah_utf8_valid("", 0));
    assert_false(ah_utf8_valid("\xFF", 1));          /* never a UTF-8 byte */
    assert_false(ah_utf8_valid("ab\xC3", 3));        /* cut short */
    assert_false(ah_utf8_valid("\xC0\xAF", 2));      /* overlong '/' */
    assert_false(ah_utf8_valid("\xED\xA0\x80", 3));  /* a surrogate */
    assert_false(ah_utf8_valid("\x80", 1));          /* a lone continuation byte */
}

static void shorten_is(const char *s, size_t outsz, size_t max_chars, const char *want)
{
    char out[64];
    assert_true(outsz <= sizeof out);
    memset(out, 'Z', sizeof out);
    assert_ptr_equal(ah_utf8_shorten(out, outsz, s, max_chars), out);
    assert_string_equal(out, want);
    assert_true(strlen(out) < outsz);
    assert_true(ah_utf8_valid(out, strlen(out)));
}

static void test_shorten(void **state)
{
    (void)state;
    /* short enough: as it is (5 characters in 5, 6 bytes with the u-umlaut in 5) */
    shorten_is("abcde", 64, 5, "abcde");
    shorten_is("ab\xC3\xBC" "de", 64, 5, "ab\xC3\xBC" "de");
    /* 6 characters in 5: the first 4 and the ellipsis */
    shorten_is("abcdef", 64, 5, "abcd" ELLIPSIS);
    /* the cut falls after the 4th character, the u-umlaut: kept whole */
    shorten_is("abc\xC3\xBC" "ef", 64, 5, "abc\xC3\xBC" ELLIPSIS);
    /* the 5th character is the 4-byte car: not kept, the ellipsis stands for it */
    shorten_is("abcd\xF0\x9F\x9A\x97xyz", 64, 5, "abcd" ELLIPSIS);
    /* one character allowed: only the ellipsis */
    shorten_is("abc", 64, 1, ELLIPSIS);
    /* the buffer is the tighter limit: 8 bytes hold 7, "ab" + euro (3) + "c" = 6 fit... */
    shorten_is("ab\xE2\x82\xAC" "c", 8, 10, "ab\xE2\x82\xAC" "c");
    /* ...and 5 bytes hold 4: "ab" and not the euro's first byte */
    shorten_is("ab\xE2\x82\xAC" "c", 5, 10, "ab");
    /* cut by characters and by the buffer: 20 characters to 10, in 9 bytes: 5 bytes of text
     * (the euro at bytes 3-5 would end at byte 6) and the 3-byte ellipsis */
    shorten_is("ab\xE2\x82\xAC" "cdefghijklmnopqrstu", 9, 10, "ab\xE2\x82\xAC" ELLIPSIS);
    shorten_is("abcd\xE2\x82\xAC" "efghijklmnopqrstu", 9, 10, "abcd" ELLIPSIS);
}

static void test_trim_partial(void **state)
{
    (void)state;
    char a[] = "ab\xE2\x82";    /* the euro cut after 2 of its 3 bytes */
    ah_utf8_trim_partial(a);
    assert_string_equal(a, "ab");
    char b[] = "ab\xC3";        /* the u-umlaut's lead byte alone */
    ah_utf8_trim_partial(b);
    assert_string_equal(b, "ab");
    char c[] = "ab\xC3\xBC";    /* whole: kept */
    ah_utf8_trim_partial(c);
    assert_string_equal(c, "ab\xC3\xBC");
    char d[] = "\xF0\x9F\x9A";  /* 3 of the car's 4 bytes */
    ah_utf8_trim_partial(d);
    assert_string_equal(d, "");
    char e[] = "plain";
    ah_utf8_trim_partial(e);
    assert_string_equal(e, "plain");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_valid),
        cmocka_unit_test(test_shorten),
        cmocka_unit_test(test_trim_partial),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
