/*
** test_review.c -- open findings and traceability (src/check/review.c): the
** validation of findings.ini and traceability.ini against expected.ini (file,
** line, key of each error), the assignment of failed checks to findings, the
** notes it fills, the failures no finding explains, the verdict of each
** traceability item; and on the flagship package: every failed check belongs
** to exactly one finding and has a note, the report carries the findings,
** the traceability matrix and the package digest that MANIFEST.sha256 gives.
*/
#include <check.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <jansson.h>

#include "gq_check.h"
#include "gq_io.h"
#include "gq_ini.h"
#include "gq_pipeline.h"
#include "gq_review.h"
#include "fixtures.h"

static gq_ini *parse(const char *name, const char *text)
{
    gq_ini *ini = NULL;
    gq_error err;
    ck_assert_msg(gq_ini_parse_buffer(name, text, strlen(text), &ini, &err) == GQ_OK, "%s", err.msg);
    return ini;
}

static const char *EXPECTED =
    "[a]\nkind = scalar\nquantity = x.a\nvalue = 1\nrel_tol = 0.1\nsource = s\n"
    "[b_1]\nkind = scalar\nquantity = x.b\nvalue = 1\nrel_tol = 0.1\nsource = s\n"
    "[b_2]\nkind = scalar\nquantity = x.c\nvalue = 1\nrel_tol = 0.1\nsource = s\n"
    "[set]\nkind = freqset\nvalues = 10, 20\nrel_tol = 0.01\nsource = s\n";

static gq_expected *expected(gq_ini **keep)
{
    gq_ini *x = parse("e/expected.ini", EXPECTED);
    gq_expected *e = NULL;
    gq_error err;
    ck_assert_msg(gq_expected_parse(x, &e, &err) == GQ_OK, "%s", err.msg);
    *keep = x;
    return e;
}

static const char *FIND_OK =
    "[F1]\ntitle = b fails\nchecks = b_*\nabout = reference\ncause = c\nevidence = e\ngap = G1\n"
    "[F2]\ntitle = second member\nchecks = set.f02\nabout = model\ncause = c\nevidence = e\n";

/* Parse findings (and optional trace) text; return the status, err filled. */
static int try_parse(const char *find, const char *trace, gq_review **rv, gq_error *err)
{
    gq_ini *xi;
    gq_expected *x = expected(&xi);
    gq_ini *f = find ? parse("c/findings.ini", find) : NULL;
    gq_ini *t = trace ? parse("c/traceability.ini", trace) : NULL;
    int rc = gq_review_parse(f, t, x, rv, err);
    gq_ini_free(f);
    gq_ini_free(t);
    gq_expected_free(x);
    gq_ini_free(xi);
    return rc;
}

START_TEST(match_rules)
{
    ck_assert(gq_review_match("lsc_*", "lsc_static_s1"));
    ck_assert(gq_review_match("lsc_static_s1", "lsc_static_s1"));
    ck_assert(!gq_review_match("lsc_static", "lsc_static_s1"));
    ck_assert(gq_review_match("*", "anything"));
    ck_assert(!gq_review_match("table2*", "table4_x"));
}
END_TEST

START_TEST(parse_errors_name_file_line_key)
{
    gq_review *rv = NULL;
    gq_error err;
    ck_assert_int_eq(try_parse(FIND_OK, NULL, &rv, &err), GQ_OK);
    ck_assert_int_eq(rv->n_findings, 2);
    ck_assert_int_eq(rv->f[0].about_reference, 1);
    gq_review_free(rv);

    /* a pattern that matches nothing */
    ck_assert_int_eq(try_parse("[F1]\ntitle = t\nchecks = nosuch\nabout = model\ncause = c\nevidence = e\n",
                               NULL, &rv, &err), GQ_EINPUT);
    ck_assert_str_eq(err.file, "c/findings.ini");
    ck_assert_int_eq(err.line, 3);
    ck_assert_ptr_nonnull(strstr(err.msg, "nosuch"));
    /* a freqset member beyond the set */
    ck_assert_int_eq(try_parse("[F1]\ntitle = t\nchecks = set.f03\nabout = model\ncause = c\nevidence = e\n",
                               NULL, &rv, &err), GQ_EINPUT);
    /* one check in two findings */
    ck_assert_int_eq(try_parse("[F1]\ntitle = t\nchecks = a\nabout = model\ncause = c\nevidence = e\n"
                               "[F2]\ntitle = t\nchecks = a, b_1\nabout = model\ncause = c\nevidence = e\n",
                               NULL, &rv, &err), GQ_EINPUT);
    ck_assert_int_eq(err.line, 9);
    ck_assert_str_eq(err.key, "F2.checks");
    ck_assert_ptr_nonnull(strstr(err.msg, "belongs to finding F1"));
    /* about must be reference or model */
    ck_assert_int_eq(try_parse("[F1]\ntitle = t\nchecks = a\nabout = paper\ncause = c\nevidence = e\n",
                               NULL, &rv, &err), GQ_EINPUT);
    ck_assert_str_eq(err.key, "F1.about");
    /* a missing cause */
    ck_assert_int_eq(try_parse("[F1]\ntitle = t\nchecks = a\nabout = model\nevidence = e\n", NULL, &rv, &err),
                     GQ_EINPUT);
    ck_assert_str_eq(err.key, "F1.cause");
    /* an unknown key */
    ck_assert_int_eq(try_parse("[F1]\ntitle = t\nchecks = a\nabout = model\ncause = c\nevidence = e\n"
                               "evidnce = x\n", NULL, &rv, &err), GQ_EINPUT);
    ck_assert_int_eq(err.line, 7);
    /* a traceability item with no checks and no reason */
    ck_assert_int_eq(try_parse(NULL, "[t1]\nitem = Table 1\n", &rv, &err), GQ_EINPUT);
    ck_assert_str_eq(err.file, "c/traceability.ini");
    ck_assert_str_eq(err.key, "t1.reason");
    ck_assert_int_eq(try_parse(NULL, "[t1]\nitem = Table 1\nreason = lost\n", &rv, &err), GQ_OK);
    gq_review_free(rv);
}
END_TEST

