/*
** test_cases.c -- whole-case regression: every shipped benchmark case runs
** through the full pipeline (read, model, analyses, checks) and every one of
** its checks passes; a run writes the complete evidence package and a failed
** run leaves the previous one untouched.
*/
#include <check.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <omp.h>

#include "gq_pipeline.h"

static gq_pipeline_summary run_case(const char *dir, const char *out, int no_output, int *rc)
{
    gq_pipeline_opts o = { 0 };
    o.case_dir = dir;
    o.out_dir = out ? out : "/nonexistent";
    o.template_dir = "templates";
    o.command_line = "test_cases";
    o.no_output = no_output;
    gq_pipeline_summary s;
    gq_error err;
    gq_error_clear(&err);
    *rc = gq_pipeline_run(&o, &s, &err);
    ck_assert_msg(*rc == GQ_OK || out, "%s: %s", dir, err.msg);
    return s;
}

static void all_pass(const char *dir, int min_checks)
{
    int rc;
    gq_pipeline_summary s = run_case(dir, NULL, 1, &rc);
    ck_assert_int_eq(rc, GQ_OK);
    ck_assert_msg(s.n_checks >= min_checks, "%s: only %d checks", dir, s.n_checks);
    ck_assert_msg(s.n_fail == 0 && s.n_error == 0 && s.n_analysis_failed == 0,
                  "%s: %d fail, %d error, %d analyses failed", dir, s.n_fail, s.n_error, s.n_analysis_failed);
}

START_TEST(lin_parker_n3_case) { all_pass("reference/lin_parker1999/n3", 19); }
END_TEST
START_TEST(lin_parker_n4_case) { all_pass("reference/lin_parker1999/n4", 22); }
END_TEST
START_TEST(lin_parker_n5_case) { all_pass("reference/lin_parker1999/n5", 25); }
END_TEST

static int exists(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0;
}

START_TEST(package_written_and_kept_on_failure)
{
    char tmpl[] = "/tmp/gq-test-XXXXXX";
    char *dir = mkdtemp(tmpl);
    ck_assert_ptr_nonnull(dir);
    int rc;
    run_case("reference/lin_parker1999/n3", dir, 0, &rc);
    ck_assert_int_eq(rc, GQ_OK);
    const char *files[] = { "results.json", "junit.xml", "MANIFEST.sha256", "data", "figures" };
    char p[512];
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        snprintf(p, sizeof p, "%s/%s", dir, files[i]);
        ck_assert_msg(exists(p), "missing %s", p);
    }
    struct stat before;
    snprintf(p, sizeof p, "%s/results.json", dir);
    ck_assert_int_eq(stat(p, &before), 0);
    /* a case that fails to read must leave the package as it was */
    run_case("tests/data/no-such-case", dir, 0, &rc);
    ck_assert_int_ne(rc, GQ_OK);
    struct stat after;
    ck_assert_int_eq(stat(p, &after), 0);
    ck_assert_int_eq((long)before.st_ino, (long)after.st_ino);
    ck_assert_int_eq((long)before.st_size, (long)after.st_size);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    ck_assert_int_eq(system(cmd), 0);
}
END_TEST

