/*
** test_lsdyn.c -- the dynamic load-sharing analysis (src/analyses/
** loadshare_dynamic.c): supports fixed in the housing or riding on a carrier,
** the exact system period and the shooting steady state, against closed forms,
** invariants and an independent integration:
**   - the turning-support force in the carrier frame against an independent
**     fixed-frame integration of a rigid body (and the non-rotating case);
**   - no errors and constant mesh stiffness: every Pi is exactly 1, even with
**     anisotropic housing supports;
**   - identical planet eccentricities and phases cancel (cyclic symmetry);
**   - the support frame matters only for an anisotropic support;
**   - the window holds the hunting period, the running maximum does not move
**     over a second window, and shooting agrees with marching through five
**     decay times (direct integration) -- the ARKODE path;
**   - the Floquet solver (the default): against ARKODE at a tight tolerance
**     with time-varying mesh stiffness and a turning anisotropic support,
**     the Floquet condition and a periodic record, superposition against a
**     direct run at random phases and another torque, the reachable sets
**     (the case inside the reached range, that inside the rigorous outer
**     bound, sampled admissible inputs inside the outer bound) and u_num
**     shrinking with the step.
** Small one-stage cases with constant mesh stiffness, independent of the
** flagship.
*/
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_analysis.h"
#include "gq_ini.h"
#include "gq_loadshare.h"
#include "gq_model.h"
#include "gq_ode.h"
#include "gq_results.h"
#include "fixtures.h"
#include "../../src/analyses/loadshare_dyn.h"

/* One stage of Lin & Parker (1999) order, module 2 mm, z = 18 / 27 / 72,
** constant mesh stiffness. Hunting period: sun 1, planets 3 carrier revs. */
static void small_case(gq_case *c, double rpm)
{
    memset(c, 0, sizeof *c);
    snprintf(c->name, sizeof c->name, "lsdyn");
    c->n_stages = 1;
    gqt_stage_18_27_72(&c->stage[0]);
    c->stage[0].k_su = 0;     /* this suite's case has no torsional spring on the sun */
    c->input_speed_rad_s = rpm * 2.0 * GQ_PI / 60.0;
    c->input_torque_Nm = 50.0;
    c->damping.mesh_zeta = 0.05;
    c->damping.modal_zeta = 0.02;
    snprintf(c->model_path, sizeof c->model_path, "test/model.ini");
}

static gq_model *build(const gq_case *c)
{
    gq_error err;
    gq_error_clear(&err);
    gq_model *m = NULL;
    int rc = gq_model_build(c, &m, &err);
    ck_assert_msg(rc == GQ_OK, "model build: %s", err.msg);
    return m;
}

/* March from the static equilibrium (no transient), window in carrier revs. */
static void cfg_march(gq_ls_dynamic_cfg *cfg, double revs)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->errors.n_stages = 1;
    cfg->revs = revs;
    cfg->rtol = 1e-8;
    cfg->atol = 1e-14;
    cfg->samples_per_cycle = 16;
    cfg->support_zeta = 0.02;
    cfg->force_cycles = 2;
    cfg->speed_scale = 1;
}

/* The automatic window (system period) and the shooting steady state. */
static void cfg_auto(gq_ls_dynamic_cfg *cfg)
{
    cfg_march(cfg, 0);
    cfg->window_auto = 1;
    cfg->repeat_check = 1;
    cfg->shooting = 1;
    cfg->max_shots = 4;
    cfg->repeat_tol = 1e-6;
    cfg->max_window_s = 10;
}

static void run(const gq_case *c, const gq_model *m, const gq_ls_dynamic_cfg *cfg, gq_ls_dynamic_out *o)
{
    gq_error err;
    gq_error_clear(&err);
    int rc = gq_ls_dynamic_run(c, m, cfg, o, &err);
    ck_assert_msg(rc == GQ_OK, "dynamic: %s", err.msg);
}

static double max_dev(const gq_ls_dynamic_out *o)
{
    double d = 0;
    for (int kind = 0; kind < 2; kind++)
        for (int i = 0; i < 3; i++)
            if (fabs(o->pi[0][kind][i] - 1.0) > d) d = fabs(o->pi[0][kind][i] - 1.0);
    return d;
}

static double max_diff(const gq_ls_dynamic_out *a, const gq_ls_dynamic_out *b)
{
    double d = 0;
    for (int kind = 0; kind < 2; kind++)
        for (int i = 0; i < 3; i++)
            if (fabs(a->pi[0][kind][i] - b->pi[0][kind][i]) > d) d = fabs(a->pi[0][kind][i] - b->pi[0][kind][i]);
    return d;
}

/* ------------------------------------------------- turning supports */

START_TEST(test_rotated_matrix)
{
    double K[3];
    gq_ls_support_rotated(3e8, 1e8, 0.0, K);
    ck_assert_double_eq_tol(K[0], 3e8, 1e-6);
    ck_assert_double_eq_tol(K[1], 0.0, 1e-6);
    ck_assert_double_eq_tol(K[2], 1e8, 1e-6);
    gq_ls_support_rotated(3e8, 1e8, GQ_PI / 2, K);   /* a quarter turn swaps the axes */
    ck_assert_double_eq_tol(K[0], 1e8, 1e-6);
    ck_assert_double_eq_tol(K[2], 3e8, 1e-6);
    gq_ls_support_rotated(3e8, 1e8, GQ_PI / 4, K);   /* R diag R^T at 45 deg */
    ck_assert_double_eq_tol(K[0], 2e8, 1e-6);
    ck_assert_double_eq_tol(K[1], 1e8, 1e-6);
    ck_assert_double_eq_tol(K[2], 2e8, 1e-6);
}
END_TEST

/* A rigid body (mass m) on an anisotropic support fixed in the housing, a
** constant force fixed in the housing. Fixed frame: m X'' + C X' + K X = F.
** Carrier frame turning at Omega (X = R(Omega t) q): m (q'' + 2 Omega J q' -
** Omega^2 q) = R^T F + f_support(q, q', t) with the analysis' support force
** (frame rate -Omega relative to the carrier). */
typedef struct body {
    double m, kx, ky, cx, cy, W, Fx, Fy;
} body;

static int fixed_rhs(double t, const double *y, double *yd, void *u)
{
    (void)t;
    const body *b = u;
    yd[0] = y[2];
    yd[1] = y[3];
    yd[2] = (b->Fx - b->kx * y[0] - b->cx * y[2]) / b->m;
    yd[3] = (b->Fy - b->ky * y[1] - b->cy * y[3]) / b->m;
    return 0;
}

