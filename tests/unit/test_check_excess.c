/*
** test_check_excess.c -- tolerances on the excess over a baseline
** (excess_over) and the reachable sets of the check engine (src/check/
** engine.c, expected.c) and their record in results.json (src/io/
** results_json.c, read back by src/io/results_read.c): a model with perfect
** sharing (1.000) fails against 1.0091 with 20 % of the excess while the old
** abs 0.01 let it pass; a FAIL outside the reachable set is a finding about
** the reference, a FAIL inside names the inputs that reach it.
*/
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gq_check.h"
#include "gq_diff.h"
#include "gq_io.h"
#include "gq_results.h"

static gq_expected *parse(const char *text, int expect_rc, gq_error *err)
{
    gq_ini *ini = NULL;
    gq_error_clear(err);
    ck_assert_int_eq(gq_ini_parse_buffer("t/expected.ini", text, strlen(text), &ini, err), GQ_OK);
    gq_expected *x = NULL;
    int rc = gq_expected_parse(ini, &x, err);
    ck_assert_msg(rc == expect_rc, "parse rc %d (%s)", rc, err->msg);
    gq_ini_free(ini);
    return x;
}

/* The load-sharing check of these tests: 1.0091 with 20 % of its excess. */
#define LSC_HEAD                 \
    "[lsc]\n"                    \
    "kind = scalar\n"            \
    "quantity = ls.s2_max\n"     \
    "value = 1.0091\n"           \
    "excess_over = 1\n"          \
    "rel_tol = 0.2\n"

static const char *LSC =
    LSC_HEAD
    "source = test\n"
    "[old]\n"
    "kind = scalar\n"
    "quantity = ls.s2_max\n"
    "value = 1.0091\n"
    "abs_tol = 0.01\n"
    "source = test\n";

static gq_checks *check_with(double computed, const double *reach, const char *argmin,
                             const char *argmax)
{
    gq_error err;
    gq_expected *x = parse(LSC, GQ_OK, &err);
    gq_results *r = gq_results_alloc();
    ck_assert_int_eq(gq_results_put_scalar(r, "ls.s2_max", "-", computed, &err), GQ_OK);
    if (reach) ck_assert_int_eq(gq_results_put_vector(r, "ls.s2_max_reachable", "-", 2, reach, &err), GQ_OK);
    if (argmin) gq_results_put_text(r, "ls.s2_max_reachable_argmin", argmin, &err);
    if (argmax) gq_results_put_text(r, "ls.s2_max_reachable_argmax", argmax, &err);
    gq_checks *k = NULL;
    ck_assert_int_eq(gq_check_run(x, r, NULL, &k, &err), GQ_OK);
    gq_results_free(r);
    gq_expected_free(x);
    return k;
}

START_TEST(test_perfect_sharing_fails)
{
    gq_checks *k = check_with(1.000, NULL, NULL, NULL);
    ck_assert_int_eq(k->n, 2);
    ck_assert_int_eq(k->c[0].verdict, GQ_VERDICT_FAIL);        /* 20 % of the excess */
    ck_assert_double_eq_tol(k->c[0].deviation, -1.0, 1e-12);  /* the whole excess is missing */
    ck_assert_str_eq(k->c[0].tol_desc, "rel 20 % of excess over 1");
    ck_assert_int_eq(k->c[1].verdict, GQ_VERDICT_PASS);        /* what abs 0.01 allowed */
    ck_assert_int_eq(k->c[0].has_reachable, 0);
    gq_checks_free(k);
    /* inside a fifth of the excess, and just outside it, on both sides */
    double cases[4][2] = {{1.0100, GQ_VERDICT_PASS}, {1.0075, GQ_VERDICT_PASS},
                          {1.0111, GQ_VERDICT_FAIL}, {1.0071, GQ_VERDICT_FAIL}};
    for (int q = 0; q < 4; q++) {
        k = check_with(cases[q][0], NULL, NULL, NULL);
        ck_assert_msg(k->c[0].verdict == (int)cases[q][1], "computed %g: verdict %d",
                      cases[q][0], k->c[0].verdict);
        gq_checks_free(k);
    }
}
END_TEST

