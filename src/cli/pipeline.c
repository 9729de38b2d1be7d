/*
** pipeline.c -- the run of one case, stage by stage, in one direction:
**
**   read case -> build model -> analyses -> checks -> render -> report
**
** Each stage takes the previous stage's data as const. The package is written
** into a fresh folder inside OUT and made current in one atomic step only when
** it is complete (src/io/publish.c), so a failed or killed run leaves the
** previous package untouched. This file is at the edge: it reads and writes files; it still
** never prints (the caller gets a status, an error record and a summary).
*/
#include <dirent.h>
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#include <fftw3.h>
#include <omp.h>
#include <hpdf.h>
#include <jansson.h>
#include <cairo.h>
#include <cblas.h>
#include <sundials/sundials_config.h>

#include "gq_analysis.h"
#include "gq_diff.h"
#include "gq_check.h"
#include "gq_io.h"
#include "gq_pipeline.h"
#include "gq_publish.h"
#include "gq_render.h"
#include "gq_requirements.h"
#include "gq_report.h"
#include "gq_review.h"
#include "gq_core.h"


/* Record a stage's wall time (seconds) for the provenance appendix. */
static void record_time(gq_run_info *info, const char *name, double seconds)
{
    if (info->n_times >= GQ_MAX_STAGE_TIMES) return;
    snprintf(info->time_name[info->n_times], sizeof info->time_name[0], "%s", name);
    info->time_s[info->n_times++] = seconds;
}

/* Record the time since t0 (gq_wall_s) of a stage. */
static void stage_time(gq_run_info *info, const char *name, double t0)
{
    record_time(info, name, gq_wall_s() - t0);
}

static void progress(const gq_pipeline_opts *o, const char *fmt, const char *a, double t)
{
    if (o->progress) o->progress(fmt, a, t, o->progress_user);
}

/* A span of the run's timeline: from t0 (gq_wall_s) to now, as seconds from t_all. */
static void span(const gq_pipeline_opts *o, const char *what, double t_all, double t0)
{
    if (o->span) o->span(what, t0 - t_all, gq_wall_s() - t_all, o->span_user);
}

/* A stage ended: its time for the provenance appendix and its span of the timeline. */
static void stage_done(const gq_pipeline_opts *o, gq_run_info *info, const char *name, double t_all, double t0)
{
    stage_time(info, name, t0);
    span(o, name, t_all, t0);
}

static int selected(const char *only, const char *name)
{
    if (!only || !only[0]) return 1;
    size_t n = strlen(name);
    const char *p = only;
    while (*p) {
        const char *q = strchr(p, ',');
        size_t len = q ? (size_t)(q - p) : strlen(p);
        if (len == n && strncmp(p, name, n) == 0) return 1;
        if (!q) break;
        p = q + 1;
    }
    return 0;
}

/* rm -rf of a folder we created (no symlinks followed). */
static void fill_info(gq_run_info *info, const gq_pipeline_opts *o)
{
    snprintf(info->version, sizeof info->version, "%s", GQ_VERSION);
#ifdef GQ_GIT_COMMIT
    snprintf(info->git_commit, sizeof info->git_commit, "%s", GQ_GIT_COMMIT);
#else
    snprintf(info->git_commit, sizeof info->git_commit, "unknown");
#endif
    snprintf(info->command_line, sizeof info->command_line, "%s", o->command_line ? o->command_line : "");
    struct utsname u;
    if (uname(&u) == 0) snprintf(info->host, sizeof info->host, "%.60s (%.40s %.60s %.20s)", u.nodename, u.sysname, u.release, u.machine);
    time_t t = time(NULL);
    struct tm tm;
    gmtime_r(&t, &tm);
    strftime(info->date_utc, sizeof info->date_utc, "%Y-%m-%dT%H:%M:%SZ", &tm);
    snprintf(info->case_dir, sizeof info->case_dir, "%s", o->case_dir);
    snprintf(info->out_dir, sizeof info->out_dir, "%s", o->out_dir);
    snprintf(info->only, sizeof info->only, "%s", o->only ? o->only : "");
    snprintf(info->lib_versions, sizeof info->lib_versions,
             "LAPACK (LAPACKE, OpenBLAS); %s; SUNDIALS %s; libharu %s; cairo %s; jansson %s; libinih; OSMesa",
             fftw_version, SUNDIALS_VERSION, HPDF_VERSION_TEXT, cairo_version_string(), JANSSON_VERSION);
}

