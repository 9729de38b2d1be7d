/*
** calibration.c -- the "calibration" analysis: reports, in every run, what
** `gearqual calibrate` did to the case, from the case's own [calibration]
** sections only. It never calibrates and never reads expected.ini; the
** values it publishes are the priors, the bounds and the model's current
** (calibrated) values, so the report can show prior vs calibrated, whether
** every parameter lies inside its stated bounds, and which expected.ini
** entries were calibration targets (as the case declares them).
**
** Publishes (nothing when the case has no [calibration] section):
**   calibration.parameters     n x 8: prior, calibrated, lower, upper [SI of
**                              each row], calibrated/prior, z = ln(cal/prior)/sigma_ln,
**                              sigma_ln, inside bounds (1/0); rows = parameter names
**   calibration.within_bounds  1 when every calibrated value lies in [lower, upper]
**   calibration.n_parameters, calibration.n_at_bound, calibration.max_abs_z
**   calibration.targets        text: the expected.ini ids that were targets
**   calibration.calibrate_status text: the status line written by gearqual calibrate
**   calibration.keys, calibration.units, calibration.basis  text, one line per parameter
** and, when model.ini has the [calibration_posterior] that gearqual calibrate
** writes (the posterior covariance C of ln p, Gauss-Newton at the calibrated
** point with the physical prior):
**   calibration.posterior      n x 4: prior and posterior sigma_ln, their ratio,
**                              the 1-sigma factor exp(sigma)
**   calibration.identifiability n x 3: singular values s_k of J_data diag(sigma_ln)
**                              (from S (C^-1 - diag(1/sigma^2)) S, S = diag(sigma)),
**                              descending; posterior/prior variance 1/(1 + s^2)
**                              along each; its largest loading
**   calibration.identifiability_vectors  text: the three largest loadings of each
**   calibration.n_not_identified  combinations with s < 1 (the data determine them
**                              less well than the prior)
**   calibration.u_input.modal.frequencies_hz  n_dof x 1 Hz: f sqrt(g^T C g), g = d ln f/d ln p by
**                              central differences of K, M (first order; the
**                              frequencies are smooth in p away from crossings)
**   calibration.u_num.modal.frequencies_hz  n_dof x 1 Hz: from each eigenpair's residual
**   calibration.u_num.modal.shapes_unit  n_dof x 1 rad: the numerical error angle of each mode
**                              shape (of its repeated-root group's span), theta_j <= ||r_j|| / gap_j,
**                              r_j the eigenpair's residual in the M^-1 norm, gap_j the distance
**                              of lambda_j to the nearest eigenvalue outside its group (Davis and
**                              Kahan 1970; Parlett 1998, thm. 11.7.1 for the pencil)
** The check engine takes "<quantity>.u_input" and "<quantity>.u_num" (written
** by the analysis that owns <quantity>) or, as here, "calibration.u_input.<quantity>"
** and "calibration.u_num.<quantity>" (every analysis writes under its own prefix)
** as the input and numerical uncertainty of a check on <quantity>.
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lapacke.h>

#include "gq_analysis.h"
#include "gq_calibrate.h"
#include "gq_modal.h"

/* The spec, and the case's model.ini (valid for the run: the pipeline frees it
** after the analyses) for the frequency sensitivities. */
typedef struct calib_cfg {
    gq_calib_spec sp;
    const gq_ini *ini;
} calib_cfg;

static int calib_configure(gq_ini *ini, const gq_case *c, void **cfg, gq_error *err)
{
    (void)c;
    *cfg = NULL;
    calib_cfg *cf = malloc(sizeof *cf);
    if (!cf) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    int rc = gq_calib_spec_parse(ini, &cf->sp, err);
    if (rc) {
        free(cf);
        return rc;
    }
    cf->ini = ini;
    *cfg = cf;
    return GQ_OK;
}

static void calib_cfg_free(void *cfg) { free(cfg); }

/* Append s and a newline to a growing text. */
static int append_line(char **txt, size_t *len, const char *s)
{
    size_t n = strlen(s);
    char *q = realloc(*txt, *len + n + 2);
    if (!q) return 1;
    memcpy(q + *len, s, n);
    q[*len + n] = '\n';
    q[*len + n + 1] = 0;
    *txt = q;
    *len += n + 1;
    return 0;
}

