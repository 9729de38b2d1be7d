/*
** sweep.c -- the "sweep" analysis (A4): response of the transmission, at rest
** on a shaker, to the sine sweep of sec. V.B (eq. 18-22, decoded table 7),
** in coordinates relative to the base (load -M r a(t)), by two independent
** solvers on one sampling grid:
**   lti     modal superposition with the exact per-step recursion (lti.c)
**   arkode  ARKODE ERKStep Dormand-Prince 5(4), ode45's method, on the
**           physical equations (ode.c), optionally the running model
**           (rotating carriers, gyroscopic/centripetal terms, mesh stiffness curves)
**
** Case input: section [sweep] (docs/case-format.md, "[sweep]"); a case
** without that section does not run the analysis (free-vibration benchmark
** cases have none). Damping:
** the case's [damping] (damping.c), the same for both solvers.
**
** Publishes, per solver S in {lti, arkode}:
**   sweep.S.peaks        ndof x 3 table: peak |x| [m], its time [s], f_inst there [Hz]
**   sweep.S.steps, sweep.S.samples, sweep.S.rhs_evals
** curves of the primary solver (lti when run, else arkode):
**   sweep.history_sJ     t [s]; min and max per bin of the planets' xi and eta of
**                        stage J (decimated history, figs 13-14)
**   sweep.envelope_sJ    f_inst [Hz]; max |x| per bin, same coordinates
**   sweep.envelope_central  f_inst [Hz]; max |x| per bin of the central members' x, y
**   sweep.solver_envelope_dev  (both solvers) f [Hz]; ARKODE vs LTI per bin
**   sweep.input_envelope t [s]; base acceleration amplitude [g] and f_inst [Hz]
** and scalars and tables: sweep.arkode_vs_lti_peak_rel_dev (ndof),
**   sweep.arkode_vs_lti_max_rel_dev, sweep.central_xy, sweep.central_cross_ratio_max
**   (conclusion: the central members' cross response is negligible),
**   sweep.planet_spread, sweep.planet_spread_max (conclusion: the planets of a
**   stage respond alike), sweep.peak_max_m, sweep.duration_s, sweep.f_inst_end_hz,
**   sweep.grid_steps, texts sweep.phase, sweep.damping, sweep.setup;
**   sweep.u_num.central_cross_ratio_max, sweep.u_num.planet_lateral_spread_max: the claims'
**   numerical uncertainty (grid step halving on the LTI path, ARKODE against LTI).
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_analysis.h"
#include "gq_solvers.h"
#include "gq_sweep.h"
#include "transport_util.h"

typedef gq_sweep_settings sweep_cfg;
#define SOLVER_LTI GQ_SWEEP_SOLVER_LTI
#define SOLVER_ARKODE GQ_SWEEP_SOLVER_ARKODE
#define SOLVER_BOTH GQ_SWEEP_SOLVER_BOTH

static const char *SEC = "sweep";

/* integration samples a sweep may need (run-time limit, validated when the case is read) */
#define GQ_SWEEP_MAX_STEPS 2e7

/* file and line of a key of [sweep] for errors found after reading */
static int key_error(gq_ini *ini, const char *key, gq_error *err)
{
    if (!err) return GQ_EINPUT;
    const char *k = key;
    if (strncmp(k, "sweep.", 6) == 0) k += 6;
    char alt[64];
    const gq_ini_entry *e = gq_ini_find(ini, SEC, k);
    if (!e) {
        snprintf(alt, sizeof alt, "%s_hz", k);
        e = gq_ini_find(ini, SEC, alt);
    }
    if (!e && strlen(k) > 3 && strcmp(k + strlen(k) - 3, "_hz") == 0) {
        snprintf(alt, sizeof alt, "%.*s", (int)strlen(k) - 3, k);
        e = gq_ini_find(ini, SEC, alt);
    }
    snprintf(err->file, sizeof err->file, "%s", ini->path ? ini->path : "");
    err->line = e ? e->line : 0;
    return err->code;
}

/* seg_kind = displacement, accel, ... */
static int parse_kinds(gq_ini *ini, int *kind, int maxn, int *n, gq_error *err)
{
    const char *s = NULL;
    int rc = gq_ini_get_str(ini, SEC, "seg_kind", 0, NULL, &s, err);
    if (rc) return rc;
    *n = 0;
    if (!s) return GQ_OK;
    const gq_ini_entry *e = gq_ini_find(ini, SEC, "seg_kind");
    const char *p = s;
    while (*p) {
        while (*p == ' ' || *p == '\t' || *p == ',') p++;
        if (!*p) break;
        const char *q = p;
        while (*q && *q != ',' && *q != ' ' && *q != '\t') q++;
        size_t L = (size_t)(q - p);
        int k = -1;
        if (L == 12 && strncmp(p, "displacement", 12) == 0) k = GQ_SWEEP_DISPLACEMENT;
        if (L == 5 && strncmp(p, "accel", 5) == 0) k = GQ_SWEEP_ACCEL;
        if (k < 0)
            return gq_error_set(err, GQ_EINPUT, ini->path, e ? e->line : 0, "sweep.seg_kind",
                                "segment %d: kind '%.*s' is neither displacement nor accel", *n + 1,
                                (int)(L < 40 ? L : 40), p);
        if (*n >= maxn)
            return gq_error_set(err, GQ_EINPUT, ini->path, e ? e->line : 0, "sweep.seg_kind",
                                "more than %d segments", maxn);
        kind[(*n)++] = k;
        p = q;
    }
    return GQ_OK;
}

