/*
** study_pdf.c -- the study report (`gearqual study merge`): what was varied
** and how, the completeness of the study (every failed or missing run named),
** the statistics of every collected quantity with the runs that reached the
** extremes, one figure per quantity (distribution and scatter against each
** varied parameter, made by the caller with src/render/plot.c) and the table
** of every run, as report_doc.h blocks; report.c lays them out with pdf.c
** (libharu: DejaVu embedded, outline, page numbers, repeated table headers).
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_render.h"
#include "gq_study.h"
#include "report_doc.h"

static const char *const SAMPLING[] = { "grid", "list", "random", "posterior" };
static const char *const DIST[] = { "uniform", "normal", "lognormal" };
static const char *const STATE[] = { "ok", "failed", "missing", "error" };

static void num(char *b, size_t n, double x)
{
    if (!gq_isfinite(x)) gq_sfmt(b, n, "-");
    else gq_sfmt(b, n, "%.6g", x);
}

static int add_text(gq_doc *d, int kind, int level, const char *text)
{
    char *e = gq_doc_escape(text);
    if (!e) return GQ_ENOMEM;
    gq_doc_block *b = gq_doc_add(d, kind, e);
    free(e);
    if (!b) return GQ_ENOMEM;
    b->level = level;
    return GQ_OK;
}

static int add_table(gq_doc *d, gq_doc_table *t)
{
    if (!t) return GQ_ENOMEM;
    gq_doc_block *b = gq_doc_add(d, GQ_B_TABLE, NULL);
    if (!b) { gq_doc_table_free(t); return GQ_ENOMEM; }
    b->tab = t;
    return GQ_OK;
}

static gq_doc_table *param_table(const gq_study *s)
{
    gq_doc_table *t = gq_doc_table_alloc(s->np + 1, 3, 1);
    if (!t) return NULL;
    const char *h[3] = { "parameter", "model.ini key", "values" };
    int bad = 0;
    for (int c = 0; c < 3; c++) bad |= gq_doc_table_set(t, 0, c, h[c], GQ_CS_BOLD);
    for (int k = 0; k < s->np && !bad; k++) {
        const gq_study_param *p = &s->p[k];
        char key[200], v[400];
        gq_sfmt(key, sizeof key, "%s.%s", p->section, p->key);
        if (s->sampling == GQ_SAMPLING_POSTERIOR) {
            gq_sfmt(v, sizeof v, "posterior of ln p: calibrated %.6g, sigma_ln %.3g (joint, with its correlations)",
                    p->mean, p->sd);
        } else if (s->sampling == GQ_SAMPLING_RANDOM) {
            if (p->dist == GQ_DIST_UNIFORM) gq_sfmt(v, sizeof v, "uniform on [%.6g, %.6g]", p->lo, p->hi);
            else
                gq_sfmt(v, sizeof v, "%s, %s %.6g, %s %.6g, truncated to [%.6g, %.6g]", DIST[p->dist],
                        p->dist == GQ_DIST_NORMAL ? "mean" : "median", p->mean, p->dist == GQ_DIST_NORMAL ? "sd" : "sigma",
                        p->sd, p->lo, p->hi);
        } else {
            size_t l = 0;
            v[0] = 0;
            for (int i = 0; i < p->nvalues && l + 20 < sizeof v; i++) {
                if (i == 12 && p->nvalues > 13) { gq_sfmt(v + l, sizeof v - l, ", ... (%d values)", p->nvalues); break; }
                l += (size_t)snprintf(v + l, sizeof v - l, "%s%.6g", i ? ", " : "", p->values[i]);
            }
        }
        bad |= gq_doc_table_set(t, k + 1, 0, p->name, GQ_CS_NORMAL);
        bad |= gq_doc_table_set(t, k + 1, 1, key, GQ_CS_MONO);
        bad |= gq_doc_table_set(t, k + 1, 2, v, GQ_CS_NORMAL);
    }
    t->weight[2] = 1.0;
    t->small = 1;
    gq_sfmt(t->caption, sizeof t->caption, "The varied parameters (%s sampling).", SAMPLING[s->sampling]);
    if (bad) { gq_doc_table_free(t); return NULL; }
    return t;
}

static gq_doc_table *stats_table(const gq_study_report *r)
{
    const gq_study *s = r->s;
    gq_doc_table *t = gq_doc_table_alloc(s->nc + 1, 10, 1);
    if (!t) return NULL;
    const char *h[10] = { "quantity", "unit", "n", "mean", "sd", "min (run)", "p5", "p50", "p95", "max (run)" };
    int bad = 0;
    for (int c = 0; c < 10; c++) bad |= gq_doc_table_set(t, 0, c, h[c], GQ_CS_BOLD);
    for (int c = 0; c < s->nc && !bad; c++) {
        const gq_study_stats *st = &r->stats[c];
        char cell[10][96], a[40];
        gq_sfmt(cell[0], sizeof cell[0], "%s", s->q[c].name);
        gq_sfmt(cell[1], sizeof cell[1], "%s", r->units ? r->units[c] : "");
        gq_sfmt(cell[2], sizeof cell[2], "%d", st->n);
        num(cell[3], sizeof cell[3], st->mean);
        num(cell[4], sizeof cell[4], st->sd);
        num(a, sizeof a, st->min);
        gq_sfmt(cell[5], sizeof cell[5], "%s (%s)", a, st->argmin >= 0 ? r->p->name[st->argmin] : "-");
        num(cell[6], sizeof cell[6], st->p5);
        num(cell[7], sizeof cell[7], st->p50);
        num(cell[8], sizeof cell[8], st->p95);
        num(a, sizeof a, st->max);
        gq_sfmt(cell[9], sizeof cell[9], "%s (%s)", a, st->argmax >= 0 ? r->p->name[st->argmax] : "-");
        for (int k = 0; k < 10; k++) bad |= gq_doc_table_set(t, c + 1, k, cell[k], k == 0 ? GQ_CS_MONO : GQ_CS_NORMAL);
    }
    for (int k = 2; k < 10; k++) t->align[k] = GQ_AL_RIGHT;
    t->small = 1;
    t->row_shade = 1;
    gq_sfmt(t->caption, sizeof t->caption,
            "Statistics of every collected quantity over the runs that produced it; percentiles interpolate "
            "between order statistics (Hyndman and Fan definition 7); sd is the sample standard deviation.");
    if (bad) { gq_doc_table_free(t); return NULL; }
    return t;
}

static gq_doc_table *runs_table(const gq_study_report *r)
{
    const gq_study *s = r->s;
    int ncol = 3 + s->np + s->nc;
    if (ncol > 14) ncol = 14; /* the first columns; the complete table is study_table.csv */
    gq_doc_table *t = gq_doc_table_alloc(r->p->n + 1, ncol, 1);
    if (!t) return NULL;
    int bad = 0;
    bad |= gq_doc_table_set(t, 0, 0, "run", GQ_CS_BOLD);
    bad |= gq_doc_table_set(t, 0, 1, "status", GQ_CS_BOLD);
    bad |= gq_doc_table_set(t, 0, 2, "verdict", GQ_CS_BOLD);
    for (int c = 3; c < ncol; c++) {
        int k = c - 3;
        bad |= gq_doc_table_set(t, 0, c, k < s->np ? s->p[k].name : s->q[k - s->np].name, GQ_CS_BOLD);
        t->align[c] = GQ_AL_RIGHT;
    }
    for (int i = 0; i < r->p->n && !bad; i++) {
        int st = r->status[i];
        bad |= gq_doc_table_set(t, i + 1, 0, r->p->name[i], GQ_CS_MONO);
        bad |= gq_doc_table_set(t, i + 1, 1, STATE[st], st ? GQ_CS_ERROR : GQ_CS_PASS);
        const char *v = r->verdict[i] && r->verdict[i][0] ? r->verdict[i] : "-";
        bad |= gq_doc_table_set(t, i + 1, 2, v, !strcmp(v, "FAIL") ? GQ_CS_FAIL : !strcmp(v, "PASS") ? GQ_CS_PASS : GQ_CS_NORMAL);
        for (int c = 3; c < ncol; c++) {
            int k = c - 3;
            char b[40];
            num(b, sizeof b, k < s->np ? r->p->value[(size_t)i * s->np + k] : r->q[(size_t)i * s->nc + (k - s->np)]);
            bad |= gq_doc_table_set(t, i + 1, c, b, GQ_CS_NORMAL);
        }
    }
    t->small = 1;
    t->row_shade = 1;
    gq_sfmt(t->caption, sizeof t->caption, "Every run: status, verdict of its own checks, parameter values and collected quantities%s.",
            ncol < 3 + s->np + s->nc ? " (the first columns; all of them in study_table.csv)" : "");
    if (bad) { gq_doc_table_free(t); return NULL; }
    return t;
}

