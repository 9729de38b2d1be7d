/*
** test_loadshare.c -- the error model, static and dynamic load sharing and
** the Monte Carlo of manufacturing errors (src/model/errors.c,
** src/analyses/loadshare_*.c, montecarlo.c), against their invariants:
** no errors -> every coefficient 1; coefficients of a stage sum to N; a
** floating sun with 3 planets shares equally whatever the errors; a single
** error gives a linear coefficient; the loads balance the torques; the
** dynamic model at near-zero speed and constant stiffness is the static one;
** the Monte Carlo does not depend on the thread count.
*/
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_analysis.h"
#include "gq_loadshare.h"
#include "gq_model.h"
#include "fixtures.h"

/* The consistent 18 / 27 / 72 stage of tests/unit/fixtures.c. */
static void stage_case(gq_stage_case *s)
{
    gqt_stage_18_27_72(s);
}

static void test_case(gq_case *c, int stages, double rpm)
{
    memset(c, 0, sizeof *c);
    snprintf(c->name, sizeof c->name, "ls%d", stages);
    c->n_stages = stages;
    for (int j = 0; j < stages; j++) stage_case(&c->stage[j]);
    if (stages > 1) {
        /* a second stage of other tooth numbers: z = 17 / 31 / 79 (assembles: 96/3) */
        gq_stage_case *s = &c->stage[1];
        double a = s->alpha_s_rad, mod = 3e-3;
        s->geom.module_m = mod;
        s->geom.sun.z = 17;
        s->geom.planet.z = 31;
        s->geom.ring.z = 79;
        s->r_s_m = 17 * mod / 2 * cos(a);
        s->r_p_m = 31 * mod / 2 * cos(a);
        s->r_r_m = 79 * mod / 2 * cos(a);
        s->r_c_m = (17 + 31) * mod / 2;
        s->m_s_kg = 0.8; s->j_s_kg = 0.7;
        s->m_c_kg = 9.0; s->j_c_kg = 10.0;
        c->k_couple_Nm_per_rad[0] = 2e5;
    }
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

static void static_cfg(gq_ls_static_cfg *cfg, int stages)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->errors.n_stages = stages;
    cfg->positions_per_rev = 360;
    cfg->curve_revs = 100;
    cfg->max_positions = 10000000;
}

/* Sweep stage j of case c with cfg; returns the stage result (curve owned). */
static void sweep(const gq_case *c, const gq_model *m, const gq_ls_static_cfg *cfg,
                  const gq_ls_supports *sup, int j, gq_ls_static_stage *st, gq_ls_static **sout)
{
    gq_error err;
    gq_error_clear(&err);
    gq_kinematics k;
    ck_assert_int_eq(gq_kinematics_from_case(c, m, &k, &err), GQ_OK);
    gq_ls_static *s = NULL;
    int rc = gq_ls_static_alloc(c, m, sup, &s, &err);
    ck_assert_msg(rc == GQ_OK, "static alloc: %s", err.msg);
    rc = gq_ls_static_sweep(c, m, s, &k, cfg, j, st, &err);
    ck_assert_msg(rc == GQ_OK, "sweep: %s", err.msg);
    if (sout) *sout = s; else gq_ls_static_free(s);
}

/* A mixed error set on stage j: every kind of error. */
static void all_errors(gq_stage_errors *e)
{
    e->sun.e_m = 10e-6; e->sun.phase_rad = 0.3;
    e->ring.e_m = 8e-6; e->ring.phase_rad = 1.1;
    e->carrier.e_m = 5e-6; e->carrier.phase_rad = -0.7;
    for (int i = 0; i < 3; i++) {
        e->planet[i].e_m = (6 + 2 * i) * 1e-6;
        e->planet[i].phase_rad = 0.9 * i;
        e->pin_r_m[i] = (i - 1) * 4e-6;
        e->pin_t_m[i] = (2 - i) * 3e-6;
    }
}

/* ------------------------------------------------------------ error model */

