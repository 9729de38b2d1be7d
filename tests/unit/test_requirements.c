/*
** test_requirements.c -- requirements, factors of safety and margins
** (gq_requirements.h):
**   - the margin-of-safety arithmetic of each kind (maximum, minimum, band
**     exclusion) against hand values, and a band-exclusion requirement at its
**     edges (MoS exactly 0 on the widened edge, negative just inside);
**   - the evaluation on a synthetic results store: worst element governs,
**     row selection by name and number, unit conversion, missing quantity and
**     unit mismatch are ERROR, --only gives SKIP, the verdict strings;
**   - requirements.ini errors: each names file, line and key;
**   - the derived quantities on the hardware case's gears with synthetic
**     load-sharing results: K_gamma (capped at N), K_v, and the ISO 6336
**     stresses equal gq_iso6336_pair with those factors;
**   - the hardware case end to end (modal, random and static load sharing
**     only): results.json carries the requirements with every field and the
**     qualification verdict, junit.xml a requirements suite, the report the
**     qualification box; a requirement not met is counted for the exit status.
*/
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "gq_case.h"
#include "gq_check.h"
#include "gq_diff.h"
#include "gq_ini.h"
#include "gq_pipeline.h"
#include "gq_requirements.h"
#include "gq_results.h"
#include "gq_strength.h"
#include "fixtures.h"

static gq_requirement req(int kind, double limit, double fos)
{
    gq_requirement r;
    memset(&r, 0, sizeof r);
    r.kind = kind;
    r.limit = limit;
    r.fos = fos;
    r.row = r.col = -1;
    return r;
}

START_TEST(t_margin_arithmetic)
{
    gq_requirement r = req(GQ_REQ_MAXIMUM, 100, 1.5);
    ck_assert_double_eq_tol(gq_requirement_margin(&r, 50), 100.0 / 75.0 - 1, 1e-15);
    ck_assert_double_eq_tol(gq_requirement_margin(&r, 100.0 / 1.5), 0, 1e-15);   /* exactly at the limit / FoS */
    ck_assert(gq_requirement_margin(&r, 70) < 0);
    ck_assert_double_eq_tol(gq_requirement_margin(&r, -50), 100.0 / 75.0 - 1, 1e-15); /* magnitude */
    ck_assert(isinf(gq_requirement_margin(&r, 0)));
    ck_assert(isnan(gq_requirement_margin(&r, NAN)));
    r = req(GQ_REQ_MINIMUM, 100, 1.2);
    ck_assert_double_eq_tol(gq_requirement_margin(&r, 150), 150.0 / 120.0 - 1, 1e-15);
    ck_assert_double_eq_tol(gq_requirement_margin(&r, 120), 0, 1e-15);
    ck_assert(gq_requirement_margin(&r, 119) < 0);
    ck_assert(gq_requirement_margin(&r, -5) < -1);                                 /* negative values fail */
}
END_TEST

START_TEST(t_band_edges)
{
    /* band 5 .. 100 Hz, separation 0.414, FoS 1.1: excluded ]5/(1.414*1.1), 100*1.414*1.1[ */
    gq_requirement r = req(GQ_REQ_BAND_EXCLUSION, 0, 1.1);
    r.band_lo = 5;
    r.band_hi = 100;
    r.separation = 0.414;
    double hi = 100 * 1.414 * 1.1, lo = 5 / (1.414 * 1.1);
    ck_assert_double_eq_tol(gq_requirement_margin(&r, hi), 0, 1e-14);
    ck_assert(gq_requirement_margin(&r, hi * (1 - 1e-9)) < 0);
    ck_assert(gq_requirement_margin(&r, hi * (1 + 1e-9)) > 0);
    ck_assert_double_eq_tol(gq_requirement_margin(&r, 2 * hi), 1, 1e-14);
    ck_assert_double_eq_tol(gq_requirement_margin(&r, lo), 0, 1e-14);
    ck_assert(gq_requirement_margin(&r, lo * (1 + 1e-9)) < 0);
    ck_assert(gq_requirement_margin(&r, lo * (1 - 1e-9)) > 0);
    ck_assert_double_eq_tol(gq_requirement_margin(&r, lo / 2), 1, 1e-14);
    /* inside the band: negative on both sides of the geometric centre sqrt(500) */
    ck_assert(gq_requirement_margin(&r, 94) < 0);
    ck_assert(gq_requirement_margin(&r, 22.3) < 0 && gq_requirement_margin(&r, 22.4) < 0);
    /* the flagship's 94 Hz first mode lies in table 7's band */
    ck_assert_double_eq_tol(gq_requirement_margin(&r, 94), 94 / hi - 1, 1e-14);
}
END_TEST