int gq_sweep_settings_read(gq_ini *ini, gq_sweep_settings *cfg, gq_error *err)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->requested = gq_ini_has_section(ini, SEC);
    gq_sweep_profile *p = &cfg->prof;
    static const char *const dirs[] = { "x", "y", NULL };
    static const char *const phases[] = { "paper", "exponential", NULL };
    static const char *const solvers[] = { "lti", "arkode", "both", NULL };
    static const char *const models[] = { "at_rest", "running", NULL };
    static const char *const cchecks[] = { "windows", "full", NULL };
    int rc, solver = 2, nf = 0, nl = 0, nk = 0;
    /* decoded table 7 (notes.md): 5-15 Hz 0.228/pi^2 m, 15-45 Hz 21 g, 45-80 Hz 30 g, 80-100 Hz 15 g */
    double f_def[5] = { 5.0, 15.0, 45.0, 80.0, 100.0 };
    double l_def[4] = { 0.228 / (GQ_PI * GQ_PI), 21.0, 30.0, 15.0 };
    int k_def[4] = { GQ_SWEEP_DISPLACEMENT, GQ_SWEEP_ACCEL, GQ_SWEEP_ACCEL, GQ_SWEEP_ACCEL };
    double lev[GQ_SWEEP_MAX_SEG];
    if ((rc = gq_ini_get_choice(ini, SEC, "direction", 0, dirs, GQ_DIR_Y, &cfg->dir, err)) ||
        (rc = gq_ini_get_choice(ini, SEC, "phase", 0, phases, GQ_SWEEP_PHASE_PAPER, &p->phase, err)) ||
        (rc = gq_ini_get_choice(ini, SEC, "solver", 0, solvers, 2, &solver, err)) ||
        (rc = gq_ini_get_choice(ini, SEC, "model", 0, models, 0, &cfg->running, err)) ||
        (rc = gq_ini_get_real(ini, SEC, "n_oct_per_min", GQ_DIM_NONE, GQ_POS, 2.0, &p->n_oct_per_min, err)) ||
        (rc = gq_ini_get_reals(ini, SEC, "seg_f", GQ_DIM_FREQ, GQ_POS, GQ_SWEEP_MAX_SEG + 1, p->seg_f_hz, &nf, err)) ||
        (rc = gq_ini_get_reals(ini, SEC, "seg_level", GQ_DIM_NONE, GQ_NONNEG, GQ_SWEEP_MAX_SEG, lev, &nl, err)) ||
        (rc = parse_kinds(ini, p->seg_kind, GQ_SWEEP_MAX_SEG, &nk, err)) ||
        (rc = gq_ini_get_real(ini, SEC, "samples_per_cycle", GQ_DIM_NONE, GQ_POS, 16.0, &cfg->spc, err)) ||
        (rc = gq_ini_get_int(ini, SEC, "output_points", 0, 10, 100000, 1000, &cfg->bins, err)) ||
        (rc = gq_ini_get_real(ini, SEC, "arkode_rtol", GQ_DIM_NONE, GQ_POS, 1e-4, &cfg->rtol, err)) ||
        (rc = gq_ini_get_real(ini, SEC, "arkode_atol", GQ_DIM_NONE, GQ_POS, 1e-12, &cfg->atol, err)) ||
        (rc = gq_ini_get_real(ini, SEC, "compare_min_fraction", GQ_DIM_NONE, GQ_FRACTION, 1e-3,
                              &cfg->sig_frac, err)) ||
        (rc = gq_ini_get_choice(ini, SEC, "crosscheck", 0, cchecks, GQ_SWEEP_CROSSCHECK_WINDOWS, &cfg->crosscheck,
                                err)) ||
        (rc = gq_ini_get_real(ini, SEC, "crosscheck_cycles", GQ_DIM_NONE, GQ_POS, 10.0, &cfg->cc_cycles, err)))
        goto fail;
    cfg->solvers = solver == 0 ? SOLVER_LTI : solver == 1 ? SOLVER_ARKODE : SOLVER_BOTH;
    if (nf == 0 && nl == 0 && nk == 0) {
        nf = 5;
        memcpy(p->seg_f_hz, f_def, sizeof f_def);
        nl = nk = 4;
        memcpy(lev, l_def, sizeof l_def);
        memcpy(p->seg_kind, k_def, sizeof k_def);
    } else if (nf < 2 || nl != nf - 1 || nk != nf - 1) {
        gq_error_set(err, GQ_EINPUT, NULL, 0, "sweep.seg_f_hz",
                     "segments: %d limits in seg_f_hz need %d values in seg_level and seg_kind (got %d and %d)",
                     nf, nf > 1 ? nf - 1 : 1, nl, nk);
        rc = key_error(ini, "seg_f", err);
        goto fail;
    }
    p->nseg = nf - 1;
    for (int s = 0; s < p->nseg; s++) /* displacement in m; acceleration in g */
        p->seg_level[s] = p->seg_kind[s] == GQ_SWEEP_ACCEL ? lev[s] * GQ_G0 : lev[s];
    if ((rc = gq_ini_get_real(ini, SEC, "f_low", GQ_DIM_FREQ, GQ_POS, p->seg_f_hz[0], &p->f_low_hz, err)))
        goto fail;
    if ((rc = gq_sweep_profile_init(p, err))) {
        /* a limit that disagrees with f_low: point at f_low when seg_f is not written */
        if (gq_ini_find(ini, SEC, "f_low") && strstr(err->msg, "f_low") &&
            !gq_ini_find(ini, SEC, "seg_f") && !gq_ini_find(ini, SEC, "seg_f_hz"))
            snprintf(err->key, sizeof err->key, "sweep.f_low");
        key_error(ini, err->key, err);
        goto fail;
    }
    {
        /* run-time limits known from the case: cycles of the base motion,
        ** integral of f dt over the exponential sweep of eq. 21,
        ** (f_end - f_low) 60 / (n_s ln 2); at least one, and at most
        ** GQ_SWEEP_MAX_STEPS integration samples (about 300 x the paper's
        ** 5-100 Hz sweep at 2 oct/min, 16 samples per cycle) */
        double cycles = (p->seg_f_hz[p->nseg] - p->f_low_hz) * 60.0 / (p->n_oct_per_min * log(2.0));
        const char *k = gq_ini_find(ini, SEC, "n_oct_per_min") ? "sweep.n_oct_per_min" : "sweep.seg_f";
        if (!(cycles >= 1.0)) {
            gq_error_set(err, GQ_EINPUT, NULL, 0, k,
                         "the sweep %g-%g Hz at %g oct/min lasts %.3g s, %.3g cycles of the base motion: "
                         "less than one cycle (a sweep of zero length)", p->f_low_hz, p->seg_f_hz[p->nseg],
                         p->n_oct_per_min, p->t_end_s, cycles);
            rc = key_error(ini, k, err);
            goto fail;
        }
        if (cycles * cfg->spc > GQ_SWEEP_MAX_STEPS) {
            gq_error_set(err, GQ_EINPUT, NULL, 0, k,
                         "the sweep %g-%g Hz at %g oct/min needs %.3g integration samples (%.3g cycles x %g "
                         "samples_per_cycle), more than the limit %g", p->f_low_hz, p->seg_f_hz[p->nseg],
                         p->n_oct_per_min, cycles * cfg->spc, cycles, cfg->spc, (double)GQ_SWEEP_MAX_STEPS);
            rc = key_error(ini, k, err);
            goto fail;
        }
    }
    if (cfg->spc < 4.0) {
        gq_error_set(err, GQ_EINPUT, NULL, 0, "sweep.samples_per_cycle", "need at least 4 samples per cycle (got %g)",
                     cfg->spc);
        rc = key_error(ini, "samples_per_cycle", err);
        goto fail;
    }
    if (cfg->running && (cfg->solvers & SOLVER_LTI)) {
        gq_error_set(err, GQ_EINPUT, NULL, 0, "sweep.model",
                     "model = running is time-varying: the LTI fast path does not apply; set solver = arkode");
        rc = key_error(ini, "model", err);
        goto fail;
    }
    return GQ_OK;
