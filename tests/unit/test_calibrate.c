/*
** test_calibrate.c -- model updating (src/analyses/calibrate*.c): eigenvalue
** sensitivities against closed forms, recovery of known parameters on toy
** problems and on a small case with known true parameters
** (tests/data/calib), bounds, repeated-root groups, pairing, the model.ini
** rewrite, the [calibration] parser's errors, the targets' role rule and the
** "calibration" analysis.
*/
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lapacke.h>
#include <omp.h>

#include "fixtures.h"
#include "gq_analysis.h"
#include "gq_calibrate.h"
#include "gq_case.h"
#include "gq_check.h"
#include "gq_modal.h"
#include "gq_model.h"

/* ------------------------------------------------------------ toy models */

/* Grounded chain m1 - m2 - m3 with springs k1 (ground-m1), k2, k3; the
** parameters are p = (k1, k2, k3), masses fixed (1, 2, 3 kg). */
static int chain_eval(void *ctx, const double *p, double *M, double *K, gq_error *err)
{
    (void)ctx;
    (void)err;
    memset(M, 0, 9 * sizeof(double));
    memset(K, 0, 9 * sizeof(double));
    M[0] = 1;
    M[4] = 2;
    M[8] = 3;
    K[0] = p[0] + p[1];
    K[1] = K[3] = -p[1];
    K[4] = p[1] + p[2];
    K[5] = K[7] = -p[2];
    K[8] = p[2];
    return 0;
}

/* Two 1 kg masses, each grounded (k1, k2), coupled by 1e4 N/m; p = (k1, k2).
** Swapping k1 and k2 leaves the spectrum unchanged and changes the shapes. */
static int twin_eval(void *ctx, const double *p, double *M, double *K, gq_error *err)
{
    (void)ctx;
    (void)err;
    M[0] = M[3] = 1;
    M[1] = M[2] = 0;
    K[0] = p[0] + 1e4;
    K[3] = p[1] + 1e4;
    K[1] = K[2] = -1e4;
    return 0;
}

/* One oscillator: p = (k, m). */
static int sdof_eval(void *ctx, const double *p, double *M, double *K, gq_error *err)
{
    (void)ctx;
    (void)err;
    M[0] = p[1];
    K[0] = p[0];
    return 0;
}

/* Two identical uncoupled oscillators (a double root) and a third one:
** p = (k_pair, k_single), masses 1 kg. */
static int pair_eval(void *ctx, const double *p, double *M, double *K, gq_error *err)
{
    (void)ctx;
    (void)err;
    memset(M, 0, 9 * sizeof(double));
    memset(K, 0, 9 * sizeof(double));
    M[0] = M[4] = M[8] = 1;
    K[0] = K[4] = p[0];
    K[8] = p[1];
    return 0;
}

static void set_param(gq_calib_param *q, const char *name, double prior, double lo, double hi, double sig)
{
    memset(q, 0, sizeof *q);
    snprintf(q->name, sizeof q->name, "%s", name);
    q->prior = prior;
    q->lower = lo;
    q->upper = hi;
    q->sigma_ln = sig;
}

static void set_target(gq_calib_target *t, int order, double f)
{
    memset(t, 0, sizeof *t);
    snprintf(t->id, sizeof t->id, "f%d", order + 1);
    t->order = order;
    t->f_hz = f;
    t->rel_scale = 0.01;
    t->group = order;
    t->group_size = 1;
}

static gq_calib_problem problem(int np, const gq_calib_param *par, int n, int nt,
                                const gq_calib_target *t, gq_calib_eval_fn fn)
{
    gq_calib_problem pb;
    memset(&pb, 0, sizeof pb);
    pb.n_par = np;
    pb.par = par;
    pb.ndof = n;
    pb.n_tgt = nt;
    pb.tgt = t;
    pb.prior_weight = 1e-12;
    pb.max_iter = 200;
    pb.tol = 1e-15;
    pb.fd_step = 1e-7;
    pb.eval = fn;
    return pb;
}

/* Frequencies (Hz, ascending) of the chain at p, by LAPACK. */
static void chain_freqs(const double *p, double *f)
{
    double M[9], K[9], w[3];
    chain_eval(NULL, p, M, K, NULL);
    ck_assert_int_eq(LAPACKE_dsygv(LAPACK_COL_MAJOR, 1, 'N', 'U', 3, K, 3, M, 3, w), 0);
    for (int i = 0; i < 3; i++) f[i] = sqrt(w[i]) / (2 * GQ_PI);
}

/* d ln f / d ln k = +1/2 and d ln f / d ln m = -1/2 exactly (f = sqrt(k/m)/2pi). */
START_TEST(sdof_sensitivity_closed_form)
{
    gq_calib_param par[2];
    set_param(&par[0], "k", 4e4, 1e3, 1e6, 1.0);
    set_param(&par[1], "m", 1.0, 0.1, 10, 1.0);
    gq_calib_target t;
    set_target(&t, 0, sqrt(4e4) / (2 * GQ_PI)); /* already at the prior */
    gq_calib_problem pb = problem(2, par, 1, 1, &t, sdof_eval);
    pb.max_iter = 0;
    gq_calib_result *r = gq_calib_result_alloc(2, 1, 1);
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_calibrate_solve(&pb, r, &err), GQ_OK);
    ck_assert_double_eq_tol(r->sens[0], 0.5, 1e-6);
    ck_assert_double_eq_tol(r->sens[1], -0.5, 1e-6);
    ck_assert_double_eq_tol(r->f_hz[0], sqrt(4e4) / (2 * GQ_PI), 1e-9);
    ck_assert_double_eq_tol(r->cost_prior, 0.0, 1e-20);
    gq_calib_result_free(r);
}
END_TEST

