/*
** test_supfit.c -- the admissible support readings (src/analyses/support_fit.c,
** `gearqual fit-supports`) and the per-member reading syntax of
** dynamic_reachable_supports (src/analyses/loadshare_dynamic.c):
**   - the outward step + bisection search against predicates with a known
**     threshold (every step, both directions, the limit) and a gap;
**   - the case rewrite of a reading equals the reading (the same support
**     matrix), members outside the mask untouched, kbar kept;
**   - on a small independent case (tests/data/suppfit: one Lin & Parker
**     stage with anisotropic bearings) with one frequency as its calibration
**     target, the fitted extreme equals the one found by a scan of every
**     hundredth with the case's struct edited by hand and the modal analysis
**     run directly;
**   - the reading and fit-list syntax: accepted forms, and every rejection
**     names file, line and key;
**   - the command end to end on the small case (the line it writes, the
**     rest of model.ini byte for byte, exit 2 without the key);
**   - the flagship's declared readings are what the search finds (rerunning
**     `gearqual fit-supports --declared` reproduces the line).
*/
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fixtures.h"
#include "gq_analysis.h"
#include "gq_case.h"
#include "gq_check.h"
#include "gq_ini.h"
#include "gq_loadshare.h"
#include "gq_model.h"
#include "gq_results.h"

#define SMALL "tests/data/suppfit"

/* ---------------------------------------------------- the search alone */

typedef struct { int lo, hi, gap_lo, gap_hi, calls; } thr;

/* admissible iff lo <= a <= hi and a is not inside (gap_lo, gap_hi) */
static int thr_pred(void *user, int a, int *adm, char *lost, size_t n, gq_error *err)
{
    (void)err;
    thr *t = user;
    t->calls++;
    *adm = a >= t->lo && a <= t->hi && !(a > t->gap_lo && a < t->gap_hi);
    if (!*adm && lost) snprintf(lost, n, "at %d", a);
    return GQ_OK;
}

START_TEST(test_extreme_threshold)
{
    static const int steps[] = {1, 3, 7, 10, 33, 150};
    static const int T[] = {0, 1, 37, 70, 89, 99, 100};
    gq_error err;
    for (size_t s = 0; s < sizeof steps / sizeof *steps; s++)
        for (size_t i = 0; i < sizeof T / sizeof *T; i++) {
            /* toward 0: admissible down to T */
            thr t = {T[i], 1000, -1, -1, 0};
            gq_ls_supfit_result r;
            ck_assert_int_eq(gq_ls_supfit_extreme(thr_pred, &t, -1, 0, steps[s], &r, &err), GQ_OK);
            ck_assert_int_eq(r.extreme_pct, T[i]);
            ck_assert_int_eq(r.first_out_pct, T[i] == 0 ? -1 : T[i] - 1);
            ck_assert_int_eq(r.n_eval, t.calls);
            ck_assert_int_le(r.n_eval, 100 / steps[s] + 2 + 8);
            if (T[i] > 0) {
                char want[32];
                snprintf(want, sizeof want, "at %d", T[i] - 1);
                ck_assert_str_eq(r.lost, want);
            }
            /* beyond 1: admissible up to 100 + 2 T, limit 250 */
            int U = 100 + 2 * T[i];
            thr u = {-1, U, -1, -1, 0};
            ck_assert_int_eq(gq_ls_supfit_extreme(thr_pred, &u, 1, 250, steps[s], &r, &err), GQ_OK);
            ck_assert_int_eq(r.extreme_pct, U > 250 ? 250 : U);
            ck_assert_int_eq(r.first_out_pct, U >= 250 ? -1 : U + 1);
        }
}
END_TEST