fail:
    return rc;
}

static int sweep_configure(gq_ini *ini, const gq_case *c, void **cfgp, gq_error *err)
{
    (void)c;
    *cfgp = NULL;
    sweep_cfg *cfg = gq_calloc(1, sizeof *cfg);
    if (!cfg) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    int rc = gq_sweep_settings_read(ini, cfg, err);
    if (rc) {
        free(cfg);
        return rc;
    }
    *cfgp = cfg;
    return GQ_OK;
}

static void sweep_cfg_free(void *cfg) { free(cfg); }

/* Publish one solver's peaks and counters under sweep.<tag>. */
static int publish_solver(const gq_model *m, const sweep_cfg *cfg, const char *tag, const gq_sweep_out *o,
                          gq_results *res, gq_error *err)
{
    int n = m->ndof, rc = GQ_OK;
    char key[GQ_KEY_LEN];
    gq_names cols = { 0 }, rows = { 0 };
    double *t = malloc((size_t)n * 3 * sizeof *t);
    if (!t) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    for (int q = 0; q < n; q++) {
        t[q * 3 + 0] = o->peak_m[q];
        t[q * 3 + 1] = o->peak_t_s[q];
        t[q * 3 + 2] = gq_sweep_finst(&cfg->prof, o->peak_t_s[q]);
        if (gq_names_add(&rows, "%s", m->coord[q])) rc = GQ_ENOMEM;
    }
    if (gq_names_add(&cols, "peak [m]") || gq_names_add(&cols, "t [s]") || gq_names_add(&cols, "f_inst [Hz]"))
        rc = GQ_ENOMEM;
    if (rc) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        goto done;
    }
    snprintf(key, sizeof key, "sweep.%s.peaks", tag);
    if ((rc = gq_results_put(res, key, "m", "peak relative displacement per coordinate, its time and f_inst", n, 3,
                             t, GQ_NAMES(cols), GQ_NAMES(rows), err)))
        goto done;
    snprintf(key, sizeof key, "sweep.%s.steps", tag);
    if ((rc = gq_results_put_scalar(res, key, "-", (double)o->nsteps, err))) goto done;
    snprintf(key, sizeof key, "sweep.%s.samples", tag);
    if ((rc = gq_results_put_scalar(res, key, "-", (double)o->nsamples, err))) goto done;
    snprintf(key, sizeof key, "sweep.%s.rhs_evals", tag);
    rc = gq_results_put_scalar(res, key, "-", (double)o->nrhs, err);
done:
    free(t);
    gq_names_clear(&cols);
    gq_names_clear(&rows);
    return rc;
}

static double bin_amp(const gq_sweep_out *o, int q, int b)
{
    double lo = fabs(o->bin_min[q + (size_t)b * o->n]), hi = fabs(o->bin_max[q + (size_t)b * o->n]);
    return lo > hi ? lo : hi;
}