/* Recover k = 9e4 N/m of an SDOF (m = 1 kg fixed by a tight bound) from a
** prior of 3e4: f* = sqrt(9e4)/2pi. */
START_TEST(sdof_recovers_stiffness)
{
    gq_calib_param par[2];
    set_param(&par[0], "k", 3e4, 1e3, 1e6, 2.0);
    set_param(&par[1], "m", 1.0, 1.0, 1.0, 1.0);
    gq_calib_target t;
    set_target(&t, 0, sqrt(9e4) / (2 * GQ_PI));
    gq_calib_problem pb = problem(2, par, 1, 1, &t, sdof_eval);
    gq_calib_result *r = gq_calib_result_alloc(2, 1, 1);
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_calibrate_solve(&pb, r, &err), GQ_OK);
    ck_assert_double_eq_tol(r->p[0] / 9e4, 1.0, 1e-8);
    ck_assert_double_eq_tol(r->p[1], 1.0, 1e-15);
    ck_assert_int_eq(r->at_bound[1], -1); /* lower == upper: on its bound */
    ck_assert_double_eq_tol(r->f_prior_hz[0], sqrt(3e4) / (2 * GQ_PI), 1e-9);
    ck_assert_double_eq_tol(r->max_rel_err, 0.0, 1e-8);
    gq_calib_result_free(r);
}
END_TEST

/* Three springs of a chain from its three frequencies, priors 20-30 % off. */
START_TEST(chain_recovers_three_springs)
{
    const double truth[3] = { 1e4, 2e4, 3e4 };
    double f[3];
    chain_freqs(truth, f);
    gq_calib_param par[3];
    set_param(&par[0], "k1", 1.3e4, 1e3, 1e6, 1.0);
    set_param(&par[1], "k2", 1.6e4, 1e3, 1e6, 1.0);
    set_param(&par[2], "k3", 3.6e4, 1e3, 1e6, 1.0);
    gq_calib_target t[3];
    for (int k = 0; k < 3; k++) set_target(&t[k], k, f[k]);
    gq_calib_problem pb = problem(3, par, 3, 3, t, chain_eval);
    gq_calib_result *r = gq_calib_result_alloc(3, 3, 3);
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_calibrate_solve(&pb, r, &err), GQ_OK);
    for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(r->p[i] / truth[i], 1.0, 1e-6);
    ck_assert(r->converged);
    ck_assert(r->cost < 1e-10);
    ck_assert(r->cost_prior > 1.0);
    /* sensitivities sum to 1/2 per mode (f is homogeneous of degree 1/2 in k) */
    for (int k = 0; k < 3; k++) {
        double s = 0;
        for (int i = 0; i < 3; i++) s += r->sens[k * 3 + i];
        ck_assert_double_eq_tol(s, 0.5, 1e-6);
    }
    gq_calib_result_free(r);
}
END_TEST

/* Frequencies alone cannot tell (k1, k2) from (k2, k1): from a start with
** k1 > k2 they give the swapped set; the first mode's shape as a (1 - MAC)
** residual (shape_weight) gives the true one. Fails if the shape residual or
** its modal-expansion derivative is wrong (LM would not cross k1 = k2). */
START_TEST(shape_residual_resolves_swap)
{
    const double truth[2] = { 1e4, 4e4 };
    double M[4], K[4], w[2];
    twin_eval(NULL, truth, M, K, NULL);
    ck_assert_int_eq(LAPACKE_dsygv(LAPACK_COL_MAJOR, 1, 'V', 'U', 2, K, 2, M, 2, w), 0);
    double shape[2] = { K[0], K[1] }; /* first mode of the truth */
    gq_calib_param par[2];
    set_param(&par[0], "k1", 2.2e4, 1e3, 1e6, 1.0);
    set_param(&par[1], "k2", 1.8e4, 1e3, 1e6, 1.0);
    gq_calib_target t[2];
    for (int k = 0; k < 2; k++) set_target(&t[k], k, sqrt(w[k]) / (2 * GQ_PI));
    gq_calib_problem pb = problem(2, par, 2, 2, t, twin_eval);
    gq_calib_result *r = gq_calib_result_alloc(2, 2, 2);
    gq_error err;
    gq_error_clear(&err);
    /* frequencies only: the swapped set */
    ck_assert_int_eq(gq_calibrate_solve(&pb, r, &err), GQ_OK);
    ck_assert_double_eq_tol(r->p[0] / truth[1], 1.0, 1e-5);
    ck_assert_double_eq_tol(r->p[1] / truth[0], 1.0, 1e-5);
    /* with the shape: the true set, MAC 1 */
    t[0].shape = shape;
    t[0].shape_n = 2;
    ck_assert_int_eq(gq_calibrate_solve(&pb, r, &err), GQ_OK);
    ck_assert(r->mac[0] < 0.9); /* measured, not used: still the swapped set */
    pb.shape_weight = 1e6; /* the frequency barrier at k1 = k2 is ~1e2 */
    ck_assert_int_eq(gq_calibrate_solve(&pb, r, &err), GQ_OK);
    ck_assert_double_eq_tol(r->p[0] / truth[0], 1.0, 1e-5);
    ck_assert_double_eq_tol(r->p[1] / truth[1], 1.0, 1e-5);
    ck_assert_double_eq_tol(r->mac[0], 1.0, 1e-9);
    ck_assert(r->cost < 1e-8);
    gq_calib_result_free(r);
}
END_TEST

/* A single target listed just after a target pair must end above the
** computed pair (table 2's 1354/1354/1358 Hz), even when its frequency pulls
** it below: the order residual acts as a constraint (margin 1e-3). The single
** starts below the pair and must cross it without merging into a triple. */
START_TEST(order_next_to_pair_is_kept)
{
    gq_calib_param par[2];
    set_param(&par[0], "k_pair", 4e4, 1e2, 1e6, 1.0);
    set_param(&par[1], "k_single", 3.9e4, 1e2, 1e6, 1.0);
    gq_calib_target t[3];
    double fp = sqrt(4e4) / (2 * GQ_PI);
    set_target(&t[0], 0, fp);
    set_target(&t[1], 1, fp);
    set_target(&t[2], 2, fp * 0.9995); /* listed after the pair, yet a little lower */
    t[0].group = t[1].group = 0;
    t[0].group_size = t[1].group_size = 2;
    gq_calib_problem pb = problem(2, par, 3, 3, t, pair_eval);
    gq_calib_result *r = gq_calib_result_alloc(2, 3, 3);
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_calibrate_solve(&pb, r, &err), GQ_OK);
    ck_assert_int_eq(r->mult_all[0], 2);
    ck_assert_int_eq(r->mult_all[1], 2);
    ck_assert_int_eq(r->mult_all[2], 1);
    ck_assert_int_eq(r->mode[2], 2);
    ck_assert(r->freq_all_hz[2] >= r->freq_all_hz[0] * (1 + 0.99e-3));
    ck_assert(r->max_rel_err < 2e-3); /* the compromise stays near both targets */
    gq_calib_result_free(r);
}
END_TEST

