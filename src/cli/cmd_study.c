/*
** cmd_study.c -- `gearqual study`: parameter studies and nightly suites.
**
**   study plan STUDY -o DIR        expand the study into DIR/cases/<run>/ (one case per run)
**   study run DIR [-j N] [--resubmit-failed] [-q]
**                                  run the planned cases on a local process pool
**   study shard DIR K              run the cases of shard K one after another (a Slurm array task)
**   study slurm DIR [--dry-run] [--resubmit-failed] [--wait] [--partition P]
**                                  write DIR/slurm/array.sbatch and submit it with sbatch
**   study status DIR               one line per run: ok, failed, missing
**   study merge DIR -o OUT [-q]    one table, statistics, report.pdf, junit.xml
**
** The pure part (parse, expand, model text, extraction, statistics) is
** src/study/; this file does the files, the processes and the messages.
** Layout of a study folder (docs/study-format.md):
**   DIR/study.ini                  the study file as planned (the executors and merge re-read it)
**   DIR/plan.json, DIR/plan.csv    every run: index, name, parameter values, shard
**   DIR/cases/<run>/model.ini      the base model with the run's values, provenance in its header
**   DIR/cases/<run>/expected.ini   the base's reference values (checks = base) or none
**   DIR/runs/<run>/                the run's evidence package (gearqual run)
**   DIR/status/<run>.status        exit status, wall time, peak memory of the run (written last)
**   DIR/logs/<run>.log             the run's stdout and stderr
**   DIR/slurm/                     array.sbatch, task_<index>_<job>.out/.err, submissions.log
** A run counts as done when its status file says exit 0 or 1 (checks ran,
** whatever their verdict) and its results.json is readable; the executors
** delete the status file before starting a run, so a run that dies leaves it
** missing, never stale.
*/
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <dirent.h>

#include <jansson.h>

#include "gq_analysis.h"
#include "gq_case.h"
#include "gq_check.h"
#include "gq_core.h"
#include "gq_diff.h"
#include "gq_ini.h"
#include "gq_io.h"
#include "gq_model.h"
#include "gq_render.h"
#include "gq_study.h"

#define P_MAX 4096

static int quiet;

static int report_err(const gq_error *e)
{
    char b[2048];
    fprintf(stderr, "gearqual: %s\n", gq_error_format(e, b, sizeof b));
    return e->code == GQ_EINPUT || e->code == GQ_EIO || e->code == GQ_ENOMEM ? 2 : 1;
}

static int mkdir_p(const char *path, gq_error *err)
{
    char b[P_MAX];
    snprintf(b, sizeof b, "%s", path);
    for (char *p = b + 1; *p; p++) {
        if (*p != '/') continue;
        *p = 0;
        if (mkdir(b, 0777) != 0 && errno != EEXIST)
            return gq_error_set(err, GQ_EIO, b, 0, NULL, "cannot create folder: %s", strerror(errno));
        *p = '/';
    }
    if (mkdir(b, 0777) != 0 && errno != EEXIST)
        return gq_error_set(err, GQ_EIO, b, 0, NULL, "cannot create folder: %s", strerror(errno));
    return GQ_OK;
}

static void remove_tree(const char *path)
{
    struct stat st;
    if (lstat(path, &st) != 0) return;
    if (S_ISDIR(st.st_mode)) {
        DIR *d = opendir(path);
        if (d) {
            struct dirent *e;
            while ((e = readdir(d))) {
                if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
                char p[P_MAX];
                gq_sfmt(p, sizeof p, "%s/%s", path, e->d_name);
                remove_tree(p);
            }
            closedir(d);
        }
        rmdir(path);
    } else
        unlink(path);
}

/* The gearqual the executors start: $GQ_GEARQUAL when set (the test suite's
** binary is not gearqual), else this executable. */
static void self_exe(char *out, size_t n)
{
    const char *env = getenv("GQ_GEARQUAL");
    if (env && env[0]) {
        if (!realpath(env, out)) gq_sfmt(out, n, "%s", env);
        return;
    }
    ssize_t l = readlink("/proc/self/exe", out, n - 1);
    if (l > 0) out[l] = 0;
    else gq_sfmt(out, n, "gearqual");
}

/* ------------------------------------------------------- a study folder */

typedef struct study_dir {
    char dir[P_MAX];
    gq_ini *ini;
    gq_study *s;
    gq_study_plan *p;
    char sha[65];
} study_dir;

static void study_dir_free(study_dir *d)
{
    gq_study_plan_free(d->p);
    gq_study_free(d->s);
    gq_ini_free(d->ini);
    memset(d, 0, sizeof *d);
}

/* Read DIR/study.ini (the copy plan made) and expand it again: planning is
** deterministic, so this is the plan. */
static int study_dir_open(const char *dir, study_dir *d, gq_error *err)
{
    memset(d, 0, sizeof *d);
    gq_sfmt(d->dir, sizeof d->dir, "%s", dir);
    size_t l = strlen(d->dir);
    while (l > 1 && d->dir[l - 1] == '/') d->dir[--l] = 0;
    char path[P_MAX];
    gq_sfmt(path, sizeof path, "%s/study.ini", d->dir);
    if (access(path, R_OK) != 0)
        return gq_error_set(err, GQ_EINPUT, path, 0, NULL, "not a planned study folder (run `gearqual study plan STUDY -o %s` first)", d->dir);
    int rc = gq_ini_read(path, &d->ini, err);
    if (!rc) rc = gq_study_parse(d->ini, &d->s, err);
    if (!rc && d->s->sampling == GQ_SAMPLING_POSTERIOR) {
        /* the posterior as planned: plan kept the base's model.ini beside the plan */
        char bp[P_MAX];
        gq_sfmt(bp, sizeof bp, "%s/base_model.ini", d->dir);
        gq_ini *bi = NULL;
        rc = gq_ini_read(bp, &bi, err);
        if (!rc) rc = gq_study_bind_posterior(d->s, bi, err);
        gq_ini_free(bi);
    }
    if (!rc) rc = gq_study_expand(d->s, &d->p, err);
    if (!rc) rc = gq_io_sha256_file(path, d->sha, err);
    if (rc) study_dir_free(d);
    return rc;
}

enum { ST_OK = 0, ST_FAILED = 1, ST_MISSING = 2, ST_NOQUANTITY = 3 };
static const char *const ST_NAME[] = { "ok", "failed", "missing", "error" };

typedef struct run_state {
    int state;
    int exit_code;         /* -1 when unknown */
    double wall_s;
    long maxrss_kb;
    char msg[512];
} run_state;

static void state_of(const study_dir *d, int i, run_state *r)
{
    memset(r, 0, sizeof *r);
    r->exit_code = -1;
    char path[P_MAX];
    gq_sfmt(path, sizeof path, "%s/status/%s.status", d->dir, d->p->name[i]);
    char *t = gq_io_read_text(path, NULL, NULL);
    if (!t) {
        r->state = ST_MISSING;
        gq_sfmt(r->msg, sizeof r->msg, "run %s has no result (never ran, still running, or killed): %s absent", d->p->name[i], path);
        return;
    }
    if (sscanf(t, "exit %d wall_s %lf maxrss_kb %ld", &r->exit_code, &r->wall_s, &r->maxrss_kb) < 1) r->exit_code = -1;
    free(t);
    if (r->exit_code < 0 || r->exit_code > 1) {
        r->state = ST_FAILED;
        char log[P_MAX];
        gq_sfmt(log, sizeof log, "%s/logs/%s.log", d->dir, d->p->name[i]);
        char *lt = gq_io_read_text(log, NULL, NULL), last[300] = "";
        if (lt) { /* the log's first line naming an error: gearqual prints file:line: key: message */
            char *e = strstr(lt, "gearqual: ");
            for (char *c = lt; c && *c; c = strchr(c, '\n') ? strchr(c, '\n') + 1 : NULL)
                if (!strncmp(c, "gearqual: ", 10)) { e = c; break; }
            if (e) {
                char *nl = strchr(e, '\n');
                gq_sfmt(last, sizeof last, "%.*s", (int)(nl ? nl - e : (long)strlen(e)), e);
            }
            free(lt);
        }
        gq_sfmt(r->msg, sizeof r->msg, "run %s failed (exit %d)%s%s", d->p->name[i], r->exit_code, last[0] ? ": " : "", last);
        return;
    }
    gq_sfmt(path, sizeof path, "%s/runs/%s/results.json", d->dir, d->p->name[i]);
    if (access(path, R_OK) != 0) {
        r->state = ST_MISSING;
        gq_sfmt(r->msg, sizeof r->msg, "run %s: %s absent", d->p->name[i], path);
        return;
    }
    r->state = ST_OK;
}

/* ----------------------------------------------------------------- plan */

