/*
** junit.c -- OUT/junit.xml: every check as a JUnit test case, for CI
** dashboards (Jenkins, GitLab), which read the common JUnit XML dialect:
**
**   <testsuites name="gearqual" tests failures errors skipped>
**     <testsuite name="<case>" tests failures errors skipped>
**       <testcase classname="<case>.<analysis>" name="<check id>" time="0">
**         <failure type="FAIL|ERROR" message="one line">details</failure>
**         <skipped message="..."/>
**         <properties><property name="E|u_val|u_input|u_num|u_D" value=".."/>
**                     <property name="u_input_source|u_num_source" value="key, campaign, stale, absent"/></properties>
**         <system-out>reference, computed, deviation, tolerance, source, note</system-out>
**
** FAIL and ERROR checks both carry <failure> (its type says which), so
** `failures` counts both and `errors` is 0: a check that could not be
** evaluated fails the qualification like one outside tolerance. The
** requirements (gq_requirements.h), when the case has any, are a second
** <testsuite name="<case>.requirements">, one test case per requirement
** (classname "<case>.requirements.<analysis>"): NOT MET and ERROR carry
** <failure> with computed, limit, FoS, margin and sources. Text is
** XML-escaped; control characters and invalid UTF-8 bytes become '?'.
** A run in which no check ran (none defined, or all skipped) gets one failing
** test case "<case>.run/verdict" of type NO CHECKS, so CI never shows it green.
*/
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gq_io.h"
#include "gq_requirements.h"
#include "io_internal.h"

/* Escaped text; attr: also escape quotes and keep newlines as &#10;. */
static void xml(FILE *f, const char *s, int attr)
{
    const unsigned char *p = (const unsigned char *)(s ? s : "");
    while (*p) {
        int m = gq_io_utf8_seq(p);
        unsigned c = *p;
        if (m == 0) { fputc('?', f); p++; continue; }
        if (m > 1) { fwrite(p, 1, (size_t)m, f); p += m; continue; }
        switch (c) {
        case '&': fputs("&amp;", f); break;
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '"': fputs(attr ? "&quot;" : "\"", f); break;
        case '\'': fputs(attr ? "&apos;" : "'", f); break;
        case '\n': fputs(attr ? "&#10;" : "\n", f); break;
        case '\t': fputs(attr ? "&#9;" : "\t", f); break;
        case '\r': fputs("&#13;", f); break;
        default: fputc(c < 0x20 || c == 0x7F ? '?' : (int)c, f); break;
        }
        p++;
    }
}

static void num(char *buf, size_t n, double x)
{
    if (isfinite(x)) snprintf(buf, n, "%.6g", x);
    else snprintf(buf, n, "n/a");
}

/* The details of a check, one "name: value" per line. */
static void details(const gq_check *c, char *out, size_t n)
{
    char r[32], v[32], d[32], t[32];
    num(r, sizeof r, c->reference);
    num(v, sizeof v, c->computed);
    num(d, sizeof d, c->deviation);
    num(t, sizeof t, c->tolerance);
    snprintf(out, n,
             "kind: %s\nquantity: %s\nreference: %s %s\ncomputed: %s %s\ndeviation: %s\n"
             "tolerance: %s (%s)\nsource: %s\nrole: %s\nnote: %s",
             c->kind, c->quantity, r, c->unit, v, c->unit, d, t, c->tol_desc, c->source,
             gq_check_role_name(c->role), c->note);
}

/* The requirements' test suite. */
static void req_suite(FILE *f, const char *cname, const gq_req_results *rr)
{
    int nfail = rr->n_not_met + rr->n_error;
    fputs("  <testsuite name=\"", f);
    xml(f, cname, 1);
    fprintf(f, ".requirements\" tests=\"%d\" failures=\"%d\" errors=\"0\" skipped=\"%d\" time=\"0\">\n",
            rr->n, nfail, rr->n_skip);
    for (int i = 0; i < rr->n; i++) {
        const gq_req_result *q = &rr->v[i];
        char det[2400], c[32], m[32];
        num(c, sizeof c, q->computed);
        num(m, sizeof m, q->margin);
        snprintf(det, sizeof det,
                 "requirement: %s\nsource: %s\nquantity: %s %s\ncomputed: %s %s\nlimit: %s\nFoS: %.4g (%s)\n"
                 "margin of safety: %s\nverdict: %s\nnote: %s",
                 q->req.text, q->req.source, q->req.quantity, q->element, c, q->req.unit, q->limit_desc,
                 q->req.fos, q->req.fos_source, m, gq_req_verdict_name(q->verdict), q->note);
        fputs("    <testcase classname=\"", f);
        xml(f, cname, 1);
        fputs(".requirements.", f);
        xml(f, q->req.analysis, 1);
        fputs("\" name=\"", f);
        xml(f, q->req.id, 1);
        fputs("\" time=\"0\">\n", f);
        if (q->verdict == GQ_VERDICT_SKIP) {
            fputs("      <skipped message=\"", f);
            xml(f, q->note, 1);
            fputs("\"/>\n", f);
        } else if (q->verdict != GQ_VERDICT_PASS) {
            char msg[1024];
            if (q->verdict == GQ_VERDICT_FAIL)
                snprintf(msg, sizeof msg, "NOT MET: computed %s %s against %s with FoS %.4g: margin of safety %s "
                         "(source: %s)", c, q->req.unit, q->limit_desc, q->req.fos, m, q->req.source);
            else
                snprintf(msg, sizeof msg, "ERROR: %s (source: %s)", q->note, q->req.source);
            fprintf(f, "      <failure type=\"%s\" message=\"", q->verdict == GQ_VERDICT_FAIL ? "NOT MET" : "ERROR");
            xml(f, msg, 1);
            fputs("\">", f);
            xml(f, det, 0);
            fputs("</failure>\n", f);
        }
        fputs("      <system-out>", f);
        xml(f, det, 0);
        fputs("</system-out>\n    </testcase>\n", f);
    }
    fputs("  </testsuite>\n", f);
}