/* A gap wider than the step: the search stops at its near edge (the
** connected interval around the model), never beyond it. Bad arguments are
** refused. */
START_TEST(test_extreme_connected_and_args)
{
    gq_error err;
    gq_ls_supfit_result r;
    thr t = {0, 1000, 40, 60, 0};
    ck_assert_int_eq(gq_ls_supfit_extreme(thr_pred, &t, -1, 0, 5, &r, &err), GQ_OK);
    ck_assert_int_eq(r.extreme_pct, 60);
    ck_assert_int_eq(r.first_out_pct, 59);
    thr u = {-1, 1000, 130, 170, 0};
    ck_assert_int_eq(gq_ls_supfit_extreme(thr_pred, &u, 1, 300, 10, &r, &err), GQ_OK);
    ck_assert_int_eq(r.extreme_pct, 130);
    ck_assert_int_eq(r.first_out_pct, 131);
    ck_assert_int_ne(gq_ls_supfit_extreme(thr_pred, &t, 0, 0, 5, &r, &err), GQ_OK);
    ck_assert_int_ne(gq_ls_supfit_extreme(thr_pred, &t, -1, 120, 5, &r, &err), GQ_OK);
    ck_assert_int_ne(gq_ls_supfit_extreme(thr_pred, &t, 1, 90, 5, &r, &err), GQ_OK);
    ck_assert_int_ne(gq_ls_supfit_extreme(thr_pred, &t, -1, 0, 0, &r, &err), GQ_OK);
}
END_TEST

/* ------------------------------------------------------ the small case */

static gq_case *parse_case(gq_ini *ini)
{
    gq_case *c = NULL;
    gq_error err;
    gq_error_clear(&err);
    ck_assert_msg(gq_case_parse(ini, SMALL, &c, &err) == GQ_OK, "case: %s", err.msg);
    return c;
}

static gq_model *build_model(const gq_case *c)
{
    gq_model *m = NULL;
    gq_error err;
    gq_error_clear(&err);
    ck_assert_msg(gq_model_build(c, &m, &err) == GQ_OK, "model: %s", err.msg);
    return m;
}

/* the member pair of stage 0 by hand: kbar +/- a dk */
static void scale_by_hand(gq_case *c, unsigned members, double a)
{
    double *p[3][2] = {{&c->stage[0].k_sx, &c->stage[0].k_sy}, {&c->stage[0].k_rx, &c->stage[0].k_ry},
                       {&c->stage[0].k_cx, &c->stage[0].k_cy}};
    static const int mem[3] = {GQ_MEMBER_SUN, GQ_MEMBER_RING, GQ_MEMBER_CARRIER};
    for (int i = 0; i < 3; i++) {
        if (members && !(members & GQ_LS_ANISO_BIT(mem[i]))) continue;
        double kbar = 0.5 * (*p[i][0] + *p[i][1]), dk = 0.5 * (*p[i][0] - *p[i][1]);
        *p[i][0] = kbar + a * dk;
        *p[i][1] = kbar - a * dk;
    }
}

