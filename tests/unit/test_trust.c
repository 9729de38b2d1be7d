/*
** test_trust.c -- verdicts a nightly job and a reviewer can trust:
**   - everything knowable from the command line and the case files is an
**     input error (exit 2, file:line: section.key) before the first analysis
**     starts, and the previous package stays: an unknown --only name, an
**     expected.ini quantity or analysis nothing produces, calibration targets
**     that name no entry, run-time limits ([loadshare] revs, [random]
**     td_duration, a sweep of zero length), two cases of one folder name;
**   - a verdict counts only checks that ran: no check run, or a check in
**     ERROR, is never PASS;
**   - the declared result keys of every analysis match what it writes on the
**     flagship and on Lin & Parker (so the up-front check cannot drift);
**   - the multi-case JUnit never shows a broken case's old suite and names it
**     by its folder;
**   - integers are digits only; messages carry the line of the key.
** Small cases are copies of Lin & Parker N = 3 with lines appended.
*/
#include <check.h>
#include <fnmatch.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "gq_analysis.h"
#include "gq_case.h"
#include "gq_check.h"
#include "gq_diff.h"
#include "gq_ini.h"
#include "gq_model.h"
#include "gq_pipeline.h"
#include "gq_results.h"

#define LP3 "reference/lin_parker1999/n3"

/* Run a shell command; its exit status (-1 when it did not exit). */
static int sh(const char *fmt, ...)
{
    char cmd[8192];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(cmd, sizeof cmd, fmt, ap);
    va_end(ap);
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static char *tmpdir(void)
{
    static char buf[8][64];
    static int k = 0;
    char *b = buf[k++ % 8];
    snprintf(b, 64, "/tmp/gq-trust-XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(b));
    return b;
}

/* dir/name: a copy of Lin & Parker N = 3 with model_add and expected_add
** appended (printf %b escapes: "\n"). Returns the case path (static). */
static const char *mkcase(const char *dir, const char *name, const char *model_add, const char *expected_add)
{
    static char p[8][512];
    static int k = 0;
    char *c = p[k++ % 8];
    snprintf(c, 512, "%s/%s", dir, name);
    ck_assert_int_eq(sh("mkdir -p '%s' && cp " LP3 "/model.ini " LP3 "/expected.ini '%s/' && "
                        "printf '%%b\\n' '%s' >> '%s/model.ini' && printf '%%b\\n' '%s' >> '%s/expected.ini'",
                        c, c, model_add ? model_add : "", c, expected_add ? expected_add : "", c),
                     0);
    return c;
}

/* A reference package in out: Lin & Parker N = 3, modal only (fast). */
static void good_run(const char *out)
{
    ck_assert_int_eq(sh("./gearqual run -q " LP3 " --only modal -o '%s' >/dev/null 2>&1", out), 0);
}

/* The package's MANIFEST.sha256 is the same file as before (unchanged). */
static char *manifest_sum(const char *out)
{
    static char s[8][128];
    static int k = 0;
    char *b = s[k++ % 8];
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "cat '%s/MANIFEST.sha256' '%s/results.json' '%s/report.pdf' 2>/dev/null | sha256sum", out,
             out, out);
    FILE *f = popen(cmd, "r");
    ck_assert_ptr_nonnull(f);
    ck_assert_ptr_nonnull(fgets(b, 128, f));
    pclose(f);
    return b;
}

/* A private scratch folder for captured output (suites may run concurrently). */
static char scratch_dir[64] = "";
static void scratch_rm(void)
{
    if (scratch_dir[0]) sh("rm -rf '%s'", scratch_dir);
}

static const char *scratch(const char *name)
{
    char *dir = scratch_dir;
    static char p[4][128];
    static int k = 0;
    if (!dir[0]) {
        snprintf(dir, sizeof scratch_dir, "/tmp/gq-trust-io-XXXXXX");
        ck_assert_ptr_nonnull(mkdtemp(dir));
        atexit(scratch_rm);
    }
    char *b = p[k++ % 4];
    snprintf(b, 128, "%s/%s", dir, name);
    return b;
}

/* `gearqual ARGS` exits with code and its stderr matches the extended regex re. */
static void expect_cli(int code, const char *re, const char *args)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "./gearqual %s >%s 2>%s", args, scratch("out.txt"), scratch("err.txt"));
    int rc = sh("%s", cmd);
    char msg[1024] = "";
    FILE *f = fopen(scratch("err.txt"), "r");
    if (f) {
        size_t n = fread(msg, 1, sizeof msg - 1, f);
        msg[n] = 0;
        fclose(f);
    }
    ck_assert_msg(rc == code, "gearqual %s: exit %d, expected %d; stderr: %s", args, rc, code, msg);
    if (re) {
        FILE *r = fopen(scratch("re.txt"), "w");
        ck_assert_ptr_nonnull(r);
        fprintf(r, "%s\n", re);
        fclose(r);
        ck_assert_msg(sh("grep -Eq -f %s %s", scratch("re.txt"), scratch("err.txt")) == 0,
                      "gearqual %s: stderr '%s' does not match /%s/", args, msg, re);
    }
}

