/* report.c — atomic output files, the time-series CSV writer and reader, the summary JSON and
 * the human energy-balance tables (see report.h).
 *
 * The CSV is written with a Grisu2 double formatter (Loitsch 2010, after Milo Yip's public
 * domain rendering): printf's %g costs about 200 ns per number here, which is 4-6 us for a row
 * of 22 doubles; Grisu2 needs integer arithmetic only, and what it writes always reads back
 * to the same double, so the CSV loses nothing against the JSON.
 */
#include "report.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <signal.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "text.h"
#include "units.h"

/* ---- atomic output files ------------------------------------------------------------------ */

#define AH_OUT_BUFSIZE (64 * 1024)

static const char tmp_suffix[] = ".tmpXXXXXX";

static int is_stdout_path(const char *path)
{
    return strcmp(path, "-") == 0;
}

/* The registry of temporaries, for the signal handler.  Every temporary this process has open (a file's, or a report directory being built) is
 * listed here so that SIGINT or SIGTERM can remove it before the process dies.  The slots
 * are fixed buffers and each is published by setting `used` last, so the handler reads only
 * complete paths and calls only async-signal-safe functions (unlink, rmdir, signal, raise).
 * Entries are removed newest first: the files of a report directory go before the
 * directory.  One thread writes outputs (the program is single-threaded around them). */

#define TMP_SLOTS 128 /* a report of 8 runs tracks 89 files */
#define TMP_PATH 4096

typedef struct {
    volatile sig_atomic_t used; /* 0 free, 1 a file, 2 a directory */
    char path[TMP_PATH];
} tmp_slot;

static tmp_slot tmp_slots[TMP_SLOTS];

int ah_out_register_temp(const char *path, int is_dir)
{
    if (!path || strlen(path) >= TMP_PATH) return -1;
    for (int i = 0; i < TMP_SLOTS; i++) {
        if (tmp_slots[i].used) continue;
        memcpy(tmp_slots[i].path, path, strlen(path) + 1);
        tmp_slots[i].used = is_dir ? 2 : 1;
        return i;
    }
    return -1;
}

void ah_out_unregister_temp(int slot)
{
    if (slot >= 0 && slot < TMP_SLOTS) tmp_slots[slot].used = 0;
}

static void remove_temps(void)
{
    for (int pass = 1; pass <= 2; pass++) /* files first, then the directories they were in */
        for (int i = TMP_SLOTS - 1; i >= 0; i--) {
            if (tmp_slots[i].used != pass) continue;
            if (pass == 1)
                unlink(tmp_slots[i].path);
            else
                rmdir(tmp_slots[i].path);
            tmp_slots[i].used = 0;
        }
}

static void on_fatal_signal(int sig)
{
    remove_temps();
    signal(sig, SIG_DFL);
    raise(sig); /* die of the signal, so the caller sees 130 / 143 */
}

void ah_out_cleanup_on_signals(void)
{
    static const int sigs[] = {SIGINT, SIGTERM, SIGHUP};
    for (size_t i = 0; i < sizeof sigs / sizeof sigs[0]; i++) {
        struct sigaction old, sa;
        if (sigaction(sigs[i], NULL, &old) != 0) continue;
        if (old.sa_handler == SIG_IGN) continue; /* nohup: stays ignored */
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_fatal_signal;
        sigemptyset(&sa.sa_mask);
        sigaction(sigs[i], &sa, NULL);
    }
}

/* Follows path through symbolic links to the node a plain open() would write: the final
 * target, which need not exist yet (a dangling link names the file to create).  Relative link
 * contents are resolved against the link's own directory.  Returns a malloc'ed path. */
static char *follow_links(const char *path, char *err, size_t errsz)
{
    char *cur = strdup(path);
    for (int hops = 0; cur; hops++) {
        struct stat st;
        if (lstat(cur, &st) != 0 || !S_ISLNK(st.st_mode)) return cur;
        if (hops >= 40) {
            ah_errf(AH_ERR_IO, err, errsz, "cannot write '%s': %s", path, strerror(ELOOP));
            free(cur);
            return NULL;
        }
        char target[TMP_PATH];
        ssize_t n = readlink(cur, target, sizeof target - 1);
        if (n < 0) {
            int e = errno;
            ah_errf(AH_ERR_IO, err, errsz, "cannot write '%s': %s", path, strerror(e));
            free(cur);
            return NULL;
        }
        target[n] = '\0';
        char *next;
        const char *slash = strrchr(cur, '/');
        if (target[0] == '/' || !slash) {
            next = strdup(target);
        } else {
            size_t d = (size_t)(slash - cur) + 1;
            next = malloc(d + (size_t)n + 1);
            if (next) {
                memcpy(next, cur, d);
                memcpy(next + d, target, (size_t)n + 1);
            }
        }
        free(cur);
        cur = next;
    }
    ah_errf(AH_ERR_NOMEM, err, errsz, "cannot write '%s': out of memory", path);
    return NULL;
}

/* Creates the temporary beside path: its fd in *fd and its malloc'ed name in *tmp_out.  A
 * directory at path is refused here: rename would only fail after the whole run. */
static ah_status make_temp(const char *path, int *fd, char **tmp_out, char *err, size_t errsz)
{
    *tmp_out = NULL;
    *fd = -1;
    if (!path || !*path) return ah_errf(AH_ERR_IO, err, errsz, "the output path is empty");
    struct stat st;
    if (stat(path, &st) == 0 && S_ISDIR(st.st_mode))
        return ah_errf(AH_ERR_IO, err, errsz, "cannot write '%s': it is a directory", path);
    size_t n = strlen(path);
    char *tmp = malloc(n + sizeof tmp_suffix);
    if (!tmp) return ah_errf(AH_ERR_NOMEM, err, errsz, "cannot write '%s': out of memory", path);
    memcpy(tmp, path, n);
    memcpy(tmp + n, tmp_suffix, sizeof tmp_suffix);
    *fd = mkstemp(tmp);
    if (*fd < 0) {
        int e = errno;
        free(tmp);
        return ah_errf(AH_ERR_IO, err, errsz,
                       "cannot write '%s': creating a temporary file beside it failed: %s", path,
                       strerror(e));
    }
    *tmp_out = tmp;
    return AH_OK;
}

/* mkstemp creates 0600; a result file should get the mode an ordinary create would give (or
 * keep the mode of the file it replaces).  umask can only be read by setting it, which is
 * fine in this single-threaded program. */
static void set_final_mode(int fd, const char *path)
{
    struct stat st;
    mode_t mode;
    if (stat(path, &st) == 0 && S_ISREG(st.st_mode)) {
        mode = st.st_mode & 07777;
    } else {
        mode_t mask = umask(0);
        umask(mask);
        mode = 0666 & ~mask;
    }
    (void)fchmod(fd, mode);
}

static void out_release(ah_out *o)
{
    if (o->tmp) ah_out_unregister_temp(o->slot); /* a zeroed ah_out owns no slot */
    free(o->path);
    free(o->tmp);
    free(o->buf);
    memset(o, 0, sizeof *o);
    o->slot = -1;
}

/* A node that is neither a regular file nor a directory (a device, a FIFO, a socket): it is
 * written through, never replaced. */
static int is_special(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode);
}

ah_status ah_out_open(ah_out *o, const char *path, char *err, size_t errsz)
{
    memset(o, 0, sizeof *o);
    o->slot = -1;
    if (path && is_stdout_path(path)) {
        o->f = stdout;
        return AH_OK;
    }
    if (!path || !*path) return ah_errf(AH_ERR_IO, err, errsz, "the output path is empty");
    char *target = follow_links(path, err, errsz);
    if (!target) return AH_ERR_IO;
    int fd;
    char *tmp = NULL;
    if (is_special(target)) {
        /* a FIFO's open waits for its reader, as a shell redirection does */
        fd = open(target, O_WRONLY | O_NOCTTY);
        if (fd < 0) {
            int e = errno;
            free(target);
            return ah_errf(AH_ERR_IO, err, errsz, "cannot write '%s': %s", path, strerror(e));
        }
    } else {
        ah_status st = make_temp(target, &fd, &tmp, err, errsz);
        if (st) {
            free(target);
            return st;
        }
        set_final_mode(fd, target);
        o->slot = ah_out_register_temp(tmp, 0);
    }
    o->tmp = tmp;
    o->path = target;
    o->buf = malloc(AH_OUT_BUFSIZE);
    o->f = o->buf ? fdopen(fd, "w") : NULL;
    if (!o->f) {
        int e = o->buf ? errno : ENOMEM;
        close(fd);
        if (tmp) unlink(tmp);
        out_release(o);
        return ah_errf(e == ENOMEM ? AH_ERR_NOMEM : AH_ERR_IO, err, errsz,
                       "cannot write '%s': %s", path, strerror(e));
    }
    setvbuf(o->f, o->buf, _IOFBF, AH_OUT_BUFSIZE);
    return AH_OK;
}

