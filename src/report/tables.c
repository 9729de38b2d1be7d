/*
** tables.c -- the report's data tables, built from the run's data (results,
** checks, figures, provenance) into gq_doc_table for pdf.c: the summary of
** every check, the natural-frequency table (reference, computed, deviation,
** multiplicity, type, verdict), the scalar results of an analysis, small
** matrices, calibration (prior vs calibrated, and which references were
** calibration targets), analyses run, provenance, inputs with SHA-256 and
** stage times. No I/O.
*/
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <hpdf.h>

#include "report_doc.h"
#include "gq_modal.h"
#include "gq_core.h"


/* ------------------------------------------------------------ tables */

/* Set a cell, remembering an allocation failure in *bad. */
static void put(gq_doc_table *t, int r, int c, const char *text, int style, int *bad)
{
    if (gq_doc_table_set(t, r, c, text, style)) *bad = 1;
}

static void header(gq_doc_table *t, const char *const *names, int *bad)
{
    for (int c = 0; c < t->ncol; c++) put(t, 0, c, names[c], GQ_CS_BOLD, bad);
}

static gq_doc_table *done(gq_doc_table *t, int bad, int *enomem)
{
    if (bad) { gq_doc_table_free(t); *enomem = 1; return NULL; }
    return t;
}

/* ------------------------------------------------------------ formatting */

void gq_fmt_number(double v, const char *unit, char *out, size_t n)
{
    if (!gq_isfinite(v)) { gq_sfmt(out, n, "\u2014"); return; }
    char b[48];
    double a = fabs(v);
    if (v == 0) gq_sfmt(b, sizeof b, "0");
    else if (a >= 1e6 || a < 1e-3) gq_sfmt(b, sizeof b, "%.5g", v);
    else gq_sfmt(b, sizeof b, "%.6g", v);
    /* 1.2e+09 -> 1.2x10 with a superscript 9 */
    char *e = strchr(b, 'e');
    if (e) {
        static const char *const sup[10] = {"\u2070", "\u00b9", "\u00b2", "\u00b3", "\u2074",
                                            "\u2075", "\u2076", "\u2077", "\u2078", "\u2079"};
        char mant[32], ex[32] = "";
        int x = atoi(e + 1);
        gq_sfmt(mant, sizeof mant, "%.*s", (int)(e - b), b);
        if (x < 0) { strcat(ex, "\u207b"); x = -x; }
        char digits[8];
        gq_sfmt(digits, sizeof digits, "%d", x);
        for (char *d = digits; *d && strlen(ex) + 4 < sizeof ex; d++) strcat(ex, sup[*d - '0']);
        gq_sfmt(b, sizeof b, "%s\u00d710%s", mant, ex);
    }
    if (unit && unit[0] && strcmp(unit, "-") != 0) gq_sfmt(out, n, "%s %s", b, unit);
    else gq_sfmt(out, n, "%s", b);
}

void gq_fmt_deviation(const gq_check *c, char *out, size_t n)
{
    double d = c->deviation;
    if (!gq_isfinite(d)) { gq_sfmt(out, n, "\u2014"); return; }
    if (strncmp(c->tol_desc, "rel", 3) == 0) gq_sfmt(out, n, "%+.3f %%", 100.0 * d);
    else if (strncmp(c->tol_desc, "abs", 3) == 0) {
        char b[64];
        gq_fmt_number(d, c->unit, b, sizeof b);
        gq_sfmt(out, n, "%s%s", d > 0 ? "+" : "", b);
    } else if (strncmp(c->tol_desc, "MAC", 3) == 0) gq_sfmt(out, n, "MAC %.4f", d);
    else if (strncmp(c->tol_desc, "angle", 5) == 0) gq_sfmt(out, n, "%.2f\u00b0", d);
    else gq_sfmt(out, n, "%.4g", d);
}

int gq_verdict_style(int v)
{
    switch (v) {
    case GQ_VERDICT_PASS: return GQ_CS_PASS;
    case GQ_VERDICT_FAIL: return GQ_CS_FAIL;
    case GQ_VERDICT_SKIP: return GQ_CS_SKIP;
    default: return GQ_CS_ERROR;
    }
}

/* A check's reference value for the table (multiplicity patterns have none). */
void gq_fmt_check_reference(const gq_check *c, char *b, size_t n)
{
    if (gq_isfinite(c->reference)) gq_fmt_number(c->reference, c->unit, b, n);
    else if (strcmp(c->kind, "multiplicity") == 0) gq_sfmt(b, n, "pattern");
    else if (strcmp(c->kind, "mac") == 0 || strcmp(c->kind, "subspace") == 0) gq_sfmt(b, n, "shape");
    else gq_sfmt(b, n, "\u2014");
}