/* An input error of case at validation and at run: exit 2 with re on stderr;
** a run leaves the previous package in out exactly as it was. */
static const char *g_out = NULL; /* the reference package of the test (one run per test) */
static void g_out_rm(void)
{
    if (g_out) sh("rm -rf '%s'", g_out);
}

static void input_error(const char *cdir, const char *extra, const char *re)
{
    if (!g_out) {
        g_out = tmpdir();
        atexit(g_out_rm);
        good_run(g_out);
    }
    const char *out = g_out;
    char before[128];
    snprintf(before, sizeof before, "%s", manifest_sum(out));
    char args[2048];
    snprintf(args, sizeof args, "validate '%s' %s", cdir, extra ? extra : "");
    expect_cli(2, re, args);
    snprintf(args, sizeof args, "run -q '%s' %s -o '%s'", cdir, extra ? extra : "", out);
    expect_cli(2, re, args);
    ck_assert_str_eq(manifest_sum(out), before);
}

START_TEST(only_typo_is_an_input_error)
{
    input_error(LP3, "--only bogus", "--only: unknown analysis 'bogus'");
    input_error(LP3, "--only modal,sweeep", "unknown analysis 'sweeep'");
    expect_cli(2, "empty list", "validate " LP3 " --only ''");
}
END_TEST

START_TEST(no_check_run_is_not_pass)
{
    char *out = tmpdir(), args[512];
    /* Lin & Parker has no sweep check: every check skipped */
    snprintf(args, sizeof args, "run -q " LP3 " --only sweep -o '%s'", out);
    expect_cli(1, NULL, args);
    ck_assert_int_eq(sh("grep -q 'NO CHECKS' %s", scratch("out.txt")), 0);
    ck_assert_int_eq(sh("grep -q '\"verdict\": \"NO CHECKS\"' '%s/results.json'", out), 0);
    ck_assert_int_eq(sh("grep -q 'failure type=\"NO CHECKS\"' '%s/junit.xml'", out), 0);
    ck_assert_int_eq(sh("grep -q 'failures=\"0\"' '%s/junit.xml'", out), 1);
    sh("rm -rf '%s'", out);
}
END_TEST

START_TEST(error_check_is_not_pass)
{
    char *d = tmpdir();
    /* a check that cannot be evaluated (its unit disagrees): ERROR, never PASS */
    const char *c = mkcase(d, "unit", NULL,
                           "[x.unit]\\nkind = scalar\\nquantity = modal.frequencies_hz\\nrow = 2\\nvalue = 743.2\\n"
                           "rel_tol = 1e-3\\nunit = kg\\nsource = test");
    char args[1024];
    snprintf(args, sizeof args, "run -q '%s' --only modal -o '%s/out'", c, d);
    expect_cli(1, NULL, args);
    ck_assert_int_eq(sh("grep -q 'FAIL' %s && grep -q '1 error' %s", scratch("out.txt"), scratch("out.txt")), 0);
    ck_assert_int_eq(sh("grep -q '\"verdict\": \"FAIL\"' '%s/out/results.json'", d), 0);
    sh("rm -rf '%s'", d);
}
END_TEST