/* A target out of reach: the parameter stops on its bound and says so. */
START_TEST(bound_is_respected)
{
    gq_calib_param par[2];
    set_param(&par[0], "k", 3e4, 1e3, 5e4, 2.0);
    set_param(&par[1], "m", 1.0, 1.0, 1.0, 1.0);
    gq_calib_target t;
    set_target(&t, 0, sqrt(9e4) / (2 * GQ_PI)); /* needs k = 9e4 > upper */
    gq_calib_problem pb = problem(2, par, 1, 1, &t, sdof_eval);
    gq_calib_result *r = gq_calib_result_alloc(2, 1, 1);
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_calibrate_solve(&pb, r, &err), GQ_OK);
    ck_assert_double_eq_tol(r->p[0], 5e4, 1e-6);
    ck_assert_int_eq(r->at_bound[0], 1);
    ck_assert_double_eq_tol(r->max_rel_err, 1.0 - sqrt(5.0 / 9.0), 1e-9);
    gq_calib_result_free(r);
}
END_TEST

/* The prior term alone (a parameter no frequency depends on) keeps it at
** its prior; a strong prior pulls a parameter toward it. */
START_TEST(prior_term)
{
    gq_calib_param par[2];
    set_param(&par[0], "k", 3e4, 1e3, 1e6, 0.1);
    set_param(&par[1], "m", 1.0, 0.5, 2.0, 1.0);
    gq_calib_target t;
    set_target(&t, 0, sqrt(9e4) / (2 * GQ_PI));
    gq_calib_problem pb = problem(2, par, 1, 1, &t, sdof_eval);
    pb.prior_weight = 1.0;
    gq_calib_result *r = gq_calib_result_alloc(2, 1, 1);
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_calibrate_solve(&pb, r, &err), GQ_OK);
    /* closed form of the balance: ln f = (ln k - ln m)/2 + c; residual
    ** r_f = (f/f* - 1)/0.01, prior residuals (ln k - ln k0)/0.1 and (ln m)/1:
    ** the solution lies strictly between prior and target */
    ck_assert(r->p[0] > 3e4 && r->p[0] < 9e4);
    ck_assert(r->p[1] < 1.0);
    ck_assert(r->cost < r->cost_prior);
    gq_calib_result_free(r);
}
END_TEST

/* A repeated root: the group mean carries both targets of a listed pair. */
START_TEST(repeated_root_group)
{
    gq_calib_param par[2];
    set_param(&par[0], "k_pair", 1e4, 1e2, 1e6, 1.0);
    set_param(&par[1], "k_single", 5e4, 1e2, 1e6, 1.0);
    gq_calib_target t[3];
    double fp = sqrt(4e4) / (2 * GQ_PI), fs = sqrt(2e4) / (2 * GQ_PI);
    set_target(&t[0], 0, fs);
    set_target(&t[1], 1, fp);
    set_target(&t[2], 2, fp);
    t[1].group = t[2].group = 1;
    t[1].group_size = t[2].group_size = 2;
    gq_calib_problem pb = problem(2, par, 3, 3, t, pair_eval);
    gq_calib_result *r = gq_calib_result_alloc(2, 3, 3);
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_calibrate_solve(&pb, r, &err), GQ_OK);
    /* at the prior the computed pair lies BELOW the single: group-preserving
    ** pairing still gives the pair targets to the computed pair */
    ck_assert_int_eq(r->mode_prior[0], 2);
    ck_assert_int_eq(r->mode_prior[1], 0);
    ck_assert_int_eq(r->mode_prior[2], 1);
    ck_assert_double_eq_tol(r->p[0] / 4e4, 1.0, 1e-7);
    ck_assert_double_eq_tol(r->p[1] / 2e4, 1.0, 1e-7);
    ck_assert_int_eq(r->mult_all[1], 2);
    ck_assert_int_eq(r->mult_all[2], 2);
    ck_assert_double_eq_tol(r->sens[1 * 2 + 0], 0.5, 1e-6);
    gq_calib_result_free(r);
}
END_TEST

START_TEST(pairing_rules)
{
    /* computed: pair at 0-1, singles 2 and 3; targets: single, pair, single */
    double f[4] = { 100, 100, 150, 300 };
    gq_calib_target t[4];
    set_target(&t[0], 0, 90);
    set_target(&t[1], 1, 110);
    set_target(&t[2], 2, 110);
    set_target(&t[3], 3, 310);
    t[1].group = t[2].group = 1;
    t[1].group_size = t[2].group_size = 2;
    int mode[4];
    gq_calib_pair(t, 4, 4, f, NULL, 0, mode, NULL);
    ck_assert_int_eq(mode[1], 0);
    ck_assert_int_eq(mode[2], 1);
    ck_assert_int_eq(mode[0], 2);
    ck_assert_int_eq(mode[3], 3);
    /* MAC pairing: a target shape picks the computed mode it resembles */
    double phi[16] = { 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1 };
    double f2[4] = { 10, 20, 30, 40 };
    double shape[4] = { 0, 0.1, 0, 1 };
    gq_calib_target u[1];
    set_target(&u[0], 0, 10);
    u[0].shape = shape;
    u[0].shape_n = 4;
    double mac[1];
    gq_calib_pair(u, 1, 4, f2, phi, 1, mode, mac);
    ck_assert_int_eq(mode[0], 3);
    ck_assert_double_eq_tol(mac[0], 1.0 / 1.01, 1e-12);
    gq_calib_pair(u, 1, 4, f2, phi, 0, mode, mac); /* by order, MAC only measured */
    ck_assert_int_eq(mode[0], 0);
    ck_assert_double_eq_tol(mac[0], 0.0, 1e-12);
}
END_TEST

