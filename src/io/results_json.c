/*
** results_json.c -- OUT/results.json with jansson: the machine-readable
** record of a run (schema "gearqual-results/1", docs/results-schema.md):
** tool and run provenance, the case, every value of the results store, every
** check and the overall verdict.
**
** Values: every entry of analyses.<analysis> is an object with "unit" and
** "desc" and either "value" (a number for 1 x 1, an array for an unnamed
** vector, a string for text) or, for matrices and named tables, "columns",
** "rows" and "data" (array of rows). analyses.modal additionally holds the
** plain views "frequencies_hz" (array, Hz, ascending; replaces the generic
** entry of that key), "coordinates" and "modes", built from modal.*.
** Non-finite numbers never appear as numbers: they are null (and the check
** that reads them says ERROR). Numbers are written with 17 significant
** digits, so every double reads back bit for bit.
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "gq_io.h"
#include "gq_review.h"
#include "gq_modal.h"
#include "gq_requirements.h"
#include "io_internal.h"

#ifndef GQ_GIT_COMMIT
#define GQ_GIT_COMMIT "unknown"
#endif

/* Values of at least this many numbers are formatted on the threads (gq_io_dump_json_split). */
#define RJ_SPLIT_MIN 256

/* Builder state: any failed allocation sets oom; the result is then dropped. */
typedef struct jb {
    int oom;
} jb;

static json_t *chk(jb *b, json_t *j)
{
    if (!j) b->oom = 1;
    return j;
}

static json_t *jstr(jb *b, const char *s)
{
    if (!s) s = "";
    size_t n = strlen(s) + 1;
    char *clean = malloc(n);
    if (!clean) { b->oom = 1; return NULL; }
    gq_io_utf8_clean(s, clean, n);
    json_t *j = json_string(clean);
    free(clean);
    return chk(b, j);
}

static json_t *jnum(jb *b, double x)
{
    if (!isfinite(x)) return chk(b, json_null());
    return chk(b, json_real(x));
}

static void set(jb *b, json_t *obj, const char *key, json_t *val)
{
    if (!obj || !val) { b->oom = 1; json_decref(val); return; }
    if (json_object_set_new(obj, key, val)) b->oom = 1;
}

static void append(jb *b, json_t *arr, json_t *val)
{
    if (!arr || !val) { b->oom = 1; json_decref(val); return; }
    if (json_array_append_new(arr, val)) b->oom = 1;
}

static json_t *num_array(jb *b, const double *x, int n)
{
    json_t *a = chk(b, json_array());
    for (int i = 0; a && i < n; i++) append(b, a, jnum(b, x[i]));
    return a;
}

static json_t *names_array(jb *b, char **names, int n)
{
    if (!names) return chk(b, json_null());
    json_t *a = chk(b, json_array());
    for (int i = 0; a && i < n; i++) append(b, a, jstr(b, names[i]));
    return a;
}

/* The generic form of one results value. */
static json_t *value_json(jb *b, const gq_value *v)
{
    json_t *o = chk(b, json_object());
    set(b, o, "unit", jstr(b, v->unit));
    set(b, o, "desc", jstr(b, v->desc));
    if (!v->data) {
        set(b, o, "value", jstr(b, v->text));
        return o;
    }
    int plain = !v->col_names && !v->row_names && (v->nrow == 1 || v->ncol == 1);
    if (plain) {
        if (v->nrow * v->ncol == 1) set(b, o, "value", jnum(b, v->data[0]));
        else set(b, o, "value", num_array(b, v->data, v->nrow * v->ncol));
        return o;
    }
    set(b, o, "columns", names_array(b, v->col_names, v->ncol));
    set(b, o, "rows", names_array(b, v->row_names, v->nrow));
    json_t *d = chk(b, json_array());
    for (int i = 0; d && i < v->nrow; i++)
        append(b, d, num_array(b, v->data + (size_t)i * (size_t)v->ncol, v->ncol));
    set(b, o, "data", d);
    return o;
}

/* Element k of an n-vector value, or NaN. */
static double vec_at(const gq_value *v, int k)
{
    if (!v || !v->data || k < 0 || k >= v->nrow * v->ncol) return NAN;
    return v->data[k];
}