START_TEST(unknown_quantity_or_analysis_in_expected)
{
    char *d = tmpdir();
    const char *c = mkcase(d, "q", NULL,
                           "[x1]\\nkind = scalar\\nquantity = modal.frequencies_hzz\\nvalue = 1\\nrel_tol = 0.1\\n"
                           "source = s");
    input_error(c, NULL, "expected.ini:27: x1.quantity: analysis modal produces no quantity 'modal.frequencies_hzz'");
    c = mkcase(d, "a", NULL, "[x1]\\nkind = scalar\\nquantity = bogus.x\\nvalue = 1\\nrel_tol = 0.1\\nsource = s");
    input_error(c, NULL, "expected.ini:27: x1.quantity: 'bogus.x' is not a quantity of any analysis");
    c = mkcase(d, "b", NULL,
               "[x1]\\nkind = scalar\\nquantity = modal.stage\\nanalysis = modall\\nvalue = 1\\nrel_tol = 0.1\\n"
               "source = s");
    input_error(c, NULL, "expected.ini:28: x1.analysis: no analysis is named 'modall'");
    sh("rm -rf '%s'", d);
}
END_TEST

START_TEST(calibration_target_must_exist)
{
    char *d = tmpdir();
    const char *c = mkcase(d, "cal", "[calibration]\\ntargets = lp3.frequencies, nothere", NULL);
    input_error(c, NULL, "model.ini:64: calibration.targets: target 'nothere' is not an entry");
    sh("rm -rf '%s'", d);
}
END_TEST

START_TEST(run_time_limits_validated_up_front)
{
    char *d = tmpdir();
    input_error(mkcase(d, "revs", "[loadshare]\\nrevs = 1000000", NULL), NULL,
                "model.ini:64: loadshare.revs: .*exceeds max_positions");
    input_error(mkcase(d, "td", "[random]\\ntd_duration = 1e9", NULL), NULL,
                "model.ini:64: random.td_duration: .*exceeds the limit");
    input_error(mkcase(d, "sw0", "[sweep]\\nn_oct_per_min = 1e12", NULL), NULL,
                "model.ini:64: sweep.n_oct_per_min: .*zero length");
    input_error(mkcase(d, "sw1", "[sweep]\\nseg_f = 10, 10.0000000001\\nseg_level = 1\\nseg_kind = accel", NULL), NULL,
                "model.ini:64: sweep.seg_f: .*zero length");
    input_error(mkcase(d, "swbig", "[sweep]\\nn_oct_per_min = 1e-6", NULL), NULL,
                "model.ini:64: sweep.n_oct_per_min: .*more than the limit");
    sh("rm -rf '%s'", d);
}
END_TEST

START_TEST(messages_carry_the_line)
{
    char *d = tmpdir();
    char args[1024];
    struct { const char *add, *re; } t[] = {
        { "[sweep]\\nf_low = 7", "model.ini:64: sweep.f_low: first segment limit 5 Hz must equal f_low 7 Hz" },
        { "[random]\\ntd_fs = 10", "model.ini:64: random.td_fs: sampling rate 10 Hz" },
        { "[random]\\npsd_f = 20, 200", "model.ini:64: random.psd_f: PSD: 0 level" },
        { "[random]\\npsd_f = 20\\npsd_g2_per_hz = 0.1", "model.ini:64: random.psd_f: PSD needs 2 to 33" },
        { "[random]\\npsd_f = 20, 200, 300\\npsd_g2_per_hz = 0.1, 0.2\\npsd_db_per_oct = 1, 2, 3",
          "model.ini:66: random.psd_db_per_oct: 3 slopes" },
        { "[loadshare]\\npositions_per_rev = +1", "model.ini:64: loadshare.positions_per_rev: not an integer" },
        { "[loadshare]\\npositions_per_rev = 0360", "model.ini:64: loadshare.positions_per_rev: not an integer" },
        { "[loadshare]\\npositions_per_rev = -1", "model.ini:64: loadshare.positions_per_rev: not an integer" },
    };
    for (size_t i = 0; i < sizeof t / sizeof t[0]; i++) {
        char nm[16];
        snprintf(nm, sizeof nm, "c%zu", i);
        const char *c = mkcase(d, nm, t[i].add, NULL);
        snprintf(args, sizeof args, "validate '%s'", c);
        expect_cli(2, t[i].re, args);
    }
    /* "0" stays an integer */
    snprintf(args, sizeof args, "validate '%s'", mkcase(d, "zero", "[random]\\nseed = 0", NULL));
    expect_cli(0, NULL, args);
    sh("rm -rf '%s'", d);
}
END_TEST