static int rot_rhs(double t, const double *y, double *yd, void *u)
{
    const body *b = u;
    double f[2], q[2] = {y[0], y[1]}, v[2] = {y[2], y[3]};
    gq_ls_support_force(b->kx, b->ky, b->cx, b->cy, -b->W, t, q, v, f);
    double th = b->W * t, co = cos(th), si = sin(th);
    double Fq[2] = {co * b->Fx + si * b->Fy, -si * b->Fx + co * b->Fy};  /* R^T F */
    yd[0] = y[2];
    yd[1] = y[3];
    /* q'' = (R^T F + f) / m - 2 Omega J q' + Omega^2 q, J q' = (-q'_y, q'_x) */
    yd[2] = (Fq[0] + f[0]) / b->m + 2 * b->W * y[3] + b->W * b->W * y[0];
    yd[3] = (Fq[1] + f[1]) / b->m - 2 * b->W * y[2] + b->W * b->W * y[1];
    return 0;
}

static double body_error(double W)
{
    body b = {0.5, 4e6, 1e6, 300, 80, W, 100, -40};
    gq_error err;
    gq_error_clear(&err);
    gq_ode *of = gq_ode_alloc(4, fixed_rhs, &b, 1e-10, 1e-16, &err);
    gq_ode *orot = gq_ode_alloc(4, rot_rhs, &b, 1e-10, 1e-16, &err);
    ck_assert_ptr_nonnull(of);
    ck_assert_ptr_nonnull(orot);
    double y0[4] = {0, 0, 0, 0}, yf[4], yr[4], emax = 0, xmax = 0;
    gq_ode_reset(of, 0, y0, &err);
    gq_ode_reset(orot, 0, y0, &err);
    for (int p = 1; p <= 400; p++) {
        double t = p * 2.5e-4;   /* 0.1 s: several body periods and support turns */
        ck_assert_int_eq(gq_ode_advance(of, t, yf, &err), GQ_OK);
        ck_assert_int_eq(gq_ode_advance(orot, t, yr, &err), GQ_OK);
        double th = W * t, co = cos(th), si = sin(th);
        double qx = co * yf[0] + si * yf[1], qy = -si * yf[0] + co * yf[1];  /* R^T X */
        double e = hypot(qx - yr[0], qy - yr[1]);
        if (e > emax) emax = e;
        if (hypot(yf[0], yf[1]) > xmax) xmax = hypot(yf[0], yf[1]);
    }
    gq_ode_free(of);
    gq_ode_free(orot);
    ck_assert(xmax > 1e-6);
    return emax / xmax;
}

START_TEST(test_rotating_body_fixed_frame)
{
    double e0 = body_error(0.0);      /* non-rotating carrier: the fixed-frame answer */
    double e1 = body_error(150.0);    /* carrier at 150 rad/s */
    ck_assert_msg(e0 < 1e-7, "non-rotating: %g", e0);
    ck_assert_msg(e1 < 1e-6, "rotating: carrier frame vs fixed frame %g", e1);
}
END_TEST

/* The model's frame terms are those of the rigid-body test: G = 2 m Omega J,
** Kw = -m Omega^2 on a central member's x, y. */
START_TEST(test_model_frame_terms)
{
    gq_case c;
    small_case(&c, 7680);
    gq_model *m = build(&c);
    int n = m->ndof, is = gq_model_idx_sun(m, 0);
    double W = m->omega_c_rad_s[0], ms = c.stage[0].m_s_kg;
    ck_assert(W > 0);
    /* q'' row x: + 2 m W (-q'_y) -> G[x, y] = -2 m W; row y: G[y, x] = +2 m W */
    ck_assert_double_eq_tol(m->G[is + (size_t)(is + 1) * n], -2 * ms * W, 1e-9 * ms * W);
    ck_assert_double_eq_tol(m->G[is + 1 + (size_t)is * n], 2 * ms * W, 1e-9 * ms * W);
    ck_assert_double_eq_tol(m->Kw[is + (size_t)is * n], -ms * W * W, 1e-9 * ms * W * W);
    gq_model_free(m);
}
END_TEST

/* ------------------------------------------------------ invariants */

START_TEST(test_no_errors_exactly_one)
{
    gq_case c;
    small_case(&c, 7680);
    c.stage[0].k_sx = 3e8;          /* anisotropic supports in the housing */
    c.stage[0].k_ry = 2e7;
    c.stage[0].k_cx = 4e8;
    gq_model *m = build(&c);
    gq_ls_dynamic_cfg cfg;
    cfg_march(&cfg, 0.5);
    for (int mem = 0; mem < 3; mem++) cfg.support_frame[0][mem] = GQ_FRAME_HOUSING;
    gq_ls_dynamic_out o;
    run(&c, m, &cfg, &o);
    ck_assert_int_ge(o.ncycle[0], 10);
    ck_assert_msg(max_dev(&o) < 1e-9, "no errors: Pi - 1 = %g", max_dev(&o));
    gq_ls_dynamic_out_clear(&o);
    gq_model_free(m);
}
END_TEST

START_TEST(test_identical_planets_cancel)
{
    gq_case c;
    small_case(&c, 7680);
    gq_model *m = build(&c);
    gq_ls_dynamic_cfg cfg;
    cfg_march(&cfg, 0.5);
    for (int i = 0; i < 3; i++) {
        cfg.errors.stage[0].planet[i].e_m = 10e-6;
        cfg.errors.stage[0].planet[i].phase_rad = 0.7;
    }
    gq_ls_dynamic_out o;
    run(&c, m, &cfg, &o);
    ck_assert_msg(max_dev(&o) < 1e-9, "identical planet errors: Pi - 1 = %g", max_dev(&o));
    gq_ls_dynamic_out_clear(&o);
    /* the same errors with different phases do not cancel */
    cfg.errors.stage[0].planet[1].phase_rad = 2.0;
    run(&c, m, &cfg, &o);
    ck_assert_msg(max_dev(&o) > 1e-4, "different phases: Pi - 1 = %g", max_dev(&o));
    gq_ls_dynamic_out_clear(&o);
    gq_model_free(m);
}
END_TEST

/* An isotropic support without dashpot is the same in every frame; an
** anisotropic one is not. */
START_TEST(test_support_frame)
{
    gq_case c;
    small_case(&c, 7680);
    gq_model *m = build(&c);
    gq_ls_dynamic_cfg cfg;
    cfg_march(&cfg, 0.5);
    cfg.support_zeta = 0;
    cfg.errors.stage[0].sun.e_m = 10e-6;
    cfg.errors.stage[0].ring.e_m = 10e-6;
    gq_ls_dynamic_out a, b;
    run(&c, m, &cfg, &a);
    for (int mem = 0; mem < 3; mem++) cfg.support_frame[0][mem] = GQ_FRAME_HOUSING;
    run(&c, m, &cfg, &b);
    ck_assert_msg(max_dev(&a) > 1e-4, "errors must show (%g)", max_dev(&a));
    ck_assert_msg(max_diff(&a, &b) < 1e-7, "isotropic: housing vs carrier %g", max_diff(&a, &b));
    gq_ls_dynamic_out_clear(&a);
    gq_ls_dynamic_out_clear(&b);
    gq_model_free(m);

    c.stage[0].k_sx = 4e8;          /* anisotropic sun support */
    m = build(&c);
    cfg.support_frame[0][0] = GQ_FRAME_OWN_CARRIER;
    run(&c, m, &cfg, &a);
    cfg.support_frame[0][0] = GQ_FRAME_HOUSING;
    run(&c, m, &cfg, &b);
    ck_assert_msg(max_diff(&a, &b) > 1e-5, "anisotropic: the frame must matter (%g)", max_diff(&a, &b));
    gq_ls_dynamic_out_clear(&a);
    gq_ls_dynamic_out_clear(&b);
    gq_model_free(m);
}
END_TEST