void gq_fmt_check_computed(const gq_check *c, int with_reachable, char *b, size_t n)
{
    if (strcmp(c->kind, "mac") == 0 && gq_isfinite(c->computed)) gq_sfmt(b, n, "MAC %.4f", c->computed);
    else if (strcmp(c->kind, "subspace") == 0 && gq_isfinite(c->computed)) gq_sfmt(b, n, "%.2f\u00b0", c->computed);
    else if (strcmp(c->kind, "multiplicity") == 0) gq_sfmt(b, n, "%s", c->verdict == GQ_VERDICT_PASS ? "as expected" : "differs");
    else gq_fmt_number(c->computed, c->unit, b, n);
    if (with_reachable && c->has_reachable) {   /* beside the value: the reachable set of the model class */
        size_t l = strlen(b);
        if (l < n && c->reachable_parts > 1)
            gq_sfmt(b + l, n - l, " (reachable %.5g\u2013%.5g in %d disjoint parts)", c->reachable[0],
                    c->reachable[1], c->reachable_parts);
        else if (l < n) gq_sfmt(b + l, n - l, " (reachable %.5g\u2013%.5g)", c->reachable[0],
                                c->reachable[1]);
    }
}

/* ------------------------------------------------------------ checks */

gq_doc_table *gq_table_checks(const gq_report_ctx *x, const char *analysis, int *enomem)
{
    *enomem = 0;
    if (!x->k) return NULL;
    int n = 0;
    for (int i = 0; i < x->k->n; i++)
        if (!analysis || strcmp(x->k->c[i].analysis, analysis) == 0) n++;
    if (n == 0) return NULL;
    gq_doc_table *t = gq_doc_table_alloc(n + 1, 9, 1);
    if (!t) { *enomem = 1; return NULL; }
    static const char *const H[9] = {"check", "reference", "computed", "deviation", "tolerance",
                                     "verdict", "source", "role", "E \u00b1 u_val"};
    int bad = 0;
    header(t, H, &bad);
    int r = 1;
    const char *prev_src = NULL;
    for (int i = 0; i < x->k->n; i++) {
        const gq_check *c = &x->k->c[i];
        if (analysis && strcmp(c->analysis, analysis) != 0) continue;
        char b[160];
        int same = prev_src && strcmp(prev_src, c->source) == 0;
        prev_src = c->source;
        put(t, r, 0, c->id, GQ_CS_MONO, &bad);
        gq_fmt_check_reference(c, b, sizeof b);
        put(t, r, 1, b, 0, &bad);
        gq_fmt_check_computed(c, 1, b, sizeof b);
        put(t, r, 2, b, 0, &bad);
        gq_fmt_deviation(c, b, sizeof b);
        put(t, r, 3, b, 0, &bad);
        put(t, r, 4, c->tol_desc, 0, &bad);
        put(t, r, 5, gq_verdict_name(c->verdict), gq_verdict_style(c->verdict), &bad);
        if (c->has_reachable && c->note[0]) {
            /* a check with a reachable set: what its verdict means, beside the source */
            char sn[900];
            gq_sfmt(sn, sizeof sn, "%s. Reading: %s", same ? "as above" : c->source, c->note);
            put(t, r, 6, sn, GQ_CS_DIM, &bad);
            prev_src = NULL;
        } else {
            put(t, r, 6, same ? "as above" : c->source, GQ_CS_DIM, &bad);
        }
        put(t, r, 7, gq_check_role_name(c->role), c->role == GQ_ROLE_CALIBRATION ? GQ_CS_BOLD : 0, &bad);
        /* comparison error and validation uncertainty (ASME V&V 20); a dagger where
        ** u_input or u_num was not available (u_val then a lower bound) */
        if (isfinite(c->E) && isfinite(c->u_val))
            snprintf(b, sizeof b, "%+.3g \u00b1 %.2g%s", c->E, c->u_val, c->u_missing ? " \u2020" : "");
        else
            snprintf(b, sizeof b, "\u2014");
        put(t, r, 8, b, 0, &bad);
        r++;
    }
    t->align[1] = t->align[2] = t->align[3] = t->align[8] = GQ_AL_RIGHT;
    t->align[5] = GQ_AL_CENTRE;
    t->weight[0] = 1.0;
    t->weight[6] = 2.0;
    t->small = 1;
    return done(t, bad, enomem);
}

/* ------------------------------------------------------------ natural frequencies */


