/*
** test_uq.c -- the validation uncertainty of the predictions (ASME V&V 20):
**   - first-order propagation of the calibrated parameters' posterior against
**     an analytic case (tests/data/uq: every stiffness shares one log-scale
**     factor, so f(lambda K) = sqrt(lambda) f gives the sensitivities' sums
**     1/2 and -1/2 and u_input = f SIGMA / 2 exactly to first order);
**   - the sampled estimate (posterior draws made by the study generator, each
**     draw's model written as the campaign writes it) converges to the
**     first-order one on a smooth quantity (the frequencies);
**   - the campaign file u_input.ini: strict parsing, the digest guard (a
**     campaign of another model.ini is reported stale, its value never used),
**     and end to end: a posterior campaign planned, run with 1 and with 2
**     workers and merged gives byte-identical files, the run uses its u_input
**     while model.ini is unchanged and reports it stale after one byte of
**     model.ini changed;
**   - the numerical uncertainty of a MAC from the eigenpair bound.
** The command-line parts start ./gearqual, built by `make test` first.
*/
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fixtures.h"
#include "gq_analysis.h"
#include "gq_calibrate.h"
#include "gq_case.h"
#include "gq_check.h"
#include "gq_modal.h"
#include "gq_model.h"
#include "gq_study.h"

#define UQ_DIR "tests/data/uq"
#define SIGMA 0.1
#define N_STIFF 9   /* the first 9 [calibration.*] of tests/data/uq are stiffnesses, the rest masses */

/* Natural frequencies of a model text (ascending), into f (n). */
static int freqs_of_text(const char *text, double *f, int nmax)
{
    gq_ini *ini = NULL;
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_ini_parse_buffer("draw.ini", text, strlen(text), &ini, &err), GQ_OK);
    gq_case *c = NULL;
    ck_assert_msg(gq_case_parse(ini, UQ_DIR, &c, &err) == GQ_OK, "%s", err.msg);
    gq_model *m = NULL;
    ck_assert_int_eq(gq_model_build(c, &m, &err), GQ_OK);
    int n = m->ndof;
    double *K = malloc(sizeof(double) * (size_t)n * (size_t)n);
    gq_model_stiffness(m, K);
    gq_modal *md = gq_modal_alloc(n);
    ck_assert_int_eq(gq_modal_solve(m, K, md, &err), GQ_OK);
    for (int j = 0; j < n && j < nmax; j++) f[j] = md->freq_hz[j];
    gq_modal_free(md);
    free(K);
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(ini);
    return n;
}

/* The calibration analysis' first-order u_input of the frequencies. */
static const gq_value *first_order(gq_results **res_out)
{
    gq_ini *ini = gqt_read_ini(UQ_DIR "/model.ini");
    gq_error err;
    gq_error_clear(&err);
    gq_case *c = NULL;
    ck_assert_int_eq(gq_case_parse(ini, UQ_DIR, &c, &err), GQ_OK);
    const gq_analysis *a = gq_analysis_find("calibration");
    ck_assert_ptr_nonnull(a);
    void *cfg = NULL;
    ck_assert_msg(a->configure(ini, c, &cfg, &err) == GQ_OK, "%s", err.msg);
    gq_model *m = NULL;
    ck_assert_int_eq(gq_model_build(c, &m, &err), GQ_OK);
    gq_results *res = gq_results_alloc();
    ck_assert_msg(a->run(c, m, cfg, res, &err) == GQ_OK, "%s", err.msg);
    a->cfg_free(cfg);
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(ini);
    *res_out = res;
    const gq_value *u = gq_results_get(res, "calibration.u_input.modal.frequencies_hz");
    ck_assert_ptr_nonnull(u);
    return u;
}