/* The rewrite of a case by (members, a) gives, as its model reading, the
** support matrix of the reading itself; members outside the mask keep
** their pair; the mean kbar is kept. */
START_TEST(test_apply_ini_is_the_reading)
{
    static const struct { unsigned mask; double a; } rd[] = {
        {0, 0.5}, {0, 1.3}, {GQ_LS_ANISO_BIT(GQ_MEMBER_RING), 0.3}, {GQ_LS_ANISO_BIT(GQ_MEMBER_CARRIER), 1.6},
        {GQ_LS_ANISO_BIT(GQ_MEMBER_SUN), 0.0}};
    gq_ini *ini = gqt_read_ini(SMALL "/model.ini");
    gq_case *c0 = parse_case(ini);
    gq_model *m0 = build_model(c0);
    int n = m0->ndof;
    double *K1 = malloc(sizeof *K1 * n * n), *K2 = malloc(sizeof *K2 * n * n);
    gq_error err;
    for (size_t r = 0; r < sizeof rd / sizeof *rd; r++) {
        gq_ls_supports sup = {1, 0, GQ_LS_SUPPORTS_ISOTROPIC, 0, rd[r].a, rd[r].mask};
        gq_ls_support_matrix(c0, m0, &sup, K1, NULL);
        int pos = 0;
        ck_assert_int_eq(gq_ls_supports_apply_ini(ini, c0, rd[r].mask, rd[r].a, &pos, &err), GQ_OK);
        ck_assert_int_eq(pos, 1);
        gq_case *c = parse_case(ini);
        gq_model *m = build_model(c);
        gq_ls_supports model = {1, 0, GQ_LS_SUPPORTS_MODEL, 0, 1.0, 0};
        gq_ls_support_matrix(c, m, &model, K2, NULL);
        double d = 0, s = 0;
        for (int i = 0; i < n * n; i++) {
            d = fmax(d, fabs(K1[i] - K2[i]));
            s = fmax(s, fabs(K1[i]));
        }
        ck_assert_msg(d <= 1e-12 * s, "reading %zu: support matrices differ by %g (of %g)", r, d, s);
        /* by hand: the same case */
        gq_case h = *c0;
        scale_by_hand(&h, rd[r].mask, rd[r].a);
        ck_assert(fabs(h.stage[0].k_rx - c->stage[0].k_rx) <= 1e-6 && fabs(h.stage[0].k_cy - c->stage[0].k_cy) <= 1e-6 &&
                  fabs(h.stage[0].k_sx - c->stage[0].k_sx) <= 1e-6);
        ck_assert(fabs(c->stage[0].k_rx + c->stage[0].k_ry - c0->stage[0].k_rx - c0->stage[0].k_ry) <= 1e-6);
        if (rd[r].mask == GQ_LS_ANISO_BIT(GQ_MEMBER_RING)) {
            ck_assert(c->stage[0].k_sx == c0->stage[0].k_sx && c->stage[0].k_cy == c0->stage[0].k_cy);
            ck_assert(c->stage[0].k_rx != c0->stage[0].k_rx);
        }
        gq_model_free(m);
        gq_case_free(c);
    }
    /* a = 1 gives the case's own values back, bit for bit; a negative stiffness is flagged */
    int pos = 0;
    ck_assert_int_eq(gq_ls_supports_apply_ini(ini, c0, 0, 1.0, &pos, &err), GQ_OK);
    gq_case *c = parse_case(ini);
    ck_assert(c->stage[0].k_rx == c0->stage[0].k_rx && c->stage[0].k_sy == c0->stage[0].k_sy);
    gq_case_free(c);
    ck_assert_int_eq(gq_ls_supports_apply_ini(ini, c0, GQ_LS_ANISO_BIT(GQ_MEMBER_RING), 2.5, &pos, &err), GQ_OK);
    ck_assert_int_eq(pos, 0);
    free(K1);
    free(K2);
    gq_model_free(m0);
    gq_case_free(c0);
    gq_ini_free(ini);
}
END_TEST

/* The modal frequencies of the case with its struct edited by hand. */
static void freqs_by_hand(const gq_case *c0, unsigned members, double a, double *f, int nf)
{
    gq_case c = *c0;
    scale_by_hand(&c, members, a);
    gq_model *m = build_model(&c);
    const gq_analysis *an = gq_analysis_find("modal");
    void *cfg = NULL;
    gq_error err;
    gq_error_clear(&err);
    gq_ini *empty = gq_ini_alloc("empty.ini");
    if (an->configure) ck_assert_int_eq(an->configure(empty, &c, &cfg, &err), GQ_OK);
    gq_results *res = gq_results_alloc();
    ck_assert_msg(an->run(&c, m, cfg, res, &err) == GQ_OK, "modal: %s", err.msg);
    const gq_value *v = gq_results_get(res, "modal.frequencies_hz");
    ck_assert_ptr_nonnull(v);
    ck_assert_int_ge(v->nrow * v->ncol, nf);
    for (int i = 0; i < nf; i++) f[i] = v->data[i];
    if (an->cfg_free) an->cfg_free(cfg);
    gq_results_free(res);
    gq_ini_free(empty);
    gq_model_free(m);
}