static gq_results *synthetic(void)
{
    gq_results *r = gq_results_alloc();
    const double f[4] = {150, 250, 90, 3000};
    gq_results_put_vector(r, "modal.frequencies_hz", "Hz", 4, f, NULL);
    const double x[3] = {1e-6, 5e-6, 2e-6};
    const char *rn[3] = {"s1.x_s", "s1.y_s", "s2.y_c"};
    gq_results_put(r, "qualification.sine_disp_peak", "m", "", 3, 1, x, NULL, rn, NULL);
    const double t[4] = {1, 10, 2, 20};
    const char *cn[2] = {"a [MPa]", "b [MPa]"};
    gq_results_put(r, "loadshare_static.table", "-", "", 2, 2, t, cn, NULL, NULL);
    return r;
}

START_TEST(t_eval_selection_units_errors)
{
    gq_results *res = synthetic();
    gq_requirements q;
    memset(&q, 0, sizeof q);
    gq_requirement R[7];
    R[0] = req(GQ_REQ_BAND_EXCLUSION, 0, 1);            /* all frequencies: 90 Hz governs */
    R[0].band_lo = 5; R[0].band_hi = 100; R[0].separation = 0.2;
    strcpy(R[0].quantity, "modal.frequencies_hz"); strcpy(R[0].unit, "Hz"); strcpy(R[0].analysis, "modal");
    R[1] = req(GQ_REQ_MAXIMUM, 4, 1.25);                 /* um limit on a metre quantity, worst row */
    strcpy(R[1].quantity, "qualification.sine_disp_peak"); strcpy(R[1].unit, "um"); strcpy(R[1].analysis, "sweep");
    R[2] = R[1];                                          /* by row name */
    strcpy(R[2].row_name, "s2.y_c");
    R[3] = req(GQ_REQ_MINIMUM, 5, 1);                    /* column 2 in MPa, by number */
    strcpy(R[3].quantity, "loadshare_static.table"); strcpy(R[3].unit, "MPa"); strcpy(R[3].analysis, "loadshare_static");
    R[3].col = 1;
    R[4] = R[3];                                          /* unit mismatch */
    strcpy(R[4].unit, "Hz");
    R[5] = R[1];                                          /* absent quantity */
    strcpy(R[5].quantity, "qualification.sigma_F"); strcpy(R[5].analysis, "loadshare_dynamic");
    R[6] = R[3];                                          /* row outside */
    R[6].row = 7;
    q.n = 7;
    q.r = R;
    gq_req_results *rr = NULL;
    gq_error err;
    ck_assert_int_eq(gq_requirements_eval(&q, res, NULL, &rr, &err), GQ_OK);
    ck_assert_int_eq(rr->n, 7);
    ck_assert_int_eq(rr->v[0].verdict, GQ_VERDICT_FAIL);
    ck_assert_double_eq_tol(rr->v[0].computed, 90, 1e-15);
    ck_assert_double_eq_tol(rr->v[0].margin, 90 / (1.2 * 100) - 1, 1e-14);   /* above the centre sqrt(500) */
    ck_assert_str_eq(rr->v[0].element, "row 3");
    ck_assert_int_eq(rr->v[1].verdict, GQ_VERDICT_FAIL);                /* 5 um > 4/1.25 */
    ck_assert_double_eq_tol(rr->v[1].computed, 5, 1e-9);
    ck_assert_str_eq(rr->v[1].element, "s1.y_s");
    ck_assert_double_eq_tol(rr->v[1].margin, 4 / (1.25 * 5) - 1, 1e-9);
    ck_assert_int_eq(rr->v[2].verdict, GQ_VERDICT_PASS);                /* 2 um */
    ck_assert_double_eq_tol(rr->v[2].margin, 4 / (1.25 * 2) - 1, 1e-9);
    ck_assert_int_eq(rr->v[3].verdict, GQ_VERDICT_PASS);                /* column 2: 10, 20 >= 5 */
    ck_assert_double_eq_tol(rr->v[3].computed, 10, 1e-15);
    ck_assert_int_eq(rr->v[4].verdict, GQ_VERDICT_ERROR);
    ck_assert_ptr_nonnull(strstr(rr->v[4].note, "unit"));
    ck_assert_int_eq(rr->v[5].verdict, GQ_VERDICT_ERROR);
    ck_assert_ptr_nonnull(strstr(rr->v[5].note, "not computed"));
    ck_assert_int_eq(rr->v[6].verdict, GQ_VERDICT_ERROR);
    ck_assert_int_eq(rr->n_met, 2);
    ck_assert_int_eq(rr->n_not_met, 2);
    ck_assert_int_eq(rr->n_error, 3);
    ck_assert_str_eq(gq_req_verdict(rr), "REQUIREMENTS NOT MET");
    gq_req_results_free(rr);
    /* --only: requirements of other analyses are skipped (modal always runs) */
    q.n = 3;
    ck_assert_int_eq(gq_requirements_eval(&q, res, "random", &rr, &err), GQ_OK);
    ck_assert_int_eq(rr->v[0].verdict, GQ_VERDICT_FAIL);
    ck_assert_int_eq(rr->v[1].verdict, GQ_VERDICT_SKIP);
    ck_assert_int_eq(rr->n_skip, 2);
    gq_req_results_free(rr);
    q.n = 1;
    R[0].separation = 0; R[0].band_hi = 80;               /* 90 Hz above 80 Hz: met */
    ck_assert_int_eq(gq_requirements_eval(&q, res, NULL, &rr, &err), GQ_OK);
    ck_assert_str_eq(gq_req_verdict(rr), "ALL REQUIREMENTS MET");
    gq_req_results_free(rr);
    ck_assert_str_eq(gq_req_verdict(NULL), "NO REQUIREMENTS");
    gq_results_free(res);
}
END_TEST

