/*
** cmd_calibrate.c -- `gearqual calibrate CASE -o FILE`: model updating of a
** case against the expected.ini entries it names as calibration targets.
**
** Reads CASE/model.ini ([calibration] and [calibration.NAME] sections, see
** gq_calibrate.h) and CASE/expected.ini (the entries listed in
** [calibration] targets; each must say role = calibration), runs the bounded
** Levenberg-Marquardt calibration (src/analyses/calibrate*.c) and writes
**
**   FILE                    the calibrated model.ini: the input text with the
**                           calibrated keys rewritten ("[calibrated; prior P]"
**                           tag before the original comment) and the
**                           [calibration] status line; everything else byte for byte
**   FILE.calibration.json   parameters (prior, calibrated, bounds, sigma_ln,
**                           z = ln(p/p0)/sigma, at_bound, basis), targets
**                           (id, order, target, computed at prior and
**                           calibrated, relative errors, paired mode, MAC),
**                           sensitivities d ln f_k / d ln p_i, the whole
**                           calibrated spectrum with multiplicities, and the
**                           solver's summary
**   FILE.calibration.txt    the same as readable tables (also printed)
**
** Every file goes to a temporary name and is renamed when complete. The
** calibrated FILE is read back and parsed (case and [calibration]) before
** the command reports success. `gearqual run` never calibrates: copy FILE
** over CASE/model.ini by hand to adopt it.
**
** The search (gq_calibrate_case_search) starts from the priors: screening
** starts, refinement, basin hopping, polish, each stage's starts in
** parallel; progress goes to stderr (stage, start i of n, cost, best cost,
** elapsed wall time); --time-budget S stops after the starts in progress
** once S seconds have passed (the best so far is written, the status line
** says so). FILE also receives [calibration_posterior]: the posterior
** covariance of ln p at the result (gq_calib_posterior, physical prior).
** --posterior-only runs no search: it writes the model unchanged plus the
** posterior at the model's values.
**
** Options: --from-current starts from the values in model.ini instead of the
** priors; --max-iter N, --restarts N, --seed N, --spread S and
** --restart-from prior|best override the [calibration] keys of those names
** (max_iter, restarts, seed, restart_spread, restart_from); the status line
** written into FILE records the options used.
** Exit status: 0 done, 1 done but not converged or a parameter on a bound,
** 2 bad input, usage, or a file that cannot be read or written, 3 other
** failure.
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <jansson.h>
#include <cblas.h>

#include "gq_calibrate.h"
#include "gq_case.h"
#include "gq_check.h"
#include "gq_ini.h"
#include "gq_io.h"

int gq_cmd_calibrate(int argc, char **argv);

static int usage(void)
{
    fprintf(stderr, "usage: gearqual calibrate CASE -o FILE [--from-current] [--max-iter N]\n"
                    "         [--restarts N] [--seed N] [--spread S] [--restart-from prior|best]\n"
                    "         [--hops N] [--time-budget SECONDS] [--quiet] [--posterior-only]\n"
                    "  updates the [calibration] parameters of CASE/model.ini against the\n"
                    "  expected.ini entries it lists as targets; writes the calibrated model.ini\n"
                    "  to FILE and the tables to FILE.calibration.json / .txt\n");
    return 2;
}

static int fail(const gq_error *e)
{
    char buf[2048];
    fprintf(stderr, "gearqual calibrate: %s\n", gq_error_format(e, buf, sizeof buf));
    /* bad input, or a file that cannot be read or written: 2 */
    return (e->code == GQ_EINPUT || e->code == GQ_EIO) ? 2 : 3;
}

/* Progress on stderr and the time budget (wall clock, checked after each start). */
typedef struct progress_ctx {
    struct timespec t0;
    double budget_s;   /* <= 0: none */
    int quiet;
    int budget_hit;
} progress_ctx;

static double elapsed_s(const struct timespec *t0)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)(t.tv_sec - t0->tv_sec) + 1e-9 * (double)(t.tv_nsec - t0->tv_nsec);
}

static int on_progress(void *ctx, const gq_calib_progress *pr)
{
    progress_ctx *pc = ctx;
    double el = elapsed_s(&pc->t0);
    if (!pc->quiet)
        fprintf(stderr, "calibrate: %-10s start %3d of %3d  cost %-11.5g best %-11.5g  %7.1f s\n", pr->stage,
                pr->i, pr->n, pr->cost, pr->best_cost, el);
    if (pc->budget_s > 0 && el > pc->budget_s) {
        if (!pc->budget_hit)
            fprintf(stderr, "calibrate: time budget of %g s reached: stopping with the best so far\n",
                    pc->budget_s);
        pc->budget_hit = 1;
        return 1;
    }
    return 0;
}