/* One frequency of the small case as its calibration target (role =
** calibration, rel_tol a fraction of how far the member's anisotropy moves
** it): the fitted extreme is the first hundredth, scanned from 1 outward by
** hand, at which the frequency leaves its tolerance, minus one. */
START_TEST(test_fit_small_case)
{
    gq_ini *ini = gqt_read_ini(SMALL "/model.ini");
    gq_case *c0 = parse_case(ini);
    enum { NF = 12 };
    static const unsigned fam[2] = {GQ_LS_ANISO_BIT(GQ_MEMBER_RING), 0};
    for (int fi = 0; fi < 2; fi++) {
        double f1[NF], f0[NF];
        freqs_by_hand(c0, fam[fi], 1.0, f1, NF);
        freqs_by_hand(c0, fam[fi], 0.0, f0, NF);
        int row = 0;
        double best = 0;
        for (int i = 0; i < NF; i++)
            if (f1[i] > 1 && fabs(f0[i] - f1[i]) / f1[i] > best) { best = fabs(f0[i] - f1[i]) / f1[i]; row = i; }
        ck_assert_msg(best > 1e-3, "the member's anisotropy must move a frequency (%g)", best);
        double tol = 0.37 * best;
        gq_ini *xi = gq_ini_alloc("mem_expected.ini");
        char v[64], rw[16], tl[32];
        snprintf(v, sizeof v, "%.12g", f1[row]);
        snprintf(rw, sizeof rw, "%d", row + 1);
        snprintf(tl, sizeof tl, "%.6g", tol);
        gq_error err;
        gq_error_clear(&err);
        const char *kv[][2] = {{"kind", "scalar"}, {"quantity", "modal.frequencies_hz"}, {"row", rw}, {"value", v},
                               {"rel_tol", tl}, {"role", "calibration"}, {"source", "this model at its own supports"}};
        for (size_t i = 0; i < sizeof kv / sizeof *kv; i++)
            ck_assert_int_eq(gq_ini_add(xi, "f_target", kv[i][0], kv[i][1], (int)i + 1, &err), GQ_OK);
        gq_expected *x = NULL;
        ck_assert_msg(gq_expected_parse(xi, &x, &err) == GQ_OK, "expected: %s", err.msg);
        gq_ls_supfit *f = NULL;
        ck_assert_msg(gq_ls_supfit_alloc(ini, SMALL, x, &f, &err) == GQ_OK, "alloc: %s", err.msg);
        ck_assert_int_eq(gq_ls_supfit_n_targets(f), 1);
        ck_assert_str_eq(gq_ls_supfit_target(f, 0), "f_target");
        gq_ls_supfit_result r;
        ck_assert_msg(gq_ls_supfit_family(f, fam[fi], -1, 0, GQ_LS_SUPFIT_STEP_PCT, &r, &err) == GQ_OK, "%s", err.msg);
        /* the scan by hand */
        int want_out = -1;
        for (int a = 99; a >= 0 && want_out < 0; a--) {
            double fa[NF];
            freqs_by_hand(c0, fam[fi], a / 100.0, fa, NF);
            if (fabs(fa[row] - f1[row]) / f1[row] > tol) want_out = a;
        }
        ck_assert_msg(want_out > 0 && want_out < 99, "the tolerance must be left inside (0, 1): %d", want_out);
        ck_assert_msg(r.first_out_pct == want_out && r.extreme_pct == want_out + 1,
                      "family %u: fitted [%d, first out %d], by hand first out %d", fam[fi], r.extreme_pct,
                      r.first_out_pct, want_out);
        ck_assert_str_eq(r.lost, "f_target");
        /* and the evaluation says the same at both ends; the ini is the case's again after it */
        int adm = -1;
        ck_assert_int_eq(gq_ls_supfit_eval(f, fam[fi], r.extreme_pct / 100.0, &adm, NULL, 0, &err), GQ_OK);
        ck_assert_int_eq(adm, 1);
        ck_assert_int_eq(gq_ls_supfit_eval(f, fam[fi], r.first_out_pct / 100.0, &adm, NULL, 0, &err), GQ_OK);
        ck_assert_int_eq(adm, 0);
        gq_case *cb = parse_case(ini);
        ck_assert(cb->stage[0].k_rx == c0->stage[0].k_rx && cb->stage[0].k_cx == c0->stage[0].k_cx);
        gq_case_free(cb);
        gq_ls_supfit_free(f);
        gq_expected_free(x);
        gq_ini_free(xi);
    }
    gq_case_free(c0);
    gq_ini_free(ini);
}
END_TEST