START_TEST(test_excess_parse_errors)
{
    gq_error err;
    parse("[a]\nkind = scalar\nquantity = ls.x\nvalue = 1.02\nexcess_over = 1\nabs_tol = 0.01\n"
          "source = t\n", GQ_EINPUT, &err);
    ck_assert_str_eq(err.key, "a.excess_over");
    ck_assert_int_eq(err.line, 5);
    parse("[a]\nkind = scalar\nquantity = ls.x\nvalue = 1\nexcess_over = 1\nrel_tol = 0.2\n"
          "source = t\n", GQ_EINPUT, &err);
    ck_assert_str_eq(err.key, "a.excess_over");
    parse("[a]\nkind = freqset\nvalues = 1, 2\nrel_tol = 0.02\nexcess_over = 1\nsource = t\n",
          GQ_EINPUT, &err);
    ck_assert_str_eq(err.key, "a.excess_over");
}
END_TEST

START_TEST(test_reachable_notes)
{
    /* computed above, reference inside the reachable set: our inputs differ */
    double in[2] = {1.002, 1.05};
    gq_checks *k = check_with(1.0184, in, "supports model, input torque 2 N m", "rigid 0.2");
    const gq_check *c = &k->c[0];
    ck_assert_int_eq(c->verdict, GQ_VERDICT_FAIL);
    ck_assert_int_eq(c->has_reachable, 1);
    ck_assert_double_eq(c->reachable[0], 1.002);
    ck_assert_double_eq(c->reachable[1], 1.05);
    ck_assert_ptr_nonnull(strstr(c->note, "our inputs are not the paper's"));
    ck_assert_ptr_nonnull(strstr(c->note, "minimum at supports model, input torque 2 N m"));
    /* the abs check on the same quantity carries the set too */
    ck_assert_int_eq(k->c[1].has_reachable, 1);
    gq_checks_free(k);

    /* with a phase interval that excludes the reference: said too */
    {
        gq_error e2;
        gq_expected *x = parse(LSC, GQ_OK, &e2);
        gq_results *r = gq_results_alloc();
        double pi[2] = {1.002, 1.006};
        gq_results_put_scalar(r, "ls.s2_max", "-", 1.0048, &e2);
        gq_results_put_vector(r, "ls.s2_max_reachable", "-", 2, in, &e2);
        gq_results_put_vector(r, "ls.s2_max_phase_interval", "-", 2, pi, &e2);
        gq_checks *k2 = NULL;
        ck_assert_int_eq(gq_check_run(x, r, NULL, &k2, &e2), GQ_OK);
        ck_assert_ptr_nonnull(strstr(k2->c[0].note, "no phase reaches it (phase interval [1.002, 1.006])"));
        gq_checks_free(k2);
        gq_results_free(r);
        gq_expected_free(x);
    }

    /* computed below, reference inside: the maximum's inputs are named */
    k = check_with(1.000, in, "lo inputs", "hi inputs");
    ck_assert_ptr_nonnull(strstr(k->c[0].note, "maximum at hi inputs"));
    gq_checks_free(k);

    /* reference outside: a finding about the reference */
    double out[2] = {1.012, 1.05};
    k = check_with(1.0184, out, NULL, NULL);
    ck_assert_int_eq(k->c[0].verdict, GQ_VERDICT_FAIL);
    ck_assert_ptr_nonnull(strstr(k->c[0].note, "a finding about the reference: no admissible "
                                               "input reaches it"));
    gq_checks_free(k);

    /* a PASS just records the set */
    k = check_with(1.0095, out, NULL, NULL);
    ck_assert_int_eq(k->c[0].verdict, GQ_VERDICT_PASS);
    ck_assert_ptr_nonnull(strstr(k->c[0].note, "reachable over the model class"));
    gq_checks_free(k);

    /* a malformed set (3 values) is ignored, not misread */
    gq_error err;
    gq_expected *x = parse(LSC, GQ_OK, &err);
    gq_results *r = gq_results_alloc();
    double three[3] = {1, 2, 3};
    gq_results_put_scalar(r, "ls.s2_max", "-", 1.0, &err);
    gq_results_put_vector(r, "ls.s2_max_reachable", "-", 3, three, &err);
    ck_assert_int_eq(gq_check_run(x, r, NULL, &k, &err), GQ_OK);
    ck_assert_int_eq(k->c[0].has_reachable, 0);
    gq_checks_free(k);
    gq_results_free(r);
    gq_expected_free(x);
}
END_TEST