/* ------------------------------------------------------------ the case */

/* A case's calibration inputs: model.ini and expected.ini of dir, the
** [calibration] spec and its targets, parsed (each step asserted). */
typedef struct calib_fx {
    gq_ini *ini, *xini;
    gq_calib_spec *sp;
    gq_expected *x;
    gq_calib_target *t;
    int nt;
} calib_fx;

static void fx_open(calib_fx *f, const char *dir)
{
    char p[512];
    gq_error err;
    gq_error_clear(&err);
    memset(f, 0, sizeof *f);
    snprintf(p, sizeof p, "%s/model.ini", dir);
    f->ini = gqt_read_ini(p);
    snprintf(p, sizeof p, "%s/expected.ini", dir);
    f->xini = gqt_read_ini(p);
    f->sp = malloc(sizeof *f->sp);
    ck_assert_ptr_nonnull(f->sp);
    ck_assert_int_eq(gq_calib_spec_parse(f->ini, f->sp, &err), GQ_OK);
    ck_assert_int_eq(gq_expected_parse(f->xini, &f->x, &err), GQ_OK);
    ck_assert_int_eq(gq_calib_targets_from_expected(f->x, f->sp, &f->t, &f->nt, &err), GQ_OK);
}

static void fx_close(calib_fx *f)
{
    free(f->t);
    gq_expected_free(f->x);
    free(f->sp);
    gq_ini_free(f->xini);
    gq_ini_free(f->ini);
}

/* A small staged search: restarts, screen_iter, refine, hops, hop_batch, hop_iter, max_iter. */
static void small_search(gq_calib_spec *sp, int restarts, int screen, int refine, int hops, int batch, int hop_iter,
                         int max_iter)
{
    sp->restarts = restarts;
    sp->screen_iter = screen;
    sp->refine = refine;
    sp->hops = hops;
    sp->hop_batch = batch;
    sp->hop_iter = hop_iter;
    sp->max_iter = max_iter;
}

/* tests/data/calib: the model at its true values reproduces its
** expected.ini; calibration from priors 17-25 % off recovers the truth. */
START_TEST(case_recovers_true_parameters)
{
    const char *dir = "tests/data/calib";
    calib_fx fx;
    fx_open(&fx, dir);
    gq_ini *ini = fx.ini;
    gq_calib_spec *sp = fx.sp;
    gq_calib_target *t = fx.t;
    int nt = fx.nt;
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(sp->n, 5);
    ck_assert_int_eq(sp->p[1].nkeys, 2);
    ck_assert_int_eq(sp->p[4].element[0], 2);
    ck_assert_int_eq(nt, 18);

    /* the true model still gives the stored spectrum */
    gq_case *c = NULL;
    ck_assert_int_eq(gq_case_parse(ini, dir, &c, &err), GQ_OK);
    gq_model *m = NULL;
    ck_assert_int_eq(gq_model_build(c, &m, &err), GQ_OK);
    double *K = malloc(sizeof(double) * m->ndof * m->ndof);
    gq_model_stiffness(m, K);
    gq_modal *md = gq_modal_alloc(m->ndof);
    ck_assert_int_eq(gq_modal_solve(m, K, md, &err), GQ_OK);
    for (int k = 0; k < nt; k++)
        ck_assert_msg(fabs(md->freq_hz[k] / t[k].f_hz - 1) < 1e-9, "mode %d: %g vs %g", k + 1,
                      md->freq_hz[k], t[k].f_hz);

    gq_calib_result *r = NULL;
    int rc = gq_calibrate_case(ini, dir, sp, t, nt, NULL, &r, &err);
    ck_assert_msg(rc == GQ_OK, "calibrate: %s", err.msg);
    for (int i = 0; i < sp->n; i++) {
        ck_assert_msg(fabs(sp->p[i].prior / sp->p[i].value - 1) > 0.15, "%s: prior too close", sp->p[i].name);
        ck_assert_msg(fabs(r->p[i] / sp->p[i].value - 1) < 1e-5, "%s: %g, true %g", sp->p[i].name,
                      r->p[i], sp->p[i].value);
    }
    ck_assert(r->max_rel_err < 1e-7);
    ck_assert(r->n_starts == 9);
    /* the private copy worked: the caller's ini still holds the true values */
    double v = 0;
    ck_assert_int_eq(gq_calib_model_value(ini, &sp->p[4], 0, &v, &err), GQ_OK);
    ck_assert_double_eq_tol(v, 4e8, 1e-3);

    gq_calib_result_free(r);
    gq_modal_free(md);
    free(K);
    gq_model_free(m);
    gq_case_free(c);
    fx_close(&fx);
}
END_TEST