/* d ln f / d ln p of every mode sums to 1/2 over the stiffnesses and -1/2
** over the masses (f(lambda K, M) = sqrt(lambda) f = f(K, M / lambda)), and
** the propagated u_input is f SIGMA / 2 (the common factor), to 3e-4. */
START_TEST(first_order_against_homogeneity)
{
    gq_ini *ini = gqt_read_ini(UQ_DIR "/model.ini");
    gq_calib_spec *sp = malloc(sizeof *sp);
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_calib_spec_parse(ini, sp, &err), GQ_OK);
    ck_assert_int_eq(sp->n, 17);
    ck_assert(sp->has_cov);
    int nd = 0;
    double *f = NULL, *dl = NULL, *un = NULL;
    ck_assert_int_eq(gq_calib_case_freq_sens(ini, UQ_DIR, sp, &nd, &f, &dl, &un, &err), GQ_OK);
    ck_assert_int_eq(nd, 18);
    for (int j = 0; j < nd; j++) {
        double sk = 0, sm = 0;
        for (int i = 0; i < sp->n; i++) *(i < N_STIFF ? &sk : &sm) += dl[(size_t)j * sp->n + i];
        ck_assert_msg(fabs(sk - 0.5) < 1e-6 && fabs(sm + 0.5) < 1e-6, "mode %d: sums %.9g %.9g", j + 1, sk, sm);
        ck_assert_msg(un[j] >= 0 && un[j] < 1e-6 * f[j], "mode %d: u_num %g", j + 1, un[j]);
    }
    gq_results *res = NULL;
    const gq_value *u = first_order(&res);
    ck_assert_int_eq(u->nrow, nd);
    for (int j = 0; j < nd; j++)
        ck_assert_msg(fabs(u->data[j] / (f[j] * SIGMA / 2) - 1) < 3e-4, "mode %d: u_input %.9g, f sigma/2 %.9g",
                      j + 1, u->data[j], f[j] * SIGMA / 2);
    /* the shape angles (u_num of a MAC): round-off, positive */
    const gq_value *th = gq_results_get(res, "calibration.u_num.modal.shapes_unit");
    ck_assert_ptr_nonnull(th);
    for (int j = 0; j < nd; j++) ck_assert_msg(th->data[j] > 0 && th->data[j] < 1e-8, "mode %d: %g", j + 1, th->data[j]);
    gq_results_free(res);
    free(f);
    free(dl);
    free(un);
    free(sp);
    gq_ini_free(ini);
}
END_TEST

/* The posterior draws the campaign makes (gq_study_bind_posterior,
** gq_study_expand, gq_study_model_text), solved one by one: the sample
** standard deviation of smooth quantities approaches the first-order u_input
** (400 draws: sampling error about 1/sqrt(800) = 3.5 %), and the draws have
** the posterior's correlation (every stiffness moves with the others). */
START_TEST(sampled_converges_to_first_order)
{
    gq_ini *ini = gqt_read_ini(UQ_DIR "/model.ini");
    char *base = gqt_slurp_must(UQ_DIR "/model.ini", NULL);
    gq_study *s = calloc(1, sizeof *s);
    ck_assert_ptr_nonnull(s);
    snprintf(s->name, sizeof s->name, "uqt");
    s->sampling = GQ_SAMPLING_POSTERIOR;
    s->samples = 400;
    s->seed = 7;
    s->runs_per_task = 1;
    gq_error err;
    gq_error_clear(&err);
    gq_study_plan *p = NULL;
    ck_assert_int_eq(gq_study_expand(s, &p, &err), GQ_EINPUT); /* unbound */
    ck_assert_int_eq(gq_study_bind_posterior(s, ini, &err), GQ_OK);
    ck_assert_int_eq(s->np, 17);
    ck_assert_int_eq(gq_study_expand(s, &p, &err), GQ_OK);
    const int js[3] = { 0, 5, 17 };
    double sum[3] = { 0 }, sum2[3] = { 0 }, f0[18], f[18];
    freqs_of_text(base, f0, 18);
    double corr_num = 0, v0 = 0, v1 = 0;
    for (int i = 0; i < p->n; i++) {
        char *text = NULL;
        ck_assert_int_eq(gq_study_model_text(base, s, p, i, "test draw", &text, &err), GQ_OK);
        freqs_of_text(text, f, 18);
        free(text);
        for (int q = 0; q < 3; q++) {
            sum[q] += f[js[q]];
            sum2[q] += f[js[q]] * f[js[q]];
        }
        double a = log(p->value[(size_t)i * s->np + 0] / s->p[0].mean);   /* k_s */
        double b = log(p->value[(size_t)i * s->np + 8] / s->p[8].mean);   /* k_rp */
        corr_num += a * b;
        v0 += a * a;
        v1 += b * b;
    }
    ck_assert_msg(corr_num / sqrt(v0 * v1) > 0.99, "stiffness draws correlation %g", corr_num / sqrt(v0 * v1));
    for (int q = 0; q < 3; q++) {
        double n = p->n, mean = sum[q] / n, sd = sqrt((sum2[q] - n * mean * mean) / (n - 1));
        double u1 = f0[js[q]] * SIGMA / 2;
        ck_assert_msg(fabs(sd / u1 - 1) < 0.12, "mode %d: sampled sd %.6g, first order %.6g", js[q] + 1, sd, u1);
        ck_assert_msg(fabs(mean / f0[js[q]] - 1) < 0.02, "mode %d: mean %.6g vs %.6g", js[q] + 1, mean, f0[js[q]]);
    }
    gq_study_plan_free(p);
    gq_study_free(s);
    free(base);
    gq_ini_free(ini);
}
END_TEST