/* Flushes and closes a stream that is not renamed anywhere (stdout, a device, a FIFO). */
static ah_status commit_direct(ah_out *o, char *err, size_t errsz)
{
    int e = 0;
    if (fflush(o->f) != 0) e = errno;
    int bad = e != 0 || ferror(o->f);
    if (o->path && fclose(o->f) != 0 && !bad) e = errno, bad = 1;
    char name[TMP_PATH];
    snprintf(name, sizeof name, "%s", o->path ? o->path : "standard output");
    int std = !o->path;
    out_release(o);
    if (!bad) return AH_OK;
    const char *what = std ? "standard output" : name;
    if (e) return ah_errf(AH_ERR_IO, err, errsz, "writing to %s%s%s failed: %s", std ? "" : "'",
                          what, std ? "" : "'", strerror(e));
    return ah_errf(AH_ERR_IO, err, errsz, "writing to %s%s%s failed", std ? "" : "'", what,
                   std ? "" : "'");
}

ah_status ah_out_commit(ah_out *o, char *err, size_t errsz)
{
    if (!o->f) return ah_errf(AH_ERR_IO, err, errsz, "the output was already closed");
    if (!o->tmp) return commit_direct(o, err, errsz);
    int e = 0, earlier = 0;
    if (fflush(o->f) != 0)
        e = errno;
    else if (ferror(o->f))
        earlier = 1;
    /* the rename is only atomic for the data if the data is on disk first; EINVAL: the
     * filesystem cannot sync, which is no write error */
    else if (fsync(fileno(o->f)) != 0 && errno != EINVAL)
        e = errno;
    if (fclose(o->f) != 0 && !e && !earlier) e = errno;
    o->f = NULL;
    /* a regular file (or nothing) was at the path when it was opened; if something else has
     * been put there since, it is not replaced */
    if (!e && !earlier && is_special(o->path)) {
        unlink(o->tmp);
        ah_errf(AH_ERR_IO, err, errsz,
                "cannot write '%s': it became a device or FIFO while the run wrote; not replaced",
                o->path);
        out_release(o);
        return AH_ERR_IO;
    }
    if (!e && !earlier && rename(o->tmp, o->path) != 0) {
        int re = errno;
        unlink(o->tmp);
        ah_errf(AH_ERR_IO, err, errsz, "cannot write '%s': renaming '%s' onto it failed: %s",
                o->path, o->tmp, strerror(re));
        out_release(o);
        return AH_ERR_IO;
    }
    if (e || earlier) {
        unlink(o->tmp);
        if (e)
            ah_errf(AH_ERR_IO, err, errsz, "writing '%s' failed: %s", o->path, strerror(e));
        else
            ah_errf(AH_ERR_IO, err, errsz, "writing '%s' failed (a buffered write failed)",
                    o->path);
        out_release(o);
        return AH_ERR_IO;
    }
    out_release(o);
    return AH_OK;
}

void ah_out_abort(ah_out *o)
{
    if (o->f && o->f != stdout) fclose(o->f);
    if (o->tmp) unlink(o->tmp);
    out_release(o);
}

ah_status ah_out_check_writable(const char *path, char *err, size_t errsz)
{
    if (path && is_stdout_path(path)) return AH_OK;
    if (!path || !*path) return ah_errf(AH_ERR_IO, err, errsz, "the output path is empty");
    char *target = follow_links(path, err, errsz);
    if (!target) return AH_ERR_IO;
    if (is_special(target)) {
        /* opening a FIFO would wait for its reader: ask for permission instead */
        int ok = access(target, W_OK) == 0;
        int e = errno;
        free(target);
        if (ok) return AH_OK;
        return ah_errf(AH_ERR_IO, err, errsz, "cannot write '%s': %s", path, strerror(e));
    }
    char *tmp;
    int fd;
    ah_status st = make_temp(target, &fd, &tmp, err, errsz);
    free(target);
    if (st) return st;
    close(fd);
    unlink(tmp);
    free(tmp);
    return AH_OK;
}

/* ---- Grisu2 double formatting ------------------------------------------------------------- */

typedef struct {
    uint64_t f;
    int e;
} diyfp;

#define DP_HIDDEN ((uint64_t)1 << 52)
#define DP_SIGNIFICAND (DP_HIDDEN - 1)

/* 10^k for k = -348, -340, ..., 340 as normalised 64-bit significands, rounded to nearest
 * (generated with exact rational arithmetic). */
static const diyfp cached_powers[87] = {
    {0xfa8fd5a0081c0288u, -1220}, {0xbaaee17fa23ebf76u, -1193}, {0x8b16fb203055ac76u, -1166},
    {0xcf42894a5dce35eau, -1140}, {0x9a6bb0aa55653b2du, -1113}, {0xe61acf033d1a45dfu, -1087},
    {0xab70fe17c79ac6cau, -1060}, {0xff77b1fcbebcdc4fu, -1034}, {0xbe5691ef416bd60cu, -1007},
    {0x8dd01fad907ffc3cu, -980}, {0xd3515c2831559a83u, -954}, {0x9d71ac8fada6c9b5u, -927},
    {0xea9c227723ee8bcbu, -901}, {0xaecc49914078536du, -874}, {0x823c12795db6ce57u, -847},
    {0xc21094364dfb5637u, -821}, {0x9096ea6f3848984fu, -794}, {0xd77485cb25823ac7u, -768},
    {0xa086cfcd97bf97f4u, -741}, {0xef340a98172aace5u, -715}, {0xb23867fb2a35b28eu, -688},
    {0x84c8d4dfd2c63f3bu, -661}, {0xc5dd44271ad3cdbau, -635}, {0x936b9fcebb25c996u, -608},
    {0xdbac6c247d62a584u, -582}, {0xa3ab66580d5fdaf6u, -555}, {0xf3e2f893dec3f126u, -529},
    {0xb5b5ada8aaff80b8u, -502}, {0x87625f056c7c4a8bu, -475}, {0xc9bcff6034c13053u, -449},
    {0x964e858c91ba2655u, -422}, {0xdff9772470297ebdu, -396}, {0xa6dfbd9fb8e5b88fu, -369},
    {0xf8a95fcf88747d94u, -343}, {0xb94470938fa89bcfu, -316}, {0x8a08f0f8bf0f156bu, -289},
    {0xcdb02555653131b6u, -263}, {0x993fe2c6d07b7facu, -236}, {0xe45c10c42a2b3b06u, -210},
    {0xaa242499697392d3u, -183}, {0xfd87b5f28300ca0eu, -157}, {0xbce5086492111aebu, -130},
    {0x8cbccc096f5088ccu, -103}, {0xd1b71758e219652cu, -77}, {0x9c40000000000000u, -50},
    {0xe8d4a51000000000u, -24}, {0xad78ebc5ac620000u, 3}, {0x813f3978f8940984u, 30},
    {0xc097ce7bc90715b3u, 56}, {0x8f7e32ce7bea5c70u, 83}, {0xd5d238a4abe98068u, 109},
    {0x9f4f2726179a2245u, 136}, {0xed63a231d4c4fb27u, 162}, {0xb0de65388cc8ada8u, 189},
    {0x83c7088e1aab65dbu, 216}, {0xc45d1df942711d9au, 242}, {0x924d692ca61be758u, 269},
    {0xda01ee641a708deau, 295}, {0xa26da3999aef774au, 322}, {0xf209787bb47d6b85u, 348},
    {0xb454e4a179dd1877u, 375}, {0x865b86925b9bc5c2u, 402}, {0xc83553c5c8965d3du, 428},
    {0x952ab45cfa97a0b3u, 455}, {0xde469fbd99a05fe3u, 481}, {0xa59bc234db398c25u, 508},
    {0xf6c69a72a3989f5cu, 534}, {0xb7dcbf5354e9beceu, 561}, {0x88fcf317f22241e2u, 588},
    {0xcc20ce9bd35c78a5u, 614}, {0x98165af37b2153dfu, 641}, {0xe2a0b5dc971f303au, 667},
    {0xa8d9d1535ce3b396u, 694}, {0xfb9b7cd9a4a7443cu, 720}, {0xbb764c4ca7a44410u, 747},
    {0x8bab8eefb6409c1au, 774}, {0xd01fef10a657842cu, 800}, {0x9b10a4e5e9913129u, 827},
    {0xe7109bfba19c0c9du, 853}, {0xac2820d9623bf429u, 880}, {0x80444b5e7aa7cf85u, 907},
    {0xbf21e44003acdd2du, 933}, {0x8e679c2f5e44ff8fu, 960}, {0xd433179d9c8cb841u, 986},
    {0x9e19db92b4e31ba9u, 1013}, {0xeb96bf6ebadf77d9u, 1039}, {0xaf87023b9bf0ee6bu, 1066},
};