static const char *GOOD =
    "[design]\n"
    "torque_Nm = 0.5\n"
    "K_A = 1.25\n"
    "source = test\n"
    "\n"
    "[R1]\n"
    "text = first mode above the band\n"
    "source = table 7\n"
    "quantity = modal.frequencies_hz\n"
    "row = 1\n"
    "kind = band_exclusion\n"
    "band = 5, 100\n"
    "separation = 0.414\n"
    "unit = Hz\n"
    "fos = 1\n"
    "fos_source = none on frequency\n"
    "\n"
    "[R2]\n"
    "text = root stress\n"
    "source = ISO 6336-3\n"
    "quantity = qualification.sigma_F\n"
    "row = s1.sun\n"
    "kind = maximum\n"
    "limit = 850\n"
    "unit = MPa\n"
    "fos = 1.5\n"
    "fos_source = S_Fmin\n";

/* Parse GOOD with the line `from` replaced by `to` (to == NULL deletes it); return the status. */
static int parse_mod(const char *from, const char *to, gq_error *err)
{
    char buf[4096];
    const char *p = strstr(GOOD, from);
    ck_assert_ptr_nonnull(p);
    size_t pre = (size_t)(p - GOOD);
    snprintf(buf, sizeof buf, "%.*s%s%s", (int)pre, GOOD, to ? to : "", p + strlen(from));
    gq_ini *ini = NULL;
    gq_error_clear(err);
    int rc = gq_ini_parse_buffer("requirements.ini", buf, strlen(buf), &ini, err);
    gq_requirements *q = NULL;
    if (!rc) rc = gq_requirements_parse(ini, &q, err);
    if (!rc) rc = gq_ini_check_unused(ini, err);
    gq_requirements_free(q);
    gq_ini_free(ini);
    return rc;
}

