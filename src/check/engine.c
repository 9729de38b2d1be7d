/*
** engine.c -- the check engine: every entry of expected.ini (gq_expected)
** evaluated against the results store (gq_results) into a list of checks,
** each with reference, computed value, deviation, tolerance and verdict.
**
** Computed values come only from gq_results; reference values only from
** gq_expected. Verdicts:
**   PASS / FAIL  the comparison was made and is inside / outside tolerance;
**   SKIP         the check's analysis did not run (not in --only);
**   ERROR        the analysis ran but the quantity is missing, is text, has
**                the wrong shape or unit, or is not finite: never a number.
** Kinds (see gq_check.h and docs/results-schema.md): scalar, freqset (one
** check per reference frequency plus one for the set, paired by pairing.c so
** that repeated roots stay together), multiplicity, mac, subspace.
** Pure computation: no I/O.
*/
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_check.h"
#include "check_internal.h"

const char *gq_verdict_name(int v)
{
    switch (v) {
    case GQ_VERDICT_PASS: return "PASS";
    case GQ_VERDICT_FAIL: return "FAIL";
    case GQ_VERDICT_SKIP: return "SKIP";
    case GQ_VERDICT_ERROR: return "ERROR";
    default: return "ERROR";
    }
}

void gq_checks_free(gq_checks *k)
{
    if (!k) return;
    free(k->c);
    free(k);
}

/* Append a check initialised from entry x; NULL on ENOMEM. */
static gq_check *push(gq_checks *k, const gq_expected_entry *x, const char *id)
{
    if (k->n == k->cap) {
        int nc = k->cap ? 2 * k->cap : 64;
        gq_check *nv = realloc(k->c, (size_t)nc * sizeof *nv);
        if (!nv) return NULL;
        k->c = nv;
        k->cap = nc;
    }
    gq_check *c = &k->c[k->n++];
    memset(c, 0, sizeof *c);
    snprintf(c->id, sizeof c->id, "%s", id);
    snprintf(c->analysis, sizeof c->analysis, "%s", x->analysis);
    snprintf(c->kind, sizeof c->kind, "%s", x->kind_name);
    snprintf(c->quantity, sizeof c->quantity, "%s", x->quantity);
    snprintf(c->source, sizeof c->source, "%s", x->source);
    c->reference = NAN;
    c->computed = NAN;
    c->deviation = NAN;
    c->tolerance = NAN;
    c->role = x->role;
    c->line = x->line;
    c->verdict = GQ_VERDICT_ERROR;
    c->E = c->u_input = c->u_num = c->u_D = c->u_val = c->u_input_sampled = c->u_input_first = NAN;
    c->u_missing = GQ_U_INPUT | GQ_U_NUM;
    return c;
}

/* Element (row, col) of the companion result of `quantity` ("<analysis>.<name>")
** for `what` (u_input, u_num), when it exists with the quantity's dimensions;
** NaN otherwise. Looked up in this order (every analysis writes under its own
** prefix): "<quantity>.<what>", "<analysis>.<what>.<name>",
** "<analysis>.<what>.<quantity>", "calibration.<what>.<quantity>" (the
** calibration analysis propagates the posterior). The key found goes to src. */
static double companion(const gq_results *res, const char *quantity, const char *what, int nrow,
                        int ncol, int row, int col, char *src, size_t nsrc)
{
    char key[4][GQ_KEY_LEN + 64];
    const char *dot = strchr(quantity, '.');
    int an = dot ? (int)(dot - quantity) : 0;
    snprintf(key[0], sizeof key[0], "%s.%s", quantity, what);
    snprintf(key[1], sizeof key[1], "%.*s.%s.%s", an, quantity, what, dot ? dot + 1 : quantity);
    snprintf(key[2], sizeof key[2], "%.*s.%s.%s", an, quantity, what, quantity);
    snprintf(key[3], sizeof key[3], "calibration.%s.%s", what, quantity);
    for (int t = 0; t < 4; t++) {
        if (t > 0 && t < 3 && !dot) continue;
        const gq_value *u = gq_results_get(res, key[t]);
        if (!u || !u->data || u->nrow != nrow || u->ncol != ncol || row < 0 || col < 0 || row >= nrow ||
            col >= ncol)
            continue;
        double v = u->data[(size_t)row * (size_t)ncol + (size_t)col];
        if (!isfinite(v)) continue;
        if (src) snprintf(src, nsrc, "%s%.140s", t == 3 && !strcmp(what, "u_input") ? "first order: " : "", key[t]);
        return v;
    }
    return NAN;
}

/* u_val over the components known; u_missing says which are not. */
static void combine(gq_check *c)
{
    c->u_missing = (isfinite(c->u_input) ? 0 : GQ_U_INPUT) | (isfinite(c->u_num) ? 0 : GQ_U_NUM);
    double v = isfinite(c->u_D) ? c->u_D * c->u_D : 0.0;
    if (isfinite(c->u_input)) v += c->u_input * c->u_input;
    if (isfinite(c->u_num)) v += c->u_num * c->u_num;
    c->u_val = isfinite(c->E) ? sqrt(v) : NAN;
}

/* ASME V&V 20-2009 (sec. 1-5): E = S - D and u_val = sqrt(u_num^2 + u_input^2
** + u_D^2), S the computed value, D the reference; the components an
** analysis did not publish are left out and flagged in u_missing. */
static void uncertainty(gq_check *c, double S, double D, double u_d, double u_in, double u_nm)
{
    c->E = S - D;
    c->u_D = u_d;
    c->u_input = u_in;
    c->u_num = u_nm;
    combine(c);
}

/* The companions of (quantity, element) into c, with their sources. */
static void uncertainty_of(gq_check *c, const gq_results *res, const char *quantity, double S, double D,
                           double u_d, int nrow, int ncol, int row, int col)
{
    double ui = companion(res, quantity, "u_input", nrow, ncol, row, col, c->u_input_src, sizeof c->u_input_src);
    double un = companion(res, quantity, "u_num", nrow, ncol, row, col, c->u_num_src, sizeof c->u_num_src);
    uncertainty(c, S, D, u_d, ui, un);
}