static double vec_at(const gq_results *r, const char *key, int i)
{
    const gq_value *v = gq_results_get(r, key);
    if (!v || !v->data || i < 0 || i >= v->nrow * v->ncol) return NAN;
    return v->data[i];
}

static const char *roman(int j)
{
    static const char *R[] = {"I", "II", "III", "IV", "V", "VI"};
    return j >= 1 && j <= 6 ? R[j - 1] : "\u2014";
}

/* Short provenance of a u_input or u_num for the uncertainty table (the full
** source is in results.json and junit.xml). */
static void src_short(const char *src, char *out, size_t n)
{
    const char *md = strstr(src ? src : "", "(mode ");
    if (!src || !src[0]) snprintf(out, n, "-");
    else if (!strncmp(src, "first order", 11)) snprintf(out, n, "first order");
    else if (!strncmp(src, "campaign:", 9)) {
        int d = 0;
        sscanf(src + 9, "%d", &d);
        snprintf(out, n, "sampled, %d draws", d);
    } else if (!strncmp(src, "stale", 5)) snprintf(out, n, "STALE campaign");
    else if (!strncmp(src, "absent", 6)) snprintf(out, n, "absent");
    else if (strstr(src, "u_num.modal.frequencies_hz")) snprintf(out, n, "eigenpair residual");
    else if (strstr(src, "u_num.modal.shapes_unit")) snprintf(out, n, "eigenvector bound%s%s", md ? " " : "", md ? md : "");
    else if (!strncmp(src, "loadshare_static.u_num.", 23)) snprintf(out, n, "position step halving, round-off");
    else if (!strncmp(src, "sweep.u_num.", 12)) snprintf(out, n, "grid step halving, ARKODE vs LTI");
    else if (!strncmp(src, "loadshare_dynamic.", 18) && strstr(src, "u_num"))
        snprintf(out, n, "dynamic solver step halving");   /* <analysis>.u_num.<q> and <analysis>.<q>.u_num */
    else snprintf(out, n, "%s", src);
}

/* The validation uncertainty of every prediction (ASME V&V 20): E, each
** component with where it came from, u_val and |E| / u_val. */
gq_doc_table *gq_table_uncertainty(const gq_report_ctx *x, int *enomem)
{
    *enomem = 0;
    if (!x->k) return NULL;
    int n = 0;
    for (int i = 0; i < x->k->n; i++)
        n += x->k->c[i].role == GQ_ROLE_PREDICTION && isfinite(x->k->c[i].E);
    if (n == 0) return NULL;
    gq_doc_table *t = gq_doc_table_alloc(n + 1, 10, 1);
    if (!t) { *enomem = 1; return NULL; }
    static const char *const H[10] = {"#", "prediction", "E", "u_input", "u_input from", "u_num",
                                      "u_num from", "u_D", "u_val", "|E|/u_val"};
    int bad = 0, r = 1;
    header(t, H, &bad);
    for (int i = 0; i < x->k->n; i++) {
        const gq_check *c = &x->k->c[i];
        if (c->role != GQ_ROLE_PREDICTION || !isfinite(c->E)) continue;
        char b[200];
        snprintf(b, sizeof b, "%d", r);
        put(t, r, 0, b, 0, &bad);
        put(t, r, 1, c->id, GQ_CS_MONO, &bad);
        snprintf(b, sizeof b, "%+.3g", c->E);
        put(t, r, 2, b, 0, &bad);
        double v[4] = { c->u_input, c->u_num, c->u_D, c->u_val };
        int col[4] = { 3, 5, 7, 8 };
        for (int q = 0; q < 4; q++) {
            if (isfinite(v[q])) snprintf(b, sizeof b, "%.2g%s", v[q], q == 3 && c->u_missing ? " \u2020" : "");
            else snprintf(b, sizeof b, "\u2014");
            put(t, r, col[q], b, 0, &bad);
        }
        src_short(c->u_input_src, b, sizeof b);
        if (isfinite(c->u_input_first) && !strncmp(c->u_input_src, "campaign:", 9))
            snprintf(b + strlen(b), sizeof b - strlen(b), "; first order %.2g", c->u_input_first);
        put(t, r, 4, b, GQ_CS_DIM, &bad);
        src_short(c->u_num_src, b, sizeof b);
        put(t, r, 6, b, GQ_CS_DIM, &bad);
        if (c->u_val > 0) snprintf(b, sizeof b, "%.3g", fabs(c->E) / c->u_val);
        else snprintf(b, sizeof b, "\u2014");
        put(t, r, 9, b, 0, &bad);
        r++;
    }
    for (int q = 0; q < 10; q++) t->align[q] = GQ_AL_RIGHT;
    t->align[1] = t->align[4] = t->align[6] = GQ_AL_LEFT;
    t->weight[1] = 1.0;
    t->weight[4] = 1.5;
    t->weight[6] = 1.5;
    t->small = 1;
    return done(t, bad, enomem);
}