static const char *bound_name(int b) { return b < 0 ? "lower" : (b > 0 ? "upper" : ""); }

/* The readable tables. */
static char *tables(const gq_calib_spec *sp, const gq_calib_target *t, const gq_calib_result *r,
                    const char *case_dir, const char *status)
{
    size_t cap = 1 << 20, o = 0;
    char *s = malloc(cap);
    if (!s) return NULL;
#define OUT(...) do { if (o < cap) o += (size_t)snprintf(s + o, cap - o, __VA_ARGS__); } while (0)
    OUT("gearqual calibrate %s\n%s\n", case_dir, status);
    OUT("best of %d start(s): start %d (0 = the given start)\n\n", r->n_starts, r->best_start);
    OUT("Parameters (z = ln(calibrated/prior)/sigma_ln)\n");
    OUT("%-18s %-34s %-7s %11s %11s %11s %11s %6s %6s %s\n", "name", "model key(s)", "unit", "prior",
        "calibrated", "lower", "upper", "ratio", "z", "bound");
    for (int i = 0; i < sp->n; i++) {
        const gq_calib_param *q = &sp->p[i];
        OUT("%-18s %-34.34s %-7s %11.4g %11.4g %11.4g %11.4g %6.3f %+6.2f %s\n", q->name, q->parameter,
            q->unit, r->p0[i], r->p[i], q->lower, q->upper, r->p[i] / r->p0[i],
            log(r->p[i] / r->p0[i]) / q->sigma_ln, bound_name(r->at_bound[i]));
    }
    OUT("\nTargets (error = (computed - target)/target)\n");
    OUT("%-22s %5s %10s %10s %8s %10s %8s %5s %6s\n", "id", "order", "target Hz", "prior Hz", "error",
        "calib. Hz", "error", "mode", "MAC");
    for (int k = 0; k < r->n_tgt; k++)
        OUT("%-22s %5d %10.2f %10.2f %+7.2f%% %10.2f %+7.3f%% %5d %6.3f\n", t[k].id, t[k].order + 1,
            t[k].f_hz, r->f_prior_hz[k], 100 * (r->f_prior_hz[k] - t[k].f_hz) / t[k].f_hz, r->f_hz[k],
            100 * (r->f_hz[k] - t[k].f_hz) / t[k].f_hz, r->mode[k] + 1, r->mac[k]);
    OUT("\nCalibrated spectrum: mode, f [Hz], multiplicity\n");
    for (int j = 0; j < r->ndof; j++)
        OUT("%3d %10.3f %d%s", j + 1, r->freq_all_hz[j], r->mult_all[j], (j % 4 == 3) ? "\n" : "    ");
    OUT("\n\nSensitivities d ln f / d ln p at the calibrated point (rows: targets; columns: parameters)\n");
    OUT("%-22s", "target");
    for (int i = 0; i < sp->n; i++) OUT(" %8.8s", sp->p[i].name);
    OUT("\n");
    for (int k = 0; k < r->n_tgt; k++) {
        OUT("%-22s", t[k].id);
        for (int i = 0; i < sp->n; i++) OUT(" %8.4f", r->sens[(size_t)k * sp->n + i]);
        OUT("\n");
    }
    OUT("\n");
#undef OUT
    if (o >= cap) s[cap - 1] = 0;
    return s;
}

static json_t *jnum(double x) { return gq_isfinite(x) ? json_real(x) : json_null(); }