/* ------------------------------------------------ converged statistics */

static void conv_case(gq_case *c, gq_ls_dynamic_cfg *cfg)
{
    small_case(c, 7680);
    c->stage[0].k_sx = 3e8;         /* anisotropic sun bearing in the housing */
    cfg_auto(cfg);
    cfg->errors.stage[0].sun.e_m = 10e-6;
    cfg->errors.stage[0].ring.e_m = 10e-6;
    cfg->errors.stage[0].ring.phase_rad = 1.0;
    for (int i = 0; i < 3; i++) {
        cfg->errors.stage[0].planet[i].e_m = 10e-6;
        cfg->errors.stage[0].planet[i].phase_rad = 2.1 * i;
    }
    for (int mem = 0; mem < 3; mem++) cfg->support_frame[0][mem] = GQ_FRAME_HOUSING;
}

START_TEST(test_window_and_convergence)
{
    gq_case c;
    gq_ls_dynamic_cfg cfg;
    conv_case(&c, &cfg);
    cfg.solver = GQ_LS_SOLVER_ARKODE;   /* shooting and the transient are the ARKODE path's */
    gq_model *m = build(&c);
    gq_ls_dynamic_out a, b;
    run(&c, m, &cfg, &a);
    /* hunting period 3 carrier revolutions = 15 input revolutions */
    double rev_s = 2 * GQ_PI / c.input_speed_rad_s;
    ck_assert_double_eq_tol(a.hunting_period_s[0], 15 * rev_s, 1e-12);
    ck_assert_int_eq(a.window_exact, 1);
    ck_assert(a.window_s >= a.hunting_period_s[0] * (1 - 1e-12));
    ck_assert_msg(a.repeat_rel < 1e-5, "envelope repeats to %g after %d windows", a.repeat_rel, a.n_shots);
    ck_assert(max_dev(&a) > 1e-3);
    /* the running maximum is flat over a second window */
    cfg.window_auto = 0;
    cfg.shooting = 0;
    cfg.repeat_check = 0;
    cfg.revs = 2 * a.window_s / (5 * rev_s);   /* stage-1 carrier revolutions */
    cfg.transient_s = a.t0_s;
    run(&c, m, &cfg, &b);
    ck_assert_msg(max_diff(&a, &b) < 1e-6, "one window vs two: %g", max_diff(&a, &b));
    /* the running-maximum record ends at the final Pi */
    int np = 3, r = a.nconv[0] - 1;
    ck_assert_int_gt(a.nconv[0], 10);
    for (int kind = 0; kind < 2; kind++)
        for (int i = 0; i < np; i++)
            ck_assert_double_eq_tol(a.conv[0][r * (1 + 2 * np) + 1 + kind * np + i], a.pi[0][kind][i], 1e-15);
    gq_ls_dynamic_out_clear(&a);
    gq_ls_dynamic_out_clear(&b);
    gq_model_free(m);
}
END_TEST

/* Shooting (two or more windows) against direct integration marching
** through 15 decay times of the slowest mode (e^-15 = 3e-7 of the start's
** transient left; five decay times leave e^-5 = 7e-3 of it, which is why the
** analysis shoots). */
START_TEST(test_shooting_vs_direct)
{
    gq_case c;
    gq_ls_dynamic_cfg cfg;
    conv_case(&c, &cfg);
    cfg.solver = GQ_LS_SOLVER_ARKODE;
    gq_model *m = build(&c);
    gq_ls_dynamic_out a, b;
    run(&c, m, &cfg, &a);
    cfg.shooting = 0;
    cfg.transient_auto = 1;
    cfg.transient_decays = 15;
    run(&c, m, &cfg, &b);
    ck_assert(b.t0_s >= 15 * b.decay_time_s);
    ck_assert(b.t0_s < 15 * b.decay_time_s + b.window_s);
    ck_assert(b.decay_time_s > 0);
    ck_assert_msg(max_diff(&a, &b) < 1e-5, "shooting vs direct: %g (shots %d, direct from %g s)",
                  max_diff(&a, &b), a.n_shots, b.t0_s);
    gq_ls_dynamic_out_clear(&a);
    gq_ls_dynamic_out_clear(&b);
    gq_model_free(m);
}
END_TEST

/* Sampled intervals through the analysis: every quantity gets a phase
** interval and a reachable interval, the case's value lies inside both, the
** phase interval inside the reachable one, and the torque range widens it
** (Pi - 1 grows as the torque falls). */
START_TEST(test_intervals)
{
    gq_case c;
    gq_ls_dynamic_cfg cfg;
    conv_case(&c, &cfg);
    gq_model *m = build(&c);
    cfg.max_shots = 2;
    cfg.phase_samples = 3;
    cfg.torque_range_Nm[0] = 20;
    cfg.torque_range_Nm[1] = 80;
    gq_results *res = gq_results_alloc();
    gq_error err;
    gq_error_clear(&err);
    int rc = gq_analysis_loadshare_dynamic.run(&c, m, &cfg, res, &err);
    ck_assert_msg(rc == GQ_OK, "run: %s", err.msg);
    static const char *const q[] = {"s1_max", "s1_sun_max", "s1_ring_pi_2", "s1_sun_pi_3", NULL};
    for (int a = 0; q[a]; a++) {
        char k[96];
        snprintf(k, sizeof k, "loadshare_dynamic.%s", q[a]);
        const gq_value *v = gq_results_get(res, k);
        snprintf(k, sizeof k, "loadshare_dynamic.%s_phase_interval", q[a]);
        const gq_value *ph = gq_results_get(res, k);
        snprintf(k, sizeof k, "loadshare_dynamic.%s_reachable", q[a]);
        const gq_value *re = gq_results_get(res, k);
        ck_assert_ptr_nonnull(v);
        ck_assert_ptr_nonnull(ph);
        ck_assert_ptr_nonnull(re);
        ck_assert_int_eq(ph->nrow * ph->ncol, 2);
        double x = v->data[0];
        ck_assert(ph->data[0] <= x && x <= ph->data[1]);
        ck_assert(re->data[0] <= ph->data[0] && ph->data[1] <= re->data[1]);
        ck_assert_msg(ph->data[1] > ph->data[0], "%s: phases must move it", q[a]);
        /* at 20 N m instead of 50 the excess grows about 2.5 times */
        ck_assert_msg(re->data[1] - 1 > 1.5 * (ph->data[1] - 1), "%s: torque range %g vs %g",
                      q[a], re->data[1], ph->data[1]);
    }
    ck_assert_ptr_nonnull(gq_results_get(res, "loadshare_dynamic.interval_method"));
    gq_results_free(res);
    gq_model_free(m);
}
END_TEST