/* analyses.modal.frequencies_hz / coordinates / modes from modal.*. */
static void modal_views(jb *b, json_t *modal, const gq_results *r)
{
    const gq_value *f = gq_results_get(r, "modal.frequencies_hz");
    if (!f || !f->data) return;
    int n = f->nrow * f->ncol;
    set(b, modal, "frequencies_hz", num_array(b, f->data, n));
    const gq_value *mult = gq_results_get(r, "modal.multiplicity");
    const gq_value *type = gq_results_get(r, "modal.type");
    const gq_value *stage = gq_results_get(r, "modal.stage");
    const gq_value *phi = gq_results_get(r, "modal.shapes_unit");
    if (phi && (!phi->data || phi->ncol != n)) phi = NULL;
    if (phi) set(b, modal, "coordinates", names_array(b, phi->row_names, phi->nrow));
    json_t *modes = chk(b, json_array());
    for (int k = 0; modes && k < n; k++) {
        json_t *m = chk(b, json_object());
        set(b, m, "index", chk(b, json_integer(k + 1)));
        set(b, m, "frequency_hz", jnum(b, f->data[k]));
        double mu = vec_at(mult, k), ty = vec_at(type, k), st = vec_at(stage, k);
        set(b, m, "multiplicity", isfinite(mu) ? chk(b, json_integer((json_int_t)lround(mu))) : chk(b, json_null()));
        set(b, m, "type", isfinite(ty) ? jstr(b, gq_mode_type_name((int)lround(ty))) : chk(b, json_null()));
        set(b, m, "stage", isfinite(st) ? chk(b, json_integer((json_int_t)lround(st))) : chk(b, json_null()));
        if (phi) {
            json_t *s = chk(b, json_array());
            for (int i = 0; s && i < phi->nrow; i++)
                append(b, s, jnum(b, phi->data[(size_t)i * (size_t)n + (size_t)k]));
            set(b, m, "shape", s);
        } else {
            set(b, m, "shape", chk(b, json_null()));
        }
        append(b, modes, m);
    }
    set(b, modal, "modes", modes);
}

static json_t *analyses_json(jb *b, const gq_results *r)
{
    json_t *an = chk(b, json_object());
    for (int i = 0; r && an && i < r->n; i++) {
        const gq_value *v = &r->v[i];
        const char *dot = strchr(v->key, '.');
        char aname[GQ_KEY_LEN];
        const char *name = dot ? dot + 1 : "value";
        snprintf(aname, sizeof aname, "%.*s", dot ? (int)(dot - v->key) : (int)strlen(v->key), v->key);
        json_t *a = json_object_get(an, aname);
        if (!a) {
            a = chk(b, json_object());
            set(b, an, aname, a);
            if (!a) break;
        }
        set(b, a, name, value_json(b, v));
    }
    json_t *modal = an ? json_object_get(an, "modal") : NULL;
    if (modal) modal_views(b, modal, r);
    return an;
}

static json_t *run_json(jb *b, const gq_run_info *info)
{
    if (!info) return chk(b, json_null());
    json_t *o = chk(b, json_object());
    set(b, o, "version", jstr(b, info->version));
    set(b, o, "git_commit", jstr(b, info->git_commit));
    set(b, o, "command_line", jstr(b, info->command_line));
    set(b, o, "host", jstr(b, info->host));
    set(b, o, "date_utc", jstr(b, info->date_utc));
    set(b, o, "case_dir", jstr(b, info->case_dir));
    set(b, o, "out_dir", jstr(b, info->out_dir));
    json_t *in = chk(b, json_array());
    for (int i = 0; in && i < info->n_inputs && i < GQ_MAX_INPUTS; i++) {
        json_t *e = chk(b, json_object());
        set(b, e, "path", jstr(b, info->input_path[i]));
        set(b, e, "sha256", jstr(b, info->input_sha256[i]));
        append(b, in, e);
    }
    set(b, o, "inputs", in);
    set(b, o, "lib_versions", jstr(b, info->lib_versions));
    json_t *t = chk(b, json_array());
    for (int i = 0; t && i < info->n_times && i < GQ_MAX_STAGE_TIMES; i++) {
        json_t *e = chk(b, json_object());
        set(b, e, "stage", jstr(b, info->time_name[i]));
        set(b, e, "seconds", jnum(b, info->time_s[i]));
        append(b, t, e);
    }
    set(b, o, "stage_times", t);
    set(b, o, "total_time_s", jnum(b, info->total_time_s));
    set(b, o, "only", jstr(b, info->only));
    return o;
}