START_TEST(duplicate_case_folder_names)
{
    char *d = tmpdir();
    char a[600], b[600];
    snprintf(a, sizeof a, "%s", mkcase(d, "a/n3", NULL, NULL));
    snprintf(b, sizeof b, "%s", mkcase(d, "b/n3", NULL, NULL));
    char args[2048];
    snprintf(args, sizeof args, "run -q '%s' '%s' -o '%s/out'", a, b, d);
    expect_cli(2, "same folder name 'n3'", args);
    struct stat st;
    char p[700];
    snprintf(p, sizeof p, "%s/out/n3", d);
    ck_assert_int_ne(stat(p, &st), 0); /* refused before anything was written */
    sh("rm -rf '%s'", d);
}
END_TEST

/* Several cases, one broken now whose OUT/<case>/ holds an older (passing)
** package: the combined junit.xml shows the broken case as an erroring test
** case named by its folder, never its old suite. */
START_TEST(multi_case_broken_case_not_shown_old)
{
    char *d = tmpdir();
    char good[600], bad[600];
    snprintf(good, sizeof good, "%s", mkcase(d, "n3", NULL, NULL));
    snprintf(bad, sizeof bad, "%s", mkcase(d, "other", NULL, NULL));
    ck_assert_int_eq(sh("./gearqual run -q --only modal '%s' '%s' -o '%s/out' >/dev/null 2>&1", good, bad, d), 0);
    ck_assert_int_eq(sh("test $(grep -c '<testsuite ' '%s/out/junit.xml') -eq 2", d), 0);
    /* break the second case */
    ck_assert_int_eq(sh("printf 'm_s_kg = -1\\n' >> '%s/model.ini'", bad), 0);
    ck_assert_int_eq(sh("./gearqual run -q --only modal '%s' '%s' -o '%s/out' >/dev/null 2>&1", good, bad, d), 2);
    ck_assert_int_eq(sh("grep -q '<testsuite name=\"other\" tests=\"1\" failures=\"0\" errors=\"1\"' '%s/out/junit.xml'", d),
                     0);
    ck_assert_int_eq(sh("test $(grep -c '<testsuite ' '%s/out/junit.xml') -eq 2", d), 0);
    ck_assert_int_eq(sh("grep -q 'case 2' '%s/out/junit.xml'", d), 1);
    ck_assert_int_eq(sh("grep -q 'ERROR' '%s/out/summary.txt'", d), 0);
    sh("rm -rf '%s'", d);
}
END_TEST

/* Run every analysis of a case in-process; check that every key written is
** declared and collect which patterns were matched. */
static void collect(const char *dir, int hit[][128])
{
    char p[512];
    gq_error err;
    gq_error_clear(&err);
    gq_ini *ini = NULL;
    snprintf(p, sizeof p, "%s/model.ini", dir);
    ck_assert_msg(gq_ini_read(p, &ini, &err) == GQ_OK, "%s", err.msg);
    gq_case *c = NULL;
    ck_assert_msg(gq_case_parse(ini, dir, &c, &err) == GQ_OK, "%s", err.msg);
    void *cfg[64] = { 0 };
    for (int a = 0; a < gq_n_analyses; a++)
        if (gq_analyses[a]->configure) ck_assert_msg(gq_analyses[a]->configure(ini, c, &cfg[a], &err) == GQ_OK, "%s", err.msg);
    gq_model *m = NULL;
    ck_assert_msg(gq_model_build(c, &m, &err) == GQ_OK, "%s", err.msg);
    for (int a = 0; a < gq_n_analyses; a++) {
        const gq_analysis *an = gq_analyses[a];
        gq_results *r = gq_results_alloc();
        ck_assert_msg(an->run(c, m, cfg[a], r, &err) == GQ_OK, "%s: %s: %s", dir, an->name, err.msg);
        size_t pl = strlen(an->name);
        const char *const *k = gq_analysis_keys(an);
        ck_assert_msg(k != NULL, "analysis %s declares no result keys in src/analyses/registry.c", an->name);
        for (int i = 0; i < r->n; i++) {
            const char *key = r->v[i].key;
            ck_assert_msg(strncmp(key, an->name, pl) == 0 && key[pl] == '.', "%s wrote '%s' outside its prefix",
                          an->name, key);
            ck_assert_msg(gq_analysis_declares(an, key + pl + 1),
                          "%s: analysis %s writes '%s', which its row of DECLARED in src/analyses/registry.c "
                          "does not declare: add a pattern for it", dir, an->name, key);
            for (int j = 0; k[j] && j < 128; j++) /* mark the patterns this key matches */
                if (fnmatch(k[j] + (k[j][0] == '?'), key + pl + 1, 0) == 0) hit[a][j] = 1;
        }
        gq_results_free(r);
        if (an->cfg_free) an->cfg_free(cfg[a]);
    }
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(ini);
}