/* ------------------------------------------------------ Floquet solver */

/* The convergence case with Ishikawa's time-varying mesh stiffness (the
** curve's kinks are what the Floquet solver's moment-matched steps treat). */
static void tv_case(gq_case *c, gq_ls_dynamic_cfg *cfg)
{
    conv_case(c, cfg);
    gq_stage_geometry *g = &c->stage[0].geom;
    g->face_width_m = 0.02;
    g->E_Pa = 2.06e11;
    g->nu = 0.3;
    g->ha_coef = 1.0;
    g->hf_coef = 1.25;
    g->rho_f_coef = 0.38;
    c->stage[0].mesh_method = GQ_MESH_ISHIKAWA;
}

/* Floquet (the default) against ARKODE's shooting at a tight tolerance, with
** a turning anisotropic support and time-varying mesh stiffness; the
** steady state repeats over the parametric period. */
START_TEST(test_floquet_vs_arkode)
{
    gq_case c;
    gq_ls_dynamic_cfg cfg;
    tv_case(&c, &cfg);
    gq_model *m = build(&c);
    ck_assert_ptr_nonnull(m->mesh[0].curve_N_per_m);
    gq_ls_dynamic_out a, b;
    cfg.substeps = 16;   /* |lambda|_max h = 0.17 (the error shrinks 14x per halving from here) */
    run(&c, m, &cfg, &a);
    ck_assert_int_eq(a.floquet, 1);
    ck_assert(a.parametric_period_s > 0 && a.parametric_period_s <= a.window_s * (1 + 1e-12));
    ck_assert_msg(a.repeat_rel < 1e-9, "Floquet condition after pass 2: %g", a.repeat_rel);
    ck_assert(max_dev(&a) > 1e-3);
    cfg.solver = GQ_LS_SOLVER_ARKODE;
    cfg.rtol = 1e-9;
    cfg.atol = 1e-15;
    run(&c, m, &cfg, &b);
    ck_assert_int_eq(b.floquet, 0);
    ck_assert_msg(max_diff(&a, &b) < 2e-5, "Floquet vs ARKODE: %g", max_diff(&a, &b));
    /* the window is whole hunting periods: the record's last sample is its first */
    double fbig = 0, dmax = 0;
    for (int e = 0; e < a.n_mesh; e++) {
        fbig = fmax(fbig, fabs(a.F_N[e]));
        dmax = fmax(dmax, fabs(a.F_N[(size_t)(a.nt - 1) * a.n_mesh + e] - a.F_N[e]));
    }
    ck_assert_msg(dmax < 1e-9 * fbig, "periodic record: %g of %g", dmax, fbig);
    gq_ls_dynamic_out_clear(&a);
    gq_ls_dynamic_out_clear(&b);
    gq_model_free(m);
}
END_TEST

/* Superposition: the basis of one run, combined at random phases and
** another torque, equals a direct run with those inputs. */
START_TEST(test_superposition)
{
    gq_case c;
    gq_ls_dynamic_cfg cfg;
    tv_case(&c, &cfg);
    gq_model *m = build(&c);
    gq_ls_dynamic_out a, b;
    run(&c, m, &cfg, &a);
    const ls_basis *bs = a.basis;
    ck_assert_ptr_nonnull(bs);
    ck_assert_int_eq(bs->nsrc, 5);
    double phi[GQ_ERR_MAX_SOURCES];
    unsigned long long x = 88172645463325252ull;
    for (int s = 0; s < bs->nsrc; s++) {
        x ^= x << 13; x ^= x >> 7; x ^= x << 17;
        phi[s] = 2 * GQ_PI * (double)(x >> 11) / 9007199254740992.0;
    }
    double T1 = 0.6 * c.input_torque_Nm;
    double *F = calloc((size_t)a.nt * a.n_mesh, sizeof(double));
    ck_assert_ptr_nonnull(F);
    gq_ls_floquet_forces(bs, phi, T1 / c.input_torque_Nm, a.nt, F);
    gq_errors_set_phases(&cfg.errors, bs->src, bs->nsrc, phi);
    c.input_torque_Nm = T1;
    run(&c, m, &cfg, &b);
    ck_assert_int_eq(b.nt, a.nt);
    double fbig = 0, dmax = 0;
    for (size_t k = 0; k < (size_t)a.nt * a.n_mesh; k++) {
        fbig = fmax(fbig, fabs(b.F_N[k]));
        dmax = fmax(dmax, fabs(F[k] - b.F_N[k]));
    }
    ck_assert_msg(dmax < 1e-9 * fbig, "superposition vs direct: %g of %g", dmax, fbig);
    free(F);
    gq_ls_dynamic_out_clear(&a);
    gq_ls_dynamic_out_clear(&b);
    gq_model_free(m);
}
END_TEST

static double res_scalar(const gq_results *r, const char *k)
{
    const gq_value *v = gq_results_get(r, k);
    ck_assert_msg(v && v->data, "missing %s", k);
    return v->data[0];
}

static void res_pair(const gq_results *r, const char *k, double out[2])
{
    const gq_value *v = gq_results_get(r, k);
    ck_assert_msg(v && v->data && v->nrow * v->ncol == 2, "missing %s", k);
    out[0] = v->data[0];
    out[1] = v->data[1];
}