START_TEST(test_kinematics)
{
    gq_case c;
    test_case(&c, 2, 7680);
    gq_model *m = build(&c);
    gq_kinematics k;
    ck_assert_int_eq(gq_kinematics_from_case(&c, m, &k, NULL), GQ_OK);
    /* ring held: carrier = 1 / (1 + z_r / z_s) */
    ck_assert_double_eq_tol(k.carrier[0], 1.0 / 5.0, 1e-15);
    ck_assert_double_eq_tol(k.carrier[1], 1.0 / 5.0 / (1.0 + 79.0 / 17.0), 1e-15);
    /* planet spin relative to the carrier: -carrier z_r / z_p (rolls in the ring) */
    ck_assert_double_eq_tol(k.planet_rel[0], -k.carrier[0] * 72.0 / 27.0, 1e-15);
    /* mesh cycles per input rad agree with the model's mesh frequency */
    ck_assert_double_eq_tol(k.mesh_cycles[0] * c.input_speed_rad_s, m->f_mesh_hz[0], 1e-9 * m->f_mesh_hz[0]);
    ck_assert_double_eq_tol(k.mesh_cycles[1] * c.input_speed_rad_s, m->f_mesh_hz[1], 1e-9 * m->f_mesh_hz[1]);
    gq_errors e;
    memset(&e, 0, sizeof e);
    e.n_stages = 2;
    e.stage[0].sun.e_m = 1e-6;
    ck_assert_double_eq(gq_errors_hunting_revs(&e, &k, 0), 1.0);   /* 18 | 72 */
    e.stage[0].planet[1].e_m = 1e-6;
    ck_assert_double_eq(gq_errors_hunting_revs(&e, &k, 0), 3.0);   /* 27 / gcd(27, 72) */
    e.stage[1].sun.e_m = 1e-6;
    e.stage[1].planet[0].e_m = 1e-6;
    ck_assert_double_eq(gq_errors_hunting_revs(&e, &k, 1), 17.0 * 31.0);
    gq_model_free(m);
}
END_TEST

/* A sun eccentricity E projects on sun mesh i as E sin(psi_si - phi) with
** phi its angle in the carrier frame (eq. 8: b_x = sin psi_si, b_y = -cos psi_si),
** and a pin error on the planet's meshes through (sin a, cos a) / (-sin a, cos a). */
START_TEST(test_error_projection)
{
    gq_case c;
    test_case(&c, 1, 7680);
    gq_model *m = build(&c);
    gq_kinematics k;
    gq_kinematics_from_case(&c, m, &k, NULL);
    gq_errors e;
    memset(&e, 0, sizeof e);
    e.n_stages = 1;
    e.stage[0].sun.e_m = 10e-6;
    e.stage[0].sun.phase_rad = 0.4;
    e.stage[0].pin_t_m[2] = 3e-6;
    double th = 1.7, d[6], dd[6];
    gq_errors_mesh(&e, m, &k, th, d, dd);
    double a = c.stage[0].alpha_s_rad;
    for (int i = 0; i < 3; i++) {
        double phi = 0.4 + k.sun_rel[0] * th, psi_si = c.stage[0].psi_rad[i] - a;
        double expect = -10e-6 * sin(psi_si - phi) - (i == 2 ? 3e-6 * cos(a) : 0);
        ck_assert_double_eq_tol(d[i], expect, 1e-18);
        ck_assert_double_eq_tol(dd[i], 10e-6 * cos(psi_si - phi) * k.sun_rel[0], 1e-18);
        ck_assert_double_eq_tol(d[3 + i], i == 2 ? -3e-6 * cos(a) : 0, 1e-18);
    }
    gq_model_free(m);
}
END_TEST

/* ---------------------------------------------------------------- static */

START_TEST(test_static_no_errors)
{
    gq_case c;
    test_case(&c, 2, 7680);
    gq_model *m = build(&c);
    gq_ls_static_cfg cfg;
    static_cfg(&cfg, 2);
    for (int j = 0; j < 2; j++) {
        gq_ls_static_stage st;
        sweep(&c, m, &cfg, NULL, j, &st, NULL);
        ck_assert_double_eq_tol(st.omega_max, 1.0, 1e-9);
        ck_assert_double_eq_tol(st.omega_min, 1.0, 1e-9);
        ck_assert_double_eq_tol(st.bound, 1.0, 1e-9);
        free(st.curve);
    }
    gq_model_free(m);
}
END_TEST