START_TEST(rewrite_keeps_text)
{
    const char *text =
        "; head comment\n"
        "[stage.1]\n"
        "k_rp = 5e8   ; mesh, N/m\n"
        "k_sp_planets = 1, 2, 3 ; list\n"
        "k_pr = 7   ; [calibrated; prior 1] old basis\n"
        "other = 9\n"
        "[calibration]\n"
        "targets = t\n"
        "[calibration.a]\n"
        "parameter = stage.1.k_rp\n";
    gq_calib_spec *sp = calloc(1, sizeof *sp);
    sp->present = 1;
    sp->n = 3;
    const char *keys[3] = { "k_rp", "k_sp_planets", "k_pr" };
    int el[3] = { -1, 1, -1 };
    for (int i = 0; i < 3; i++) {
        sp->p[i].nkeys = 1;
        snprintf(sp->p[i].section[0], 64, "stage.1");
        snprintf(sp->p[i].key[0], 64, "%s", keys[i]);
        sp->p[i].element[0] = el[i];
        sp->p[i].prior = 10.0 * (i + 1);
    }
    double p[3] = { 4.5e8, 2.5, 8 };
    char *out = NULL;
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_calib_rewrite_ini(text, sp, p, "done today", &out, &err), GQ_OK);
    ck_assert_msg(strstr(out, "k_rp = 4.5e+08   ; [calibrated; prior 10] mesh, N/m\n") != NULL, "%s", out);
    ck_assert_msg(strstr(out, "k_sp_planets = 1, 2.5, 3   ; [calibrated; prior 1, 20, 3] list\n") != NULL, "%s", out);
    ck_assert_msg(strstr(out, "k_pr = 8   ; [calibrated; prior 30] old basis\n") != NULL, "%s", out);
    ck_assert(strstr(out, "; head comment\n[stage.1]\n") == out);
    ck_assert(strstr(out, "other = 9\n") != NULL);
    ck_assert_msg(strstr(out, "targets = t\nstatus = done today\n[calibration.a]\n") != NULL, "%s", out);
    /* a second rewrite replaces the status line and the tags, adds nothing */
    char *out2 = NULL;
    ck_assert_int_eq(gq_calib_rewrite_ini(out, sp, p, "again", &out2, &err), GQ_OK);
    ck_assert(strstr(out2, "status = again\n") != NULL);
    ck_assert(strstr(out2, "done today") == NULL);
    ck_assert(strstr(out2, "[calibrated; prior 10] mesh, N/m") != NULL);
    ck_assert(strstr(out2, "[calibrated; prior 10] [calibrated") == NULL);
    ck_assert_uint_eq(strlen(out2), strlen(out) - strlen("done today") + strlen("again"));
    /* a key that is not in the text is an error */
    snprintf(sp->p[2].key[0], 64, "k_missing");
    char *out3 = NULL;
    ck_assert_int_eq(gq_calib_rewrite_ini(text, sp, p, "x", &out3, &err), GQ_EINPUT);
    ck_assert(out3 == NULL);
    free(out);
    free(out2);
    free(sp);
}
END_TEST

/* Build an ini in memory from "section|key|value" triples. */
static gq_ini *mini(const char *const *rows, int n)
{
    gq_ini *ini = gq_ini_alloc("mem.ini");
    gq_error err;
    for (int i = 0; i < n; i++) {
        char s[128], k[128], v[256];
        ck_assert_int_eq(sscanf(rows[i], "%127[^|]|%127[^|]|%255[^\n]", s, k, v), 3);
        gq_error_clear(&err);
        gq_ini_add_section(ini, s, i + 1, &err);
        ck_assert_int_eq(gq_ini_add(ini, s, k, v, i + 1, &err), GQ_OK);
    }
    return ini;
}

START_TEST(spec_errors)
{
    gq_error err;
    gq_calib_spec *sp = malloc(sizeof *sp);
    const char *base[] = { "stage.1|k_rp|5e8", "stage.1|k_sx_mm|5", "stage.1|k_sp_planets|1, 2, 3",
                           "calibration|targets|t" };
    struct { const char *rows[6]; int n; const char *key; const char *msg; } cases[] = {
        { { "calibration.a|parameter|stage.1.k_rp", "calibration.a|prior|1", "calibration.a|lower|2",
            "calibration.a|upper|3", "calibration.a|sigma_ln|1" }, 5, "prior", "lower <= prior" },
        { { "calibration.a|parameter|stage.1.k_nope", "calibration.a|prior|1", "calibration.a|lower|0.5",
            "calibration.a|upper|3", "calibration.a|sigma_ln|1" }, 5, "stage.1.k_nope", "no key" },
        { { "calibration.a|parameter|stage.1.k_sx_mm", "calibration.a|prior|1", "calibration.a|lower|0.5",
            "calibration.a|upper|3", "calibration.a|sigma_ln|1" }, 5, "parameter", "SI" },
        { { "calibration.a|parameter|stage.1.k_sp_planets", "calibration.a|prior|1", "calibration.a|lower|0.5",
            "calibration.a|upper|3", "calibration.a|sigma_ln|1" }, 5, "stage.1.k_sp_planets", "a list" },
        { { "calibration.a|parameter|stage.1.k_rp", "calibration.a|prior|1", "calibration.a|lower|0.5",
            "calibration.a|upper|3" }, 4, "calibration.a.sigma_ln", "" },
        { { "calibration.a|parameter|stage.1.k_rp", "calibration.a|prior|1", "calibration.a|lower|0.5",
            "calibration.a|upper|3", "calibration.a|sigma_ln|1", "calibration.b|parameter|stage.1.k_rp" },
          6, "calibration.b", "same key" },
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        const char *rows[16];
        int n = 0;
        for (int i = 0; i < 4; i++) rows[n++] = base[i];
        for (int i = 0; i < cases[c].n; i++) rows[n++] = cases[c].rows[i];
        if (c == 5) { /* b needs its own complete keys to reach the duplicate check */
            static const char *more[] = { "calibration.b|prior|1", "calibration.b|lower|0.5",
                                          "calibration.b|upper|3", "calibration.b|sigma_ln|1" };
            for (int i = 0; i < 4; i++) rows[n++] = more[i];
        }
        gq_ini *ini = mini(rows, n);
        gq_error_clear(&err);
        int rc = gq_calib_spec_parse(ini, sp, &err);
        ck_assert_msg(rc == GQ_EINPUT, "case %zu: rc %d", c, rc);
        ck_assert_msg(strstr(err.key, cases[c].key) != NULL || strstr(err.msg, cases[c].key) != NULL,
                      "case %zu: key '%s' msg '%s'", c, err.key, err.msg);
        ck_assert_msg(strstr(err.msg, cases[c].msg) != NULL, "case %zu: msg '%s'", c, err.msg);
        ck_assert_str_eq(err.file, "mem.ini");
        gq_ini_free(ini);
    }
    /* no [calibration]: not present, no error */
    const char *none[] = { "stage.1|k_rp|5e8" };
    gq_ini *ini = mini(none, 1);
    gq_error_clear(&err);
    ck_assert_int_eq(gq_calib_spec_parse(ini, sp, &err), GQ_OK);
    ck_assert_int_eq(sp->present, 0);
    gq_ini_free(ini);
    free(sp);
}
END_TEST