static const uint32_t pow10_32[10] = {
    1u, 10u, 100u, 1000u, 10000u, 100000u, 1000000u, 10000000u, 100000000u, 1000000000u,
};

static diyfp diyfp_mul(diyfp x, diyfp y)
{
    const uint64_t m32 = 0xFFFFFFFFu;
    uint64_t a = x.f >> 32, b = x.f & m32, c = y.f >> 32, d = y.f & m32;
    uint64_t ac = a * c, bc = b * c, ad = a * d, bd = b * d;
    uint64_t tmp = (bd >> 32) + (ad & m32) + (bc & m32);
    tmp += (uint64_t)1 << 31; /* round the discarded low half */
    diyfp r = {ac + (ad >> 32) + (bc >> 32) + (tmp >> 32), x.e + y.e + 64};
    return r;
}

static diyfp diyfp_normalize(diyfp x)
{
    while (!(x.f & ((uint64_t)1 << 63))) {
        x.f <<= 1;
        x.e--;
    }
    return x;
}

/* The boundaries m-, m+ of the interval of reals that round to v, on m+'s exponent. */
static void diyfp_boundaries(diyfp v, diyfp *mi, diyfp *pl)
{
    diyfp p = {(v.f << 1) + 1, v.e - 1};
    while (!(p.f & (DP_HIDDEN << 1))) {
        p.f <<= 1;
        p.e--;
    }
    p.f <<= 64 - 52 - 2;
    p.e -= 64 - 52 - 2;
    /* at a power of two the gap below is half the gap above */
    diyfp m = v.f == DP_HIDDEN ? (diyfp){(v.f << 2) - 1, v.e - 2}
                               : (diyfp){(v.f << 1) - 1, v.e - 1};
    m.f <<= m.e - p.e;
    m.e = p.e;
    *mi = m;
    *pl = p;
}

static diyfp cached_power(int e, int *K)
{
    double dk = (-61 - e) * 0.30102999566398114 + 347;
    int k = (int)dk;
    if (dk - k > 0.0) k++;
    int index = (k >> 3) + 1;
    *K = -(-348 + index * 8);
    return cached_powers[index];
}

static int count_digits(uint32_t n)
{
    int d = 1;
    while (d < 10 && n >= pow10_32[d]) d++;
    return d;
}

/* Moves the last digit towards w while staying inside the interval (delta - rest >=
 * ten_kappa), which keeps the round trip whatever wp_w is. */
static void grisu_round(char *buf, int len, uint64_t delta, uint64_t rest, uint64_t ten_kappa,
                        uint64_t wp_w)
{
    while (rest < wp_w && delta - rest >= ten_kappa &&
           (rest + ten_kappa < wp_w || wp_w - rest > rest + ten_kappa - wp_w)) {
        buf[len - 1]--;
        rest += ten_kappa;
    }
}

static void digit_gen(diyfp w, diyfp mp, uint64_t delta, char *buf, int *len, int *K)
{
    static const uint64_t pow10_64[20] = {
        1ull, 10ull, 100ull, 1000ull, 10000ull, 100000ull, 1000000ull, 10000000ull,
        100000000ull, 1000000000ull, 10000000000ull, 100000000000ull, 1000000000000ull,
        10000000000000ull, 100000000000000ull, 1000000000000000ull, 10000000000000000ull,
        100000000000000000ull, 1000000000000000000ull, 10000000000000000000ull,
    };
    const diyfp one = {(uint64_t)1 << -mp.e, mp.e};
    const uint64_t wp_w = mp.f - w.f;
    uint32_t p1 = (uint32_t)(mp.f >> -one.e);
    uint64_t p2 = mp.f & (one.f - 1);
    int kappa = count_digits(p1);
    *len = 0;
    while (kappa > 0) {
        uint32_t d = p1 / pow10_32[kappa - 1];
        p1 %= pow10_32[kappa - 1];
        if (d || *len) buf[(*len)++] = (char)('0' + d);
        kappa--;
        uint64_t tmp = ((uint64_t)p1 << -one.e) + p2;
        if (tmp <= delta) {
            *K += kappa;
            grisu_round(buf, *len, delta, tmp, (uint64_t)pow10_32[kappa] << -one.e, wp_w);
            return;
        }
    }
    for (;;) {
        p2 *= 10;
        delta *= 10;
        char d = (char)(p2 >> -one.e);
        if (d || *len) buf[(*len)++] = (char)('0' + d);
        p2 &= one.f - 1;
        kappa--;
        if (p2 < delta) {
            *K += kappa;
            int index = -kappa;
            grisu_round(buf, *len, delta, p2, one.f, wp_w * (index < 20 ? pow10_64[index] : 0));
            return;
        }
    }
}

/* Digits of x > 0 (finite) into buf, value = digits * 10^K. */
static int grisu2(double x, char *buf, int *K)
{
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    int be = (int)((u >> 52) & 0x7FF);
    uint64_t sig = u & DP_SIGNIFICAND;
    diyfp v = be ? (diyfp){sig + DP_HIDDEN, be - 1075} : (diyfp){sig, -1074};
    diyfp wm, wp;
    diyfp_boundaries(v, &wm, &wp);
    diyfp c = cached_power(wp.e, K);
    diyfp w = diyfp_mul(diyfp_normalize(v), c);
    diyfp wpc = diyfp_mul(wp, c), wmc = diyfp_mul(wm, c);
    wmc.f++;
    wpc.f--;
    int len;
    digit_gen(w, wpc, wpc.f - wmc.f, buf, &len, K);
    return len;
}

size_t ah_format_double(char *out, double x)
{
    char *p = out;
    if (isnan(x)) {
        memcpy(out, "nan", 4);
        return 3;
    }
    if (signbit(x)) {
        *p++ = '-';
        x = -x;
    }
    if (isinf(x)) {
        memcpy(p, "inf", 4);
        return (size_t)(p - out) + 3;
    }
    if (x == 0.0) {
        *p++ = '0';
        *p = '\0';
        return (size_t)(p - out);
    }
    char d[24];
    int K;
    int len = grisu2(x, d, &K);
    int kk = len + K; /* 10^(kk-1) <= x < 10^kk */
    if (K >= 0 && kk <= 17) {
        /* an integer: digits then zeros, no exponent */
        memcpy(p, d, (size_t)len);
        p += len;
        for (int i = 0; i < K; i++) *p++ = '0';
    } else if (kk > 0 && kk <= 17) {
        memcpy(p, d, (size_t)kk);
        p += kk;
        *p++ = '.';
        memcpy(p, d + kk, (size_t)(len - kk));
        p += len - kk;
    } else if (kk > -5 && kk <= 0) {
        *p++ = '0';
        *p++ = '.';
        for (int i = 0; i < -kk; i++) *p++ = '0';
        memcpy(p, d, (size_t)len);
        p += len;
    } else {
        *p++ = d[0];
        if (len > 1) {
            *p++ = '.';
            memcpy(p, d + 1, (size_t)(len - 1));
            p += len - 1;
        }
        *p++ = 'e';
        int ex = kk - 1;
        if (ex < 0) {
            *p++ = '-';
            ex = -ex;
        }
        if (ex >= 100) *p++ = (char)('0' + ex / 100);
        if (ex >= 10) *p++ = (char)('0' + ex / 10 % 10);
        *p++ = (char)('0' + ex % 10);
    }
    *p = '\0';
    return (size_t)(p - out);
}

/* ---- time-series CSV ---------------------------------------------------------------------- */

static const char *const ts_names[AH_TS_NCOLS] = {
    "time_s",           "target_speed_mps",   "speed_mps",          "accel_mps2",
    "force_demand_N",   "force_engine_N",     "force_brake_N",      "engine_speed_radps",
    "engine_torque_Nm", "friction_torque_Nm", "gear",               "mode",
    "requested_mode",   "clutch",             "fit",                "fuel_rate_kgps",
    "fuel_mass_kg",     "tank_pressure_Pa",   "tank_temperature_K", "tank_mass_kg",
    "tank_flow_kgps",   "tank_soc_mass",      "distance_m",         "intake_pressure_Pa",
    "charging_close_m3", "peak_pressure_Pa",  "tank_soc_pressure",  "tank_soc_exergy",
    "torque_demand_Nm", "engine_power_W",     "wheel_power_W",      "brake_power_W",
    "clutch_slip_power_W", "driveline_loss_W", "tank_enthalpy_rate_W", "tank_exergy_rate_W",
};

/* The same names joined, as one constant for the writer (test_csv_header checks they agree). */
static const char ts_header[] =
    "time_s,target_speed_mps,speed_mps,accel_mps2,force_demand_N,force_engine_N,force_brake_N,"
    "engine_speed_radps,engine_torque_Nm,friction_torque_Nm,gear,mode,requested_mode,clutch,"
    "fit,fuel_rate_kgps,fuel_mass_kg,tank_pressure_Pa,tank_temperature_K,tank_mass_kg,"
    "tank_flow_kgps,tank_soc_mass,distance_m,intake_pressure_Pa,charging_close_m3,"
    "peak_pressure_Pa,tank_soc_pressure,tank_soc_exergy,torque_demand_Nm,engine_power_W,"
    "wheel_power_W,brake_power_W,clutch_slip_power_W,driveline_loss_W,tank_enthalpy_rate_W,"
    "tank_exergy_rate_W";