START_TEST(test_static_sum_and_balance)
{
    gq_case c;
    test_case(&c, 2, 7680);
    gq_model *m = build(&c);
    gq_ls_static_cfg cfg;
    static_cfg(&cfg, 2);
    all_errors(&cfg.errors.stage[0]);
    all_errors(&cfg.errors.stage[1]);
    cfg.revs = 2;
    gq_ls_static *s = NULL;
    for (int j = 0; j < 2; j++) {
        gq_ls_static_stage st;
        sweep(&c, m, &cfg, NULL, j, &st, &s);
        ck_assert_msg(st.omega_max > 1.001, "errors must unbalance stage %d (%g)", j + 1, st.omega_max);
        for (long p = 0; p < st.ncurve; p++) {
            double sum = 0;
            for (int i = 0; i < 3; i++) sum += st.curve[p * 4 + 1 + i];
            ck_assert_double_eq_tol(sum, 3.0, 1e-9);
        }
        /* eq. 29: sum W_spi r_s = T_s at every position */
        ck_assert_msg(st.torque_balance_rel < 1e-9, "balance %g", st.torque_balance_rel);
        /* eq. 30: W_rpi = W_spi (no planet torsional support) */
        ck_assert_msg(st.ring_sun_rel < 1e-9, "ring/sun %g", st.ring_sun_rel);
        /* the supremum over phases bounds the sweep */
        ck_assert(st.bound >= st.omega_max - 1e-12);
        free(st.curve);
        if (j == 0) {
            ck_assert_double_eq_tol(s->torque_sun_Nm[0], c.input_torque_Nm, 1e-12);
            /* the coupling torque (from its deflection) equals the carrier torque from the
            ** planets' tangential bearing forces, r_c (W_s cos a_s + W_r cos a_r) per planet */
            double W[12], d[12];
            gq_kinematics k;
            gq_kinematics_from_case(&c, m, &k, NULL);
            gq_errors_mesh(&cfg.errors, m, &k, 0.37, d, NULL);
            gq_ls_static_loads(s, d, W);
            double tc = 0;
            for (int i = 0; i < 3; i++)
                tc += c.stage[0].r_c_m * (W[i] * cos(c.stage[0].alpha_s_rad) + W[3 + i] * cos(c.stage[0].alpha_r_rad));
            ck_assert_double_eq_tol(s->torque_sun_Nm[1], tc, 1e-9 * tc);
            /* consistent geometry: T (1 + z_r / z_s) */
            ck_assert_double_eq_tol(tc, c.input_torque_Nm * 5.0, 1e-9 * tc);
        }
        gq_ls_static_free(s);
    }
    gq_model_free(m);
}
END_TEST

START_TEST(test_static_floating_sun)
{
    gq_case c;
    test_case(&c, 1, 7680);
    c.stage[0].k_sx = c.stage[0].k_sy = 0;
    gq_model *m = build(&c);
    gq_ls_static_cfg cfg;
    static_cfg(&cfg, 1);
    all_errors(&cfg.errors.stage[0]);
    gq_ls_static_stage st;
    sweep(&c, m, &cfg, NULL, 0, &st, NULL);
    ck_assert_double_eq_tol(st.omega_max, 1.0, 1e-9);
    ck_assert_double_eq_tol(st.omega_min, 1.0, 1e-9);
    free(st.curve);
    /* the same through the demonstration switch on a supported sun */
    gq_model_free(m);
    test_case(&c, 1, 7680);
    m = build(&c);
    gq_ls_supports fl = {0, 1, 0, 0, 0.0, 0};
    sweep(&c, m, &cfg, &fl, 0, &st, NULL);
    ck_assert_double_eq_tol(st.omega_max, 1.0, 1e-9);
    free(st.curve);
    /* four planets with a floating sun do not share equally */
    gq_model_free(m);
    test_case(&c, 1, 7680);
    c.stage[0].n_planets = 4;
    for (int i = 0; i < 4; i++) {
        c.stage[0].psi_rad[i] = GQ_PI / 2 * i;
        c.stage[0].k_sp_N_per_m[i] = 5e8;
        c.stage[0].k_rp_N_per_m[i] = 6e8;
    }
    m = build(&c);
    cfg.errors.stage[0].pin_t_m[3] = 5e-6;
    sweep(&c, m, &cfg, &fl, 0, &st, NULL);
    ck_assert_msg(st.omega_max > 1.001, "4 planets, floating sun: %g", st.omega_max);
    free(st.curve);
    gq_model_free(m);
}
END_TEST