START_TEST(targets_need_role_calibration)
{
    const char *rows[] = { "f|kind|freqset", "f|source|s", "f|values|1, 2, 3", "f|rel_tol|0.01",
                           "g|kind|scalar", "g|source|s", "g|quantity|modal.frequencies_hz", "g|row|2",
                           "g|value|2", "g|rel_tol|0.01", "g|role|calibration" };
    gq_ini *xini = mini(rows, 11);
    gq_expected *x = NULL;
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_expected_parse(xini, &x, &err), GQ_OK);
    gq_calib_spec *sp = calloc(1, sizeof *sp);
    sp->present = 1;
    snprintf(sp->targets, sizeof sp->targets, "f, g");
    gq_calib_target *t = NULL;
    int nt = -1;
    ck_assert_int_eq(gq_calib_targets_from_expected(x, sp, &t, &nt, &err), GQ_EINPUT);
    ck_assert_msg(strstr(err.msg, "role = prediction") != NULL, "%s", err.msg);
    ck_assert(t == NULL);
    snprintf(sp->targets, sizeof sp->targets, "g");
    ck_assert_int_eq(gq_calib_targets_from_expected(x, sp, &t, &nt, &err), GQ_OK);
    ck_assert_int_eq(nt, 1);
    ck_assert_int_eq(t[0].order, 1);
    free(t);
    snprintf(sp->targets, sizeof sp->targets, "nothere");
    ck_assert_int_eq(gq_calib_targets_from_expected(x, sp, &t, &nt, &err), GQ_EINPUT);
    free(sp);
    gq_expected_free(x);
    gq_ini_free(xini);
}
END_TEST

/* The analysis publishes prior/calibrated/bounds from [calibration] only. */
START_TEST(analysis_publishes_parameters)
{
    const gq_analysis *a = gq_analysis_find("calibration");
    ck_assert_ptr_nonnull(a);
    ck_assert_ptr_nonnull(gq_analysis_find("modal"));
    gq_ini *ini = gqt_read_ini("tests/data/calib/model.ini");
    gq_error err;
    gq_error_clear(&err);
    gq_case *c = NULL;
    ck_assert_int_eq(gq_case_parse(ini, "tests/data/calib", &c, &err), GQ_OK);
    void *cfg = NULL;
    ck_assert_int_eq(a->configure(ini, c, &cfg, &err), GQ_OK);
    gq_results *res = gq_results_alloc();
    ck_assert_int_eq(a->run(c, NULL, cfg, res, &err), GQ_OK);
    const gq_value *v = gq_results_get(res, "calibration.parameters");
    ck_assert_ptr_nonnull(v);
    ck_assert_int_eq(v->nrow, 5);
    ck_assert_int_eq(v->ncol, 8);
    ck_assert_str_eq(v->row_names[0], "m_p");
    ck_assert_double_eq_tol(v->data[0], 0.55, 1e-12); /* prior */
    ck_assert_double_eq_tol(v->data[1], 0.66, 1e-12); /* model value */
    ck_assert_double_eq(gq_results_scalar(res, "calibration.within_bounds", -1), 1.0);
    ck_assert_double_eq(gq_results_scalar(res, "calibration.n_parameters", -1), 5.0);
    const gq_value *tv = gq_results_get(res, "calibration.targets");
    ck_assert_ptr_nonnull(tv);
    ck_assert_str_eq(tv->text, "spectrum");
    gq_results_free(res);
    a->cfg_free(cfg);
    gq_case_free(c);
    gq_ini_free(ini);
}
END_TEST

/* mesh_scale (an additive case key used by reference/xiao2018) multiplies
** the Ishikawa stiffness the model uses, curves and means alike. */
START_TEST(mesh_scale_scales_ishikawa)
{
    double kmean[2], kcurve[2];
    for (int v = 0; v < 2; v++) {
        gq_ini *ini = gqt_read_ini("tests/data/good/two_stage.ini");
        gq_error err;
        gq_error_clear(&err);
        if (v == 1) ck_assert_int_eq(gq_ini_add(ini, "stage.1", "mesh_scale", "0.25", 999, &err), GQ_OK);
        gq_case *c = NULL;
        ck_assert_int_eq(gq_case_parse(ini, "tests/data/good", &c, &err), GQ_OK);
        ck_assert_double_eq(c->stage[0].mesh_scale, v ? 0.25 : 1.0);
        gq_model *m = NULL;
        ck_assert_int_eq(gq_model_build(c, &m, &err), GQ_OK);
        kmean[v] = m->mesh[0].k_mean_N_per_m;
        kcurve[v] = gq_model_mesh_k_at_position(m, 0, 0.3);
        ck_assert(kmean[v] > 0);
        gq_model_free(m);
        gq_case_free(c);
        gq_ini_free(ini);
    }
    ck_assert_double_eq_tol(kmean[1] / kmean[0], 0.25, 1e-12);
    ck_assert_double_eq_tol(kcurve[1] / kcurve[0], 0.25, 1e-12);
}
END_TEST