static gq_ini *ini_text(const char *text)
{
    gq_ini *ini = NULL;
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_ini_parse_buffer("u_input.ini", text, strlen(text), &ini, &err), GQ_OK);
    return ini;
}

#define SHA_A "aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
#define SHA_B "bbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbb"
static const char CAMPAIGN[] =
    "[campaign]\nstudy = s\nstudy_sha256 = " SHA_A "\nmodel_sha256 = " SHA_A "\nseed = 1\nplanned = 10\nok = 9\n"
    "complete = 0\n[u_input]\npeak = 0.25\n[draws]\npeak = 9\n";

/* One scalar check with E and no u_input, as the engine leaves a prediction
** whose analysis publishes none. */
static gq_checks *one_check(void)
{
    gq_checks *k = calloc(1, sizeof *k);
    k->c = calloc(2, sizeof *k->c);
    k->n = 2;
    for (int i = 0; i < 2; i++) {
        gq_check *c = &k->c[i];
        snprintf(c->id, sizeof c->id, "%s", i ? "other" : "peak");
        c->E = 1.0;
        c->u_D = 0.1;
        c->u_input = c->u_num = c->u_input_sampled = c->u_input_first = NAN;
        c->u_val = 0.1;
        c->u_missing = GQ_U_INPUT | GQ_U_NUM;
    }
    return k;
}