void gq_check_apply_campaign(gq_checks *k, const gq_uq_campaign *camp)
{
    for (int i = 0; k && i < k->n; i++) {
        gq_check *c = &k->c[i];
        if (!isfinite(c->E)) continue;
        int at = -1;
        for (int j = 0; camp && j < camp->n && at < 0; j++)
            if (!strcmp(camp->id[j], c->id)) at = j;
        if (isfinite(c->u_input)) c->u_input_first = c->u_input;
        if (at >= 0 && camp->fresh) {
            c->u_input_sampled = camp->sd[at];
            c->u_input_draws = camp->draws[at];
            c->u_input = camp->sd[at];
            snprintf(c->u_input_src, sizeof c->u_input_src,
                     "campaign: %d posterior draws of study %s (u_input.ini)", camp->draws[at], camp->study);
        } else if (at >= 0 && !isfinite(c->u_input)) {
            snprintf(c->u_input_src, sizeof c->u_input_src,
                     "stale: u_input.ini was sampled for model.ini %.12s, the case's is %.12s "
                     "(regenerate: make uq-campaign)", camp->model_sha256, camp->current_sha256);
        } else if (!isfinite(c->u_input)) {
            snprintf(c->u_input_src, sizeof c->u_input_src, "%s",
                     camp ? "absent: not in the case's u_input.ini campaign"
                          : "absent: no first-order estimate, no u_input.ini campaign");
        }
        if (!isfinite(c->u_num) && !c->u_num_src[0])
            snprintf(c->u_num_src, sizeof c->u_num_src, "absent: the analysis publishes no numerical estimate");
        combine(c);
    }
}

static void note(gq_check *c, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void note(gq_check *c, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->note, sizeof c->note, fmt, ap);
    va_end(ap);
}

/* Append to the note, truncating with "..." when full. */
static void note_add(gq_check *c, const char *s)
{
    size_t len = strlen(c->note), cap = sizeof c->note;
    if (len + strlen(s) + 1 < cap) { memcpy(c->note + len, s, strlen(s) + 1); return; }
    if (cap > 4 && len < cap - 4) {
        size_t room = cap - 4 - len;
        memcpy(c->note + len, s, room);
        memcpy(c->note + cap - 4, "...", 4);
    }
}

/* Copy src into dst of size n, truncated. */
static void copy_str(char *dst, size_t n, const char *src)
{
    size_t l = strlen(src);
    if (l >= n) l = n - 1;
    memcpy(dst, src, l);
    dst[l] = 0;
}

static void error_check(gq_check *c, const char *msg)
{
    c->verdict = GQ_VERDICT_ERROR;
    snprintf(c->note, sizeof c->note, "%s", msg);
}

/* 1 when name is in the comma list only (NULL or "" means every analysis). */
static int selected(const char *only, const char *name)
{
    if (!only || !only[0]) return 1;
    size_t ln = strlen(name);
    const char *p = only;
    while (*p) {
        while (*p == ' ' || *p == '\t' || *p == ',') p++;
        const char *q = p;
        while (*q && *q != ',') q++;
        const char *e = q;
        while (e > p && (e[-1] == ' ' || e[-1] == '\t')) e--;
        if ((size_t)(e - p) == ln && strncmp(p, name, ln) == 0) return 1;
        p = q;
    }
    return 0;
}

/* "<prefix>.<name>" where prefix is the quantity's text before its first dot. */
static void sibling_key(const char *quantity, const char *name, char *out, size_t n)
{
    const char *dot = strchr(quantity, '.');
    int len = dot ? (int)(dot - quantity) : (int)strlen(quantity);
    snprintf(out, n, "%.*s.%s", len, quantity, name);
}

/* Look up a numeric value for check c; on failure mark c ERROR and return NULL. */
static const gq_value *need(const gq_results *res, const char *key, gq_check *c)
{
    const gq_value *v = gq_results_get(res, key);
    char msg[256];
    if (!v) {
        snprintf(msg, sizeof msg, "%s not in the results (analysis %s ran)", key, c->analysis);
        error_check(c, msg);
        return NULL;
    }
    if (!v->data) {
        snprintf(msg, sizeof msg, "%s is text, not a number", key);
        error_check(c, msg);
        return NULL;
    }
    return v;
}

static int is_vector(const gq_value *v) { return v->nrow == 1 || v->ncol == 1; }

/* Unit of a value: its unit, else the "[unit]" of a single named column. */
static void value_unit(const gq_value *v, int col, char *out, size_t n)
{
    snprintf(out, n, "%s", v->unit);
    if (out[0] || !v->col_names || col < 0 || col >= v->ncol) return;
    const char *name = v->col_names[col];
    const char *a = strrchr(name, '['), *b = strrchr(name, ']');
    if (a && b && b > a) snprintf(out, n, "%.*s", (int)(b - a - 1), a + 1);
}

/* Tolerance of a two-sided comparison. Fills deviation, tolerance, tol_desc
** and verdict of c from reference r and computed value cv. */
static void compare(gq_check *c, double r, double cv, double rel_tol, double abs_tol,
                    int use_abs_only)
{
    c->reference = r;
    c->computed = cv;
    if (!isfinite(cv)) { error_check(c, "computed value is not finite"); return; }
    double diff = cv - r;
    char buf[160];
    int pass = 0;
    int rel = !use_abs_only && rel_tol > 0 && r != 0;
    int ab = abs_tol > 0;
    if (rel && fabs(diff) <= rel_tol * fabs(r)) pass = 1;
    if (ab && fabs(diff) <= abs_tol) pass = 1;
    if (rel) {
        c->deviation = diff / r;
        c->tolerance = rel_tol;
        if (ab) snprintf(buf, sizeof buf, "rel %g %% or abs %g %s", rel_tol * 100.0, abs_tol,
                         c->unit);
        else snprintf(buf, sizeof buf, "rel %g %%", rel_tol * 100.0);
    } else {
        c->deviation = diff;
        c->tolerance = abs_tol;
        snprintf(buf, sizeof buf, "abs %g %s", abs_tol, c->unit);
    }
    copy_str(c->tol_desc, sizeof c->tol_desc, buf);
    c->verdict = pass ? GQ_VERDICT_PASS : GQ_VERDICT_FAIL;
}

static int check_unit(gq_check *c, const gq_expected_entry *x)
{
    if (x->unit[0] && strcmp(x->unit, c->unit) != 0) {
        char msg[200];
        snprintf(msg, sizeof msg, "unit mismatch: reference in '%s', %s in '%s'",
                 x->unit, x->quantity, c->unit);
        error_check(c, msg);
        return -1;
    }
    return 0;
}

/* A tolerance on the excess over base: deviation (c - r) / (r - base), pass
** when |c - r| <= rel_tol |r - base| (or within abs_tol when given). */
static void compare_excess(gq_check *c, double r, double cv, double base, double rel_tol,
                           double abs_tol)
{
    c->reference = r;
    c->computed = cv;
    if (!isfinite(cv)) { error_check(c, "computed value is not finite"); return; }
    double ex = r - base, diff = cv - r;
    int pass = fabs(diff) <= rel_tol * fabs(ex) || (abs_tol > 0 && fabs(diff) <= abs_tol);
    c->deviation = diff / ex;
    c->tolerance = rel_tol;
    char buf[96];
    if (abs_tol > 0)
        snprintf(buf, sizeof buf, "rel %g %% of excess over %g, or abs %g", rel_tol * 100.0, base,
                 abs_tol);
    else
        snprintf(buf, sizeof buf, "rel %g %% of excess over %g", rel_tol * 100.0, base);
    copy_str(c->tol_desc, sizeof c->tol_desc, buf);
    c->verdict = pass ? GQ_VERDICT_PASS : GQ_VERDICT_FAIL;
}