/* A case that passes no calibration check has no admissible support: refused. */
START_TEST(test_fit_needs_a_target)
{
    gq_ini *ini = gqt_read_ini(SMALL "/model.ini");
    gq_ini *xi = gq_ini_alloc("mem_expected.ini");
    gq_error err;
    const char *kv[][2] = {{"kind", "scalar"}, {"quantity", "modal.frequencies_hz"}, {"row", "1"}, {"value", "1"},
                           {"rel_tol", "0.01"}, {"role", "calibration"}, {"source", "wrong on purpose"}};
    for (size_t i = 0; i < sizeof kv / sizeof *kv; i++) gq_ini_add(xi, "f_wrong", kv[i][0], kv[i][1], (int)i + 1, &err);
    gq_expected *x = NULL;
    ck_assert_int_eq(gq_expected_parse(xi, &x, &err), GQ_OK);
    gq_ls_supfit *f = NULL;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_ls_supfit_alloc(ini, SMALL, x, &f, &err), GQ_EINPUT);
    ck_assert_ptr_null(f);
    gq_expected_free(x);
    gq_ini_free(xi);
    gq_ini_free(ini);
}
END_TEST

/* ------------------------------------------------------------- syntax */

static int parse_with(const char *key, const char *value, gq_ls_dynamic_cfg *cfg, gq_error *err, int *line)
{
    gq_ini *ini = gqt_read_ini(SMALL "/model.ini");
    gq_error_clear(err);
    const gq_ini_entry *e0 = gq_ini_find(ini, "loadshare", "dynamic_reachable_supports");
    ck_assert_ptr_nonnull(e0);
    if (gq_ini_find(ini, "loadshare", key)) ck_assert_int_eq(gq_ini_set(ini, "loadshare", key, value, err), GQ_OK);
    else ck_assert_int_eq(gq_ini_add(ini, "loadshare", key, value, 77, err), GQ_OK);
    const gq_ini_entry *e = gq_ini_find(ini, "loadshare", key);
    *line = e->line;
    gq_case *c = parse_case(ini);
    int rc = gq_ls_dynamic_cfg_parse(ini, c, cfg, err);
    gq_case_free(c);
    gq_ini_free(ini);
    return rc;
}

