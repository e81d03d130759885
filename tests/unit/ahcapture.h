/* ahcapture.h — running a command function in process with its stdout and stderr captured
 * (for the CLI tests).  Include after the cmocka headers. */
#ifndef AH_CAPTURE_H
#define AH_CAPTURE_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct {
    int rc;
    char *out;
    char *err;
} result;

static result R; /* the last run; freed by the next */

static char *slurp(FILE *f)
{
    fflush(f);
    long n = ftell(f);
    char *buf = malloc((size_t)(n > 0 ? n : 0) + 1);
    rewind(f);
    size_t got = n > 0 ? fread(buf, 1, (size_t)n, f) : 0;
    buf[got] = '\0';
    fclose(f);
    return buf;
}

/* Runs fn with argv = args (NULL-terminated; -Wwrite-strings makes literals const, so the
 * words are copied) and fd 1 and 2 pointed at temporary files. */
static void run(int (*fn)(int, char **), const char *const *args)
{
    free(R.out);
    free(R.err);
    int argc = 0;
    while (args[argc]) argc++;
    char **argv = calloc((size_t)argc + 1, sizeof *argv);
    for (int i = 0; i < argc; i++) argv[i] = strdup(args[i]);
    FILE *fo = tmpfile(), *fe = tmpfile();
    assert_non_null(fo);
    assert_non_null(fe);
    fflush(stdout);
    fflush(stderr);
    int so = dup(1), se = dup(2);
    dup2(fileno(fo), 1);
    dup2(fileno(fe), 2);
    R.rc = fn(argc, argv);
    fflush(stdout);
    fflush(stderr);
    dup2(so, 1);
    dup2(se, 2);
    close(so);
    close(se);
    R.out = slurp(fo);
    R.err = slurp(fe);
    for (int i = 0; i < argc; i++) free(argv[i]);
    free(argv);
}

#endif