/* Posterior, identifiability and the input uncertainty of the frequencies
** (see the header comment). */
static int posterior_results(const gq_case *c, const gq_model *m, const calib_cfg *cf, gq_results *res, gq_error *err)
{
    const gq_calib_spec *sp = &cf->sp;
    int n = sp->n, rc = GQ_OK;
    size_t nn = (size_t)n * (size_t)n;
    double *C = gq_calloc(nn, sizeof(double)), *H = gq_calloc(nn, sizeof(double));
    double *ev = gq_calloc((size_t)n, sizeof(double)), *tp = gq_calloc((size_t)n * 4, sizeof(double));
    double *ti = gq_calloc((size_t)n * 3, sizeof(double));
    char **rows = gq_calloc((size_t)n, sizeof(char *)), **irows = gq_calloc((size_t)n, sizeof(char *));
    char *itext = NULL;
    size_t il = 0;
    double *f = NULL, *dl = NULL, *un = NULL, *uin = NULL;
    int nd = 0;
    if (!C || !H || !ev || !tp || !ti || !rows || !irows) goto nomem;
    memcpy(C, sp->cov_ln, nn * sizeof(double));
    for (int i = 0; i < n; i++) {
        const gq_calib_param *q = &sp->p[i];
        double sd = sqrt(C[(size_t)i * n + i]);
        double row[4] = { q->sigma_ln, sd, sd / q->sigma_ln, exp(sd) };
        memcpy(tp + (size_t)i * 4, row, sizeof row);
        rows[i] = (char *)q->name;
    }
    {
        const char *cols[4] = { "prior sigma_ln [-]", "posterior sigma_ln [-]", "posterior/prior [-]",
                                "1-sigma factor exp(sigma) [-]" };
        if ((rc = gq_results_put(res, "calibration.posterior", "-",
                                 "posterior standard deviation of ln p (Gauss-Newton at the calibrated point)",
                                 n, 4, tp, cols, (const char *const *)rows, err)))
            goto done;
    }
    /* identifiability: the data's information S (C^-1 - diag(1/sigma^2)) S, S = diag(sigma),
    ** whose eigenvalues are the squared singular values of J_data S */
    memcpy(H, C, nn * sizeof(double));
    if (LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'U', n, H, n) != 0 || LAPACKE_dpotri(LAPACK_COL_MAJOR, 'U', n, H, n) != 0) {
        rc = gq_error_set(err, GQ_EINPUT, c->model_path, 0, "calibration_posterior",
                          "the posterior covariance is not positive definite");
        goto done;
    }
    for (int a = 0; a < n; a++)
        for (int b = 0; b < n; b++) {
            double v = a <= b ? H[a + (size_t)b * n] : H[b + (size_t)a * n];
            if (a == b) v -= 1.0 / (sp->p[a].sigma_ln * sp->p[a].sigma_ln);
            H[a + (size_t)b * n] = v * sp->p[a].sigma_ln * sp->p[b].sigma_ln;
        }
    if (LAPACKE_dsyev(LAPACK_COL_MAJOR, 'V', 'U', n, H, n, ev) != 0) {
        rc = gq_error_set(err, GQ_ENUMERIC, NULL, 0, NULL, "identifiability: dsyev failed");
        goto done;
    }
    int n_weak = 0;
    for (int k = 0; k < n; k++) { /* descending */
        int e = n - 1 - k;
        double s = sqrt(fmax(ev[e], 0.0));
        const double *v = H + (size_t)e * n;
        int top[3] = { -1, -1, -1 };
        for (int t = 0; t < 3; t++)
            for (int i = 0; i < n; i++) {
                if (i == top[0] || i == top[1]) continue;
                if (top[t] < 0 || fabs(v[i]) > fabs(v[top[t]])) top[t] = i;
            }
        double row[3] = { s, 1.0 / (1.0 + s * s), fabs(v[top[0]]) };
        memcpy(ti + (size_t)k * 3, row, sizeof row);
        char name[16], line[400];
        snprintf(name, sizeof name, "v%02d", k + 1);
        irows[k] = strdup(name);
        if (!irows[k]) goto nomem;
        n_weak += s < 1.0;
        snprintf(line, sizeof line, "%s: singular value %.3g (posterior/prior variance %.3g): %+.2f %s %+.2f %s %+.2f %s",
                 name, s, 1.0 / (1.0 + s * s), v[top[0]], sp->p[top[0]].name, v[top[1]], sp->p[top[1]].name,
                 v[top[2]], sp->p[top[2]].name);
        if (append_line(&itext, &il, line)) goto nomem;
    }
    {
        const char *cols[3] = { "singular value [-]", "posterior/prior variance [-]", "largest loading [-]" };
        if ((rc = gq_results_put(res, "calibration.identifiability", "-",
                                 "singular values of the data Jacobian scaled by the prior spread (below 1: "
                                 "a combination the data determine less well than the prior)",
                                 n, 3, ti, cols, (const char *const *)irows, err)))
            goto done;
    }
    if ((rc = gq_results_put_scalar(res, "calibration.n_not_identified", "-", n_weak, err))) goto done;
    if ((rc = gq_results_put_text(res, "calibration.identifiability_vectors", itext, err))) goto done;
    /* input uncertainty of the frequencies: u_f = f sqrt(g^T C g), g = d ln f / d ln p */
    if ((rc = gq_calib_case_freq_sens(cf->ini, c->dir, sp, &nd, &f, &dl, &un, err))) goto done;
    uin = gq_calloc((size_t)nd, sizeof(double));
    if (!uin) goto nomem;
    for (int j = 0; j < nd; j++) {
        const double *g = dl + (size_t)j * n;
        double v = 0.0;
        for (int a = 0; a < n; a++)
            for (int b = 0; b < n; b++) v += g[a] * C[(size_t)a * n + b] * g[b];
        uin[j] = f[j] * sqrt(fmax(v, 0.0));
    }
    if ((rc = gq_results_put(res, "calibration.u_input.modal.frequencies_hz", "Hz",
                             "input uncertainty of each natural frequency: first order through d ln f/d ln p "
                             "and the calibrated parameters' posterior covariance",
                             nd, 1, uin, NULL, NULL, err)))
        goto done;
    if ((rc = gq_results_put(res, "calibration.u_num.modal.frequencies_hz", "Hz",
                             "numerical uncertainty of each natural frequency, from its eigenpair's residual",
                             nd, 1, un, NULL, NULL, err)))
        goto done;
    /* shape angles: ||r|| = |d lambda| = 2 lambda u_f / f (the bound the frequencies use), the gap to
    ** the nearest eigenvalue outside the repeated-root group (GQ_REPEAT_RTOL, as the pairing); the angle
    ** in the M norm bounds the Euclidean one of shapes_unit to the factor sqrt(max m_ii / min m_ii) */
    double mmax = 0.0, mmin = INFINITY;
    for (int a = 0; m && a < m->ndof; a++) {
        double mii = m->M[(size_t)a * m->ndof + a];
        if (mii > 0) { mmax = fmax(mmax, mii); mmin = fmin(mmin, mii); }
    }
    double kappa = mmax > 0 && isfinite(mmin) ? sqrt(mmax / mmin) : 1.0;
    for (int j = 0; j < nd; j++) {
        double lj = 4.0 * GQ_PI * GQ_PI * f[j] * f[j], r = f[j] > 0 ? 2.0 * lj * un[j] / f[j] : NAN;
        double gap = INFINITY;
        for (int q = 0; q < nd; q++) {
            if (fabs(f[q] - f[j]) <= GQ_REPEAT_RTOL * fmax(fmax(f[q], f[j]), 1.0)) continue;
            double d = fabs(4.0 * GQ_PI * GQ_PI * f[q] * f[q] - lj);
            if (d < gap) gap = d;
        }
        uin[j] = isfinite(r) && gap > 0 && isfinite(gap) ? fmin(kappa * r / gap, GQ_PI / 2) : NAN;
    }
    if ((rc = gq_results_put(res, "calibration.u_num.modal.shapes_unit", "rad",
                             "numerical error angle of each mode shape (of its repeated-root group's span): "
                             "eigenpair residual over the gap to the nearest other eigenvalue",
                             nd, 1, uin, NULL, NULL, err)))
        goto done;
    goto done;