static const char *const fit_names[] = {"exact", "clamped_max", "clamped_min"};
#define FIT_COUNT 3
#define CLUTCH_COUNT 3

const char *ah_timeseries_column_name(int col)
{
    return col >= 0 && col < AH_TS_NCOLS ? ts_names[col] : NULL;
}

int ah_timeseries_column_index(const char *name)
{
    for (int i = 0; i < AH_TS_NCOLS; i++)
        if (strcmp(name, ts_names[i]) == 0) return i;
    /* the mass-based state of charge was "soc" in 0.1.0: still readable for one release */
    if (strcmp(name, "soc") == 0) return AH_TS_SOC_MASS;
    return -1;
}

const char *ah_timeseries_header(void)
{
    return ts_header;
}

const char *ah_fit_name(ah_load_fit fit)
{
    return (int)fit >= 0 && (int)fit < FIT_COUNT ? fit_names[fit] : "?";
}

/* The header line: the built-in columns, then the signals' names (sig may be NULL). */
static int write_header(ah_ts_writer *w, const ah_sim_signals *sig)
{
    w->n_signals = sig ? sig->n : 0;
    errno = 0;
    int bad = ferror(w->f) || fputs(ts_header, w->f) == EOF;
    for (int i = 0; !bad && i < w->n_signals; i++)
        bad = putc(',', w->f) == EOF || fputs(sig->name[i], w->f) == EOF;
    if (bad || putc('\n', w->f) == EOF) {
        w->err_no = errno ? errno : EIO;
        return -1;
    }
    return 0;
}

ah_status ah_timeseries_begin_signals(ah_ts_writer *w, FILE *f, const ah_sim_signals *sig,
                                      char *err, size_t errsz)
{
    w->f = f;
    w->rows = 0;
    w->err_no = 0;
    w->pending = 0;
    if (write_header(w, sig))
        return ah_errf(AH_ERR_IO, err, errsz, "writing the time-series header failed: %s",
                       strerror(w->err_no));
    return AH_OK;
}

ah_status ah_timeseries_begin(ah_ts_writer *w, FILE *f, char *err, size_t errsz)
{
    return ah_timeseries_begin_signals(w, f, NULL, err, errsz);
}

void ah_timeseries_begin_lazy(ah_ts_writer *w, FILE *f)
{
    w->f = f;
    w->rows = 0;
    w->err_no = 0;
    w->pending = 1;
    w->n_signals = 0;
}

ah_status ah_timeseries_end(ah_ts_writer *w, char *err, size_t errsz)
{
    if (w->pending && !w->err_no) {
        w->pending = 0;
        if (write_header(w, NULL))
            return ah_errf(AH_ERR_IO, err, errsz, "writing the time-series header failed: %s",
                           strerror(w->err_no));
    }
    return w->err_no ? AH_ERR_IO : AH_OK;
}

static char *put_double(char *p, double x)
{
    if (!isnan(x)) p += ah_format_double(p, x);
    *p++ = ',';
    return p;
}

static char *put_str(char *p, const char *s)
{
    size_t n = strlen(s);
    memcpy(p, s, n);
    p += n;
    *p++ = ',';
    return p;
}

static char *put_int(char *p, int v)
{
    char tmp[12];
    int n = 0;
    unsigned u = v < 0 ? 0u - (unsigned)v : (unsigned)v;
    if (v < 0) *p++ = '-';
    do {
        tmp[n++] = (char)('0' + u % 10);
        u /= 10;
    } while (u);
    while (n) *p++ = tmp[--n];
    *p++ = ',';
    return p;
}

ah_status ah_timeseries_row(void *ud, const ah_sim_row *r)
{
    ah_ts_writer *w = ud;
    if (w->err_no) return AH_ERR_IO;
    if (w->pending) {
        w->pending = 0;
        if (write_header(w, r->signals)) return AH_ERR_IO;
    }
    /* 31 numbers of at most 25 characters, 4 names of at most 12, an int, commas; the
     * signals */
    char line[(AH_TS_NCOLS + AH_SIM_MAX_SIGNALS) * AH_FMT_DOUBLE_SIZE];
    char *p = line;
    p = put_double(p, r->t);
    p = put_double(p, r->target_speed);
    p = put_double(p, r->speed);
    p = put_double(p, r->accel);
    p = put_double(p, r->force_demand);
    p = put_double(p, r->force_engine);
    p = put_double(p, r->force_brake);
    p = put_double(p, r->engine_speed);
    p = put_double(p, r->engine_torque);
    p = put_double(p, r->friction_torque);
    p = put_int(p, r->gear);
    p = put_str(p, ah_mode_name(r->mode));
    p = put_str(p, ah_mode_name(r->requested));
    p = put_str(p, ah_clutch_name(r->clutch));
    p = put_str(p, ah_fit_name(r->fit));
    p = put_double(p, r->fuel_rate);
    p = put_double(p, r->fuel_mass);
    p = put_double(p, r->tank_pressure);
    p = put_double(p, r->tank_temperature);
    p = put_double(p, r->tank_mass);
    p = put_double(p, r->tank_flow);
    p = put_double(p, r->soc_mass);
    p = put_double(p, r->distance);
    p = put_double(p, r->intake_pressure);
    p = put_double(p, r->charging_close);
    p = put_double(p, r->peak_pressure);
    p = put_double(p, r->soc_pressure);
    p = put_double(p, r->soc_exergy);
    p = put_double(p, r->torque_demand);
    p = put_double(p, r->engine_power);
    p = put_double(p, r->wheel_power);
    p = put_double(p, r->brake_power);
    p = put_double(p, r->clutch_slip_power);
    p = put_double(p, r->driveline_loss_power);
    p = put_double(p, r->tank_enthalpy_rate);
    p = put_double(p, r->tank_exergy_rate);
    for (int i = 0; i < w->n_signals; i++) /* a row without them: empty fields */
        p = put_double(p, r->signals && i < r->signals->n ? r->signals->value[i] : NAN);
    p[-1] = '\n';
    size_t n = (size_t)(p - line);
    /* ferror catches a failure inside an earlier buffered flush */
    errno = 0;
    if (fwrite(line, 1, n, w->f) != n || ferror(w->f)) {
        w->err_no = errno ? errno : EIO;
        return AH_ERR_IO;
    }
    w->rows++;
    return AH_OK;
}

/* -- reader -- */

typedef enum { KIND_NUMBER, KIND_MODE, KIND_CLUTCH, KIND_FIT } col_kind;

static col_kind column_kind(int c)
{
    switch (c) {
    case AH_TS_MODE:
    case AH_TS_REQUESTED_MODE: return KIND_MODE;
    case AH_TS_CLUTCH: return KIND_CLUTCH;
    case AH_TS_FIT: return KIND_FIT;
    default: return KIND_NUMBER;
    }
}

/* [*pos, end of line) with the newline and a CR before it removed; advances *pos. */
static void next_line(const char *text, size_t len, size_t *pos, size_t *b, size_t *e)
{
    size_t start = *pos;
    const char *nl = memchr(text + start, '\n', len - start);
    size_t stop = nl ? (size_t)(nl - text) : len;
    *pos = nl ? stop + 1 : len;
    if (stop > start && text[stop - 1] == '\r') stop--;
    *b = start;
    *e = stop;
}

/* Copies the field [b, e) trimmed of blanks into buf; -1 when it does not fit. */
static int field_copy(const char *text, size_t b, size_t e, char *buf, size_t bufsz)
{
    while (b < e && (text[b] == ' ' || text[b] == '\t')) b++;
    while (e > b && (text[e - 1] == ' ' || text[e - 1] == '\t')) e--;
    if (e - b >= bufsz) return -1;
    memcpy(buf, text + b, e - b);
    buf[e - b] = '\0';
    return 0;
}

static int parse_field(col_kind kind, const char *s, double *out)
{
    if (!*s) {
        *out = NAN;
        return 0;
    }
    switch (kind) {
    case KIND_NUMBER: {
        char *end;
        errno = 0;
        double v = strtod(s, &end);
        /* ERANGE on underflow still gives the nearest double (a subnormal), which is fine */
        if (*end || end == s) return -1;
        *out = v;
        return 0;
    }
    case KIND_MODE: {
        ah_mode m;
        if (ah_mode_parse(s, &m) != 0) return -1;
        *out = (double)m;
        return 0;
    }
    case KIND_CLUTCH:
        for (int i = 0; i < CLUTCH_COUNT; i++)
            if (strcmp(s, ah_clutch_name((ah_clutch)i)) == 0) {
                *out = (double)i;
                return 0;
            }
        return -1;
    case KIND_FIT:
        for (int i = 0; i < FIT_COUNT; i++)
            if (strcmp(s, fit_names[i]) == 0) {
                *out = (double)i;
                return 0;
            }
        return -1;
    }
    return -1;
}