START_TEST(test_static_linear)
{
    gq_case c;
    test_case(&c, 1, 7680);
    gq_model *m = build(&c);
    gq_ls_static_cfg cfg;
    static_cfg(&cfg, 1);
    double dev[3];
    for (int q = 0; q < 3; q++) {
        cfg.errors.stage[0].sun.e_m = (q + 1) * 1e-6;
        gq_ls_static_stage st;
        sweep(&c, m, &cfg, NULL, 0, &st, NULL);
        dev[q] = st.omega_max - 1.0;
        free(st.curve);
    }
    ck_assert_msg(dev[0] > 1e-5, "1 um sun eccentricity: Omega - 1 = %g", dev[0]);
    ck_assert_double_eq_tol(dev[1], 2 * dev[0], 1e-9 * dev[0] + 1e-13);
    ck_assert_double_eq_tol(dev[2], 3 * dev[0], 1e-9 * dev[0] + 1e-13);
    /* one rotating error: the sweep over its period reaches the phase supremum */
    cfg.errors.stage[0].sun.e_m = 1e-6;
    gq_ls_static_stage st;
    sweep(&c, m, &cfg, NULL, 0, &st, NULL);
    ck_assert_double_eq_tol(st.omega_max - 1, st.bound - 1, 1e-3 * (st.bound - 1));
    free(st.curve);
    gq_model_free(m);
}
END_TEST

/* --------------------------------------------------------------- dynamic */

static void dynamic_cfg(gq_ls_dynamic_cfg *cfg, int stages)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->errors.n_stages = stages;
    cfg->revs = 1;
    cfg->transient_s = 0;
    cfg->rtol = 1e-8;
    cfg->atol = 1e-14;
    cfg->samples_per_cycle = 16;
    cfg->support_zeta = 0.02;
    cfg->force_cycles = 2;
    cfg->speed_scale = 1;
}

START_TEST(test_dynamic_no_errors)
{
    gq_case c;
    test_case(&c, 2, 7680);
    gq_model *m = build(&c);
    gq_ls_dynamic_cfg cfg;
    dynamic_cfg(&cfg, 2);
    cfg.revs = 0.2;
    gq_ls_dynamic_out o;
    gq_error err;
    gq_error_clear(&err);
    int rc = gq_ls_dynamic_run(&c, m, &cfg, &o, &err);
    ck_assert_msg(rc == GQ_OK, "dynamic: %s", err.msg);
    for (int j = 0; j < 2; j++) {
        ck_assert_int_ge(o.ncycle[j], 2);
        for (int kind = 0; kind < 2; kind++)
            for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(o.pi[j][kind][i], 1.0, 1e-9);
    }
    gq_ls_dynamic_out_clear(&o);
    gq_model_free(m);
}
END_TEST