nomem:
    rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
done:
    if (irows)
        for (int k = 0; k < n; k++) free(irows[k]);
    free(irows);
    free(rows);
    free(C);
    free(H);
    free(ev);
    free(tp);
    free(ti);
    free(itext);
    free(f);
    free(dl);
    free(un);
    free(uin);
    return rc;
}

static int calib_run(const gq_case *c, const gq_model *m, const void *cfgv, gq_results *res,
                     gq_error *err)
{
    const calib_cfg *cf = cfgv;
    const gq_calib_spec *sp = cf ? &cf->sp : NULL;
    if (!sp || !sp->present) return GQ_OK;
    int n = sp->n, rc = GQ_OK;
    double *t = gq_calloc((size_t)(n > 0 ? n : 1) * 8, sizeof(double));
    char **rows = gq_calloc((size_t)(n > 0 ? n : 1), sizeof(char *));
    char *keys = NULL, *units = NULL, *basis = NULL;
    size_t lk = 0, lu = 0, lb = 0;
    if (!t || !rows) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        goto done;
    }
    int n_out = 0, n_bound = 0;
    double maxz = 0.0;
    for (int i = 0; i < n; i++) {
        const gq_calib_param *q = &sp->p[i];
        double v = q->value;
        double z = log(v / q->prior) / q->sigma_ln;
        int inside = v >= q->lower * (1 - 1e-9) && v <= q->upper * (1 + 1e-9);
        int at = fabs(log(v / q->lower)) < 1e-6 || fabs(log(v / q->upper)) < 1e-6;
        double row[8] = { q->prior, v, q->lower, q->upper, v / q->prior, z, q->sigma_ln, inside ? 1.0 : 0.0 };
        memcpy(t + (size_t)i * 8, row, sizeof row);
        rows[i] = (char *)q->name;
        n_out += !inside;
        n_bound += at;
        if (fabs(z) > maxz) maxz = fabs(z);
        char line[600];
        snprintf(line, sizeof line, "%s: %s", q->name, q->parameter);
        if (append_line(&keys, &lk, line)) goto nomem;
        snprintf(line, sizeof line, "%s: %s", q->name, q->unit[0] ? q->unit : "SI");
        if (append_line(&units, &lu, line)) goto nomem;
        snprintf(line, sizeof line, "%s: %s", q->name, q->basis[0] ? q->basis : "(no basis given)");
        if (append_line(&basis, &lb, line)) goto nomem;
    }
    if (n > 0) {
        const char *cols[8] = { "prior [SI]", "calibrated [SI]", "lower [SI]", "upper [SI]",
                                "calibrated/prior [-]", "z [-]", "sigma_ln [-]", "inside bounds [-]" };
        if ((rc = gq_results_put(res, "calibration.parameters", "SI",
                                 "calibrated parameters: prior, calibrated value, physical bounds",
                                 n, 8, t, cols, (const char *const *)rows, err)))
            goto done;
    }
    if ((rc = gq_results_put_scalar(res, "calibration.within_bounds", "-", n_out == 0 ? 1.0 : 0.0, err)))
        goto done;
    if ((rc = gq_results_put_scalar(res, "calibration.n_parameters", "-", n, err))) goto done;
    if ((rc = gq_results_put_scalar(res, "calibration.n_at_bound", "-", n_bound, err))) goto done;
    if ((rc = gq_results_put_scalar(res, "calibration.max_abs_z", "-", maxz, err))) goto done;
    if ((rc = gq_results_put_text(res, "calibration.targets", sp->targets, err))) goto done;
    if ((rc = gq_results_put_text(res, "calibration.calibrate_status",
                                  sp->status[0] ? sp->status : "not calibrated (no status line)", err)))
        goto done;
    if (keys && (rc = gq_results_put_text(res, "calibration.keys", keys, err))) goto done;
    if (units && (rc = gq_results_put_text(res, "calibration.units", units, err))) goto done;
    if (basis && (rc = gq_results_put_text(res, "calibration.basis", basis, err))) goto done;
    if (sp->has_cov && n > 0 && (rc = posterior_results(c, m, cf, res, err))) goto done;
    goto done;