static json_t *check_json(jb *b, const gq_check *c)
{
    json_t *o = chk(b, json_object());
    set(b, o, "id", jstr(b, c->id));
    set(b, o, "analysis", jstr(b, c->analysis));
    set(b, o, "kind", jstr(b, c->kind));
    set(b, o, "quantity", jstr(b, c->quantity));
    set(b, o, "reference", jnum(b, c->reference));
    set(b, o, "computed", jnum(b, c->computed));
    if (c->has_reachable) {   /* the range any admissible input of the model class reaches */
        json_t *a = chk(b, json_array());
        append(b, a, jnum(b, c->reachable[0]));
        append(b, a, jnum(b, c->reachable[1]));
        set(b, o, "reachable", a);
        /* the hull of a union of disjoint intervals (support readings): how many */
        if (c->reachable_parts > 1) set(b, o, "reachable_parts", chk(b, json_integer(c->reachable_parts)));
    }
    /* the verdict was taken on the reachable set (expected.ini judge = reachable) */
    if (c->judge == GQ_JUDGE_REACHABLE) set(b, o, "judge", jstr(b, "reachable"));
    set(b, o, "deviation", jnum(b, c->deviation));
    set(b, o, "tolerance", jnum(b, c->tolerance));
    set(b, o, "tol_desc", jstr(b, c->tol_desc));
    set(b, o, "unit", jstr(b, c->unit));
    set(b, o, "source", jstr(b, c->source));
    set(b, o, "role", jstr(b, gq_check_role_name(c->role)));
    set(b, o, "verdict", jstr(b, gq_verdict_name(c->verdict)));
    set(b, o, "note", jstr(b, c->note));
    if (c->finding[0]) set(b, o, "finding", jstr(b, c->finding));
    set(b, o, "line", chk(b, json_integer(c->line)));
    /* validation uncertainty (ASME V&V 20): E = S - D and its components */
    set(b, o, "E", jnum(b, c->E));
    set(b, o, "u_val", jnum(b, c->u_val));
    set(b, o, "u_input", jnum(b, c->u_input));
    set(b, o, "u_num", jnum(b, c->u_num));
    set(b, o, "u_D", jnum(b, c->u_D));
    if (isfinite(c->E)) {   /* where u_input and u_num came from */
        set(b, o, "u_input_source", jstr(b, c->u_input_src));
        set(b, o, "u_num_source", jstr(b, c->u_num_src));
        set(b, o, "u_input_sampled", jnum(b, c->u_input_sampled));
        set(b, o, "u_input_first_order", jnum(b, c->u_input_first));
        set(b, o, "u_input_draws", chk(b, json_integer(c->u_input_draws)));
    }
    {
        json_t *ms = chk(b, json_array());
        if (isfinite(c->E) && (c->u_missing & GQ_U_INPUT)) append(b, ms, jstr(b, "u_input"));
        if (isfinite(c->E) && (c->u_missing & GQ_U_NUM)) append(b, ms, jstr(b, "u_num"));
        set(b, o, "u_val_missing", ms);
    }
    return o;
}

/* One requirement: its definition, computed value, margin and verdict. */
static json_t *req_json(jb *b, const gq_req_result *q)
{
    static const char *const KIND[] = { "maximum", "minimum", "band_exclusion" };
    json_t *o = chk(b, json_object());
    set(b, o, "id", jstr(b, q->req.id));
    set(b, o, "text", jstr(b, q->req.text));
    set(b, o, "source", jstr(b, q->req.source));
    set(b, o, "analysis", jstr(b, q->req.analysis));
    set(b, o, "quantity", jstr(b, q->req.quantity));
    set(b, o, "element", jstr(b, q->element));
    set(b, o, "kind", jstr(b, KIND[q->req.kind]));
    set(b, o, "unit", jstr(b, q->req.unit));
    set(b, o, "computed", jnum(b, q->computed));
    if (q->req.kind == GQ_REQ_BAND_EXCLUSION) {
        json_t *band = chk(b, json_array());
        append(b, band, jnum(b, q->req.band_lo));
        append(b, band, jnum(b, q->req.band_hi));
        set(b, o, "limit", band);
        set(b, o, "separation", jnum(b, q->req.separation));
    } else {
        set(b, o, "limit", jnum(b, q->req.limit));
    }
    set(b, o, "limit_desc", jstr(b, q->limit_desc));
    set(b, o, "fos", jnum(b, q->req.fos));
    set(b, o, "fos_source", jstr(b, q->req.fos_source));
    set(b, o, "margin", jnum(b, q->margin));
    set(b, o, "verdict", jstr(b, gq_req_verdict_name(q->verdict)));
    set(b, o, "figure", jstr(b, q->req.figure));
    set(b, o, "note", jstr(b, q->note));
    return o;
}