/* Near-zero speed, constant stiffness: every error varies far below the natural
** frequencies, so the dynamic mesh forces are the static loads at each instant
** and eq. 34-37 give the static coefficients. */
START_TEST(test_dynamic_quasi_static)
{
    gq_case c;
    test_case(&c, 1, 76.8);  /* 1 % of the flagship's input speed */
    gq_model *m = build(&c);
    gq_ls_dynamic_cfg cfg;
    dynamic_cfg(&cfg, 1);
    cfg.revs = 0.1;
    all_errors(&cfg.errors.stage[0]);
    gq_ls_dynamic_out o;
    gq_error err;
    gq_error_clear(&err);
    int rc = gq_ls_dynamic_run(&c, m, &cfg, &o, &err);
    ck_assert_msg(rc == GQ_OK, "dynamic: %s", err.msg);
    gq_kinematics k;
    gq_kinematics_from_case(&c, m, &k, NULL);
    gq_ls_supports sup = {1, 0, 0, 0, 0.0, 0};
    gq_ls_static *s = NULL;
    ck_assert_int_eq(gq_ls_static_alloc(&c, m, &sup, &s, NULL), GQ_OK);
    double d[6], W[6], dmax = 0, omax = 0, wmean = c.input_torque_Nm / (3 * c.stage[0].r_s_m);
    double bmax[64][2][3];
    int ncyc = o.ncycle[0];
    ck_assert_int_gt(ncyc, 3);
    ck_assert_int_le(ncyc, 64);
    for (int a = 0; a < 64; a++)
        for (int b = 0; b < 2; b++)
            for (int i = 0; i < 3; i++) bmax[a][b][i] = -INFINITY;
    for (long p = 0; p < o.nt; p++) {
        gq_errors_mesh(&cfg.errors, m, &k, c.input_speed_rad_s * o.t_s[p], d, NULL);
        gq_ls_static_loads(s, d, W);
        double om_s[3], om_d[3];
        gq_ls_static_omega(m, &c, 0, W, om_s);
        gq_ls_static_omega(m, &c, 0, o.F_N + p * 6, om_d);
        long cy = (long)floor((o.t_s[p] - o.t0_s) / o.mesh_period_s[0] + 1e-12);
        for (int e = 0; e < 6; e++) {
            double dv = fabs(o.F_N[p * 6 + e] - W[e]) / wmean;
            if (dv > dmax) dmax = dv;
            if (cy < ncyc && W[e] > bmax[cy][e / 3][e % 3]) bmax[cy][e / 3][e % 3] = W[e];
        }
        for (int i = 0; i < 3; i++)
            if (fabs(om_s[i] - om_d[i]) > omax) omax = fabs(om_s[i] - om_d[i]);
    }
    ck_assert_msg(dmax < 1e-3, "dynamic vs static mesh force: %g of the mean load", dmax);
    ck_assert_msg(omax < 1e-3, "dynamic vs static Omega: %g", omax);
    /* eq. 34-37 on the static loads give the dynamic Pi */
    for (int kind = 0; kind < 2; kind++)
        for (int i = 0; i < 3; i++) {
            double pi = 1;
            for (int cy = 0; cy < ncyc; cy++) {
                double sum = bmax[cy][kind][0] + bmax[cy][kind][1] + bmax[cy][kind][2];
                double b = 3 * bmax[cy][kind][i] / sum;
                if (fabs(b - 1) + 1 > pi) pi = fabs(b - 1) + 1;
            }
            ck_assert_msg(pi > 1.01, "errors must show (%g)", pi);
            ck_assert_msg(fabs(pi - o.pi[0][kind][i]) < 1e-3, "Pi static %g dynamic %g",
                          pi, o.pi[0][kind][i]);
        }
    gq_ls_static_free(s);
    gq_ls_dynamic_out_clear(&o);
    gq_model_free(m);
}
END_TEST

/* ----------------------------------------------------------- Monte Carlo */

static void mc_cfg(gq_mc_cfg *cfg, int stages, long n)
{
    memset(cfg, 0, sizeof *cfg);
    static_cfg(&cfg->st, stages);
    cfg->samples = n;
    cfg->seed = 12345;
    cfg->bins = 10;
    for (int j = 0; j < stages; j++)
        cfg->tol_e_s_m[j] = cfg->tol_e_p_m[j] = cfg->tol_e_r_m[j] = cfg->tol_e_c_m[j] =
            cfg->tol_pin_m[j] = 10e-6;
}

