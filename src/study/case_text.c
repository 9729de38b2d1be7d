/*
** case_text.c -- the model.ini of one planned run, and the collected
** quantities of one finished run. Pure string and store work, no I/O.
**
** The base case's model.ini is copied line by line, so that every comment and
** every key the study does not vary is kept as the engineer wrote it. A line
** `key = value` of a varied (section, key) is replaced by the run's value with
** the base value kept in its comment; a varied key absent from its section is
** added after the section header; a missing section is appended. [system]
** name becomes "<study>_<run>", so that every report, results.json and JUnit
** suite of the study names its run. Values are written with %.10g, which
** reproduces the planned (rounded) value exactly.
*/
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_calibrate.h"
#include "gq_check.h"
#include "gq_study.h"

typedef struct sbuf { char *b; size_t n, cap; int oom; } sbuf;

static void put(sbuf *s, const char *t, size_t n)
{
    if (s->oom) return;
    if (s->n + n + 1 > s->cap) {
        size_t c = s->cap ? s->cap : 4096;
        while (c < s->n + n + 1) c *= 2;
        char *nb = realloc(s->b, c);
        if (!nb) { s->oom = 1; return; }
        s->b = nb;
        s->cap = c;
    }
    memcpy(s->b + s->n, t, n);
    s->n += n;
    s->b[s->n] = 0;
}