/* findings (every open or not observed finding with the checks of this run
** that fail in it), unexplained_failures, traceability (gq_review.h). */
static void review_json(jb *b, json_t *root, const gq_checks *k)
{
    const gq_review *rv = k->review;
    json_t *fa = chk(b, json_array());
    for (int a = 0; a < rv->n_findings; a++) {
        const gq_finding *f = &rv->f[a];
        json_t *o = chk(b, json_object());
        set(b, o, "id", jstr(b, f->id));
        set(b, o, "title", jstr(b, f->title));
        set(b, o, "status", jstr(b, f->n_failed ? "open" : "not observed"));
        json_t *ids = chk(b, json_array());
        for (int i = 0; i < k->n; i++)
            if (!strcmp(k->c[i].finding, f->id)) append(b, ids, jstr(b, k->c[i].id));
        set(b, o, "checks", ids);
        json_t *pats = chk(b, json_array());
        for (int p = 0; p < f->n_pat; p++) append(b, pats, jstr(b, f->pat[p]));
        set(b, o, "declared_checks", pats);
        set(b, o, "about", jstr(b, f->about_reference ? "reference" : "model"));
        set(b, o, "cause", jstr(b, f->cause));
        set(b, o, "evidence", jstr(b, f->evidence));
        set(b, o, "gap", f->gap[0] ? jstr(b, f->gap) : chk(b, json_null()));
        append(b, fa, o);
    }
    set(b, root, "findings", fa);
    json_t *un = chk(b, json_array());
    for (int i = 0; i < rv->n_unexplained; i++) append(b, un, jstr(b, k->c[rv->unexplained[i]].id));
    set(b, root, "unexplained_failures", un);
    json_t *ta = chk(b, json_array());
    for (int j = 0; j < rv->n_items; j++) {
        const gq_trace_item *t = &rv->t[j];
        json_t *o = chk(b, json_object());
        set(b, o, "id", jstr(b, t->id));
        set(b, o, "item", jstr(b, t->item));
        json_t *pats = chk(b, json_array());
        for (int p = 0; p < t->n_pat; p++) append(b, pats, jstr(b, t->pat[p]));
        set(b, o, "checks", pats);
        set(b, o, "n_checks", chk(b, json_integer(t->n_checks)));
        set(b, o, "n_pass", chk(b, json_integer(t->n_pass)));
        set(b, o, "gap", t->gap[0] ? jstr(b, t->gap) : chk(b, json_null()));
        set(b, o, "reason", jstr(b, t->reason));
        set(b, o, "verdict", jstr(b, t->verdict == GQ_TRACE_NOT_CHECKED ? "NOT CHECKED" : gq_verdict_name(t->verdict)));
        append(b, ta, o);
    }
    set(b, root, "traceability", ta);
}

int gq_io_write_results_json(const char *path, const gq_case *c, const gq_results *r,
                             const gq_checks *k, const gq_run_info *info, gq_error *err)
{
    return gq_io_write_results_json_req(path, c, r, k, NULL, info, err);
}

int gq_io_write_results_json_req(const char *path, const gq_case *c, const gq_results *r,
                                 const gq_checks *k, const struct gq_req_results *rr,
                                 const gq_run_info *info, gq_error *err)
{
    return gq_io_write_results_json_pre(path, c, r, k, rr, info, NULL, err);
}

/* ---- the document on every thread. Formatting the analyses' numbers (17
** digits each) is most of the cost of results.json, so the large values of
** root.analyses.<analysis> are taken out of the tree, dumped each by itself
** (on the threads, or ahead on another thread: gq_io_results_json_pre), and
** spliced in at the place of a placeholder string in the dump of the rest,
** every line of them indented by the depth jansson would indent it there:
** the bytes are those of one json_dumpf of the whole tree. */
#define RJ_FLAGS (JSON_INDENT(1) | JSON_REAL_PRECISION(17))
enum { RJ_DEPTH = 3 };   /* root > analyses > <analysis> > <value>: one space per level */