static void add_input(gq_run_info *info, const char *path)
{
    if (info->n_inputs >= GQ_MAX_INPUTS) return;
    int k = info->n_inputs++;
    gq_sfmt(info->input_path[k], sizeof info->input_path[0], "%s", path);
    gq_error e;
    if (gq_io_sha256_file(path, info->input_sha256[k], &e) != GQ_OK)
        snprintf(info->input_sha256[k], sizeof info->input_sha256[0], "unreadable");
}

static int by_name(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

/* Hash every regular file of the case folder (model, references, findings,
** traceability, README, gaps, calibration records ...), in name order. */
static void add_case_files(gq_run_info *info, const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return;
    char *names[GQ_MAX_INPUTS];
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) && n < GQ_MAX_INPUTS) {
        char p[4200];
        struct stat st;
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        if (e->d_name[0] == '.' || stat(p, &st) != 0 || !S_ISREG(st.st_mode)) continue;
        if (!(names[n] = strdup(e->d_name))) break;
        n++;
    }
    closedir(d);
    qsort(names, (size_t)n, sizeof *names, by_name);
    for (int i = 0; i < n; i++) {
        char p[4200];
        snprintf(p, sizeof p, "%s/%s", dir, names[i]);
        add_input(info, p);
        free(names[i]);
    }
}

/* Read CASE/name when it exists (*out NULL when it does not). */
static int read_optional_ini(const char *dir, const char *name, gq_ini **out, gq_error *err)
{
    char p[4200];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    *out = NULL;
    if (access(p, F_OK) != 0) return GQ_OK;
    return gq_ini_read(p, out, err);
}

/* ---- figures ahead: a thread that has no analysis left to start while
** others still run draws the figures the finished analyses allow (their
** results, and the checks on them alone), and again each time a further
** analysis finishes (only the figures that changed: the cache knows what it
** drew from what), until the last analysis ends; the render stage keeps
** every file drawn from what it would draw itself
** (gq_render_figures_cached), so the package does not depend on what was
** drawn ahead. */
typedef struct ahead_state {
    int *done;          /* per analysis: finished (atomic) */
    int left;           /* selected analyses not finished (atomic) */
    int ndone;          /* analyses finished, under mu; cv signalled at each */
    pthread_mutex_t mu;
    pthread_cond_t cv;
} ahead_state;

/* An analysis has finished (after done[] and left are updated). */
static void ahead_signal(ahead_state *st)
{
    pthread_mutex_lock(&st->mu);
    st->ndone++;
    pthread_cond_broadcast(&st->cv);
    pthread_mutex_unlock(&st->mu);
}

/* Wait until more than seen analyses have finished or none is left;
** returns the number finished, or -1 when none is left. */
static int ahead_wait(ahead_state *st, int seen)
{
    int nd, left;
    pthread_mutex_lock(&st->mu);
    for (;;) {
#pragma omp atomic read
        left = st->left;
        if (left == 0 || st->ndone != seen) break;
        pthread_cond_wait(&st->cv, &st->mu);
    }
    nd = st->ndone;
    pthread_mutex_unlock(&st->mu);
    return left == 0 ? -1 : nd;
}

static int ahead_stop(void *user)
{
    ahead_state *st = user;
    int left;
#pragma omp atomic read
    left = st->left;
    return left == 0;
}