void ah_timeseries_free(ah_timeseries *ts)
{
    for (int c = 0; c < AH_TS_NCOLS; c++) free(ts->col[c]);
    memset(ts, 0, sizeof *ts);
}

ah_status ah_timeseries_read(const char *text, size_t len, ah_timeseries *out, char *err,
                             size_t errsz)
{
    memset(out, 0, sizeof *out);
    ah_status st = AH_OK;
    int *map = NULL; /* file field -> column, -1 ignored */
    size_t nfields = 1, pos = 0, b, e, lineno = 1;
    char buf[128];

    next_line(text, len, &pos, &b, &e);
    if (b == e) return ah_errf(AH_ERR_PARSE, err, errsz, "the time series has no header line");
    for (size_t i = b; i < e; i++) nfields += text[i] == ',';
    map = malloc(nfields * sizeof *map);
    if (!map) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory reading the time series");
    int seen[AH_TS_NCOLS] = {0};
    for (size_t j = 0, fb = b; j < nfields; j++) {
        const char *comma = memchr(text + fb, ',', e - fb);
        size_t fe = comma ? (size_t)(comma - text) : e;
        buf[0] = '\0';
        if (field_copy(text, fb, fe, buf, sizeof buf) == 0)
            map[j] = ah_timeseries_column_index(buf);
        else
            map[j] = -1;
        if (map[j] >= 0 && seen[map[j]]++) {
            st = ah_errf(AH_ERR_PARSE, err, errsz, "the time-series header has column '%s' twice",
                         buf);
            goto fail;
        }
        fb = fe + 1;
    }
    for (int c = 0; c < AH_TS_NCOLS; c++)
        if (!seen[c]) {
            st = ah_errf(AH_ERR_PARSE, err, errsz,
                         "the time-series header has no column '%s'", ts_names[c]);
            goto fail;
        }

    /* one allocation per column, sized by the lines left */
    size_t cap = 1;
    for (size_t i = pos; i < len; i++) cap += text[i] == '\n';
    for (int c = 0; c < AH_TS_NCOLS; c++)
        if (!(out->col[c] = malloc(cap * sizeof(double)))) {
            st = ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory reading the time series");
            goto fail;
        }

    while (pos < len) {
        lineno++;
        next_line(text, len, &pos, &b, &e);
        if (b == e) continue; /* blank lines (a trailing one above all) */
        size_t n = out->n, j = 0, fb = b;
        for (;;) {
            const char *comma = memchr(text + fb, ',', e - fb);
            size_t fe = comma ? (size_t)(comma - text) : e;
            int c = j < nfields ? map[j] : -1; /* extra fields are only counted */
            if (c >= 0) {
                if (field_copy(text, fb, fe, buf, sizeof buf) != 0 ||
                    parse_field(column_kind(c), buf, &out->col[c][n]) != 0) {
                    int w = (int)(fe - fb < 40 ? fe - fb : 40);
                    st = ah_errf(AH_ERR_PARSE, err, errsz,
                                 "line %zu of the time series: column '%s' has '%.*s', which is "
                                 "not a %s",
                                 lineno, ts_names[c], w, text + fb,
                                 column_kind(c) == KIND_NUMBER ? "number"
                                 : column_kind(c) == KIND_MODE ? "mode name"
                                 : column_kind(c) == KIND_CLUTCH
                                     ? "clutch state (open, engaged, slipping)"
                                     : "fit (exact, clamped_max, clamped_min)");
                    goto fail;
                }
            }
            j++;
            if (!comma) break;
            fb = fe + 1;
        }
        if (j != nfields) {
            st = ah_errf(AH_ERR_PARSE, err, errsz,
                         "line %zu of the time series has %zu fields, the header has %zu",
                         lineno, j, nfields);
            goto fail;
        }
        out->n++;
    }
    free(map);
    return AH_OK;
fail:
    free(map);
    ah_timeseries_free(out);
    return st;
}

/* ---- output interval and tee ------------------------------------------------------------ */

ah_status ah_row_thin_row(void *ud, const ah_sim_row *r)
{
    ah_row_thin *t = ud;
    long k = t->seen++;
    int pass;
    if (t->every_s > 0.0) {
        /* a small tolerance: 10 steps of 0.1 s sum to 0.9999999999999999 s */
        pass = k == 0 || r->t >= t->next_t - 1e-9 * t->every_s;
        /* the next multiple of every_s after this row: rows at 0, T, 2T, ... of the time axis */
        if (pass) t->next_t = (floor(r->t / t->every_s + 1e-9) + 1.0) * t->every_s;
    } else {
        pass = t->every_steps <= 1 || k % t->every_steps == 0;
    }
    return pass && t->next ? t->next(t->next_ud, r) : AH_OK;
}

int ah_row_thin_parse(ah_row_thin *t, const char *text, char *err, size_t errsz)
{
    memset(t, 0, sizeof *t);
    size_t n = text ? strlen(text) : 0;
    double v;
    int secs = n > 1 && text[n - 1] == 's';
    /* the numbers' one grammar (text.h): no hexadecimal, inf or nan */
    if (n > 0 && ah_parse_decimal(text, secs ? n - 1 : n, &v) == AH_NUM_OK) {
        if (secs && v > 0.0 && v <= 1e9) {
            t->every_s = v;
            return 0;
        }
        if (!secs && v >= 1.0 && v <= 1e12 && v == floor(v)) {
            t->every_steps = (long)v;
            return 0;
        }
    }
    snprintf(err, errsz,
             "--output-every %s is not allowed: give a whole number of steps (>= 1, e.g. 10) or "
             "seconds with an s (> 0, e.g. 1s)",
             text ? text : "");
    return -1;
}

ah_status ah_row_tee_row(void *ud, const ah_sim_row *r)
{
    ah_row_tee *t = ud;
    for (int k = 0; k < 2; k++)
        if (t->fn[k]) {
            ah_status st = t->fn[k](t->ud[k], r);
            if (st) return st;
        }
    return AH_OK;
}

/* ---- summary JSON ------------------------------------------------------------------------- */

/* Every non-finite double becomes null: jansson refuses them, and JSON has no spelling. */
static json_t *jnum(double x)
{
    return isfinite(x) ? json_real(x) : json_null();
}

/* A scenario name is free text; invalid UTF-8 would make json_string fail, so replace
 * non-ASCII bytes rather than lose the name. */
static json_t *jstr(const char *s)
{
    if (!s) return json_null();
    json_t *j = json_string(s);
    if (j) return j;
    char *copy = strdup(s);
    if (!copy) return NULL;
    for (char *p = copy; *p; p++)
        if ((unsigned char)*p >= 0x80) *p = '?';
    j = json_string(copy);
    free(copy);
    return j;
}

static int put(json_t *o, const char *key, json_t *v)
{
    return v ? json_object_set_new(o, key, v) : -1;
}

json_t *ah_summary_json(const ah_sim_summary *s, const char *scenario_name)
{
    json_t *o = json_object();
    if (!o) return NULL;
    int bad = 0;
    bad |= put(o, "scenario", jstr(scenario_name));
    /* the fields in the order of the drive layer's table (sim.h): listed once */
    for (int i = 0; i < ah_summary_field_count; i++) {
        const ah_sum_field *f = &ah_summary_fields[i];
        if (f->tank_only && !s->has_tank) { /* a conventional car: no tank to report */
            bad |= put(o, f->key, json_null());
            continue;
        }
        json_t *tm = NULL;
        switch (f->kind) {
        case AH_SUM_INT: bad |= put(o, f->key, json_integer(ah_sum_int(s, f))); break;
        case AH_SUM_BOOL: bad |= put(o, f->key, json_boolean(ah_sum_int(s, f))); break;
        case AH_SUM_REAL:
        case AH_SUM_RATIO: bad |= put(o, f->key, jnum(*ah_sum_real(s, f))); break;
        case AH_SUM_MODES:
        case AH_SUM_MODES_INT:
            /* one object per field, by mode name in the mode table's order */
            if (!(tm = json_object())) {
                bad = 1;
                break;
            }
            for (int m = 0; m < AH_MODE_COUNT; m++)
                bad |= put(tm, ah_mode_name((ah_mode)m),
                           f->kind == AH_SUM_MODES ? jnum(ah_sum_real(s, f)[m])
                                                   : json_integer(ah_sum_ints(s, f)[m]));
            bad |= put(o, f->key, tm);
            break;
        }
    }
    /* the losses grouped by kind beside the flat fields they sum (sim.h, ah_loss_kind) */
    json_t *lk = json_object();
    double loss[AH_LOSS_KIND_COUNT];
    ah_sim_loss_kinds(s, loss);
    for (int k = 0; lk && k < AH_LOSS_KIND_COUNT; k++)
        bad |= put(lk, ah_loss_kind_name(k), jnum(loss[k]));
    bad |= put(o, "energy_by_loss_kind_J", lk);
    if (bad) {
        json_decref(o);
        return NULL;
    }
    return o;
}