/* One large value taken out of the tree: the placeholder as it reads in
** the dump of the rest, and its own dump at depth RJ_DEPTH. */
typedef struct rj_piece {
    json_t *parent, *v;
    const char *key;
    char *text, *token;
} rj_piece;

struct gq_json_pre {
    json_t *an;          /* root.analyses, the large values replaced by placeholders */
    rj_piece *pc;
    size_t n;
};

static int rj_split(json_t *an, int min_numbers, rj_piece **out, size_t *nout);
static int rj_dump_pieces(rj_piece *pc, size_t nv);
static void rj_pieces_free(rj_piece *pc, size_t nv);
static int rj_write_spliced(json_t *root, const rj_piece *pc, size_t nv, const char *path, gq_error *err);

int gq_io_results_json_pre(const gq_results *r, gq_json_pre **out, gq_error *err)
{
    *out = NULL;
    jb b = { 0 };
    gq_json_pre *p = calloc(1, sizeof *p);
    if (!p) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory building results.json");
    p->an = analyses_json(&b, r);
    int rc = b.oom ? GQ_ENOMEM : rj_split(p->an, RJ_SPLIT_MIN, &p->pc, &p->n);
    if (!rc) rc = rj_dump_pieces(p->pc, p->n);
    if (rc) {
        gq_io_results_json_pre_free(p);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory building results.json");
    }
    *out = p;
    return GQ_OK;
}

void gq_io_results_json_pre_free(gq_json_pre *p)
{
    if (!p) return;
    rj_pieces_free(p->pc, p->n);
    json_decref(p->an);
    free(p);
}

int gq_io_write_results_json_pre(const char *path, const gq_case *c, const gq_results *r,
                                 const gq_checks *k, const struct gq_req_results *rr,
                                 const gq_run_info *info, const gq_json_pre *pre, gq_error *err)
{
    jb b = { 0 };
    json_t *root = chk(&b, json_object());
    set(&b, root, "schema", jstr(&b, GQ_RESULTS_SCHEMA));
    json_t *tool = chk(&b, json_object());
    set(&b, tool, "name", jstr(&b, "gearqual"));
    set(&b, tool, "version", jstr(&b, info && info->version[0] ? info->version : GQ_VERSION));
    set(&b, tool, "git_commit", jstr(&b, info && info->git_commit[0] ? info->git_commit : GQ_GIT_COMMIT));
    set(&b, root, "tool", tool);
    set(&b, root, "run", run_json(&b, info));
    if (c) {
        json_t *cs = chk(&b, json_object());
        set(&b, cs, "name", jstr(&b, c->name));
        set(&b, cs, "title", jstr(&b, c->title));
        set(&b, cs, "dir", jstr(&b, c->dir));
        set(&b, root, "case", cs);
    } else {
        set(&b, root, "case", chk(&b, json_null()));
    }
    set(&b, root, "analyses", pre ? json_incref(pre->an) : analyses_json(&b, r));

    int npass = 0, nfail = 0, nskip = 0, nerr = 0, n = k ? k->n : 0;
    json_t *checks = chk(&b, json_array());
    for (int i = 0; i < n; i++) {
        const gq_check *ck = &k->c[i];
        append(&b, checks, check_json(&b, ck));
        switch (ck->verdict) {
        case GQ_VERDICT_PASS: npass++; break;
        case GQ_VERDICT_FAIL: nfail++; break;
        case GQ_VERDICT_SKIP: nskip++; break;
        default: nerr++; break;
        }
    }
    set(&b, root, "checks", checks);
    json_t *sum = chk(&b, json_object());
    set(&b, sum, "n_checks", chk(&b, json_integer(n)));
    set(&b, sum, "n_pass", chk(&b, json_integer(npass)));
    set(&b, sum, "n_fail", chk(&b, json_integer(nfail)));
    set(&b, sum, "n_skip", chk(&b, json_integer(nskip)));
    set(&b, sum, "n_error", chk(&b, json_integer(nerr)));
    json_t *roles = chk(&b, json_object());
    for (int role = 0; role < GQ_N_ROLES; role++) {
        int cnt[4] = { 0 }, tot = 0;
        for (int i = 0; i < n; i++)
            if (k->c[i].role == role && k->c[i].verdict >= 0 && k->c[i].verdict < 4) { cnt[k->c[i].verdict]++; tot++; }
        if (!tot) continue;
        json_t *ro = chk(&b, json_object());
        set(&b, ro, "n_checks", chk(&b, json_integer(tot)));
        set(&b, ro, "n_pass", chk(&b, json_integer(cnt[GQ_VERDICT_PASS])));
        set(&b, ro, "n_fail", chk(&b, json_integer(cnt[GQ_VERDICT_FAIL])));
        set(&b, ro, "n_skip", chk(&b, json_integer(cnt[GQ_VERDICT_SKIP])));
        set(&b, ro, "n_error", chk(&b, json_integer(cnt[GQ_VERDICT_ERROR])));
        set(&b, roles, gq_check_role_name(role), ro);
    }
    set(&b, sum, "by_role", roles);
    set(&b, root, "summary", sum);
    gq_checks counted = { 0 };
    counted.n = n;
    counted.n_pass = npass;
    counted.n_fail = nfail;
    counted.n_skip = nskip;
    counted.n_error = nerr;
    set(&b, root, "verdict", jstr(&b, gq_check_overall_verdict(&counted)));
    /* the qualification: requirements with margins, beside (not among) the checks */
    json_t *reqs = chk(&b, json_array());
    for (int i = 0; rr && i < rr->n; i++) append(&b, reqs, req_json(&b, &rr->v[i]));
    set(&b, root, "requirements", reqs);
    json_t *qual = chk(&b, json_object());
    set(&b, qual, "verdict", jstr(&b, gq_req_verdict(rr)));
    set(&b, qual, "n_requirements", chk(&b, json_integer(rr ? rr->n : 0)));
    set(&b, qual, "n_met", chk(&b, json_integer(rr ? rr->n_met : 0)));
    set(&b, qual, "n_not_met", chk(&b, json_integer(rr ? rr->n_not_met : 0)));
    set(&b, qual, "n_error", chk(&b, json_integer(rr ? rr->n_error : 0)));
    set(&b, qual, "n_skip", chk(&b, json_integer(rr ? rr->n_skip : 0)));
    set(&b, qual, "verification_verdict", jstr(&b, gq_check_overall_verdict(&counted)));
    set(&b, root, "qualification", qual);
    if (k && k->review) review_json(&b, root, k);

    if (b.oom) {
        json_decref(root);
        return gq_error_set(err, GQ_ENOMEM, path, 0, NULL, "out of memory building results.json");
    }
    if (!pre) return gq_io_dump_json_split(root, path, RJ_SPLIT_MIN, err);
    int rc = rj_write_spliced(root, pre->pc, pre->n, path, err);
    json_decref(root);
    return rc;
}