int gq_doc_study_build(const gq_study_report *r, gq_doc **out, gq_error *err)
{
    *out = NULL;
    if (!r || !r->s || !r->p) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_doc_study_build: NULL argument");
    const gq_study *s = r->s;
    gq_doc *doc = calloc(1, sizeof *doc);
    if (!doc) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    int n = r->p->n, cnt[4] = { 0 }, nfail = 0;
    for (int i = 0; i < n; i++) {
        cnt[r->status[i] & 3]++;
        if (r->verdict[i] && !strcmp(r->verdict[i], "FAIL")) nfail++;
    }
    int complete = cnt[0] == n;
    gq_sfmt(doc->title, sizeof doc->title, "gearqual study %s", s->name);
    gq_sfmt(doc->case_name, sizeof doc->case_name, "%s", s->name);
    gq_sfmt(doc->footer_left, sizeof doc->footer_left, "%s, study report", r->version_line ? r->version_line : "gearqual");
    gq_sfmt(doc->footer_right, sizeof doc->footer_right, "%s", complete ? "COMPLETE" : "INCOMPLETE");
    int rc = GQ_OK;
    char b[2048];
    gq_sfmt(b, sizeof b, "Study %s", s->name);
    rc |= add_text(doc, GQ_B_HEADING, 1, b);
    if (s->title[0]) rc |= add_text(doc, GQ_B_PARA, 0, s->title);
    gq_sfmt(b, sizeof b,
            "Base case %s; %d runs (%s sampling%s); analyses: %s; each run %s. Study file SHA-256 %s. "
            "Every run is an independent `gearqual run` of its planned case, whose model.ini names the study and the sample.",
            s->base, n, SAMPLING[s->sampling], s->sampling >= GQ_SAMPLING_RANDOM ? ", seeded" : "",
            s->only[0] ? s->only : "all", s->checks == GQ_STUDY_CHECKS_BASE ? "carries the base case's reference values"
                                                                          : "carries no reference values",
            r->study_sha256 ? r->study_sha256 : "-");
    rc |= add_text(doc, GQ_B_PARA, 0, b);
    if (s->sampling >= GQ_SAMPLING_RANDOM) {
        gq_sfmt(b, sizeof b, "Seed %llu; generator xoshiro256** seeded by splitmix64 per (seed, sample), values rounded to 10 significant digits.",
                (unsigned long long)s->seed);
        rc |= add_text(doc, GQ_B_PARA, 0, b);
    }
    gq_doc_block *v = gq_doc_add(doc, GQ_B_VERDICT, complete && !nfail ? "PASS" : "FAIL");
    if (!v) rc |= GQ_ENOMEM;
    else {
        gq_sfmt(b, sizeof b, "%s: %d runs, %d ok, %d failed, %d missing, %d error; %d with a failed check", complete ? "complete" : "INCOMPLETE",
                n, cnt[0], cnt[1], cnt[2], cnt[3], nfail);
        v->aux = strdup(b);
        if (!v->aux) rc |= GQ_ENOMEM;
    }
    if (!complete) {
        rc |= add_text(doc, GQ_B_HEADING, 2, "Runs without a result");
        for (int i = 0; i < n; i++)
            if (r->status[i]) rc |= add_text(doc, GQ_B_BULLET, 0, r->status_msg[i]);
        rc |= add_text(doc, GQ_B_NOTE, 0,
                       "Statistics and figures cover only the runs that produced a result. Run the others again with "
                       "gearqual study run DIR --resubmit-failed (local) or gearqual study slurm DIR --resubmit-failed, then merge again.");
    }
    rc |= add_text(doc, GQ_B_HEADING, 2, "Parameters");
    if (!rc) rc = add_table(doc, param_table(s));
    rc |= add_text(doc, GQ_B_HEADING, 2, "Collected quantities");
    if (!rc) rc = add_table(doc, stats_table(r));
    if (r->figs && r->figs->n) {
        rc |= add_text(doc, GQ_B_HEADING, 1, "Distributions and scatter plots");
        for (int i = 0; i < r->figs->n && !rc; i++) {
            gq_doc_block *fb = gq_doc_add(doc, GQ_B_FIGURE, NULL);
            if (!fb) rc = GQ_ENOMEM;
            else fb->fig = &r->figs->f[i];
        }
    }
    rc |= add_text(doc, GQ_B_HEADING, 1, "Every run");
    if (!rc) rc = add_table(doc, runs_table(r));
    if (rc) {
        gq_doc_free(doc);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    }
    *out = doc;
    return GQ_OK;
}