/* Regression of the committed flagship: the calibrated reference/xiao2018
** reproduces table 2 (its calibration target) within the 2 % of its check,
** with double roots exactly at the paper's six orders and nowhere else, and
** every calibrated parameter lies within its stated bounds. */
START_TEST(flagship_calibrated_state)
{
    const char *dir = "reference/xiao2018";
    calib_fx fx;
    fx_open(&fx, dir);
    gq_ini *ini = fx.ini;
    gq_calib_spec *sp = fx.sp;
    gq_calib_target *t = fx.t;
    int nt = fx.nt;
    gq_error err;
    gq_error_clear(&err);
    ck_assert(sp->n >= 30);
    for (int i = 0; i < sp->n; i++)
        ck_assert_msg(sp->p[i].value >= sp->p[i].lower * (1 - 1e-9) && sp->p[i].value <= sp->p[i].upper * (1 + 1e-9),
                      "%s = %g outside [%g, %g]", sp->p[i].name, sp->p[i].value, sp->p[i].lower, sp->p[i].upper);
    ck_assert_int_eq(nt, 36);
    gq_case *c = NULL;
    ck_assert_int_eq(gq_case_parse(ini, dir, &c, &err), GQ_OK);
    gq_model *m = NULL;
    ck_assert_int_eq(gq_model_build(c, &m, &err), GQ_OK);
    ck_assert_int_eq(m->ndof, 36);
    double *K = malloc(sizeof(double) * 36 * 36);
    gq_model_stiffness(m, K);
    gq_modal *md = gq_modal_alloc(36);
    ck_assert_int_eq(gq_modal_solve(m, K, md, &err), GQ_OK);
    for (int k = 0; k < 36; k++)
        ck_assert_msg(fabs(md->freq_hz[k] / t[k].f_hz - 1) <= 0.02, "order %d: %g Hz vs table 2 %g Hz", k + 1,
                      md->freq_hz[k], t[k].f_hz);
    const int first[6] = { 4, 9, 16, 21, 27, 30 }; /* 0-based: 5/6, 10/11, 17/18, 22/23, 28/29, 31/32 */
    for (int k = 0; k < 36; k++) {
        int in_pair = 0;
        for (int q = 0; q < 6; q++) in_pair |= (k == first[q] || k == first[q] + 1);
        ck_assert_msg(md->multiplicity[k] == (in_pair ? 2 : 1), "order %d: multiplicity %d", k + 1,
                      md->multiplicity[k]);
    }
    gq_modal_free(md);
    free(K);
    gq_model_free(m);
    gq_case_free(c);
    fx_close(&fx);
}
END_TEST

/* Posterior of an SDOF at its optimum, closed form: r = (f - f*)/(f* s) with
** f = sqrt(k/m)/2pi gives d r/d ln k = 1/(2s), d r/d ln m = -1/(2s); H = a
** [[1, -1], [-1, 1]] + diag(1/sk^2, 1/sm^2), a = 1/(4 s^2); the data's one
** singular value is sqrt(sk^2 + sm^2)/(2s) along (sk, -sm), the other 0. */
START_TEST(posterior_sdof_closed_form)
{
    gq_calib_param par[2];
    const double sk = 0.8, sm = 0.3, s = 0.01;
    set_param(&par[0], "k", 4e4, 1e3, 1e6, sk);
    set_param(&par[1], "m", 1.0, 0.1, 10, sm);
    gq_calib_target t;
    set_target(&t, 0, sqrt(4e4) / (2 * GQ_PI));
    t.rel_scale = s;
    gq_calib_problem pb = problem(2, par, 1, 1, &t, sdof_eval);
    pb.max_iter = 0;
    gq_calib_result *r = gq_calib_result_alloc(2, 1, 1);
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_calibrate_solve(&pb, r, &err), GQ_OK);
    double C[4], sv[2], V[4];
    ck_assert_int_eq(gq_calib_posterior(r, par, 1.0, C, sv, V, &err), GQ_OK);
    double a = 1.0 / (4 * s * s);
    double h11 = a + 1 / (sk * sk), h22 = a + 1 / (sm * sm), h12 = -a, det = h11 * h22 - h12 * h12;
    ck_assert_double_eq_tol(C[0] / (h22 / det), 1.0, 1e-6);
    ck_assert_double_eq_tol(C[3] / (h11 / det), 1.0, 1e-6);
    ck_assert_double_eq_tol(C[1] / (-h12 / det), 1.0, 1e-6);
    ck_assert_double_eq_tol(C[1], C[2], 1e-15);
    ck_assert_double_eq_tol(sv[0] / (sqrt(sk * sk + sm * sm) / (2 * s)), 1.0, 1e-6);
    ck_assert(fabs(sv[1]) < 1e-6 * sv[0]);
    double nv = sqrt(sk * sk + sm * sm);
    ck_assert_double_eq_tol(fabs(V[0 * 2 + 0]), sk / nv, 1e-6);
    ck_assert_double_eq_tol(fabs(V[1 * 2 + 0]), sm / nv, 1e-6);
    ck_assert(V[0] * V[2] < 0); /* opposite signs: (sk, -sm) */
    /* the prior weight enters as prior_w / sigma^2 */
    double C2[4];
    ck_assert_int_eq(gq_calib_posterior(r, par, 4.0, C2, sv, V, &err), GQ_OK);
    h11 = a + 4 / (sk * sk);
    h22 = a + 4 / (sm * sm);
    det = h11 * h22 - h12 * h12;
    ck_assert_double_eq_tol(C2[0] / (h22 / det), 1.0, 1e-6);
    gq_calib_result_free(r);
}
END_TEST

typedef struct stop_ctx { int calls, stop_at; char last[32]; } stop_ctx;
static int stop_cb(void *ctx, const gq_calib_progress *pr)
{
    stop_ctx *s = ctx;
    s->calls++;
    snprintf(s->last, sizeof s->last, "%s", pr->stage);
    ck_assert(pr->i >= 1 && pr->i <= pr->n);
    ck_assert(pr->best_cost <= pr->cost || isnan(pr->cost));
    return s->stop_at > 0 && s->calls >= s->stop_at;
}