static const char *const SAMPLING[] = { "grid", "list", "random", "posterior" };
static const char *const DIST[] = { "uniform", "normal", "lognormal" };

/* What the pipeline's read stage checks, without running an analysis: the
** planned model.ini and expected.ini parse, every key is known, the model
** builds. */
static int validate_case(const char *cdir, int with_checks, gq_error *err)
{
    char path[P_MAX];
    gq_ini *ini = NULL, *xini = NULL;
    gq_case *c = NULL;
    gq_model *m = NULL;
    gq_expected *x = NULL;
    void *cfg[64] = { 0 };
    gq_sfmt(path, sizeof path, "%s/model.ini", cdir);
    int rc = gq_ini_read(path, &ini, err);
    if (!rc) rc = gq_case_parse(ini, cdir, &c, err);
    for (int a = 0; !rc && a < gq_n_analyses && a < 64; a++)
        if (gq_analyses[a]->configure) rc = gq_analyses[a]->configure(ini, c, &cfg[a], err);
    if (!rc) rc = gq_ini_check_unused(ini, err);
    if (!rc) rc = gq_model_build(c, &m, err);
    gq_sfmt(path, sizeof path, "%s/expected.ini", cdir);
    if (!rc && with_checks) rc = gq_ini_read(path, &xini, err);
    if (!rc && with_checks) rc = gq_expected_parse(xini, &x, err);
    if (!rc && with_checks) rc = gq_ini_check_unused(xini, err);
    for (int a = 0; a < gq_n_analyses && a < 64; a++)
        if (cfg[a] && gq_analyses[a]->cfg_free) gq_analyses[a]->cfg_free(cfg[a]);
    gq_expected_free(x);
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(xini);
    gq_ini_free(ini);
    return rc;
}

static json_t *plan_json(const gq_study *s, const gq_study_plan *p, const char *sha)
{
    json_t *j = json_object();
    json_object_set_new(j, "schema", json_string("gearqual-study-plan/1"));
    json_object_set_new(j, "study", json_string(s->name));
    json_object_set_new(j, "title", json_string(s->title));
    json_object_set_new(j, "study_sha256", json_string(sha));
    json_object_set_new(j, "base", json_string(s->base));
    json_object_set_new(j, "analyses", json_string(s->only));
    json_object_set_new(j, "sampling", json_string(SAMPLING[s->sampling]));
    if (s->sampling == GQ_SAMPLING_RANDOM || s->sampling == GQ_SAMPLING_POSTERIOR) {
        char sd[32];
        gq_sfmt(sd, sizeof sd, "%llu", (unsigned long long)s->seed);
        json_object_set_new(j, "seed", json_string(sd));
        json_object_set_new(j, "generator", json_string("xoshiro256** seeded by splitmix64 per (seed, sample index)"));
    }
    json_object_set_new(j, "runs_per_task", json_integer(s->runs_per_task));
    json_t *pa = json_array();
    for (int k = 0; k < s->np; k++) {
        json_t *o = json_object();
        json_object_set_new(o, "name", json_string(s->p[k].name));
        char key[200];
        gq_sfmt(key, sizeof key, "%s.%s", s->p[k].section, s->p[k].key);
        json_object_set_new(o, "key", json_string(key));
        if (s->sampling == GQ_SAMPLING_POSTERIOR) {
            json_object_set_new(o, "distribution", json_string("posterior of ln p (joint, [calibration_posterior])"));
            json_object_set_new(o, "calibrated", json_real(s->p[k].mean));
            json_object_set_new(o, "sigma_ln", json_real(s->p[k].sd));
        } else if (s->sampling == GQ_SAMPLING_RANDOM) {
            json_object_set_new(o, "distribution", json_string(DIST[s->p[k].dist]));
            json_object_set_new(o, "min", json_real(s->p[k].lo));
            json_object_set_new(o, "max", json_real(s->p[k].hi));
            if (s->p[k].dist == GQ_DIST_NORMAL) {
                json_object_set_new(o, "mean", json_real(s->p[k].mean));
                json_object_set_new(o, "sd", json_real(s->p[k].sd));
            } else if (s->p[k].dist == GQ_DIST_LOGNORMAL) {
                json_object_set_new(o, "median", json_real(s->p[k].mean));
                json_object_set_new(o, "sigma", json_real(s->p[k].sd));
            }
        }
        json_array_append_new(pa, o);
    }
    json_object_set_new(j, "parameters", pa);
    json_t *qa = json_array();
    for (int c = 0; c < s->nc; c++) {
        json_t *o = json_object();
        json_object_set_new(o, "name", json_string(s->q[c].name));
        json_object_set_new(o, "key", json_string(s->q[c].key));
        json_array_append_new(qa, o);
    }
    json_object_set_new(j, "collect", qa);
    json_t *ra = json_array();
    for (int i = 0; i < p->n; i++) {
        json_t *o = json_object();
        json_object_set_new(o, "sample", json_integer(i + 1));
        json_object_set_new(o, "run", json_string(p->name[i]));
        json_object_set_new(o, "shard", json_integer(i / s->runs_per_task));
        json_t *v = json_object();
        for (int k = 0; k < s->np; k++) json_object_set_new(v, s->p[k].name, json_real(p->value[(size_t)i * s->np + k]));
        json_object_set_new(o, "values", v);
        json_array_append_new(ra, o);
    }
    json_object_set_new(j, "runs", ra);
    return j;
}

static int dump_json(json_t *j, const char *path, gq_error *err)
{
    char *t = json_dumps(j, JSON_INDENT(1) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(17));
    if (!t) return gq_error_set(err, GQ_ENOMEM, path, 0, NULL, "out of memory");
    int rc = gq_io_write_text(path, t, "\n", err);
    free(t);
    return rc;
}