gq_doc_table *gq_table_frequencies(const gq_report_ctx *x, int *enomem)
{
    *enomem = 0;
    const gq_value *fv = gq_results_get(x->r, "modal.frequencies_hz");
    /* the first frequency set on modal.frequencies_hz */
    char set[GQ_KEY_LEN] = "";
    int nref = 0;
    for (int i = 0; x->k && i < x->k->n; i++) {
        char s[GQ_KEY_LEN];
        const gq_check *c = &x->k->c[i];
        if (!gq_check_freqset_member(c, s, sizeof s) || strcmp(c->quantity, "modal.frequencies_hz") != 0) continue;
        if (!set[0]) gq_sfmt(set, sizeof set, "%s", s);
        if (strcmp(s, set) == 0) nref++;
    }
    int nc = fv && fv->data ? fv->nrow * fv->ncol : 0;
    int nrows = nref > 0 ? nref : nc;
    if (nrows == 0) return NULL;
    gq_doc_table *t = gq_doc_table_alloc(nrows + 1, 9, 1);
    if (!t) { *enomem = 1; return NULL; }
    static const char *const H[9] = {"order", "reference [Hz]", "computed [Hz]", "deviation [%]",
                                     "tolerance", "multiplicity", "mode type", "stage", "verdict"};
    int bad = 0;
    header(t, H, &bad);
    int r = 1;
    if (nref > 0) {
        for (int i = 0; i < x->k->n; i++) {
            char s[GQ_KEY_LEN];
            const gq_check *c = &x->k->c[i];
            int ord = gq_check_freqset_member(c, s, sizeof s);
            if (!ord || strcmp(s, set) != 0 || strcmp(c->quantity, "modal.frequencies_hz") != 0) continue;
            /* the computed mode paired with this reference order ("<- computed mode j") */
            int j = ord - 1;
            const char *p = strstr(c->note, "computed mode ");
            if (p) j = atoi(p + 14) - 1;
            char b[96];
            gq_sfmt(b, sizeof b, "%d", ord);
            put(t, r, 0, b, 0, &bad);
            gq_fmt_number(c->reference, NULL, b, sizeof b);
            put(t, r, 1, b, 0, &bad);
            gq_fmt_number(c->computed, NULL, b, sizeof b);
            put(t, r, 2, b, 0, &bad);
            if (strncmp(c->tol_desc, "rel", 3) == 0 && gq_isfinite(c->deviation)) gq_sfmt(b, sizeof b, "%+.3f", 100 * c->deviation);
            else if (gq_isfinite(c->deviation)) gq_sfmt(b, sizeof b, "%+.3g Hz", c->deviation);
            else gq_sfmt(b, sizeof b, "\u2014");
            put(t, r, 3, b, 0, &bad);
            put(t, r, 4, c->tol_desc, 0, &bad);
            double mu = vec_at(x->r, "modal.multiplicity", j), ty = vec_at(x->r, "modal.type", j);
            double st = vec_at(x->r, "modal.stage", j);
            if (gq_isfinite(mu)) gq_sfmt(b, sizeof b, "%d", (int)lround(mu)); else gq_sfmt(b, sizeof b, "\u2014");
            put(t, r, 5, b, 0, &bad);
            put(t, r, 6, gq_isfinite(ty) ? gq_mode_type_name((int)lround(ty)) : "\u2014", 0, &bad);
            put(t, r, 7, gq_isfinite(st) ? roman((int)lround(st)) : "\u2014", 0, &bad);
            /* a calibration target's verdict says so, wherever the table is shown */
            gq_sfmt(b, sizeof b, "%s%s", gq_verdict_name(c->verdict), c->role == GQ_ROLE_CALIBRATION ? " (target)" : "");
            put(t, r, 8, b, gq_verdict_style(c->verdict), &bad);
            r++;
        }
    } else {
        for (int i = 0; i < nc; i++) {
            char b[96];
            gq_sfmt(b, sizeof b, "%d", i + 1);
            put(t, r, 0, b, 0, &bad);
            put(t, r, 1, "\u2014", GQ_CS_DIM, &bad);
            gq_fmt_number(fv->data[i], NULL, b, sizeof b);
            put(t, r, 2, b, 0, &bad);
            put(t, r, 3, "\u2014", GQ_CS_DIM, &bad);
            put(t, r, 4, "\u2014", GQ_CS_DIM, &bad);
            double mu = vec_at(x->r, "modal.multiplicity", i), ty = vec_at(x->r, "modal.type", i);
            double st = vec_at(x->r, "modal.stage", i);
            if (gq_isfinite(mu)) gq_sfmt(b, sizeof b, "%d", (int)lround(mu)); else gq_sfmt(b, sizeof b, "\u2014");
            put(t, r, 5, b, 0, &bad);
            put(t, r, 6, gq_isfinite(ty) ? gq_mode_type_name((int)lround(ty)) : "\u2014", 0, &bad);
            put(t, r, 7, gq_isfinite(st) ? roman((int)lround(st)) : "\u2014", 0, &bad);
            put(t, r, 8, "no reference", GQ_CS_SKIP, &bad);
            r++;
        }
    }
    for (int c = 0; c < 4; c++) t->align[c] = GQ_AL_RIGHT;
    t->align[5] = t->align[7] = t->align[8] = GQ_AL_CENTRE;
    t->small = 1;
    return done(t, bad, enomem);
}