START_TEST(test_reading_syntax)
{
    gq_ls_dynamic_cfg *cfg = calloc(1, sizeof *cfg);
    gq_error err;
    int line = 0;
    ck_assert_msg(parse_with("dynamic_reachable_supports", "model, ring:0.89, carrier:0.71, anisotropy:1.08", cfg,
                             &err, &line) == GQ_OK, "%s", err.msg);
    ck_assert_int_eq(cfg->n_reach_supports, 4);
    static const char *const keys[4] = {"model", "ring89", "carrier71", "aniso108"};
    static const unsigned masks[4] = {0, GQ_LS_ANISO_BIT(GQ_MEMBER_RING), GQ_LS_ANISO_BIT(GQ_MEMBER_CARRIER), 0};
    static const double as[4] = {1.0, 0.89, 0.71, 1.08};
    for (int r = 0; r < 4; r++) {
        char k[32];
        gq_ls_dyn_reading_key(&cfg->reach_supports[r], k, sizeof k);
        ck_assert_str_eq(k, keys[r]);
        ck_assert_uint_eq(cfg->reach_supports[r].aniso_members, masks[r]);
        ck_assert(fabs(cfg->reach_supports[r].anisotropy - as[r]) < 1e-15);
    }
    char name[160];
    gq_ls_supports_name(&cfg->reach_supports[2], 1, name, sizeof name);
    ck_assert_str_eq(name, "carrier anisotropy 71 %");
    ck_assert_int_eq(parse_with("dynamic_reachable_supports", "model, sun:0, isotropic", cfg, &err, &line), GQ_OK);
    ck_assert_int_eq(cfg->n_reach_supports, 3);
    char k[32];
    gq_ls_dyn_reading_key(&cfg->reach_supports[1], k, sizeof k);
    ck_assert_str_eq(k, "sun00");
    gq_ls_dyn_reading_key(&cfg->reach_supports[2], k, sizeof k);
    ck_assert_str_eq(k, "isotropic");

    static const char *const bad[] = {"anisotropy:1", "carrier:1.00", "carrier:0.715", "ring:-0.5", "pin:0.5",
                                      "anisotropy:5", "anisotropy:0", "ring:3", "ring:0.5, ring:0.50", "anisotropy:x",
                                      "model, ring:0.1, ring:0.2, ring:0.3, ring:0.4", NULL};
    for (int i = 0; bad[i]; i++) {
        int rc = parse_with("dynamic_reachable_supports", bad[i], cfg, &err, &line);
        ck_assert_msg(rc == GQ_EINPUT, "'%s' accepted", bad[i]);
        ck_assert_str_eq(err.key, "loadshare.dynamic_reachable_supports");
        ck_assert_int_eq(err.line, line);
        ck_assert_msg(line > 0 && strstr(err.file, "model.ini"), "'%s': %s:%d", bad[i], err.file, line);
    }

    /* the list of fitted ends */
    ck_assert_int_eq(parse_with("dynamic_reachable_supports_fit", "anisotropy:min, carrier:min", cfg, &err, &line),
                     GQ_OK);
    ck_assert_int_eq(cfg->n_fit, 2);
    ck_assert_uint_eq(cfg->fit_members[1], GQ_LS_ANISO_BIT(GQ_MEMBER_CARRIER));
    ck_assert_int_eq(cfg->fit_dir[1], -1);
    ck_assert_int_eq(parse_with("dynamic_reachable_supports_fit", "ring:max", cfg, &err, &line), GQ_OK);
    ck_assert_int_eq(cfg->n_fit, 1);
    ck_assert_int_eq(cfg->fit_dir[0], 1);
    static const char *const badfit[] = {"carrier:low", "pin:min", "ring", "ring:min, ring:min",
                                         "sun:min, ring:min, carrier:min, anisotropy:min", NULL};
    for (int i = 0; badfit[i]; i++) {
        int rc = parse_with("dynamic_reachable_supports_fit", badfit[i], cfg, &err, &line);
        ck_assert_msg(rc == GQ_EINPUT, "'%s' accepted", badfit[i]);
        ck_assert_str_eq(err.key, "loadshare.dynamic_reachable_supports_fit");
        ck_assert_int_eq(err.line, 77);
    }
    free(cfg);
}
END_TEST


/* The command end to end on the small case (its model.ini and an
** expected.ini on disk): exit 0, FILE is model.ini byte for byte but the
** dynamic_reachable_supports line, whose value is the model plus the ends of
** the default fit list as the search finds them, and FILE parses; a case
** without that key is refused (exit 2) and FILE is not written. */
int gq_cmd_fit_supports(int argc, char **argv);

