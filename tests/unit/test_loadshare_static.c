/*
** test_loadshare_static.c -- the static load-sharing analysis on small cases
** independent of the flagship: the support readings (model, rigid,
** floating), the invariants under each (no errors -> 1, the Omegas sum to N,
** ring load = sun load, floating sun -> exactly 1 with three planets),
** identical planet phases cancel, the exact 1/T scaling of the excess, the
** phase interval (its max is attained and exceeds every sampled phase set,
** its min is attained and never above the case's value) and the reachable
** set of the analysis; the rigorous phase bounds (against a dense phase grid
** and a carrier eccentricity's closed form), the reachable set conditioned
** on the one load calibration (every admissible input inside its outer set)
** and its configuration errors; and an independent static model written here (one
** stage, fixed-frame Cartesian coordinates, eccentricities as centre offsets
** that only the meshes see, rigid bearings as constraints) agreeing with the
** analysis within 1 % of the excess on a small case and on the flagship's
** stages.
*/
#include <check.h>
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_analysis.h"
#include "gq_case.h"
#include "gq_ini.h"
#include "gq_loadshare.h"
#include "gq_model.h"
#include "fixtures.h"
#include "../../src/analyses/loadshare_box.h"

/* One consistent stage, module 2 mm, z = 18 / 27 / 72, 20 deg (Lin & Parker
** order of masses and stiffnesses); hunting period 3 carrier revolutions. */
static void one_stage(gq_case *c)
{
    memset(c, 0, sizeof *c);
    snprintf(c->name, sizeof c->name, "ls_static");
    snprintf(c->model_path, sizeof c->model_path, "test/model.ini");
    c->n_stages = 1;
    gq_stage_case *s = &c->stage[0];
    gqt_stage_18_27_72(s);   /* then anisotropic supports */
    s->k_sx = 1e8; s->k_sy = 0.6e8;
    s->k_rx = 2e8; s->k_ry = 1e8;
    s->k_cx = s->k_cy = 1e8;
    s->k_pr = 1e8; s->k_pt = 2e8;
    c->input_speed_rad_s = 7680 * 2.0 * GQ_PI / 60.0;
    c->input_torque_Nm = 50.0;
    c->damping.mesh_zeta = 0.05;
    c->damping.modal_zeta = 0.02;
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

static void cfg_init(gq_ls_static_cfg *cfg, int reading)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->errors.n_stages = 1;
    cfg->positions_per_rev = 360;
    cfg->curve_revs = 100;
    cfg->max_positions = 10000000;
    cfg->interval_positions_per_rev = 90;
    cfg->interval_max_eval = 1500;
    cfg->supports.reading = reading;
    if (reading == GQ_LS_SUPPORTS_FLOATING)
        cfg->supports.floating = GQ_LS_FLOAT_BIT(0, GQ_MEMBER_SUN);
}

/* Every kind of error on stage 1. */
static void errors_all(gq_stage_errors *e)
{
    e->sun.e_m = 10e-6; e->sun.phase_rad = 0.3;
    e->ring.e_m = 8e-6; e->ring.phase_rad = 1.1;
    for (int i = 0; i < 3; i++) {
        e->planet[i].e_m = (6 + 2 * i) * 1e-6;
        e->planet[i].phase_rad = 0.9 * i;
    }
    e->pin_t_m[1] = 3e-6;
}

typedef struct run {
    gq_kinematics k;
    gq_ls_static *s;
    gq_ls_static_stage st;
} run;

static void run_static(const gq_case *c, const gq_model *m, const gq_ls_static_cfg *cfg, run *r)
{
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_kinematics_from_case(c, m, &r->k, &err), GQ_OK);
    int rc = gq_ls_static_alloc(c, m, &cfg->supports, &r->s, &err);
    ck_assert_msg(rc == GQ_OK, "static alloc: %s", err.msg);
    rc = gq_ls_static_sweep(c, m, r->s, &r->k, cfg, 0, &r->st, &err);
    ck_assert_msg(rc == GQ_OK, "sweep: %s", err.msg);
}

static void run_free(run *r)
{
    gq_ls_static_free(r->s);
    free(r->st.curve);
}

/* --------------------------------------------------------------- supports */

START_TEST(test_supports_parse)
{
    gq_case c;
    one_stage(&c);
    c.n_stages = 2;
    c.stage[1] = c.stage[0];
    gq_error err;
    gq_error_clear(&err);
    gq_ls_supports sup;
    gq_ini *ini = gq_ini_alloc("case/model.ini");
    ck_assert_int_eq(gq_ls_supports_parse(ini, &c, "loadshare", "static_", &sup, &err), GQ_OK);
    ck_assert_int_eq(sup.reading, GQ_LS_SUPPORTS_MODEL);
    gq_ini_free(ini);

    ini = gq_ini_alloc("case/model.ini");
    gq_ini_add(ini, "loadshare", "static_supports", "floating", 3, &err);
    ck_assert_int_eq(gq_ls_supports_parse(ini, &c, "loadshare", "static_", &sup, &err), GQ_OK);
    ck_assert_uint_eq(sup.floating, GQ_LS_FLOAT_BIT(0, GQ_MEMBER_SUN) | GQ_LS_FLOAT_BIT(1, GQ_MEMBER_SUN));
    gq_ini_free(ini);

    ini = gq_ini_alloc("case/model.ini");
    gq_ini_add(ini, "loadshare", "static_supports", "floating", 3, &err);
    gq_ini_add(ini, "loadshare", "static_floating", "s2_ring, s1_carrier", 4, &err);
    ck_assert_int_eq(gq_ls_supports_parse(ini, &c, "loadshare", "static_", &sup, &err), GQ_OK);
    ck_assert_uint_eq(sup.floating, GQ_LS_FLOAT_BIT(1, GQ_MEMBER_RING) | GQ_LS_FLOAT_BIT(0, GQ_MEMBER_CARRIER));
    char name[128];
    gq_ls_supports_name(&sup, 2, name, sizeof name);
    ck_assert_str_eq(name, "floating (s1_carrier, s2_ring)");
    gq_ini_free(ini);

    /* a bad member, a stage the case does not have, floating without the reading */
    const char *bad[3][2] = {{"floating", "s1_planet"}, {"floating", "s3_sun"}, {"rigid", "s1_sun"}};
    for (int q = 0; q < 3; q++) {
        ini = gq_ini_alloc("case/model.ini");
        gq_ini_add(ini, "loadshare", "static_supports", bad[q][0], 3, &err);
        gq_ini_add(ini, "loadshare", "static_floating", bad[q][1], 9, &err);
        gq_error_clear(&err);
        ck_assert_int_eq(gq_ls_supports_parse(ini, &c, "loadshare", "static_", &sup, &err), GQ_EINPUT);
        ck_assert_str_eq(err.key, "loadshare.static_floating");
        ck_assert_int_eq(err.line, 9);
        gq_ini_free(ini);
    }
    ini = gq_ini_alloc("case/model.ini");
    gq_ini_add(ini, "loadshare", "static_supports", "stiff", 5, &err);
    ck_assert_int_eq(gq_ls_supports_parse(ini, &c, "loadshare", "static_", &sup, &err), GQ_EINPUT);
    gq_ini_free(ini);
}
END_TEST