START_TEST(declared_keys_match_written)
{
    static int hit[64][128];
    memset(hit, 0, sizeof hit);
    collect(LP3, hit);
    collect("reference/xiao2018", hit);
    for (int a = 0; a < gq_n_analyses; a++) {
        const char *const *k = gq_analysis_keys(gq_analyses[a]);
        for (int j = 0; k && k[j] && j < 128; j++)
            ck_assert_msg(hit[a][j] || k[j][0] == '?', "analysis %s declares '%s' but neither the flagship nor Lin & Parker writes it "
                                     "(a stale or misspelt pattern in src/analyses/registry.c)",
                          gq_analyses[a]->name, k[j]);
    }
}
END_TEST

START_TEST(declared_patterns_are_families)
{
    const gq_analysis *ld = gq_analysis_find("loadshare_dynamic");
    ck_assert_ptr_nonnull(ld);
    ck_assert(gq_analysis_declares(ld, "s1_sun_pi_3"));
    ck_assert(gq_analysis_declares(ld, "s2_ring_pi_12"));
    ck_assert(gq_analysis_declares(ld, "status"));
    ck_assert(!gq_analysis_declares(ld, "s1_sun_pi_"));
    ck_assert(!gq_analysis_declares(ld, "s1_sun_pii_1"));
    const char *name = NULL;
    ck_assert_ptr_eq(gq_analysis_of_quantity("modal.frequencies_hz", &name), gq_analysis_find("modal"));
    ck_assert_str_eq(name, "frequencies_hz");
    ck_assert_ptr_null(gq_analysis_of_quantity("modall.frequencies_hz", &name));
    ck_assert_ptr_null(gq_analysis_of_quantity("nodot", &name));
    gq_error e;
    ck_assert_int_eq(gq_analysis_check_only("modal,sweep", &e), GQ_OK);
    ck_assert_int_eq(gq_analysis_check_only("modal,,sweep", &e), GQ_EINPUT);
    ck_assert_int_eq(gq_analysis_check_only("modal,", &e), GQ_EINPUT);
    ck_assert_int_eq(gq_analysis_check_only("Modal", &e), GQ_EINPUT);
}
END_TEST

/* diff: one scalar base -> next; the status of its item. */
static int diff_status(const char *unit, double a, double b)
{
    gq_results *ra = gq_results_alloc(), *rb = gq_results_alloc();
    gq_error e;
    ck_assert_int_eq(gq_results_put_scalar(ra, "random.x", unit, a, &e), GQ_OK);
    ck_assert_int_eq(gq_results_put_scalar(rb, "random.x", unit, b, &e), GQ_OK);
    gq_diff *d = NULL;
    ck_assert_int_eq(gq_diff_compute(ra, NULL, rb, NULL, NULL, &d, &e), GQ_OK);
    ck_assert_int_eq(d->n, 1);
    int st = d->item[0].status;
    gq_diff_free(d);
    gq_results_free(ra);
    gq_results_free(rb);
    return st;
}