START_TEST(campaign_guard_fresh_and_stale)
{
    gq_error err;
    gq_error_clear(&err);
    for (int stale = 0; stale < 2; stale++) {
        gq_ini *ini = ini_text(CAMPAIGN);
        gq_uq_campaign *cp = NULL;
        ck_assert_int_eq(gq_uq_campaign_parse(ini, stale ? SHA_B : SHA_A, &cp, &err), GQ_OK);
        ck_assert_int_eq(cp->fresh, !stale);
        ck_assert_int_eq(cp->n, 1);
        gq_checks *k = one_check();
        gq_check_apply_campaign(k, cp);
        const gq_check *c = &k->c[0];
        if (!stale) {
            ck_assert_double_eq_tol(c->u_input, 0.25, 1e-15);
            ck_assert_double_eq_tol(c->u_val, sqrt(0.25 * 0.25 + 0.01), 1e-15);
            ck_assert_int_eq(c->u_missing, GQ_U_NUM);
            ck_assert_ptr_nonnull(strstr(c->u_input_src, "campaign: 9 posterior draws"));
        } else {
            ck_assert(isnan(c->u_input));
            ck_assert(isnan(c->u_input_sampled));
            ck_assert_double_eq_tol(c->u_val, 0.1, 1e-15);
            ck_assert(c->u_missing & GQ_U_INPUT);
            ck_assert_msg(!strncmp(c->u_input_src, "stale:", 6), "%s", c->u_input_src);
        }
        /* a check the campaign does not hold says so */
        ck_assert_msg(!strncmp(k->c[1].u_input_src, "absent", 6), "%s", k->c[1].u_input_src);
        ck_assert_ptr_nonnull(strstr(k->c[1].u_num_src, "absent"));
        gq_checks_free(k);
        gq_uq_campaign_free(cp);
        gq_ini_free(ini);
    }
    /* no campaign at all */
    gq_checks *k = one_check();
    gq_check_apply_campaign(k, NULL);
    ck_assert_ptr_nonnull(strstr(k->c[0].u_input_src, "no u_input.ini"));
    gq_checks_free(k);
    /* a fresh sampled u_input is used; the first-order one is kept beside it */
    gq_ini *ini = ini_text(CAMPAIGN);
    gq_uq_campaign *cp = NULL;
    ck_assert_int_eq(gq_uq_campaign_parse(ini, SHA_A, &cp, &err), GQ_OK);
    k = one_check();
    k->c[0].u_input = 0.5;
    snprintf(k->c[0].u_input_src, sizeof k->c[0].u_input_src, "first order: x");
    gq_check_apply_campaign(k, cp);
    ck_assert_double_eq_tol(k->c[0].u_input, 0.25, 1e-15);
    ck_assert_double_eq_tol(k->c[0].u_input_first, 0.5, 1e-15);
    ck_assert_double_eq_tol(k->c[0].u_input_sampled, 0.25, 1e-15);
    ck_assert_ptr_nonnull(strstr(k->c[0].u_input_src, "campaign: 9"));
    ck_assert_int_eq(k->c[0].u_input_draws, 9);
    gq_checks_free(k);
    gq_uq_campaign_free(cp);
    gq_ini_free(ini);
}
END_TEST

/* Malformed campaign files name the line and key. */
START_TEST(campaign_strict)
{
    static const struct { const char *text; int line; const char *key; } B[] = {
        { "[campaign]\nstudy = s\n", 0, "campaign.study_sha256" },
        { "[campaign]\nstudy = s\nstudy_sha256 = x\nmodel_sha256 = 12\nseed = 1\nplanned = 2\nok = 2\ncomplete = 1\n",
          4, "campaign.model_sha256" },
        { "[campaign]\nstudy = s\nstudy_sha256 = x\nmodel_sha256 = " SHA_A "\nseed = 1\nplanned = 2\nok = 2\n"
          "complete = 1\n[u_input]\npeak = 0.1\n",
          10, "u_input.peak" },
        { "[campaign]\nstudy = s\nstudy_sha256 = x\nmodel_sha256 = " SHA_A "\nseed = 1\nplanned = 2\nok = 2\n"
          "complete = 1\n[u_input]\npeak = -1\n[draws]\npeak = 2\n",
          10, "u_input.peak" },
        { "[campaign]\nstudy = s\nstudy_sha256 = x\nmodel_sha256 = " SHA_A "\nseed = 1\nplanned = 2\nok = 2\n"
          "complete = 1\nextra = 1\n",
          9, "campaign.extra" },
    };
    for (size_t i = 0; i < sizeof B / sizeof B[0]; i++) {
        gq_ini *ini = ini_text(B[i].text);
        gq_uq_campaign *cp = NULL;
        gq_error err;
        gq_error_clear(&err);
        int rc = gq_uq_campaign_parse(ini, SHA_A, &cp, &err);
        ck_assert_msg(rc == GQ_EINPUT && (B[i].line == 0 || err.line == B[i].line) && !strcmp(err.key, B[i].key),
                      "case %zu: rc %d line %d key %s: %s", i, rc, err.line, err.key, err.msg);
        ck_assert_ptr_null(cp);
        gq_ini_free(ini);
    }
}
END_TEST

static int sh(const char *fmt, const char *a, const char *b)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, fmt, a, b, a, b, a, b, a, b);
    return system(cmd);
}