/* Intervals of a reachable-set value: a 2-vector [lo, hi], or a k x 2 table
** of disjoint intervals in ascending order (a union over support readings
** whose intervals do not overlap). Returns k (0: not such a value). */
static int intervals_of(const gq_value *v, const double **iv)
{
    if (!v || !v->data) return 0;
    int k = v->nrow * v->ncol == 2 ? 1 : v->ncol == 2 ? v->nrow : 0;
    for (int a = 0; a < 2 * k; a++)
        if (!isfinite(v->data[a])) return 0;
    *iv = v->data;
    return k;
}

static int in_intervals(double x, const double *iv, int k)
{
    for (int a = 0; a < k; a++)
        if (x >= iv[2 * a] && x <= iv[2 * a + 1]) return 1;
    return 0;
}

/* "[lo, hi]" or "[a, b] u [c, d]" into buf. */
static void intervals_text(const double *iv, int k, char *buf, size_t n)
{
    size_t l = 0;
    buf[0] = 0;
    for (int a = 0; a < k && l < n; a++) {
        int w = snprintf(buf + l, n - l, "%s[%.6g, %.6g]", a ? " u " : "", iv[2 * a], iv[2 * a + 1]);
        if (w < 0) break;
        l += (size_t)w;
    }
}

/* The support readings whose reached interval (Q_reachable_by_<reading>)
** holds r: their names into names, and the inputs at the extreme of the first
** such reading nearer to r (Q_reachable_argmin/argmax_by_<reading>) into
** inputs. Returns the number of such readings. */
static int readings_reaching(const gq_results *res, const char *quantity, double r, char *names, size_t nn,
                             char *inputs, size_t ni)
{
    char pre[GQ_KEY_LEN + 32];
    snprintf(pre, sizeof pre, "%s_reachable_by_", quantity);
    size_t pl = strlen(pre), l = 0;
    int found = 0;
    names[0] = 0;
    inputs[0] = 0;
    for (int i = 0; i < res->n; i++) {
        const gq_value *v = &res->v[i];
        if (strncmp(v->key, pre, pl) != 0 || !v->data || v->nrow * v->ncol != 2) continue;
        if (!(r >= v->data[0] && r <= v->data[1])) continue;
        const char *name = v->key + pl;
        int w = snprintf(names + l, nn > l ? nn - l : 0, "%s%s", found ? ", " : "", name);
        if (w > 0) l += (size_t)w;
        if (!found) {
            int up = r - v->data[0] > v->data[1] - r;
            char akey[GQ_KEY_LEN + 48];
            snprintf(akey, sizeof akey, "%s_reachable_%s_by_%s", quantity, up ? "argmax" : "argmin", name);
            const gq_value *a = gq_results_get(res, akey);
            snprintf(inputs, ni, "its %s [%.6g, %.6g] (%s at %s)", "interval", v->data[0], v->data[1],
                     up ? "maximum" : "minimum", a && a->text ? a->text : "(inputs not recorded)");
        }
        found++;
    }
    return found;
}

/* The support readings whose rigorous outer bound (Q_reachable_outer_by_
** <reading>, a 2-vector) excludes r, with that bound, into buf ("" when
** none): no input of those readings reaches r. Returns their number. */
static int readings_excluding(const gq_results *res, const char *quantity, double r, char *buf, size_t n)
{
    char pre[GQ_KEY_LEN + 32];
    snprintf(pre, sizeof pre, "%s_reachable_outer_by_", quantity);
    size_t pl = strlen(pre), l = 0;
    int found = 0;
    buf[0] = 0;
    for (int i = 0; i < res->n; i++) {
        const gq_value *v = &res->v[i];
        if (strncmp(v->key, pre, pl) != 0 || !v->data || v->nrow * v->ncol != 2) continue;
        if (r >= v->data[0] && r <= v->data[1]) continue;
        int w = snprintf(buf + l, n > l ? n - l : 0, "%s%s [%.6g, %.6g]", found ? ", " : "", v->key + pl,
                         v->data[0], v->data[1]);
        if (w > 0) l += (size_t)w;
        found++;
    }
    return found;
}

/* A model class conditioned on a calibration (the analysis' reachable_condition):
** admissible means reproducing its target, and the note says so. */
static void note_condition(gq_check *c, const gq_results *res)
{
    char ckey[GQ_KEY_LEN + 32], buf[GQ_KEY_LEN + 160];
    const char *dot = strchr(c->quantity, '.');
    if (!dot || (size_t)(dot - c->quantity) >= sizeof ckey - 24) return;
    snprintf(ckey, sizeof ckey, "%.*s.reachable_condition", (int)(dot - c->quantity), c->quantity);
    const gq_value *cv = gq_results_get(res, ckey);
    if (!cv || !cv->text) return;
    snprintf(buf, sizeof buf, "; admissible: the inputs that reproduce the calibration target (%s)", ckey);
    note_add(c, buf);
}