START_TEST(test_cli_small_case)
{
    char dir[] = "/tmp/gq_supfit_XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    char mp[256], xp[256], op[256];
    snprintf(mp, sizeof mp, "%s/model.ini", dir);
    snprintf(xp, sizeof xp, "%s/expected.ini", dir);
    snprintf(op, sizeof op, "%s/fitted.ini", dir);
    size_t n = 0;
    char *text = gqt_slurp_must(SMALL "/model.ini", &n);
    FILE *fo = fopen(mp, "w");
    ck_assert_ptr_nonnull(fo);
    fputs(text, fo);
    fclose(fo);
    gq_ini *ini = gqt_read_ini(SMALL "/model.ini");
    gq_case *c0 = parse_case(ini);
    double f1[12], f0[12];
    freqs_by_hand(c0, 0, 1.0, f1, 12);
    freqs_by_hand(c0, 0, 0.0, f0, 12);
    int row = 0;
    double best = 0;
    for (int i = 0; i < 12; i++)
        if (f1[i] > 1 && fabs(f0[i] - f1[i]) / f1[i] > best) { best = fabs(f0[i] - f1[i]) / f1[i]; row = i; }
    fo = fopen(xp, "w");
    ck_assert_ptr_nonnull(fo);
    fprintf(fo, "[f_target]\nkind = scalar\nquantity = modal.frequencies_hz\nrow = %d\nvalue = %.12g\nrel_tol = %.6g\n"
                "role = calibration\nsource = this model at its own supports\n", row + 1, f1[row], 0.37 * best);
    fclose(fo);
    char *av[] = {"fit-supports", dir, "-o", op, NULL};
    ck_assert_int_eq(gq_cmd_fit_supports(4, av), 0);
    /* what the search finds, directly */
    gq_ini *xi = gqt_read_ini(xp);
    gq_error err;
    gq_expected *x = NULL;
    ck_assert_int_eq(gq_expected_parse(xi, &x, &err), GQ_OK);
    gq_ini *ini2 = gqt_read_ini(mp);
    gq_ls_supfit *f = NULL;
    ck_assert_int_eq(gq_ls_supfit_alloc(ini2, dir, x, &f, &err), GQ_OK);
    gq_ls_supfit_result lo, hi;
    ck_assert_int_eq(gq_ls_supfit_family(f, 0, -1, 0, GQ_LS_SUPFIT_STEP_PCT, &lo, &err), GQ_OK);
    ck_assert_int_eq(gq_ls_supfit_family(f, 0, 1, GQ_LS_SUPFIT_MAX_PCT, GQ_LS_SUPFIT_STEP_PCT, &hi, &err), GQ_OK);
    ck_assert_msg(lo.extreme_pct < 100 && hi.extreme_pct > 100, "the target must admit a range: [%d, %d]",
                  lo.extreme_pct, hi.extreme_pct);
    char want[128];
    if (lo.extreme_pct == 0) snprintf(want, sizeof want, "model, isotropic, anisotropy:%.2f", hi.extreme_pct / 100.0);
    else snprintf(want, sizeof want, "model, anisotropy:%.2f, anisotropy:%.2f", lo.extreme_pct / 100.0,
                  hi.extreme_pct / 100.0);
    gq_ini *back = gqt_read_ini(op);
    const gq_ini_entry *e = gq_ini_find(back, "loadshare", "dynamic_reachable_supports");
    ck_assert_ptr_nonnull(e);
    ck_assert_str_eq(e->value, want);
    /* every other line as it was */
    size_t m = 0;
    char *out = gqt_slurp_must(op, &m);
    const char *a = text, *b = out;
    int diff_lines = 0;
    while (*a || *b) {
        const char *ea = strchr(a, '\n'), *eb = strchr(b, '\n');
        size_t la = ea ? (size_t)(ea - a) : strlen(a), lb = eb ? (size_t)(eb - b) : strlen(b);
        if (la != lb || memcmp(a, b, la) != 0) {
            diff_lines++;
            ck_assert(strncmp(b, "dynamic_reachable_supports = ", 29) == 0);
            ck_assert_ptr_nonnull(strstr(b, "[fitted by gearqual fit-supports]"));
        }
        a += la + (ea ? 1 : 0);
        b += lb + (eb ? 1 : 0);
    }
    ck_assert_int_eq(diff_lines, 1);
    /* no key to rewrite: exit 2, nothing written */
    char *cut = strstr(text, "dynamic_reachable_supports");
    ck_assert_ptr_nonnull(cut);
    *cut = 0;
    fo = fopen(mp, "w");
    fputs(text, fo);
    fclose(fo);
    remove(op);
    ck_assert_int_eq(gq_cmd_fit_supports(4, av), 2);
    FILE *none = fopen(op, "r");
    ck_assert_ptr_null(none);
    remove(mp);
    remove(xp);
    rmdir(dir);
    free(out);
    free(text);
    gq_ini_free(back);
    gq_ls_supfit_free(f);
    gq_ini_free(ini2);
    gq_expected_free(x);
    gq_ini_free(xi);
    gq_case_free(c0);
    gq_ini_free(ini);
}
END_TEST

/* ------------------------------------------------------- the flagship */