static void add_check(gq_checks *k, const char *id, int verdict)
{
    gq_check *c = &k->c[k->n++];
    memset(c, 0, sizeof *c);
    snprintf(c->id, sizeof c->id, "%s", id);
    c->verdict = verdict;
}

START_TEST(apply_assigns_failures)
{
    gq_review *rv = NULL;
    gq_error err;
    const char *trace = "[t_b]\nitem = the b values\nchecks = b_*\n"
                        "[t_a]\nitem = a\nchecks = a\n"
                        "[t_none]\nitem = lost table\nreason = not in the text\n";
    ck_assert_int_eq(try_parse(FIND_OK, trace, &rv, &err), GQ_OK);
    gq_check cs[8];
    gq_checks k = { 0 };
    k.c = cs;
    k.cap = 8;
    add_check(&k, "a", GQ_VERDICT_FAIL);          /* in no finding: unexplained */
    add_check(&k, "b_1", GQ_VERDICT_FAIL);
    add_check(&k, "b_2", GQ_VERDICT_PASS);
    add_check(&k, "set", GQ_VERDICT_PASS);
    add_check(&k, "set.f01", GQ_VERDICT_PASS);
    add_check(&k, "set.f02", GQ_VERDICT_PASS);    /* F2 declared, not observed */
    snprintf(cs[0].note, sizeof cs[0].note, "its own note");
    ck_assert_int_eq(gq_review_apply(rv, &k, &err), GQ_OK);
    ck_assert_str_eq(cs[1].finding, "F1");
    ck_assert_str_eq(cs[1].note, "see finding F1: b fails");
    ck_assert_str_eq(cs[2].finding, "");          /* passing checks belong to no open finding */
    ck_assert_str_eq(cs[0].finding, "");
    ck_assert_str_eq(cs[0].note, "its own note");
    ck_assert_int_eq(rv->n_unexplained, 1);
    ck_assert_int_eq(rv->unexplained[0], 0);
    ck_assert_int_eq(rv->f[0].n_checks, 2);
    ck_assert_int_eq(rv->f[0].n_failed, 1);
    ck_assert_int_eq(rv->f[1].n_failed, 0);
    ck_assert_int_eq(rv->n_open, 1);
    ck_assert_int_eq(rv->t[0].verdict, GQ_VERDICT_FAIL);
    ck_assert_int_eq(rv->t[0].n_pass, 1);
    ck_assert_int_eq(rv->t[1].verdict, GQ_VERDICT_FAIL);
    ck_assert_int_eq(rv->t[2].verdict, GQ_TRACE_NOT_CHECKED);
    /* a second run in which b_1 passes: nothing open, the note of b_1 is its own again */
    cs[1].verdict = GQ_VERDICT_PASS;
    cs[1].note[0] = 0;
    cs[0].verdict = GQ_VERDICT_PASS;
    ck_assert_int_eq(gq_review_apply(rv, &k, &err), GQ_OK);
    ck_assert_int_eq(rv->n_open, 0);
    ck_assert_int_eq(rv->n_unexplained, 0);
    ck_assert_int_eq(rv->t[0].verdict, GQ_VERDICT_PASS);
    gq_review_free(rv);
}
END_TEST

/* ---- the flagship package ---------------------------------------------- */