/* Under every reading: no errors give 1; Omegas sum to N at every position;
** ring load equals sun load; the torque balances. */
START_TEST(test_invariants_each_reading)
{
    gq_case c;
    one_stage(&c);
    gq_model *m = build(&c);
    for (int rd = 0; rd < 3; rd++) {
        gq_ls_static_cfg cfg;
        cfg_init(&cfg, rd);
        run r;
        run_static(&c, m, &cfg, &r);
        ck_assert_double_eq_tol(r.st.omega_max, 1.0, 1e-12);
        ck_assert_double_eq_tol(r.st.omega_min, 1.0, 1e-12);
        run_free(&r);

        errors_all(&cfg.errors.stage[0]);
        run_static(&c, m, &cfg, &r);
        if (rd == GQ_LS_SUPPORTS_FLOATING) {
            /* a floating sun with three planets: exactly equal sharing */
            ck_assert_double_eq_tol(r.st.omega_max, 1.0, 1e-9);
            ck_assert_double_eq_tol(r.st.omega_min, 1.0, 1e-9);
        } else {
            ck_assert_msg(r.st.omega_max > 1.001, "reading %d: Omega_max %g", rd, r.st.omega_max);
        }
        for (long p = 0; p < r.st.ncurve; p++) {
            const double *row = r.st.curve + (size_t)p * 4;
            ck_assert_double_eq_tol(row[1] + row[2] + row[3], 3.0, 1e-9);
        }
        ck_assert_double_le(r.st.ring_sun_rel, 1e-9);
        ck_assert_double_le(r.st.torque_balance_rel, 1e-9);
        run_free(&r);
    }
    gq_model_free(m);
}
END_TEST

/* Rigid bearings: the sun centre does not move; the error acts fully. */
START_TEST(test_rigid_holds_members)
{
    gq_case c;
    one_stage(&c);
    gq_model *m = build(&c);
    gq_ls_static_cfg cfg;
    cfg_init(&cfg, GQ_LS_SUPPORTS_RIGID);
    cfg.errors.stage[0].sun.e_m = 10e-6;
    run r;
    run_static(&c, m, &cfg, &r);
    double delta[12], q[64];
    gq_errors_mesh(&cfg.errors, m, &r.k, 0.0, delta, NULL);
    gq_ls_static_q(r.s, delta, q);
    int is = gq_model_idx_sun(m, 0);
    /* sun offset under rigid bearings: at most 1e-2 of the eccentricity */
    ck_assert_double_le(fabs(q[is]), 1e-7);
    ck_assert_double_le(fabs(q[is + 1]), 1e-7);
    double rigid = r.st.omega_max;
    run_free(&r);
    cfg.supports.reading = GQ_LS_SUPPORTS_MODEL;
    run_static(&c, m, &cfg, &r);
    /* the sun's own bearings let it follow its error partly: less excess */
    ck_assert_msg(rigid - 1 > r.st.omega_max - 1, "rigid %g, model %g", rigid, r.st.omega_max);
    run_free(&r);
    gq_model_free(m);
}
END_TEST

/* --------------------------------------------------------------- phases */

START_TEST(test_identical_planet_phases_cancel)
{
    gq_case c;
    one_stage(&c);
    gq_model *m = build(&c);
    for (int rd = 0; rd < 2; rd++) {
        gq_ls_static_cfg cfg;
        cfg_init(&cfg, rd);
        for (int i = 0; i < 3; i++) {
            cfg.errors.stage[0].planet[i].e_m = 10e-6;
            cfg.errors.stage[0].planet[i].phase_rad = 0.7;
        }
        run r;
        run_static(&c, m, &cfg, &r);
        ck_assert_double_eq_tol(r.st.omega_max, 1.0, 1e-9);
        run_free(&r);
        cfg.errors.stage[0].planet[1].phase_rad = 0.7 + 2.0 * GQ_PI / 3;
        cfg.errors.stage[0].planet[2].phase_rad = 0.7 + 4.0 * GQ_PI / 3;
        run_static(&c, m, &cfg, &r);
        ck_assert_msg(r.st.omega_max > 1.001, "distinct phases: %g", r.st.omega_max);
        run_free(&r);
    }
    gq_model_free(m);
}
END_TEST

/* The excess scales exactly as 1/T. */
START_TEST(test_excess_scales_with_torque)
{
    gq_case c;
    one_stage(&c);
    gq_model *m = build(&c);
    gq_ls_static_cfg cfg;
    cfg_init(&cfg, GQ_LS_SUPPORTS_MODEL);
    errors_all(&cfg.errors.stage[0]);
    run r;
    run_static(&c, m, &cfg, &r);
    double e1 = r.st.omega_max - 1;
    run_free(&r);
    c.input_torque_Nm = 200.0;
    run_static(&c, m, &cfg, &r);
    ck_assert_double_eq_tol(r.st.omega_max - 1, e1 / 4, 1e-9 * e1);
    run_free(&r);
    gq_model_free(m);
}
END_TEST