/* The reachable sets through the analysis: the case's value inside the
** reached range, the reached range inside the rigorous outer bound, and
** every sampled admissible input (random phases, torques of the range)
** inside the outer bound; u_num published and shrinking with the step. */
START_TEST(test_reachable_and_unum)
{
    gq_case c;
    gq_ls_dynamic_cfg cfg;
    tv_case(&c, &cfg);
    gq_model *m = build(&c);
    cfg.intervals = 1;
    cfg.interval_max_eval = 16;
    cfg.estimate_unum = 1;
    cfg.substeps = 6;   /* above the automatic minimum (|lambda|_max h <= 0.4) */
    cfg.torque_range_Nm[0] = 30;
    cfg.torque_range_Nm[1] = 80;
    gq_results *res = gq_results_alloc();
    gq_error err;
    gq_error_clear(&err);
    int rc = gq_analysis_loadshare_dynamic.run(&c, m, &cfg, res, &err);
    ck_assert_msg(rc == GQ_OK, "run: %s", err.msg);
    static const char *const q[] = {"s1_max", "s1_sun_max", "s1_ring_max", "s1_sun_pi_1", "s1_ring_pi_3", NULL};
    double in[5][2], out[5][2];
    for (int a = 0; q[a]; a++) {
        char k[96];
        snprintf(k, sizeof k, "loadshare_dynamic.%s", q[a]);
        double v = res_scalar(res, k);
        snprintf(k, sizeof k, "loadshare_dynamic.%s_reachable", q[a]);
        res_pair(res, k, in[a]);
        snprintf(k, sizeof k, "loadshare_dynamic.%s_reachable_outer", q[a]);
        res_pair(res, k, out[a]);
        ck_assert(in[a][0] <= v && v <= in[a][1]);
        ck_assert(out[a][0] <= in[a][0] && in[a][1] <= out[a][1]);
        ck_assert_msg(in[a][1] > in[a][0], "%s: the inputs must move it", q[a]);
        snprintf(k, sizeof k, "loadshare_dynamic.%s.u_num", q[a]);
        double u1 = res_scalar(res, k);
        ck_assert(u1 >= 0 && u1 < 1e-3);
    }
    double u1 = res_scalar(res, "loadshare_dynamic.s1_max.u_num");
    gq_results_free(res);
    /* sampled admissible inputs lie inside the outer bound */
    unsigned long long x = 0x9E3779B97F4A7C15ull;
    double T0 = c.input_torque_Nm;
    for (int k = 0; k < 3; k++) {
        gq_ls_dynamic_cfg ck = cfg;
        ck.intervals = 0;
        ck.estimate_unum = 0;
        gq_err_source src[GQ_ERR_MAX_SOURCES];
        int ns = gq_errors_sources(&ck.errors, src);
        double phi[GQ_ERR_MAX_SOURCES];
        for (int s = 0; s < ns; s++) {
            x ^= x << 13; x ^= x >> 7; x ^= x << 17;
            phi[s] = 2 * GQ_PI * (double)(x >> 11) / 9007199254740992.0;
        }
        gq_errors_set_phases(&ck.errors, src, ns, phi);
        gq_case cc = c;
        cc.input_torque_Nm = k == 0 ? 30 : k == 1 ? 80 : T0;
        gq_ls_dynamic_out o;
        run(&cc, m, &ck, &o);
        double qv[5] = {o.pi_max[0], 1, 1, o.pi[0][0][0], o.pi[0][1][2]};
        for (int i = 0; i < 3; i++) {
            qv[1] = fmax(qv[1], o.pi[0][0][i]);
            qv[2] = fmax(qv[2], o.pi[0][1][i]);
        }
        for (int a = 0; a < 5; a++)
            ck_assert_msg(out[a][0] - 1e-9 <= qv[a] && qv[a] <= out[a][1] + 1e-9, "%s = %.9g outside [%.9g, %.9g]",
                          q[a], qv[a], out[a][0], out[a][1]);
        gq_ls_dynamic_out_clear(&o);
    }
    /* u_num shrinks with the step */
    cfg.intervals = 0;
    cfg.substeps = 12;
    res = gq_results_alloc();
    rc = gq_analysis_loadshare_dynamic.run(&c, m, &cfg, res, &err);
    ck_assert_msg(rc == GQ_OK, "run: %s", err.msg);
    double u2 = res_scalar(res, "loadshare_dynamic.s1_max.u_num");
    ck_assert_msg(u2 < u1, "u_num: %g at the step, %g at half of it", u1, u2);
    gq_results_free(res);
    gq_model_free(m);
}
END_TEST

/* The reachable sets conditioned on the one load calibration: the torques
** are those of gq_ls_static_torque_window (the static conditioning, same
** case), the searches' window inside the rigorous one and holding the case's
** torque; the conditioned outer upper bounds inside the free ones (a
** narrower torque window); the value at each end of the rigorous window,
** at random phases, inside the conditioned outer bound. */
START_TEST(test_reachable_conditioned)
{
    gq_case c;
    gq_ls_dynamic_cfg cfg;
    tv_case(&c, &cfg);
    gq_model *m = build(&c);
    cfg.intervals = 1;
    cfg.interval_max_eval = 16;
    cfg.estimate_unum = 0;
    cfg.substeps = 6;
    cfg.torque_range_Nm[0] = 30;   /* as test_reachable_and_unum: contact holds over it */
    cfg.torque_range_Nm[1] = 80;
    gq_error err;
    gq_error_clear(&err);
    gq_ini *ini = gq_ini_alloc("case/model.ini");
    char tr[64];
    snprintf(tr, sizeof tr, "%.17g, %.17g", cfg.torque_range_Nm[0], cfg.torque_range_Nm[1]);
    gq_ini_add(ini, "loadshare", "torque_target", "cal_s1", 1, &err);
    gq_ini_add(ini, "loadshare", "torque_target_stage", "1", 2, &err);
    gq_ini_add(ini, "loadshare", "torque_target_precision", "1e-5", 3, &err);
    gq_ini_add(ini, "loadshare", "torque_range_Nm", tr, 4, &err);
    gq_ini_add(ini, "loadshare", "static_supports", "rigid", 5, &err);
    int rc = gq_ls_static_cfg_parse(ini, &c, &cfg.st, &err);
    ck_assert_msg(rc == GQ_OK, "parse: %s", err.msg);
    cfg.st.errors = cfg.errors;
    double tin[2], tout[2];
    char adm[1200];
    rc = gq_ls_static_torque_window(&c, m, &cfg.st, tin, tout, adm, sizeof adm, &err);
    ck_assert_msg(rc == GQ_OK, "window: %s", err.msg);
    double T0 = c.input_torque_Nm;
    ck_assert_msg(tout[0] <= tin[0] && tin[0] <= T0 && T0 <= tin[1] && tin[1] <= tout[1],
                  "windows [%g, %g] in [%g, %g], torque %g", tin[0], tin[1], tout[0], tout[1], T0);
    ck_assert(tin[1] - tin[0] < cfg.torque_range_Nm[1] - cfg.torque_range_Nm[0]);
    gq_results *res = gq_results_alloc(), *rf = gq_results_alloc();
    rc = gq_analysis_loadshare_dynamic.run(&c, m, &cfg, res, &err);
    ck_assert_msg(rc == GQ_OK, "run: %s", err.msg);
    double w[2], wo[2];
    res_pair(res, "loadshare_dynamic.torque_window_Nm", w);
    res_pair(res, "loadshare_dynamic.torque_window_outer_Nm", wo);
    ck_assert(w[0] == tin[0] && w[1] == tin[1] && wo[0] == tout[0] && wo[1] == tout[1]);
    ck_assert_ptr_nonnull(gq_results_get(res, "loadshare_dynamic.reachable_condition"));
    gq_ls_dynamic_cfg free_ = cfg;
    free_.st.torque_target_stage = 0;   /* the free set: every torque of the range */
    rc = gq_analysis_loadshare_dynamic.run(&c, m, &free_, rf, &err);
    ck_assert_msg(rc == GQ_OK, "run: %s", err.msg);
    ck_assert_ptr_null(gq_results_get(rf, "loadshare_dynamic.torque_window_Nm"));
    static const char *const q[] = {"s1_max", "s1_sun_pi_1", "s1_ring_pi_3", NULL};
    double out[3][2];
    for (int a = 0; q[a]; a++) {
        char k[96];
        double in[2], of[2];
        snprintf(k, sizeof k, "loadshare_dynamic.%s_reachable", q[a]);
        res_pair(res, k, in);
        snprintf(k, sizeof k, "loadshare_dynamic.%s_reachable_outer", q[a]);
        res_pair(res, k, out[a]);
        res_pair(rf, k, of);
        ck_assert(out[a][0] <= in[0] && in[1] <= out[a][1]);
        ck_assert_msg(out[a][1] <= of[1], "%s: conditioned upper bound %.9g above the free one %.9g", q[a],
                      out[a][1], of[1]);
        if (tout[0] > cfg.torque_range_Nm[0])   /* a larger smallest torque: smaller errors' share */
            ck_assert_msg(out[a][1] < of[1], "%s: a narrower torque window must lower the upper bound", q[a]);
    }
    gq_results_free(res);
    gq_results_free(rf);
    unsigned long long x = 0x2545F4914F6CDD1Dull;
    for (int e = 0; e < 2; e++) {   /* the rigorous window's ends, random phases */
        gq_ls_dynamic_cfg ck = cfg;
        ck.intervals = 0;
        gq_err_source src[GQ_ERR_MAX_SOURCES];
        int ns = gq_errors_sources(&ck.errors, src);
        double phi[GQ_ERR_MAX_SOURCES];
        for (int s = 0; s < ns; s++) {
            x ^= x << 13; x ^= x >> 7; x ^= x << 17;
            phi[s] = 2 * GQ_PI * (double)(x >> 11) / 9007199254740992.0;
        }
        gq_errors_set_phases(&ck.errors, src, ns, phi);
        gq_case cc = c;
        cc.input_torque_Nm = tout[e];
        gq_ls_dynamic_out o;
        run(&cc, m, &ck, &o);
        double qv[3] = {o.pi_max[0], o.pi[0][0][0], o.pi[0][1][2]};
        for (int a = 0; a < 3; a++)
            ck_assert_msg(out[a][0] - 1e-9 <= qv[a] && qv[a] <= out[a][1] + 1e-9, "%s = %.9g outside [%.9g, %.9g]",
                          q[a], qv[a], out[a][0], out[a][1]);
        gq_ls_dynamic_out_clear(&o);
    }
    gq_ini_free(ini);
    gq_model_free(m);
}
END_TEST