/* A posterior campaign end to end, on the command line: plan, run with one
** and with two workers, merge: the merged files are byte-identical; the run
** takes the campaign's u_input while model.ini is the sampled one, and
** reports it stale (never using it) once model.ini changed. */
START_TEST(campaign_end_to_end)
{
    char dir[] = "/tmp/gq_uq_campXXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    ck_assert_int_eq(sh("cp -r " UQ_DIR " %s/case", dir, ""), 0);
    char path[600];
    snprintf(path, sizeof path, "%s/case/study.ini", dir);
    FILE *f = fopen(path, "w");
    ck_assert_ptr_nonnull(f);
    fputs("[study]\nname = uqc\nbase = .\nanalyses = modal\nsampling = posterior\nsamples = 3\nseed = 11\n"
          "checks = base\nruns_per_task = 2\n[collect]\nsecond = check:second\nhighest = check:highest\n"
          "f1 = modal.frequencies_hz[1]\n", f);
    fclose(f);
    for (int j = 1; j <= 2; j++) {
        char a[700], jj[16];
        snprintf(a, sizeof a, "%s/p%d", dir, j);
        snprintf(jj, sizeof jj, "%d", j);
        char cmd[6000];
        snprintf(cmd, sizeof cmd, "./gearqual study plan %s/case/study.ini -o %s -q && "
                 "./gearqual study run %s -j %s -q >/dev/null 2>&1 && ./gearqual study merge %s -o %s/m -q 2>/dev/null",
                 dir, a, a, jj, a, a);
        ck_assert_msg(system(cmd) == 0, "campaign with %d workers", j);
    }
    ck_assert_int_eq(sh("cmp %s/p1/m/u_input.ini %s/p2/m/u_input.ini && cmp %s/p1/m/study_table.csv %s/p2/m/study_table.csv"
                        " && cmp %s/p1/m/stats.csv %s/p2/m/stats.csv", dir, dir), 0);
    ck_assert_int_eq(sh("grep -q '^second = ' %s/p1/m/u_input.ini && grep -q '^highest = 3$' %s/p1/m/u_input.ini"
                        " && ! grep -q '^f1' %s/p1/m/u_input.ini", dir, dir), 0);
    /* the run uses it (--only modal: no first-order u_input from the calibration analysis) */
    ck_assert_int_eq(sh("cp %s/p1/m/u_input.ini %s/case/u_input.ini", dir, dir), 0);
    ck_assert_int_eq(sh("./gearqual run %s/case --only modal -o %s/r -q >/dev/null 2>&1", dir, dir), 0);
    ck_assert_int_eq(sh("grep -q '\"u_input_source\": \"campaign: 3 posterior draws of study uqc' %s/r/results.json"
                        " && grep -q 'name=\"u_input_source\" value=\"campaign: 3' %s/r/junit.xml", dir, dir), 0);
    /* one byte of model.ini changed: stale, visibly, and no sampled value used */
    ck_assert_int_eq(sh("echo '; changed' >> %s/case/model.ini && ./gearqual run %s/case --only modal -o %s/r -q "
                        ">/dev/null 2>&1", dir, dir), 0);
    ck_assert_int_eq(sh("grep -q '\"u_input_source\": \"stale: u_input.ini was sampled for model.ini' %s/r/results.json"
                        " && ! grep -q 'campaign: 3 posterior' %s/r/results.json", dir, dir), 0);
    ck_assert_int_eq(sh("rm -rf %s %s", dir, ""), 0);
}
END_TEST

Suite *suite_uq(void)
{
    Suite *s = suite_create("uq");
    TCase *t = tcase_create("propagation");
    tcase_set_timeout(t, 600);
    tcase_add_test(t, first_order_against_homogeneity);
    tcase_add_test(t, sampled_converges_to_first_order);
    tcase_add_test(t, campaign_guard_fresh_and_stale);
    tcase_add_test(t, campaign_strict);
    tcase_add_test(t, campaign_end_to_end);
    suite_add_tcase(s, t);
    return s;
}