static int write_json(const char *path, const gq_calib_spec *sp, const gq_calib_target *t,
                      const gq_calib_result *r, const char *case_dir, const char *status,
                      const double *cov, const double *sv, const double *vv, gq_error *err)
{
    json_t *root = json_object();
    json_object_set_new(root, "case", json_string(case_dir));
    json_object_set_new(root, "status", json_string(status));
    json_object_set_new(root, "targets_list", json_string(sp->targets));
    json_object_set_new(root, "prior_weight", jnum(sp->prior_weight));
    json_object_set_new(root, "iterations", json_integer(r->iterations));
    json_object_set_new(root, "converged", json_boolean(r->converged));
    json_object_set_new(root, "starts", json_integer(r->n_starts));
    json_object_set_new(root, "best_start", json_integer(r->best_start));
    json_object_set_new(root, "cost_prior", jnum(r->cost_prior));
    json_object_set_new(root, "cost", jnum(r->cost));
    json_object_set_new(root, "cost_frequency", jnum(r->cost_freq));
    json_object_set_new(root, "max_rel_error", jnum(r->max_rel_err));
    json_t *pa = json_array();
    for (int i = 0; i < sp->n; i++) {
        const gq_calib_param *q = &sp->p[i];
        json_t *o = json_object();
        json_object_set_new(o, "name", json_string(q->name));
        json_object_set_new(o, "parameter", json_string(q->parameter));
        json_object_set_new(o, "unit", json_string(q->unit));
        json_object_set_new(o, "prior", jnum(r->p0[i]));
        json_object_set_new(o, "calibrated", jnum(r->p[i]));
        json_object_set_new(o, "lower", jnum(q->lower));
        json_object_set_new(o, "upper", jnum(q->upper));
        json_object_set_new(o, "sigma_ln", jnum(q->sigma_ln));
        json_object_set_new(o, "z", jnum(log(r->p[i] / r->p0[i]) / q->sigma_ln));
        json_object_set_new(o, "at_bound", json_string(bound_name(r->at_bound[i])));
        json_object_set_new(o, "basis", json_string(q->basis));
        json_array_append_new(pa, o);
    }
    json_object_set_new(root, "parameters", pa);
    json_t *ta = json_array();
    for (int k = 0; k < r->n_tgt; k++) {
        json_t *o = json_object();
        json_object_set_new(o, "id", json_string(t[k].id));
        json_object_set_new(o, "order", json_integer(t[k].order + 1));
        json_object_set_new(o, "target_hz", jnum(t[k].f_hz));
        json_object_set_new(o, "prior_hz", jnum(r->f_prior_hz[k]));
        json_object_set_new(o, "calibrated_hz", jnum(r->f_hz[k]));
        json_object_set_new(o, "rel_error_prior", jnum((r->f_prior_hz[k] - t[k].f_hz) / t[k].f_hz));
        json_object_set_new(o, "rel_error", jnum((r->f_hz[k] - t[k].f_hz) / t[k].f_hz));
        json_object_set_new(o, "mode", json_integer(r->mode[k] + 1));
        json_object_set_new(o, "mac", jnum(r->mac[k]));
        json_t *sv = json_array();
        for (int i = 0; i < sp->n; i++) json_array_append_new(sv, jnum(r->sens[(size_t)k * sp->n + i]));
        json_object_set_new(o, "dlnf_dlnp", sv);
        json_array_append_new(ta, o);
    }
    json_object_set_new(root, "targets", ta);
    json_t *fa = json_array(), *ma = json_array();
    for (int j = 0; j < r->ndof; j++) {
        json_array_append_new(fa, jnum(r->freq_all_hz[j]));
        json_array_append_new(ma, json_integer(r->mult_all[j]));
    }
    json_object_set_new(root, "frequencies_hz", fa);
    {   /* posterior (ln p) and identifiability */
        int n = sp->n;
        json_t *po = json_object(), *ca = json_array(), *sa = json_array(), *ia = json_array();
        for (int i = 0; i < n; i++) {
            json_t *row = json_array();
            for (int j = 0; j < n; j++) json_array_append_new(row, jnum(cov[(size_t)i * n + j]));
            json_array_append_new(ca, row);
            json_array_append_new(sa, jnum(sqrt(cov[(size_t)i * n + i])));
        }
        for (int k = 0; k < n; k++) {
            json_t *o = json_object(), *va = json_array();
            json_object_set_new(o, "singular_value", jnum(sv[k]));
            for (int i = 0; i < n; i++) json_array_append_new(va, jnum(vv[(size_t)i * n + k]));
            json_object_set_new(o, "vector", va);
            json_array_append_new(ia, o);
        }
        json_object_set_new(po, "method", json_string("Gauss-Newton: C = (J_data^T J_data + diag(1/sigma_ln^2))^-1 in ln p"));
        json_object_set_new(po, "sigma_ln_posterior", sa);
        json_object_set_new(po, "cov_ln", ca);
        json_object_set_new(po, "identifiability", ia);
        json_object_set_new(root, "posterior", po);
    }
    json_object_set_new(root, "multiplicity", ma);
    char *text = json_dumps(root, JSON_INDENT(1) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(10));
    json_decref(root);
    if (!text) return gq_error_set(err, GQ_ENOMEM, path, 0, NULL, "out of memory (JSON)");
    int rc = gq_io_write_text(path, text, "\n", err);
    free(text);
    return rc;
}