/* The flagship's declared support readings are what the search finds:
** rerunning `gearqual fit-supports --declared` reproduces model.ini's
** dynamic_reachable_supports (each end of dynamic_reachable_supports_fit, in
** order, as the further readings), like the digest guard of u_input.ini. */
START_TEST(test_flagship_readings_are_fitted)
{
    const char *dir = "reference/xiao2018";
    gq_ini *ini = gqt_read_ini("reference/xiao2018/model.ini");
    gq_ini *xi = gqt_read_ini("reference/xiao2018/expected.ini");
    gq_error err;
    gq_error_clear(&err);
    gq_expected *x = NULL;
    ck_assert_int_eq(gq_expected_parse(xi, &x, &err), GQ_OK);
    gq_case *c = NULL;
    ck_assert_int_eq(gq_case_parse(ini, dir, &c, &err), GQ_OK);
    gq_ls_dynamic_cfg *cfg = calloc(1, sizeof *cfg);
    ck_assert_msg(gq_ls_dynamic_cfg_parse(ini, c, cfg, &err) == GQ_OK, "%s", err.msg);
    ck_assert_ptr_nonnull(gq_ini_find(ini, "loadshare", "dynamic_reachable_supports_fit"));
    gq_ls_supfit *f = NULL;
    ck_assert_msg(gq_ls_supfit_alloc(ini, dir, x, &f, &err) == GQ_OK, "%s", err.msg);
    ck_assert_int_gt(gq_ls_supfit_n_targets(f), 0);
    int r = 1;
    for (int i = 0; i < cfg->n_fit; i++) {
        gq_ls_supfit_result q;
        ck_assert_msg(gq_ls_supfit_family(f, cfg->fit_members[i], cfg->fit_dir[i],
                                          cfg->fit_dir[i] > 0 ? GQ_LS_SUPFIT_MAX_PCT : 0, GQ_LS_SUPFIT_STEP_PCT, &q,
                                          &err) == GQ_OK, "%s", err.msg);
        if (q.extreme_pct == 100) continue;   /* the family admits no change: no reading */
        ck_assert_msg(r < cfg->n_reach_supports, "model.ini declares fewer readings than the fit finds");
        const gq_ls_supports *s = &cfg->reach_supports[r++];
        ck_assert_msg(s->reading == GQ_LS_SUPPORTS_ISOTROPIC && s->aniso_members == cfg->fit_members[i] &&
                          fabs(s->anisotropy - q.extreme_pct / 100.0) < 1e-12,
                      "fit end %d: model.ini declares %s %.2f, the search finds %.2f (first out %.2f: %s); "
                      "rerun gearqual fit-supports", i, gq_ls_supfit_member_word(s->aniso_members), s->anisotropy,
                      q.extreme_pct / 100.0, q.first_out_pct / 100.0, q.lost);
    }
    ck_assert_int_eq(r, cfg->n_reach_supports);
    /* the ini is the case's own again */
    gq_case *cb = NULL;
    ck_assert_int_eq(gq_case_parse(ini, dir, &cb, &err), GQ_OK);
    for (int j = 0; j < c->n_stages; j++)
        ck_assert(cb->stage[j].k_cx == c->stage[j].k_cx && cb->stage[j].k_ry == c->stage[j].k_ry);
    gq_case_free(cb);
    gq_ls_supfit_free(f);
    free(cfg);
    gq_case_free(c);
    gq_expected_free(x);
    gq_ini_free(xi);
    gq_ini_free(ini);
}
END_TEST

Suite *suite_supfit(void)
{
    Suite *s = suite_create("supfit");
    TCase *tc = tcase_create("search");
    tcase_add_test(tc, test_extreme_threshold);
    tcase_add_test(tc, test_extreme_connected_and_args);
    suite_add_tcase(s, tc);
    tc = tcase_create("case");
    tcase_add_test(tc, test_apply_ini_is_the_reading);
    tcase_add_test(tc, test_fit_small_case);
    tcase_add_test(tc, test_fit_needs_a_target);
    tcase_add_test(tc, test_reading_syntax);
    tcase_add_test(tc, test_cli_small_case);
    tcase_set_timeout(tc, 300);
    suite_add_tcase(s, tc);
    tc = tcase_create("flagship");
    tcase_add_test(tc, test_flagship_readings_are_fitted);
    tcase_set_timeout(tc, 600);
    suite_add_tcase(s, tc);
    return s;
}