/* Numbers (array elements, counted to depth 2) in value v. */
static size_t rj_size(json_t *v)
{
    size_t n = 0;
    const char *key;
    json_t *x;
    json_object_foreach(v, key, x) {
        if (!json_is_array(x)) continue;
        for (size_t i = 0; i < json_array_size(x); i++) {
            json_t *e = json_array_get(x, i);
            n += json_is_array(e) ? json_array_size(e) : 1;
        }
    }
    return n;
}

/* The dump of v as it reads at depth RJ_DEPTH of the document (malloc'ed). */
static char *rj_dump_at_depth(json_t *v)
{
    char *t = json_dumps(v, RJ_FLAGS);
    if (!t) return NULL;
    size_t n = 0, nl = 0;
    for (; t[n]; n++) nl += t[n] == '\n';
    char *o = malloc(n + nl * RJ_DEPTH + 1), *w = o;
    if (o)
        for (size_t i = 0; i <= n; i++) {
            *w++ = t[i];
            if (t[i] == '\n') for (int d = 0; d < RJ_DEPTH; d++) *w++ = ' ';
        }
    free(t);
    return o;
}

/* Take the values of an.<analysis> with at least min_numbers numbers out of
** the tree (in document order), a placeholder string in their place. */
static int rj_split(json_t *an, int min_numbers, rj_piece **out, size_t *nout)
{
    size_t nv = 0, cap = 0;
    rj_piece *pc = NULL;
    int rc = GQ_OK;
    const char *aname, *key;
    json_t *a, *v;
    if (json_is_object(an))
        json_object_foreach(an, aname, a) {
            if (!json_is_object(a)) continue;
            json_object_foreach(a, key, v) {
                if (!json_is_object(v) || rj_size(v) < (size_t)(min_numbers > 0 ? min_numbers : 1)) continue;
                if (nv == cap) {
                    rj_piece *q = realloc(pc, (cap = cap ? 2 * cap : 16) * sizeof *pc);
                    if (!q) { rc = GQ_ENOMEM; goto out; }
                    pc = q;
                }
                pc[nv++] = (rj_piece){a, v, key, NULL, NULL};
            }
        }
    /* out of the tree (the dumps share nothing), a placeholder in their place */
    for (size_t i = 0; i < nv && !rc; i++) {
        char ph[48];
        snprintf(ph, sizeof ph, "\001gq-split-%zu\001", i);
        json_t *s = json_string(ph);
        pc[i].token = s ? json_dumps(s, JSON_ENCODE_ANY) : NULL;   /* as it appears in the dump */
        json_incref(pc[i].v);
        if (!pc[i].token || json_object_set_new(pc[i].parent, pc[i].key, s)) rc = GQ_ENOMEM;
        else s = NULL;
        json_decref(s);
    }
out:
    *out = pc;
    *nout = nv;
    return rc;
}