/* ------------------------------------------------------------ results of an analysis */

static int key_in(const char *key, const char *analysis)
{
    size_t L = strlen(analysis);
    return strncmp(key, analysis, L) == 0 && key[L] == '.';
}

gq_doc_table *gq_table_results(const gq_report_ctx *x, const char *analysis, int *enomem)
{
    *enomem = 0;
    if (!x->r || !analysis) return NULL;
    int n = 0;
    for (int i = 0; i < x->r->n; i++) {
        const gq_value *v = &x->r->v[i];
        if (key_in(v->key, analysis) && v->data && v->nrow * v->ncol == 1) n++;
    }
    if (n == 0) return NULL;
    gq_doc_table *t = gq_doc_table_alloc(n + 1, 3, 1);
    if (!t) { *enomem = 1; return NULL; }
    static const char *const H[3] = {"quantity", "value", "description"};
    int bad = 0;
    header(t, H, &bad);
    int r = 1;
    for (int i = 0; i < x->r->n; i++) {
        const gq_value *v = &x->r->v[i];
        if (!key_in(v->key, analysis) || !v->data || v->nrow * v->ncol != 1) continue;
        char b[96];
        put(t, r, 0, v->key + strlen(analysis) + 1, GQ_CS_MONO, &bad);
        gq_fmt_number(v->data[0], v->unit, b, sizeof b);
        put(t, r, 1, b, 0, &bad);
        put(t, r, 2, v->desc, GQ_CS_DIM, &bad);
        r++;
    }
    t->align[1] = GQ_AL_RIGHT;
    t->weight[0] = 1.0;
    t->weight[2] = 1.5;
    t->small = 1;
    return done(t, bad, enomem);
}

int gq_table_value_is_small(const gq_value *v)
{
    if (!v || !v->data || v->ncol < 2 || v->ncol > 9 || v->nrow < 1 || v->nrow > 14) return 0;
    return v->col_names != NULL;
}

gq_doc_table *gq_table_value(const gq_report_ctx *x, const char *key, int *enomem)
{
    *enomem = 0;
    const gq_value *v = gq_results_get(x->r, key);
    if (!v || !v->data || v->nrow < 1 || v->ncol < 1) return NULL;
    int nr = v->nrow > 60 ? 60 : v->nrow, rn = v->row_names != NULL;
    gq_doc_table *t = gq_doc_table_alloc(nr + 1, v->ncol + rn, 1);
    if (!t) { *enomem = 1; return NULL; }
    int bad = 0;
    if (rn) put(t, 0, 0, "", GQ_CS_BOLD, &bad);
    for (int c = 0; c < v->ncol; c++) {
        char b[64];
        if (v->col_names) gq_sfmt(b, sizeof b, "%s", v->col_names[c]);
        else gq_sfmt(b, sizeof b, "%d", c + 1);
        put(t, 0, c + rn, b, GQ_CS_BOLD, &bad);
        t->align[c + rn] = GQ_AL_RIGHT;
    }
    for (int r = 0; r < nr; r++) {
        if (rn) put(t, r + 1, 0, v->row_names[r], GQ_CS_MONO, &bad);
        for (int c = 0; c < v->ncol; c++) {
            char b[64];
            gq_fmt_number(v->data[r * v->ncol + c], NULL, b, sizeof b);
            put(t, r + 1, c + rn, b, 0, &bad);
        }
    }
    gq_sfmt(t->caption, sizeof t->caption, "%s%s(%s%s%s)%s", v->desc, v->desc[0] ? " " : "", v->key,
         v->unit[0] && strcmp(v->unit, "-") ? ", " : "", v->unit[0] && strcmp(v->unit, "-") ? v->unit : "",
         v->nrow > nr ? "; first 60 rows" : "");
    t->small = 1;
    return done(t, bad, enomem);
}