static int cmd_plan(int argc, char **argv)
{
    const char *study = NULL, *out = NULL;
    for (int i = 0; i < argc; i++) {
        if (!strcmp(argv[i], "-o") && i + 1 < argc) out = argv[++i];
        else if (!strcmp(argv[i], "-q")) quiet = 1;
        else if (argv[i][0] == '-' || study) { fprintf(stderr, "gearqual: study plan: unexpected argument %s\n", argv[i]); return 2; }
        else study = argv[i];
    }
    if (!study || !out) { fprintf(stderr, "usage: gearqual study plan STUDY -o DIR\n"); return 2; }
    gq_error err;
    gq_error_clear(&err);
    gq_ini *ini = NULL;
    gq_study *s = NULL;
    gq_study_plan *p = NULL;
    char *base_model = NULL, *base_expected = NULL, *study_text = NULL, *pj = NULL, *old = NULL;
    json_t *j = NULL;
    char staging[P_MAX] = "";
    int rc = gq_ini_read(study, &ini, &err);
    if (!rc) rc = gq_study_parse(ini, &s, &err);
    char sha[65] = "";
    if (!rc) rc = gq_io_sha256_file(study, sha, &err);
    if (rc) goto done;
    /* the base case, relative to the study file */
    char base[P_MAX], sdir[P_MAX], path[P_MAX];
    gq_sfmt(sdir, sizeof sdir, "%s", study);
    char *sl = strrchr(sdir, '/');
    if (sl) *sl = 0;
    else gq_sfmt(sdir, sizeof sdir, ".");
    if (s->base[0] == '/') gq_sfmt(base, sizeof base, "%s", s->base);
    else gq_sfmt(base, sizeof base, "%s/%s", sdir, s->base);
    gq_sfmt(path, sizeof path, "%s/model.ini", base);
    base_model = gq_io_read_text(path, NULL, NULL);
    if (!base_model) {
        rc = gq_error_set(&err, GQ_EINPUT, study, gq_ini_find(ini, "study", "base")->line, "study.base",
                          "cannot read the base case's model.ini (%s): %s", path, strerror(errno));
        goto done;
    }
    if (s->sampling == GQ_SAMPLING_POSTERIOR) {   /* the law of the draws is the base's posterior */
        gq_ini *bi = NULL;
        rc = gq_ini_read(path, &bi, &err);
        if (!rc) rc = gq_study_bind_posterior(s, bi, &err);
        gq_ini_free(bi);
        if (rc) goto done;
    }
    if ((rc = gq_study_expand(s, &p, &err))) goto done;
    if (s->checks == GQ_STUDY_CHECKS_BASE) {
        gq_sfmt(path, sizeof path, "%s/expected.ini", base);
        base_expected = gq_io_read_text(path, NULL, NULL);
        if (!base_expected) {
            rc = gq_error_set(&err, GQ_EINPUT, study, gq_ini_find(ini, "study", "base")->line, "study.base",
                              "cannot read the base case's expected.ini (%s): %s", path, strerror(errno));
            goto done;
        }
    }
    study_text = gq_io_read_text(study, NULL, NULL);
    if (!study_text) { rc = gq_error_set(&err, GQ_EIO, study, 0, NULL, "cannot read: %s", strerror(errno)); goto done; }

    /* a folder holding a different plan is refused, the same plan is planned again (repairs case files) */
    j = plan_json(s, p, sha);
    pj = json_dumps(j, JSON_INDENT(1) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(17));
    gq_sfmt(path, sizeof path, "%s/plan.json", out);
    old = gq_io_read_text(path, NULL, NULL);
    if (old) {
        size_t lo = strlen(old);
        if (lo && old[lo - 1] == '\n') old[--lo] = 0;
        if (strcmp(old, pj)) {
            rc = gq_error_set(&err, GQ_EINPUT, path, 0, NULL,
                              "%s already holds a different plan; plan into a new folder", out);
            goto done;
        }
    }
    if ((rc = mkdir_p(out, &err))) goto done;
    gq_sfmt(staging, sizeof staging, "%s/.plan-staging-%ld", out, (long)getpid());
    remove_tree(staging);
    gq_sfmt(path, sizeof path, "%s/cases", staging);
    if ((rc = mkdir_p(path, &err))) goto done;
    for (int i = 0; i < p->n && !rc; i++) {
        char prov[4096], cdir[P_MAX];
        int l = snprintf(prov, sizeof prov,
                         "Planned by `gearqual study plan` (gearqual %s): study %s, run %s = sample %d of %d\n"
                         "study file sha256 %s, base case %s, sampling %s",
                         GQ_VERSION, s->name, p->name[i], i + 1, p->n, sha, s->base, SAMPLING[s->sampling]);
        if ((s->sampling == GQ_SAMPLING_RANDOM || s->sampling == GQ_SAMPLING_POSTERIOR) && l > 0 && l < (int)sizeof prov)
            l += snprintf(prov + l, sizeof prov - (size_t)l, ", seed %llu", (unsigned long long)s->seed);
        for (int k = 0; k < s->np && l > 0 && l < (int)sizeof prov; k++)
            l += snprintf(prov + l, sizeof prov - (size_t)l, "\n%s: %s.%s = %.10g", s->p[k].name, s->p[k].section,
                          s->p[k].key, p->value[(size_t)i * s->np + k]);
        char *text = NULL;
        if ((rc = gq_study_model_text(base_model, s, p, i, prov, &text, &err))) {
            gq_sfmt(err.file, sizeof err.file, "%s/model.ini", base);
            break;
        }
        gq_sfmt(cdir, sizeof cdir, "%s/cases/%s", staging, p->name[i]);
        rc = mkdir_p(cdir, &err);
        gq_sfmt(path, sizeof path, "%s/model.ini", cdir);
        if (!rc) rc = gq_io_write_text(path, text, NULL, &err);
        free(text);
        gq_sfmt(path, sizeof path, "%s/expected.ini", cdir);
        if (!rc && base_expected) rc = gq_io_write_text(path, base_expected, NULL, &err);
        if (!rc && (rc = validate_case(cdir, base_expected != NULL, &err))) {
            /* name the planned file as it will be after planning */
            char fixed[sizeof err.file];
            size_t sl2 = strlen(staging);
            if (!strncmp(err.file, staging, sl2)) {
                gq_sfmt(fixed, sizeof fixed, "%s%s", out, err.file + sl2);
                memcpy(err.file, fixed, sizeof fixed);
            }
            char m2[sizeof err.msg];
            gq_sfmt(m2, sizeof m2, "%s (planned run %s of study %s; nothing was written)", err.msg, p->name[i], s->name);
            memcpy(err.msg, m2, sizeof m2);
        }
    }
    if (rc) goto done;
    gq_sfmt(path, sizeof path, "%s/study.ini", staging);
    if ((rc = gq_io_write_text(path, study_text, NULL, &err))) goto done;
    if (s->sampling == GQ_SAMPLING_POSTERIOR) {   /* the posterior as planned, for the executors and the merge */
        gq_sfmt(path, sizeof path, "%s/base_model.ini", staging);
        if ((rc = gq_io_write_text(path, base_model, NULL, &err))) goto done;
    }
    gq_sfmt(path, sizeof path, "%s/plan.json", staging);
    if ((rc = dump_json(j, path, &err))) goto done;
    {
        size_t cap = 256 + (size_t)p->n * (64 + 26 * (size_t)s->np) + 64 * (size_t)s->np;
        char *csv = malloc(cap);
        if (!csv) { rc = gq_error_set(&err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
        size_t l = 0;
        l += (size_t)snprintf(csv + l, cap - l, "sample,run,shard");
        for (int k = 0; k < s->np; k++) l += (size_t)snprintf(csv + l, cap - l, ",%s", s->p[k].name);
        l += (size_t)snprintf(csv + l, cap - l, "\n");
        for (int i = 0; i < p->n; i++) {
            l += (size_t)snprintf(csv + l, cap - l, "%d,%s,%d", i + 1, p->name[i], i / s->runs_per_task);
            for (int k = 0; k < s->np; k++) l += (size_t)snprintf(csv + l, cap - l, ",%.10g", p->value[(size_t)i * s->np + k]);
            l += (size_t)snprintf(csv + l, cap - l, "\n");
        }
        gq_sfmt(path, sizeof path, "%s/plan.csv", staging);
        rc = gq_io_write_text(path, csv, NULL, &err);
        free(csv);
        if (rc) goto done;
    }
    /* move into place: cases first, the plan last */
    gq_sfmt(path, sizeof path, "%s/cases", out);
    if ((rc = mkdir_p(path, &err))) goto done;
    for (int i = 0; i < p->n && !rc; i++) {
        char a[P_MAX], b[P_MAX];
        gq_sfmt(a, sizeof a, "%s/cases/%s", staging, p->name[i]);
        gq_sfmt(b, sizeof b, "%s/cases/%s", out, p->name[i]);
        remove_tree(b);
        if (rename(a, b) != 0) rc = gq_error_set(&err, GQ_EIO, b, 0, NULL, "cannot move into place: %s", strerror(errno));
    }
    static const char *const top[] = { "base_model.ini", "study.ini", "plan.csv", "plan.json" };
    for (int t = s->sampling == GQ_SAMPLING_POSTERIOR ? 0 : 1; t < 4 && !rc; t++) {
        char a[P_MAX], b[P_MAX];
        gq_sfmt(a, sizeof a, "%s/%s", staging, top[t]);
        gq_sfmt(b, sizeof b, "%s/%s", out, top[t]);
        if (rename(a, b) != 0) rc = gq_error_set(&err, GQ_EIO, b, 0, NULL, "cannot move into place: %s", strerror(errno));
    }
    if (!rc && !quiet)
        printf("study %s: %d runs planned in %s/cases (%d shards of up to %d runs)\n", s->name, p->n, out,
               gq_study_nshards(s, p), s->runs_per_task);
done:
    if (staging[0]) remove_tree(staging);
    free(old);
    free(pj);
    json_decref(j);
    free(study_text);
    free(base_expected);
    free(base_model);
    gq_study_plan_free(p);
    gq_study_free(s);
    gq_ini_free(ini);
    return rc ? report_err(&err) : 0;
}

/* ------------------------------------------------------------ executors */

typedef struct child { pid_t pid; int run; double t0; } child;

/* Start `gearqual run DIR/cases/<run> -o DIR/runs/<run> -q [--only A]` with
** its output in DIR/logs/<run>.log; -1 when it could not start. */
static pid_t start_run(const study_dir *d, int i, const char *exe)
{
    char cdir[P_MAX], odir[P_MAX], log[P_MAX], st[P_MAX];
    gq_sfmt(st, sizeof st, "%s/status/%s.status", d->dir, d->p->name[i]);
    unlink(st);
    gq_sfmt(cdir, sizeof cdir, "%s/cases/%s", d->dir, d->p->name[i]);
    gq_sfmt(odir, sizeof odir, "%s/runs/%s", d->dir, d->p->name[i]);
    gq_sfmt(log, sizeof log, "%s/logs/%s.log", d->dir, d->p->name[i]);
    fflush(NULL);
    pid_t pid = fork();
    if (pid != 0) return pid;
    int fd = open(log, O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (fd >= 0) { dup2(fd, 1); dup2(fd, 2); close(fd); }
    int nfd = open("/dev/null", O_RDONLY);
    if (nfd >= 0) { dup2(nfd, 0); close(nfd); }
    /* one thread per run: the pool (or Slurm) provides the parallelism, and
    ** every executor runs the same arithmetic */
    setenv("OMP_NUM_THREADS", "1", 1);
    setenv("OPENBLAS_NUM_THREADS", "1", 1);
    char *av[12];
    int n = 0;
    av[n++] = (char *)exe;
    av[n++] = "run";
    av[n++] = cdir;
    av[n++] = "-o";
    av[n++] = odir;
    av[n++] = "-q";
    if (d->s->only[0]) { av[n++] = "--only"; av[n++] = d->s->only; }
    if (d->s->checks == GQ_STUDY_CHECKS_NONE) av[n++] = "--no-checks";
    av[n] = NULL;
    execv(exe, av);
    fprintf(stderr, "gearqual: cannot execute %s: %s\n", exe, strerror(errno));
    _exit(127);
}

static void finish_run(const study_dir *d, int i, int status, const struct rusage *ru, double wall)
{
    int code = WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : 255;
    char st[P_MAX], text[200];
    gq_sfmt(st, sizeof st, "%s/status/%s.status", d->dir, d->p->name[i]);
    gq_sfmt(text, sizeof text, "exit %d\nwall_s %.3f\nmaxrss_kb %ld\n", code, wall, ru ? ru->ru_maxrss : 0L);
    gq_error e;
    gq_error_clear(&e);
    if (gq_io_write_text(st, text, NULL, &e)) report_err(&e);
    if (!quiet)
        fprintf(stderr, "gearqual: study %s: run %s %s (exit %d, %.2f s)\n", d->s->name, d->p->name[i],
                code <= 1 ? "done" : "FAILED", code, wall);
}

/* Run the listed runs, at most jobs at a time. Returns the number of runs
** that failed (exit >= 2 or a signal). */
static int pool(const study_dir *d, const int *list, int n, int jobs)
{
    char exe[P_MAX];
    self_exe(exe, sizeof exe);
    const char *sub[] = { "runs", "logs", "status" };
    for (int k = 0; k < 3; k++) {
        char p[P_MAX];
        gq_error e;
        gq_sfmt(p, sizeof p, "%s/%s", d->dir, sub[k]);
        if (mkdir_p(p, &e)) { report_err(&e); return n; }
    }
    child *ch = calloc((size_t)(jobs > 0 ? jobs : 1), sizeof *ch);
    if (!ch) return n;
    int next = 0, active = 0, failed = 0;
    while (next < n || active > 0) {
        while (active < jobs && next < n) {
            pid_t pid = start_run(d, list[next], exe);
            if (pid < 0) {
                fprintf(stderr, "gearqual: cannot start run %s: %s\n", d->p->name[list[next]], strerror(errno));
                finish_run(d, list[next], 255 << 8, NULL, 0);
                failed++;
                next++;
                continue;
            }
            for (int s = 0; s < jobs; s++)
                if (!ch[s].pid) { ch[s].pid = pid; ch[s].run = list[next]; ch[s].t0 = gq_wall_s(); break; }
            active++;
            next++;
        }
        if (!active) break;
        int status;
        struct rusage ru;
        pid_t pid = wait4(-1, &status, 0, &ru);
        if (pid < 0) {
            if (errno == EINTR) continue;
            break;
        }
        for (int s = 0; s < jobs; s++)
            if (ch[s].pid == pid) {
                finish_run(d, ch[s].run, status, &ru, gq_wall_s() - ch[s].t0);
                if (!(WIFEXITED(status) && WEXITSTATUS(status) <= 1)) failed++;
                ch[s].pid = 0;
                active--;
                break;
            }
    }
    free(ch);
    return failed;
}

static int cmd_run(int argc, char **argv)
{
    const char *dir = NULL;
    int jobs = (int)sysconf(_SC_NPROCESSORS_ONLN), only_failed = 0;
    if (jobs < 1) jobs = 1;
    for (int i = 0; i < argc; i++) {
        if (!strcmp(argv[i], "-j") && i + 1 < argc) {
            char *e;
            long v = strtol(argv[++i], &e, 10);
            if (*e || v < 1 || v > 4096) { fprintf(stderr, "gearqual: study run: -j expects 1..4096\n"); return 2; }
            jobs = (int)v;
        } else if (!strcmp(argv[i], "--resubmit-failed")) only_failed = 1;
        else if (!strcmp(argv[i], "-q")) quiet = 1;
        else if (argv[i][0] == '-' || dir) { fprintf(stderr, "gearqual: study run: unexpected argument %s\n", argv[i]); return 2; }
        else dir = argv[i];
    }
    if (!dir) { fprintf(stderr, "usage: gearqual study run DIR [-j N] [--resubmit-failed] [-q]\n"); return 2; }
    study_dir d;
    gq_error err;
    gq_error_clear(&err);
    if (study_dir_open(dir, &d, &err)) return report_err(&err);
    int *list = malloc((size_t)d.p->n * sizeof *list), n = 0;
    if (!list) { study_dir_free(&d); return 2; }
    for (int i = 0; i < d.p->n; i++) {
        run_state r;
        if (only_failed) state_of(&d, i, &r);
        if (!only_failed || r.state != ST_OK) list[n++] = i;
    }
    double t0 = gq_wall_s();
    int failed = n ? pool(&d, list, n, jobs) : 0;
    printf("study %s: %d runs executed on %d local workers in %.1f s, %d failed%s\n", d.s->name, n, jobs,
           gq_wall_s() - t0, failed, failed ? " (gearqual study run DIR --resubmit-failed runs them again)" : "");
    free(list);
    study_dir_free(&d);
    return failed ? 1 : 0;
}

static int cmd_shard(int argc, char **argv)
{
    const char *pos[2] = { NULL, NULL };
    int np = 0;
    for (int i = 0; i < argc; i++) {
        if (!strcmp(argv[i], "-q")) quiet = 1;
        else if (np < 2 && argv[i][0] != '-') pos[np++] = argv[i];
        else np = 3;
    }
    if (np != 2) { fprintf(stderr, "usage: gearqual study shard DIR K [-q]\n"); return 2; }
    char *e;
    long k = strtol(pos[1], &e, 10);
    study_dir d;
    gq_error err;
    gq_error_clear(&err);
    if (study_dir_open(pos[0], &d, &err)) return report_err(&err);
    int ns = gq_study_nshards(d.s, d.p);
    if (*e || k < 0 || k >= ns) {
        fprintf(stderr, "gearqual: study shard: K must be 0..%d\n", ns - 1);
        study_dir_free(&d);
        return 2;
    }
    int first, count, list[10000];
    gq_study_shard_range(d.s, d.p, (int)k, &first, &count);
    for (int i = 0; i < count; i++) list[i] = first + i;
    int failed = pool(&d, list, count, 1);
    printf("study %s: shard %ld: runs %s..%s, %d failed\n", d.s->name, k, d.p->name[first],
           d.p->name[first + count - 1], failed);
    study_dir_free(&d);
    return failed ? 1 : 0;
}

static int cmd_status(int argc, char **argv)
{
    if (argc != 1) { fprintf(stderr, "usage: gearqual study status DIR\n"); return 2; }
    study_dir d;
    gq_error err;
    gq_error_clear(&err);
    if (study_dir_open(argv[0], &d, &err)) return report_err(&err);
    int cnt[4] = { 0 };
    for (int i = 0; i < d.p->n; i++) {
        run_state r;
        state_of(&d, i, &r);
        cnt[r.state]++;
        printf("%s shard %d: %s%s%s\n", d.p->name[i], i / d.s->runs_per_task, ST_NAME[r.state],
               r.state != ST_OK ? ": " : "", r.state != ST_OK ? r.msg : "");
    }
    printf("study %s: %d runs: %d ok, %d failed, %d missing\n", d.s->name, d.p->n, cnt[ST_OK], cnt[ST_FAILED], cnt[ST_MISSING]);
    study_dir_free(&d);
    return cnt[ST_OK] == d.p->n ? 0 : 1;
}

/* ---------------------------------------------------------------- Slurm */

/* Time and memory of one run: the largest measured over the runs already
** done, or a pilot run of the first case (as `gearqual bench` measures a
** stage: wall clock and peak resident memory). */
static int estimate(study_dir *d, double *wall_s, long *rss_kb, int *measured, char *how, size_t nhow)
{
    *wall_s = 0;
    *rss_kb = 0;
    *measured = 0;
    for (int i = 0; i < d->p->n; i++) {
        run_state r;
        state_of(d, i, &r);
        if (r.state != ST_OK) continue;
        (*measured)++;
        if (r.wall_s > *wall_s) *wall_s = r.wall_s;
        if (r.maxrss_kb > *rss_kb) *rss_kb = r.maxrss_kb;
    }
    if (*measured) {
        gq_sfmt(how, nhow, "largest of %d finished runs: %.2f s, %ld MB peak", *measured, *wall_s, *rss_kb / 1024);
        return 0;
    }
    /* pilot: run the first case into DIR/pilot (outside runs/, not a result) */
    char exe[P_MAX], cdir[P_MAX], odir[P_MAX];
    self_exe(exe, sizeof exe);
    gq_sfmt(cdir, sizeof cdir, "%s/cases/%s", d->dir, d->p->name[0]);
    gq_sfmt(odir, sizeof odir, "%s/pilot", d->dir);
    fflush(NULL);
    double t0 = gq_wall_s();
    pid_t pid = fork();
    if (pid == 0) {
        int nfd = open("/dev/null", O_RDWR);
        if (nfd >= 0) { dup2(nfd, 0); dup2(nfd, 1); dup2(nfd, 2); close(nfd); }
        setenv("OMP_NUM_THREADS", "1", 1);
        char *av[12];
        int n = 0;
        av[n++] = exe; av[n++] = "run"; av[n++] = cdir; av[n++] = "-o"; av[n++] = odir; av[n++] = "-q";
        if (d->s->only[0]) { av[n++] = "--only"; av[n++] = d->s->only; }
        if (d->s->checks == GQ_STUDY_CHECKS_NONE) av[n++] = "--no-checks";
        av[n] = NULL;
        execv(exe, av);
        _exit(127);
    }
    if (pid < 0) return -1;
    int status;
    struct rusage ru;
    if (wait4(pid, &status, 0, &ru) < 0) return -1;
    *wall_s = gq_wall_s() - t0;
    *rss_kb = ru.ru_maxrss;
    gq_sfmt(how, nhow, "pilot run of %s on this machine: %.2f s, %ld MB peak (exit %d)", d->p->name[0], *wall_s,
            *rss_kb / 1024, WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    return 0;
}

static int cmd_slurm(int argc, char **argv)
{
    const char *dir = NULL, *partition = NULL;
    int dry = 0, only_failed = 0, wait = 0;
    for (int i = 0; i < argc; i++) {
        if (!strcmp(argv[i], "--dry-run")) dry = 1;
        else if (!strcmp(argv[i], "--resubmit-failed")) only_failed = 1;
        else if (!strcmp(argv[i], "--wait")) wait = 1;
        else if (!strcmp(argv[i], "--partition") && i + 1 < argc) partition = argv[++i];
        else if (!strcmp(argv[i], "-q")) quiet = 1;
        else if (argv[i][0] == '-' || dir) { fprintf(stderr, "gearqual: study slurm: unexpected argument %s\n", argv[i]); return 2; }
        else dir = argv[i];
    }
    if (!dir) {
        fprintf(stderr, "usage: gearqual study slurm DIR [--dry-run] [--resubmit-failed] [--wait] [--partition P]\n");
        return 2;
    }
    study_dir d;
    gq_error err;
    gq_error_clear(&err);
    if (study_dir_open(dir, &d, &err)) return report_err(&err);
    int rc = 0;
    char adir[P_MAX], exe[P_MAX], arr[8192] = "", how[256] = "";
    if (!realpath(d.dir, adir)) { fprintf(stderr, "gearqual: %s: %s\n", d.dir, strerror(errno)); study_dir_free(&d); return 2; }
    self_exe(exe, sizeof exe);
    int ns = gq_study_nshards(d.s, d.p), nsel = 0;
    for (int k = 0; k < ns; k++) {
        int first, count, need = !only_failed;
        gq_study_shard_range(d.s, d.p, k, &first, &count);
        for (int i = first; i < first + count && !need; i++) {
            run_state r;
            state_of(&d, i, &r);
            need = r.state != ST_OK;
        }
        if (!need) continue;
        size_t l = strlen(arr);
        if (l + 16 >= sizeof arr) {
            fprintf(stderr, "gearqual: study slurm: too many shards to list; raise runs_per_task in the study\n");
            study_dir_free(&d);
            return 2;
        }
        gq_sfmt(arr + l, sizeof arr - l, "%s%d", nsel ? "," : "", k);
        nsel++;
    }
    if (nsel == 0) {
        printf("study %s: every run is done; nothing to submit\n", d.s->name);
        study_dir_free(&d);
        return 0;
    }
    if (!only_failed) gq_sfmt(arr, sizeof arr, "0-%d", ns - 1);
    if (ns > 1000) {
        fprintf(stderr, "gearqual: study slurm: %d shards exceed Slurm's default MaxArraySize (1001); raise runs_per_task\n", ns);
        study_dir_free(&d);
        return 2;
    }
    double wall;
    long rss;
    int measured;
    if (estimate(&d, &wall, &rss, &measured, how, sizeof how)) {
        fprintf(stderr, "gearqual: study slurm: cannot run the pilot: %s\n", strerror(errno));
        study_dir_free(&d);
        return 2;
    }
    /* a task runs runs_per_task runs one after the other: 3x the measured
    ** time (other hosts, other load) plus a minute to start; memory 1.5x the
    ** peak plus 100 MB, in steps of 64 MB */
    long tmin = (long)ceil((3.0 * wall * d.s->runs_per_task + 60.0) / 60.0);
    long mem = ((long)ceil(1.5 * (double)rss / 1024.0 + 100.0) + 63) / 64 * 64;
    char script[16384];
    gq_sfmt(script, sizeof script,
            "#!/bin/sh\n"
            "# gearqual study %s: %d runs in %d shards of up to %d runs (one array task per shard)\n"
            "# written by `gearqual study slurm` (gearqual %s); time and memory from the %s,\n"
            "# times 3 (plus 1 min) and 1.5 (plus 100 MB) per task\n"
            "#SBATCH --job-name=gq-%s\n"
            "#SBATCH --array=%s\n"
            "#SBATCH --ntasks=1\n"
            "#SBATCH --cpus-per-task=1\n"
            "#SBATCH --time=%ld\n"
            "#SBATCH --mem=%ldM\n"
            "#SBATCH --output=%s/slurm/task_%%a_%%A.out\n"
            "#SBATCH --error=%s/slurm/task_%%a_%%A.err\n"
            "%s%s%s"
            "export OMP_NUM_THREADS=1\n"
            "exec '%s' study shard '%s' \"$SLURM_ARRAY_TASK_ID\"\n",
            d.s->name, d.p->n, ns, d.s->runs_per_task, GQ_VERSION, how, d.s->name, arr, tmin, mem, adir, adir,
            partition ? "#SBATCH --partition=" : "", partition ? partition : "", partition ? "\n" : "", exe, adir);
    if (dry) {
        fputs(script, stdout);
        study_dir_free(&d);
        return 0;
    }
    char sdir[P_MAX], spath[P_MAX];
    gq_sfmt(sdir, sizeof sdir, "%s/slurm", adir);
    gq_sfmt(spath, sizeof spath, "%s/array.sbatch", sdir);
    if ((rc = mkdir_p(sdir, &err)) || (rc = gq_io_write_text(spath, script, NULL, &err))) { study_dir_free(&d); return report_err(&err); }
    /* sbatch --parsable prints the job id */
    int pfd[2];
    if (pipe(pfd) != 0) { study_dir_free(&d); return 2; }
    fflush(NULL);
    pid_t pid = fork();
    if (pid == 0) {
        close(pfd[0]);
        dup2(pfd[1], 1);
        close(pfd[1]);
        if (wait) execlp("sbatch", "sbatch", "--parsable", "--wait", spath, (char *)NULL);
        else execlp("sbatch", "sbatch", "--parsable", spath, (char *)NULL);
        fprintf(stderr, "gearqual: cannot execute sbatch: %s (is Slurm installed? --dry-run prints the script)\n", strerror(errno));
        _exit(127);
    }
    close(pfd[1]);
    char jid[128] = "";
    ssize_t got = pid > 0 ? read(pfd[0], jid, sizeof jid - 1) : -1;
    if (got > 0) {
        jid[got] = 0;
        jid[strcspn(jid, ";\n")] = 0;
    } else jid[0] = 0;
    if (!quiet && jid[0]) printf("study %s: submitted job %s (array %s)%s\n", d.s->name, jid, arr, wait ? ", waiting" : "");
    fflush(stdout);
    /* drain the rest (sbatch --wait prints nothing more) */
    char junk[256];
    while (pid > 0 && read(pfd[0], junk, sizeof junk) > 0) {}
    close(pfd[0]);
    int status = 0;
    if (pid < 0 || waitpid(pid, &status, 0) < 0) { study_dir_free(&d); return 2; }
    int code = WIFEXITED(status) ? WEXITSTATUS(status) : 2;
    char lpath[P_MAX], line[P_MAX];
    gq_sfmt(lpath, sizeof lpath, "%s/submissions.log", sdir);
    FILE *lf = fopen(lpath, "a");
    if (lf) {
        time_t now = time(NULL);
        struct tm tm;
        gmtime_r(&now, &tm);
        char ts[32];
        strftime(ts, sizeof ts, "%Y-%m-%dT%H:%M:%SZ", &tm);
        gq_sfmt(line, sizeof line, "%s job %s array %s time %ld min mem %ld MB sbatch exit %d\n", ts, jid[0] ? jid : "-", arr, tmin, mem, code);
        fputs(line, lf);
        fclose(lf);
    }
    if (!jid[0] && code != 0) {
        fprintf(stderr, "gearqual: sbatch failed (exit %d); the script is %s\n", code, spath);
        study_dir_free(&d);
        return 2;
    }
    if (wait) printf("study %s: job %s finished (sbatch exit %d)\n", d.s->name, jid, code);
    study_dir_free(&d);
    return wait && code ? 1 : 0;
}

/* ---------------------------------------------------------------- merge */

static void csv_field(FILE *f, const char *s)
{
    if (!strpbrk(s, ",\"\n\r")) { fputs(s, f); return; }
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"') fputc('"', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

static void xml_attr(FILE *f, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '&': fputs("&amp;", f); break;
        case '"': fputs("&quot;", f); break;
        default: if ((unsigned char)*s >= 0x20) fputc(*s, f);
        }
    }
}

static json_t *num_or_null(double x) { return gq_isfinite(x) ? json_real(x) : json_null(); }

/* One figure per collected quantity: its histogram, then a scatter against
** every varied parameter. */
static int study_figures(const study_dir *d, const double *q, const int *state, const char *fdir, gq_figures *figs,
                         gq_error *err)
{
    const gq_study *s = d->s;
    int n = d->p->n;
    double *x = malloc((size_t)n * sizeof *x), *y = malloc((size_t)n * sizeof *y);
    int rc = GQ_OK;
    if (!x || !y) { free(x); free(y); return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
    if ((rc = mkdir_p(fdir, err))) goto done;
    for (int c = 0; c < s->nc && !rc; c++) {
        int m = 0;
        for (int i = 0; i < n; i++)
            if (state[i] == ST_OK && gq_isfinite(q[(size_t)i * s->nc + c])) y[m++] = q[(size_t)i * s->nc + c];
        if (m == 0) continue;
        int panels = 1 + s->np, cols = panels < 3 ? panels : 3, rows = (panels + cols - 1) / cols;
        gq_plot *pl = gq_plot_alloc(rows, cols, 6.5, 2.3 * rows + 0.4);
        if (!pl) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); break; }
        char lab[128];
        gq_sfmt(lab, sizeof lab, "%s", s->q[c].name);
        gq_plot_suptitle(pl, lab);
        /* histogram: Sturges' number of bins */
        double lo = y[0], hi = y[0];
        for (int i = 1; i < m; i++) { if (y[i] < lo) lo = y[i]; if (y[i] > hi) hi = y[i]; }
        int nb = (int)ceil(log2((double)m)) + 1;
        if (nb < 1) nb = 1;
        if (nb > 30) nb = 30;
        if (!(hi > lo)) nb = 1;
        double w = hi > lo ? (hi - lo) / nb : (fabs(lo) > 0 ? fabs(lo) * 1e-3 : 1.0);
        double cx[30], cnt[30];
        for (int b = 0; b < nb; b++) { cx[b] = (hi > lo ? lo : lo - 0.5 * w) + (b + 0.5) * w; cnt[b] = 0; }
        for (int i = 0; i < m; i++) {
            int b = hi > lo ? (int)((y[i] - lo) / w) : 0;
            if (b >= nb) b = nb - 1;
            cnt[b] += 1;
        }
        gq_plot_select(pl, 0);
        gq_plot_labels(pl, "distribution", lab, "runs");
        gq_plot_style bs = gq_plot_style_line(0);
        gq_plot_bars(pl, nb, cx, cnt, 0.9 * w, NULL, &bs, NULL);
        for (int k = 0; k < s->np; k++) {
            int mm = 0;
            for (int i = 0; i < n; i++)
                if (state[i] == ST_OK && gq_isfinite(q[(size_t)i * s->nc + c])) {
                    x[mm] = d->p->value[(size_t)i * s->np + k];
                    y[mm] = q[(size_t)i * s->nc + c];
                    mm++;
                }
            gq_plot_select(pl, 1 + k);
            gq_plot_labels(pl, NULL, s->p[k].name, lab);
            gq_plot_style ms = gq_plot_style_marker(1 + k, GQ_MARK_CIRCLE, 1);
            gq_plot_line(pl, mm, x, y, NULL, &ms);
        }
        if (figs->n >= figs->cap) {
            int nc2 = figs->cap ? 2 * figs->cap : 16;
            gq_figure *nf = realloc(figs->f, (size_t)nc2 * sizeof *nf);
            if (!nf) { gq_plot_free(pl); rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); break; }
            figs->f = nf;
            figs->cap = nc2;
        }
        gq_figure *f = &figs->f[figs->n];
        memset(f, 0, sizeof *f);
        gq_sfmt(f->id, sizeof f->id, "study_%s", s->q[c].name);
        gq_sfmt(f->section, sizeof f->section, "study");
        gq_sfmt(f->png_path, sizeof f->png_path, "%s/%s.png", fdir, f->id);
        gq_sfmt(f->vec_path, sizeof f->vec_path, "%s/%s.pdf", fdir, f->id);
        gq_sfmt(f->csv_path, sizeof f->csv_path, "%s/%s.csv", fdir, f->id);
        gq_sfmt(f->caption, sizeof f->caption,
                "%s (%s): distribution over the %d runs that produced it (Sturges' bins), and against each varied parameter.",
                s->q[c].name, s->q[c].key, m);
        rc = gq_plot_write(pl, f->png_path, f->vec_path, 150.0, err);
        if (!rc) rc = gq_plot_write_csv(pl, f->csv_path, err);
        gq_plot_free(pl);
        if (!rc) figs->n++;
    }
done:
    free(x);
    free(y);
    return rc;
}

static int cmd_merge(int argc, char **argv)
{
    const char *dir = NULL, *out = NULL;
    for (int i = 0; i < argc; i++) {
        if (!strcmp(argv[i], "-o") && i + 1 < argc) out = argv[++i];
        else if (!strcmp(argv[i], "-q")) quiet = 1;
        else if (argv[i][0] == '-' || dir) { fprintf(stderr, "gearqual: study merge: unexpected argument %s\n", argv[i]); return 2; }
        else dir = argv[i];
    }
    if (!dir || !out) { fprintf(stderr, "usage: gearqual study merge DIR -o OUT\n"); return 2; }
    study_dir d;
    gq_error err;
    gq_error_clear(&err);
    if (study_dir_open(dir, &d, &err)) return report_err(&err);
    const gq_study *s = d.s;
    int n = d.p->n, rc = 0;
    int *state = calloc((size_t)n, sizeof *state);
    char (*msg)[512] = calloc((size_t)n, sizeof *msg);
    char (*verdict)[16] = calloc((size_t)n, sizeof *verdict);
    double *q = malloc((size_t)n * (size_t)s->nc * sizeof *q);
    double *wall = calloc((size_t)n, sizeof *wall);
    long *rss = calloc((size_t)n, sizeof *rss);
    char (*unit)[32] = calloc((size_t)s->nc, sizeof *unit);
    gq_study_stats *st = calloc((size_t)s->nc, sizeof *st);
    gq_figures figs = { 0 };
    json_t *j = NULL;
    if (!state || !msg || !verdict || !q || !wall || !rss || !unit || !st) {
        rc = gq_error_set(&err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        goto done;
    }
    int cnt[4] = { 0 }, nfail_verdict = 0;
    for (int i = 0; i < n; i++) {
        for (int c = 0; c < s->nc; c++) q[(size_t)i * s->nc + c] = NAN;
        run_state r;
        state_of(&d, i, &r);
        state[i] = r.state;
        wall[i] = r.wall_s;
        rss[i] = r.maxrss_kb;
        gq_sfmt(msg[i], sizeof msg[i], "%s", r.state == ST_OK ? "" : r.msg);
        if (r.state == ST_OK) {
            char path[P_MAX];
            gq_sfmt(path, sizeof path, "%s/runs/%s/results.json", d.dir, d.p->name[i]);
            gq_result_set *rs = NULL;
            gq_error e2;
            gq_error_clear(&e2);
            if (gq_io_read_results(path, &rs, &e2)) {
                char b[1024];
                state[i] = ST_NOQUANTITY;
                gq_sfmt(msg[i], sizeof msg[i], "run %s: unreadable results: %s", d.p->name[i], gq_error_format(&e2, b, sizeof b));
            } else {
                gq_sfmt(verdict[i], sizeof verdict[i], "%s", rs->meta.verdict);
                for (int c = 0; c < s->nc; c++) {
                    gq_error e3;
                    gq_error_clear(&e3);
                    char cu[32] = "";
                    int xr = s->q[c].check
                                 ? gq_study_extract_check(rs->checks, &s->q[c], &q[(size_t)i * s->nc + c], cu, sizeof cu, &e3)
                                 : gq_study_extract(rs->res, &s->q[c], &q[(size_t)i * s->nc + c], &e3);
                    if (xr) {
                        if (state[i] == ST_OK)
                            gq_sfmt(msg[i], sizeof msg[i], "run %s: collect.%s: %s", d.p->name[i], s->q[c].name, e3.msg);
                        state[i] = ST_NOQUANTITY;
                        q[(size_t)i * s->nc + c] = NAN;
                    } else if (!unit[c][0] && s->q[c].check) {
                        gq_sfmt(unit[c], sizeof unit[c], "%s", cu);
                    } else if (!unit[c][0]) {
                        const gq_value *v = gq_results_get(rs->res, s->q[c].key);
                        gq_sfmt(unit[c], sizeof unit[c], "%s", v && v->unit[0] ? v->unit : "-");
                    }
                }
                if (!strcmp(verdict[i], "FAIL")) nfail_verdict++;
            }
            gq_result_set_free(rs);
        }
        cnt[state[i]]++;
    }
    double *col = malloc((size_t)n * sizeof *col);
    if (!col) { rc = gq_error_set(&err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
    for (int c = 0; c < s->nc; c++) {
        /* a posterior campaign keeps every value a run produced: a draw where one analysis fails
        ** (a parameter combination the model does not admit) still gives the others, and u_input.ini
        ** says per check how many draws gave a value */
        for (int i = 0; i < n; i++)
            col[i] = state[i] == ST_OK || (s->sampling == GQ_SAMPLING_POSTERIOR && state[i] == ST_NOQUANTITY)
                         ? q[(size_t)i * s->nc + c] : NAN;
        gq_study_stats_compute(col, n, &st[c]);
    }
    free(col);
    int complete = cnt[ST_OK] == n;

    if ((rc = mkdir_p(out, &err))) goto done;
    char path[P_MAX], tmp[1100];
    /* the table */
    gq_sfmt(path, sizeof path, "%s/study_table.csv", out);
    FILE *f = gq_io_open_tmp(path, tmp, sizeof tmp, &err);
    if (!f) { rc = err.code; goto done; }
    fprintf(f, "sample,run,status,verdict");
    for (int k = 0; k < s->np; k++) { fputc(',', f); csv_field(f, s->p[k].name); }
    for (int c = 0; c < s->nc; c++) { fputc(',', f); csv_field(f, s->q[c].name); }
    fprintf(f, ",message\n");
    for (int i = 0; i < n; i++) {
        fprintf(f, "%d,%s,%s,", i + 1, d.p->name[i], ST_NAME[state[i]]);
        csv_field(f, verdict[i]);
        for (int k = 0; k < s->np; k++) fprintf(f, ",%.10g", d.p->value[(size_t)i * s->np + k]);
        for (int c = 0; c < s->nc; c++) {
            double v = q[(size_t)i * s->nc + c];
            if (gq_isfinite(v)) fprintf(f, ",%.17g", v);
            else fputc(',', f);
        }
        fputc(',', f);
        csv_field(f, msg[i]);
        fputc('\n', f);
    }
    if ((rc = gq_io_commit_tmp(f, tmp, path, &err))) goto done;
    /* statistics */
    gq_sfmt(path, sizeof path, "%s/stats.csv", out);
    if (!(f = gq_io_open_tmp(path, tmp, sizeof tmp, &err))) { rc = err.code; goto done; }
    fprintf(f, "quantity,key,unit,n,mean,sd,min,min_run,p5,p25,p50,p75,p95,max,max_run\n");
    for (int c = 0; c < s->nc; c++) {
        const gq_study_stats *t = &st[c];
        fprintf(f, "%s,%s,", s->q[c].name, s->q[c].key);
        csv_field(f, unit[c]);
        fprintf(f, ",%d", t->n);
        double v[] = { t->mean, t->sd, t->min };
        for (int m = 0; m < 3; m++) gq_isfinite(v[m]) ? fprintf(f, ",%.17g", v[m]) : fprintf(f, ",");
        fprintf(f, ",%s", t->argmin >= 0 ? d.p->name[t->argmin] : "");
        double w2[] = { t->p5, t->p25, t->p50, t->p75, t->p95, t->max };
        for (int m = 0; m < 6; m++) gq_isfinite(w2[m]) ? fprintf(f, ",%.17g", w2[m]) : fprintf(f, ",");
        fprintf(f, ",%s\n", t->argmax >= 0 ? d.p->name[t->argmax] : "");
    }
    if ((rc = gq_io_commit_tmp(f, tmp, path, &err))) goto done;
    /* a posterior campaign: the checks' input uncertainty as a case file (u_input.ini, docs/case-format.md) */
    if (s->sampling == GQ_SAMPLING_POSTERIOR) {
        char bsha[65] = "", bpath[P_MAX];
        gq_sfmt(bpath, sizeof bpath, "%s/base_model.ini", d.dir);
        if ((rc = gq_io_sha256_file(bpath, bsha, &err))) goto done;
        gq_sfmt(path, sizeof path, "%s/u_input.ini", out);
        if (!(f = gq_io_open_tmp(path, tmp, sizeof tmp, &err))) { rc = err.code; goto done; }
        fprintf(f, "; Input uncertainty of checks of case %s from a campaign of draws of its calibrated\n"
                   "; parameters' posterior: the sample standard deviation of each check's computed value\n"
                   "; over the runs (docs/case-format.md, \"u_input.ini\"). Written by `gearqual study merge`\n"
                   "; (gearqual %s); do not edit. A run uses it only while the case's model.ini is the\n"
                   "; one the draws were made from (model_sha256); otherwise it reports it stale.\n\n",
                s->base, GQ_VERSION);
        fprintf(f, "[campaign]\nstudy = %s\nstudy_sha256 = %s\nmodel_sha256 = %s\nseed = %llu\nplanned = %d\n"
                   "ok = %d\ncomplete = %d\n\n[u_input]\n",
                s->name, d.sha, bsha, (unsigned long long)s->seed, n, cnt[ST_OK], complete);
        for (int c = 0; c < s->nc; c++)
            if (s->q[c].check && st[c].n >= 2)
                fprintf(f, "%s = %.6g ; %s, %d draws, mean %.8g, min %.8g, max %.8g\n", s->q[c].key, st[c].sd,
                        unit[c][0] ? unit[c] : "-", st[c].n, st[c].mean, st[c].min, st[c].max);
        fprintf(f, "\n[draws]\n");
        for (int c = 0; c < s->nc; c++)
            if (s->q[c].check && st[c].n >= 2) fprintf(f, "%s = %d\n", s->q[c].key, st[c].n);
        if ((rc = gq_io_commit_tmp(f, tmp, path, &err))) goto done;
    }
    /* timings (the one file that differs between executors) */
    gq_sfmt(path, sizeof path, "%s/timings.csv", out);
    if (!(f = gq_io_open_tmp(path, tmp, sizeof tmp, &err))) { rc = err.code; goto done; }
    fprintf(f, "run,wall_s,maxrss_kb\n");
    for (int i = 0; i < n; i++) fprintf(f, "%s,%.3f,%ld\n", d.p->name[i], wall[i], rss[i]);
    if ((rc = gq_io_commit_tmp(f, tmp, path, &err))) goto done;
    /* JSON */
    j = json_object();
    json_object_set_new(j, "schema", json_string("gearqual-study/1"));
    json_object_set_new(j, "study", json_string(s->name));
    json_object_set_new(j, "title", json_string(s->title));
    json_object_set_new(j, "study_sha256", json_string(d.sha));
    json_object_set_new(j, "sampling", json_string(SAMPLING[s->sampling]));
    json_t *sum = json_object();
    json_object_set_new(sum, "runs", json_integer(n));
    json_object_set_new(sum, "ok", json_integer(cnt[ST_OK]));
    json_object_set_new(sum, "failed", json_integer(cnt[ST_FAILED]));
    json_object_set_new(sum, "missing", json_integer(cnt[ST_MISSING]));
    json_object_set_new(sum, "error", json_integer(cnt[ST_NOQUANTITY]));
    json_object_set_new(sum, "check_failures", json_integer(nfail_verdict));
    json_object_set_new(sum, "complete", json_boolean(complete));
    json_t *errs = json_array();
    for (int i = 0; i < n; i++)
        if (state[i] != ST_OK) json_array_append_new(errs, json_string(msg[i]));
    json_object_set_new(sum, "errors", errs);
    json_object_set_new(j, "summary", sum);
    json_t *qa = json_array();
    for (int c = 0; c < s->nc; c++) {
        const gq_study_stats *t = &st[c];
        json_t *o = json_object();
        json_object_set_new(o, "name", json_string(s->q[c].name));
        json_object_set_new(o, "key", json_string(s->q[c].key));
        json_object_set_new(o, "element", json_integer(s->q[c].col < 0 ? s->q[c].row + 1 : 0));
        json_object_set_new(o, "unit", json_string(unit[c]));
        json_object_set_new(o, "n", json_integer(t->n));
        json_object_set_new(o, "mean", num_or_null(t->mean));
        json_object_set_new(o, "sd", num_or_null(t->sd));
        json_object_set_new(o, "min", num_or_null(t->min));
        json_object_set_new(o, "min_run", t->argmin >= 0 ? json_string(d.p->name[t->argmin]) : json_null());
        json_object_set_new(o, "p5", num_or_null(t->p5));
        json_object_set_new(o, "p25", num_or_null(t->p25));
        json_object_set_new(o, "p50", num_or_null(t->p50));
        json_object_set_new(o, "p75", num_or_null(t->p75));
        json_object_set_new(o, "p95", num_or_null(t->p95));
        json_object_set_new(o, "max", num_or_null(t->max));
        json_object_set_new(o, "max_run", t->argmax >= 0 ? json_string(d.p->name[t->argmax]) : json_null());
        json_array_append_new(qa, o);
    }
    json_object_set_new(j, "quantities", qa);
    json_t *ra = json_array();
    for (int i = 0; i < n; i++) {
        json_t *o = json_object();
        json_object_set_new(o, "sample", json_integer(i + 1));
        json_object_set_new(o, "run", json_string(d.p->name[i]));
        json_object_set_new(o, "status", json_string(ST_NAME[state[i]]));
        json_object_set_new(o, "verdict", json_string(verdict[i]));
        if (msg[i][0]) json_object_set_new(o, "message", json_string(msg[i]));
        json_t *pv = json_object(), *qv = json_object();
        for (int k = 0; k < s->np; k++) json_object_set_new(pv, s->p[k].name, json_real(d.p->value[(size_t)i * s->np + k]));
        for (int c = 0; c < s->nc; c++) json_object_set_new(qv, s->q[c].name, num_or_null(q[(size_t)i * s->nc + c]));
        json_object_set_new(o, "parameters", pv);
        json_object_set_new(o, "quantities", qv);
        json_array_append_new(ra, o);
    }
    json_object_set_new(j, "runs", ra);
    gq_sfmt(path, sizeof path, "%s/study.json", out);
    if ((rc = dump_json(j, path, &err))) goto done;
    /* JUnit: one test case per run */
    gq_sfmt(path, sizeof path, "%s/junit.xml", out);
    if (!(f = gq_io_open_tmp(path, tmp, sizeof tmp, &err))) { rc = err.code; goto done; }
    fprintf(f, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"gearqual study\">\n");
    fprintf(f, "  <testsuite name=\"study %s\" tests=\"%d\" failures=\"%d\" errors=\"%d\" skipped=\"0\">\n", s->name, n,
            nfail_verdict, n - cnt[ST_OK]);
    for (int i = 0; i < n; i++) {
        fprintf(f, "    <testcase classname=\"study.%s\" name=\"%s\">", s->name, d.p->name[i]);
        if (state[i] != ST_OK) {
            fprintf(f, "<error type=\"%s\" message=\"", ST_NAME[state[i]]);
            xml_attr(f, msg[i]);
            fprintf(f, "\"/>");
        } else if (!strcmp(verdict[i], "FAIL"))
            fprintf(f, "<failure type=\"FAIL\" message=\"a check of run %s failed: see runs/%s/report.pdf\"/>", d.p->name[i], d.p->name[i]);
        fprintf(f, "</testcase>\n");
    }
    fprintf(f, "  </testsuite>\n</testsuites>\n");
    if ((rc = gq_io_commit_tmp(f, tmp, path, &err))) goto done;
    /* summary */
    gq_sfmt(path, sizeof path, "%s/summary.txt", out);
    if (!(f = gq_io_open_tmp(path, tmp, sizeof tmp, &err))) { rc = err.code; goto done; }
    fprintf(f, "study %s: %d runs: %d ok, %d failed, %d missing, %d error; %d with a failed check: %s\n", s->name, n,
            cnt[ST_OK], cnt[ST_FAILED], cnt[ST_MISSING], cnt[ST_NOQUANTITY], nfail_verdict,
            complete ? "COMPLETE" : "INCOMPLETE");
    for (int i = 0; i < n; i++)
        if (state[i] != ST_OK) fprintf(f, "ERROR %s\n", msg[i]);
    if (!complete)
        fprintf(f, "run the missing or failed runs again: gearqual study run %s --resubmit-failed, or gearqual study slurm %s --resubmit-failed\n",
                d.dir, d.dir);
    if ((rc = gq_io_commit_tmp(f, tmp, path, &err))) goto done;
    /* report */
    char fdir[P_MAX];
    gq_sfmt(fdir, sizeof fdir, "%s/figures", out);
    if ((rc = study_figures(&d, q, state, fdir, &figs, &err))) goto done;
    {
        const char **smsg = calloc((size_t)n, sizeof *smsg), **sver = calloc((size_t)n, sizeof *sver);
        if (!smsg || !sver) { free(smsg); free(sver); rc = gq_error_set(&err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
        for (int i = 0; i < n; i++) { smsg[i] = msg[i]; sver[i] = verdict[i]; }
        char ver[128];
        gq_sfmt(ver, sizeof ver, "gearqual %s (commit %s)", GQ_VERSION, GQ_GIT_COMMIT);
        gq_study_report R = { .s = s, .p = d.p, .study_sha256 = d.sha, .status = state,
                              .status_msg = (const char *const *)smsg, .verdict = (const char *const *)sver,
                              .q = q, .stats = st, .figs = &figs, .units = (const char (*)[32])unit, .version_line = ver };
        gq_sfmt(path, sizeof path, "%s/report.pdf", out);
        rc = gq_report_study_pdf(path, &R, &err);
        free(smsg);
        free(sver);
        if (rc) goto done;
    }
    for (int i = 0, shown = 0; i < n; i++)
        if (state[i] != ST_OK && shown++ < 10) fprintf(stderr, "gearqual: study %s: ERROR %s\n", s->name, msg[i]);
    if (n - cnt[ST_OK] > 10) fprintf(stderr, "gearqual: study %s: ... and %d more runs without a result (%s/summary.txt)\n", s->name, n - cnt[ST_OK] - 10, out);
    printf("study %s: %d runs: %d ok, %d failed, %d missing, %d error; %d with a failed check: %s -> %s\n", s->name,
           n, cnt[ST_OK], cnt[ST_FAILED], cnt[ST_MISSING], cnt[ST_NOQUANTITY], nfail_verdict,
           complete ? "COMPLETE" : "INCOMPLETE", out);
    rc = complete && !nfail_verdict ? 0 : -1;
done:
    json_decref(j);
    gq_figures_free_contents(&figs);
    free(state);
    free(msg);
    free(verdict);
    free(q);
    free(wall);
    free(rss);
    free(unit);
    free(st);
    study_dir_free(&d);
    if (rc == -1) return 1;
    return rc ? report_err(&err) : 0;
}

/* ----------------------------------------------------------------- main */

static void usage(FILE *f)
{
    fprintf(f,
            "usage: gearqual study plan STUDY -o DIR\n"
            "       gearqual study run DIR [-j N] [--resubmit-failed] [-q]\n"
            "       gearqual study slurm DIR [--dry-run] [--resubmit-failed] [--wait] [--partition P]\n"
            "       gearqual study shard DIR K [-q]\n"
            "       gearqual study status DIR\n"
            "       gearqual study merge DIR -o OUT\n"
            "(docs/study-format.md)\n");
}

int gq_cmd_study(int argc, char **argv)
{
    /* argv[0] = "study" */
    if (argc < 2) { usage(stderr); return 2; }
    const char *c = argv[1];
    if (!strcmp(c, "plan")) return cmd_plan(argc - 2, argv + 2);
    if (!strcmp(c, "run")) return cmd_run(argc - 2, argv + 2);
    if (!strcmp(c, "shard")) return cmd_shard(argc - 2, argv + 2);
    if (!strcmp(c, "slurm")) return cmd_slurm(argc - 2, argv + 2);
    if (!strcmp(c, "status")) return cmd_status(argc - 2, argv + 2);
    if (!strcmp(c, "merge")) return cmd_merge(argc - 2, argv + 2);
    if (!strcmp(c, "--help") || !strcmp(c, "-h")) { usage(stdout); return 0; }
    fprintf(stderr, "gearqual: study: unknown command '%s'\n", c);
    usage(stderr);
    return 2;
}