/* The posterior section text: C = (J_data^T J_data + diag(1/sigma^2))^-1 in ln p. */
static char *posterior_section(const gq_calib_spec *sp, const double *cov)
{
    int n = sp->n;
    size_t cap = 4096 + (size_t)n * ((size_t)n * 16 + 128), o = 0;
    char *s = malloc(cap);
    if (!s) return NULL;
#define OUT(...) do { if (o < cap) o += (size_t)snprintf(s + o, cap - o, __VA_ARGS__); } while (0)
    OUT("[calibration_posterior]\n");
    OUT("; written by gearqual calibrate (do not edit): the posterior covariance of ln p at the calibrated\n"
        "; values, Gauss-Newton C = (J^T J + diag(1/sigma_ln^2))^-1 with J the Jacobian of the data residuals\n"
        "; (frequency residuals in units of freq_scale, shape residuals in units of 1/sqrt(shape_weight)) and\n"
        "; the physical prior of each [calibration.NAME] (sigma_ln; not the fit's prior_weight). Read by the\n"
        "; calibration analysis (posterior and identifiability tables, input uncertainty of predictions).\n");
    OUT("basis = Gauss-Newton at the calibrated point, data residuals in units of their fit weights, physical prior\n");
    for (int i = 0; i < n; i++) {
        OUT("cov_ln.%s = ", sp->p[i].name);
        for (int j = 0; j < n; j++) OUT("%s%.6g", j ? ", " : "", cov[(size_t)i * n + j]);
        OUT("\n");
    }
#undef OUT
    if (o >= cap) {
        free(s);
        return NULL;
    }
    return s;
}

/* text with its [calibration_posterior] section (header to the next section
** or the end) replaced by sec, or sec appended. */
static char *with_posterior(const char *text, const char *sec)
{
    const char *h = NULL;
    for (const char *q = text; (q = strstr(q, "[calibration_posterior]")); q++)
        if (q == text || q[-1] == '\n') {
            h = q;
            break;
        }
    size_t lt = strlen(text), ls = strlen(sec);
    char *out = malloc(lt + ls + 4);
    if (!out) return NULL;
    if (!h) {
        memcpy(out, text, lt);
        size_t o = lt;
        if (o && out[o - 1] != '\n') out[o++] = '\n';
        out[o++] = '\n';
        memcpy(out + o, sec, ls + 1);
        return out;
    }
    const char *e = h + 1;
    while ((e = strchr(e, '\n')) && e[1] != '[') e++;
    const char *tail = e ? e + 1 : text + lt;
    size_t a = (size_t)(h - text);
    memcpy(out, text, a);
    memcpy(out + a, sec, ls);
    /* keep one blank line before the next section */
    size_t o = a + ls;
    if (*tail) out[o++] = '\n';
    memcpy(out + o, tail, strlen(tail) + 1);
    return out;
}

/* Read FILE back: it must parse as a case and as a [calibration] spec whose
** values are the calibrated ones. */
static int verify(const char *file, const char *case_dir, const gq_calib_result *r, gq_error *err)
{
    gq_ini *ini = NULL;
    int rc = gq_ini_read(file, &ini, err);
    if (rc) return rc;
    gq_case *c = NULL;
    gq_calib_spec *sp = malloc(sizeof *sp);
    if (!sp) {
        gq_ini_free(ini);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    }
    if (!(rc = gq_case_parse(ini, case_dir, &c, err)) && !(rc = gq_calib_spec_parse(ini, sp, err))) {
        for (int i = 0; i < sp->n && !rc; i++)
            if (fabs(sp->p[i].value - r->p[i]) > 1e-6 * fabs(r->p[i]))
                rc = gq_error_set(err, GQ_EINTERNAL, file, sp->p[i].line, sp->p[i].name,
                                  "written value %g differs from the calibrated %g", sp->p[i].value,
                                  r->p[i]);
    }
    gq_case_free(c);
    free(sp);
    gq_ini_free(ini);
    return rc;
}