static void figures_ahead_once(const char *fig_dir, const gq_case *c, const gq_model *m, const gq_expected *x,
                          gq_results *const *priv, const int *sel, int na, ahead_state *st, gq_figcache *fc)
{
    gq_results view = { 0, 0, NULL };   /* the finished analyses' values, not owned */
    char only[1024] = "";
    int nv = 0;
    for (int a = 0; a < na; a++) {
        int d;
#pragma omp atomic read
        d = st->done[a];
        if (sel[a] && d) nv += priv[a]->n;
    }
    if (nv == 0 || ahead_stop(st) || !(view.v = malloc((size_t)nv * sizeof *view.v))) return;
    view.cap = nv;
    for (int a = 0; a < na; a++) {
        int d;
#pragma omp atomic read
        d = st->done[a];
        if (!sel[a] || !d || view.n + priv[a]->n > nv) continue;
        if (priv[a]->n > 0)   /* an analysis with no result has no array (memcpy from NULL is undefined) */
            memcpy(view.v + view.n, priv[a]->v, (size_t)priv[a]->n * sizeof *view.v);
        view.n += priv[a]->n;
        size_t l = strlen(only);
        snprintf(only + l, sizeof only - l, "%s%s", l ? "," : "", gq_analyses[a]->name);
    }
    gq_checks *k = NULL;
    gq_error e;
    gq_error_clear(&e);
    if (gq_check_run(x, &view, only, &k, &e) == GQ_OK)
        (void)gq_render_figures_ahead(fig_dir, c, m, &view, k, fc, ahead_stop, st, &e); /* the render stage redraws what failed */
    gq_checks_free(k);
    free(view.v);
}

/* Draw ahead from each set of finished analyses in turn, until none is left. */
static void figures_ahead(const char *fig_dir, const gq_case *c, const gq_model *m, const gq_expected *x,
                          gq_results *const *priv, const int *sel, int na, ahead_state *st, gq_figcache *fc)
{
    for (int seen = -1; (seen = ahead_wait(st, seen)) >= 0;)
        figures_ahead_once(fig_dir, c, m, x, priv, sel, na, st, fc);
}

/* The side job of the render stage, on one of the drawing threads beside
** the figures: the data files (the CSV files of data/), then the bulk of
** results.json (the analyses' values formatted, gq_io_results_json_pre),
** which needs the final results only, and the report's PDF document with
** its fonts (gq_report_pre_alloc); the documents themselves are written
** after the render stage, when the run's record is complete. */
typedef struct data_job {
    char dir[4200];
    const gq_results *res;
    gq_json_pre *json;      /* out */
    gq_report_pre *report;  /* out: the report's PDF document with its fonts */
    int rc;
    gq_error err;
} data_job;

static int write_data_job(void *user)
{
    data_job *d = user;
    d->rc = gq_io_write_data_csv(d->dir, d->res, &d->err);
    if (!d->rc) d->rc = gq_io_results_json_pre(d->res, &d->json, &d->err);
    if (!d->rc) d->report = gq_report_pre_alloc();   /* NULL: the report makes its own */
    return d->rc;
}

/* results.json's formatted analyses, freed beside the report (hundreds of
** thousands of jansson values: a serial ~10 ms otherwise). */
static void *free_json_main(void *pre)
{
    gq_io_results_json_pre_free(pre);
    return NULL;
}