/* ------------------------------------------------------------ calibration */

/* The line "name: value" of a text value, into out ("" when absent). */
static void text_line(const gq_results *r, const char *key, const char *name, char *out, size_t n)
{
    out[0] = 0;
    const gq_value *v = gq_results_get(r, key);
    if (!v || !v->text) return;
    size_t L = strlen(name);
    for (const char *p = v->text; p && *p;) {
        const char *e = strchr(p, '\n');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        if (len > L + 1 && strncmp(p, name, L) == 0 && p[L] == ':') {
            const char *s = p + L + 1;
            while (*s == ' ') s++;
            gq_sfmt(out, n, "%.*s", (int)(len - (size_t)(s - p)), s);
            return;
        }
        p = e ? e + 1 : NULL;
    }
}

gq_doc_table *gq_table_calibration(const gq_report_ctx *x, int *enomem)
{
    *enomem = 0;
    const gq_value *v = gq_results_get(x->r, "calibration.parameters");
    if (!v || !v->data || v->ncol < 8 || v->nrow < 1) return NULL;
    gq_doc_table *t = gq_doc_table_alloc(v->nrow + 1, 8, 1);
    if (!t) { *enomem = 1; return NULL; }
    static const char *const H[8] = {"parameter", "model key", "prior", "calibrated", "calibrated / prior",
                                     "z = ln(cal/prior)/\u03c3", "bounds", "inside"};
    int bad = 0;
    header(t, H, &bad);
    for (int r = 0; r < v->nrow; r++) {
        const double *d = v->data + r * v->ncol;
        const char *name = v->row_names ? v->row_names[r] : "";
        char b[160], unit[48], key[200];
        text_line(x->r, "calibration.units", name, unit, sizeof unit);
        text_line(x->r, "calibration.keys", name, key, sizeof key);
        if (strcmp(unit, "SI") == 0) unit[0] = 0;
        put(t, r + 1, 0, name, GQ_CS_MONO, &bad);
        put(t, r + 1, 1, key, GQ_CS_MONO, &bad);
        gq_fmt_number(d[0], unit, b, sizeof b);
        put(t, r + 1, 2, b, 0, &bad);
        gq_fmt_number(d[1], unit, b, sizeof b);
        put(t, r + 1, 3, b, GQ_CS_BOLD, &bad);
        gq_sfmt(b, sizeof b, "%.4f", d[4]);
        put(t, r + 1, 4, b, 0, &bad);
        gq_sfmt(b, sizeof b, "%+.2f", d[5]);
        put(t, r + 1, 5, b, fabs(d[5]) > 2 ? GQ_CS_FAIL : 0, &bad);
        char lo[48], hi[48];
        gq_fmt_number(d[2], NULL, lo, sizeof lo);
        gq_fmt_number(d[3], NULL, hi, sizeof hi);
        gq_sfmt(b, sizeof b, "%s \u2026 %s", lo, hi);
        put(t, r + 1, 6, b, 0, &bad);
        /* a parameter on a bound (within 0.1 % of it, in ln p) is flagged: the data pull
        ** it beyond its physical range, which the fit cannot follow */
        int on_lo = d[1] > 0 && d[2] > 0 && fabs(log(d[1] / d[2])) < 1e-3;
        int on_hi = d[1] > 0 && d[3] > 0 && fabs(log(d[1] / d[3])) < 1e-3;
        const char *in = d[7] <= 0.5 ? "NO" : on_lo ? "yes, ON LOWER BOUND" : on_hi ? "yes, ON UPPER BOUND" : "yes";
        put(t, r + 1, 7, in, d[7] <= 0.5 ? GQ_CS_FAIL : (on_lo || on_hi) ? GQ_CS_SKIP : GQ_CS_PASS, &bad);
    }
    for (int c = 2; c < 7; c++) t->align[c] = GQ_AL_RIGHT;
    t->align[7] = GQ_AL_CENTRE;
    t->weight[1] = 1.0;
    t->small = 1;
    return done(t, bad, enomem);
}