/* Curves of the primary solver (o), tagged with its name in the descriptions:
**   sweep.history_sJ    t [s], then "<coord> min [m]", "<coord> max [m]" per bin
**                       for the planets' xi and eta of stage J (figs 13-14)
**   sweep.envelope_sJ   f [Hz] (instantaneous), max |x| per bin, same coordinates
**   sweep.envelope_central  f [Hz], max |x| per bin of the central members' x, y
** and, with the other solver (oa, may be NULL), sweep.solver_envelope_dev:
** f [Hz], max over coordinates of |env_arkode - env_lti| per bin relative to the
** largest lti envelope of that bin. */
static int publish_curves(const gq_model *m, const char *tag, const gq_sweep_out *o, const gq_sweep_out *oa,
                          const gq_sweep_out *oref, int nwin, const double *tw0, const double *tw1,
                          gq_results *res, gq_error *err)
{
    int n = m->ndof, nb = o->nbins, rc = GQ_OK;
    char key[GQ_KEY_LEN], desc[160];
    gq_names cols = { 0 };
    double *t = malloc((size_t)nb * (size_t)(1 + 2 * n) * sizeof *t);
    int *cen = malloc((size_t)n * sizeof *cen);
    if (!t || !cen) goto nomem;
    for (int j = 0; j < m->n_stages; j++) {
        int idx[2 * GQ_MAX_PLANETS], np = gq_transport_planet_coords(m, j, idx);
        if (gq_names_add(&cols, "t [s]")) goto nomem;
        for (int k = 0; k < np; k++)
            if (gq_names_add(&cols, "%s min [m]", m->coord[idx[k]]) ||
                gq_names_add(&cols, "%s max [m]", m->coord[idx[k]]))
                goto nomem;
        int nc = 1 + 2 * np;
        for (int b = 0; b < nb; b++) {
            double *row = t + (size_t)b * nc;
            row[0] = o->bin_t_s[b];
            for (int k = 0; k < np; k++) {
                row[1 + 2 * k] = o->bin_min[idx[k] + (size_t)b * n];
                row[2 + 2 * k] = o->bin_max[idx[k] + (size_t)b * n];
            }
        }
        snprintf(key, sizeof key, "sweep.history_s%d", j + 1);
        snprintf(desc, sizeof desc, "stage %d planets' xi and eta, min and max per output bin (%s)", j + 1, tag);
        if ((rc = gq_results_put(res, key, "m", desc, nb, nc, t, GQ_NAMES(cols), NULL, err))) goto done;
        gq_names_clear(&cols);
        if (gq_names_add(&cols, "f [Hz]")) goto nomem;
        for (int k = 0; k < np; k++)
            if (gq_names_add(&cols, "%s [m]", m->coord[idx[k]])) goto nomem;
        for (int b = 0; b < nb; b++) {
            double *row = t + (size_t)b * (1 + np);
            row[0] = o->bin_f_hz[b];
            for (int k = 0; k < np; k++) row[1 + k] = bin_amp(o, idx[k], b);
        }
        snprintf(key, sizeof key, "sweep.envelope_s%d", j + 1);
        snprintf(desc, sizeof desc, "stage %d planets: max |x| per bin against instantaneous frequency (%s)", j + 1, tag);
        if ((rc = gq_results_put(res, key, "m", desc, nb, 1 + np, t, GQ_NAMES(cols), NULL, err))) goto done;
        gq_names_clear(&cols);
    }
    int nce = 0;
    for (int q = 0; q < n; q++)
        if (m->coord_member[q] != GQ_MEMBER_PLANET && m->coord_dir[q] != 2) cen[nce++] = q;
    if (gq_names_add(&cols, "f [Hz]")) goto nomem;
    for (int k = 0; k < nce; k++)
        if (gq_names_add(&cols, "%s [m]", m->coord[cen[k]])) goto nomem;
    for (int b = 0; b < nb; b++) {
        double *row = t + (size_t)b * (1 + nce);
        row[0] = o->bin_f_hz[b];
        for (int k = 0; k < nce; k++) row[1 + k] = bin_amp(o, cen[k], b);
    }
    snprintf(desc, sizeof desc, "central members' x and y: max |x| per bin against instantaneous frequency (%s)", tag);
    if ((rc = gq_results_put(res, "sweep.envelope_central", "m", desc, nb, 1 + nce, t, GQ_NAMES(cols), NULL, err)))
        goto done;
    gq_names_clear(&cols);
    if (oa) {
        int nrow = 0;
        for (int b = 0; b < nb; b++) {
            double emax = 0.0, dmax = 0.0;
            for (int q = 0; q < n; q++) {
                double el = bin_amp(oref, q, b), ea = bin_amp(oa, q, b);
                emax = el > emax ? el : emax;
                dmax = fabs(ea - el) > dmax ? fabs(ea - el) : dmax;
            }
            int covered = nwin == 0;
            double b0 = (double)b * o->t_end_s / nb, b1 = (double)(b + 1) * o->t_end_s / nb;
            for (int w = 0; w < nwin && !covered; w++) covered = tw0[w] < b1 && tw1[w] >= b0;
            if (!covered) continue; /* a bin the windowed cross-check does not reach */
            t[2 * nrow] = o->bin_f_hz[b];
            t[2 * nrow + 1] = emax > 0.0 ? dmax / emax : 0.0;
            nrow++;
        }
        const char *dc[2] = { "f [Hz]", "ARKODE vs LTI envelope deviation [-]" };
        if ((rc = gq_results_put(res, "sweep.solver_envelope_dev", "-",
                                 nwin ? "max over coordinates of |env_arkode - env_lti| per bin / largest lti envelope "
                                        "of the bin, in the bins the cross-check windows reach"
                                      : "max over coordinates of |env_arkode - env_lti| per bin / largest lti envelope of the bin",
                                 nrow, 2, t, dc, NULL, err)))
            goto done;
    }
    goto done;
nomem:
    rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
done:
    free(t);
    free(cen);
    gq_names_clear(&cols);
    return rc;
}

/* The windows of the cross-check (ascending, disjoint): the start of the
** sweep, [0, cycles / f_inst(0)], and, for every coordinate whose LTI peak
** enters the comparison (peak >= sig_frac * the largest), the resonance
** passage around that peak, t_peak -+ cycles / f_inst(t_peak); overlapping
** windows are merged. tw0, tw1 hold n + 1 entries. Returns the count. */
static int crosscheck_windows(const sweep_cfg *cfg, const gq_sweep_out *ol, double *tw0, double *tw1)
{
    const gq_sweep_profile *p = &cfg->prof;
    const int n = ol->n;
    double pmax = 0.0;
    for (int q = 0; q < n; q++) pmax = ol->peak_m[q] > pmax ? ol->peak_m[q] : pmax;
    int nw = 0;
    tw0[nw] = 0.0;
    tw1[nw++] = cfg->cc_cycles / gq_sweep_finst(p, 0.0);
    for (int q = 0; q < n; q++) {
        if (!(ol->peak_m[q] > 0.0) || ol->peak_m[q] < cfg->sig_frac * pmax) continue;
        double tp = ol->peak_t_s[q], half = cfg->cc_cycles / gq_sweep_finst(p, tp);
        tw0[nw] = tp - half;
        tw1[nw++] = tp + half;
    }
    for (int i = 1; i < nw; i++) /* insertion sort by start (n is tens) */
        for (int j = i; j > 0 && tw0[j] < tw0[j - 1]; j--) {
            double a = tw0[j], b = tw1[j];
            tw0[j] = tw0[j - 1];
            tw1[j] = tw1[j - 1];
            tw0[j - 1] = a;
            tw1[j - 1] = b;
        }
    int m = 0;
    for (int i = 0; i < nw; i++) {
        double a = tw0[i] < 0.0 ? 0.0 : tw0[i], b = tw1[i] > p->t_end_s ? p->t_end_s : tw1[i];
        if (m > 0 && a <= tw1[m - 1]) {
            if (b > tw1[m - 1]) tw1[m - 1] = b;
        } else {
            tw0[m] = a;
            tw1[m++] = b;
        }
    }
    return m;
}