/* splitmix64 for reproducible random phases. */
static double urand(unsigned long long *x)
{
    unsigned long long z = (*x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (double)(z >> 11) / 9007199254740992.0;
}

START_TEST(test_phase_interval)
{
    gq_case c;
    one_stage(&c);
    gq_model *m = build(&c);
    for (int rd = 0; rd < 2; rd++) {
        gq_ls_static_cfg cfg;
        cfg_init(&cfg, rd);
        errors_all(&cfg.errors.stage[0]);
        run r;
        run_static(&c, m, &cfg, &r);
        gq_error err;
        gq_error_clear(&err);
        gq_ls_interval iv;
        ck_assert_int_eq(gq_ls_static_phase_interval(&c, m, r.s, &r.k, &cfg, 0, &iv, &err), GQ_OK);
        ck_assert_int_eq(iv.nsrc, 5);    /* sun, ring, three planets; the pin has no phase */
        ck_assert_double_eq_tol(iv.chosen, r.st.omega_max, 1e-12);
        ck_assert_double_le(iv.lo, iv.chosen);
        ck_assert_double_le(iv.chosen, iv.hi);
        ck_assert_double_lt(iv.lo, iv.hi);
        /* both ends are attained by their phases */
        double fhi = gq_ls_static_max_at(&c, m, r.s, &r.k, &cfg, 0, iv.phase_hi_rad, 360);
        double flo = gq_ls_static_max_at(&c, m, r.s, &r.k, &cfg, 0, iv.phase_lo_rad, 360);
        ck_assert_double_eq_tol(fhi, iv.hi, 1e-12);
        ck_assert_double_eq_tol(flo, iv.lo, 1e-12);
        /* no phase set goes beyond hi; the minimiser beats random phase sets */
        unsigned long long seed = 7;
        double fmin = INFINITY;
        for (int t = 0; t < 200; t++) {
            double ph[GQ_ERR_MAX_SOURCES];
            for (int a = 0; a < iv.nsrc; a++) ph[a] = 2 * GQ_PI * urand(&seed);
            double f = gq_ls_static_max_at(&c, m, r.s, &r.k, &cfg, 0, ph, 360);
            ck_assert_double_le(f, iv.hi + 1e-12);
            if (f < fmin) fmin = f;
        }
        ck_assert_msg(iv.lo <= fmin + 1e-3 * (fmin - 1), "reading %d: lo %.8g, best of 200 "
                      "random phase sets %.8g", rd, iv.lo, fmin);
        run_free(&r);
    }
    gq_model_free(m);
}
END_TEST

/* A single rotating error: over its full period its phase does not matter. */
START_TEST(test_single_error_interval)
{
    gq_case c;
    one_stage(&c);
    gq_model *m = build(&c);
    gq_ls_static_cfg cfg;
    cfg_init(&cfg, GQ_LS_SUPPORTS_RIGID);
    cfg.errors.stage[0].sun.e_m = 10e-6;
    run r;
    run_static(&c, m, &cfg, &r);
    gq_error err;
    gq_error_clear(&err);
    gq_ls_interval iv;
    ck_assert_int_eq(gq_ls_static_phase_interval(&c, m, r.s, &r.k, &cfg, 0, &iv, &err), GQ_OK);
    double ex = iv.hi - 1;
    ck_assert_double_gt(ex, 1e-3);
    /* the sampled sweep (360 per rev, the sun error turning 4 times per rev) misses
    ** the peak by at most 1 - cos(2 pi 4 / 360 / 2) = 6.1e-4 of the excess */
    ck_assert_double_le(iv.hi - iv.lo, 6.2e-4 * ex);
    run_free(&r);
    gq_model_free(m);
}
END_TEST

/* The analysis: intervals and the reachable set as results, through the parser. */
START_TEST(test_analysis_reachable)
{
    gq_case c;
    one_stage(&c);
    gq_model *m = build(&c);
    gq_error err;
    gq_error_clear(&err);
    gq_ini *ini = gq_ini_alloc("case/model.ini");
    gq_ini_add(ini, "errors.1", "e_s_um", "10", 2, &err);
    gq_ini_add(ini, "errors.1", "e_r_um", "8", 3, &err);
    gq_ini_add(ini, "errors.1", "e_p_um", "10", 4, &err);
    gq_ini_add(ini, "errors.1", "phase_p_deg", "0, 120, 240", 5, &err);
    gq_ini_add(ini, "loadshare", "static_supports", "rigid", 6, &err);
    gq_ini_add(ini, "loadshare", "reachable_supports", "model", 7, &err);
    gq_ini_add(ini, "loadshare", "torque_range_Nm", "25, 100", 8, &err);
    gq_ls_static_cfg cfg;
    int rc = gq_ls_static_cfg_parse(ini, &c, &cfg, &err);
    ck_assert_msg(rc == GQ_OK, "parse: %s", err.msg);
    ck_assert_int_eq(gq_ini_check_unused(ini, &err), GQ_OK);
    ck_assert_int_eq(cfg.n_reach_supports, 2);   /* model, and the static reading added */
    gq_results *res = gq_results_alloc();
    rc = gq_analysis_loadshare_static.run(&c, m, &cfg, res, &err);
    ck_assert_msg(rc == GQ_OK, "run: %s", err.msg);
    double v = gq_results_scalar(res, "loadshare_static.s1_max", NAN);
    const gq_value *pi = gq_results_get(res, "loadshare_static.s1_max_phase_interval");
    const gq_value *re = gq_results_get(res, "loadshare_static.s1_max_reachable");
    ck_assert_ptr_nonnull(pi);
    ck_assert_ptr_nonnull(re);
    ck_assert_int_eq(pi->nrow * pi->ncol, 2);
    ck_assert_double_le(pi->data[0], v);
    ck_assert_double_le(v, pi->data[1]);
    /* the reachable set contains the phase interval; at half the torque the
    ** excess doubles, at twice it halves (rigid or model, whichever is extreme) */
    ck_assert_double_le(re->data[0], pi->data[0]);
    ck_assert_double_ge(re->data[1], pi->data[1]);
    ck_assert_double_ge(re->data[1] - 1, 2 * (pi->data[1] - 1) - 1e-12);
    ck_assert_double_le(re->data[0] - 1, (pi->data[0] - 1) / 2 + 1e-12);
    const gq_value *am = gq_results_get(res, "loadshare_static.s1_max_reachable_argmax");
    ck_assert_ptr_nonnull(am);
    ck_assert_ptr_nonnull(am->text);
    ck_assert_ptr_nonnull(strstr(am->text, "input torque 25 N m"));
    ck_assert_ptr_nonnull(strstr(am->text, "s1 sun "));
    gq_results_free(res);
    gq_ini_free(ini);

    /* a torque range that excludes the case's torque is an input error naming the key */
    ini = gq_ini_alloc("case/model.ini");
    gq_ini_add(ini, "loadshare", "torque_range_Nm", "60, 100", 8, &err);
    gq_error_clear(&err);
    ck_assert_int_eq(gq_ls_static_cfg_parse(ini, &c, &cfg, &err), GQ_EINPUT);
    ck_assert_str_eq(err.key, "loadshare.torque_range");
    ck_assert_int_eq(err.line, 8);
    gq_ini_free(ini);
    ini = gq_ini_alloc("case/model.ini");
    gq_ini_add(ini, "loadshare", "reachable_supports", "model, soft", 4, &err);
    ck_assert_int_eq(gq_ls_static_cfg_parse(ini, &c, &cfg, &err), GQ_EINPUT);
    ck_assert_str_eq(err.key, "loadshare.reachable_supports");
    gq_ini_free(ini);
    gq_model_free(m);
}
END_TEST

/* The centripetal term can make K indefinite with a soft output hold: the
** error says so (not "a member has no support"). */
START_TEST(test_centripetal_diagnosis)
{
    gq_case c;
    one_stage(&c);
    c.stage[0].k_cu = 1.0;                  /* a very soft output hold */
    c.input_speed_rad_s = 60000;            /* and a fast carrier */
    gq_model *m = build(&c);
    gq_ls_supports sup = {1, 0, GQ_LS_SUPPORTS_MODEL, 0, 0.0, 0};
    gq_ls_static *s = NULL;
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_ls_static_alloc(&c, m, &sup, &s, &err), GQ_ENUMERIC);
    ck_assert_ptr_nonnull(strstr(err.msg, "centripetal"));
    sup.centripetal = 0;
    ck_assert_int_eq(gq_ls_static_alloc(&c, m, &sup, &s, &err), GQ_OK);
    gq_ls_static_free(s);
    gq_model_free(m);
}
END_TEST


/* The one load calibration: the fitted torque reproduces its target, and the
** model.ini rewrite touches the torque line only. */
START_TEST(test_torque_fit)
{
    gq_case c;
    one_stage(&c);
    gq_model *m = build(&c);
    gq_ls_static_cfg cfg;
    cfg_init(&cfg, GQ_LS_SUPPORTS_MODEL);
    errors_all(&cfg.errors.stage[0]);
    gq_error err;
    gq_error_clear(&err);
    gq_ls_torque_fit f;
    int rc = gq_ls_torque_fit_run(&c, m, &cfg, "loadshare_static.s1_max", 1.05, &f, &err);
    ck_assert_msg(rc == GQ_OK, "%s", err.msg);
    ck_assert_double_eq_tol(f.omega, 1.05, 1e-9);
    ck_assert_double_eq_tol(f.torque_Nm, 50.0 * (f.omega0 - 1) / 0.05, 1e-9 * f.torque_Nm);
    c.input_torque_Nm = f.torque_Nm;   /* an independent sweep at the fitted torque */
    run r;
    run_static(&c, m, &cfg, &r);
    ck_assert_double_eq_tol(r.st.omega_max, 1.05, 1e-9);
    run_free(&r);
    ck_assert_int_eq(gq_ls_torque_fit_run(&c, m, &cfg, "loadshare_dynamic.s1_max", 1.05, &f, &err), GQ_EINPUT);
    ck_assert_int_eq(gq_ls_torque_fit_run(&c, m, &cfg, "loadshare_static.s1_max", 0.99, &f, &err), GQ_EINPUT);
    cfg_init(&cfg, GQ_LS_SUPPORTS_MODEL);   /* no errors: no torque reaches an excess */
    ck_assert_int_eq(gq_ls_torque_fit_run(&c, m, &cfg, "loadshare_static.s1_max", 1.05, &f, &err), GQ_EINPUT);

    const char *text = "; head\n[system]\nname = x\ninput_torque_Nm = 0.5   ; estimate\n"
                       "[stage.1]\ninput_torque_Nm = 7\n";
    char *out = NULL;
    ck_assert_int_eq(gq_ls_torque_rewrite_ini(text, 1.25, "fitted", &out, &err), GQ_OK);
    ck_assert_str_eq(out, "; head\n[system]\nname = x\ninput_torque_Nm = 1.25   ; fitted\n"
                          "[stage.1]\ninput_torque_Nm = 7\n");
    free(out);
    ck_assert_int_eq(gq_ls_torque_rewrite_ini("[system]\nname = x\n", 1, "c", &out, &err), GQ_EINPUT);
    gq_model_free(m);
}
END_TEST