int gq_cmd_calibrate(int argc, char **argv)
{
    const char *case_dir = NULL, *file = NULL;
    int from_current = 0, max_iter = -1, restarts = -1, seed = -1, from_best = -1, hops = -1;
    int posterior_only = 0; /* no search: the posterior at the model's values, written beside them */
    double spread = -1;
    progress_ctx pc;
    memset(&pc, 0, sizeof pc);
    clock_gettime(CLOCK_MONOTONIC, &pc.t0);
    char opts[256] = "";
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-o") == 0 && i + 1 < argc) file = argv[++i];
        else if (strcmp(argv[i], "--from-current") == 0) from_current = 1;
        else if (strcmp(argv[i], "--max-iter") == 0 && i + 1 < argc) max_iter = atoi(argv[++i]);
        else if (strcmp(argv[i], "--restarts") == 0 && i + 1 < argc) restarts = atoi(argv[++i]);
        else if (strcmp(argv[i], "--seed") == 0 && i + 1 < argc) seed = atoi(argv[++i]);
        else if (strcmp(argv[i], "--spread") == 0 && i + 1 < argc) spread = atof(argv[++i]);
        else if (strcmp(argv[i], "--hops") == 0 && i + 1 < argc) hops = atoi(argv[++i]);
        else if (strcmp(argv[i], "--time-budget") == 0 && i + 1 < argc) {
            char *end = NULL;
            pc.budget_s = strtod(argv[++i], &end);
            if (!end || *end || !(pc.budget_s > 0)) return usage();
        }
        else if (strcmp(argv[i], "--quiet") == 0) pc.quiet = 1;
        else if (strcmp(argv[i], "--posterior-only") == 0) posterior_only = 1;
        else if (strcmp(argv[i], "--restart-from") == 0 && i + 1 < argc) {
            i++;
            if (strcmp(argv[i], "best") == 0) from_best = 1;
            else if (strcmp(argv[i], "prior") == 0) from_best = 0;
            else return usage();
        }
        else if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            usage();
            return 0;
        } else if (argv[i][0] == '-') return usage();
        else if (!case_dir) case_dir = argv[i];
        else return usage();
    }
    if (!case_dir || !file) return usage();

    gq_error err;
    gq_error_clear(&err);
    /* the model's matrices are small: BLAS threads would only contend with the starts */
    openblas_set_num_threads(1);
    char mpath[1100], xpath[1100];
    snprintf(mpath, sizeof mpath, "%s/model.ini", case_dir);
    snprintf(xpath, sizeof xpath, "%s/expected.ini", case_dir);

    int rc = GQ_OK, exit_code = 0;
    gq_ini *ini = NULL, *xini = NULL;
    gq_expected *x = NULL;
    gq_calib_target *tgt = NULL;
    int nt = 0;
    gq_calib_result *res = NULL;
    char *text = NULL, *newtext = NULL, *tab = NULL;
    double *start = NULL, *cov = NULL, *sv = NULL, *vv = NULL;
    gq_calib_spec *sp = malloc(sizeof *sp);
    if (!sp) {
        gq_error_set(&err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        return fail(&err);
    }

    if ((rc = gq_ini_read(mpath, &ini, &err))) goto done;
    {   /* the case must be valid as it stands */
        gq_case *c = NULL;
        rc = gq_case_parse(ini, case_dir, &c, &err);
        gq_case_free(c);
        if (rc) goto done;
    }
    if ((rc = gq_calib_spec_parse(ini, sp, &err))) goto done;
    if (!sp->present || sp->n == 0) {
        rc = gq_error_set(&err, GQ_EINPUT, mpath, 0, "calibration",
                          "no [calibration] section with [calibration.NAME] parameters");
        goto done;
    }
    if (max_iter >= 0) sp->max_iter = max_iter;
    if (restarts >= 0) sp->restarts = restarts;
    if (seed > 0) sp->seed = (unsigned)seed;
    if (spread > 0) sp->restart_spread = spread;
    if (from_best >= 0) sp->restart_from_best = from_best;
    if (hops >= 0) sp->hops = hops;
    if (posterior_only) {
        from_current = 1;
        sp->max_iter = 0;
        sp->screen_iter = 0;
        sp->restarts = 0;
        sp->hops = 0;
        sp->restart_from_best = 0;
        sp->screen_by_mac = 0; /* the cost as the search reports its result: shapes paired by order */
    }
    if (sp->restart_from_best && sp->restarts > 0 && sp->hops == 0)
        snprintf(opts, sizeof opts, "max_iter %d, restarts %d (seed %u, spread %g sigma, around the best so far)",
                 sp->max_iter, sp->restarts, sp->seed, sp->restart_spread);
    else
        snprintf(opts, sizeof opts,
                 "seed %u: %d starts (%s, %d iterations), best %d to max_iter %d, %d hop rounds of %d "
                 "at %g sigma (%d iterations)", sp->seed, sp->restarts + 1,
                 sp->start_design_box ? "Latin hypercube over the log bounds" : "around the priors",
                 sp->screen_iter > 0 ? sp->screen_iter : sp->max_iter, sp->refine, sp->max_iter,
                 sp->hops, sp->hop_batch, sp->hop_spread, sp->hop_iter);
    if ((rc = gq_ini_read(xpath, &xini, &err))) goto done;
    if ((rc = gq_expected_parse(xini, &x, &err))) goto done;
    if ((rc = gq_calib_targets_from_expected(x, sp, &tgt, &nt, &err))) goto done;
    if (from_current) {
        start = malloc((size_t)sp->n * sizeof *start);
        if (!start) {
            rc = gq_error_set(&err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
            goto done;
        }
        for (int i = 0; i < sp->n; i++) start[i] = sp->p[i].value;
    }
    fprintf(stderr, "gearqual calibrate: %d parameters, %d target frequencies (%s), start %s\n", sp->n,
            nt, sp->targets, from_current ? "model values" : "priors");
    if (sp->restart_from_best && sp->restarts > 0 && sp->hops == 0) {
        if ((rc = gq_calibrate_case(ini, case_dir, sp, tgt, nt, start, &res, &err))) goto done;
    } else if ((rc = gq_calibrate_case_search(ini, case_dir, sp, tgt, nt, start, on_progress, &pc, &res,
                                              &err))) {
        goto done;
    }

    char status[512];
    int nb = 0;
    for (int i = 0; i < sp->n; i++) nb += res->at_bound[i] != 0;
    snprintf(status, sizeof status,
             "calibrated by gearqual calibrate from the %s (%s): best of %d starts%s, %d "
             "iterations (%s), cost %.4g -> %.4g, max |f - f*|/f* = %.3f %% over %d targets, %d "
             "parameter(s) on a bound",
             from_current ? "model values" : "priors", opts, res->n_starts,
             res->stopped ? " (stopped by the time budget)" : "", res->iterations,
             res->converged ? "converged" : "max_iter reached", res->cost_prior, res->cost,
             100 * res->max_rel_err, nt, nb);

    if (!(text = gq_io_read_text(mpath, NULL, &err))) { rc = err.code; goto done; }
    if (posterior_only) { /* the values and the status line as they are */
        if (!(newtext = malloc(strlen(text) + 1))) {
            rc = gq_error_set(&err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
            goto done;
        }
        strcpy(newtext, text);
    } else if ((rc = gq_calib_rewrite_ini(text, sp, res->p, status, &newtext, &err))) {
        goto done;
    }
    {
        int n = sp->n;
        cov = malloc((size_t)n * n * sizeof *cov);
        sv = malloc((size_t)n * sizeof *sv);
        vv = malloc((size_t)n * n * sizeof *vv);
        if (!cov || !sv || !vv) {
            rc = gq_error_set(&err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
            goto done;
        }
        if ((rc = gq_calib_posterior(res, sp->p, 1.0, cov, sv, vv, &err))) goto done;
        char *sec = posterior_section(sp, cov);
        char *t2 = sec ? with_posterior(newtext, sec) : NULL;
        free(sec);
        if (!t2) {
            rc = gq_error_set(&err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
            goto done;
        }
        free(newtext);
        newtext = t2;
    }
    if ((rc = gq_io_write_text(file, newtext, NULL, &err))) goto done;
    if ((rc = verify(file, case_dir, res, &err))) goto done;
    char jpath[1200], tpath[1200];
    snprintf(jpath, sizeof jpath, "%s.calibration.json", file);
    snprintf(tpath, sizeof tpath, "%s.calibration.txt", file);
    if ((rc = write_json(jpath, sp, tgt, res, case_dir, status, cov, sv, vv, &err))) goto done;
    if (!(tab = tables(sp, tgt, res, case_dir, status))) {
        rc = gq_error_set(&err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        goto done;
    }
    if ((rc = gq_io_write_text(tpath, tab, NULL, &err))) goto done;
    fputs(tab, stdout);
    fprintf(stderr, "gearqual calibrate: wrote %s, %s, %s\n", file, jpath, tpath);
    if (!posterior_only && (!res->converged || nb > 0)) exit_code = 1;

done:
    if (rc) exit_code = fail(&err);
    free(tab);
    free(newtext);
    free(text);
    free(start);
    free(cov);
    free(sv);
    free(vv);
    gq_calib_result_free(res);
    free(tgt);
    gq_expected_free(x);
    gq_ini_free(xini);
    gq_ini_free(ini);
    free(sp);
    return exit_code;
}