/* The windows actually integrated by ARKODE: sweep.crosscheck_windows
** (t start, t end, f_inst at both [Hz]) and sweep.crosscheck_simulated_s. */
static int publish_windows(const sweep_cfg *cfg, int nwin, const double *tw0, const double *tw1, gq_results *res,
                           gq_error *err)
{
    double *t = malloc((size_t)(nwin > 0 ? nwin : 1) * 4 * sizeof *t), sim = 0.0;
    if (!t) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    for (int w = 0; w < nwin; w++) {
        t[4 * w + 0] = tw0[w];
        t[4 * w + 1] = tw1[w];
        t[4 * w + 2] = gq_sweep_finst(&cfg->prof, tw0[w]);
        t[4 * w + 3] = gq_sweep_finst(&cfg->prof, tw1[w]);
        sim += tw1[w] - tw0[w];
    }
    const char *cols[4] = { "t start [s]", "t end [s]", "f_inst start [Hz]", "f_inst end [Hz]" };
    int rc = gq_results_put(res, "sweep.crosscheck_windows", "s",
                            "windows of the ARKODE cross-check: the start of the sweep and each resonance passage "
                            "whose LTI peak enters the comparison",
                            nwin, 4, t, cols, NULL, err);
    if (!rc) rc = gq_results_put_scalar(res, "sweep.crosscheck_simulated_s", "s", sim, err);
    free(t);
    return rc;
}

/* Input acceleration amplitude per bin (analytic: L, or A |phi'' + i phi'^2|). */
static int publish_input(const sweep_cfg *cfg, gq_results *res, gq_error *err)
{
    const gq_sweep_profile *p = &cfg->prof;
    int nb = cfg->bins;
    double *t = malloc((size_t)nb * 3 * sizeof *t);
    if (!t) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    for (int b = 0; b < nb; b++) {
        double tt = (b + 0.5) * p->t_end_s / nb;
        int s = 0;
        while (s < p->nseg - 1 && tt >= p->seg_t_s[s + 1]) s++;
        double amp;
        if (p->seg_kind[s] == GQ_SWEEP_ACCEL) {
            amp = p->seg_level[s];
        } else { /* |(A sin phi)''| amplitude */
            double w = 2.0 * GQ_PI * gq_sweep_finst(p, tt), h = 1e-6;
            double w2 = 2.0 * GQ_PI * (gq_sweep_finst(p, tt + h) - gq_sweep_finst(p, tt - h)) / (2 * h);
            amp = p->seg_level[s] * sqrt(w2 * w2 + w * w * w * w);
        }
        t[b * 3 + 0] = tt;
        t[b * 3 + 1] = amp / GQ_G0;
        t[b * 3 + 2] = gq_sweep_finst(p, tt);
    }
    const char *cols[3] = { "t [s]", "a amplitude [g]", "f_inst [Hz]" };
    int rc = gq_results_put(res, "sweep.input_envelope", "g", "base acceleration amplitude (eq. 22)", nb, 3, t,
                            cols, NULL, err);
    free(t);
    return rc;
}