/* The reachable set of the check's quantity (Q_reachable: a 2-vector, or a
** k x 2 table of disjoint intervals over support readings), when the results
** hold one: its hull copied into the check, and the note says what a FAIL
** means. Outside it: no admissible input of the model class reaches the
** reference -- a finding about the reference. Inside: the inputs of the case
** are not the reference's; the readings that reach it are named
** (Q_reachable_by_<reading>) with the inputs at the nearer extreme of the
** first, or, with one reading, the extreme inputs toward the reference
** (Q_reachable_argmax or _argmin, text): a continuous path of admissible
** inputs of one reading (connected: the phases, the torque) reaches it. */
static void reachable(gq_check *c, const gq_results *res)
{
    char key[GQ_KEY_LEN + 32];
    snprintf(key, sizeof key, "%s_reachable", c->quantity);
    const double *iv = NULL, *ov = NULL;
    int k = intervals_of(gq_results_get(res, key), &iv);
    if (k < 1) return;
    double lo = iv[0], hi = iv[2 * k - 1];
    c->has_reachable = 1;
    c->reachable[0] = lo;
    c->reachable[1] = hi;
    c->reachable_parts = k;
    char buf[1200], itx[160], otx[160];
    intervals_text(iv, k, itx, sizeof itx);
    /* an analysis whose reachable set is an inner bound (the values that
    ** evaluated inputs reach) publishes a rigorous outer bound beside it,
    ** Q_reachable_outer: between the two nothing is decided */
    char okey[GQ_KEY_LEN + 32];
    snprintf(okey, sizeof okey, "%s_reachable_outer", c->quantity);
    int ko = intervals_of(gq_results_get(res, okey), &ov);
    int outer = ko > 0;
    if (outer) intervals_text(ov, ko, otx, sizeof otx);
    if (c->verdict != GQ_VERDICT_FAIL) {
        snprintf(buf, sizeof buf, "reachable over the model class %s", itx);
    } else if (outer && !in_intervals(c->reference, ov, ko)) {
        snprintf(buf, sizeof buf, "a finding about the reference: no admissible input reaches it "
                 "(outside the rigorous outer bound %s; reached %s)", otx, itx);
    } else if (outer && !in_intervals(c->reference, iv, k)) {
        snprintf(buf, sizeof buf, "undecided: the reference is outside the reached %s%s "
                 "but inside the rigorous outer bound %s", itx,
                 k > 1 && c->reference > lo && c->reference < hi ? " (between the support readings)" : "", otx);
    } else if (!in_intervals(c->reference, iv, k)) {
        snprintf(buf, sizeof buf, "a finding about the reference: no admissible input reaches it "
                 "(reachable %s)", itx);
    } else {
        char names[160], inputs[400], excl[240];
        if (readings_reaching(res, c->quantity, c->reference, names, sizeof names, inputs, sizeof inputs) > 0) {
            int ne = readings_excluding(res, c->quantity, c->reference, excl, sizeof excl);
            snprintf(buf, sizeof buf, "our inputs are not the paper's: the reference is inside the "
                     "reachable %s; %s%s%ssupport reading %s reaches it: %s", itx,
                     ne ? "outside the rigorous outer bound of reading " : "", excl, ne ? "; " : "", names, inputs);
        } else {
            const char *side = c->reference > c->computed ? "argmax" : "argmin";
            char akey[GQ_KEY_LEN + 48];
            snprintf(akey, sizeof akey, "%s_%s", key, side);
            const gq_value *a = gq_results_get(res, akey);
            snprintf(buf, sizeof buf, "our inputs are not the paper's: the reference is inside the "
                     "reachable %s, between our value and the %s at %s", itx,
                     c->reference > c->computed ? "maximum" : "minimum",
                     a && a->text ? a->text : "(inputs not recorded)");
        }
    }
    if (c->note[0]) note_add(c, "; ");
    note_add(c, buf);
    note_condition(c, res);
    /* inside the model class but outside the phase interval at the case's
    ** other inputs (e.g. a calibrated torque): no phase alone reaches it */
    snprintf(key, sizeof key, "%s_phase_interval", c->quantity);
    const gq_value *pv = gq_results_get(res, key);
    if (c->verdict == GQ_VERDICT_FAIL && pv && pv->data && pv->nrow * pv->ncol == 2 &&
        in_intervals(c->reference, iv, k) &&
        (c->reference < pv->data[0] || c->reference > pv->data[1])) {
        snprintf(buf, sizeof buf, "; at the case's other inputs no phase reaches it (phase "
                 "interval [%.6g, %.6g])", pv->data[0], pv->data[1]);
        note_add(c, buf);
    }
}

/* judge = reachable. The quantity depends on inputs the reference never
** gives (error phases, torque, support reading), so the value at the case's
** inputs (c->computed) is one admissible choice among many: a correct model
** of the reference need not reproduce the reference there, and a check on
** that value alone could fail for a correct model. The check is on the
** model class instead. With the tolerance band B = [r - t, r + t] (t the
** check's tolerance in the quantity's unit: rel_tol of the excess, or abs_tol):
**   PASS  B meets the reached set Q_reachable: an evaluated admissible input
**         reproduces the reference within the tolerance (the reading and the
**         inputs reaching the point of B nearest r are named);
**   FAIL  B misses the rigorous outer bound Q_reachable_outer: no admissible
**         input reproduces it -- a finding about the reference;
**   FAIL  undecided: B misses the reached set, meets the outer bound (or no
**         outer bound is published).
** No reachable set: ERROR, never a silent verdict. The verdict at the case's
** own inputs is kept in the note. */
static void judge_reachable(gq_check *c, const gq_expected_entry *x, const gq_results *res)
{
    if (c->verdict == GQ_VERDICT_ERROR) return;
    int point_pass = c->verdict == GQ_VERDICT_PASS;
    char key[GQ_KEY_LEN + 32], okey[GQ_KEY_LEN + 32];
    snprintf(key, sizeof key, "%s_reachable", c->quantity);
    snprintf(okey, sizeof okey, "%s_reachable_outer", c->quantity);
    const double *iv = NULL, *ov = NULL;
    int k = intervals_of(gq_results_get(res, key), &iv);
    if (k < 1) {
        error_check(c, "judge = reachable, but the results hold no reachable set of the quantity");
        return;
    }
    int ko = intervals_of(gq_results_get(res, okey), &ov);
    double r = c->reference, base = isnan(x->excess_over) ? 0.0 : x->excess_over;
    double t = fmax(x->rel_tol * fabs(r - base), x->abs_tol);
    double blo = r - t, bhi = r + t;
    c->has_reachable = 1;
    c->reachable[0] = iv[0];
    c->reachable[1] = iv[2 * k - 1];
    c->reachable_parts = k;
    size_t tl = strlen(c->tol_desc);
    snprintf(c->tol_desc + tl, sizeof c->tol_desc - tl, ", on the reachable set");
    /* the point of B nearest r that the reached set holds, if any */
    double near = NAN;
    for (int a = 0; a < k; a++) {
        double lo = iv[2 * a], hi = iv[2 * a + 1];
        if (hi < blo || lo > bhi) continue;
        double p = r < lo ? lo : r > hi ? hi : r;
        if (isnan(near) || fabs(p - r) < fabs(near - r)) near = p;
    }
    int meets_outer = 0;
    for (int a = 0; a < ko; a++)
        if (!(ov[2 * a + 1] < blo || ov[2 * a] > bhi)) meets_outer = 1;
    char buf[1200], itx[160], otx[160];
    intervals_text(iv, k, itx, sizeof itx);
    if (ko > 0) intervals_text(ov, ko, otx, sizeof otx);
    else snprintf(otx, sizeof otx, "(none published)");
    if (!isnan(near)) {
        char names[160], inputs[400];
        c->verdict = GQ_VERDICT_PASS;
        if (readings_reaching(res, c->quantity, near, names, sizeof names, inputs, sizeof inputs) > 0)
            snprintf(buf, sizeof buf, "judged on the reachable set: the band [%.6g, %.6g] meets the reached "
                     "%s; support reading %s reaches %.6g: %s", blo, bhi, itx, names, near, inputs);
        else
            snprintf(buf, sizeof buf, "judged on the reachable set: the band [%.6g, %.6g] meets the reached "
                     "%s at %.6g", blo, bhi, itx, near);
    } else if (!meets_outer && ko > 0) {
        c->verdict = GQ_VERDICT_FAIL;
        snprintf(buf, sizeof buf, "judged on the reachable set: a finding about the reference: no admissible "
                 "input reproduces it (the band [%.6g, %.6g] misses the rigorous outer bound %s; reached %s)",
                 blo, bhi, otx, itx);
    } else {
        c->verdict = GQ_VERDICT_FAIL;
        snprintf(buf, sizeof buf, "judged on the reachable set: undecided: the band [%.6g, %.6g] misses the "
                 "reached %s but meets the rigorous outer bound %s", blo, bhi, itx, otx);
    }
    if (c->note[0]) note_add(c, "; ");
    note_add(c, buf);
    snprintf(buf, sizeof buf, "; at the case's inputs %.6g, %s the tolerance", c->computed,
             point_pass ? "inside" : "outside");
    note_add(c, buf);
    note_condition(c, res);
}