/* The results of one coefficient: its value, its reached set (k rows, or
** none) and its rigorous outer set (ko rows, or none). */
static void put_sets(gq_results *r, double computed, const double *rows, int k, const double *orows, int ko)
{
    gq_error err;
    static const char *const cols[2] = {"lo", "hi"};
    ck_assert_int_eq(gq_results_put_scalar(r, "ls.s2_max", "-", computed, &err), GQ_OK);
    if (rows)
        ck_assert_int_eq(gq_results_put(r, "ls.s2_max_reachable", "-", "", k, 2, rows, cols, NULL, &err), GQ_OK);
    if (orows)
        ck_assert_int_eq(gq_results_put(r, "ls.s2_max_reachable_outer", "-", "", ko, 2, orows, cols, NULL, &err),
                         GQ_OK);
}

/* The checks of x on r; frees both. */
static gq_checks *run_free(gq_expected *x, gq_results *r)
{
    gq_error err;
    gq_checks *kk = NULL;
    ck_assert_int_eq(gq_check_run(x, r, NULL, &kk, &err), GQ_OK);
    gq_results_free(r);
    gq_expected_free(x);
    return kk;
}

/* A reachable set over several support readings: a k x 2 table of disjoint
** intervals (rows), per-reading intervals (Q_reachable_by_<reading>) and the
** inputs at their extremes. */
static gq_checks *check_rows(const double *rows, int k, const double *orows, int ko, int with_readings)
{
    gq_error err;
    gq_expected *x = parse(LSC, GQ_OK, &err);
    gq_results *r = gq_results_alloc();
    put_sets(r, 1.0184, rows, k, orows, ko);
    if (with_readings) {
        gq_results_put_vector(r, "ls.s2_max_reachable_by_iso", "-", 2, rows, &err);
        gq_results_put_vector(r, "ls.s2_max_reachable_by_model", "-", 2, rows + 2, &err);
        gq_results_put_text(r, "ls.s2_max_reachable_argmin_by_iso", "iso lo", &err);
        gq_results_put_text(r, "ls.s2_max_reachable_argmax_by_iso", "iso hi", &err);
    }
    return run_free(x, r);
}

START_TEST(test_reachable_over_readings)
{
    /* the reference (1.0091) in the gap between two readings' reached
    ** intervals, inside the outer bound: undecided, and said to be between */
    double gap[4] = {1.0, 1.005, 1.012, 1.05}, outer[2] = {1.0, 1.06};
    gq_checks *k = check_rows(gap, 2, outer, 1, 0);
    const gq_check *c = &k->c[0];
    ck_assert_int_eq(c->verdict, GQ_VERDICT_FAIL);
    ck_assert_int_eq(c->has_reachable, 1);
    ck_assert_double_eq(c->reachable[0], 1.0);    /* the hull */
    ck_assert_double_eq(c->reachable[1], 1.05);
    ck_assert_msg(strstr(c->note, "undecided") && strstr(c->note, "between the support readings") &&
                  strstr(c->note, "[1, 1.005] u [1.012, 1.05]"), "%s", c->note);
    gq_checks_free(k);

    /* inside one reading's interval: that reading is named, with the inputs
    ** at its extreme nearer the reference */
    double two[4] = {1.002, 1.010, 1.015, 1.05};
    k = check_rows(two, 2, outer, 1, 1);
    c = &k->c[0];
    ck_assert_msg(strstr(c->note, "our inputs are not the paper's") && strstr(c->note, "support reading iso reaches it") &&
                  strstr(c->note, "maximum at iso hi") && !strstr(c->note, "model"), "%s", c->note);
    gq_checks_free(k);

    /* in the gap of the rigorous outer union: no admissible input reaches it */
    double ogap[4] = {1.0, 1.008, 1.011, 1.06};
    k = check_rows(gap, 2, ogap, 2, 0);
    ck_assert_msg(strstr(k->c[0].note, "a finding about the reference"), "%s", k->c[0].note);
    gq_checks_free(k);
}
END_TEST