/* Each piece's own dump, on every thread (OpenMP; one thread when called
** from inside a parallel region). */
static int rj_dump_pieces(rj_piece *pc, size_t nv)
{
    int bad = 0;
#pragma omp parallel for schedule(dynamic, 1) reduction(|| : bad) if (nv > 1)
    for (size_t i = 0; i < nv; i++)
        if (!(pc[i].text = rj_dump_at_depth(pc[i].v))) bad = 1;
    return bad ? GQ_ENOMEM : GQ_OK;
}

static void rj_pieces_free(rj_piece *pc, size_t nv)
{
    for (size_t i = 0; i < nv; i++) {
        json_decref(pc[i].v);
        free(pc[i].text);
        free(pc[i].token);
    }
    free(pc);
}

/* The dump of root (holding the pieces' placeholders, in their order) with
** each piece's text in its placeholder's place, to path. */
static int rj_write_spliced(json_t *root, const rj_piece *pc, size_t nv, const char *path, gq_error *err)
{
    char *top = json_dumps(root, RJ_FLAGS);
    if (!top) return gq_error_set(err, GQ_ENOMEM, path, 0, NULL, "out of memory writing results.json");
    char tmp[4200];
    int rc, bad = 0;
    FILE *f = gq_io_open_tmp(path, tmp, sizeof tmp, err);
    if (!f) { free(top); return err ? err->code : GQ_EIO; }
    const char *at = top;
    for (size_t i = 0; i < nv && !bad; i++) {
        const char *hit = strstr(at, pc[i].token);
        if (!hit) { bad = 1; break; }
        fwrite(at, 1, (size_t)(hit - at), f);
        fputs(pc[i].text, f);
        at = hit + strlen(pc[i].token);
    }
    fputs(at, f);
    fputc('\n', f);
    if (bad || ferror(f)) {
        gq_io_abort_tmp(f, tmp);
        rc = gq_error_set(err, GQ_EIO, path, 0, NULL, "jansson could not write the document");
    } else {
        rc = gq_io_commit_tmp(f, tmp, path, err);
    }
    free(top);
    return rc;
}

int gq_io_dump_json_split(json_t *root, const char *path, int min_numbers, gq_error *err)
{
    rj_piece *pc = NULL;
    size_t nv = 0;
    int rc = rj_split(json_object_get(root, "analyses"), min_numbers, &pc, &nv);
    if (!rc) rc = rj_dump_pieces(pc, nv);
    if (!rc) rc = rj_write_spliced(root, pc, nv, path, err);
    else rc = gq_error_set(err, GQ_ENOMEM, path, 0, NULL, "out of memory writing results.json");
    rj_pieces_free(pc, nv);
    json_decref(root);
    return rc;
}

int gq_io_dump_json(json_t *root, const char *path, gq_error *err)
{
    char tmp[4200];
    FILE *f = gq_io_open_tmp(path, tmp, sizeof tmp, err);
    if (!f) { json_decref(root); return err ? err->code : GQ_EIO; }
    int bad = json_dumpf(root, f, JSON_INDENT(1) | JSON_REAL_PRECISION(17));
    json_decref(root);
    if (bad) {
        gq_io_abort_tmp(f, tmp);
        return gq_error_set(err, GQ_EIO, path, 0, NULL, "jansson could not write the document");
    }
    fputc('\n', f);
    return gq_io_commit_tmp(f, tmp, path, err);
}