/* ---- scalar ------------------------------------------------------------ */

static int run_scalar(const gq_expected_entry *x, const gq_results *res, gq_checks *k)
{
    gq_check *c = push(k, x, x->id);
    if (!c) return GQ_ENOMEM;
    c->reference = x->nval > 0 ? x->values[0] : NAN;
    const gq_value *v = need(res, x->quantity, c);
    if (!v) return GQ_OK;
    int row = x->row, col = x->col;
    if (row < 0) { if (v->nrow != 1) goto shape; row = 0; }
    if (col < 0) { if (v->ncol != 1) goto shape; col = 0; }
    if (row >= v->nrow || col >= v->ncol) {
        note(c, "element (%d, %d) outside %s, which is %d x %d", row + 1, col + 1,
             x->quantity, v->nrow, v->ncol);
        c->verdict = GQ_VERDICT_ERROR;
        return GQ_OK;
    }
    value_unit(v, col, c->unit, sizeof c->unit);
    if (check_unit(c, x)) return GQ_OK;
    double cv = v->data[(size_t)row * (size_t)v->ncol + (size_t)col];
    if (!isnan(x->excess_over)) compare_excess(c, x->values[0], cv, x->excess_over, x->rel_tol,
                                               x->abs_tol);
    else compare(c, x->values[0], cv, x->rel_tol, x->abs_tol, 0);
    uncertainty_of(c, res, x->quantity, c->computed, x->values[0], x->u_ref ? x->u_ref[0] : NAN, v->nrow,
                   v->ncol, row, col);
    if (x->row >= 0 || x->col >= 0) note(c, "element (%d, %d) of %d x %d", row + 1, col + 1,
                                         v->nrow, v->ncol);
    else if (x->judge == GQ_JUDGE_REACHABLE) judge_reachable(c, x, res);
    else reachable(c, res);
    c->judge = x->judge;
    return GQ_OK;
shape:
    note(c, "%s is %d x %d: give row and col (1-based)", x->quantity, v->nrow, v->ncol);
    c->verdict = GQ_VERDICT_ERROR;
    return GQ_OK;
}

/* ---- freqset ----------------------------------------------------------- */

static const char *group_word(int size)
{
    return size == 2 ? "pair" : size == 3 ? "triple" : "group";
}

/* Reference value i is "~0 Hz": compared with abs_tol. */
static int ref_is_zero(const gq_expected_entry *x, double r)
{
    return r == 0.0 || (x->abs_tol > 0 && fabs(r) <= x->abs_tol);
}