START_TEST(test_mc_threads)
{
    gq_case c;
    test_case(&c, 2, 7680);
    gq_model *m = build(&c);
    for (int dist = 0; dist < 2; dist++) {
        gq_mc_cfg cfg;
        mc_cfg(&cfg, 2, 2000);
        cfg.distribution = dist;
        double *a = calloc(2 * 2000, sizeof(double)), *b = calloc(2 * 2000, sizeof(double));
        cfg.threads = 1;
        ck_assert_int_eq(gq_mc_run(&c, m, &cfg, a, NULL), GQ_OK);
        cfg.threads = 2;
        ck_assert_int_eq(gq_mc_run(&c, m, &cfg, b, NULL), GQ_OK);
        ck_assert_msg(memcmp(a, b, sizeof(double) * 4000) == 0, "1 and 2 threads differ");
        gq_mc_summary s1;
        ck_assert_int_eq(gq_mc_stats(a, 2000, 2, 0, &s1), GQ_OK);
        ck_assert(s1.min >= 1.0 && s1.mean > s1.min && s1.p95 > s1.mean && s1.max >= s1.p95);
        /* another seed gives another set */
        cfg.seed = 54321;
        ck_assert_int_eq(gq_mc_run(&c, m, &cfg, b, NULL), GQ_OK);
        ck_assert(memcmp(a, b, sizeof(double) * 4000) != 0);
        free(a);
        free(b);
    }
    gq_model_free(m);
}
END_TEST

START_TEST(test_mc_draw)
{
    gq_case c;
    test_case(&c, 2, 7680);
    gq_mc_cfg cfg;
    mc_cfg(&cfg, 2, 10);
    cfg.tol_pin_m[1] = 3e-6;
    double maxe = 0, maxp = 0;
    for (unsigned long long a = 0; a < 500; a++) {
        gq_errors e, e2;
        gq_mc_draw(&cfg, &c, a, &e);
        gq_mc_draw(&cfg, &c, a, &e2);
        ck_assert(memcmp(&e, &e2, sizeof e) == 0);  /* a sample depends on (seed, index) only */
        for (int i = 0; i < 3; i++) {
            ck_assert(e.stage[0].planet[i].e_m >= 0 && e.stage[0].planet[i].e_m <= 10e-6);
            ck_assert(fabs(e.stage[1].pin_r_m[i]) <= 3e-6);
            if (e.stage[0].planet[i].e_m > maxe) maxe = e.stage[0].planet[i].e_m;
            if (fabs(e.stage[1].pin_t_m[i]) > maxp) maxp = fabs(e.stage[1].pin_t_m[i]);
        }
    }
    ck_assert(maxe > 9.5e-6 && maxp > 2.9e-6);   /* the draws fill the tolerance */
    /* zero tolerances: every coefficient is 1 */
    gq_model *m = build(&c);
    for (int j = 0; j < 2; j++)
        cfg.tol_e_s_m[j] = cfg.tol_e_p_m[j] = cfg.tol_e_r_m[j] = cfg.tol_e_c_m[j] = cfg.tol_pin_m[j] = 0;
    double co[20];
    ck_assert_int_eq(gq_mc_run(&c, m, &cfg, co, NULL), GQ_OK);
    for (int a = 0; a < 20; a++) ck_assert_double_eq_tol(co[a], 1.0, 1e-9);
    gq_model_free(m);
}
END_TEST

/* ---------------------------------------------------- case input, analyses */