START_TEST(flagship_every_fail_in_one_finding)
{
    char tmpl[] = "/tmp/gq-review-XXXXXX";
    char *dir = mkdtemp(tmpl);
    ck_assert_ptr_nonnull(dir);
    gq_pipeline_summary s;
    gqt_run_package("reference/xiao2018", dir, NULL, "test_review", &s);
    char p[512];
    snprintf(p, sizeof p, "%s/results.json", dir);
    json_error_t je;
    json_t *root = json_load_file(p, 0, &je);
    ck_assert_ptr_nonnull(root);
    /* every failed check: one finding, a note; no failure unexplained */
    json_t *checks = json_object_get(root, "checks"), *c;
    size_t i;
    int nfail = 0;
    json_array_foreach(checks, i, c) {
        const char *v = json_string_value(json_object_get(c, "verdict"));
        if (strcmp(v, "FAIL") && strcmp(v, "ERROR")) continue;
        nfail++;
        const char *id = json_string_value(json_object_get(c, "id"));
        const char *f = json_string_value(json_object_get(c, "finding"));
        const char *note = json_string_value(json_object_get(c, "note"));
        ck_assert_msg(f && f[0], "failed check %s belongs to no finding", id);
        ck_assert_msg(note && note[0], "failed check %s has an empty note", id);
    }
    ck_assert_int_eq(json_array_size(json_object_get(root, "unexplained_failures")), 0);
    /* the findings list each failed check exactly once */
    json_t *fs = json_object_get(root, "findings"), *f;
    int listed = 0;
    json_array_foreach(fs, i, f) {
        ck_assert_ptr_nonnull(json_object_get(f, "id"));
        ck_assert_ptr_nonnull(json_object_get(f, "cause"));
        ck_assert_ptr_nonnull(json_object_get(f, "evidence"));
        const char *about = json_string_value(json_object_get(f, "about"));
        ck_assert(!strcmp(about, "reference") || !strcmp(about, "model"));
        listed += (int)json_array_size(json_object_get(f, "checks"));
    }
    ck_assert_int_eq(listed, nfail);
    /* traceability covers every table of the paper and conclusions 1-4 */
    json_t *tr = json_object_get(root, "traceability"), *t;
    int seen[8] = { 0 }, concl[4] = { 0 };
    json_array_foreach(tr, i, t) {
        const char *id = json_string_value(json_object_get(t, "id"));
        int n;
        if (sscanf(id, "table%d", &n) == 1 && n >= 1 && n <= 8) seen[n - 1] = 1;
        if (sscanf(id, "conclusion%d", &n) == 1 && n >= 1 && n <= 4) concl[n - 1] = 1;
    }
    for (int j = 0; j < 8; j++) ck_assert_msg(seen[j], "table %d not traced", j + 1);
    for (int j = 0; j < 4; j++) ck_assert_msg(concl[j], "conclusion %d not traced", j + 1);
    json_decref(root);

    /* the package digest in the report is SHA-256 of the manifest without report.pdf */
    snprintf(p, sizeof p, "%s/MANIFEST.sha256", dir);
    char *man = gqt_slurp(p, NULL);
    ck_assert_ptr_nonnull(man);
    char *kept = calloc(strlen(man) + 1, 1);
    size_t kl = 0;
    for (char *line = man; *line;) {
        char *nl = strchr(line, '\n');
        size_t len = nl ? (size_t)(nl - line + 1) : strlen(line);
        if (!(len > 13 && !strncmp(line + len - 13, "  report.pdf\n", 13))) { memcpy(kept + kl, line, len); kl += len; }
        line += len;
    }
    char hex[65];
    gq_io_sha256_hex(kept, kl, hex);
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "pdftotext -q %s/report.pdf %s/report.txt", dir, dir);
    ck_assert_int_eq(system(cmd), 0);
    snprintf(p, sizeof p, "%s/report.txt", dir);
    char *txt = gqt_slurp(p, NULL);
    ck_assert_ptr_nonnull(txt);
    /* the digest may be wrapped in a table cell: compare without white space */
    size_t w = 0;
    for (size_t r = 0; txt[r]; r++) if (txt[r] != ' ' && txt[r] != '\n') txt[w++] = txt[r];
    txt[w] = 0;
    ck_assert_msg(strstr(txt, hex), "package digest %s not in the report", hex);
    ck_assert_ptr_nonnull(strstr(txt, "Openfindings"));
    ck_assert_ptr_nonnull(strstr(txt, "Traceability"));
    ck_assert_ptr_nonnull(strstr(txt, "Decision:"));
    free(txt);
    free(kept);
    free(man);
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    ck_assert_int_eq(system(cmd), 0);
}
END_TEST

Suite *suite_review(void)
{
    Suite *s = suite_create("review");
    TCase *tc = tcase_create("findings");
    tcase_add_test(tc, match_rules);
    tcase_add_test(tc, parse_errors_name_file_line_key);
    tcase_add_test(tc, apply_assigns_failures);
    suite_add_tcase(s, tc);
    TCase *tf = tcase_create("flagship");
    tcase_set_timeout(tf, 600);
    tcase_add_test(tf, flagship_every_fail_in_one_finding);
    suite_add_tcase(s, tf);
    return s;
}