/* ------------------------------------------- an independent static model */

/* One stage written from scratch in fixed-frame Cartesian coordinates --
** sun, ring, carrier and every planet with (x, y, theta), bearings between a
** member and the ground (planets: between the planet centre and its pin on
** the carrier), eccentricities as offsets of the gear centres that only the
** meshes see -- without any code of the model. Mesh lines from the geometry:
** a sun driven counter-clockwise pushes planet i along n_s = angle
** psi_i + 90 deg - alpha_s (outward component sin alpha: the separating
** force), the ring holds it along n_r = psi_i + 90 deg + alpha_r; the
** compressions are
**     delta_s = (d_s + e_s - d_i - e_i) . n_s + r_bs theta_s + r_bp theta_i
**     delta_r = (d_r + e_r - d_i - e_i) . n_r + r_br theta_r - r_bp theta_i
** (contact-point velocities of rigid discs). RIGID: lateral bearings as
** constraints (sun, ring, carrier centres fixed; planet centres on their
** pins), by elimination, not by a large spring. Returns the phase supremum
** of max_i Omega_i: N (W0_i + sum_src E_src |dW_i/dd_src|) / sum_i W0_i, with
** dW/dd the load response to a unit offset of the source's centre in x and y
** (every source can point anywhere, independently). src_mask: bit 0 sun, 1
** ring, 2 + i planet i. k_sp, k_rp: the mesh stiffnesses (inputs, N/m). */
static double indep_hi(const gq_stage_case *s, const double *k_sp, const double *k_rp,
                       double torque_Nm, int rigid, double e_s, double e_r, const double *e_p,
                       int src_mask)
{
    int np = s->n_planets, n = 9 + 3 * np;
    double rbs = s->r_s_m, rbp = s->r_p_m, rbr = s->r_r_m, rc = s->r_c_m;
    double *K = calloc((size_t)n * n, sizeof *K);
    /* mesh gradient g (delta = g . q + h) and the offsets' coefficients */
    double g[2 * GQ_MAX_PLANETS][9 + 3 * GQ_MAX_PLANETS];
    double nx[2 * GQ_MAX_PLANETS], ny[2 * GQ_MAX_PLANETS], km[2 * GQ_MAX_PLANETS];
    memset(g, 0, sizeof g);
    for (int i = 0; i < np; i++) {
        int p = 9 + 3 * i;
        double as = s->psi_rad[i] + GQ_PI / 2 - s->alpha_s_rad;
        double ar = s->psi_rad[i] + GQ_PI / 2 + s->alpha_r_rad;
        int a = i, b = np + i;
        nx[a] = cos(as); ny[a] = sin(as); km[a] = k_sp[i];
        nx[b] = cos(ar); ny[b] = sin(ar); km[b] = k_rp[i];
        g[a][0] = nx[a]; g[a][1] = ny[a]; g[a][2] = rbs;
        g[a][p] = -nx[a]; g[a][p + 1] = -ny[a]; g[a][p + 2] = rbp;
        g[b][3] = nx[b]; g[b][4] = ny[b]; g[b][5] = rbr;
        g[b][p] = -nx[b]; g[b][p + 1] = -ny[b]; g[b][p + 2] = -rbp;
    }
    for (int a = 0; a < 2 * np; a++)
        for (int r = 0; r < n; r++)
            for (int q = 0; q < n; q++) K[r + (size_t)q * n] += km[a] * g[a][r] * g[a][q];
    /* supports: ring and carrier torsion (any positive hold: they act only on
    ** the zero-energy modes of the gear train), bearings */
    double kmax = 0;
    for (int a = 0; a < 2 * np; a++) if (km[a] > kmax) kmax = km[a];
    K[5 + 5 * n] += (s->k_ru > 0 ? s->k_ru : kmax) * rbr * rbr;
    K[8 + 8 * n] += (s->k_cu > 0 ? s->k_cu : kmax) * rc * rc;
    if (!rigid) {
        K[0 + 0 * n] += s->k_sx; K[1 + 1 * n] += s->k_sy;
        K[3 + 3 * n] += s->k_rx; K[4 + 4 * n] += s->k_ry;
        K[6 + 6 * n] += s->k_cx; K[7 + 7 * n] += s->k_cy;
        for (int i = 0; i < np; i++) {
            /* planet centre minus its pin: d_i - d_c - theta_c z x P_i */
            double c0 = cos(s->psi_rad[i]), s0 = sin(s->psi_rad[i]);
            double dir[2][2] = {{c0, s0}, {-s0, c0}}, kk[2] = {s->k_pr, s->k_pt};
            int p = 9 + 3 * i;
            for (int d = 0; d < 2; d++) {
                double v[9 + 3 * GQ_MAX_PLANETS] = {0};
                v[p] = dir[d][0]; v[p + 1] = dir[d][1];
                v[6] = -dir[d][0]; v[7] = -dir[d][1];
                v[8] = -rc * (dir[d][1] * c0 - dir[d][0] * s0); /* (z x P) . dir / theta_c */
                for (int r = 0; r < n; r++)
                    for (int q = 0; q < n; q++) K[r + (size_t)q * n] += kk[d] * v[r] * v[q];
            }
        }
    }
    /* reduced coordinates: all (model) or the rotations only (rigid) */
    int nr = rigid ? 3 + np : n;
    double *T = calloc((size_t)n * nr, sizeof *T);
    if (!rigid) for (int r = 0; r < n; r++) T[r + (size_t)r * n] = 1;
    else {
        T[2 + 0 * n] = 1; T[5 + 1 * n] = 1; T[8 + 2 * n] = 1;
        for (int i = 0; i < np; i++) {
            int p = 9 + 3 * i;
            T[p + (size_t)2 * n] = -rc * sin(s->psi_rad[i]);     /* planet on its pin: z x P theta_c */
            T[p + 1 + (size_t)2 * n] = rc * cos(s->psi_rad[i]);
            T[p + 2 + (size_t)(3 + i) * n] = 1;
        }
    }
    double *Kr = calloc((size_t)nr * nr, sizeof *Kr), *KT = calloc((size_t)n * nr, sizeof *KT);
    for (int r = 0; r < n; r++)
        for (int q = 0; q < nr; q++)
            for (int a = 0; a < n; a++) KT[r + (size_t)q * n] += K[r + (size_t)a * n] * T[a + (size_t)q * n];
    for (int r = 0; r < nr; r++)
        for (int q = 0; q < nr; q++)
            for (int a = 0; a < n; a++) Kr[r + (size_t)q * nr] += T[a + (size_t)r * n] * KT[a + (size_t)q * n];
    /* right-hand sides: torque, then unit offsets x/y of each source */
    int nsrc = 2 + np, nrhs = 1 + 2 * nsrc;
    double *F = calloc((size_t)n * nrhs, sizeof *F), *h = calloc((size_t)2 * np * nrhs, sizeof *h);
    F[2] = torque_Nm;
    for (int c2 = 0; c2 < nsrc; c2++)
        for (int d = 0; d < 2; d++) {
            int col = 1 + 2 * c2 + d;
            for (int a = 0; a < 2 * np; a++) {
                int planet = a % np, is_ring = a >= np;
                double nd = d == 0 ? nx[a] : ny[a], v = 0;
                if (c2 == 0 && !is_ring) v = nd;          /* sun centre offset */
                if (c2 == 1 && is_ring) v = nd;           /* ring */
                if (c2 == 2 + planet) v = -nd;            /* planet */
                h[a + (size_t)col * 2 * np] = v;
            }
        }
    /* F_col = -sum_a k_a g_a h_a */
    for (int col = 1; col < nrhs; col++)
        for (int a = 0; a < 2 * np; a++)
            for (int r = 0; r < n; r++) F[r + (size_t)col * n] -= km[a] * g[a][r] * h[a + (size_t)col * 2 * np];
    double *Fr = calloc((size_t)nr * nrhs, sizeof *Fr);
    for (int col = 0; col < nrhs; col++)
        for (int r = 0; r < nr; r++)
            for (int a = 0; a < n; a++) Fr[r + (size_t)col * nr] += T[a + (size_t)r * n] * F[a + (size_t)col * n];
    lapack_int *ipiv = calloc((size_t)nr, sizeof *ipiv);
    ck_assert_int_eq(LAPACKE_dgesv(LAPACK_COL_MAJOR, nr, nrhs, Kr, nr, ipiv, Fr, nr), 0);
    /* loads of the sun meshes W = k (g . q + h) for every right-hand side */
    double W[GQ_MAX_PLANETS][1 + 2 * (2 + GQ_MAX_PLANETS)];
    for (int col = 0; col < nrhs; col++) {
        double q[9 + 3 * GQ_MAX_PLANETS] = {0};
        for (int r = 0; r < n; r++)
            for (int b = 0; b < nr; b++) q[r] += T[r + (size_t)b * n] * Fr[b + (size_t)col * nr];
        for (int i = 0; i < np; i++) {
            double d = h[i + (size_t)col * 2 * np];
            for (int r = 0; r < n; r++) d += g[i][r] * q[r];
            W[i][col] = km[i] * d;
        }
    }
    double sum0 = 0;
    for (int i = 0; i < np; i++) sum0 += W[i][0];
    double amp[2 + GQ_MAX_PLANETS];
    amp[0] = e_s; amp[1] = e_r;
    for (int i = 0; i < np; i++) amp[2 + i] = e_p[i];
    double best = -INFINITY;
    for (int i = 0; i < np; i++) {
        double w = W[i][0];
        for (int c2 = 0; c2 < nsrc; c2++)
            if (src_mask & (1 << c2))
                w += amp[c2] * hypot(W[i][1 + 2 * c2], W[i][2 + 2 * c2]);
        if (np * w / sum0 > best) best = np * w / sum0;
    }
    free(K); free(T); free(Kr); free(KT); free(F); free(h); free(Fr); free(ipiv);
    return best;
}