START_TEST(baseline_chapter_and_nightly_summary)
{
    char tmpl[] = "/tmp/gq-test-XXXXXX";
    char *dir = mkdtemp(tmpl);
    ck_assert_ptr_nonnull(dir);
    char a[512], b[512], cmd[2048];
    snprintf(a, sizeof a, "%s/a", dir);
    snprintf(b, sizeof b, "%s/b", dir);
    int rc;
    run_case("reference/lin_parker1999/n3", a, 0, &rc);
    ck_assert_int_eq(rc, GQ_OK);
    /* the same case against itself: the comparison says unchanged */
    gq_pipeline_opts o = { 0 };
    o.case_dir = "reference/lin_parker1999/n3";
    o.out_dir = b;
    o.template_dir = "templates";
    o.baseline = a;
    gq_pipeline_summary s;
    gq_error err;
    ck_assert_int_eq(gq_pipeline_run(&o, &s, &err), GQ_OK);
    ck_assert_int_eq(s.baseline_changed, 0);
    snprintf(cmd, sizeof cmd, "pdftotext '%s/report.pdf' - 2>/dev/null | grep -q 'Comparison with the baseline'", b);
    ck_assert_int_eq(system(cmd), 0);
    /* several cases in one call: exit 0 when all pass, a summary line per case, one JUnit across cases */
    snprintf(cmd, sizeof cmd, "./gearqual run -q reference/lin_parker1999/n3 reference/lin_parker1999/n5 -o '%s/n' >/dev/null", dir);
    ck_assert_int_eq(system(cmd), 0);
    snprintf(cmd, sizeof cmd, "test $(grep -c PASS '%s/n/summary.txt') -eq 2 && test $(grep -c '<testsuite ' '%s/n/junit.xml') -eq 2", dir, dir);
    ck_assert_int_eq(system(cmd), 0);
    /* a case that cannot be read makes the nightly exit 2 and appears as an erroring test case */
    snprintf(cmd, sizeof cmd, "./gearqual run -q reference/lin_parker1999/n3 tests/data/no-such-case -o '%s/m' >/dev/null 2>&1; test $? -eq 2 && grep -q '<error' '%s/m/junit.xml'", dir, dir);
    ck_assert_int_eq(system(cmd), 0);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    ck_assert_int_eq(system(cmd), 0);
}
END_TEST

/* The package's figures and data do not depend on the number of threads
** (with two or three, figures may be drawn while analyses still run, again
** as further analyses finish, and each plot's PNG and vector PDF are drawn
** as two jobs): every file of figures/ and data/ of a two- and a
** three-thread run compared with a one-thread run, the vector PDFs but for
** cairo's creation time stamp. */
START_TEST(package_same_on_one_and_two_threads)
{
    char tmpl[] = "/tmp/gq-test-XXXXXX";
    char *dir = mkdtemp(tmpl);
    ck_assert_ptr_nonnull(dir);
    char a[512], b[512], b3[512], cmd[4096];
    snprintf(a, sizeof a, "%s/one", dir);
    snprintf(b, sizeof b, "%s/two", dir);
    snprintf(b3, sizeof b3, "%s/three", dir);
    int rc;
    omp_set_num_threads(1);
    run_case("reference/lin_parker1999/n3", a, 0, &rc);
    ck_assert_int_eq(rc, GQ_OK);
    omp_set_num_threads(2);
    run_case("reference/lin_parker1999/n3", b, 0, &rc);
    ck_assert_int_eq(rc, GQ_OK);
    omp_set_num_threads(3);
    run_case("reference/lin_parker1999/n3", b3, 0, &rc);
    ck_assert_int_eq(rc, GQ_OK);
    omp_set_num_threads(2);
    static const char *const other[2] = {"two", "three"};
    for (int t = 0; t < 2; t++) {
        snprintf(cmd, sizeof cmd,
                 "cd '%s' && test \"$(cd one && ls figures data)\" = \"$(cd %s && ls figures data)\" && "
                 "test $(ls one/figures | wc -l) -gt 10 && "
                 "for f in one/figures/* one/data/*; do g=%s/${f#one/}; case $f in "
                 "*.pdf) LC_ALL=C sed 's/CreationDate ([^)]*)/CreationDate ()/' \"$f\" > a.tmp && "
                 "LC_ALL=C sed 's/CreationDate ([^)]*)/CreationDate ()/' \"$g\" > b.tmp && cmp -s a.tmp b.tmp || exit 1;; "
                 "*) cmp -s \"$f\" \"$g\" || exit 1;; esac; done",
                 dir, other[t], other[t]);
        ck_assert_msg(system(cmd) == 0, "a figure or data file differs between one and %s threads (%s)", other[t], dir);
    }
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    ck_assert_int_eq(system(cmd), 0);
}
END_TEST

Suite *suite_cases(void)
{
    Suite *s = suite_create("cases");
    TCase *tc = tcase_create("benchmarks");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, lin_parker_n3_case);
    tcase_add_test(tc, lin_parker_n4_case);
    tcase_add_test(tc, lin_parker_n5_case);
    tcase_add_test(tc, package_written_and_kept_on_failure);
    tcase_add_test(tc, baseline_chapter_and_nightly_summary);
    tcase_add_test(tc, package_same_on_one_and_two_threads);
    suite_add_tcase(s, tc);
    return s;
}
