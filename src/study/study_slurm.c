/* study_slurm.c — a sweep as a Slurm job array: DIR/sweep.sbatch runs one shard per array
 * task (`--array=1-N`, `--shard $SLURM_ARRAY_TASK_ID/N`, each task resuming its own shard
 * file, so a requeued task continues), DIR/merge.sbatch joins the shards once the array has
 * ended (`--dependency=afterany:ID`: the merge itself checks that no point is missing).
 * `--submit` runs sbatch on both and prints the job ids. */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "study_internal.h"

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

/* Writes s single-quoted for sh. */
static void shq(FILE *f, const char *s)
{
    fputc('\'', f);
    for (; *s; s++) {
        if (*s == '\'') fputs("'\\''", f);
        else fputc(*s, f);
    }
    fputc('\'', f);
}

/* Finds prog on the PATH: 1 and its path in out, or 0. */
static int on_path(const char *prog, char *out, size_t n)
{
    const char *path = getenv("PATH");
    if (!path) return 0;
    while (*path) {
        const char *c = strchr(path, ':');
        size_t l = c ? (size_t)(c - path) : strlen(path);
        snprintf(out, n, "%.*s/%s", (int)l, l ? path : ".", prog);
        if (access(out, X_OK) == 0) return 1;
        if (!c) break;
        path = c + 1;
    }
    return 0;
}

/* Runs argv, its stdout into out (trimmed).  0 on exit status 0. */
static int run_capture(char *const argv[], char *out, size_t n)
{
    int p[2];
    if (pipe(p)) return -1;
    fflush(NULL);
    pid_t pid = fork();
    if (pid < 0) return -1;
    if (pid == 0) {
        close(p[0]);
        dup2(p[1], 1);
        close(p[1]);
        execv(argv[0], argv);
        _exit(127);
    }
    close(p[1]);
    size_t len = 0;
    ssize_t r;
    while ((r = read(p[0], out + len, n - 1 - len)) > 0) len += (size_t)r;
    close(p[0]);
    out[len] = '\0';
    while (len && (out[len - 1] == '\n' || out[len - 1] == '\r' || out[len - 1] == ' '))
        out[--len] = '\0';
    int status;
    if (waitpid(pid, &status, 0) < 0) return -1;
    return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? 0 : -1;
}

static int abs_path(const char *p, char *out, const char *what, const char *cmd)
{
    if (!realpath(p, out)) {
        fprintf(stderr, "%s: %s %s: %s\n", cmd, what, p, strerror(errno));
        return -1;
    }
    return 0;
}

/* What the job scripts are written from: the study's name and points, the shards, and the
 * absolute paths of the directory, this program, the study and the merged result. */
typedef struct {
    char name[AH_STUDY_NAME_MAX];
    size_t npoints;
    unsigned n; /* shards: --shards, at most the points */
    char dir[PATH_MAX], bin[PATH_MAX], study[PATH_MAX], out[PATH_MAX + 64];
} slurm_job;

/* The study loaded, its design built and its overrides checked (study_check.c), so that
 * nothing is written for a study that does not load, has no points or names a field that
 * does not exist: its name, points and shards into J.  0 or 2 (reported). */