/* judge = reachable: the verdict on the model class. Reference 1.0091 with
** 20 % of its excess: the band [1.00728, 1.01092]. */
static const char *JUDGED =
    LSC_HEAD
    "judge = reachable\n"
    "source = test\n";

static gq_checks *judged(double computed, const double *reach, int k, const double *outer, int ko,
                         int with_reading)
{
    gq_error err;
    gq_expected *x = parse(JUDGED, GQ_OK, &err);
    ck_assert_int_eq(x->e[0].judge, GQ_JUDGE_REACHABLE);
    gq_results *r = gq_results_alloc();
    put_sets(r, computed, reach, k, outer, ko);
    if (with_reading) {
        gq_results_put_vector(r, "ls.s2_max_reachable_by_soft", "-", 2, reach, &err);
        gq_results_put_text(r, "ls.s2_max_reachable_argmin_by_soft", "soft lo", &err);
        gq_results_put_text(r, "ls.s2_max_reachable_argmax_by_soft", "soft hi", &err);
    }
    return run_free(x, r);
}

/* judged(...) gives verdict v with the note containing what. */
static void expect_judged(double computed, const double *reach, int k, const double *outer, int ko, int with_reading,
                          int v, const char *what)
{
    gq_checks *kk = judged(computed, reach, k, outer, ko, with_reading);
    ck_assert_int_eq(kk->c[0].verdict, v);
    ck_assert_msg(strstr(kk->c[0].note, what), "%s", kk->c[0].note);
    gq_checks_free(kk);
}

START_TEST(test_judge_reachable)
{
    double outer[2] = {1.0, 1.06};
    /* the case's value is far off (1.03: outside the band), but a reached
    ** value lies in the band: PASS, the reading that reaches the band's point
    ** nearest the reference named, the point verdict kept in the note */
    double in[2] = {1.0105, 1.05};
    gq_checks *k = judged(1.03, in, 1, outer, 1, 1);
    const gq_check *c = &k->c[0];
    ck_assert_int_eq(c->verdict, GQ_VERDICT_PASS);
    ck_assert_int_eq(c->judge, GQ_JUDGE_REACHABLE);
    ck_assert_double_eq(c->computed, 1.03);
    ck_assert_msg(strstr(c->note, "meets the reached") && strstr(c->note, "support reading soft reaches 1.0105") &&
                  strstr(c->note, "minimum at soft lo") && strstr(c->note, "at the case's inputs 1.03, outside"),
                  "%s", c->note);
    ck_assert_ptr_nonnull(strstr(c->tol_desc, "on the reachable set"));
    gq_checks_free(k);

    /* the reference itself reached: the reading reaches r itself */
    double wide[2] = {1.005, 1.05};
    expect_judged(1.03, wide, 1, outer, 1, 1, GQ_VERDICT_PASS, "reaches 1.0091");

    /* the band misses the reached set and the rigorous outer bound: a
    ** finding about the reference (just above the band's 1.01092) */
    double hi[2] = {1.0112, 1.05}, ohi[2] = {1.01093, 1.06};
    expect_judged(1.03, hi, 1, ohi, 1, 0, GQ_VERDICT_FAIL, "a finding about the reference");

    /* misses the reached set, meets the outer bound: undecided */
    expect_judged(1.03, hi, 1, outer, 1, 0, GQ_VERDICT_FAIL, "undecided");

    /* no outer bound published: a miss of the reached set is undecided, never
    ** a finding */
    expect_judged(1.03, hi, 1, NULL, 0, 0, GQ_VERDICT_FAIL, "undecided");

    /* a union of readings with a gap that holds the band: the band misses
    ** both parts; their outer bounds' gap holds it too: about the reference */
    double parts[4] = {1.0, 1.006, 1.012, 1.05}, oparts[4] = {1.0, 1.007, 1.0111, 1.06};
    expect_judged(1.03, parts, 2, oparts, 2, 0, GQ_VERDICT_FAIL, "a finding about the reference");
    /* ... and the part below reaching into the band passes */
    double parts2[4] = {1.0, 1.0075, 1.012, 1.05};
    expect_judged(1.03, parts2, 2, oparts, 2, 0, GQ_VERDICT_PASS, "at 1.0075");

    /* no reachable set at all: the check cannot be judged -- an ERROR,
    ** never a PASS on the point value */
    k = judged(1.0091, NULL, 0, NULL, 0, 0);
    ck_assert_int_eq(k->c[0].verdict, GQ_VERDICT_ERROR);
    gq_checks_free(k);
}
END_TEST