/* ----------------------------------------- support readings of the model class */

/* Every central member's lateral bearings at kbar +/- a dk (the ISOTROPIC
** reading's rule, written into the case itself). */
static void case_aniso(gq_case *c, double a)
{
    for (int j = 0; j < c->n_stages; j++) {
        double *kp[3][2] = {{&c->stage[j].k_sx, &c->stage[j].k_sy}, {&c->stage[j].k_rx, &c->stage[j].k_ry},
                            {&c->stage[j].k_cx, &c->stage[j].k_cy}};
        for (int mem = 0; mem < 3; mem++) {
            double kb = 0.5 * (*kp[mem][0] + *kp[mem][1]), dk = 0.5 * (*kp[mem][0] - *kp[mem][1]);
            *kp[mem][0] = kb + a * dk;
            *kp[mem][1] = kb - a * dk;
        }
    }
}

static gq_results *reach_run(const gq_case *c, const gq_ls_dynamic_cfg *cfg)
{
    gq_model *m = build(c);
    gq_results *res = gq_results_alloc();
    gq_error err;
    gq_error_clear(&err);
    int rc = gq_analysis_loadshare_dynamic.run(c, m, cfg, res, &err);
    ck_assert_msg(rc == GQ_OK, "run: %s", err.msg);
    gq_model_free(m);
    return res;
}

static void reach_cfg(gq_case *c, gq_ls_dynamic_cfg *cfg, int nread, const double *aniso)
{
    tv_case(c, cfg);
    c->stage[0].k_rx = 2e8;      /* and an anisotropic ring in the housing */
    c->stage[0].k_ry = 8e7;
    cfg->intervals = 1;
    cfg->interval_max_eval = 12;
    cfg->estimate_unum = 0;
    cfg->substeps = 6;
    cfg->torque_range_Nm[0] = 30;
    cfg->torque_range_Nm[1] = 80;
    cfg->n_reach_supports = nread;
    cfg->reach_supports[0] = (gq_ls_supports){1, 0, GQ_LS_SUPPORTS_MODEL, 0, 1.0, 0};
    for (int r = 1; r < nread; r++)
        cfg->reach_supports[r] = (gq_ls_supports){1, 0, GQ_LS_SUPPORTS_ISOTROPIC, 0, aniso[r], 0};
}

static const char *const RQ[] = {"s1_max", "s1_sun_max", "s1_ring_max", "s1_sun_pi_2", "s1_ring_pi_1", NULL};

/* The isotropic reading of a case is the model reading of the same case
** with its bearings made isotropic by hand (and anisotropy A likewise); of an
** isotropic case it is its model reading. */
START_TEST(test_reading_is_the_case_with_those_supports)
{
    gq_case c;
    gq_ls_dynamic_cfg cfg;
    const double an[3] = {1, 0, 0.5};
    reach_cfg(&c, &cfg, 3, an);
    gq_results *res = reach_run(&c, &cfg);
    for (int r = 1; r < 3; r++) {
        gq_case ci = c;
        gq_ls_dynamic_cfg ccfg = cfg;
        case_aniso(&ci, an[r]);
        ccfg.n_reach_supports = 1;
        gq_results *ri = reach_run(&ci, &ccfg);
        char name[24];
        gq_ls_dyn_reading_key(&cfg.reach_supports[r], name, sizeof name);
        ck_assert_str_eq(name, r == 1 ? "isotropic" : "aniso50");
        for (int a = 0; RQ[a]; a++) {
            char k1[128], k2[128];
            double v1[2], v2[2];
            snprintf(k1, sizeof k1, "loadshare_dynamic.%s_reachable_by_%s", RQ[a], name);
            snprintf(k2, sizeof k2, "loadshare_dynamic.%s_reachable", RQ[a]);
            res_pair(res, k1, v1);
            res_pair(ri, k2, v2);
            ck_assert_msg(fabs(v1[0] - v2[0]) < 1e-9 && fabs(v1[1] - v2[1]) < 1e-9,
                          "%s %s: [%.12g, %.12g] against the case with those supports [%.12g, %.12g]", RQ[a], name,
                          v1[0], v1[1], v2[0], v2[1]);
            snprintf(k1, sizeof k1, "loadshare_dynamic.%s_reachable_outer_by_%s", RQ[a], name);
            snprintf(k2, sizeof k2, "loadshare_dynamic.%s_reachable_outer", RQ[a]);
            res_pair(res, k1, v1);
            res_pair(ri, k2, v2);
            ck_assert(fabs(v1[0] - v2[0]) < 1e-9 && fabs(v1[1] - v2[1]) < 1e-9);
        }
        gq_results_free(ri);
    }
    /* the readings differ here (the mechanism acts) */
    double vm[2], vi[2];
    res_pair(res, "loadshare_dynamic.s1_max_reachable_by_model", vm);
    res_pair(res, "loadshare_dynamic.s1_max_reachable_by_isotropic", vi);
    ck_assert_msg(fabs(vm[1] - vi[1]) > 1e-4, "model [%g, %g], isotropic [%g, %g]", vm[0], vm[1], vi[0], vi[1]);
    gq_results_free(res);

    /* an isotropic case: its isotropic reading is its model reading */
    gq_case ci = c;
    case_aniso(&ci, 0);
    const double an2[2] = {1, 0};
    gq_ls_dynamic_cfg c2 = cfg;
    reach_cfg(&ci, &c2, 2, an2);
    case_aniso(&ci, 0);
    res = reach_run(&ci, &c2);
    for (int a = 0; RQ[a]; a++) {
        char k1[128], k2[128];
        double v1[2], v2[2];
        snprintf(k1, sizeof k1, "loadshare_dynamic.%s_reachable_by_model", RQ[a]);
        snprintf(k2, sizeof k2, "loadshare_dynamic.%s_reachable_by_isotropic", RQ[a]);
        res_pair(res, k1, v1);
        res_pair(res, k2, v2);
        ck_assert_msg(fabs(v1[0] - v2[0]) < 1e-12 && fabs(v1[1] - v2[1]) < 1e-12, "%s", RQ[a]);
    }
    gq_results_free(res);
}
END_TEST