static int run_freqset(const gq_expected_entry *x, const gq_results *res, gq_checks *k,
                       int skip, const char *skip_note)
{
    int nref = x->nval, rc = GQ_OK;
    char id[GQ_KEY_LEN + 32];
    int first = k->n;
    /* Member checks first (ids "<section>.fNN"), the set check last. */
    for (int i = 0; i < nref; i++) {
        snprintf(id, sizeof id, "%s.f%02d", x->id, i + 1);
        gq_check *c = push(k, x, id);
        if (!c) return GQ_ENOMEM;
        c->reference = x->values[i];
        if (skip) { c->verdict = GQ_VERDICT_SKIP; note(c, "%s", skip_note); }
    }
    gq_check *set = push(k, x, x->id);
    if (!set) return GQ_ENOMEM;
    set->tolerance = x->rel_tol;
    snprintf(set->tol_desc, sizeof set->tol_desc, "rel %g %% each", x->rel_tol * 100.0);
    if (skip) { set->verdict = GQ_VERDICT_SKIP; note(set, "%s", skip_note); return GQ_OK; }

    const gq_value *v = need(res, x->quantity, set);
    if (v && !is_vector(v)) {
        note(set, "%s is %d x %d, not a vector", x->quantity, v->nrow, v->ncol);
        set->verdict = GQ_VERDICT_ERROR;
        v = NULL;
    }
    if (v) {
        value_unit(v, 0, set->unit, sizeof set->unit);
        if (check_unit(set, x)) v = NULL;
    }
    if (!v) {
        for (int i = 0; i < nref; i++) {
            gq_check *c = &k->c[first + i];
            c->verdict = GQ_VERDICT_ERROR;
            snprintf(c->unit, sizeof c->unit, "%s", set->unit);
            note(c, "no computed set: see check %s", x->id);
        }
        return GQ_OK;
    }
    int nc = v->nrow * v->ncol;
    const double *fc = v->data;

    /* Computed groups from the multiplicity published beside the frequencies. */
    char mkey[GQ_KEY_LEN + 16];
    sibling_key(x->quantity, "multiplicity", mkey, sizeof mkey);
    const gq_value *mv = gq_results_get(res, mkey);
    const char *mult_note = "";
    if (!mv || !mv->data || mv->nrow * mv->ncol != nc) {
        mv = NULL;
        mult_note = "; no multiplicity: computed modes taken as singles";
    }
    gq_mode_group *cg = malloc((size_t)(nc > 0 ? nc : 1) * sizeof *cg);
    gq_mode_group *rg = malloc((size_t)(nref > 0 ? nref : 1) * sizeof *rg);
    gq_pairing p;
    memset(&p, 0, sizeof p);
    if (!cg || !rg) { rc = GQ_ENOMEM; goto done; }
    int ncg = 0, nrg = 0;
    if (gq_check_groups_from_mult(mv ? mv->data : NULL, nc, cg, &ncg) && mv)
        mult_note = "; multiplicity vector inconsistent";
    for (int i = 0; i < nref;) {
        int size = 1;
        for (int q = 0; q < x->npairs; q++)
            if (x->pairs[q][0] == i) size = x->pairs[q][1] - x->pairs[q][0] + 1;
        rg[nrg].first = i;
        rg[nrg].size = size;
        nrg++;
        i += size;
    }
    if ((rc = gq_check_pair(x->values, nref, rg, nrg, fc, nc, cg, ncg, &p)) != GQ_OK) goto done;

    int npass = 0, nfail = 0, nerr = 0, worst = -1;
    double worst_dev = 0;
    for (int i = 0; i < nref; i++) {
        gq_check *c = &k->c[first + i];
        snprintf(c->unit, sizeof c->unit, "%s", set->unit);
        int j = p.cmode[i];
        if (j < 0) {
            c->verdict = GQ_VERDICT_ERROR;
            note(c, "no computed mode for ref order %d (%d computed)", i + 1, nc);
            nerr++;
            continue;
        }
        int zero = ref_is_zero(x, x->values[i]);
        /* rel_tol for every frequency; abs_tol only for a ~0 Hz reference */
        compare(c, x->values[i], fc[j], zero ? 0 : x->rel_tol, zero ? x->abs_tol : 0, zero);
        {
            const gq_value *fv = gq_results_get(res, x->quantity);
            int nr = fv ? fv->nrow : 0, ncl = fv ? fv->ncol : 0;
            int r = ncl == 1 ? j : 0, cl = ncl == 1 ? 0 : j;
            uncertainty_of(c, res, x->quantity, fc[j], x->values[i], x->u_ref ? x->u_ref[i] : NAN, nr, ncl, r,
                           cl);
        }
        char gs[64];
        gq_check_group_str(&p.cgroup[i], gs, sizeof gs);
        if (p.split[i])
            note(c, "ref order %d <- computed mode %d (%s %s: split, multiplicity differs)",
                 i + 1, j + 1, p.cgroup[i].size > 1 ? group_word(p.cgroup[i].size) : "single",
                 gs);
        else if (p.cgroup[i].size > 1)
            note(c, "ref order %d <- computed mode %d (%s %s)", i + 1, j + 1,
                 group_word(p.cgroup[i].size), gs);
        else
            note(c, "ref order %d <- computed mode %d", i + 1, j + 1);
        if (c->verdict == GQ_VERDICT_PASS) npass++;
        else if (c->verdict == GQ_VERDICT_FAIL) nfail++;
        else nerr++;
        if (!zero && isfinite(c->deviation) && fabs(c->deviation) >= fabs(worst_dev)) {
            worst_dev = c->deviation;
            worst = i;
        }
    }
    set = &k->c[k->n - 1];   /* push may have moved the array: re-take */
    set->deviation = worst >= 0 ? worst_dev : NAN;
    if (nerr) set->verdict = GQ_VERDICT_ERROR;
    else if (nfail || p.n_split || p.n_missing) set->verdict = GQ_VERDICT_FAIL;
    else set->verdict = GQ_VERDICT_PASS;
    note(set, "%d/%d pass; %d group(s) kept whole, %d split, %d missing", npass, nref,
         p.n_kept, p.n_split, p.n_missing);
    if (worst >= 0) {
        char w[64];
        snprintf(w, sizeof w, "; worst f%02d %+.3g %%", worst + 1, worst_dev * 100.0);
        note_add(set, w);
    }
    note_add(set, mult_note);
done:
    gq_check_pairing_free(&p);
    free(cg);
    free(rg);
    return rc;
}

/* ---- multiplicity ------------------------------------------------------ */

static int run_multiplicity(const gq_expected_entry *x, const gq_results *res, gq_checks *k)
{
    gq_check *c = push(k, x, x->id);
    if (!c) return GQ_ENOMEM;
    c->reference = x->npairs;
    c->tolerance = 0;
    snprintf(c->unit, sizeof c->unit, "groups");
    snprintf(c->tol_desc, sizeof c->tol_desc, "exact pattern");
    const gq_value *v = need(res, x->quantity, c);
    if (!v) return GQ_OK;
    if (!is_vector(v)) {
        note(c, "%s is %d x %d, not a vector", x->quantity, v->nrow, v->ncol);
        return GQ_OK;
    }
    int n = v->nrow * v->ncol;
    gq_mode_group *g = malloc((size_t)(n > 0 ? n : 1) * sizeof *g);
    if (!g) return GQ_ENOMEM;
    int ng = 0;
    if (gq_check_groups_from_mult(v->data, n, g, &ng)) {
        error_check(c, "multiplicity vector inconsistent (members of a group disagree)");
        free(g);
        return GQ_OK;
    }
    int nmulti = 0, extra = 0, missing = 0;
    char buf[64];
    note(c, "computed groups:");
    for (int i = 0; i < ng; i++) {
        if (g[i].size < 2) continue;
        nmulti++;
        gq_check_group_str(&g[i], buf, sizeof buf);
        note_add(c, " ");
        note_add(c, buf);
        int found = 0;
        for (int q = 0; q < x->npairs; q++)
            if (x->pairs[q][0] == g[i].first && x->pairs[q][1] == g[i].first + g[i].size - 1)
                found = 1;
        if (!found) extra++;
    }
    if (nmulti == 0) note_add(c, " none");
    char miss[160] = "";
    for (int q = 0; q < x->npairs; q++) {
        int found = 0;
        for (int i = 0; i < ng; i++)
            if (g[i].size >= 2 && g[i].first == x->pairs[q][0] &&
                g[i].first + g[i].size - 1 == x->pairs[q][1])
                found = 1;
        if (!found) {
            missing++;
            gq_mode_group rg = { x->pairs[q][0], x->pairs[q][1] - x->pairs[q][0] + 1 };
            gq_check_group_str(&rg, buf, sizeof buf);
            size_t l = strlen(miss);
            snprintf(miss + l, sizeof miss - l, " %s", buf);
        }
    }
    if (missing) { note_add(c, "; missing:"); note_add(c, miss); }
    if (extra) note_add(c, "; extra groups present");
    c->computed = nmulti;
    c->deviation = missing + extra;
    c->verdict = (missing || extra) ? GQ_VERDICT_FAIL : GQ_VERDICT_PASS;
    free(g);
    return GQ_OK;
}

/* ---- mode shapes: mac, subspace ---------------------------------------- */

typedef struct shapes {
    const gq_value *phi;     /* ndof x nm, row-major */
    const double *f_hz;      /* nm, or NULL */
    const double *mult;      /* nm, or NULL */
    int ndof, nm;
} shapes;