/* The paper's literal eq. 22 beside the specified sweep. When the case's
** sweep is the specified one (phase = exponential), the same sweep with
** eq. 22's phase as printed (phi = 2 pi f(t) t, instantaneous frequency up to
** about 400 Hz) is run on the LTI path too, and both are published side by
** side: sweep.sweeps_compared (rows: specified, literal eq. 22; columns: end
** frequency, largest peak, central members' x/y ratio, planets' spread) and
** sweep.sweeps_envelope (t [s]; per bin the largest |x| of the planets and
** of the central members under each sweep). The checks use the specified
** sweep; the literal one shows what the paper's formula excites. */
static int publish_literal(const gq_model *m, const sweep_cfg *cfg, gq_lti *lti, const gq_sweep_out *ospec,
                           gq_results *res, gq_error *err)
{
    int n = m->ndof, rc = GQ_OK;
    gq_sweep_profile lit = cfg->prof;
    lit.phase = GQ_SWEEP_PHASE_PAPER;
    gq_sweep_grid *g = NULL;
    gq_sweep_out *ol = NULL;
    double *amp = malloc((size_t)n * sizeof *amp), *tab = NULL, *env = NULL;
    int *cen = malloc((size_t)n * sizeof *cen), *pla = malloc((size_t)n * sizeof *pla);
    gq_names cols = { 0 }, rows = { 0 };
    if (!amp || !cen || !pla) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
    if ((rc = gq_sweep_profile_init(&lit, err)) || (rc = gq_sweep_grid_build(&lit, cfg->spc, &g, err))) goto done;
    if (!(ol = gq_sweep_out_alloc(n, cfg->bins, lit.t_end_s, err))) { rc = err ? err->code : GQ_ENOMEM; goto done; }
    if ((rc = gq_sweep_run_lti(&lit, g, lti, ol, err))) goto done;
    /* the coordinates of the planets and of the central members */
    int npl = 0, nce = 0;
    for (int j = 0; j < m->n_stages; j++) {
        int idx[2 * GQ_MAX_PLANETS], np = gq_transport_planet_coords(m, j, idx);
        for (int k = 0; k < np; k++) pla[npl++] = idx[k];
    }
    for (int q = 0; q < n; q++) {
        int is_pl = 0;
        for (int k = 0; k < npl; k++) is_pl |= pla[k] == q;
        const char *nm = strchr(m->coord[q], '.');
        nm = nm ? nm + 1 : m->coord[q];
        if (!is_pl && (nm[0] == 'x' || nm[0] == 'y') && nm[1] == '_') cen[nce++] = q;
    }
    tab = malloc(2 * 4 * sizeof *tab);
    env = malloc((size_t)ospec->nbins * 5 * sizeof *env);
    if (!tab || !env) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
    const gq_sweep_out *o2[2] = { ospec, ol };
    const gq_sweep_profile *p2[2] = { &cfg->prof, &lit };
    for (int s = 0; s < 2; s++) {
        double ratio, spread, lateral, pmax = 0.0;
        for (int q = 0; q < n; q++) { amp[q] = o2[s]->peak_m[q]; pmax = amp[q] > pmax ? amp[q] : pmax; }
        gq_results *scratch = gq_results_alloc();
        if (!scratch) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
        rc = gq_transport_central_table(m, cfg->dir, amp, "sweep.tmp_central", "m", scratch, &ratio, err);
        if (!rc) rc = gq_transport_planet_spread(m, amp, "sweep.tmp_spread", "m", scratch, &spread, &lateral, err);
        gq_results_free(scratch);
        if (rc) goto done;
        tab[s * 4 + 0] = gq_sweep_finst(p2[s], p2[s]->t_end_s);
        tab[s * 4 + 1] = pmax;
        tab[s * 4 + 2] = ratio;
        tab[s * 4 + 3] = lateral;
    }
    if (gq_names_add(&rows, "specified (exponential, eq. 21)") || gq_names_add(&rows, "literal eq. 22") ||
        gq_names_add(&cols, "f_inst at the end [Hz]") || gq_names_add(&cols, "largest peak [m]") ||
        gq_names_add(&cols, "central x/y peak ratio [-]") || gq_names_add(&cols, "planets' lateral spread [-]")) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        goto done;
    }
    if ((rc = gq_results_put(res, "sweep.sweeps_compared", "-",
                             "the specified sweep and the paper's literal eq. 22, both on the LTI path", 2, 4, tab,
                             GQ_NAMES(cols), GQ_NAMES(rows), err)))
        goto done;
    gq_names_clear(&cols);
    int nb = ospec->nbins < ol->nbins ? ospec->nbins : ol->nbins;
    for (int b = 0; b < nb; b++) {
        double *row = env + (size_t)b * 5;
        row[0] = ospec->bin_t_s[b];
        for (int s = 0; s < 2; s++) {
            double mp = 0.0, mc = 0.0;
            for (int k = 0; k < npl; k++) { double a = bin_amp(o2[s], pla[k], b); mp = a > mp ? a : mp; }
            for (int k = 0; k < nce; k++) { double a = bin_amp(o2[s], cen[k], b); mc = a > mc ? a : mc; }
            row[1 + 2 * s] = mp;
            row[2 + 2 * s] = mc;
        }
    }
    if (gq_names_add(&cols, "t [s]") || gq_names_add(&cols, "specified planets [m]") ||
        gq_names_add(&cols, "specified central [m]") || gq_names_add(&cols, "literal eq. 22 planets [m]") ||
        gq_names_add(&cols, "literal eq. 22 central [m]")) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        goto done;
    }
    rc = gq_results_put(res, "sweep.sweeps_envelope", "m",
                        "largest |x| per time bin of the planets and of the central members under the specified "
                        "sweep (5-100 Hz) and under eq. 22 as printed (to about 400 Hz)", nb, 5, env,
                        GQ_NAMES(cols), NULL, err);
done:
    gq_names_clear(&cols);
    gq_names_clear(&rows);
    gq_sweep_grid_free(g);
    gq_sweep_out_free(ol);
    free(amp);
    free(cen);
    free(pla);
    free(tab);
    free(env);
    return rc;
}


/* The two claims' quantities (central x/y peak ratio, planets' lateral spread) of a set of peaks. */
static int claims_of(const gq_model *m, int dir, const double *peak, double *ratio, double *lateral, gq_error *err)
{
    gq_results *scratch = gq_results_alloc();
    if (!scratch) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    double spread;
    int rc = gq_transport_central_table(m, dir, peak, "sweep.tmp_central", "m", scratch, ratio, err);
    if (!rc) rc = gq_transport_planet_spread(m, peak, "sweep.tmp_spread", "m", scratch, &spread, lateral, err);
    gq_results_free(scratch);
    return rc;
}