START_TEST(t_file_good_and_errors)
{
    gq_error err;
    gq_ini *ini = NULL;
    ck_assert_int_eq(gq_ini_parse_buffer("requirements.ini", GOOD, strlen(GOOD), &ini, &err), GQ_OK);
    gq_requirements *q = NULL;
    ck_assert_int_eq(gq_requirements_parse(ini, &q, &err), GQ_OK);
    ck_assert_int_eq(gq_ini_check_unused(ini, &err), GQ_OK);
    ck_assert_int_eq(q->n, 2);
    ck_assert_str_eq(q->r[0].id, "R1");
    ck_assert_int_eq(q->r[0].kind, GQ_REQ_BAND_EXCLUSION);
    ck_assert_int_eq(q->r[0].row, 1e-15);
    ck_assert_str_eq(q->r[1].row_name, "s1.sun");
    ck_assert_str_eq(q->r[1].analysis, "loadshare_dynamic");
    ck_assert_double_eq_tol(q->design.K_A, 1.25, 1e-15);
    ck_assert_double_eq_tol(q->design.torque_Nm, 0.5, 1e-15);
    ck_assert_int_eq(q->r[1].line, 18);
    gq_requirements_free(q);
    gq_ini_free(ini);

    static const struct { const char *from, *to, *key; int line; } E[] = {
        {"fos = 1.5\n", "fos = 0.9\n", "R2.fos", 26},
        {"fos_source = S_Fmin\n", "", "R2.fos_source", 18},
        {"source = table 7\n", "source = \n", "R1.source", 8},
        {"quantity = qualification.sigma_F\n", "quantity = qualification.sigma_X\n", "R2.quantity", 21},
        {"quantity = modal.frequencies_hz\n", "quantity = nosuch.f\n", "R1.quantity", 9},
        {"band = 5, 100\n", "band = 100, 5\n", "R1.band", 12},
        {"band = 5, 100\n", "limit = 100\n", "R1.limit", 12},
        {"kind = maximum\n", "kind = smallest\n", "R2.kind", 23},
        {"unit = MPa\n", "unit = MPa\nfactor = 2\n", NULL, 26},
        {"row = 1\n", "row = 0\n", "R1.row", 10},
        {"K_A = 1.25\n", "K_A = 0.8\n", "design.K_A", 3},
        {"text = root stress\n", "", "R2.text", 18},
        {"limit = 850\n", "limit = -3\n", "R2.limit", 24},
    };
    for (size_t i = 0; i < sizeof E / sizeof E[0]; i++) {
        int rc = parse_mod(E[i].from, E[i].to, &err);
        char eb[1400];
        ck_assert_msg(rc == GQ_EINPUT, "case %zu: rc %d", i, rc);
        ck_assert_msg(!strcmp(err.file, "requirements.ini"), "case %zu: file %s", i, err.file);
        ck_assert_msg(err.line == E[i].line, "case %zu: line %d, expected %d (%s)", i, err.line, E[i].line,
                      gq_error_format(&err, eb, sizeof eb));
        if (E[i].key) ck_assert_msg(!strcmp(err.key, E[i].key), "case %zu: key '%s'", i, err.key);
    }
}
END_TEST

/* The hardware case's case data (gears, supports) for the derived quantities. */
static gq_case *hardware_case(gq_ini **ini)
{
    gq_error err;
    char eb[1400];
    ck_assert_msg(gq_ini_read("reference/xiao2018_hardware/model.ini", ini, &err) == GQ_OK, "%s",
                  gq_error_format(&err, eb, sizeof eb));
    gq_case *c = NULL;
    ck_assert_msg(gq_case_parse(*ini, "reference/xiao2018_hardware", &c, &err) == GQ_OK, "%s",
                  gq_error_format(&err, eb, sizeof eb));
    return c;
}