static int get_shapes(const gq_expected_entry *x, const gq_results *res, gq_check *c,
                      int need_freq, shapes *s)
{
    memset(s, 0, sizeof *s);
    s->phi = need(res, x->quantity, c);
    if (!s->phi) return -1;
    s->ndof = s->phi->nrow;
    s->nm = s->phi->ncol;
    char key[GQ_KEY_LEN + 16];
    sibling_key(x->quantity, "frequencies_hz", key, sizeof key);
    const gq_value *f = gq_results_get(res, key);
    if (f && f->data && f->nrow * f->ncol == s->nm) s->f_hz = f->data;
    else if (need_freq) {
        char msg[200];
        snprintf(msg, sizeof msg, "%s missing or not of length %d (needed to select a mode)",
                 key, s->nm);
        error_check(c, msg);
        return -1;
    }
    sibling_key(x->quantity, "multiplicity", key, sizeof key);
    const gq_value *m = gq_results_get(res, key);
    if (m && m->data && m->nrow * m->ncol == s->nm) s->mult = m->data;
    if (x->nval != s->ndof) {
        char msg[200];
        snprintf(msg, sizeof msg, "reference shape has %d values, %s has %d coordinates",
                 x->nval, x->quantity, s->ndof);
        error_check(c, msg);
        return -1;
    }
    return 0;
}

static void column(const shapes *s, int k, double *out)
{
    for (int r = 0; r < s->ndof; r++) out[r] = s->phi->data[(size_t)r * (size_t)s->nm + (size_t)k];
}

static int nearest(const shapes *s, double f, int except)
{
    int best = -1;
    for (int k = 0; k < s->nm; k++) {
        if (k == except) continue;
        if (best < 0 || fabs(s->f_hz[k] - f) < fabs(s->f_hz[best] - f)) best = k;
    }
    return best;
}

/* Group of mode k from the multiplicity (size 1 without one). */
static gq_mode_group group_of(const shapes *s, int k)
{
    gq_mode_group g = { k, 1 };
    if (!s->mult) return g;
    gq_mode_group *all = malloc((size_t)s->nm * sizeof *all);
    if (!all) return g;
    int ng = 0;
    gq_check_groups_from_mult(s->mult, s->nm, all, &ng);
    for (int i = 0; i < ng; i++)
        if (k >= all[i].first && k < all[i].first + all[i].size) g = all[i];
    free(all);
    if (g.size > 8) { g.first = k; g.size = 1; }
    return g;
}

/* MAC of the reference shape(s) with every computed mode (the report's MAC
** matrix); the verdict does not depend on it. */
static void fill_mac_rows(gq_check *c, const shapes *s, const double *a, const double *b)
{
    double *col = malloc((size_t)s->ndof * sizeof *col);
    if (!col) return;
    int nm = s->nm < GQ_CHECK_MAC_MODES ? s->nm : GQ_CHECK_MAC_MODES;
    for (int q = 0; q < nm; q++) {
        column(s, q, col);
        c->mac_row[0][q] = gq_check_mac(a, col, s->ndof);
        if (b) c->mac_row[1][q] = gq_check_mac(b, col, s->ndof);
    }
    free(col);
    c->n_mac_rows = b ? 2 : 1;
    c->n_mac_modes = nm;
}

static int run_mac(const gq_expected_entry *x, const gq_results *res, gq_checks *k)
{
    gq_check *c = push(k, x, x->id);
    if (!c) return GQ_ENOMEM;
    c->tolerance = x->min_mac;
    snprintf(c->unit, sizeof c->unit, "-");
    snprintf(c->tol_desc, sizeof c->tol_desc, "MAC >= %g", x->min_mac);
    shapes s;
    if (get_shapes(x, res, c, x->mode < 0, &s)) return GQ_OK;
    int m = x->mode;
    if (m < 0) m = nearest(&s, x->near_hz, -1);
    if (m < 0 || m >= s.nm) {
        note(c, "mode %d not available (%d computed)", m + 1, s.nm);
        c->verdict = GQ_VERDICT_ERROR;
        return GQ_OK;
    }
    gq_mode_group g = group_of(&s, m);
    double *B = malloc((size_t)s.ndof * (size_t)g.size * sizeof *B);
    if (!B) return GQ_ENOMEM;
    for (int q = 0; q < g.size; q++) column(&s, g.first + q, B + (size_t)q * s.ndof);
    char fs[48] = "";
    if (s.f_hz) snprintf(fs, sizeof fs, " (%.6g Hz)", s.f_hz[m]);
    double mac;
    if (g.size > 1) {
        /* A single reference shape against a degenerate computed group: the
        ** best combination of the group, cos^2 of the angle to its span. */
        double th = gq_check_angle_deg(x->values, 1, B, g.size, s.ndof) * GQ_PI / 180.0;
        mac = cos(th) * cos(th);
        char gs[64];
        gq_check_group_str(&g, gs, sizeof gs);
        note(c, "computed mode %d%s of %s %s: MAC with its span", m + 1, fs,
             group_word(g.size), gs);
    } else {
        mac = gq_check_mac(x->values, B, s.ndof);
        note(c, "computed mode %d%s", m + 1, fs);
    }
    free(B);
    fill_mac_rows(c, &s, x->values, NULL);
    c->computed = mac;
    c->deviation = mac;
    if (!isfinite(mac)) { error_check(c, "MAC not finite"); return GQ_OK; }
    c->verdict = mac >= x->min_mac ? GQ_VERDICT_PASS : GQ_VERDICT_FAIL;
    {   /* E = MAC - 1 (D: the printed shape correlates perfectly with itself). u_D: the
        ** printed digits perturb the shape by e (|e|^2 = sum u_ref^2); to first order the
        ** MAC moves by 2 sqrt(MAC (1 - MAC)) |e| / |shape| in the worst direction. */
        double e2 = 0.0, aa = 0.0;
        for (int i = 0; i < x->nval; i++) {
            e2 += x->u_ref ? x->u_ref[i] * x->u_ref[i] : 0.0;
            aa += x->values[i] * x->values[i];
        }
        double ud = aa > 0 ? 2.0 * sqrt(fmax(mac * (1.0 - mac), 0.0)) * sqrt(e2 / aa) : NAN;
        /* u_num: a computed shape off by the angle theta (its eigenpair's bound,
        ** published by the calibration analysis) moves the MAC = cos^2 by at most
        ** 2 sqrt(MAC (1 - MAC)) theta + theta^2. u_input: the posterior campaign's
        ** (gq_check_apply_campaign); a first-order one would need the reference shape. */
        double un = NAN;
        const gq_value *th = gq_results_get(res, "calibration.u_num.modal.shapes_unit");
        if (th && th->data && th->ncol == 1 && m >= 0 && m < th->nrow && isfinite(th->data[m])) {
            double t = th->data[m];
            un = 2.0 * sqrt(fmax(mac * (1.0 - mac), 0.0)) * t + t * t;
            snprintf(c->u_num_src, sizeof c->u_num_src, "calibration.u_num.modal.shapes_unit (mode %d)", m + 1);
        }
        uncertainty(c, mac, 1.0, ud, NAN, un);
    }
    return GQ_OK;
}