START_TEST(test_judge_parse)
{
    gq_error err;
    /* an unknown judge word, and judge = reachable on one element */
    const char *bad = "[a]\nkind = scalar\nquantity = ls.q\nvalue = 1.1\nrel_tol = 0.1\njudge = hull\nsource = t\n";
    gq_expected *x = parse(bad, GQ_EINPUT, &err);
    ck_assert_ptr_null(x);
    ck_assert_msg(strstr(err.key, "judge") && err.line > 0, "%s line %d", err.key, err.line);
    const char *elem = "[a]\nkind = scalar\nquantity = ls.q\nvalue = 1.1\nrel_tol = 0.1\nrow = 1\njudge = reachable\n"
                       "source = t\n";
    x = parse(elem, GQ_EINPUT, &err);
    ck_assert_ptr_null(x);
    ck_assert_ptr_nonnull(strstr(err.key, "judge"));
    /* default: point */
    x = parse(LSC, GQ_OK, &err);
    ck_assert_int_eq(x->e[0].judge, GQ_JUDGE_POINT);
    gq_expected_free(x);
}
END_TEST

START_TEST(test_reachable_in_results_json)
{
    double in[2] = {1.002, 1.05};
    gq_checks *k = check_with(1.0184, in, "a", "b");
    char dir[] = "/tmp/gq_reachXXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    char path[600];
    snprintf(path, sizeof path, "%s/results.json", dir);
    gq_error err;
    gq_error_clear(&err);
    gq_results *r = gq_results_alloc();
    gq_results_put_scalar(r, "ls.s2_max", "-", 1.0184, &err);
    ck_assert_msg(gq_io_write_results_json(path, NULL, r, k, NULL, &err) == GQ_OK, "%s", err.msg);
    FILE *f = fopen(path, "r");
    ck_assert_ptr_nonnull(f);
    char buf[65536];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = 0;
    fclose(f);
    ck_assert_ptr_nonnull(strstr(buf, "\"reachable\""));
    /* and read back */
    gq_result_set *rs = NULL;
    ck_assert_msg(gq_io_read_results(path, &rs, &err) == GQ_OK, "%s", err.msg);
    ck_assert_int_eq(rs->checks->n, 2);
    ck_assert_int_eq(rs->checks->c[0].has_reachable, 1);
    ck_assert_double_eq(rs->checks->c[0].reachable[1], 1.05);
    gq_result_set_free(rs);
    gq_results_free(r);
    gq_checks_free(k);
    unlink(path);
    rmdir(dir);
}
END_TEST

Suite *suite_check_excess(void)
{
    Suite *s = suite_create("check_excess");
    TCase *tc = tcase_create("excess");
    tcase_add_test(tc, test_perfect_sharing_fails);
    tcase_add_test(tc, test_excess_parse_errors);
    tcase_add_test(tc, test_reachable_notes);
    tcase_add_test(tc, test_reachable_over_readings);
    tcase_add_test(tc, test_reachable_in_results_json);
    tcase_add_test(tc, test_judge_reachable);
    tcase_add_test(tc, test_judge_parse);
    suite_add_tcase(s, tc);
    return s;
}