ah_status ah_json_dump(ah_out *o, const json_t *j, char *err, size_t errsz)
{
    const char *what = o->path ? o->path : "standard output";
    errno = 0;
    if (json_dumpf(j, o->f, AH_JSON_FLAGS) != 0 || putc('\n', o->f) == EOF)
        return ah_errf(AH_ERR_IO, err, errsz, "writing JSON to '%s' failed: %s", what,
                       strerror(errno ? errno : EIO));
    return AH_OK;
}

ah_status ah_summary_write_json(const ah_sim_summary *s, const char *scenario_name,
                                const char *path, char *err, size_t errsz)
{
    json_t *j = ah_summary_json(s, scenario_name);
    if (!j) return ah_errf(AH_ERR_NOMEM, err, errsz, "out of memory building the summary JSON");
    ah_out o;
    ah_status st = ah_out_open(&o, path, err, errsz);
    if (st == AH_OK && (st = ah_json_dump(&o, j, err, errsz)) != AH_OK) ah_out_abort(&o);
    if (st == AH_OK) st = ah_out_commit(&o, err, errsz);
    json_decref(j);
    return st;
}

/* ---- human tables ------------------------------------------------------------------------- */

/* sig writes at most NUMSZ - 1 bytes; composite fields get WIDE */
#define AH_TABLE_ZERO 1e-9 /* in the table's unit: smaller magnitudes print as 0 */
#define NUMSZ 24
#define WIDE 64

/* x to `digits` significant figures in fixed notation (the paper's 26.4 MJ, 2.10 MJ, 7.96 %);
 * the exponent is taken after rounding so that 9.996 becomes 10.0, not 10.00.  Magnitudes no
 * table row should have fall back to an exponent rather than a 300-digit field. */
static const char *sig(char *buf, double x, int digits)
{
    if (!isfinite(x)) {
        snprintf(buf, NUMSZ, "n/a");
        return buf;
    }
    /* rounding noise of sums that should cancel (a distance of -3.3e-13 km, 5.5e-14 kJ of a
     * brake never used) is zero to a reader: every table unit (MJ, kJ, km, MPa, %) makes
     * 1e-9 far below anything the model resolves */
    if (fabs(x) < AH_TABLE_ZERO) x = 0.0;
    char tmp[NUMSZ];
    snprintf(tmp, sizeof tmp, "%.*e", digits - 1, x);
    const char *ep = strchr(tmp, 'e');
    int ex = ep ? atoi(ep + 1) : 0;
    if (x != 0.0 && (ex >= 12 || ex < -6)) {
        memcpy(buf, tmp, sizeof tmp);
        return buf;
    }
    int dec = digits - 1 - ex;
    if (dec < 0) dec = 0;
    if (dec > 9) dec = 9;
    snprintf(buf, NUMSZ, "%.*f", dec, x);
    return buf;
}

/* As sig, with an explicit sign: for differences. */
static const char *sig_signed(char *buf, double x, int digits)
{
    if (isfinite(x) && x >= AH_TABLE_ZERO) {
        buf[0] = '+';
        sig(buf + 1, x, digits);
    } else {
        sig(buf, x, digits);
    }
    return buf;
}

/* The relative residual of the energy balance: a sum of terms that cancel, so its last
 * 1e-12 is the round-off of adding them, shown as such rather than as digits. */
static const char *residual(char *buf, size_t sz, double r)
{
    if (isfinite(r) && fabs(r) < 1e-12)
        snprintf(buf, sz, "< 1e-12");
    else
        snprintf(buf, sz, "%.3g", r);
    return buf;
}

static void line1(FILE *f, const char *label, const char *value, const char *unit,
                  const char *note)
{
    char buf[256];
    int n = snprintf(buf, sizeof buf, "  %-36s %14s %-6s%s%s", label, value, unit,
                     note && *note ? "  " : "", note ? note : "");
    if (n < 0) return;
    size_t len = (size_t)n < sizeof buf ? (size_t)n : sizeof buf - 1;
    while (len > 0 && buf[len - 1] == ' ') len--; /* the unit's padding when there is no note */
    buf[len] = '\0';
    fprintf(f, "%s\n", buf);
}

double ah_summary_corrected_fuel(const ah_sim_summary *s)
{
    if (isfinite(s->corrected_fuel_energy)) return s->corrected_fuel_energy;
    if (s->tank_energy_change == 0.0) return s->fuel_energy;
    return NAN;
}

double ah_j1711_fit(const double *N, const double *F, int n)
{
    double mn = 0, mf = 0;
    for (int i = 0; i < n; i++) mn += N[i] / n, mf += F[i] / n;
    double sxx = 0, sxy = 0;
    for (int i = 0; i < n; i++) sxx += (N[i] - mn) * (N[i] - mn), sxy += (N[i] - mn) * (F[i] - mf);
    if (n >= 2 && sxx > 1e-6 * (fabs(mn) + 1.0) * (fabs(mn) + 1.0)) return mf - sxy / sxx * mn;
    return NAN;
}

void ah_j1711_correct(ah_sim_summary *sum, double p0, double p_min, double p_max,
                      ah_rerun_fn rerun, void *ud)
{
    if (!sum->has_tank || sum->charge_sustaining) {
        sum->corrected_fuel_energy = sum->fuel_energy;
        return;
    }
    if (!rerun) return;
    double d = 0.1e6;
    double N[3] = {sum->tank_energy_change}, F[3] = {sum->fuel_energy};
    int n = 1;
    for (int k = 0; k < 2; k++) {
        double p = k ? p0 - d : p0 + d;
        if (p >= p_max) p = 0.5 * (p0 + p_max);
        if (p <= p_min) p = 0.5 * (p0 + p_min);
        ah_sim_summary s2;
        if (rerun(ud, p, &s2) == AH_OK) {
            N[n] = s2.tank_energy_change;
            F[n] = s2.fuel_energy;
            n++;
        }
    }
    double c = ah_j1711_fit(N, F, n);
    if (isfinite(c)) sum->corrected_fuel_energy = c;
}