static void puts_(sbuf *s, const char *t) { put(s, t, strlen(t)); }

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static void putf(sbuf *s, const char *fmt, ...)
{
    char b[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(b, sizeof b, fmt, ap);
    va_end(ap);
    puts_(s, b);
}

/* Trimmed copy of [a, b) into out[n]. */
static void trim_copy(const char *a, const char *b, char *out, size_t n)
{
    while (a < b && isspace((unsigned char)*a)) a++;
    while (b > a && isspace((unsigned char)b[-1])) b--;
    size_t l = (size_t)(b - a);
    if (l >= n) l = n - 1;
    memcpy(out, a, l);
    out[l] = 0;
}

/* Classify one line: 1 header (name in sec), 2 key = value (key, value), 0 other. */
static int classify(const char *a, const char *b, char *sec, size_t nsec, char *key, size_t nkey,
                    const char **val)
{
    const char *p = a;
    while (p < b && isspace((unsigned char)*p)) p++;
    if (p == b || *p == ';' || *p == '#') return 0;
    if (*p == '[') {
        const char *q = memchr(p, ']', (size_t)(b - p));
        if (!q) return 0;
        trim_copy(p + 1, q, sec, nsec);
        return 1;
    }
    const char *eq = memchr(p, '=', (size_t)(b - p));
    if (!eq) return 0;
    trim_copy(p, eq, key, nkey);
    *val = eq + 1;
    return 2;
}

static void put_value(sbuf *o, const gq_study *s, int j, double v, const char *old, const char *run)
{
    putf(o, "%s = %.10g ; varied by study %s, run %s", s->p[j].key, v, s->name, run);
    if (old && old[0]) putf(o, " (base: %s)", old);
    puts_(o, "\n");
}

int gq_study_model_text(const char *base_text, const gq_study *s, const gq_study_plan *p, int run,
                        const char *provenance, char **out, gq_error *err)
{
    if (!base_text || !s || !p || !out || run < 0 || run >= p->n)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_study_model_text: bad argument");
    *out = NULL;
    const double *row = &p->value[(size_t)run * (size_t)s->np];
    const char *rname = p->name[run];
    /* posterior: the calibrated parameters are written the way gearqual calibrate writes them
    ** (every key and list element of a parameter), then only the name and provenance below */
    char *post_text = NULL;
    int np = s->np;
    if (s->sampling == GQ_SAMPLING_POSTERIOR) {
        if (!s->post) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_study_model_text: unbound posterior");
        int rc = gq_calib_rewrite_ini(base_text, s->post, row, NULL, &post_text, err);
        if (rc) return rc;
        base_text = post_text;
        np = 0;
    }
    int found[GQ_STUDY_MAX_PARAMS] = { 0 }, sec_seen[GQ_STUDY_MAX_PARAMS] = { 0 };
    int have_name = 0;
    char sec[128] = "", key[128];
    const char *val;
    /* pass 1: which varied keys and sections exist */
    for (const char *a = base_text; *a;) {
        const char *b = strchr(a, '\n');
        if (!b) b = a + strlen(a);
        int k = classify(a, b, sec, sizeof sec, key, sizeof key, &val);
        if (k == 2) {
            for (int j = 0; j < np; j++)
                if (!strcmp(sec, s->p[j].section) && !strcmp(key, s->p[j].key)) found[j] = 1;
            if (!strcmp(sec, "system") && !strcmp(key, "name")) have_name = 1;
        } else if (k == 1) {
            for (int j = 0; j < np; j++)
                if (!strcmp(sec, s->p[j].section)) sec_seen[j] = 1;
        }
        a = *b ? b + 1 : b;
    }
    if (!have_name) {
        free(post_text);
        return gq_error_set(err, GQ_EINPUT, NULL, 0, "system.name", "the base model.ini has no [system] name");
    }

    sbuf o = { 0 };
    if (provenance)
        for (const char *a = provenance; *a;) {
            const char *b = strchr(a, '\n');
            if (!b) b = a + strlen(a);
            puts_(&o, "; ");
            put(&o, a, (size_t)(b - a));
            puts_(&o, "\n");
            a = *b ? b + 1 : b;
        }
    /* pass 2: copy, replacing and inserting */
    sec[0] = 0;
    int inserted[GQ_STUDY_MAX_PARAMS] = { 0 };
    for (const char *a = base_text; *a;) {
        const char *b = strchr(a, '\n');
        const char *e = b ? b : a + strlen(a);
        int k = classify(a, e, sec, sizeof sec, key, sizeof key, &val);
        int replaced = 0;
        if (k == 2) {
            for (int j = 0; j < np && !replaced; j++)
                if (!strcmp(sec, s->p[j].section) && !strcmp(key, s->p[j].key)) {
                    char old[256];
                    trim_copy(val, e, old, sizeof old);
                    put_value(&o, s, j, row[j], old, rname);
                    replaced = 1;
                }
            if (!replaced && !strcmp(sec, "system") && !strcmp(key, "name")) {
                putf(&o, "name = %s_%s ; set by study %s (base: ", s->name, rname, s->name);
                char old[256];
                trim_copy(val, e, old, sizeof old);
                puts_(&o, old);
                puts_(&o, ")\n");
                replaced = 1;
            }
        }
        if (!replaced) {
            put(&o, a, (size_t)(e - a));
            puts_(&o, "\n");
        }
        if (k == 1)
            for (int j = 0; j < np; j++)
                if (!found[j] && !inserted[j] && !strcmp(sec, s->p[j].section)) {
                    put_value(&o, s, j, row[j], NULL, rname);
                    inserted[j] = 1;
                }
        a = b ? b + 1 : e;
    }
    for (int j = 0; j < np; j++) {
        if (found[j] || sec_seen[j] || inserted[j]) continue;
        putf(&o, "\n[%s]\n", s->p[j].section);
        for (int m = j; m < np; m++)
            if (!found[m] && !inserted[m] && !strcmp(s->p[m].section, s->p[j].section)) {
                put_value(&o, s, m, row[m], NULL, rname);
                inserted[m] = 1;
            }
    }
    free(post_text);
    if (o.oom || !o.b) {
        free(o.b);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    }
    *out = o.b;
    return GQ_OK;
}

/* ------------------------------------------------------------- collect */

int gq_study_parse_collect(const char *expr, gq_study_collect *q, gq_error *err)
{
    q->check = 0;
    if (!strncmp(expr, "check:", 6)) {   /* the computed value of a check of the run */
        const char *id = expr + 6;
        size_t l = strlen(id);
        while (l > 0 && isspace((unsigned char)id[l - 1])) l--;
        if (l == 0 || l >= sizeof q->key)
            return gq_error_set(err, GQ_EINPUT, NULL, 0, NULL, "check:ID: expected the id of an expected.ini entry");
        for (size_t i = 0; i < l; i++)
            if (isspace((unsigned char)id[i]) || id[i] == '[')
                return gq_error_set(err, GQ_EINPUT, NULL, 0, NULL, "blank or '[' inside the check id");
        memcpy(q->key, id, l);
        q->key[l] = 0;
        q->row = q->col = 0;
        q->check = 1;
        return GQ_OK;
    }
    const char *br = strchr(expr, '[');
    size_t kl = br ? (size_t)(br - expr) : strlen(expr);
    while (kl > 0 && isspace((unsigned char)expr[kl - 1])) kl--;
    if (kl == 0 || kl >= sizeof q->key || !memchr(expr, '.', kl))
        return gq_error_set(err, GQ_EINPUT, NULL, 0, NULL,
                            "expected a results key <analysis>.<name>, optionally [i] or [row,col] (1-based)");
    for (size_t i = 0; i < kl; i++)
        if (isspace((unsigned char)expr[i]))
            return gq_error_set(err, GQ_EINPUT, NULL, 0, NULL, "blank inside the results key");
    memcpy(q->key, expr, kl);
    q->key[kl] = 0;
    q->row = 0;
    q->col = 0;
    if (!br) return GQ_OK;
    char *end = NULL;
    long a = strtol(br + 1, &end, 10), b = -1;
    if (end == br + 1 || a < 1 || a > 1000000) goto bad;
    while (isspace((unsigned char)*end)) end++;
    if (*end == ',') {
        char *e2 = NULL;
        b = strtol(end + 1, &e2, 10);
        if (e2 == end + 1 || b < 1 || b > 1000000) goto bad;
        end = e2;
        while (isspace((unsigned char)*end)) end++;
    }
    if (*end != ']' || end[1]) goto bad;
    if (b < 0) { q->row = (int)a - 1; q->col = -1; } /* flat index over the elements */
    else { q->row = (int)a - 1; q->col = (int)b - 1; }
    return GQ_OK;
bad:
    return gq_error_set(err, GQ_EINPUT, NULL, 0, NULL, "malformed index: expected [i] or [row,col], 1-based");
}

int gq_study_extract(const gq_results *r, const gq_study_collect *q, double *out, gq_error *err)
{
    const gq_value *v = r ? gq_results_get(r, q->key) : NULL;
    if (!v) return gq_error_set(err, GQ_EINPUT, NULL, 0, q->key, "%s: not in the run's results", q->key);
    if (!v->data) return gq_error_set(err, GQ_EINPUT, NULL, 0, q->key, "%s is text, not a number", q->key);
    long idx;
    if (q->col < 0) idx = q->row;
    else {
        if (q->row >= v->nrow || q->col >= v->ncol)
            return gq_error_set(err, GQ_EINPUT, NULL, 0, q->key, "%s[%d,%d]: the value is %d x %d", q->key,
                                q->row + 1, q->col + 1, v->nrow, v->ncol);
        idx = (long)q->row * v->ncol + q->col;
    }
    if (idx >= (long)v->nrow * v->ncol)
        return gq_error_set(err, GQ_EINPUT, NULL, 0, q->key, "%s[%ld]: the value has %d elements", q->key, idx + 1,
                            v->nrow * v->ncol);
    *out = v->data[idx];
    return GQ_OK;
}

int gq_study_extract_check(const gq_checks *k, const gq_study_collect *q, double *out, char *unit_out,
                           size_t unit_n, gq_error *err)
{
    for (int i = 0; k && i < k->n; i++) {
        const gq_check *c = &k->c[i];
        if (strcmp(c->id, q->key)) continue;
        if (!isfinite(c->computed))
            return gq_error_set(err, GQ_EINPUT, NULL, 0, q->key, "check %s has no computed value (%s)", q->key,
                                gq_verdict_name(c->verdict));
        *out = c->computed;
        if (unit_out && unit_n) snprintf(unit_out, unit_n, "%s", c->unit[0] ? c->unit : "-");
        return GQ_OK;
    }
    return gq_error_set(err, GQ_EINPUT, NULL, 0, q->key, "check %s: not among the run's checks", q->key);
}

/* ----------------------------------------------------------- statistics */

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double pct(const double *sorted, int n, double q)
{
    double h = (n - 1) * q; /* Hyndman & Fan (1996) definition 7 */
    int lo = (int)floor(h);
    if (lo >= n - 1) return sorted[n - 1];
    return sorted[lo] + (h - lo) * (sorted[lo + 1] - sorted[lo]);
}

int gq_study_stats_compute(const double *x, int n, gq_study_stats *o)
{
    memset(o, 0, sizeof *o);
    o->argmin = o->argmax = -1;
    o->mean = o->sd = o->min = o->max = o->p5 = o->p25 = o->p50 = o->p75 = o->p95 = NAN;
    int m = 0;
    for (int i = 0; i < n; i++) m += gq_isfinite(x[i]);
    o->n = m;
    if (m == 0) return GQ_OK;
    double *s = malloc((size_t)m * sizeof *s);
    if (!s) return gq_error_set(NULL, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    double sum = 0;
    int k = 0;
    for (int i = 0; i < n; i++) {
        if (!gq_isfinite(x[i])) continue;
        s[k++] = x[i];
        sum += x[i];
        if (o->argmin < 0 || x[i] < x[o->argmin]) o->argmin = i;
        if (o->argmax < 0 || x[i] > x[o->argmax]) o->argmax = i;
    }
    o->mean = sum / m;
    double ss = 0;
    for (int i = 0; i < m; i++) ss += (s[i] - o->mean) * (s[i] - o->mean);
    o->sd = m > 1 ? sqrt(ss / (m - 1)) : 0.0;
    qsort(s, (size_t)m, sizeof *s, cmp_d);
    o->min = s[0];
    o->max = s[m - 1];
    o->p5 = pct(s, m, 0.05);
    o->p25 = pct(s, m, 0.25);
    o->p50 = pct(s, m, 0.50);
    o->p75 = pct(s, m, 0.75);
    o->p95 = pct(s, m, 0.95);
    free(s);
    return GQ_OK;
}