static int run_subspace(const gq_expected_entry *x, const gq_results *res, gq_checks *k)
{
    gq_check *c = push(k, x, x->id);
    if (!c) return GQ_ENOMEM;
    c->tolerance = x->max_angle_deg;
    snprintf(c->unit, sizeof c->unit, "deg");
    snprintf(c->tol_desc, sizeof c->tol_desc, "angle <= %g deg", x->max_angle_deg);
    shapes s;
    if (get_shapes(x, res, c, 1, &s)) return GQ_OK;
    if (s.nm < 2) { error_check(c, "fewer than 2 computed modes"); return GQ_OK; }
    int m = nearest(&s, x->near_hz, -1);
    gq_mode_group g = group_of(&s, m);
    int cols[8], ncols = 0;
    if (g.size >= 2) {
        for (int q = 0; q < g.size; q++) cols[ncols++] = g.first + q;
        char gs[64];
        gq_check_group_str(&g, gs, sizeof gs);
        note(c, "computed %s %s (%.6g Hz) nearest %.6g Hz", group_word(g.size), gs,
             s.f_hz[m], x->near_hz);
    } else {
        int m2 = nearest(&s, x->near_hz, m);
        cols[ncols++] = m < m2 ? m : m2;
        cols[ncols++] = m < m2 ? m2 : m;
        note(c, "no degenerate pair near %.6g Hz: computed modes %d (%.6g Hz) and %d (%.6g Hz)",
             x->near_hz, m + 1, s.f_hz[m], m2 + 1, s.f_hz[m2]);
    }
    double *A = malloc((size_t)s.ndof * 2 * sizeof *A);
    double *B = malloc((size_t)s.ndof * (size_t)ncols * sizeof *B);
    if (!A || !B) { free(A); free(B); return GQ_ENOMEM; }
    memcpy(A, x->values, (size_t)s.ndof * sizeof *A);
    memcpy(A + s.ndof, x->values_b, (size_t)s.ndof * sizeof *A);
    for (int q = 0; q < ncols; q++) column(&s, cols[q], B + (size_t)q * s.ndof);
    double ang = gq_check_angle_deg(A, 2, B, ncols, s.ndof);
    free(A);
    free(B);
    fill_mac_rows(c, &s, x->values, x->values_b);
    c->computed = ang;
    c->deviation = ang;
    if (!isfinite(ang)) { error_check(c, "principal angle not finite"); return GQ_OK; }
    c->verdict = ang <= x->max_angle_deg ? GQ_VERDICT_PASS : GQ_VERDICT_FAIL;
    return GQ_OK;
}

/* ---- driver ------------------------------------------------------------ */

int gq_check_run(const gq_expected *x, const gq_results *res, const char *only,
                 gq_checks **out, gq_error *err)
{
    *out = NULL;
    gq_checks *k = calloc(1, sizeof *k);
    if (!k) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    for (int i = 0; x && i < x->n; i++) {
        const gq_expected_entry *e = &x->e[i];
        int skip = !selected(only, e->analysis);
        char skip_note[128];
        snprintf(skip_note, sizeof skip_note, "analysis %s not run (--only %s)", e->analysis,
                 only ? only : "");
        int rc = GQ_OK;
        if (e->kind == GQ_XK_FREQSET) {
            rc = run_freqset(e, res, k, skip, skip_note);
        } else if (skip) {
            gq_check *c = push(k, e, e->id);
            if (!c) rc = GQ_ENOMEM;
            else {
                if (e->kind == GQ_XK_SCALAR && e->nval > 0) c->reference = e->values[0];
                c->verdict = GQ_VERDICT_SKIP;
                note(c, "%s", skip_note);
            }
        } else if (e->kind == GQ_XK_SCALAR) rc = run_scalar(e, res, k);
        else if (e->kind == GQ_XK_MULTIPLICITY) rc = run_multiplicity(e, res, k);
        else if (e->kind == GQ_XK_MAC) rc = run_mac(e, res, k);
        else if (e->kind == GQ_XK_SUBSPACE) rc = run_subspace(e, res, k);
        else {
            gq_checks_free(k);
            return gq_error_set(err, GQ_EINTERNAL, x->path, e->line, e->id,
                                "unknown check kind code %d", e->kind);
        }
        if (rc != GQ_OK) {
            gq_checks_free(k);
            return gq_error_set(err, rc, x->path, e->line, e->id, "out of memory");
        }
    }
    for (int i = 0; i < k->n; i++) {
        switch (k->c[i].verdict) {
        case GQ_VERDICT_PASS: k->n_pass++; break;
        case GQ_VERDICT_FAIL: k->n_fail++; break;
        case GQ_VERDICT_SKIP: k->n_skip++; break;
        default: k->n_error++; break;
        }
    }
    *out = k;
    return GQ_OK;
}

int gq_check_freqset_member(const gq_check *c, char *set, size_t n)
{
    if (!c || strcmp(c->kind, "freqset") != 0) return 0;
    const char *d = strrchr(c->id, '.');
    if (!d || d[1] != 'f' || !isdigit((unsigned char)d[2])) return 0;
    for (const char *p = d + 2; *p; p++)
        if (!isdigit((unsigned char)*p)) return 0;
    if (set && n > 0) snprintf(set, n, "%.*s", (int)(d - c->id), c->id);
    return atoi(d + 2);
}

const char *gq_check_overall_verdict(const gq_checks *k)
{
    if (!k || k->n == 0) return "NO CHECKS";
    if (k->n_fail + k->n_error > 0) return "FAIL";
    if (k->n_pass == 0) return "NO CHECKS";
    return "PASS";
}

const char *gq_check_role_name(int role)
{
    static const char *const NAMES[GQ_N_ROLES] = { "prediction", "calibration", "crosscheck", "benchmark" };
    return role >= 0 && role < GQ_N_ROLES ? NAMES[role] : "prediction";
}

int gq_check_role_of(const char *name)
{
    for (int r = 0; name && r < GQ_N_ROLES; r++)
        if (strcmp(name, gq_check_role_name(r)) == 0) return r;
    return -1;
}