/* The published reachable set is the union of the readings' intervals (rows
** ascending and disjoint, each reading's interval inside one row, the hull
** their hull), the outer bound the union of theirs, each reading's outer
** bound around its inner one. */
START_TEST(test_union_of_readings)
{
    gq_case c;
    gq_ls_dynamic_cfg cfg;
    const double an[3] = {1, 0.5, 0};
    reach_cfg(&c, &cfg, 3, an);
    gq_results *res = reach_run(&c, &cfg);
    static const char *const rn[3] = {"model", "aniso50", "isotropic"};
    for (int a = 0; RQ[a]; a++) {
        char k[128];
        snprintf(k, sizeof k, "loadshare_dynamic.%s_reachable", RQ[a]);
        const gq_value *u = gq_results_get(res, k);
        ck_assert_ptr_nonnull(u);
        int nrow = u->nrow * u->ncol == 2 ? 1 : u->nrow;
        ck_assert(nrow == 1 || u->ncol == 2);
        for (int w = 0; w < nrow; w++) {
            ck_assert(u->data[2 * w] <= u->data[2 * w + 1]);
            if (w) ck_assert(u->data[2 * w] > u->data[2 * w - 1]);   /* disjoint, ascending */
        }
        snprintf(k, sizeof k, "loadshare_dynamic.%s_reachable_outer", RQ[a]);
        double ou[2];
        res_pair(res, k, ou);
        double lo = INFINITY, hi = -INFINITY;
        for (int r = 0; r < 3; r++) {
            double v[2], o[2];
            snprintf(k, sizeof k, "loadshare_dynamic.%s_reachable_by_%s", RQ[a], rn[r]);
            res_pair(res, k, v);
            lo = fmin(lo, v[0]);
            hi = fmax(hi, v[1]);
            int inside = 0;
            for (int w = 0; w < nrow; w++)
                if (u->data[2 * w] <= v[0] && v[1] <= u->data[2 * w + 1]) inside = 1;
            ck_assert_msg(inside, "%s: reading %s [%g, %g] not inside the union", RQ[a], rn[r], v[0], v[1]);
            snprintf(k, sizeof k, "loadshare_dynamic.%s_reachable_outer_by_%s", RQ[a], rn[r]);
            res_pair(res, k, o);
            ck_assert(o[0] <= v[0] && v[1] <= o[1]);
            ck_assert(ou[0] <= o[0] && o[1] <= ou[1]);
            snprintf(k, sizeof k, "loadshare_dynamic.%s_reachable_argmax_by_%s", RQ[a], rn[r]);
            const gq_value *t = gq_results_get(res, k);
            ck_assert_msg(t && t->text && strstr(t->text, "supports "), "%s", k);
        }
        ck_assert_double_eq(u->data[0], lo);
        ck_assert_double_eq(u->data[2 * nrow - 1], hi);
    }
    gq_results_free(res);
}
END_TEST

/* dynamic_reachable_supports: the readings parsed, the model's always first;
** a bad reading, a bad fraction or a repeated reading is an input error
** naming file, line and key. */
START_TEST(test_readings_config)
{
    gq_case c;
    small_case(&c, 7680);
    gq_error err;
    gq_ls_dynamic_cfg *cfg = calloc(1, sizeof *cfg);
    ck_assert_ptr_nonnull(cfg);
    gq_ini *ini = gq_ini_alloc("case/model.ini");
    gq_ini_add(ini, "loadshare", "dynamic_reachable_supports", "isotropic, model, anisotropy:0.25", 12, &err);
    gq_error_clear(&err);
    ck_assert_int_eq(gq_ls_dynamic_cfg_parse(ini, &c, cfg, &err), GQ_OK);
    ck_assert_int_eq(cfg->n_reach_supports, 3);
    ck_assert_int_eq(cfg->reach_supports[0].reading, GQ_LS_SUPPORTS_MODEL);
    ck_assert_int_eq(cfg->reach_supports[1].reading, GQ_LS_SUPPORTS_ISOTROPIC);
    ck_assert_double_eq(cfg->reach_supports[1].anisotropy, 0.0);
    ck_assert_double_eq(cfg->reach_supports[2].anisotropy, 0.25);
    gq_ini_free(ini);
    ini = gq_ini_alloc("case/model.ini");
    ck_assert_int_eq(gq_ls_dynamic_cfg_parse(ini, &c, cfg, &err), GQ_OK);   /* default: the model alone */
    ck_assert_int_eq(cfg->n_reach_supports, 1);
    gq_ini_free(ini);
    static const char *const bad[] = {"model, rigid", "anisotropy:4.5", "anisotropy:1", "anisotropy:", "isotropic, isotropic",
                                      "anisotropy:0.5x", ",", NULL};
    for (int a = 0; bad[a]; a++) {
        ini = gq_ini_alloc("case/model.ini");
        gq_ini_add(ini, "loadshare", "dynamic_reachable_supports", bad[a], 7, &err);
        gq_error_clear(&err);
        ck_assert_msg(gq_ls_dynamic_cfg_parse(ini, &c, cfg, &err) == GQ_EINPUT, "'%s' accepted", bad[a]);
        ck_assert_str_eq(err.key, "loadshare.dynamic_reachable_supports");
        ck_assert_str_eq(err.file, "case/model.ini");
        ck_assert_int_eq(err.line, 7);
        gq_ini_free(ini);
    }
    free(cfg);
}
END_TEST