START_TEST(t_derive_strength)
{
    gq_ini *ini = NULL;
    gq_case *c = hardware_case(&ini);
    gq_results *res = gq_results_alloc();
    const double T = 0.5;
    /* stage 1: contact loss in the linear model (max 4.9 > N = 3: capped); stage 2: 1.2 */
    gq_results_put_scalar(res, "loadshare_static.s1_max", "-", 4.9, NULL);
    gq_results_put_scalar(res, "loadshare_static.s2_max", "-", 1.2, NULL);
    gq_results_put_scalar(res, "loadshare_static.s1_torque_sun", "N m", T, NULL);
    gq_results_put_scalar(res, "loadshare_static.s2_torque_sun", "N m", T * 5, NULL);
    const double fnom1 = T / (3 * c->stage[0].r_s_m), fnom2 = 5 * T / (3 * c->stage[1].r_s_m);
    /* (t, F1, F2, F3) curves with a known largest force */
    double a1[8] = {0, fnom1 * 2, fnom1, fnom1 * 3.6, 0.001, fnom1, fnom1, fnom1};
    double a2[8] = {0, fnom2 * 1.1, fnom2 * 1.3, fnom2, 0.001, fnom2 * 0.9, fnom2, fnom2};
    double lo[8] = {0, fnom2 * 0.5, fnom2 * 0.5, fnom2 * 0.5, 0.001, fnom2 * 0.5, fnom2, fnom2 * 0.5}; /* below K_gamma: K_v = 1 */
    gq_results_put(res, "loadshare_dynamic.s1_sun_force", "N", "", 2, 4, a1, NULL, NULL, NULL);
    gq_results_put(res, "loadshare_dynamic.s1_ring_force", "N", "", 2, 4, a1, NULL, NULL, NULL);
    gq_results_put(res, "loadshare_dynamic.s2_sun_force", "N", "", 2, 4, a2, NULL, NULL, NULL);
    gq_results_put(res, "loadshare_dynamic.s2_ring_force", "N", "", 2, 4, lo, NULL, NULL, NULL);
    gq_requirements q;
    memset(&q, 0, sizeof q);
    gq_requirement dummy = req(GQ_REQ_MAXIMUM, 1, 1);
    q.n = 1;
    q.r = &dummy;
    q.design.torque_Nm = NAN;
    q.design.K_A = 1.25; q.design.K_Hbeta = 1.1; q.design.K_Fbeta = 1.1;
    q.design.K_Halpha = q.design.K_Falpha = 1;
    gq_error err;
    ck_assert_int_eq(gq_qualification_derive(c, &q, res, &err), GQ_OK);
    ck_assert_double_eq_tol(gq_results_at(res, "qualification.K_gamma", 0, 0, NAN), 3.0, 1e-15);
    ck_assert_double_eq_tol(gq_results_at(res, "qualification.K_gamma", 1, 0, NAN), 1.2, 1e-15);
    ck_assert_double_eq_tol(gq_results_at(res, "qualification.K_v", 0, 0, NAN), 3.6 / 3.0, 1e-12);
    ck_assert_double_eq_tol(gq_results_at(res, "qualification.K_v", 2, 0, NAN), 1.3 / 1.2, 1e-12);
    ck_assert_double_eq_tol(gq_results_at(res, "qualification.K_v", 3, 0, NAN), 1.0, 1e-15);
    ck_assert_double_eq_tol(gq_results_at(res, "qualification.load_factor", 0, 0, NAN), 3.6, 1e-12);
    ck_assert_double_eq_tol(gq_results_at(res, "qualification.mesh_force_dyn_max", 2, 0, NAN), 1.3 * fnom2, 1e-9);
    /* the stage 2 sun's root stress is gq_iso6336_pair's with those factors */
    const gq_stage_geometry *g = &c->stage[1].geom;
    gq_iso_pair p;
    gq_iso_pair_default(&p);
    p.z1 = g->sun.z; p.z2 = g->planet.z; p.m_n_m = g->module_m; p.b_m = g->face_width_m;
    p.hfP_coef = g->hf_coef; p.rhofP_coef = g->rho_f_coef; p.ha_coef = g->ha_coef;
    p.F_t_N = 5 * T / (3 * 0.5 * g->module_m * g->sun.z);
    p.K_A = 1.25; p.K_Hbeta = 1.1; p.K_Fbeta = 1.1; p.K_gamma = 1.2; p.K_v = 1.3 / 1.2;
    gq_iso_stress s;
    ck_assert_int_eq(gq_iso6336_pair(&p, &s, &err), GQ_OK);
    ck_assert_double_eq_tol(gq_results_at(res, "qualification.sigma_F", 2, 0, NAN), s.sigma_F_Pa[0] / 1e6, 1e-9);
    ck_assert_double_eq_tol(gq_results_at(res, "qualification.sigma_H", 2, 0, NAN),
                            fmax(s.sigma_H_Pa[0], s.sigma_H_Pa[1]) / 1e6, 1e-9);
    /* a root stress is linear in the torque: half the design torque, half the stress */
    gq_results *res2 = gq_results_alloc();
    gq_results_merge(res2, res, NULL);
    double s_full = gq_results_at(res2, "qualification.sigma_F", 0, 0, NAN);
    q.design.torque_Nm = T / 2;
    ck_assert_int_eq(gq_qualification_derive(c, &q, res2, &err), GQ_OK);
    ck_assert_double_eq_tol(gq_results_at(res2, "qualification.sigma_F", 0, 0, NAN), s_full / 2, 1e-9 * s_full);
    /* without the dynamic analysis: K_gamma only, no stresses */
    gq_results *res3 = gq_results_alloc();
    gq_results_put_scalar(res3, "loadshare_static.s1_max", "-", 1.1, NULL);
    ck_assert_int_eq(gq_qualification_derive(c, &q, res3, &err), GQ_OK);
    ck_assert_ptr_nonnull(gq_results_get(res3, "qualification.K_gamma"));
    ck_assert_ptr_null(gq_results_get(res3, "qualification.sigma_F"));
    gq_results_free(res3);
    gq_results_free(res2);
    gq_results_free(res);
    gq_case_free(c);
    gq_ini_free(ini);
}
END_TEST