void ah_summary_print(FILE *f, const ah_sim_summary *s, const char *name)
{
    char v[WIDE], w[WIDE], note[96];
    fprintf(f, "Energy balance: %s\n", name ? name : "(unnamed)");
    line1(f, "Total energy consumed", sig(v, s->fuel_energy / 1e6, 3), "MJ", NULL);
    snprintf(note, sizeof note, "%s L/100 km", sig(w, s->fuel_consumption_l100km, 3));
    line1(f, "Fuel mass", sig(v, s->fuel_mass, 3), "kg", note);
    line1(f, "Total mechanical energy provided", sig(v, s->effective_work / 1e6, 3), "MJ",
          NULL);
    snprintf(note, sizeof note, "%d brake event%s", s->brake_events,
             s->brake_events == 1 ? "" : "s");
    line1(f, "Total braking energy", sig(v, s->brake_energy / 1e3, 3), "kJ", note);
    line1(f, "Total clutch slipping energy", sig(v, s->clutch_slip_energy / 1e3, 3), "kJ",
          NULL);
    line1(f, "Braking energy recovered", sig(v, s->recovered_braking_energy / 1e3, 3), "kJ",
          NULL);
    line1(f, "Global driving cycle efficiency", sig(v, s->efficiency * 100.0, 3), "%", NULL);
    snprintf(note, sizeof note, "in %.1f s, %d steps", s->duration, s->steps);
    line1(f, "Distance", sig(v, s->distance / 1e3, 3), "km", note);

    /* the by-mode split of the JSON's time_in_mode_s, fuel_energy_in_mode_J and
     * distance_in_mode_m, one row per mode that ran, and their totals; fixed decimals (0.1 s,
     * 0.1 g, 1 kJ, 1 m) so that the rows add up to the total row to their rounding.  The
     * grams are the mode's share of the fuel energy times the fuel mass (one LHV per run). */
    fprintf(f, "%-38s %14s %12s %11s %12s\n", "By mode", "time", "fuel", "fuel", "distance");
    for (int m = 0; m <= AH_MODE_COUNT; m++) {
        int all = m == AH_MODE_COUNT;
        double t = all ? s->duration : s->time_in_mode[m];
        double e = all ? s->fuel_energy : s->fuel_energy_in_mode[m];
        double x = all ? s->distance : s->distance_in_mode[m];
        if (!all && !(t > 0.0)) continue;
        double g = s->fuel_energy > 0.0 ? 1e3 * s->fuel_mass * (e / s->fuel_energy) : 0.0;
        /* the time in the column of every value above (line1's) */
        fprintf(f, "  %-36s %14.1f s %9.1f g %8.3f MJ %8.3f km\n",
                all ? "all modes" : ah_mode_name((ah_mode)m), t, g, e / 1e6, x / 1e3);
    }
    snprintf(v, sizeof v, "%.1f", s->clutch_slip_time);
    line1(f, "clutch slipping", v, "s", NULL);
    snprintf(v, sizeof v, "%.1f", s->brake_time);
    line1(f, "friction brakes", v, "s", NULL);

    char a[NUMSZ], b[NUMSZ];
    if (!s->has_tank) {
        fprintf(f, "Air tank: none (conventional engine)\n");
        goto trace;
    }
    fprintf(f, "Air tank\n");
    snprintf(v, sizeof v, "%s / %s", sig(a, s->tank_initial_pressure / 1e6, 3),
             sig(b, s->tank_final_pressure / 1e6, 3));
    line1(f, "Pressure at start / end", v, "MPa", NULL);
    snprintf(v, sizeof v, "%s / %s", sig(a, s->tank_initial_temperature, 3),
             sig(b, s->tank_final_temperature, 3));
    line1(f, "Temperature at start / end", v, "K", NULL);
    /* the closed-system exergy against the dead state (p_0, T_0) (docs/model.md, section 6):
     * a hot tank can end above its start on pressure and internal energy yet below on exergy */
    snprintf(v, sizeof v, "%s / %s", sig(a, s->tank_initial_exergy / 1e6, 3),
             sig(b, s->tank_final_exergy / 1e6, 3));
    line1(f, "Exergy at start / end", v, "MJ", NULL);
    snprintf(note, sizeof note, "of fuel energy: %s",
             s->charge_sustaining ? "charge-sustaining" : "NOT charge-sustaining");
    line1(f, "Charge balance (SAE J1711, 1 %)", sig_signed(v, s->charge_balance * 100.0, 3), "%",
          note);
    if (!s->charge_sustaining && isfinite(s->corrected_fuel_energy))
        line1(f, "Corrected fuel energy", sig(v, s->corrected_fuel_energy / 1e6, 3), "MJ",
              NULL);
    line1(f, "Exergy charge balance", sig_signed(v, s->exergy_charge_balance * 100.0, 3), "%",
          "of fuel energy");

trace:
    fprintf(f, "Trace\n");
    line1(f, "Largest speed error", sig(v, s->max_speed_error / AH_KMH, 3), "km/h",
          s->trace_followed ? "followed (2 km/h)" : "NOT followed (2 km/h)");
    snprintf(v, sizeof v, "%d", s->trace_miss_steps);
    snprintf(note, sizeof note, "%.1f s", s->trace_miss_time);
    line1(f, "Trace misses", v, "steps", note);
    snprintf(v, sizeof v, "%d", s->fallback_steps);
    snprintf(note, sizeof note, "of %d: the decision's fallback mode ran", s->steps);
    line1(f, "Fallback steps", v, "steps", note);
    residual(v, sizeof v, s->energy_balance_residual);
    line1(f, "Energy balance residual", v, "", "of the fuel energy");
    char warn[512];
    for (int i = 0; ah_sim_warning(s, i, warn, sizeof warn); i++) fprintf(f, "Warning: %s\n", warn);
}

/* The side-by-side table's lines; colw is its column width (the scenario names'). */
static void line2(FILE *f, int colw, const char *label, double a, double b, int digits)
{
    char va[NUMSZ], vb[NUMSZ], vd[NUMSZ + 1];
    fprintf(f, "  %-38s %*s %*s %*s\n", label, colw, sig(va, a, digits), colw,
            sig(vb, b, digits), colw, sig_signed(vd, b - a, digits));
}

/* A tank state: "-" where a run has no tank (a conventional car: null in the JSON), so it
 * does not read as a value that failed to compute ("n/a") */
static void line2_tank(FILE *f, int colw, const char *label, const ah_sim_summary *a, double va,
                       const ah_sim_summary *b, double vb)
{
    char sa[NUMSZ], sb[NUMSZ], sd[NUMSZ + 1];
    fprintf(f, "  %-38s %*s %*s %*s\n", label, colw, a->has_tank ? sig(sa, va, 3) : "-", colw,
            b->has_tank ? sig(sb, vb, 3) : "-", colw,
            a->has_tank && b->has_tank ? sig_signed(sd, vb - va, 3) : "-");
}

/* no sign on a zero difference, as sig_signed */
static void line2i(FILE *f, int colw, const char *label, int a, int b)
{
    fprintf(f, b != a ? "  %-38s %*d %*d %+*d\n" : "  %-38s %*d %*d %*d\n", label, colw, a, colw, b,
            colw, b - a);
}

static void line2t(FILE *f, int colw, const char *label, double a, double b)
{
    char d[NUMSZ];
    double dd = fabs(b - a) < AH_TABLE_ZERO ? 0.0 : b - a;
    snprintf(d, sizeof d, dd > 0.0 ? "%+.1f" : "%.1f", dd);
    fprintf(f, "  %-38s %*.1f %*.1f %*s\n", label, colw, a, colw, b, colw, d);
}

/* (a - b) / a in %, n/a when a is not a positive finite number */
static const char *saving(char *buf, double a, double b)
{
    if (!(a > 0.0) || !isfinite(a) || !isfinite(b))
        snprintf(buf, NUMSZ, "n/a");
    else
        snprintf(buf, NUMSZ, "%.2f %%", (a - b) / a * 100.0);
    return buf;
}

void ah_summary_print_compare(FILE *f, const ah_sim_summary *a, const char *name_a,
                              const ah_sim_summary *b, const char *name_b)
{
    char lbl[64];
    const char *na = name_a ? name_a : "a", *nb = name_b ? name_b : "b";
    /* wide enough for the scenario names, never narrower than the numbers */
    int w = 14;
    if ((int)strlen(na) > w) w = (int)strlen(na) < 40 ? (int)strlen(na) : 40;
    if ((int)strlen(nb) > w) w = (int)strlen(nb) < 40 ? (int)strlen(nb) : 40;
    const int colw = w;
    fprintf(f, "  %-38s %*.*s %*.*s %*s\n", "", w, w, na, w, w, nb, w, "difference");
    line2(f, colw, "Total energy consumed (MJ)", a->fuel_energy / 1e6, b->fuel_energy / 1e6, 3);
    line2(f, colw, "Fuel mass (kg)", a->fuel_mass, b->fuel_mass, 3);
    line2(f, colw, "Fuel consumption (L/100 km)", a->fuel_consumption_l100km,
          b->fuel_consumption_l100km, 3);
    line2(f, colw, "Total mechanical energy provided (MJ)", a->effective_work / 1e6,
          b->effective_work / 1e6, 3);
    line2(f, colw, "Total braking energy (kJ)", a->brake_energy / 1e3, b->brake_energy / 1e3, 3);
    line2i(f, colw, "Brake events", a->brake_events, b->brake_events);
    line2(f, colw, "Total clutch slipping energy (kJ)", a->clutch_slip_energy / 1e3,
          b->clutch_slip_energy / 1e3, 3);
    line2(f, colw, "Braking energy recovered (kJ)", a->recovered_braking_energy / 1e3,
          b->recovered_braking_energy / 1e3, 3);
    line2(f, colw, "Global driving cycle efficiency (%)", a->efficiency * 100.0,
          b->efficiency * 100.0, 3);
    line2(f, colw, "Distance (km)", a->distance / 1e3, b->distance / 1e3, 3);
    for (int m = 0; m < AH_MODE_COUNT; m++) {
        if (!(a->time_in_mode[m] > 0.0) && !(b->time_in_mode[m] > 0.0)) continue;
        snprintf(lbl, sizeof lbl, "Time in %s (s)", ah_mode_name((ah_mode)m));
        line2t(f, colw, lbl, a->time_in_mode[m], b->time_in_mode[m]);
    }
    line2t(f, colw, "Clutch slipping time (s)", a->clutch_slip_time, b->clutch_slip_time);
    line2t(f, colw, "Friction brake time (s)", a->brake_time, b->brake_time);
    line2_tank(f, colw, "Tank pressure at start (MPa)", a, a->tank_initial_pressure / 1e6, b,
               b->tank_initial_pressure / 1e6);
    line2_tank(f, colw, "Tank pressure at end (MPa)", a, a->tank_final_pressure / 1e6, b,
               b->tank_final_pressure / 1e6);
    line2_tank(f, colw, "Tank exergy at start (MJ)", a, a->tank_initial_exergy / 1e6, b,
               b->tank_initial_exergy / 1e6);
    line2_tank(f, colw, "Tank exergy at end (MJ)", a, a->tank_final_exergy / 1e6, b,
               b->tank_final_exergy / 1e6);
    line2(f, colw, "Charge balance (% of fuel energy)", a->charge_balance * 100.0,
          b->charge_balance * 100.0, 3);
    line2_tank(f, colw, "Exergy charge balance (% fuel energy)", a,
               a->exergy_charge_balance * 100.0, b, b->exergy_charge_balance * 100.0);
    double ca = ah_summary_corrected_fuel(a), cb = ah_summary_corrected_fuel(b);
    line2(f, colw, "Corrected fuel energy (MJ)", ca / 1e6, cb / 1e6, 3);
    line2(f, colw, "Largest speed error (km/h)", a->max_speed_error / AH_KMH,
          b->max_speed_error / AH_KMH, 3);
    line2i(f, colw, "Trace misses (steps)", a->trace_miss_steps, b->trace_miss_steps);
    line2i(f, colw, "Fallback steps", a->fallback_steps, b->fallback_steps);
    char ra[NUMSZ], rb[NUMSZ];
    fprintf(f, "  %-38s %*s %*s %*s\n", "Energy balance residual", colw,
            residual(ra, sizeof ra, a->energy_balance_residual), colw,
            residual(rb, sizeof rb, b->energy_balance_residual), colw, "");

    char s1[NUMSZ], s2[NUMSZ];
    fprintf(f, "Fuel saving of %s against %s: %s", nb, na,
            saving(s1, a->fuel_energy, b->fuel_energy));
    /* the corrected saving only says something new when a tank actually changed */
    if (isfinite(ca) && isfinite(cb) && (ca != a->fuel_energy || cb != b->fuel_energy))
        fprintf(f, " (corrected for the tank: %s)", saving(s2, ca, cb));
    fprintf(f, "\n");
    if (!a->charge_sustaining && !b->charge_sustaining)
        fprintf(f, "Warning: neither run is charge-sustaining; the plain saving is biased by "
                   "the tank.\n");
    else if (!a->charge_sustaining || !b->charge_sustaining)
        fprintf(f, "Warning: %s is NOT charge-sustaining; the plain saving is biased by the "
                   "tank.\n",
                !a->charge_sustaining ? na : nb);
}