/* The bases of the analysis (at the step, at twice it, and one per further
** support reading) each on a thread of their own give the same results, bit
** for bit, as one after the other; and the moment-matched stiffness table
** shared by the bases at the step gives the same bits as each basis
** computing its own, and the first pass marched in slices of columns (the
** default) the same bits as the whole block at once. */
START_TEST(test_threaded_bases_bit_identical)
{
    gq_case c;
    gq_ls_dynamic_cfg cfg;
    const double an[3] = {1, 0, 0.5};
    reach_cfg(&c, &cfg, 3, an);   /* an anisotropic ring: the readings differ */
    gq_model *m = build(&c);
    cfg.estimate_unum = 1;
    gq_results *r[4];
    for (int k = 0; k < 4; k++) {
        cfg.serial_bases = k == 1;
        cfg.own_step_tables = k == 2;   /* each basis its own moment table: the shared one gives the same bits */
        cfg.whole_block_march = k == 3; /* pass 1 as one block: the slices give the same bits */
        r[k] = gq_results_alloc();
        gq_error err;
        gq_error_clear(&err);
        int rc = gq_analysis_loadshare_dynamic.run(&c, m, &cfg, r[k], &err);
        ck_assert_msg(rc == GQ_OK, "run: %s", err.msg);
    }
    int nnum = 0;
    for (int k = 1; k < 4; k++) {
        ck_assert_int_eq(r[0]->n, r[k]->n);
        for (int a = 0; a < r[0]->n; a++) {
            const gq_value *x = &r[0]->v[a], *y = gq_results_get(r[k], x->key);
            ck_assert_msg(y != NULL, "%s missing", x->key);
            if (!x->data) continue;
            ck_assert_int_eq(x->nrow * x->ncol, y->nrow * y->ncol);
            ck_assert_msg(memcmp(x->data, y->data, sizeof(double) * (size_t)(x->nrow * x->ncol)) == 0,
                          "%s differs between threaded and %s bases", x->key,
                          k == 1 ? "serial" : k == 2 ? "own-table" : "whole-block");
            nnum++;
        }
    }
    ck_assert(nnum > 40);
    ck_assert(res_scalar(r[0], "loadshare_dynamic.s1_max.u_num") > 0);
    ck_assert(gq_results_get(r[0], "loadshare_dynamic.s1_max_reachable_by_isotropic") != NULL);
    ck_assert(gq_results_get(r[0], "loadshare_dynamic.s1_max_reachable_by_aniso50") != NULL);
    for (int k = 0; k < 4; k++) gq_results_free(r[k]);
    gq_model_free(m);
}
END_TEST

/* A step spanning two output samples (floquet_samples_per_step = 2, the
** records between the steps by cubic Hermite): RK4's order 4 observed
** against a 16x finer step (the error at the step and at half of it), and
** the coefficients within the u_num the analysis publishes for that step. */
START_TEST(test_long_step_order)
{
    gq_case c;
    gq_ls_dynamic_cfg cfg;
    tv_case(&c, &cfg);
    gq_model *m = build(&c);
    cfg.samples_per_cycle = 128;   /* |lambda|_max dt about 0.34 */
    gq_ls_dynamic_out o[4];
    /* steps: 2 dt (Hermite between), dt, dt / 2, dt / 8 (the reference) */
    const int sps[4] = {2, 1, 1, 1}, sub[4] = {1, 1, 2, 8};
    for (int k = 0; k < 4; k++) {
        cfg.samples_per_step = sps[k];
        cfg.substeps = sub[k];
        run(&c, m, &cfg, &o[k]);
        ck_assert_int_eq(o[k].floquet, 1);
        ck_assert_int_eq(o[k].nt, o[0].nt);
    }
    const ls_basis *b0 = o[0].basis;
    ck_assert_int_eq(b0->samples_per_step, 2);
    ck_assert_msg(o[0].lam_max_h > 0.5 && o[0].lam_max_h < 1.0, "|lambda|h %g", o[0].lam_max_h);
    const ls_basis *b1 = o[1].basis;
    ck_assert(fabs(b0->h_s - 2 * b1->h_s) < 1e-12 * b0->h_s);
    double e2 = max_diff(&o[0], &o[3]), e1 = max_diff(&o[1], &o[3]), eh = max_diff(&o[2], &o[3]);
    ck_assert_msg(max_dev(&o[3]) > 1e-3, "the case must share unevenly: %g", max_dev(&o[3]));
    ck_assert_msg(e2 > 0 && e1 > 0 && eh > 0, "errors %g %g %g", e2, e1, eh);
    ck_assert_msg(e2 / e1 > 6 && e1 / eh > 8, "order: errors %g (2 dt), %g (dt), %g (dt / 2)", e2, e1, eh);
    /* the force records too (every sample, Hermite ones included) */
    double fbig = 0, d2 = 0, d1 = 0;
    for (size_t a = 0; a < (size_t)o[0].nt * o[0].n_mesh; a++) {
        fbig = fmax(fbig, fabs(o[3].F_N[a]));
        d2 = fmax(d2, fabs(o[0].F_N[a] - o[3].F_N[a]));
        d1 = fmax(d1, fabs(o[1].F_N[a] - o[3].F_N[a]));
    }
    ck_assert_msg(d2 / d1 > 6, "force records: %g (2 dt) vs %g (dt) of %g", d2, d1, fbig);
    for (int k = 0; k < 4; k++) gq_ls_dynamic_out_clear(&o[k]);
    /* u_num at the long step covers its error */
    cfg.samples_per_step = 2;
    cfg.substeps = 1;
    cfg.estimate_unum = 1;
    gq_results *res = gq_results_alloc();
    gq_error err;
    gq_error_clear(&err);
    int rc = gq_analysis_loadshare_dynamic.run(&c, m, &cfg, res, &err);
    ck_assert_msg(rc == GQ_OK, "run: %s", err.msg);
    double u = res_scalar(res, "loadshare_dynamic.s1_max.u_num");
    ck_assert_msg(u >= e2, "u_num %g below the error %g", u, e2);
    gq_results_free(res);
    gq_model_free(m);
}
END_TEST

Suite *suite_lsdyn(void)
{
    Suite *s = suite_create("lsdyn");
    TCase *tr = tcase_create("readings");
    tcase_set_timeout(tr, 120);
    tcase_add_test(tr, test_readings_config);
    tcase_add_test(tr, test_reading_is_the_case_with_those_supports);
    tcase_add_test(tr, test_union_of_readings);
    suite_add_tcase(s, tr);
    TCase *tc = tcase_create("supports");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, test_rotated_matrix);
    tcase_add_test(tc, test_rotating_body_fixed_frame);
    tcase_add_test(tc, test_model_frame_terms);
    tcase_add_test(tc, test_support_frame);
    suite_add_tcase(s, tc);
    tc = tcase_create("invariants");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, test_no_errors_exactly_one);
    tcase_add_test(tc, test_identical_planets_cancel);
    suite_add_tcase(s, tc);
    tc = tcase_create("convergence");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, test_window_and_convergence);
    tcase_add_test(tc, test_shooting_vs_direct);
    tcase_add_test(tc, test_intervals);
    suite_add_tcase(s, tc);
    tc = tcase_create("floquet");
    tcase_set_timeout(tc, 300);
    tcase_add_test(tc, test_floquet_vs_arkode);
    tcase_add_test(tc, test_superposition);
    tcase_add_test(tc, test_reachable_and_unum);
    tcase_add_test(tc, test_reachable_conditioned);
    tcase_add_test(tc, test_threaded_bases_bit_identical);
    tcase_add_test(tc, test_long_step_order);
    suite_add_tcase(s, tc);
    return s;
}