/* Ours: the phase supremum of stage j (exact, by alignment). */
static double ours_hi(const gq_case *c, const gq_model *m, const gq_ls_static_cfg *cfg, int j)
{
    gq_error err;
    gq_error_clear(&err);
    gq_kinematics k;
    ck_assert_int_eq(gq_kinematics_from_case(c, m, &k, &err), GQ_OK);
    gq_ls_static *s = NULL;
    ck_assert_int_eq(gq_ls_static_alloc(c, m, &cfg->supports, &s, &err), GQ_OK);
    gq_ls_interval iv;
    ck_assert_int_eq(gq_ls_static_phase_interval(c, m, s, &k, cfg, j, &iv, &err), GQ_OK);
    gq_ls_static_free(s);
    return iv.hi;
}

/* The independent model agrees within 0.1 % of the excess (the requirement is
** 1 %; the readings agree to ~1e-5), source by source
** and with every source, under both readings. */
START_TEST(test_independent_small)
{
    gq_case c;
    one_stage(&c);
    gq_model *m = build(&c);
    double ep[3] = {6e-6, 8e-6, 10e-6};
    static const int masks[4] = {1, 2, 4 | 8 | 16, 31};
    for (int rd = 0; rd < 2; rd++)
        for (int q = 0; q < 4; q++) {
            gq_ls_static_cfg cfg;
            cfg_init(&cfg, rd);
            gq_stage_errors *e = &cfg.errors.stage[0];
            if (masks[q] & 1) e->sun.e_m = 10e-6;
            if (masks[q] & 2) e->ring.e_m = 8e-6;
            for (int i = 0; i < 3; i++) if (masks[q] & (4 << i)) e->planet[i].e_m = ep[i];
            double a = ours_hi(&c, m, &cfg, 0);
            double b = indep_hi(&c.stage[0], c.stage[0].k_sp_N_per_m, c.stage[0].k_rp_N_per_m,
                                c.input_torque_Nm, rd == GQ_LS_SUPPORTS_RIGID, 10e-6, 8e-6, ep,
                                masks[q]);
            ck_assert_msg(b - 1 > 1e-3, "reading %d sources %d: independent excess %g", rd, masks[q], b - 1);
            ck_assert_msg(fabs(a - b) <= 1e-3 * (b - 1), "reading %d sources %d: ours %.8g, "
                          "independent %.8g", rd, masks[q], a, b);
        }
    gq_model_free(m);
}
END_TEST

/* The same on the flagship's stages (its own parameters and errors; each
** stage alone with the torque its sun carries, T (1 + z_r/z_s) for stage II). */
START_TEST(test_independent_flagship)
{
    gq_error err;
    gq_error_clear(&err);
    gq_ini *ini = NULL;
    ck_assert_int_eq(gq_ini_read("reference/xiao2018/model.ini", &ini, &err), GQ_OK);
    gq_case *c = NULL;
    int rc = gq_case_parse(ini, "reference/xiao2018", &c, &err);
    ck_assert_msg(rc == GQ_OK, "%s", err.msg);
    gq_ls_static_cfg cfg;
    rc = gq_ls_static_cfg_parse(ini, c, &cfg, &err);
    ck_assert_msg(rc == GQ_OK, "%s", err.msg);
    gq_model *m = build(c);
    for (int rd = 0; rd < 2; rd++) {
        cfg.supports.reading = rd;
        cfg.supports.floating = 0;
        double torque = fabs(c->input_torque_Nm);
        for (int j = 0; j < c->n_stages; j++) {
            const gq_stage_errors *e = &cfg.errors.stage[j];
            double ep[GQ_MAX_PLANETS];
            for (int i = 0; i < c->stage[j].n_planets; i++) ep[i] = e->planet[i].e_m;
            /* the mesh stiffnesses are inputs: the Ishikawa means of the case */
            double ksp[GQ_MAX_PLANETS], krp[GQ_MAX_PLANETS];
            for (int a = 0; a < m->n_mesh; a++) {
                const gq_mesh *ms = &m->mesh[a];
                if (ms->stage != j) continue;
                (ms->kind == GQ_MESH_SUN ? ksp : krp)[ms->planet] = ms->k_mean_N_per_m;
            }
            double a = ours_hi(c, m, &cfg, j);
            double b = indep_hi(&c->stage[j], ksp, krp, torque, rd == GQ_LS_SUPPORTS_RIGID,
                                e->sun.e_m, e->ring.e_m, ep, 31);
            ck_assert_msg(fabs(a - b) <= 1e-3 * (b - 1), "reading %d stage %d: ours %.8g, "
                          "independent %.8g", rd, j + 1, a, b);
            const gq_stage_case *s = &c->stage[j];
            torque *= 1.0 + (double)s->geom.ring.z / s->geom.sun.z;
        }
    }
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(ini);
}
END_TEST

/* ------------------------------------------- the rigorous phase bounds */

/* One stage of the fixture (isotropic supports: three-fold symmetric). */
static void sym_stage(gq_case *c)
{
    one_stage(c);
    gqt_stage_18_27_72(&c->stage[0]);
}