/* Numerical uncertainty of the claims' quantities (sweep.u_num.central_cross_ratio_max,
** sweep.u_num.planet_lateral_spread_max), when the LTI path runs: the sampling grid by step
** halving (the LTI path again at twice the samples per cycle; its difference from the case's
** grid is conservative for the grid's error) and, when ARKODE runs too, the solvers' difference
** on the same stretch (ARKODE against the LTI path over the cross-check windows or the whole
** sweep), in quadrature. */
static int publish_claims_u_num(const gq_model *m, const sweep_cfg *cfg, const gq_sweep_grid *g, gq_lti *lti,
                                const gq_sweep_out *ol, const gq_sweep_out *oa, const gq_sweep_out *oref,
                                gq_results *res, gq_error *err)
{
    (void)g;
    if (!ol || !lti) return GQ_OK;
    int n = m->ndof, rc = GQ_OK;
    gq_sweep_grid *g2 = NULL;
    gq_sweep_out *o2 = NULL;
    double r1, l1, r2, l2, ra = NAN, la = NAN, rl = NAN, ll = NAN;
    if ((rc = claims_of(m, cfg->dir, ol->peak_m, &r1, &l1, err))) return rc;
    /* the claims read the lateral coordinates only (central x/y, planets' xi/eta): the
    ** halved grid's run forms those alone (the same peaks, a third fewer mode products) */
    int *idx = malloc((size_t)n * sizeof *idx), nsel = 0;
    double *pk2 = calloc((size_t)n, sizeof *pk2);
    if (!idx || !pk2) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
    for (int q = 0; q < n; q++)
        if (m->coord_dir[q] != 2) idx[nsel++] = q;
    if ((rc = gq_sweep_grid_build(&cfg->prof, 2.0 * cfg->spc, &g2, err))) goto done;
    o2 = gq_sweep_out_alloc(nsel, cfg->bins, cfg->prof.t_end_s, err);
    if (!o2) { rc = err ? err->code : GQ_ENOMEM; goto done; }
    if ((rc = gq_lti_select(lti, nsel, idx, err))) goto done;
    rc = gq_sweep_run_lti(&cfg->prof, g2, lti, o2, err);
    int rs = gq_lti_select(lti, 0, NULL, err); /* every coordinate again */
    if (rc || (rc = rs)) goto done;
    for (int k = 0; k < nsel; k++) pk2[idx[k]] = o2->peak_m[k];
    if ((rc = claims_of(m, cfg->dir, pk2, &r2, &l2, err))) goto done;
    if (oa && oref) {
        if ((rc = claims_of(m, cfg->dir, oa->peak_m, &ra, &la, err))) goto done;
        if ((rc = claims_of(m, cfg->dir, oref->peak_m, &rl, &ll, err))) goto done;
    }
    {
        double dr = isfinite(ra) ? ra - rl : 0.0, dl = isfinite(la) ? la - ll : 0.0;
        double ur = sqrt((r2 - r1) * (r2 - r1) + dr * dr), ul = sqrt((l2 - l1) * (l2 - l1) + dl * dl);
        const char *how = oa ? "step halving of the sampling grid (LTI path) and ARKODE against the LTI path, in quadrature"
                             : "step halving of the sampling grid (LTI path)";
        if ((rc = gq_results_put(res, "sweep.u_num.central_cross_ratio_max", "-", how, 1, 1, &ur, NULL, NULL, err)) ||
            (rc = gq_results_put(res, "sweep.u_num.planet_lateral_spread_max", "-", how, 1, 1, &ul, NULL, NULL, err)))
            goto done;
    }
done:
    free(idx);
    free(pk2);
    gq_sweep_out_free(o2);
    gq_sweep_grid_free(g2);
    return rc;
}