gq_doc_table *gq_table_targets(const gq_report_ctx *x, int *enomem)
{
    *enomem = 0;
    if (!x->k) return NULL;
    int n = 0;
    for (int i = 0; i < x->k->n; i++) n += x->k->c[i].role == GQ_ROLE_CALIBRATION;
    if (n == 0) return NULL;
    gq_doc_table *t = gq_doc_table_alloc(n + 1, 5, 1);
    if (!t) { *enomem = 1; return NULL; }
    static const char *const H[5] = {"calibration target", "reference", "computed after calibration",
                                     "verdict", "source"};
    int bad = 0, r = 1;
    header(t, H, &bad);
    for (int i = 0; i < x->k->n; i++) {
        const gq_check *c = &x->k->c[i];
        if (c->role != GQ_ROLE_CALIBRATION) continue;
        char b[96];
        put(t, r, 0, c->id, GQ_CS_MONO, &bad);
        gq_fmt_check_reference(c, b, sizeof b);
        put(t, r, 1, b, 0, &bad);
        gq_fmt_check_computed(c, 1, b, sizeof b);
        put(t, r, 2, b, 0, &bad);
        put(t, r, 3, gq_verdict_name(c->verdict), gq_verdict_style(c->verdict), &bad);
        put(t, r, 4, c->source, GQ_CS_DIM, &bad);
        r++;
    }
    t->align[1] = t->align[2] = GQ_AL_RIGHT;
    t->align[3] = GQ_AL_CENTRE;
    t->weight[4] = 1.0;
    t->small = 1;
    return done(t, bad, enomem);
}

/* ------------------------------------------------------------ analyses, provenance */

gq_doc_table *gq_table_analyses(const gq_report_ctx *x, int *enomem)
{
    *enomem = 0;
    if (!x->r) return NULL;
    /* analyses in the order their status appears */
    int n = 0;
    for (int i = 0; i < x->r->n; i++) {
        const char *d = strchr(x->r->v[i].key, '.');
        if (d && strcmp(d, ".status") == 0) n++;
    }
    if (n == 0) return NULL;
    gq_doc_table *t = gq_doc_table_alloc(n + 1, 6, 1);
    if (!t) { *enomem = 1; return NULL; }
    static const char *const H[6] = {"analysis", "status", "checks", "pass", "fail / error", "wall time"};
    int bad = 0, r = 1;
    header(t, H, &bad);
    for (int i = 0; i < x->r->n; i++) {
        const gq_value *v = &x->r->v[i];
        const char *d = strchr(v->key, '.');
        if (!d || strcmp(d, ".status") != 0) continue;
        char an[64], b[96];
        gq_sfmt(an, sizeof an, "%.*s", (int)(d - v->key), v->key);
        put(t, r, 0, an, GQ_CS_MONO, &bad);
        int ok = v->text && strncmp(v->text, "ok", 2) == 0;
        put(t, r, 1, v->text ? v->text : "", ok ? GQ_CS_PASS : GQ_CS_ERROR, &bad);
        int nk = 0, np = 0, nf = 0;
        for (int q = 0; x->k && q < x->k->n; q++) {
            const gq_check *c = &x->k->c[q];
            if (strcmp(c->analysis, an) != 0) continue;
            nk++;
            np += c->verdict == GQ_VERDICT_PASS;
            nf += c->verdict == GQ_VERDICT_FAIL || c->verdict == GQ_VERDICT_ERROR;
        }
        gq_sfmt(b, sizeof b, "%d", nk);
        put(t, r, 2, b, 0, &bad);
        gq_sfmt(b, sizeof b, "%d", np);
        put(t, r, 3, b, 0, &bad);
        gq_sfmt(b, sizeof b, "%d", nf);
        put(t, r, 4, b, nf ? GQ_CS_FAIL : 0, &bad);
        b[0] = 0;
        for (int q = 0; x->info && q < x->info->n_times; q++)
            if (strcmp(x->info->time_name[q], an) == 0) gq_sfmt(b, sizeof b, "%.3f s", x->info->time_s[q]);
        put(t, r, 5, b, 0, &bad);
        r++;
    }
    t->align[2] = t->align[3] = t->align[4] = t->align[5] = GQ_AL_RIGHT;
    t->weight[1] = 1.0;
    t->small = 1;
    return done(t, bad, enomem);
}