START_TEST(t_diff_margins_and_verdicts)
{
    /* a requirement whose verdict flips is a verdict change of the diff; a margin is a number */
    gq_requirement R = req(GQ_REQ_MAXIMUM, 10, 1);
    strcpy(R.id, "R1"); strcpy(R.quantity, "modal.x"); strcpy(R.unit, "Hz"); strcpy(R.analysis, "modal");
    gq_requirements q;
    memset(&q, 0, sizeof q);
    q.n = 1;
    q.r = &R;
    gq_results *a = gq_results_alloc(), *b = gq_results_alloc();
    gq_results_put_scalar(a, "modal.x", "Hz", 5, NULL);
    gq_results_put_scalar(b, "modal.x", "Hz", 12, NULL);
    gq_req_results *ra = NULL, *rb = NULL;
    gq_error err;
    ck_assert_int_eq(gq_requirements_eval(&q, a, NULL, &ra, &err), GQ_OK);
    ck_assert_int_eq(gq_requirements_eval(&q, b, NULL, &rb, &err), GQ_OK);
    ck_assert_int_eq(gq_requirements_publish(ra, a, &err), GQ_OK);
    ck_assert_int_eq(gq_requirements_publish(rb, b, &err), GQ_OK);
    ck_assert_double_eq_tol(gq_results_scalar(a, "qualification.margin", NAN), 1.0, 1e-15);
    gq_diff_opts o;
    gq_diff_opts_default(&o);
    gq_diff *d = NULL;
    ck_assert_int_eq(gq_diff_compute(a, NULL, b, NULL, &o, &d, &err), GQ_OK);
    int verdict = 0, margin = 0;
    for (int i = 0; i < d->n; i++) {
        if (!strcmp(d->item[i].key, "qualification.verdict_code")) verdict = d->item[i].status == GQ_DIFF_VERDICT;
        if (!strcmp(d->item[i].key, "qualification.margin"))
            margin = d->item[i].status == GQ_DIFF_BEYOND && fabs(d->item[i].next - (10.0 / 12 - 1)) < 1e-15;
    }
    ck_assert(verdict && margin);
    ck_assert(gq_diff_significant(d));
    gq_diff_free(d);
    gq_req_results_free(ra);
    gq_req_results_free(rb);
    gq_results_free(a);
    gq_results_free(b);
}
END_TEST