/* A change counts only beyond both the relative threshold and an absolute
** floor tied to the quantity's scale: round-off is never a change. */
START_TEST(diff_roundoff_is_no_change)
{
    /* dimensionless residuals at round-off: 1e-15 -> 3e-15 (200 % relative) */
    ck_assert_int_eq(diff_status("-", 1e-15, 3e-15), GQ_DIFF_WITHIN);
    ck_assert_int_eq(diff_status("-", 7.6e-14, 1.8e-13), GQ_DIFF_WITHIN);
    ck_assert_int_eq(diff_status("-", 0.0, 2e-16), GQ_DIFF_WITHIN);
    /* a real change of a small dimensionless quantity still counts */
    ck_assert_int_eq(diff_status("-", 1e-4, 2e-4), GQ_DIFF_BEYOND);
    ck_assert_int_eq(diff_status("-", 1.0, 1.0 + 1e-5), GQ_DIFF_BEYOND);
    /* dimensional: the floor is round-off of the quantity's own scale */
    ck_assert_int_eq(diff_status("Hz", 1000.0, 1000.0 * (1 + 4e-16)), GQ_DIFF_WITHIN);
    ck_assert_int_eq(diff_status("m", 1e-15, 3e-15), GQ_DIFF_BEYOND); /* a femtometre response is its own scale */
    ck_assert_int_eq(diff_status("Hz", 1000.0, 1000.1), GQ_DIFF_BEYOND);
    /* in a vector: an element at round-off of the vector's largest magnitude */
    gq_results *ra = gq_results_alloc(), *rb = gq_results_alloc();
    gq_error e;
    double va[3] = { 1e-9, 500.0, 1000.0 }, vb[3] = { 3e-9, 500.0, 1000.0 };
    ck_assert_int_eq(gq_results_put_vector(ra, "modal.frequencies_hz", "Hz", 3, va, &e), GQ_OK);
    ck_assert_int_eq(gq_results_put_vector(rb, "modal.frequencies_hz", "Hz", 3, vb, &e), GQ_OK);
    gq_diff *d = NULL;
    ck_assert_int_eq(gq_diff_compute(ra, NULL, rb, NULL, NULL, &d, &e), GQ_OK);
    ck_assert_int_eq(gq_diff_significant(d), 0);
    gq_diff_free(d);
    gq_results_free(ra);
    gq_results_free(rb);
}
END_TEST

/* The pipeline's start order is a permutation of the registry with the
** longest analysis (the dynamic load sharing) first. */
START_TEST(start_order_is_a_permutation)
{
    int ord[64], seen[64] = {0};
    ck_assert_int_le(gq_n_analyses, 64);
    gq_analysis_start_order(ord);
    for (int i = 0; i < gq_n_analyses; i++) {
        ck_assert_int_ge(ord[i], 0);
        ck_assert_int_lt(ord[i], gq_n_analyses);
        ck_assert_int_eq(seen[ord[i]]++, 0);
    }
    ck_assert_str_eq(gq_analyses[ord[0]]->name, "loadshare_dynamic");
}
END_TEST

Suite *suite_trust(void)
{
    Suite *s = suite_create("trust");
    TCase *tc = tcase_create("validation");
    tcase_set_timeout(tc, 240);
    tcase_add_test(tc, only_typo_is_an_input_error);
    tcase_add_test(tc, no_check_run_is_not_pass);
    tcase_add_test(tc, error_check_is_not_pass);
    tcase_add_test(tc, unknown_quantity_or_analysis_in_expected);
    tcase_add_test(tc, calibration_target_must_exist);
    tcase_add_test(tc, run_time_limits_validated_up_front);
    tcase_add_test(tc, messages_carry_the_line);
    tcase_add_test(tc, duplicate_case_folder_names);
    tcase_add_test(tc, multi_case_broken_case_not_shown_old);
    tcase_add_test(tc, declared_patterns_are_families);
    tcase_add_test(tc, start_order_is_a_permutation);
    suite_add_tcase(s, tc);
    TCase *td = tcase_create("diff");
    tcase_add_test(td, diff_roundoff_is_no_change);
    suite_add_tcase(s, td);
    TCase *tk = tcase_create("declared");
    tcase_set_timeout(tk, 600);
    tcase_add_test(tk, declared_keys_match_written);
    suite_add_tcase(s, tk);
    return s;
}