static int study_points(const ah_sweep_opts *o, const ah_slurm_opts *so, slurm_job *J,
                        const char *cmd)
{
    char err[4096];
    ah_script *S;
    ah_study st;
    if (ah_script_new(&S, &o->so, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", cmd, err);
        return 2;
    }
    if (ah_study_load(S, o->study_path, &st, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", cmd, err);
        ah_script_free(S);
        return 2;
    }
    ah_design d;
    ah_status rc = ah_design_build(&st, o->sets, o->n_sets, &d, err, sizeof err);
    if (!rc) {
        rc = ah_study_check_overrides(S, &st, &d, o->sets, o->n_sets, err, sizeof err);
        J->n = so->shards;
        if (J->n > d.n) J->n = (unsigned)d.n;
        J->npoints = d.n;
        snprintf(J->name, sizeof J->name, "%s", st.name);
        ah_design_free(&d); /* before the study it points into */
    }
    if (rc) fprintf(stderr, "%s: %s\n", cmd, err);
    ah_study_free(S, &st);
    ah_script_free(S);
    return rc ? 2 : 0;
}

/* The directory made, and the absolute paths the scripts name.  0 or 2 (reported). */
static int job_paths(const ah_sweep_opts *o, const ah_slurm_opts *so, slurm_job *J,
                     const char *cmd)
{
    if (mkdir(so->dir, 0755) != 0 && errno != EEXIST) {
        fprintf(stderr, "%s: --slurm %s: %s\n", cmd, so->dir, strerror(errno));
        return 2;
    }
    if (abs_path(so->dir, J->dir, "--slurm", cmd) ||
        abs_path(o->study_path, J->study, "study", cmd))
        return 2;
    ssize_t bl = readlink("/proc/self/exe", J->bin, sizeof J->bin - 1);
    if (bl <= 0) {
        fprintf(stderr, "%s: cannot find this program's own path: %s\n", cmd, strerror(errno));
        return 2;
    }
    J->bin[bl] = '\0';
    if (o->out && strcmp(o->out, "results.csv") != 0) {
        if (o->out[0] == '/') snprintf(J->out, sizeof J->out, "%s", o->out);
        else {
            char cwd[PATH_MAX];
            if (!getcwd(cwd, sizeof cwd)) cwd[0] = '\0';
            snprintf(J->out, sizeof J->out, "%s/%s", cwd, o->out);
        }
    } else {
        snprintf(J->out, sizeof J->out, "%s/results.csv", J->dir);
    }
    return 0;
}

/* DIR/sweep.sbatch (the job array, one task per shard) and DIR/merge.sbatch (the merge).
 * 0 or 2 (reported). */
static int write_scripts(const ah_sweep_opts *o, const ah_slurm_opts *so, const slurm_job *J,
                         int argc_extra, char *const *argv_extra, const char *cmd)
{
    const char *dir = J->dir, *name = J->name;
    unsigned n = J->n;
    char path[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/sweep.sbatch", dir);
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "%s: %s: %s\n", cmd, path, strerror(errno));
        return 2;
    }
    fprintf(f, "#!/bin/sh\n"
               "# airhybrid sweep of the study %s (%zu points) as a Slurm job array, one task "
               "per shard\n"
               "# (docs/studies.md).  Submit: sbatch %s/sweep.sbatch, then the merge:\n"
               "# sbatch --dependency=afterany:JOBID %s/merge.sbatch\n",
            name, J->npoints, dir, dir);
    fprintf(f, "#SBATCH --job-name=airhybrid-%s\n#SBATCH --array=1-%u\n", name, n);
    fprintf(f, "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=%d\n", o->jobs);
    fprintf(f, "#SBATCH --output=%s/shard_%%a.log\n", dir);
    if (so->partition) fprintf(f, "#SBATCH --partition=%s\n", so->partition);
    if (so->time_limit) fprintf(f, "#SBATCH --time=%s\n", so->time_limit);
    fprintf(f, "exec ");
    shq(f, J->bin);
    fprintf(f, " sweep ");
    shq(f, J->study);
    fprintf(f, " -j %d --shard \"$SLURM_ARRAY_TASK_ID/%u\" --out ", o->jobs, n);
    shq(f, dir);
    fprintf(f, "\"/shard_$SLURM_ARRAY_TASK_ID.csv\" --resume --quiet");
    for (int i = 0; i < argc_extra; i++) {
        fputc(' ', f);
        shq(f, argv_extra[i]);
    }
    fprintf(f, "\n");
    int bad = fclose(f) != 0;
    snprintf(path, sizeof path, "%s/merge.sbatch", dir);
    f = fopen(path, "w");
    if (!f || bad) {
        fprintf(stderr, "%s: %s: %s\n", cmd, path, strerror(errno));
        if (f) fclose(f);
        return 2;
    }
    fprintf(f, "#!/bin/sh\n# joins the %u shards of the study %s into one file, exactly the "
               "file one run writes\n",
            n, name);
    fprintf(f, "#SBATCH --job-name=airhybrid-%s-merge\n#SBATCH --ntasks=1\n", name);
    fprintf(f, "#SBATCH --output=%s/merge.log\n", dir);
    if (so->partition) fprintf(f, "#SBATCH --partition=%s\n", so->partition);
    fprintf(f, "exec ");
    shq(f, J->bin);
    fprintf(f, " sweep --merge ");
    shq(f, J->out);
    for (unsigned k = 1; k <= n; k++) {
        fprintf(f, " ");
        shq(f, dir);
        fprintf(f, "/shard_%u.csv", k);
    }
    fprintf(f, "\n");
    if (fclose(f) != 0) {
        fprintf(stderr, "%s: %s: %s\n", cmd, path, strerror(errno));
        return 2;
    }
    return 0;
}

/* Both scripts through sbatch (path sbatch), the merge after the array; the job ids on
 * stdout.  0 or 2 (reported). */
static int submit(const slurm_job *J, char *sbatch, const char *cmd)
{
    const char *dir = J->dir;
    char job[256], job2[256], arg[PATH_MAX + 64], dep[300];
    snprintf(arg, sizeof arg, "%s/sweep.sbatch", dir);
    char *a1[] = {sbatch, (char *)"--parsable", arg, NULL};
    if (run_capture(a1, job, sizeof job) || !job[0]) {
        fprintf(stderr, "%s: sbatch %s failed%s%s\n", cmd, arg, job[0] ? ": " : "", job);
        return 2;
    }
    char *semi = strchr(job, ';'); /* "id;cluster" */
    if (semi) *semi = '\0';
    snprintf(dep, sizeof dep, "--dependency=afterany:%s", job);
    snprintf(arg, sizeof arg, "%s/merge.sbatch", dir);
    char *a2[] = {sbatch, (char *)"--parsable", dep, arg, NULL};
    if (run_capture(a2, job2, sizeof job2) || !job2[0]) {
        fprintf(stderr, "%s: sbatch %s failed%s%s (the job array %s is submitted)\n", cmd, arg,
                job2[0] ? ": " : "", job2, job);
        return 2;
    }
    semi = strchr(job2, ';');
    if (semi) *semi = '\0';
    printf("Submitted the job array %s (%u shards of the study %s) and the merge job %s (after "
           "it).\nThe merged result: %s\n",
           job, J->n, J->name, job2, J->out);
    return 0;
}

int ah_sweep_slurm(const ah_sweep_opts *o, const ah_slurm_opts *so, int argc_extra,
                   char *const *argv_extra, const char *cmd)
{
    char sbatch[PATH_MAX];
    int have = on_path("sbatch", sbatch, sizeof sbatch);
    if (so->submit && !have) {
        fprintf(stderr,
                "%s: --submit needs Slurm's sbatch, which is not on the PATH; without "
                "--submit, --slurm %s writes the job scripts to submit on a machine that has "
                "Slurm (sbatch %s/sweep.sbatch)\n",
                cmd, so->dir, so->dir);
        return 2;
    }
    slurm_job *J = calloc(1, sizeof *J);
    if (!J) {
        fprintf(stderr, "%s: out of memory\n", cmd);
        return 2;
    }
    int rc = study_points(o, so, J, cmd);
    if (!rc) rc = job_paths(o, so, J, cmd);
    if (!rc) rc = write_scripts(o, so, J, argc_extra, argv_extra, cmd);
    if (!rc && so->submit) rc = submit(J, sbatch, cmd);
    else if (!rc) {
        const char *dir = J->dir;
        printf("Wrote %s/sweep.sbatch (a job array of %u shards) and %s/merge.sbatch.\n"
               "Submit them with\n  id=$(sbatch --parsable %s/sweep.sbatch)\n"
               "  sbatch --dependency=afterany:$id %s/merge.sbatch\n"
               "or run this command again with --submit.  The merged result: %s\n",
               dir, J->n, dir, dir, dir, J->out);
        if (!have)
            printf("(sbatch is not on the PATH here: copy the scripts to a machine with "
                   "Slurm, or see docs/studies.md for GNU parallel over ssh.)\n");
    }
    free(J);
    return rc;
}