gq_doc_table *gq_table_provenance(const gq_report_ctx *x, int *enomem)
{
    *enomem = 0;
    const gq_run_info *in = x->info;
    if (!in) return NULL;
    gq_doc_table *t = gq_doc_table_alloc(12, 2, 0);
    if (!t) { *enomem = 1; return NULL; }
    int bad = 0;
    char b[128];
    const char *rows[12][2] = {
        {"tool", "gearqual"}, {"version", in->version}, {"git commit", in->git_commit},
        {"command line", in->command_line}, {"host", in->host}, {"date (UTC)", in->date_utc},
        {"case folder", in->case_dir}, {"output folder", in->out_dir},
        {"analyses selected", in->only[0] ? in->only : "all"}, {"libraries", in->lib_versions},
        {"total wall time", b}, {"PDF library", "libharu " HPDF_VERSION_TEXT},
    };
    gq_sfmt(b, sizeof b, "%.2f s (up to the report; see the stage times)", in->total_time_s);
    for (int r = 0; r < 12; r++) {
        put(t, r, 0, rows[r][0], GQ_CS_BOLD, &bad);
        put(t, r, 1, rows[r][1], r == 3 || r == 2 ? GQ_CS_MONO : 0, &bad);
    }
    t->weight[1] = 1.0;
    t->row_shade = 1;
    t->small = 1;
    return done(t, bad, enomem);
}

gq_doc_table *gq_table_inputs(const gq_report_ctx *x, int *enomem)
{
    *enomem = 0;
    const gq_run_info *in = x->info;
    if (!in || in->n_inputs < 1) return NULL;
    int n = in->n_inputs > GQ_MAX_INPUTS ? GQ_MAX_INPUTS : in->n_inputs;
    gq_doc_table *t = gq_doc_table_alloc(n + 1, 2, 1);
    if (!t) { *enomem = 1; return NULL; }
    static const char *const H[2] = {"input file", "SHA-256"};
    int bad = 0;
    header(t, H, &bad);
    for (int i = 0; i < n; i++) {
        put(t, i + 1, 0, in->input_path[i], GQ_CS_MONO, &bad);
        put(t, i + 1, 1, in->input_sha256[i], GQ_CS_MONO, &bad);
    }
    t->weight[0] = 1.0;
    t->small = 1;
    return done(t, bad, enomem);
}

gq_doc_table *gq_table_times(const gq_report_ctx *x, int *enomem)
{
    *enomem = 0;
    const gq_run_info *in = x->info;
    if (!in || in->n_times < 1) return NULL;
    int n = in->n_times > GQ_MAX_STAGE_TIMES ? GQ_MAX_STAGE_TIMES : in->n_times;
    gq_doc_table *t = gq_doc_table_alloc(n + 2, 2, 1);
    if (!t) { *enomem = 1; return NULL; }
    static const char *const H[2] = {"stage", "wall time [s]"};
    int bad = 0;
    header(t, H, &bad);
    double sum = 0;
    for (int i = 0; i < n; i++) {
        char b[48];
        put(t, i + 1, 0, in->time_name[i], 0, &bad);
        gq_sfmt(b, sizeof b, "%.3f", in->time_s[i]);
        put(t, i + 1, 1, b, 0, &bad);
        sum += in->time_s[i];
    }
    char b[48];
    gq_sfmt(b, sizeof b, "%.3f", sum);
    put(t, n + 1, 0, "sum of the stages above", GQ_CS_BOLD, &bad);
    put(t, n + 1, 1, b, GQ_CS_BOLD, &bad);
    t->align[1] = GQ_AL_RIGHT;
    t->small = 1;
    return done(t, bad, enomem);
}

gq_doc_table *gq_table_figures(const gq_report_ctx *x, int *enomem)
{
    *enomem = 0;
    if (!x->figs || x->figs->n < 1) return NULL;
    gq_doc_table *t = gq_doc_table_alloc(x->figs->n + 1, 3, 1);
    if (!t) { *enomem = 1; return NULL; }
    static const char *const H[3] = {"figure file", "vector", "plotted data"};
    int bad = 0;
    header(t, H, &bad);
    for (int i = 0; i < x->figs->n; i++) {
        const gq_figure *f = &x->figs->f[i];
        const char *s;
        s = strrchr(f->png_path, '/');
        put(t, i + 1, 0, s ? s + 1 : f->png_path, GQ_CS_MONO, &bad);
        s = strrchr(f->vec_path, '/');
        put(t, i + 1, 1, f->vec_path[0] ? (s ? s + 1 : f->vec_path) : "\u2014", GQ_CS_MONO, &bad);
        s = strrchr(f->csv_path, '/');
        put(t, i + 1, 2, f->csv_path[0] ? (s ? s + 1 : f->csv_path) : "\u2014", GQ_CS_MONO, &bad);
    }
    t->small = 1;
    return done(t, bad, enomem);
}