START_TEST(t_hardware_case_package)
{
    char out[] = "/tmp/gq_req_XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(out));
    gq_pipeline_summary s;
    gqt_run_package("reference/xiao2018_hardware", out, "modal,random,loadshare_static", NULL, &s);
    ck_assert(s.n_requirements >= 10);
    ck_assert_int_eq(s.n_req_met + s.n_req_not_met + s.n_req_error + 0 <= s.n_requirements, 1);
    /* stage I planets lose contact with 10 um errors on the physical drive: REQ-07 is not met */
    ck_assert(s.n_req_not_met >= 1);
    char p[600];
    snprintf(p, sizeof p, "%s/results.json", out);
    json_error_t je;
    json_t *root = json_load_file(p, 0, &je);
    ck_assert_ptr_nonnull(root);
    json_t *reqs = json_object_get(root, "requirements");
    ck_assert(json_is_array(reqs) && json_array_size(reqs) == (size_t)s.n_requirements);
    static const char *const F[] = {"id", "source", "quantity", "computed", "limit", "fos", "fos_source",
                                    "margin", "verdict", NULL};
    int seen07 = 0;
    for (size_t i = 0; i < json_array_size(reqs); i++) {
        json_t *r = json_array_get(reqs, i);
        for (int k = 0; F[k]; k++) ck_assert_msg(json_object_get(r, F[k]) != NULL, "requirement %zu lacks %s", i, F[k]);
        ck_assert(strlen(json_string_value(json_object_get(r, "source"))) > 0);
        ck_assert(strlen(json_string_value(json_object_get(r, "fos_source"))) > 0);
        ck_assert(json_real_value(json_object_get(r, "fos")) >= 1.0);
        const char *v = json_string_value(json_object_get(r, "verdict"));
        if (!strcmp(v, "MET") || !strcmp(v, "NOT MET")) ck_assert(json_is_number(json_object_get(r, "margin")));
        if (!strcmp(json_string_value(json_object_get(r, "id")), "REQ-07-planets-loaded-s1")) {
            seen07 = 1;
            ck_assert_str_eq(v, "NOT MET");
        }
    }
    ck_assert(seen07);
    json_t *qual = json_object_get(root, "qualification");
    ck_assert_str_eq(json_string_value(json_object_get(qual, "verdict")), "REQUIREMENTS NOT MET");
    ck_assert_ptr_nonnull(json_object_get(root, "verdict"));
    json_decref(root);
    snprintf(p, sizeof p, "%s/junit.xml", out);
    char *x = gqt_slurp(p, NULL);
    ck_assert_ptr_nonnull(x);
    ck_assert_ptr_nonnull(strstr(x, "name=\"xiao2018_hardware.requirements\""));
    ck_assert_ptr_nonnull(strstr(x, "type=\"NOT MET\""));
    free(x);
    snprintf(p, sizeof p, "pdftotext -l 6 %s/report.pdf %s/r.txt 2>/dev/null", out, out);
    ck_assert_int_eq(system(p), 1e-15);
    snprintf(p, sizeof p, "%s/r.txt", out);
    x = gqt_slurp(p, NULL);
    ck_assert_ptr_nonnull(x);
    ck_assert_ptr_nonnull(strstr(x, "QUALIFICATION VERDICT"));
    ck_assert_ptr_nonnull(strstr(x, "Compliance matrix"));
    ck_assert_ptr_nonnull(strstr(x, "REQ-07-planets-loaded-s1"));
    free(x);
    snprintf(p, sizeof p, "rm -rf %s", out);
    ck_assert_int_eq(system(p), 1e-15);
}
END_TEST

Suite *suite_requirements(void)
{
    Suite *s = suite_create("requirements");
    TCase *tc = tcase_create("margins");
    tcase_add_test(tc, t_margin_arithmetic);
    tcase_add_test(tc, t_band_edges);
    tcase_add_test(tc, t_eval_selection_units_errors);
    tcase_add_test(tc, t_file_good_and_errors);
    tcase_add_test(tc, t_derive_strength);
    tcase_add_test(tc, t_diff_margins_and_verdicts);
    suite_add_tcase(s, tc);
    TCase *tw = tcase_create("hardware_case");
    tcase_set_timeout(tw, 300);
    tcase_add_test(tw, t_hardware_case_package);
    suite_add_tcase(s, tw);
    return s;
}