nomem:
    rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
done:
    free(t);
    free(rows);
    free(keys);
    free(units);
    free(basis);
    return rc;
}

/* Read stage: every id in [calibration] targets is an entry of expected.ini
** with role = calibration (the report says which references were targets, so
** a target that names nothing, or a prediction, is an input error at the
** targets line of model.ini). */
int gq_calibration_validate(const gq_ini *ini, const void *cfgv, const gq_expected *x, gq_error *err)
{
    const gq_calib_spec *sp = cfgv;
    if (!sp || !sp->present || !x) return GQ_OK;
    const gq_ini_entry *te = gq_ini_find(ini, "calibration", "targets");
    const char *file = ini && ini->path ? ini->path : "model.ini";
    int line = te ? te->line : 0;
    char buf[512];
    snprintf(buf, sizeof buf, "%s", sp->targets);
    char *save = NULL;
    for (char *tok = strtok_r(buf, ", \t", &save); tok; tok = strtok_r(NULL, ", \t", &save)) {
        int found = 0;
        for (int i = 0; i < x->n && !found; i++) found = strcmp(x->e[i].id, tok) == 0;
        if (!found)
            return gq_error_set(err, GQ_EINPUT, file, line, "calibration.targets",
                                "target '%s' is not an entry of %s", tok, x->path[0] ? x->path : "expected.ini");
    }
    gq_calib_target *t = NULL;
    int nt = 0;
    int rc = gq_calib_targets_from_expected(x, sp, &t, &nt, err);
    free(t);
    if (rc && err && err->line == 0) {
        snprintf(err->file, sizeof err->file, "%s", file);
        err->line = line;
    }
    return rc;
}

const gq_analysis gq_analysis_calibration = {
    "calibration",
    "Calibration: prior and calibrated parameters (model updating, A2)",
    calib_configure,
    calib_run,
    calib_cfg_free,
};