/* The staged global search on tests/data/calib: the same result with one
** and with two threads (each start depends on its start point only), every
** stage reported, and a stop request honoured after the starts in progress. */
START_TEST(search_deterministic_and_stoppable)
{
    const char *dir = "tests/data/calib";
    calib_fx fx;
    fx_open(&fx, dir);
    gq_ini *ini = fx.ini;
    gq_calib_spec *sp = fx.sp;
    gq_calib_target *t = fx.t;
    int nt = fx.nt;
    gq_error err;
    gq_error_clear(&err);
    small_search(sp, 3, 3, 2, 2, 2, 5, 30);
    gq_calib_result *r1 = NULL, *r2 = NULL, *r3 = NULL;
    stop_ctx s1 = { 0, 0, "" }, s3 = { 0, 1, "" };
    omp_set_num_threads(1);
    ck_assert_int_eq(gq_calibrate_case_search(ini, dir, sp, t, nt, NULL, stop_cb, &s1, &r1, &err), GQ_OK);
    omp_set_num_threads(2);
    ck_assert_int_eq(gq_calibrate_case_search(ini, dir, sp, t, nt, NULL, NULL, NULL, &r2, &err), GQ_OK);
    for (int i = 0; i < sp->n; i++) ck_assert(r1->p[i] == r2->p[i]);
    ck_assert(r1->cost == r2->cost);
    ck_assert_int_eq(r1->n_starts, r2->n_starts);
    ck_assert_int_eq(r1->stopped, 0);
    ck_assert_int_eq(s1.calls, r1->n_starts); /* every start reported */
    ck_assert(r1->max_rel_err < 1e-3);
    omp_set_num_threads(1);
    ck_assert_int_eq(gq_calibrate_case_search(ini, dir, sp, t, nt, NULL, stop_cb, &s3, &r3, &err), GQ_OK);
    ck_assert_int_eq(r3->stopped, 1);
    ck_assert_int_eq(s3.calls, 1);
    ck_assert_str_eq(s3.last, "screen");
    ck_assert(r3->n_starts <= 4);
    gq_calib_result_free(r1);
    gq_calib_result_free(r2);
    gq_calib_result_free(r3);
    fx_close(&fx);
}
END_TEST

/* The search with hop_blocks = stage and hop_chains = yes on tests/data/calib
** (every parameter in stage 1: one block): deterministic for 1 and 2
** threads, every start reported, the truth recovered; a spec key that is
** not a choice is an error naming the key. */
START_TEST(search_chains_blocks_deterministic)
{
    const char *dir = "tests/data/calib";
    calib_fx fx;
    fx_open(&fx, dir);
    gq_ini *ini = fx.ini;
    gq_calib_spec *sp = fx.sp;
    gq_calib_target *t = fx.t;
    int nt = fx.nt;
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(sp->hop_blocks, 0);
    ck_assert_int_eq(sp->hop_chains, 0);
    small_search(sp, 5, 3, 3, 3, 3, 8, 40);
    sp->hop_blocks = 1;
    sp->hop_chains = 1;
    gq_calib_result *r1 = NULL, *r2 = NULL;
    stop_ctx s1 = { 0, 0, "" };
    omp_set_num_threads(1);
    ck_assert_int_eq(gq_calibrate_case_search(ini, dir, sp, t, nt, NULL, stop_cb, &s1, &r1, &err), GQ_OK);
    omp_set_num_threads(2);
    ck_assert_int_eq(gq_calibrate_case_search(ini, dir, sp, t, nt, NULL, NULL, NULL, &r2, &err), GQ_OK);
    for (int i = 0; i < sp->n; i++) ck_assert(r1->p[i] == r2->p[i]);
    ck_assert(r1->cost == r2->cost);
    ck_assert_int_eq(s1.calls, r1->n_starts);
    ck_assert(r1->max_rel_err < 1e-3);
    for (int i = 0; i < sp->n; i++)
        ck_assert_msg(fabs(r1->p[i] / sp->p[i].value - 1) < 1e-3, "%s: %g, true %g", sp->p[i].name, r1->p[i],
                      sp->p[i].value);
    gq_calib_result_free(r1);
    gq_calib_result_free(r2);
    /* hop_blocks must be all or stage */
    gq_ini *bad = gq_ini_alloc("bad.ini");
    for (int i = 0; i < ini->nsec; i++) gq_ini_add_section(bad, ini->sec[i].name, ini->sec[i].line, &err);
    for (int i = 0; i < ini->n; i++) gq_ini_add(bad, ini->e[i].section, ini->e[i].key, ini->e[i].value, ini->e[i].line, &err);
    gq_ini_add(bad, "calibration", "hop_blocks", "planet", 999, &err);
    gq_error_clear(&err);
    ck_assert_int_eq(gq_calib_spec_parse(bad, sp, &err), GQ_EINPUT);
    ck_assert_str_eq(err.key, "calibration.hop_blocks");
    gq_ini_free(bad);
    fx_close(&fx);
}
END_TEST

Suite *suite_calibrate(void)
{
    Suite *s = suite_create("calibrate");
    TCase *tc = tcase_create("core");
    tcase_add_test(tc, sdof_sensitivity_closed_form);
    tcase_add_test(tc, sdof_recovers_stiffness);
    tcase_add_test(tc, chain_recovers_three_springs);
    tcase_add_test(tc, shape_residual_resolves_swap);
    tcase_add_test(tc, order_next_to_pair_is_kept);
    tcase_add_test(tc, bound_is_respected);
    tcase_add_test(tc, prior_term);
    tcase_add_test(tc, repeated_root_group);
    tcase_add_test(tc, pairing_rules);
    tcase_add_test(tc, posterior_sdof_closed_form);
    suite_add_tcase(s, tc);
    TCase *tk = tcase_create("case");
    tcase_set_timeout(tk, 60);
    tcase_add_test(tk, case_recovers_true_parameters);
    tcase_add_test(tk, search_deterministic_and_stoppable);
    tcase_add_test(tk, search_chains_blocks_deterministic);
    tcase_add_test(tk, rewrite_keeps_text);
    tcase_add_test(tk, spec_errors);
    tcase_add_test(tk, targets_need_role_calibration);
    tcase_add_test(tk, analysis_publishes_parameters);
    tcase_add_test(tk, mesh_scale_scales_ishikawa);
    tcase_add_test(tk, flagship_calibrated_state);
    suite_add_tcase(s, tk);
    return s;
}