static int sweep_run(const gq_case *c, const gq_model *m, const void *cfgv, gq_results *res,
                     gq_error *err)
{
    const sweep_cfg *cfg = cfgv;
    if (!cfg) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "sweep: not configured");
    if (!cfg->requested) /* a case asks for the transport analyses with a [sweep] section */
        return gq_results_put_text(res, "sweep.setup",
                                   "not run: the case has no [sweep] section (an empty one runs the decoded table 7)",
                                   err);
    const int n = m->ndof;
    size_t nn = (size_t)n * (size_t)n;
    int rc = GQ_OK;
    double *K = malloc(nn * sizeof *K), *C = malloc(nn * sizeof *C), *r = malloc((size_t)n * sizeof *r);
    double *amp = malloc((size_t)n * sizeof *amp), *dev = malloc((size_t)n * sizeof *dev);
    gq_lti *lti = NULL;
    gq_sweep_grid *g = NULL;
    gq_sweep_out *ol = NULL, *oa = NULL, *olw = NULL;
    double *tw0 = NULL, *tw1 = NULL;
    int nwin = 0;
    char text[512], dd[256];
    if (!K || !C || !r || !amp || !dev) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        goto done;
    }
    gq_model_stiffness(m, K);
    if ((rc = gq_damping_matrix(&c->damping, n, m->M, K, C, err))) goto done;
    if ((rc = gq_base_influence(c, m, cfg->dir, r, err))) goto done;
    if ((rc = gq_sweep_grid_build(&cfg->prof, cfg->spc, &g, err))) goto done;

    int windows = cfg->solvers == SOLVER_BOTH && !cfg->running && cfg->crosscheck == GQ_SWEEP_CROSSCHECK_WINDOWS;
    if (cfg->solvers & SOLVER_LTI) {
        lti = gq_lti_alloc(n, m->M, K, &c->damping, r, err);
        ol = lti ? gq_sweep_out_alloc(n, cfg->bins, cfg->prof.t_end_s, err) : NULL;
        if (!ol) { rc = err ? err->code : GQ_ENOMEM; goto done; }
        if (windows && (rc = gq_sweep_out_keep_blocks(ol, g->nblocks, err))) goto done;
        if ((rc = gq_sweep_run_lti(&cfg->prof, g, lti, ol, err))) goto done;
        if ((rc = publish_solver(m, cfg, "lti", ol, res, err))) goto done;
    }
    if (cfg->solvers & SOLVER_ARKODE) {
        gq_sweep_sys sys = { n, m->M, C, K, r, cfg->dir, cfg->running, m, c, cfg->rtol, cfg->atol };
        oa = gq_sweep_out_alloc(n, cfg->bins, cfg->prof.t_end_s, err);
        if (!oa) { rc = err ? err->code : GQ_ENOMEM; goto done; }
        if (windows) {
            /* the cross-check over the windows that matter, both solvers from
            ** the LTI path's exact state at each window's start */
            tw0 = malloc((size_t)(n + 1) * sizeof *tw0);
            tw1 = malloc((size_t)(n + 1) * sizeof *tw1);
            olw = gq_sweep_out_alloc(n, cfg->bins, cfg->prof.t_end_s, err);
            if (!tw0 || !tw1 || !olw) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
            nwin = crosscheck_windows(cfg, ol, tw0, tw1);
            if ((rc = gq_sweep_run_windows(&cfg->prof, g, lti, ol, &sys, nwin, tw0, tw1, olw, oa, err))) goto done;
            if ((rc = publish_windows(cfg, nwin, tw0, tw1, res, err))) goto done;
        } else if ((rc = gq_sweep_run_arkode(&cfg->prof, g, &sys, oa, err))) goto done;
        if ((rc = publish_solver(m, cfg, "arkode", oa, res, err))) goto done;
    }
    if (ol && cfg->prof.phase == GQ_SWEEP_PHASE_EXPONENTIAL && (rc = publish_literal(m, cfg, lti, ol, res, err)))
        goto done;
    const gq_sweep_out *prim = ol ? ol : oa;
    /* the comparison's LTI side: over the same windows, or the whole sweep */
    const gq_sweep_out *oref = olw ? olw : ol;
    if ((rc = publish_curves(m, ol ? "LTI fast path" : "ARKODE", prim, ol ? oa : NULL, oref,
                             nwin, tw0, tw1, res, err)))
        goto done;
    if (ol && oa) { /* solver comparison over the coordinates that respond */
        double pmax = 0.0, dmax = 0.0;
        for (int q = 0; q < n; q++) pmax = ol->peak_m[q] > pmax ? ol->peak_m[q] : pmax;
        for (int q = 0; q < n; q++) {
            dev[q] = oref->peak_m[q] > 0.0 ? oa->peak_m[q] / oref->peak_m[q] - 1.0 : 0.0;
            if (ol->peak_m[q] >= cfg->sig_frac * pmax && fabs(dev[q]) > dmax) dmax = fabs(dev[q]);
        }
        if ((rc = gq_results_put_vector(res, "sweep.arkode_vs_lti_peak_rel_dev", "-", n, dev, err)) ||
            (rc = gq_results_put_scalar(res, "sweep.arkode_vs_lti_max_rel_dev", "-", dmax, err)))
            goto done;
    }
    if ((rc = publish_claims_u_num(m, cfg, g, lti, ol, oa, oref, res, err))) goto done;
    double ratio, spread, lateral;
    for (int q = 0; q < n; q++) amp[q] = prim->peak_m[q];
    if ((rc = gq_transport_central_table(m, cfg->dir, amp, "sweep.central_xy", "m", res, &ratio, err)) ||
        (rc = gq_results_put_scalar(res, "sweep.central_cross_ratio_max", "-", ratio, err)) ||
        (rc = gq_transport_planet_spread(m, amp, "sweep.planet_spread", "m", res, &spread, &lateral, err)) ||
        (rc = gq_results_put_scalar(res, "sweep.planet_spread_max", "-", spread, err)) ||
        (rc = gq_results_put_scalar(res, "sweep.planet_lateral_spread_max", "-", lateral, err)))
        goto done;
    double pmax = 0.0;
    for (int q = 0; q < n; q++) pmax = amp[q] > pmax ? amp[q] : pmax;
    if ((rc = gq_results_put_scalar(res, "sweep.peak_max_m", "m", pmax, err)) ||
        (rc = gq_results_put_scalar(res, "sweep.duration_s", "s", cfg->prof.t_end_s, err)) ||
        (rc = gq_results_put_scalar(res, "sweep.f_inst_end_hz", "Hz", gq_sweep_finst(&cfg->prof, cfg->prof.t_end_s), err)) ||
        (rc = gq_results_put_scalar(res, "sweep.grid_steps", "-", (double)g->nsteps, err)) ||
        (rc = publish_input(cfg, res, err)))
        goto done;
    snprintf(text, sizeof text, "%s",
             cfg->prof.phase == GQ_SWEEP_PHASE_PAPER
                 ? "paper: phi = 2 pi f(t) t as printed in eq. 22 (instantaneous frequency f(t)(1 + t n ln2/60))"
                 : "exponential: phi = 2 pi f_l (60/n)/ln2 (2^(n t/60) - 1), instantaneous frequency f(t) of eq. 21");
    if ((rc = gq_results_put_text(res, "sweep.phase", text, err))) goto done;
    if ((rc = gq_results_put_text(res, "sweep.damping", gq_damping_describe(&c->damping, dd, sizeof dd), err)))
        goto done;
    snprintf(text, sizeof text,
             "base excitation in %s, relative coordinates (load -M r a); %s; solver(s): %s%s%s; "
             "%g samples per cycle of f_inst; ARKODE DP5(4) rtol %g atol %g",
             cfg->dir == GQ_DIR_Y ? "y" : "x",
             cfg->running ? "running model (carriers at the input speed, mesh stiffness curves)"
                          : "transmission at rest (fixed mesh stiffness, no gyroscopic terms)",
             ol ? "lti (modal recursion)" : "", ol && oa ? " + " : "", oa ? "arkode" : "", cfg->spc,
             cfg->rtol, cfg->atol);
    if ((rc = gq_results_put_text(res, "sweep.setup", text, err))) goto done;
    if (ol && oa) {
        double sim = 0.0;
        for (int w = 0; w < nwin; w++) sim += tw1[w] - tw0[w];
        if (windows)
            snprintf(text, sizeof text,
                     "windows: ARKODE started from the LTI path's exact state and integrated %d windows "
                     "(the start and each resonance passage whose peak enters the comparison, -+ %g cycles of "
                     "f_inst), %.3g s of the %.5g s sweep; the full-length run is crosscheck = full (gearqual run --nightly)",
                     nwin, cfg->cc_cycles, sim, cfg->prof.t_end_s);
        else
            snprintf(text, sizeof text, "full: ARKODE over the whole %.5g s sweep from rest", cfg->prof.t_end_s);
        rc = gq_results_put_text(res, "sweep.crosscheck", text, err);
    }
done:
    free(K);
    free(C);
    free(r);
    free(amp);
    free(dev);
    gq_lti_free(lti);
    gq_sweep_grid_free(g);
    gq_sweep_out_free(ol);
    gq_sweep_out_free(oa);
    gq_sweep_out_free(olw);
    free(tw0);
    free(tw1);
    return rc;
}

const gq_analysis gq_analysis_sweep = {
    "sweep",
    "Sine-sweep response during transport (A4)",
    sweep_configure,
    sweep_run,
    sweep_cfg_free,
};