int gq_pipeline_run(const gq_pipeline_opts *o, gq_pipeline_summary *sum, gq_error *err)
{
    memset(sum, 0, sizeof *sum);
    double t_all = gq_wall_s(), t0;
    gq_run_info *info = calloc(1, sizeof *info);
    gq_ini *ini = NULL, *xini = NULL, *fini = NULL, *tini = NULL, *uini = NULL;
    gq_uq_campaign *camp = NULL;         /* CASE/u_input.ini, optional (posterior campaign) */
    gq_review *review = NULL;
    gq_case *c = NULL;
    gq_model *m = NULL;
    gq_results *res = NULL;
    gq_expected *x = NULL;
    gq_checks *k = NULL;
    gq_ini *rini = NULL;                 /* CASE/requirements.ini, optional */
    gq_requirements *rq = NULL;
    gq_req_results *rr = NULL;
    gq_figures figs;
    memset(&figs, 0, sizeof figs);
    gq_figcache *fcache = NULL;
    gq_json_pre *jpre = NULL;            /* results.json's analyses, formatted in the render stage */
    pthread_t jfree;                     /* frees them once results.json is written */
    int jfree_started = 0;
    gq_report_pre *rpre = NULL;          /* the report's PDF document with its fonts, likewise */
    gq_manifest_memo *memo = NULL;       /* the files' digests: hashed once for the package digest and the manifest */
    gq_diff *diff = NULL;
    gq_result_meta base_meta;
    memset(&base_meta, 0, sizeof base_meta);
    void *cfg[64] = { 0 };
    char path[4200], staging[2300] = "";
    gq_pub *pub = NULL;
    int rc = GQ_OK;
    if (!info) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    /* the 3-D renderer's library (OSMesa, LLVM), loaded beside the reading and the analyses */
    if (!o->no_output) gq_ms3d_preload();
    fill_info(info, o);
    /* The model's matrices are small (tens of DOF): BLAS threads only contend
    ** with the analyses, which run concurrently on the cores. */
    openblas_set_num_threads(1);

    /* ---- read case: everything the command line and the case files say is
    ** validated here, before the first analysis starts (gearqual validate
    ** runs exactly this stage and the checks' set-up) */
    t0 = gq_wall_s();
    if (o->only && o->only[0] && (rc = gq_analysis_check_only(o->only, err))) goto done;
    snprintf(path, sizeof path, "%s/model.ini", o->case_dir);
    if ((rc = gq_ini_read(path, &ini, err))) goto done;
    if (o->nightly && gq_ini_has_section(ini, "sweep") &&
        (rc = gq_ini_set(ini, "sweep", "crosscheck", "full", err)))
        goto done;
    /* and the dynamic load sharing by the adaptive ARKODE path (the cross-check of the Floquet solver) */
    if (o->nightly && gq_ini_has_section(ini, "loadshare") &&
        (rc = gq_ini_set(ini, "loadshare", "dynamic_solver", "arkode", err)))
        goto done;
    if ((rc = gq_case_parse(ini, o->case_dir, &c, err))) { gq_ini_locate_error(ini, err); goto done; }
    for (int a = 0; a < gq_n_analyses && a < 64; a++)
        if (gq_analyses[a]->configure && (rc = gq_analyses[a]->configure(ini, c, &cfg[a], err))) {
            gq_ini_locate_error(ini, err);
            goto done;
        }
    if ((rc = gq_ini_check_unused(ini, err))) goto done;
    if (o->no_checks) { /* compute only: no reference values, zero checks (parameter studies) */
        if (!(x = calloc(1, sizeof *x))) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
    } else {
        snprintf(path, sizeof path, "%s/expected.ini", o->case_dir);
        if ((rc = gq_ini_read(path, &xini, err))) goto done;
        if ((rc = gq_expected_parse(xini, &x, err))) goto done;
        if ((rc = gq_ini_check_unused(xini, err))) goto done;
        if ((rc = gq_analysis_validate_expected(x, xini, err))) goto done;
        for (int a = 0; a < gq_n_analyses && a < 64; a++)
            if ((rc = gq_analysis_validate(gq_analyses[a], ini, cfg[a], x, err))) goto done;
        if ((rc = read_optional_ini(o->case_dir, "findings.ini", &fini, err))) goto done;
        if ((rc = read_optional_ini(o->case_dir, "traceability.ini", &tini, err))) goto done;
        /* the posterior campaign's u_input, guarded by the digest of the model.ini it sampled */
        if ((rc = read_optional_ini(o->case_dir, "u_input.ini", &uini, err))) goto done;
        if (uini) {
            char msha[65] = "";
            snprintf(path, sizeof path, "%s/model.ini", o->case_dir);
            if ((rc = gq_io_sha256_file(path, msha, err))) goto done;
            if ((rc = gq_uq_campaign_parse(uini, msha, &camp, err))) goto done;
        }
    }
    /* requirements (qualification): optional; validated before any analysis runs */
    snprintf(path, sizeof path, "%s/requirements.ini", o->case_dir);
    if (access(path, F_OK) == 0) {
        if ((rc = gq_ini_read(path, &rini, err))) goto done;
        add_input(info, path);
        if ((rc = gq_requirements_parse(rini, &rq, err))) goto done;
        if ((rc = gq_ini_check_unused(rini, err))) goto done;
        sum->n_requirements = rq->n;
    }
    if ((rc = gq_review_parse(fini, tini, x, &review, err))) goto done;
    add_case_files(info, o->case_dir);
    snprintf(sum->case_name, sizeof sum->case_name, "%s", c->name);
    stage_done(o, info, "read case", t_all, t0);
    progress(o, "read case %s", c->name, gq_wall_s() - t0);

    /* ---- output folder: locked, checked and given a fresh package folder
    ** before any work (src/io/publish.c) */
    if (!o->no_output) {
        if ((rc = gq_pub_begin(o->out_dir, &pub, err))) goto done;
        snprintf(staging, sizeof staging, "%s", gq_pub_dir(pub));
    }

    /* ---- model */
    t0 = gq_wall_s();
    if ((rc = gq_model_build(c, &m, err))) goto done;
    stage_done(o, info, "build model", t_all, t0);
    progress(o, "model: %s", c->name, gq_wall_s() - t0);

    /* ---- analyses. No analysis reads another's results (each reads the case
    ** and the model only), so they run concurrently on the cores, each into a
    ** private store; the stores are merged in registry order, so the results
    ** do not depend on the schedule. modal always runs. */
    res = gq_results_alloc();
    if (!res) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
    {
        enum { NA = 64 };
        gq_results *priv[NA] = { 0 };
        int arc[NA] = { 0 }, sel[NA] = { 0 };
        double at[NA] = { 0 };
        gq_error aerr[NA];
        int na = gq_n_analyses < NA ? gq_n_analyses : NA;
        for (int a = 0; a < na; a++) {
            gq_error_clear(&aerr[a]);
            sel[a] = selected(o->only, gq_analyses[a]->name) || strcmp(gq_analyses[a]->name, "modal") == 0;
            if (sel[a] && !(priv[a] = gq_results_alloc())) {
                for (int b = 0; b < a; b++) gq_results_free(priv[b]);
                rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
                goto done;
            }
        }
        int adone[NA] = { 0 }, ahead_taken = 0;
        ahead_state ast = { adone, 0, 0, PTHREAD_MUTEX_INITIALIZER, PTHREAD_COND_INITIALIZER };
        for (int a = 0; a < na; a++) ast.left += sel[a];
        double t_ahead = 0.0;
        char fig_dir[4200];
        snprintf(fig_dir, sizeof fig_dir, "%s/figures", staging);
        if (!o->no_output && omp_get_max_threads() > 1 && gq_pub_mkdir_p(fig_dir, NULL) == GQ_OK)
            fcache = gq_figcache_alloc();
        int ord[NA];   /* the start order (gq_analysis_start_order: the longest first) */
        if (na == gq_n_analyses) gq_analysis_start_order(ord);
        else for (int a = 0; a < na; a++) ord[a] = a;
        #pragma omp parallel
        {
            #pragma omp for schedule(dynamic, 1) nowait
            for (int i = 0; i < na; i++) {
                int a = ord[i];
                if (!sel[a]) continue;
                double ta = gq_wall_s();
                arc[a] = gq_analyses[a]->run(c, m, cfg[a], priv[a], &aerr[a]);
                at[a] = gq_wall_s() - ta;
                span(o, gq_analyses[a]->name, t_all, ta);
                #pragma omp atomic write
                adone[a] = 1;
                #pragma omp atomic update
                ast.left--;
                ahead_signal(&ast);
            }
            int mine;
            #pragma omp atomic capture
            mine = ahead_taken++;
            if (mine == 0 && fcache && !ahead_stop(&ast)) {
                double t0a = gq_wall_s();
                figures_ahead(fig_dir, c, m, x, priv, sel, na, &ast, fcache);
                t_ahead = gq_wall_s() - t0a;
                span(o, "figures ahead", t_all, t0a);
            }
        }
        pthread_cond_destroy(&ast.cv);
        pthread_mutex_destroy(&ast.mu);
        for (int a = 0; a < na; a++) {
            if (!sel[a]) continue;
            const gq_analysis *an = gq_analyses[a];
            char key[GQ_KEY_LEN], msg[1400];
            if (rc == GQ_OK) rc = gq_results_merge(res, priv[a], err);
            gq_results_free(priv[a]);
            snprintf(key, sizeof key, "%s.status", an->name);
            if (arc[a] != GQ_OK) {
                char eb[1300];
                snprintf(msg, sizeof msg, "failed (%s): %s", gq_status_name(arc[a]),
                         gq_error_format(&aerr[a], eb, sizeof eb));
                sum->n_analysis_failed++;
                if (sum->n_analysis_failed == 1) *err = aerr[a];
            } else {
                snprintf(msg, sizeof msg, "ok");
            }
            if (rc == GQ_OK) gq_results_put_text(res, key, msg, NULL);
            record_time(info, an->name, at[a]);
            progress(o, arc[a] == GQ_OK ? "analysis %s" : "analysis %s FAILED", an->name, at[a]);
        }
        if (gq_figcache_count(fcache) > 0) {
            record_time(info, "figures ahead", t_ahead);
            progress(o, "figures ahead%s", "", t_ahead);
        }
        if (rc) goto done;
        /* An analysis that finds its input unusable (a limit the read stage
        ** could not know) makes the run an input error: no package is
        ** written, the previous one stays. */
        for (int a = 0; a < na; a++)
            if (sel[a] && arc[a] == GQ_EINPUT) {
                *err = aerr[a];
                gq_ini_locate_error(ini, err);
                rc = GQ_EINPUT;
                goto done;
            }
    }

    /* ---- derived quantities of the requirements (qualification.*), from the
    ** analyses' results; then the checks see them like any other result */
    if (rq && (rc = gq_qualification_derive(c, rq, res, err))) goto done;

    /* ---- checks */
    t0 = gq_wall_s();
    if ((rc = gq_check_run(x, res, (o->only && o->only[0]) ? o->only : NULL, &k, err))) goto done;
    gq_check_apply_campaign(k, camp);
    if ((rc = gq_review_apply(review, k, err))) goto done;
    k->review = review;
    sum->n_checks = k->n;
    sum->n_pass = k->n_pass;
    sum->n_fail = k->n_fail;
    sum->n_skip = k->n_skip;
    sum->n_error = k->n_error;
    stage_done(o, info, "checks", t_all, t0);
    progress(o, "checks %s", "", gq_wall_s() - t0);

    /* ---- requirements: computed value, FoS, margin, verdict (beside the checks) */
    if (rq) {
        t0 = gq_wall_s();
        if ((rc = gq_requirements_eval(rq, res, (o->only && o->only[0]) ? o->only : NULL, &rr, err))) goto done;
        sum->n_req_met = rr->n_met;
        sum->n_req_not_met = rr->n_not_met;
        sum->n_req_error = rr->n_error;
        if ((rc = gq_requirements_publish(rr, res, err))) goto done;
        stage_time(info, "requirements", t0);
        progress(o, "requirements %s", gq_req_verdict(rr), gq_wall_s() - t0);
    }

    if (o->no_output) goto done;

    /* ---- comparison with a baseline run (report chapter) */
    if (o->baseline && o->baseline[0]) {
        t0 = gq_wall_s();
        if ((rc = gq_diff_against_baseline(o->baseline, res, k, NULL, &diff, &base_meta, err))) goto done;
        sum->baseline_changed = gq_diff_significant(diff);
        stage_time(info, "baseline diff", t0);
        progress(o, "compared with baseline %s", o->baseline, gq_wall_s() - t0);
    }

    /* ---- render, data, report: all into the staging folder */
    t0 = gq_wall_s();
    {
        /* the data files are written beside the figures, by one of the drawing threads */
        data_job dj = { "", res, NULL, NULL, GQ_OK, { 0 } };
        int drc = GQ_OK;
        gq_error_clear(&dj.err);
        snprintf(dj.dir, sizeof dj.dir, "%s/data", staging);
        if ((rc = gq_pub_mkdir_p(dj.dir, err))) goto done;
        snprintf(path, sizeof path, "%s/figures", staging);
        if ((rc = gq_pub_mkdir_p(path, err))) goto done;
        rc = gq_render_figures_side(path, c, m, res, k, fcache, write_data_job, &dj, &drc, &figs, err);
        jpre = dj.json;
        rpre = dj.report;
        if (rc) goto done;
        if (drc) { *err = dj.err; rc = drc; goto done; }
    }
    stage_done(o, info, "render", t_all, t0);
    progress(o, "figures %s", "", gq_wall_s() - t0);

    /* results.json and junit.xml first, so that the report can quote the
    ** digest of every other file of the package; one wall time (to the
    ** report) is quoted everywhere in the package. */
    info->total_time_s = gq_wall_s() - t_all;
    snprintf(path, sizeof path, "%s/results.json", staging);
    t0 = gq_wall_s();
    if ((rc = gq_io_write_results_json_pre(path, c, res, k, rr, info, jpre, err))) goto done;
    span(o, "results.json", t_all, t0);
    if (jpre && pthread_create(&jfree, NULL, free_json_main, jpre) == 0) {
        jfree_started = 1;
        jpre = NULL;
    }
    snprintf(path, sizeof path, "%s/junit.xml", staging);
    t0 = gq_wall_s();
    if ((rc = gq_io_write_junit_req(path, c, k, rr, err))) goto done;
    span(o, "junit.xml", t_all, t0);
    t0 = gq_wall_s();
    if (!(memo = gq_manifest_memo_alloc())) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
    if ((rc = gq_io_manifest_digest_memo(staging, "report.pdf", memo, info->package_digest, err))) goto done;
    span(o, "package digest", t_all, t0);
    {
        char day[16] = "";
        for (int i = 0, j = 0; info->date_utc[i] && info->date_utc[i] != 'T' && j < 15; i++)
            if (info->date_utc[i] != '-') day[j++] = info->date_utc[i];
        gq_sfmt(info->document_id, sizeof info->document_id, "GQ-VR-%s-%s-%.8s", c->name, day, info->package_digest);
    }

    t0 = gq_wall_s();
    snprintf(path, sizeof path, "%s/report.pdf", staging);
    if ((rc = gq_report_write_pre(path, o->template_dir, c, m, res, k, rr, info, &figs, diff,
                                  diff ? &base_meta : NULL, rpre, err))) goto done;
    stage_done(o, info, "report", t_all, t0);
    progress(o, "report %s", "", gq_wall_s() - t0);

    t0 = gq_wall_s();
    if ((rc = gq_io_write_manifest_memo(staging, memo, err))) goto done;   /* hashes report.pdf, reuses the rest */
    rc = gq_pub_commit(pub, err); /* the one atomic step; unlocks */
    span(o, "manifest, publish", t_all, t0);
    pub = NULL;

done:
    gq_ms3d_preload_wait();
    sum->total_time_s = gq_wall_s() - t_all;
    gq_pub_abort(pub); /* a failed run: OUT as it was */
    for (int a = 0; a < gq_n_analyses && a < 64; a++)
        if (gq_analyses[a]->cfg_free) gq_analyses[a]->cfg_free(cfg[a]);
    gq_figures_free_contents(&figs);
    gq_figcache_free(fcache);
    gq_io_results_json_pre_free(jpre);
    if (jfree_started) pthread_join(jfree, NULL);
    gq_report_pre_free(rpre);
    gq_manifest_memo_free(memo);
    gq_diff_free(diff);
    gq_checks_free(k);
    gq_req_results_free(rr);
    gq_requirements_free(rq);
    gq_ini_free(rini);
    gq_expected_free(x);
    gq_results_free(res);
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(ini);
    gq_ini_free(xini);
    gq_ini_free(fini);
    gq_ini_free(tini);
    gq_ini_free(uini);
    gq_uq_campaign_free(camp);
    gq_review_free(review);
    free(info);
    return rc;
}