START_TEST(test_parse_and_run)
{
    gq_case c;
    test_case(&c, 1, 7680);
    gq_model *m = build(&c);
    gq_error err;
    gq_error_clear(&err);
    gq_ini *ini = gq_ini_alloc("case/model.ini");
    ck_assert_int_eq(gq_ini_add(ini, "errors.1", "e_s_um", "10", 3, &err), GQ_OK);
    ck_assert_int_eq(gq_ini_add(ini, "errors.1", "phase_s_deg", "30", 4, &err), GQ_OK);
    ck_assert_int_eq(gq_ini_add(ini, "errors.1", "pin_t_um", "1, -2, 3", 5, &err), GQ_OK);
    ck_assert_int_eq(gq_ini_add(ini, "errors.1", "e_p_um", "4", 6, &err), GQ_OK);
    ck_assert_int_eq(gq_ini_add(ini, "loadshare", "positions_per_rev", "90", 8, &err), GQ_OK);
    gq_ls_static_cfg cfg;
    int rc = gq_ls_static_cfg_parse(ini, &c, &cfg, &err);
    ck_assert_msg(rc == GQ_OK, "parse: %s", err.msg);
    ck_assert_double_eq_tol(cfg.errors.stage[0].sun.e_m, 10e-6, 1e-18);
    ck_assert_double_eq_tol(cfg.errors.stage[0].sun.phase_rad, GQ_PI / 6, 1e-15);
    ck_assert_double_eq_tol(cfg.errors.stage[0].pin_t_m[1], -2e-6, 1e-18);
    ck_assert_double_eq_tol(cfg.errors.stage[0].planet[2].e_m, 4e-6, 1e-18);
    ck_assert_int_eq(cfg.positions_per_rev, 90);
    ck_assert_int_eq(gq_ini_check_unused(ini, &err), GQ_OK);

    /* the analysis hook publishes what the sweep computes */
    gq_results *res = gq_results_alloc();
    rc = gq_analysis_loadshare_static.run(&c, m, &cfg, res, &err);
    ck_assert_msg(rc == GQ_OK, "run: %s", err.msg);
    gq_ls_static_stage st;
    sweep(&c, m, &cfg, NULL, 0, &st, NULL);
    ck_assert_double_eq(gq_results_scalar(res, "loadshare_static.s1_max", NAN), st.omega_max);
    ck_assert_double_eq_tol(gq_results_scalar(res, "loadshare_static.s1_max_floating_sun", NAN), 1.0, 1e-9);
    const gq_value *v = gq_results_get(res, "loadshare_static.s1_omega");
    ck_assert_ptr_nonnull(v);
    ck_assert_int_eq(v->ncol, 4);
    ck_assert_int_eq(v->nrow, 90);
    ck_assert_str_eq(v->col_names[1], "Omega_1 [-]");
    ck_assert_ptr_nonnull(gq_results_get(res, "loadshare_static.model_choice"));
    free(st.curve);
    gq_results_free(res);
    gq_ini_free(ini);

    /* a list of the wrong length names its key and line */
    ini = gq_ini_alloc("case/model.ini");
    gq_ini_add(ini, "errors.1", "e_p_um", "1, 2", 7, &err);
    rc = gq_ls_static_cfg_parse(ini, &c, &cfg, &err);
    ck_assert_int_eq(rc, GQ_EINPUT);
    ck_assert_str_eq(err.key, "errors.1.e_p");
    ck_assert_int_eq(err.line, 7);
    gq_ini_free(ini);
    /* a negative eccentricity is refused */
    ini = gq_ini_alloc("case/model.ini");
    gq_ini_add(ini, "errors.1", "e_r_um", "-1", 2, &err);
    ck_assert_int_eq(gq_ls_static_cfg_parse(ini, &c, &cfg, &err), GQ_EINPUT);
    gq_ini_free(ini);
    gq_model_free(m);
}
END_TEST

Suite *suite_loadshare(void)
{
    Suite *s = suite_create("loadshare");
    TCase *tc = tcase_create("errors");
    tcase_add_test(tc, test_kinematics);
    tcase_add_test(tc, test_error_projection);
    suite_add_tcase(s, tc);
    tc = tcase_create("static");
    tcase_add_test(tc, test_static_no_errors);
    tcase_add_test(tc, test_static_sum_and_balance);
    tcase_add_test(tc, test_static_floating_sun);
    tcase_add_test(tc, test_static_linear);
    suite_add_tcase(s, tc);
    tc = tcase_create("dynamic");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_dynamic_no_errors);
    tcase_add_test(tc, test_dynamic_quasi_static);
    suite_add_tcase(s, tc);
    tc = tcase_create("montecarlo");
    tcase_add_test(tc, test_mc_threads);
    tcase_add_test(tc, test_mc_draw);
    suite_add_tcase(s, tc);
    tc = tcase_create("analyses");
    tcase_add_test(tc, test_parse_and_run);
    suite_add_tcase(s, tc);
    return s;
}