/* The box evaluation's term kernel against the plain loop over the terms it
** replaced (every term's sums in the order of their index), bit for bit, on
** random data: 3 planets, 4 classes, 6 sources, a random ascending subset of
** the terms with whole planets missing and planets of a single term. */
static void box_terms_plain(int npos, int nk, int na, const int *kof, const double *F, const double *Er,
                            const double *Ei, double scale, double br[][GQ_ERR_MAX_CLASS],
                            double bi[][GQ_ERR_MAX_CLASS], double complex u[][GQ_MAX_PLANETS], const double *h,
                            const double *d2, const double *dsum, const int *pc, int pn, double *w, double *rise)
{
    int i = 0;
    for (int q = 0; q < pn; q++) {
        while (pc[q] >= (i + 1) * npos) i++;
        long p = pc[q] - i * npos;
        double x = F[pc[q]];
        for (int k = 0; k < nk; k++) x += br[i][k] * Er[(size_t)k * npos + p] - bi[i][k] * Ei[(size_t)k * npos + p];
        double s1 = 0;
        for (int a = 0; a < na; a++) {
            size_t e = (size_t)kof[a] * npos + p;
            s1 += fabs(cimag(u[a][i]) * Er[e] + creal(u[a][i]) * Ei[e]) * h[a];
        }
        double r = s1 + d2[i];
        if (r > dsum[i]) r = dsum[i];
        w[q] = x * scale;
        rise[q] = r;
    }
}