int gq_io_write_junit(const char *path, const gq_case *cs, const gq_checks *k, gq_error *err)
{
    return gq_io_write_junit_req(path, cs, k, NULL, err);
}

int gq_io_write_junit_req(const char *path, const gq_case *cs, const gq_checks *k,
                          const struct gq_req_results *rr, gq_error *err)
{
    char tmp[4200];
    FILE *f = gq_io_open_tmp(path, tmp, sizeof tmp, err);
    if (!f) return err ? err->code : GQ_EIO;
    const char *cname = cs && cs->name[0] ? cs->name : "case";
    int n = k ? k->n : 0;
    int nfail = 0, nskip = 0;
    for (int i = 0; i < n; i++) {
        int v = k->c[i].verdict;
        if (v == GQ_VERDICT_SKIP) nskip++;
        else if (v != GQ_VERDICT_PASS) nfail++;
    }
    /* a run in which no check ran is never green: one failing test case says so */
    int none = n - nskip == 0;
    fputs("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n", f);
    int rn = rr ? rr->n : 0, rfail = rr ? rr->n_not_met + rr->n_error : 0, rskip = rr ? rr->n_skip : 0;
    fprintf(f, "<testsuites name=\"gearqual\" tests=\"%d\" failures=\"%d\" errors=\"0\" "
               "skipped=\"%d\">\n", n + none + rn, nfail + none + rfail, nskip + rskip);
    fputs("  <testsuite name=\"", f);
    xml(f, cname, 1);
    fprintf(f, "\" tests=\"%d\" failures=\"%d\" errors=\"0\" skipped=\"%d\" time=\"0\">\n",
            n + none, nfail + none, nskip);
    if (none) {
        fputs("    <testcase classname=\"", f);
        xml(f, cname, 1);
        fprintf(f, ".run\" name=\"verdict\" time=\"0\">\n      <failure type=\"NO CHECKS\" message=\"no check "
                   "ran (%d defined, %d skipped): a run that checks nothing is not a pass\"/>\n    </testcase>\n",
                n, nskip);
    }
    for (int i = 0; i < n; i++) {
        const gq_check *c = &k->c[i];
        char det[2048];
        details(c, det, sizeof det);
        fputs("    <testcase classname=\"", f);
        xml(f, cname, 1);
        fputc('.', f);
        xml(f, c->analysis, 1);
        fputs("\" name=\"", f);
        xml(f, c->id, 1);
        fputs("\" time=\"0\">\n", f);
        if (isfinite(c->E)) { /* validation uncertainty (ASME V&V 20) as properties */
            const char *pn[5] = { "E", "u_val", "u_input", "u_num", "u_D" };
            double pv[5] = { c->E, c->u_val, c->u_input, c->u_num, c->u_D };
            fputs("      <properties>\n", f);
            for (int q = 0; q < 5; q++) {
                char b[32];
                num(b, sizeof b, pv[q]);
                fprintf(f, "        <property name=\"%s\" value=\"%s\"/>\n", pn[q], b);
            }
            const char *sn[2] = { "u_input_source", "u_num_source" };
            const char *sv[2] = { c->u_input_src, c->u_num_src };
            for (int q = 0; q < 2; q++) {
                fprintf(f, "        <property name=\"%s\" value=\"", sn[q]);
                xml(f, sv[q], 1);
                fputs("\"/>\n", f);
            }
            fputs("      </properties>\n", f);
        }
        if (c->verdict == GQ_VERDICT_SKIP) {
            fputs("      <skipped message=\"", f);
            xml(f, c->note, 1);
            fputs("\"/>\n", f);
        } else if (c->verdict != GQ_VERDICT_PASS) {
            char msg[1024], r[32], v[32], d[32];
            num(r, sizeof r, c->reference);
            num(v, sizeof v, c->computed);
            num(d, sizeof d, c->deviation);
            if (c->verdict == GQ_VERDICT_FAIL && !isfinite(c->reference))
                snprintf(msg, sizeof msg, "FAIL: computed %s %s outside %s (%s; source: %s)", v,
                         c->unit, c->tol_desc, c->note, c->source);
            else if (c->verdict == GQ_VERDICT_FAIL)
                snprintf(msg, sizeof msg, "%s: computed %s vs reference %s %s, deviation %s "
                         "outside %s (source: %s)", gq_verdict_name(c->verdict), v, r, c->unit, d,
                         c->tol_desc, c->source);
            else
                snprintf(msg, sizeof msg, "ERROR: %s (source: %s)", c->note, c->source);
            fprintf(f, "      <failure type=\"%s\" message=\"", gq_verdict_name(c->verdict));
            xml(f, msg, 1);
            fputs("\">", f);
            xml(f, det, 0);
            fputs("</failure>\n", f);
        }
        fputs("      <system-out>", f);
        xml(f, det, 0);
        fputs("</system-out>\n    </testcase>\n", f);
    }
    fputs("  </testsuite>\n", f);
    if (rr && rr->n) req_suite(f, cname, rr);
    fputs("</testsuites>\n", f);
    return gq_io_commit_tmp(f, tmp, path, err);
}