/* ---- N runs side by side ----------------------------------------------------------------- */

/* One row of the N-run table: each run's value in its column ("-" where the row says the run
 * has none), in the kind's format. */
typedef enum { CMP_SIG3, CMP_INT, CMP_TIME, CMP_TANK, CMP_RESIDUAL } cmp_kind;

static void line_n(FILE *f, int w, const char *label, const double *v,
                   const ah_sim_summary *const *S, size_t n, cmp_kind kind)
{
    fprintf(f, "  %-38s", label);
    for (size_t k = 0; k < n; k++) {
        char b[NUMSZ];
        switch (kind) {
        case CMP_SIG3: sig(b, v[k], 3); break;
        case CMP_INT: snprintf(b, sizeof b, "%.0f", v[k]); break;
        case CMP_TIME: snprintf(b, sizeof b, "%.1f", v[k]); break;
        case CMP_TANK: S[k]->has_tank ? (void)sig(b, v[k], 3) : (void)snprintf(b, sizeof b, "-"); break;
        case CMP_RESIDUAL: residual(b, sizeof b, v[k]); break;
        }
        fprintf(f, " %*s", w, b);
    }
    fprintf(f, "\n");
}

void ah_summary_print_compare_n(FILE *f, const ah_sim_summary *const *S,
                                const char *const *names, size_t n)
{
    if (n > AH_COMPARE_MAX) n = AH_COMPARE_MAX;
    int w = 14;
    for (size_t k = 0; k < n; k++) {
        int l = names[k] ? (int)strlen(names[k]) : 1;
        if (l > w) w = l < 40 ? l : 40;
    }
    fprintf(f, "  %-38s", "");
    for (size_t k = 0; k < n; k++) fprintf(f, " %*.*s", w, w, names[k] ? names[k] : "-");
    fprintf(f, "\n");
    double v[AH_COMPARE_MAX] = {0};
    char lbl[64];
/* the row of expression E of each run's summary s */
#define ROW(label, E, kind)                                                                    \
    do {                                                                                       \
        for (size_t k = 0; k < n; k++) {                                                       \
            const ah_sim_summary *s = S[k];                                                    \
            v[k] = (E);                                                                        \
        }                                                                                      \
        line_n(f, w, label, v, S, n, kind);                                                    \
    } while (0)
    ROW("Total energy consumed (MJ)", s->fuel_energy / 1e6, CMP_SIG3);
    ROW("Fuel mass (kg)", s->fuel_mass, CMP_SIG3);
    ROW("Fuel consumption (L/100 km)", s->fuel_consumption_l100km, CMP_SIG3);
    ROW("Total mechanical energy provided (MJ)", s->effective_work / 1e6, CMP_SIG3);
    ROW("Total braking energy (kJ)", s->brake_energy / 1e3, CMP_SIG3);
    ROW("Brake events", s->brake_events, CMP_INT);
    ROW("Total clutch slipping energy (kJ)", s->clutch_slip_energy / 1e3, CMP_SIG3);
    ROW("Braking energy recovered (kJ)", s->recovered_braking_energy / 1e3, CMP_SIG3);
    ROW("Global driving cycle efficiency (%)", s->efficiency * 100.0, CMP_SIG3);
    ROW("Distance (km)", s->distance / 1e3, CMP_SIG3);
    for (int m = 0; m < AH_MODE_COUNT; m++) {
        int ran = 0;
        for (size_t k = 0; k < n; k++) ran |= S[k]->time_in_mode[m] > 0.0;
        if (!ran) continue;
        snprintf(lbl, sizeof lbl, "Time in %s (s)", ah_mode_name((ah_mode)m));
        ROW(lbl, s->time_in_mode[m], CMP_TIME);
        snprintf(lbl, sizeof lbl, "Fuel in %s (MJ)", ah_mode_name((ah_mode)m));
        ROW(lbl, s->fuel_energy_in_mode[m] / 1e6, CMP_SIG3);
    }
    ROW("Tank pressure at start (MPa)", s->tank_initial_pressure / 1e6, CMP_TANK);
    ROW("Tank pressure at end (MPa)", s->tank_final_pressure / 1e6, CMP_TANK);
    ROW("Tank exergy at start (MJ)", s->tank_initial_exergy / 1e6, CMP_TANK);
    ROW("Tank exergy at end (MJ)", s->tank_final_exergy / 1e6, CMP_TANK);
    ROW("Charge balance (% of fuel energy)", s->charge_balance * 100.0, CMP_SIG3);
    ROW("Exergy charge balance (% fuel energy)", s->exergy_charge_balance * 100.0, CMP_TANK);
    ROW("Corrected fuel energy (MJ)", ah_summary_corrected_fuel(s) / 1e6, CMP_SIG3);
    ROW("Largest speed error (km/h)", s->max_speed_error / AH_KMH, CMP_SIG3);
    ROW("Trace misses (steps)", s->trace_miss_steps, CMP_INT);
    ROW("Energy balance residual", s->energy_balance_residual, CMP_RESIDUAL);
#undef ROW
    /* the saving of each run against the first, plain and corrected */
    const char *n0 = names[0] ? names[0] : "the first";
    double c0 = ah_summary_corrected_fuel(S[0]);
    for (size_t k = 1; k < n; k++) {
        char s1[NUMSZ], s2[NUMSZ];
        double ck = ah_summary_corrected_fuel(S[k]);
        fprintf(f, "Fuel saving of %s against %s: %s", names[k] ? names[k] : "-", n0,
                saving(s1, S[0]->fuel_energy, S[k]->fuel_energy));
        if (isfinite(c0) && isfinite(ck) && (c0 != S[0]->fuel_energy || ck != S[k]->fuel_energy))
            fprintf(f, " (corrected for the tank: %s)", saving(s2, c0, ck));
        fprintf(f, "\n");
    }
    for (size_t k = 0; k < n; k++)
        if (!S[k]->charge_sustaining)
            fprintf(f, "Warning: %s is NOT charge-sustaining; its plain saving is biased by the "
                       "tank.\n",
                    names[k] ? names[k] : "-");
}

void ah_savings_json(json_t *o, const ah_sim_summary *const *S, size_t n)
{
    json_t *sv = json_array(), *sc = json_array();
    double a = S[0]->fuel_energy, ca = ah_summary_corrected_fuel(S[0]);
    for (size_t k = 0; k < n && sv && sc; k++) {
        double b = S[k]->fuel_energy, cb = ah_summary_corrected_fuel(S[k]);
        json_array_append_new(sv, isfinite((a - b) / a) ? json_real((a - b) / a) : json_null());
        json_array_append_new(sc, isfinite((ca - cb) / ca) ? json_real((ca - cb) / ca)
                                                           : json_null());
    }
    if (sv) json_object_set_new(o, "fuel_saving_vs_first", sv);
    if (sc) json_object_set_new(o, "fuel_saving_corrected_vs_first", sc);
}