static double box_rnd(unsigned long long *st)   /* uniform in [-1, 1) (a 64-bit LCG) */
{
    *st = *st * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(*st >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

START_TEST(test_box_terms_kernel)
{
    enum { NP = 3, NPOS = 37, NK = 4, NA = 6 };
    unsigned long long st = 0x9E3779B97F4A7C15ull;
#define RND() box_rnd(&st)
    double F[NP * NPOS], Er[NK * NPOS], Ei[NK * NPOS], h[NA], d2[NP], dsum[NP];
    double br[GQ_MAX_PLANETS][GQ_ERR_MAX_CLASS], bi[GQ_MAX_PLANETS][GQ_ERR_MAX_CLASS];
    double complex u[GQ_ERR_MAX_SOURCES][GQ_MAX_PLANETS];
    int kof[NA];
    memset(br, 0, sizeof br);
    memset(bi, 0, sizeof bi);
    memset(u, 0, sizeof u);
    for (int a = 0; a < NP * NPOS; a++) F[a] = 1.0 + 0.1 * RND();
    for (int a = 0; a < NK * NPOS; a++) { Er[a] = RND(); Ei[a] = RND(); }
    for (int i = 0; i < NP; i++) {
        for (int k = 0; k < NK; k++) { br[i][k] = 0.01 * RND(); bi[i][k] = 0.01 * RND(); }
        d2[i] = 1e-4 * fabs(RND());
        dsum[i] = 3e-3 * fabs(RND());   /* sometimes below the first-order sum: the Lipschitz branch */
    }
    for (int a = 0; a < NA; a++) {
        kof[a] = a % NK;
        h[a] = 0.5 * fabs(RND());
        for (int i = 0; i < NP; i++) {
            double re = 0.01 * RND(), im = 0.01 * RND();
            u[a][i] = re + I * im;
        }
    }
    for (int trial = 0; trial < 4; trial++) {
        int pc[NP * NPOS], pn = 0;
        for (int q = 0; q < NP * NPOS; q++) {
            int i = q / NPOS;
            int keep = trial == 0 ? 1 : trial == 1 ? (i != 1 && RND() > -0.4) : trial == 2 ? q % NPOS == 5 : RND() > 0.8;
            if (keep) pc[pn++] = q;
        }
        double w1[NP * NPOS], r1[NP * NPOS], w2[NP * NPOS], r2[NP * NPOS];
        box_terms_plain(NPOS, NK, NA, kof, F, Er, Ei, 1.7, br, bi, u, h, d2, dsum, pc, pn, w1, r1);
        gq_ls_box_terms(NPOS, NK, NA, kof, F, Er, Ei, 1.7, (const double (*)[GQ_ERR_MAX_CLASS])br,
                        (const double (*)[GQ_ERR_MAX_CLASS])bi, (const double complex (*)[GQ_MAX_PLANETS])u, h, d2,
                        dsum, pc, pn, w2, r2);
        int nlip = 0;
        for (int q = 0; q < pn; q++) nlip += r1[q] == dsum[pc[q] / NPOS];
        ck_assert_msg(memcmp(w1, w2, sizeof(double) * (size_t)pn) == 0, "trial %d: values differ", trial);
        ck_assert_msg(memcmp(r1, r2, sizeof(double) * (size_t)pn) == 0, "trial %d: rises differ", trial);
        if (trial == 0) ck_assert_msg(nlip > 0 && nlip < pn, "both branches of the rise: %d of %d", nlip, pn);
    }
#undef RND
}
END_TEST

/* The exact upper end and the certified lower end against a dense grid of
** two phases (sun and ring, positions coarse so the grid is cheap): hi is
** the grid's maximum (attained), lo_outer lies below the grid's minimum and
** within the stop (2 % of the excess) plus the grid's own resolution of it. */
START_TEST(test_phase_bound_grid)
{
    gq_case c;
    one_stage(&c);
    gq_model *m = build(&c);
    for (int rd = 0; rd < 2; rd++) {
        gq_ls_static_cfg cfg;
        cfg_init(&cfg, rd);
        cfg.positions_per_rev = 36;
        cfg.interval_positions_per_rev = 36;
        cfg.errors.stage[0].sun.e_m = 10e-6;
        cfg.errors.stage[0].ring.e_m = 8e-6;
        cfg.errors.stage[0].pin_t_m[1] = 3e-6;   /* a part without a free phase */
        run r;
        run_static(&c, m, &cfg, &r);
        gq_error err;
        gq_error_clear(&err);
        gq_ls_interval iv;
        ck_assert_int_eq(gq_ls_static_phase_interval(&c, m, r.s, &r.k, &cfg, 0, &iv, &err), GQ_OK);
        ck_assert_int_eq(iv.nsrc, 2);
        double lo_search = iv.lo;
        ck_assert_int_eq(gq_ls_static_phase_bound(&c, m, r.s, &r.k, &cfg, 0, &iv, &err), GQ_OK);
        ck_assert_double_le(iv.lo, lo_search);          /* the search only lowers it */
        ck_assert_double_le(iv.lo_outer, iv.lo);
        int ng = 180;
        double gmin = INFINITY, gmax = -INFINITY;
        for (int a = 0; a < ng; a++)
            for (int b = 0; b < ng; b++) {
                double ph[2] = {2 * GQ_PI * a / ng, 2 * GQ_PI * b / ng};
                double f = gq_ls_static_max_at(&c, m, r.s, &r.k, &cfg, 0, ph, 36);
                if (f < gmin) gmin = f;
                if (f > gmax) gmax = f;
            }
        double ex = iv.hi - 1, step = 2 * GQ_PI / ng;
        /* max over phases: exact, and no grid point above it */
        ck_assert_double_le(gmax, iv.hi + 1e-12);
        ck_assert_double_ge(gmax, iv.hi - ex * step);
        /* the search's minimum is a value some phases reach: not below the bound */
        ck_assert_msg(iv.lo_outer <= gmin + 1e-12, "reading %d: bound %.10g above the grid minimum %.10g",
                      rd, iv.lo_outer, gmin);
        /* the grid's minimum is within ex * step / 2 of the true one */
        ck_assert_msg(iv.lo_outer >= gmin - 0.02 * (iv.lo - 1) - ex * step / 2 - 1e-12,
                      "reading %d: bound %.10g, grid minimum %.10g", rd, iv.lo_outer, gmin);
        ck_assert_int_eq(iv.bound_converged, 1);
        run_free(&r);
    }
    gq_model_free(m);
}
END_TEST

/* One carrier eccentricity on a symmetric stage: fixed in the carrier frame,
** it loads planet i by |A| cos(phi - psi_i), psi_i 120 deg apart, so the
** maximum over planets is least when phi sits between two planets: exactly
** 1 + (hi - 1) cos 60 deg = 1 + (hi - 1) / 2, for every position. */
START_TEST(test_phase_bound_analytic)
{
    gq_case c;
    sym_stage(&c);
    gq_model *m = build(&c);
    for (int rd = 0; rd < 2; rd++) {
        gq_ls_static_cfg cfg;
        cfg_init(&cfg, rd);
        cfg.errors.stage[0].carrier.e_m = 10e-6;
        run r;
        run_static(&c, m, &cfg, &r);
        gq_error err;
        gq_error_clear(&err);
        gq_ls_interval iv;
        ck_assert_int_eq(gq_ls_static_phase_interval(&c, m, r.s, &r.k, &cfg, 0, &iv, &err), GQ_OK);
        ck_assert_int_eq(gq_ls_static_phase_bound(&c, m, r.s, &r.k, &cfg, 0, &iv, &err), GQ_OK);
        double ex = iv.hi - 1, want = 1 + ex / 2;
        ck_assert_double_gt(ex, 1e-3);
        ck_assert_msg(fabs(iv.lo - want) <= 1e-6 * ex, "reading %d: lo %.10g, analytic %.10g", rd, iv.lo, want);
        ck_assert_msg(iv.lo_outer <= want + 1e-12 && iv.lo_outer >= want - 0.02 * (want - 1) - 1e-12,
                      "reading %d: bound %.10g, analytic %.10g", rd, iv.lo_outer, want);
        run_free(&r);
    }
    gq_model_free(m);
}
END_TEST

/* Two stages of the fixture in series (the second's sun on the first's carrier). */
static void two_stages(gq_case *c)
{
    sym_stage(c);
    c->n_stages = 2;
    c->stage[1] = c->stage[0];
    c->k_couple_Nm_per_rad[0] = 1e6;
}

static gq_ini *two_stage_ini(const char *target_stage, const char *precision)
{
    gq_error err;
    gq_error_clear(&err);
    gq_ini *ini = gq_ini_alloc("case/model.ini");
    gq_ini_add(ini, "errors.1", "e_s_um", "10", 2, &err);
    gq_ini_add(ini, "errors.1", "e_r_um", "8", 3, &err);
    gq_ini_add(ini, "errors.1", "e_p_um", "6", 4, &err);
    gq_ini_add(ini, "errors.1", "phase_p_deg", "0, 90, 200", 5, &err);
    gq_ini_add(ini, "errors.2", "e_s_um", "10", 6, &err);
    gq_ini_add(ini, "errors.2", "e_r_um", "10", 7, &err);
    gq_ini_add(ini, "loadshare", "static_supports", "rigid", 8, &err);
    gq_ini_add(ini, "loadshare", "reachable_supports", "rigid, floating", 9, &err);
    gq_ini_add(ini, "loadshare", "torque_range_Nm", "10, 200", 10, &err);
    gq_ini_add(ini, "loadshare", "positions_per_rev", "90", 11, &err);
    gq_ini_add(ini, "loadshare", "torque_target", "cal_s1", 12, &err);
    if (target_stage) gq_ini_add(ini, "loadshare", "torque_target_stage", target_stage, 13, &err);
    if (precision) gq_ini_add(ini, "loadshare", "torque_target_precision", precision, 14, &err);
    return ini;
}

static double vec(const gq_results *res, const char *key, int i)
{
    const gq_value *v = gq_results_get(res, key);
    ck_assert_msg(v && v->data && v->nrow * v->ncol == 2, "%s missing", key);
    return v->data[i];
}

/* The reachable set conditioned on the calibration: every admissible input
** (random phases, a torque that keeps stage I's coefficient in the target
** band) lands inside the rigorous outer set; the reached set lies inside
** the outer and the free sets and holds the case's own value; the torque
** interval is the formula's; a reading that cannot reproduce the target
** (floating: exactly 1) is said to be inadmissible. */
START_TEST(test_conditioned_reachable)
{
    gq_case c;
    two_stages(&c);
    gq_model *m = build(&c);
    gq_error err;
    gq_error_clear(&err);
    gq_ini *ini = two_stage_ini("1", "0.001");
    gq_ls_static_cfg cfg;
    int rc = gq_ls_static_cfg_parse(ini, &c, &cfg, &err);
    ck_assert_msg(rc == GQ_OK, "parse: %s", err.msg);
    ck_assert_int_eq(gq_ini_check_unused(ini, &err), GQ_OK);
    gq_results *res = gq_results_alloc();
    rc = gq_analysis_loadshare_static.run(&c, m, &cfg, res, &err);
    ck_assert_msg(rc == GQ_OK, "run: %s", err.msg);
    double s1 = gq_results_scalar(res, "loadshare_static.s1_max", NAN);
    double s2 = gq_results_scalar(res, "loadshare_static.s2_max", NAN);
    double e_lo = s1 - 1 - 0.001, e_hi = s1 - 1 + 0.001, t0 = c.input_torque_Nm;
    ck_assert_double_gt(e_lo, 0);
    /* no conditioned set for the target's own stage; both for the other */
    ck_assert_ptr_null(gq_results_get(res, "loadshare_static.s1_max_reachable"));
    ck_assert_ptr_nonnull(gq_results_get(res, "loadshare_static.s1_max_reachable_free"));
    double lo = vec(res, "loadshare_static.s2_max_reachable", 0), hi = vec(res, "loadshare_static.s2_max_reachable", 1);
    double olo = vec(res, "loadshare_static.s2_max_reachable_outer", 0);
    double ohi = vec(res, "loadshare_static.s2_max_reachable_outer", 1);
    double flo = vec(res, "loadshare_static.s2_max_reachable_free", 0);
    double fhi = vec(res, "loadshare_static.s2_max_reachable_free", 1);
    ck_assert_double_le(olo, lo);
    ck_assert_double_le(hi, ohi);
    ck_assert_double_le(flo, lo);
    ck_assert_double_le(hi, fhi);
    ck_assert_double_le(lo, s2 + 1e-12);
    ck_assert_double_le(s2, hi + 1e-12);
    ck_assert_double_lt(hi - lo, fhi - flo);   /* conditioning narrows the free set */
    /* the torques: the formula, from the published phase interval of stage I */
    double p1lo = vec(res, "loadshare_static.s1_max_phase_interval", 0);
    double p1hi = vec(res, "loadshare_static.s1_max_phase_interval", 1);
    double o1lo = vec(res, "loadshare_static.s1_max_phase_interval_outer", 0);
    ck_assert_double_le(o1lo, p1lo);
    double ta = fmax(10, t0 * (p1lo - 1) / e_hi), tb = fmin(200, t0 * (p1hi - 1) / e_lo);
    ck_assert_double_eq_tol(vec(res, "loadshare_static.torque_admissible_Nm", 0), ta, 1e-9 * ta);
    ck_assert_double_eq_tol(vec(res, "loadshare_static.torque_admissible_Nm", 1), tb, 1e-9 * tb);
    ck_assert_double_le(vec(res, "loadshare_static.torque_admissible_outer_Nm", 0), ta);
    /* the window the dynamic analysis conditions on: the same torques */
    double tin[2], tout[2];
    char adm[1200];
    rc = gq_ls_static_torque_window(&c, m, &cfg, tin, tout, adm, sizeof adm, &err);
    ck_assert_msg(rc == GQ_OK, "window: %s", err.msg);
    ck_assert(tin[0] == vec(res, "loadshare_static.torque_admissible_Nm", 0) &&
              tin[1] == vec(res, "loadshare_static.torque_admissible_Nm", 1));
    ck_assert(tout[0] == vec(res, "loadshare_static.torque_admissible_outer_Nm", 0) &&
              tout[1] == vec(res, "loadshare_static.torque_admissible_outer_Nm", 1));
    ck_assert_ptr_nonnull(strstr(adm, "floating (s1_sun, s2_sun): not admissible"));
    {
        gq_ls_static_cfg none = cfg;
        none.torque_target_stage = 0;   /* no calibration target: no window */
        ck_assert_int_eq(gq_ls_static_torque_window(&c, m, &none, tin, tout, adm, sizeof adm, &err), GQ_OK);
        ck_assert(isnan(tin[0]) && isnan(tout[1]));
    }
    /* every admissible input inside the outer set */
    run r;
    cfg.supports.reading = GQ_LS_SUPPORTS_RIGID;
    run_static(&c, m, &cfg, &r);
    gq_err_source src[GQ_ERR_MAX_SOURCES];
    int nsrc = gq_errors_sources(&cfg.errors, src), hit = 0;
    unsigned long long seed = 11;
    for (int q = 0; q < 150; q++) {
        double ph[GQ_ERR_MAX_SOURCES];
        for (int a = 0; a < nsrc; a++) ph[a] = 2 * GQ_PI * urand(&seed);
        double f1 = gq_ls_static_max_at(&c, m, r.s, &r.k, &cfg, 0, ph, 90);
        double f2 = gq_ls_static_max_at(&c, m, r.s, &r.k, &cfg, 1, ph, 90);
        double e = e_lo + (e_hi - e_lo) * urand(&seed), t = t0 * (f1 - 1) / e;
        if (t < 10 || t > 200) continue;
        double v = 1 + (f2 - 1) * t0 / t;
        hit++;
        ck_assert_msg(v >= olo - 1e-12 && v <= ohi + 1e-12, "admissible input %d: %.10g outside "
                      "[%.10g, %.10g]", q, v, olo, ohi);
    }
    ck_assert_int_gt(hit, 20);
    run_free(&r);
    const gq_value *ad = gq_results_get(res, "loadshare_static.admissible_readings");
    ck_assert_ptr_nonnull(ad);
    ck_assert_ptr_nonnull(strstr(ad->text, "rigid: admissible"));
    ck_assert_ptr_nonnull(strstr(ad->text, "floating (s1_sun, s2_sun): not admissible"));
    ck_assert_ptr_nonnull(gq_results_get(res, "loadshare_static.reachable_condition"));
    gq_results_free(res);
    gq_ini_free(ini);
    gq_model_free(m);
}
END_TEST

/* The calibration's keys: each missing or misplaced one is an input error at
** its file, line and key; and checked against the target entry of
** expected.ini before any analysis runs. */
START_TEST(test_condition_config_errors)
{
    gq_case c;
    two_stages(&c);
    gq_error err;
    gq_ls_static_cfg cfg;
    struct { const char *stage, *prec, *key; int line; } bad[] = {
        {NULL, "0.001", "loadshare.torque_target_stage", 12},
        {"1", NULL, "loadshare.torque_target_precision", 12},
        {"3", "0.001", "loadshare.torque_target_stage", 13},
        {"1", "-0.001", "loadshare.torque_target_precision", 14},
    };
    for (size_t q = 0; q < sizeof bad / sizeof bad[0]; q++) {
        gq_ini *ini = two_stage_ini(bad[q].stage, bad[q].prec);
        gq_error_clear(&err);
        ck_assert_int_eq(gq_ls_static_cfg_parse(ini, &c, &cfg, &err), GQ_EINPUT);
        ck_assert_str_eq(err.key, bad[q].key);
        ck_assert_int_eq(err.line, bad[q].line);
        ck_assert_str_eq(err.file, "case/model.ini");
        gq_ini_free(ini);
    }
    /* the keys without a target */
    gq_ini *ini = gq_ini_alloc("case/model.ini");
    gq_ini_add(ini, "loadshare", "torque_target_precision", "0.001", 5, &err);
    gq_error_clear(&err);
    ck_assert_int_eq(gq_ls_static_cfg_parse(ini, &c, &cfg, &err), GQ_EINPUT);
    ck_assert_str_eq(err.key, "loadshare.torque_target_precision");
    ck_assert_int_eq(err.line, 5);
    gq_ini_free(ini);
    ini = gq_ini_alloc("case/model.ini");
    gq_ini_add(ini, "loadshare", "interval_bound_rel", "1.5", 6, &err);
    gq_error_clear(&err);
    ck_assert_int_eq(gq_ls_static_cfg_parse(ini, &c, &cfg, &err), GQ_EINPUT);
    ck_assert_str_eq(err.key, "loadshare.interval_bound_rel");
    gq_ini_free(ini);

    /* against expected.ini: the stage of the target's quantity, a precision below its excess */
    const char *stage[3] = {"2", "1", "1"}, *prec[3] = {"0.001", "0.05", "0.001"};
    const char *key[3] = {"loadshare.torque_target_stage", "loadshare.torque_target_precision", NULL};
    const gq_analysis *an = gq_analysis_find("loadshare_static");
    for (int q = 0; q < 3; q++) {
        gq_ini *mi = two_stage_ini(stage[q], prec[q]);
        gq_error_clear(&err);
        ck_assert_int_eq(gq_ls_static_cfg_parse(mi, &c, &cfg, &err), GQ_OK);
        gq_ini *xi = gq_ini_alloc("case/expected.ini");
        gq_ini_add(xi, "cal_s1", "kind", "scalar", 1, &err);
        gq_ini_add(xi, "cal_s1", "quantity", "loadshare_static.s1_max", 2, &err);
        gq_ini_add(xi, "cal_s1", "value", "1.03", 3, &err);
        gq_ini_add(xi, "cal_s1", "rel_tol", "0.2", 4, &err);
        gq_ini_add(xi, "cal_s1", "role", "calibration", 5, &err);
        gq_ini_add(xi, "cal_s1", "source", "test", 6, &err);
        gq_expected *x = NULL;
        int rc = gq_expected_parse(xi, &x, &err);
        ck_assert_msg(rc == GQ_OK, "%s", err.msg);
        gq_error_clear(&err);
        rc = gq_analysis_validate(an, mi, &cfg, x, &err);
        if (key[q]) {
            ck_assert_int_eq(rc, GQ_EINPUT);
            ck_assert_str_eq(err.key, key[q]);
            int line = strstr(key[q], "stage") ? 13 : 14;
            ck_assert_int_eq(err.line, line);
        } else {
            ck_assert_msg(rc == GQ_OK, "%s", err.msg);
        }
        gq_expected_free(x);
        gq_ini_free(xi);
        gq_ini_free(mi);
    }
}
END_TEST

Suite *suite_loadshare_static(void)
{
    Suite *s = suite_create("loadshare_static");
    TCase *tc = tcase_create("supports");
    tcase_add_test(tc, test_supports_parse);
    tcase_add_test(tc, test_invariants_each_reading);
    tcase_add_test(tc, test_rigid_holds_members);
    tcase_add_test(tc, test_centripetal_diagnosis);
    suite_add_tcase(s, tc);
    tc = tcase_create("phases");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_identical_planet_phases_cancel);
    tcase_add_test(tc, test_excess_scales_with_torque);
    tcase_add_test(tc, test_phase_interval);
    tcase_add_test(tc, test_single_error_interval);
    tcase_add_test(tc, test_analysis_reachable);
    tcase_add_test(tc, test_torque_fit);
    tcase_add_test(tc, test_box_terms_kernel);
    tcase_add_test(tc, test_phase_bound_grid);
    tcase_add_test(tc, test_phase_bound_analytic);
    tcase_add_test(tc, test_conditioned_reachable);
    tcase_add_test(tc, test_condition_config_errors);
    suite_add_tcase(s, tc);
    tc = tcase_create("independent");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_independent_small);
    tcase_add_test(tc, test_independent_flagship);
    suite_add_tcase(s, tc);
    return s;
}
