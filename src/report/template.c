/*
** template.c -- reads the report template (templates/report.tmpl) and fills
** it with the run's data into a gq_doc (report_doc.h) for pdf.c, so that a
** reviewer can change the report's structure and wording without
** recompiling. The syntax is a small Markdown with placeholders; it is
** documented for template writers in templates/README.md:
**
**   # Heading {#anchor}     ## Section      ### Subsection
**   paragraph text with **bold**, *italic*, `mono` and {{placeholders}}
**   - bullet                1. numbered     > note (a shaded remark)
**   | a | b |  table rows (a |---| row after the first makes it a header)
**   %% comment line (not printed)
**   {{if COND}} ... {{else}} ... {{endif}}      on lines of their own
**   {{DIRECTIVE}}                               on a line of its own
**
** Inline placeholders: case.name, case.title, case.dir, case.stages,
** case.planets, run.version, run.commit, run.date, run.host, run.command,
** run.case_dir, run.out_dir, run.only, run.libs, run.total_time,
** summary.verdict, summary.n_checks, summary.n_pass, summary.n_fail,
** summary.n_skip, summary.n_error, summary.n_calibration,
** summary.n_prediction, summary.n_figures, result:KEY (value and unit),
** text:KEY, check:ID (computed vs reference and verdict),
** check:ID:computed|reference|verdict|deviation|source, gaps.source,
** qualification.verdict|n|n_met|n_not_met|n_error (the requirements).
** Block directives: titlepage, endtitlepage, toc, pagebreak, verdict,
** signoff[:ROLE,ROLE,...], table:checks[:ANALYSIS], table:frequencies, table:uncertainty,
** table:results:ANALYSIS, table:value:KEY, table:calibration,
** table:targets, table:analyses, table:provenance, table:inputs,
** table:times, table:figures, tables:ANALYSIS (its small matrices),
** texts:ANALYSIS (its text values), figure:ID, figures:SECTION[:plots|
** :modeshapes], auto:ANALYSIS (checks, figures, results of one analysis),
** sections:other (a section for every analysis the template never names),
** include:gaps (the case's known gaps: CASE/gaps.md, else the section of
** CASE/README.md whose heading names gaps, else templates/gaps.md),
** include:FILE (a file of the template folder), spacer:POINTS.
** Conditions: result:KEY, text:KEY, analysis:NAME, checks:NAME, figure:ID,
** figures:SECTION, calibration, fail, skip, gaps, info; "not COND" negates.
**
** An unknown placeholder, directive or condition, or an unbalanced if, is a
** GQ_EINPUT error naming the template file and line: a typo in a template
** must not silently drop part of a signed report.
*/
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "report_doc.h"
#include "gq_requirements.h"
#include "gq_review.h"
#include "gq_analysis.h"
#include "gq_core.h"


/* ------------------------------------------------------------ context */

#define MAX_COND 32
#define MAX_NAMED 64

typedef struct tctx {
    const gq_report_ctx *x;
    gq_doc *d;
    const char *path;       /* file being read, for messages */
    gq_error *err;
    char named[MAX_NAMED][32];
    int n_named;
    char *placed;           /* per figure */
    int heading_shift;      /* added to heading levels (included files) */
    /* paragraph being collected */
    char *para;
    size_t para_len;
    int para_kind, para_level, para_number, para_line;
    /* table being collected */
    char **trow;            /* rows as raw lines */
    int ntrow, captrow, table_head, table_line;
} tctx;

static int nomem(tctx *t)
{
    return gq_error_set(t->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
}

static int terr(tctx *t, int line, const char *what, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static int terr(tctx *t, int line, const char *what, const char *fmt, ...)
{
    char msg[800];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return gq_error_set(t->err, GQ_EINPUT, t->path, line, what, "%s", msg);
}

static void name_analysis(tctx *t, const char *a)
{
    if (!a || !a[0]) return;
    char n[32];
    gq_sfmt(n, sizeof n, "%s", a);
    char *c = strchr(n, ':');
    if (c) *c = 0;
    for (int i = 0; i < t->n_named; i++) if (strcmp(t->named[i], n) == 0) return;
    if (t->n_named < MAX_NAMED) gq_sfmt(t->named[t->n_named++], 32, "%s", n);
}

static int is_named(const tctx *t, const char *a)
{
    for (int i = 0; i < t->n_named; i++) if (strcmp(t->named[i], a) == 0) return 1;
    return 0;
}

static int has_analysis(const gq_report_ctx *x, const char *a)
{
    size_t L = strlen(a);
    for (int i = 0; x->r && i < x->r->n; i++) {
        const char *k = x->r->v[i].key;
        if (strncmp(k, a, L) == 0 && k[L] == '.' && strcmp(k + L, ".status") != 0) return 1;
    }
    for (int i = 0; x->k && i < x->k->n; i++)
        if (strcmp(x->k->c[i].analysis, a) == 0) return 1;
    return 0;
}

static const gq_check *find_check(const gq_report_ctx *x, const char *id)
{
    for (int i = 0; x->k && i < x->k->n; i++)
        if (strcmp(x->k->c[i].id, id) == 0) return &x->k->c[i];
    return NULL;
}

/* ------------------------------------------------------------ gaps file */

static char *read_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    size_t cap = 8192, n = 0;
    char *b = malloc(cap);
    while (b) {
        if (n + 4096 + 1 > cap) {
            char *nb = realloc(b, cap * 2);
            if (!nb) { free(b); b = NULL; break; }
            b = nb;
            cap *= 2;
        }
        size_t r = fread(b + n, 1, 4096, f);
        n += r;
        if (r < 4096) break;
    }
    fclose(f);
    if (b) b[n] = 0;
    return b;
}

/* The gaps text of the case and where it came from (caller frees). */
static char *gaps_text(const gq_report_ctx *x, char *src, size_t ns)
{
    src[0] = 0;
    char p[2200];
    if (x->c && x->c->dir[0]) {
        gq_sfmt(p, sizeof p, "%s/gaps.md", x->c->dir);
        char *t = read_file(p);
        if (t) { gq_sfmt(src, ns, "%s", p); return t; }
        gq_sfmt(p, sizeof p, "%s/README.md", x->c->dir);
        t = read_file(p);
        if (t) {
            /* the section whose heading mentions gaps */
            char *s = t;
            int level = 0;
            char *start = NULL;
            for (char *l = s; l && *l;) {
                char *e = strchr(l, '\n');
                if (*l == '#') {
                    int lv = 0;
                    while (l[lv] == '#') lv++;
                    if (start && lv <= level) { *l = 0; break; }
                    if (!start) {
                        char h[256];
                        gq_sfmt(h, sizeof h, "%.*s", e ? (int)(e - l) : (int)strlen(l), l);
                        for (char *c = h; *c; c++) *c = (char)tolower((unsigned char)*c);
                        if (strstr(h, "gap")) { start = e ? e + 1 : l + strlen(l); level = lv; }
                    }
                }
                l = e ? e + 1 : NULL;
            }
            if (start) {
                char *o = strdup(start);
                free(t);
                gq_sfmt(src, ns, "%s (section on gaps)", p);
                return o;
            }
            free(t);
        }
    }
    if (x->template_dir) {
        gq_sfmt(p, sizeof p, "%s/gaps.md", x->template_dir);
        char *t = read_file(p);
        if (t) { gq_sfmt(src, ns, "%s", p); return t; }
    }
    return NULL;
}

/* ------------------------------------------------------------ inline values */

static const char *overall(const gq_report_ctx *x)
{
    return gq_check_overall_verdict(x->k);
}

/* Value of an inline placeholder into out (plain text, not escaped).
** Returns 0, or -1 when the name is unknown. */
static int inline_value(tctx *t, const char *name, char *out, size_t n)
{
    const gq_report_ctx *x = t->x;
    const gq_run_info *in = x->info;
    const gq_checks *k = x->k;
    out[0] = 0;
    if (strncmp(name, "case.", 5) == 0) {
        const gq_case *c = x->c;
        const char *f = name + 5;
        if (!c) { gq_sfmt(out, n, "n/a"); return strstr("name title dir stages planets", f) ? 0 : -1; }
        if (!strcmp(f, "name")) gq_sfmt(out, n, "%s", c->name);
        else if (!strcmp(f, "title")) gq_sfmt(out, n, "%s", c->title[0] ? c->title : c->name);
        else if (!strcmp(f, "dir")) gq_sfmt(out, n, "%s", c->dir);
        else if (!strcmp(f, "stages")) gq_sfmt(out, n, "%d", c->n_stages);
        else if (!strcmp(f, "planets")) {
            size_t L = 0;
            for (int j = 0; j < c->n_stages && L + 8 < n; j++) {
                int w = snprintf(out + L, n - L, "%s%d", j ? " + " : "", c->stage[j].n_planets);
                if (w < 0) break;
                L += (size_t)w;
            }
        } else return -1;
        return 0;
    }
    if (strncmp(name, "run.", 4) == 0) {
        const char *f = name + 4;
        static const char *const known[] = {"version", "commit", "date", "host", "command", "case_dir",
                                            "out_dir", "only", "libs", "total_time", "package_digest",
                                            "document_id", NULL};
        int ok = 0;
        for (int i = 0; known[i]; i++) if (!strcmp(f, known[i])) ok = 1;
        if (!ok) return -1;
        if (!in) { gq_sfmt(out, n, "%s", !strcmp(f, "version") ? GQ_VERSION : "n/a"); return 0; }
        if (!strcmp(f, "version")) gq_sfmt(out, n, "%s", in->version);
        else if (!strcmp(f, "commit")) gq_sfmt(out, n, "%s", in->git_commit);
        else if (!strcmp(f, "date")) gq_sfmt(out, n, "%s", in->date_utc);
        else if (!strcmp(f, "host")) gq_sfmt(out, n, "%s", in->host);
        else if (!strcmp(f, "command")) gq_sfmt(out, n, "%s", in->command_line);
        else if (!strcmp(f, "case_dir")) gq_sfmt(out, n, "%s", in->case_dir);
        else if (!strcmp(f, "out_dir")) gq_sfmt(out, n, "%s", in->out_dir);
        else if (!strcmp(f, "only")) gq_sfmt(out, n, "%s", in->only[0] ? in->only : "all");
        else if (!strcmp(f, "libs")) gq_sfmt(out, n, "%s", in->lib_versions);
        else if (!strcmp(f, "package_digest")) gq_sfmt(out, n, "%s", in->package_digest[0] ? in->package_digest : "n/a");
        else if (!strcmp(f, "document_id")) gq_sfmt(out, n, "%s", in->document_id[0] ? in->document_id : "n/a");
        else gq_sfmt(out, n, "%.2f s", in->total_time_s);
        return 0;
    }
    if (strncmp(name, "summary.", 8) == 0) {
        const char *f = name + 8;
        /* n_<role>, n_<role>_pass, n_<role>_fail (fail counts errors too) */
        for (int role = 0; role < GQ_N_ROLES; role++) {
            const char *rn = gq_check_role_name(role);
            size_t L = strlen(rn);
            if (strncmp(f, "n_", 2) || strncmp(f + 2, rn, L)) continue;
            const char *suf = f + 2 + L;
            int which = !*suf ? 0 : !strcmp(suf, "_pass") ? 1 : !strcmp(suf, "_fail") ? 2 : -1;
            if (which < 0) continue;
            int cnt = 0;
            for (int i = 0; k && i < k->n; i++) {
                const gq_check *c = &k->c[i];
                if (c->role != role) continue;
                cnt += which == 0 || (which == 1 && c->verdict == GQ_VERDICT_PASS)
                       || (which == 2 && (c->verdict == GQ_VERDICT_FAIL || c->verdict == GQ_VERDICT_ERROR));
            }
            gq_sfmt(out, n, "%d", cnt);
            return 0;
        }
        const gq_review *rv = k ? k->review : NULL;
        int nref = 0, nmod = 0;
        for (int a = 0; rv && a < rv->n_findings; a++)
            if (rv->f[a].n_failed) { nref += rv->f[a].about_reference; nmod += !rv->f[a].about_reference; }
        if (!strcmp(f, "verdict")) gq_sfmt(out, n, "%s", overall(x));
        else if (!strcmp(f, "n_checks")) gq_sfmt(out, n, "%d", k ? k->n : 0);
        else if (!strcmp(f, "n_pass")) gq_sfmt(out, n, "%d", k ? k->n_pass : 0);
        else if (!strcmp(f, "n_fail")) gq_sfmt(out, n, "%d", k ? k->n_fail : 0);
        else if (!strcmp(f, "n_skip")) gq_sfmt(out, n, "%d", k ? k->n_skip : 0);
        else if (!strcmp(f, "n_error")) gq_sfmt(out, n, "%d", k ? k->n_error : 0);
        else if (!strcmp(f, "n_findings_open")) gq_sfmt(out, n, "%d", rv ? rv->n_open : 0);
        else if (!strcmp(f, "n_findings_reference")) gq_sfmt(out, n, "%d", nref);
        else if (!strcmp(f, "n_findings_model")) gq_sfmt(out, n, "%d", nmod);
        else if (!strcmp(f, "n_unexplained")) gq_sfmt(out, n, "%d", rv ? rv->n_unexplained : (k ? k->n_fail + k->n_error : 0));
        else if (!strcmp(f, "n_figures")) gq_sfmt(out, n, "%d", x->figs ? x->figs->n : 0);
        else return -1;
        return 0;
    }
    if (strncmp(name, "result:", 7) == 0) {
        const gq_value *v = gq_results_get(x->r, name + 7);
        if (!v || !v->data) gq_sfmt(out, n, "n/a");
        else gq_fmt_number(v->data[0], v->unit, out, n);
        return 0;
    }
    if (strncmp(name, "qualification.", 14) == 0) {
        const gq_req_results *q = x->req;
        const char *f = name + 14;
        if (!strcmp(f, "verdict")) gq_sfmt(out, n, "%s", gq_req_verdict(q));
        else if (!strcmp(f, "n")) gq_sfmt(out, n, "%d", q ? q->n : 0);
        else if (!strcmp(f, "n_met")) gq_sfmt(out, n, "%d", q ? q->n_met : 0);
        else if (!strcmp(f, "n_not_met")) gq_sfmt(out, n, "%d", q ? q->n_not_met : 0);
        else if (!strcmp(f, "n_error")) gq_sfmt(out, n, "%d", q ? q->n_error : 0);
        else return -1;
        return 0;
    }
    if (strncmp(name, "text:", 5) == 0) {
        const gq_value *v = gq_results_get(x->r, name + 5);
        gq_sfmt(out, n, "%s", v && v->text ? v->text : "n/a");
        return 0;
    }
    if (strncmp(name, "check:", 6) == 0) {
        char id[GQ_KEY_LEN + 32];
        gq_sfmt(id, sizeof id, "%s", name + 6);
        char *field = strrchr(id, ':');
        if (field) *field++ = 0;
        const gq_check *c = find_check(x, id);
        if (!c) { gq_sfmt(out, n, "n/a (no check %s)", id); return 0; }
        char a[64], b[64], d[64];
        gq_fmt_number(c->computed, c->unit, a, sizeof a);
        gq_fmt_number(c->reference, c->unit, b, sizeof b);
        gq_fmt_deviation(c, d, sizeof d);
        if (!field) gq_sfmt(out, n, "%s against %s (%s, %s)", a, b, d, gq_verdict_name(c->verdict));
        else if (!strcmp(field, "computed")) gq_sfmt(out, n, "%s", a);
        else if (!strcmp(field, "reference")) gq_sfmt(out, n, "%s", b);
        else if (!strcmp(field, "deviation")) gq_sfmt(out, n, "%s", d);
        else if (!strcmp(field, "verdict")) gq_sfmt(out, n, "%s", gq_verdict_name(c->verdict));
        else if (!strcmp(field, "source")) gq_sfmt(out, n, "%s", c->source);
        else return -1;
        return 0;
    }
    if (!strcmp(name, "gaps.source")) {
        char src[1200];
        char *g = gaps_text(x, src, sizeof src);
        free(g);
        gq_sfmt(out, n, "%s", src[0] ? src : "none found");
        return 0;
    }
    return -1;
}

/* Replace the inline placeholders of line into a new string. */
static int fill_inline(tctx *t, const char *line, int lineno, char **out)
{
    size_t cap = strlen(line) + 256, n = 0;
    char *o = malloc(cap);
    if (!o) return nomem(t);
    for (const char *p = line; *p;) {
        const char *a = strstr(p, "{{");
        size_t lit = a ? (size_t)(a - p) : strlen(p);
        const char *val = NULL;
        char buf[4096], *esc = NULL;
        const char *b = NULL;
        if (a) {
            b = strstr(a + 2, "}}");
            if (!b) { free(o); return terr(t, lineno, NULL, "unclosed placeholder \"%.40s\"", a); }
            char name[512];
            gq_sfmt(name, sizeof name, "%.*s", (int)(b - a - 2), a + 2);
            char *s = name;
            while (*s == ' ') s++;
            for (char *e = s + strlen(s); e > s && e[-1] == ' ';) *--e = 0;
            if (inline_value(t, s, buf, sizeof buf)) {
                free(o);
                return terr(t, lineno, s, "unknown placeholder {{%s}}", s);
            }
            esc = gq_doc_escape(buf);
            if (!esc) { free(o); return nomem(t); }
            val = esc;
        }
        size_t need = n + lit + (val ? strlen(val) : 0) + 1;
        if (need > cap) {
            cap = need * 2;
            char *no = realloc(o, cap);
            if (!no) { free(o); free(esc); return nomem(t); }
            o = no;
        }
        memcpy(o + n, p, lit);
        n += lit;
        if (val) { memcpy(o + n, val, strlen(val)); n += strlen(val); }
        free(esc);
        if (!a) break;
        p = b + 2;
    }
    o[n] = 0;
    *out = o;
    return GQ_OK;
}

/* ------------------------------------------------------------ paragraphs */

static int flush_para(tctx *t)
{
    if (!t->para) return GQ_OK;
    gq_doc_block *b = gq_doc_add(t->d, t->para_kind, t->para);
    free(t->para);
    t->para = NULL;
    t->para_len = 0;
    if (!b) return nomem(t);
    b->level = t->para_level;
    b->number = t->para_number;
    b->src_line = t->para_line;
    return GQ_OK;
}

static int para_append(tctx *t, int kind, int level, int number, const char *text, int line)
{
    if (t->para && (t->para_kind != kind || kind == GQ_B_BULLET || kind == GQ_B_NUMBERED)) {
        int rc = flush_para(t);
        if (rc) return rc;
    }
    size_t L = strlen(text);
    if (!t->para) {
        t->para = malloc(L + 1);
        if (!t->para) return nomem(t);
        memcpy(t->para, text, L + 1);
        t->para_len = L;
        t->para_kind = kind;
        t->para_level = level;
        t->para_number = number;
        t->para_line = line;
        return GQ_OK;
    }
    char *np = realloc(t->para, t->para_len + L + 2);
    if (!np) return nomem(t);
    t->para = np;
    t->para[t->para_len++] = ' ';
    memcpy(t->para + t->para_len, text, L + 1);
    t->para_len += L;
    return GQ_OK;
}

/* Continuation of the last bullet (an indented line after it). */
static int bullet_continue(tctx *t, const char *text)
{
    size_t L = strlen(text);
    char *np = realloc(t->para, t->para_len + L + 2);
    if (!np) return nomem(t);
    t->para = np;
    t->para[t->para_len++] = ' ';
    memcpy(t->para + t->para_len, text, L + 1);
    t->para_len += L;
    return GQ_OK;
}

/* ------------------------------------------------------------ markdown tables */

static void strip_markup(char *s)
{
    char *w = s;
    for (char *r = s; *r; r++) {
        if (*r == '\\' && r[1]) { *w++ = *++r; continue; }
        if (*r == '*' || *r == '`') continue;
        *w++ = *r;
    }
    *w = 0;
}

static int split_row(const char *line, char cells[][512], int max)
{
    int n = 0;
    const char *p = strchr(line, '|');
    if (!p) return 0;
    p++;
    while (*p && n < max) {
        const char *e = p;
        while (*e && !(*e == '|' && (e == p || e[-1] != '\\'))) e++;
        if (!*e) {
            /* trailing text without a closing bar */
            const char *s = p;
            while (*s == ' ' || *s == '\t') s++;
            if (*s && *s != '\n') { gq_sfmt(cells[n], 512, "%s", s); n++; }
            break;
        }
        const char *a = p, *b = e;
        while (a < b && (*a == ' ' || *a == '\t')) a++;
        while (b > a && (b[-1] == ' ' || b[-1] == '\t')) b--;
        gq_sfmt(cells[n], 512, "%.*s", (int)(b - a), a);
        strip_markup(cells[n]);
        n++;
        p = e + 1;
    }
    return n;
}

static int is_sep_row(const char *line)
{
    int dash = 0;
    for (const char *p = line; *p; p++) {
        if (*p == '-') dash = 1;
        else if (*p != '|' && *p != ':' && *p != ' ' && *p != '\t') return 0;
    }
    return dash;
}

static int flush_table(tctx *t)
{
    if (t->ntrow == 0) return GQ_OK;
    static char cells[24][512];
    int ncol = 0, nrows = 0;
    for (int r = 0; r < t->ntrow; r++) {
        if (r == 1 && is_sep_row(t->trow[r])) continue;
        int c = split_row(t->trow[r], cells, 24);
        if (c > ncol) ncol = c;
        nrows++;
    }
    int head = t->ntrow > 1 && is_sep_row(t->trow[1]);
    int drop = 0;   /* a header of empty cells is no header */
    if (head) {
        int c = split_row(t->trow[0], cells, 24), empty = 1;
        for (int q = 0; q < c; q++) if (cells[q][0]) empty = 0;
        if (empty) { drop = 1; head = 0; nrows--; }
    }
    gq_doc_table *tb = ncol ? gq_doc_table_alloc(nrows, ncol, head) : NULL;
    int rc = GQ_OK;
    if (ncol && !tb) rc = nomem(t);
    for (int r = 0, row = 0; tb && r < t->ntrow; r++) {
        if (r == 1 && (head || drop)) continue;
        if (r == 0 && drop) continue;
        int c = split_row(t->trow[r], cells, 24);
        for (int q = 0; q < c; q++)
            if (gq_doc_table_set(tb, row, q, cells[q], row < head ? GQ_CS_BOLD : 0)) rc = nomem(t);
        row++;
    }
    for (int r = 0; r < t->ntrow; r++) free(t->trow[r]);
    t->ntrow = 0;
    if (tb) {
        for (int q = 0; q < tb->ncol; q++) tb->weight[q] = 1.0;
        gq_doc_block *b = gq_doc_add(t->d, GQ_B_TABLE, NULL);
        if (!b) { gq_doc_table_free(tb); return nomem(t); }
        b->tab = tb;
        b->src_line = t->table_line;
    }
    return rc;
}

static int table_append(tctx *t, const char *line, int lineno)
{
    if (t->ntrow == t->captrow) {
        int nc = t->captrow ? 2 * t->captrow : 16;
        char **nr = realloc(t->trow, (size_t)nc * sizeof *nr);
        if (!nr) return nomem(t);
        t->trow = nr;
        t->captrow = nc;
    }
    if (t->ntrow == 0) t->table_line = lineno;
    t->trow[t->ntrow] = strdup(line);
    if (!t->trow[t->ntrow]) return nomem(t);
    t->ntrow++;
    return GQ_OK;
}

static int flush_all(tctx *t)
{
    int rc = flush_para(t);
    if (!rc) rc = flush_table(t);
    return rc;
}

/* ------------------------------------------------------------ directives */

static int add_table(tctx *t, gq_doc_table *tb, int enomem, const char *caption, int line)
{
    if (!tb) return enomem ? nomem(t) : GQ_OK;
    if (caption && caption[0] && !tb->caption[0]) gq_sfmt(tb->caption, sizeof tb->caption, "%s", caption);
    gq_doc_block *b = gq_doc_add(t->d, GQ_B_TABLE, NULL);
    if (!b) { gq_doc_table_free(tb); return nomem(t); }
    b->tab = tb;
    b->src_line = line;
    return GQ_OK;
}

static int add_fig(tctx *t, int i, int line)
{
    if (!t->x->figs || i < 0 || i >= t->x->figs->n || t->placed[i]) return GQ_OK;
    gq_doc_block *b = gq_doc_add(t->d, GQ_B_FIGURE, NULL);
    if (!b) return nomem(t);
    b->fig = &t->x->figs->f[i];
    b->src_line = line;
    t->placed[i] = 1;
    return GQ_OK;
}

static int add_figures(tctx *t, const char *section, int line)
{
    char sec[64], filt[32] = "";
    gq_sfmt(sec, sizeof sec, "%s", section);
    char *c = strchr(sec, ':');
    if (c) { *c = 0; gq_sfmt(filt, sizeof filt, "%s", c + 1); }
    for (int i = 0; t->x->figs && i < t->x->figs->n; i++) {
        const gq_figure *f = &t->x->figs->f[i];
        if (strcmp(f->section, sec) != 0) continue;
        if (!strcmp(filt, "plots") && f->kind != GQ_FIG_PLOT) continue;
        if (!strcmp(filt, "modeshapes") && f->kind != GQ_FIG_MODESHAPE) continue;
        int rc = add_fig(t, i, line);
        if (rc) return rc;
    }
    return GQ_OK;
}

static int add_para(tctx *t, int kind, const char *text, int line)
{
    gq_doc_block *b = gq_doc_add(t->d, kind, text);
    if (!b) return nomem(t);
    b->src_line = line;
    return GQ_OK;
}

/* Text values of an analysis (except status and the listings others show). */
static int add_texts(tctx *t, const char *a, int line)
{
    size_t L = strlen(a);
    for (int i = 0; t->x->r && i < t->x->r->n; i++) {
        const gq_value *v = &t->x->r->v[i];
        if (!v->text || strncmp(v->key, a, L) || v->key[L] != '.') continue;
        if (!strcmp(v->key + L, ".status")) continue;
        char *e = gq_doc_escape(v->text);
        if (!e) return nomem(t);
        size_t n = strlen(e) + strlen(v->key) + 16;
        char *s = malloc(n);
        if (!s) { free(e); return nomem(t); }
        for (char *q = e; *q; q++) if (*q == '\n') *q = ';';
        gq_sfmt(s, n, "`%s`: %s", v->key + L + 1, e);
        free(e);
        int rc = add_para(t, GQ_B_BULLET, s, line);
        free(s);
        if (rc) return rc;
    }
    return GQ_OK;
}

static int add_small_tables(tctx *t, const char *a, int line)
{
    size_t L = strlen(a);
    for (int i = 0; t->x->r && i < t->x->r->n; i++) {
        const gq_value *v = &t->x->r->v[i];
        if (strncmp(v->key, a, L) || v->key[L] != '.' || !gq_table_value_is_small(v)) continue;
        if (!strcmp(v->key, "calibration.parameters")) continue;  /* its own table */
        int en = 0;
        gq_doc_table *tb = gq_table_value(t->x, v->key, &en);
        int rc = add_table(t, tb, en, NULL, line);
        if (rc) return rc;
    }
    return GQ_OK;
}

/* Checks, figures, results, small tables and texts of one analysis. */
static int add_auto(tctx *t, const char *a, int line)
{
    int en = 0, rc;
    char cap[200];
    gq_doc_table *tb = gq_table_checks(t->x, a, &en);
    gq_sfmt(cap, sizeof cap, "Checks of analysis %s.", a);
    if ((rc = add_table(t, tb, en, cap, line))) return rc;
    if ((rc = add_figures(t, a, line))) return rc;
    tb = gq_table_results(t->x, a, &en);
    gq_sfmt(cap, sizeof cap, "Scalar results of analysis %s.", a);
    if ((rc = add_table(t, tb, en, cap, line))) return rc;
    if ((rc = add_small_tables(t, a, line))) return rc;
    return add_texts(t, a, line);
}

static int process_text(tctx *t, const char *text, int top);

static int directive(tctx *t, const char *dir, int line)
{
    const gq_report_ctx *x = t->x;
    int rc = flush_all(t);
    if (rc) return rc;
    int en = 0;
    if (!strcmp(dir, "titlepage")) return add_para(t, GQ_B_TITLE_BEGIN, NULL, line);
    if (!strcmp(dir, "endtitlepage")) return add_para(t, GQ_B_TITLE_END, NULL, line);
    if (!strcmp(dir, "toc")) return add_para(t, GQ_B_TOC, NULL, line);
    if (!strcmp(dir, "pagebreak")) return add_para(t, GQ_B_PAGEBREAK, NULL, line);
    if (!strcmp(dir, "baseline"))  /* run --baseline: the comparison chapter (diff_pdf.c) */
        return x->baseline ? gq_doc_add_diff(t->d, x->baseline, x->baseline_meta, NULL, 1, t->err) : GQ_OK;
    if (!strcmp(dir, "qualification")) {   /* the requirements' verdict box (level 1) */
        char counts[256];
        const gq_req_results *q = x->req;
        const char *v = gq_req_verdict(q);
        if (q && q->n)
            gq_sfmt(counts, sizeof counts, "%d requirements: %d met, %d not met, %d not evaluable, %d skipped",
                    q->n, q->n_met, q->n_not_met, q->n_error, q->n_skip);
        else
            gq_sfmt(counts, sizeof counts, "the case states no requirements: this report verifies a model, it qualifies no hardware");
        if ((rc = add_para(t, GQ_B_VERDICT, !strcmp(v, "ALL REQUIREMENTS MET") ? "MET" :
                                            !strcmp(v, "NO REQUIREMENTS") ? "NONE" : "NOT MET", line))) return rc;
        gq_doc_block *b = &t->d->b[t->d->n - 1];
        b->level = 1;
        b->aux = strdup(counts);
        return b->aux ? GQ_OK : nomem(t);
    }
    if (!strcmp(dir, "compliance")) {      /* the compliance matrix and its details */
        if (!x->req || x->req->n == 0)
            return add_para(t, GQ_B_NOTE, "This case states no requirements (no requirements.ini): the report "
                                          "verifies the model against reference values and qualifies nothing.", line);
        if ((rc = add_table(t, gq_table_compliance(x, &en), en,
                            "Compliance matrix: every requirement, the analysis that shows it, the computed value "
                            "under the specified environment, the limit, the factor of safety (FoS), the margin of "
                            "safety (MoS) and the verdict.", line))) return rc;
        return add_table(t, gq_table_compliance_details(x, &en), en,
                         "Requirements: the quantity and the element that governs, where each factor of safety "
                         "comes from, notes.", line);
    }
    if (!strcmp(dir, "findings")) return gq_doc_add_findings(t->d, x->k, 2 + t->heading_shift, t->err);
    if (!strcmp(dir, "verdict")) {
        char counts[256];
        const gq_checks *k = x->k;
        gq_sfmt(counts, sizeof counts, "%d checks: %d pass, %d fail, %d error, %d skipped", k ? k->n : 0,
             k ? k->n_pass : 0, k ? k->n_fail : 0, k ? k->n_error : 0, k ? k->n_skip : 0);
        if ((rc = add_para(t, GQ_B_VERDICT, overall(x), line))) return rc;
        gq_doc_block *b = &t->d->b[t->d->n - 1];
        b->aux = strdup(counts);
        return b->aux ? GQ_OK : nomem(t);
    }
    if (!strncmp(dir, "signoff", 7)) {
        const char *roles = dir[7] == ':' ? dir + 8 : "Prepared by,Reviewed by,Approved by";
        return add_para(t, GQ_B_SIGNOFF, roles, line);
    }
    if (!strncmp(dir, "spacer:", 7)) {
        if ((rc = add_para(t, GQ_B_SPACER, NULL, line))) return rc;
        t->d->b[t->d->n - 1].number = atoi(dir + 7);
        return GQ_OK;
    }
    if (!strncmp(dir, "figure:", 7)) {
        for (int i = 0; x->figs && i < x->figs->n; i++)
            if (!strcmp(x->figs->f[i].id, dir + 7)) return add_fig(t, i, line);
        return GQ_OK;   /* absent figure: the analysis did not run */
    }
    if (!strncmp(dir, "figures:", 8)) return add_figures(t, dir + 8, line);
    if (!strncmp(dir, "auto:", 5)) return add_auto(t, dir + 5, line);
    if (!strncmp(dir, "texts:", 6)) return add_texts(t, dir + 6, line);
    if (!strncmp(dir, "tables:", 7)) return add_small_tables(t, dir + 7, line);
    if (!strncmp(dir, "table:", 6)) {
        const char *tn = dir + 6;
        char cap[300];
        if (!strcmp(tn, "checks")) return add_table(t, gq_table_checks(x, NULL, &en), en, "Every check of this run.", line);
        if (!strncmp(tn, "checks:", 7)) {
            gq_sfmt(cap, sizeof cap, "Checks of analysis %s.", tn + 7);
            return add_table(t, gq_table_checks(x, tn + 7, &en), en, cap, line);
        }
        if (!strcmp(tn, "uncertainty"))
            return add_table(t, gq_table_uncertainty(x, &en), en,
                             "Validation uncertainty of every independent prediction (ASME V&V 20-2009): the "
                             "comparison error E, each component of u_val with where it came from, and |E| / u_val. "
                             "A dagger: a component is missing and u_val is a lower bound.", line);
        if (!strcmp(tn, "frequencies"))
            return add_table(t, gq_table_frequencies(x, &en), en,
                             "Natural frequencies: reference, computed, deviation, multiplicity, mode type "
                             "(Lin & Parker classification), dominant stage and verdict of each mode.", line);
        if (!strncmp(tn, "results:", 8)) {
            gq_sfmt(cap, sizeof cap, "Scalar results of analysis %s.", tn + 8);
            return add_table(t, gq_table_results(x, tn + 8, &en), en, cap, line);
        }
        if (!strncmp(tn, "value:", 6)) return add_table(t, gq_table_value(x, tn + 6, &en), en, NULL, line);
        if (!strcmp(tn, "calibration"))
            return add_table(t, gq_table_calibration(x, &en), en,
                             "Calibrated parameters: prior (physical estimate), calibrated value, ratio, "
                             "prior-normalised shift z and physical bounds.", line);
        if (!strcmp(tn, "targets"))
            return add_table(t, gq_table_targets(x, &en), en,
                             "Reference values used as calibration targets (role = calibration): their "
                             "agreement is arranged by the calibration and is not independent evidence.", line);
        if (!strcmp(tn, "analyses"))
            return add_table(t, gq_table_analyses(x, &en), en, "Analyses of this run, their status and checks.", line);
        if (!strcmp(tn, "provenance")) return add_table(t, gq_table_provenance(x, &en), en, "Provenance of this run.", line);
        if (!strcmp(tn, "inputs"))
            return add_table(t, gq_table_inputs(x, &en), en, "Input files and their SHA-256 digests.", line);
        if (!strcmp(tn, "traceability"))
            return add_table(t, gq_table_traceability(x, &en), en,
                             "Traceability: each item of the reference study, the checks that cover it, the gap "
                             "that limits it and its verdict in this run.", line);
        if (!strcmp(tn, "dispositions"))
            return add_table(t, gq_table_dispositions(x, &en), en,
                             "Disposition of each open finding (to be filled in by the reviewer).", line);
        if (!strcmp(tn, "times")) return add_table(t, gq_table_times(x, &en), en, "Wall time of each stage of the run.", line);
        if (!strcmp(tn, "figures"))
            return add_table(t, gq_table_figures(x, &en), en, "Figure files of the evidence package (OUT/figures).", line);
        return terr(t, line, dir, "unknown table {{%s}}", dir);
    }
    if (!strcmp(dir, "sections:other")) {
        /* analyses the template never names, in the order they ran */
        for (int i = 0; x->r && i < x->r->n; i++) {
            const char *k = x->r->v[i].key, *d = strchr(k, '.');
            if (!d) continue;
            char a[64];
            gq_sfmt(a, sizeof a, "%.*s", (int)(d - k), k);
            if (is_named(t, a) || !has_analysis(x, a)) continue;
            name_analysis(t, a);
            const gq_analysis *an = gq_analysis_find(a);
            char h[300];
            gq_sfmt(h, sizeof h, "%s", an && an->title ? an->title : a);
            char *e = gq_doc_escape(h);
            if (!e) return nomem(t);
            rc = add_para(t, GQ_B_HEADING, e, line);
            free(e);
            if (rc) return rc;
            t->d->b[t->d->n - 1].level = 1;
            gq_sfmt(h, sizeof h, "Results of analysis `%s`. The report template has no section of its own "
                 "for this analysis yet; its checks, figures and results follow as computed.", a);
            if ((rc = add_para(t, GQ_B_PARA, h, line))) return rc;
            if ((rc = add_auto(t, a, line))) return rc;
        }
        return GQ_OK;
    }
    if (!strncmp(dir, "include:", 8)) {
        const char *what = dir + 8;
        char src[1200] = "", *text = NULL;
        if (!strcmp(what, "gaps")) text = gaps_text(x, src, sizeof src);
        else {
            if (strstr(what, "..") || what[0] == '/') return terr(t, line, dir, "include: a file of the template folder only");
            char p[1200];
            gq_sfmt(p, sizeof p, "%s/%s", x->template_dir ? x->template_dir : ".", what);
            text = read_file(p);
            if (!text) return terr(t, line, dir, "cannot read %s", p);
            gq_sfmt(src, sizeof src, "%s", p);
        }
        if (!text) return add_para(t, GQ_B_NOTE, "No statement of the paper's gaps was found (neither "
                                                 "CASE/gaps.md, nor a gaps section in CASE/README.md, nor templates/gaps.md).", line);
        const char *save = t->path;
        int shift = t->heading_shift;
        char path[1200];
        gq_sfmt(path, sizeof path, "%s", src);
        t->path = path;
        t->heading_shift = 1;
        rc = process_text(t, text, 0);
        if (!rc) rc = flush_all(t);
        t->path = save;
        t->heading_shift = shift;
        if (!rc && !strcmp(what, "gaps")) {
            char *e = gq_doc_escape(src);
            size_t n = (e ? strlen(e) : 0) + 64;
            char *s = malloc(n);
            if (e && s) {
                gq_sfmt(s, n, "*Source of this chapter's statement of gaps: %s.*", e);
                rc = add_para(t, GQ_B_SPACER, NULL, line);
                if (!rc) { t->d->b[t->d->n - 1].number = 6; rc = add_para(t, GQ_B_PARA, s, line); }
            } else rc = nomem(t);
            free(e);
            free(s);
        }
        free(text);
        return rc;
    }
    return terr(t, line, dir, "unknown directive {{%s}}", dir);
}

static int condition(tctx *t, const char *cond, int line, int *val)
{
    const gq_report_ctx *x = t->x;
    int neg = 0;
    while (!strncmp(cond, "not ", 4)) { neg = !neg; cond += 4; while (*cond == ' ') cond++; }
    int v;
    if (!strncmp(cond, "result:", 7)) v = gq_results_get(x->r, cond + 7) != NULL;
    else if (!strncmp(cond, "text:", 5)) {
        const gq_value *q = gq_results_get(x->r, cond + 5);
        v = q && q->text && q->text[0];
    } else if (!strncmp(cond, "analysis:", 9)) { name_analysis(t, cond + 9); v = has_analysis(x, cond + 9); }
    else if (!strncmp(cond, "checks:", 7)) {
        name_analysis(t, cond + 7);
        v = 0;
        for (int i = 0; x->k && i < x->k->n; i++) if (!strcmp(x->k->c[i].analysis, cond + 7)) v = 1;
    } else if (!strncmp(cond, "figure:", 7)) v = gq_figures_find(x->figs, cond + 7) != NULL;
    else if (!strncmp(cond, "figures:", 8)) {
        v = 0;
        for (int i = 0; x->figs && i < x->figs->n; i++) if (!strcmp(x->figs->f[i].section, cond + 8)) v = 1;
    } else if (!strcmp(cond, "calibration")) {
        v = gq_results_get(x->r, "calibration.parameters") != NULL;
        for (int i = 0; x->k && i < x->k->n; i++) if (x->k->c[i].role == GQ_ROLE_CALIBRATION) v = 1;
    } else if (!strcmp(cond, "fail")) v = x->k && (x->k->n_fail + x->k->n_error) > 0;
    else if (!strcmp(cond, "requirements")) v = x->req && x->req->n > 0;
    else if (!strcmp(cond, "requirements_not_met")) v = x->req && (x->req->n_not_met + x->req->n_error) > 0;
    else if (!strcmp(cond, "skip")) v = x->k && x->k->n_skip > 0;
    else if (!strcmp(cond, "findings")) v = x->k && x->k->review && x->k->review->n_findings > 0;
    else if (!strcmp(cond, "unexplained"))
        v = x->k && (x->k->review ? x->k->review->n_unexplained > 0 : x->k->n_fail + x->k->n_error > 0);
    else if (!strcmp(cond, "traceability")) v = x->k && x->k->review && x->k->review->n_items > 0;
    else if (!strcmp(cond, "info")) v = x->info != NULL;
    else if (!strcmp(cond, "baseline")) v = x->baseline != NULL;
    else if (!strcmp(cond, "gaps")) {
        char src[1200];
        char *g = gaps_text(x, src, sizeof src);
        v = g != NULL;
        free(g);
    } else return terr(t, line, cond, "unknown condition {{if %s}}", cond);
    *val = neg ? !v : v;
    return GQ_OK;
}

/* Record the analyses a template names anywhere (also in branches not taken). */
static void prescan(tctx *t, const char *text)
{
    static const char *const pre[] = {"analysis:", "checks:", "figures:", "table:checks:", "table:results:",
                                      "tables:", "texts:", "auto:", NULL};
    for (const char *p = strstr(text, "{{"); p; p = strstr(p + 2, "{{")) {
        const char *q = p + 2;
        while (*q == ' ') q++;
        if (!strncmp(q, "if ", 3)) { q += 3; while (*q == ' ') q++; }
        while (!strncmp(q, "not ", 4)) q += 4;
        if (!strncmp(q, "calibration", 11) || !strncmp(q, "table:calibration", 17) || !strncmp(q, "table:targets", 13))
            name_analysis(t, "calibration");
        if (!strncmp(q, "text:", 5) || !strncmp(q, "result:", 7) || !strncmp(q, "table:value:", 12)) {
            /* a results key names its analysis: "text:calibration.calibrate_status" */
            const char *k = strchr(q, ':') + 1;
            if (!strncmp(q, "table:value:", 12)) k = q + 12;
            char a[40];
            size_t n = 0;
            for (; k[n] && k[n] != '.' && k[n] != '}' && n + 1 < sizeof a; n++) a[n] = k[n];
            a[n] = 0;
            if (k[n] == '.') name_analysis(t, a);
        }
        for (int i = 0; pre[i]; i++) {
            size_t L = strlen(pre[i]);
            if (strncmp(q, pre[i], L)) continue;
            char a[40];
            size_t k = 0;
            for (const char *s = q + L; *s && *s != '}' && *s != ':' && *s != ' ' && k + 1 < sizeof a; s++) a[k++] = *s;
            a[k] = 0;
            name_analysis(t, a);
        }
    }
}

/* ------------------------------------------------------------ the line loop */

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t') s++;
    char *e = s + strlen(s);
    while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r' || e[-1] == '\n')) *--e = 0;
    return s;
}

/* A line that is one {{...}} and nothing else: its content, else NULL. */
static int whole_directive(const char *s, char *out, size_t n)
{
    size_t L = strlen(s);
    if (L < 5 || strncmp(s, "{{", 2) || strcmp(s + L - 2, "}}")) return 0;
    if (strstr(s + 2, "{{") && strstr(s + 2, "{{") < s + L - 2) return 0;
    gq_sfmt(out, n, "%.*s", (int)(L - 4), s + 2);
    char *t = out;
    while (*t == ' ') memmove(t, t + 1, strlen(t));
    for (char *e = out + strlen(out); e > out && e[-1] == ' ';) *--e = 0;
    return 1;
}

static int is_block_directive(const char *d)
{
    static const char *const names[] = {"titlepage", "endtitlepage", "toc", "pagebreak", "baseline", "verdict", "signoff", "findings",
                                        "qualification", "compliance",
                                        "spacer:", "figure:", "figures:", "auto:", "texts:", "tables:", "table:",
                                        "sections:", "include:", NULL};
    for (int i = 0; names[i]; i++) {
        size_t L = strlen(names[i]);
        if (names[i][L - 1] == ':' ? !strncmp(d, names[i], L) : (!strncmp(d, names[i], L) && (d[L] == 0 || d[L] == ':')))
            return 1;
    }
    return 0;
}

static int process_text(tctx *t, const char *text, int top)
{
    int active[MAX_COND], depth = 0, ifline[MAX_COND];
    int lineno = 0, rc = GQ_OK;
    const char *p = text;
    while (p && *p && !rc) {
        const char *e = strchr(p, '\n');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        char *raw = malloc(len + 1);
        if (!raw) return nomem(t);
        memcpy(raw, p, len);
        raw[len] = 0;
        p = e ? e + 1 : NULL;
        lineno++;
        char *s = trim(raw);
        int on = 1;
        for (int i = 0; i < depth; i++) on = on && active[i];
        char dir[600];
        int whole = whole_directive(s, dir, sizeof dir);
        if (whole && !strncmp(dir, "if ", 3)) {
            if (depth == MAX_COND) { rc = terr(t, lineno, NULL, "conditions nested deeper than %d", MAX_COND); free(raw); break; }
            int v = 0;
            char *c = dir + 3;
            while (*c == ' ') c++;
            if (on) rc = condition(t, c, lineno, &v);
            ifline[depth] = lineno;
            active[depth++] = v;
            free(raw);
            continue;
        }
        if (whole && !strcmp(dir, "else")) {
            if (!depth) rc = terr(t, lineno, NULL, "{{else}} without {{if}}");
            else active[depth - 1] = !active[depth - 1];
            free(raw);
            continue;
        }
        if (whole && !strcmp(dir, "endif")) {
            if (!depth) rc = terr(t, lineno, NULL, "{{endif}} without {{if}}");
            else depth--;
            free(raw);
            continue;
        }
        if (!on || (s[0] == '%' && s[1] == '%')) { free(raw); continue; }
        if (whole && is_block_directive(dir)) {
            rc = directive(t, dir, lineno);
            free(raw);
            continue;
        }
        if (!s[0]) { rc = flush_all(t); free(raw); continue; }
        /* a table row continues a table; anything else ends it */
        if (s[0] == '|') {
            if (t->para) rc = flush_para(t);
            char *f = NULL;
            if (!rc) rc = fill_inline(t, s, lineno, &f);
            if (!rc) rc = table_append(t, f, lineno);
            free(f);
            free(raw);
            continue;
        }
        if (t->ntrow && (rc = flush_table(t))) { free(raw); break; }
        char *f = NULL;
        rc = fill_inline(t, s, lineno, &f);
        if (rc) { free(raw); break; }
        int indent = (int)(s - raw);
        if (f[0] == '#') {
            int lv = 0;
            while (f[lv] == '#') lv++;
            char *h = trim(f + lv);
            char anchor[64] = "";
            char *a = strstr(h, "{#");
            if (a && strchr(a, '}')) {
                gq_sfmt(anchor, sizeof anchor, "%.*s", (int)(strchr(a, '}') - a - 2), a + 2);
                *a = 0;
                h = trim(h);
            }
            if ((rc = flush_all(t)) == GQ_OK) {
                gq_doc_block *b = gq_doc_add(t->d, GQ_B_HEADING, h);
                if (!b) rc = nomem(t);
                else {
                    b->level = lv + t->heading_shift > 3 ? 3 : lv + t->heading_shift;
                    b->src_line = lineno;
                    gq_sfmt(b->anchor, sizeof b->anchor, "%s", anchor);
                }
            }
        } else if ((f[0] == '-' || f[0] == '*') && f[1] == ' ') {
            rc = para_append(t, GQ_B_BULLET, indent >= 2 ? 1 : 0, 0, trim(f + 2), lineno);
        } else if (isdigit((unsigned char)f[0]) && (strchr(f, '.') && strchr(f, '.')[1] == ' ') &&
                   strspn(f, "0123456789") == (size_t)(strchr(f, '.') - f)) {
            rc = para_append(t, GQ_B_NUMBERED, 0, atoi(f), trim(strchr(f, '.') + 2), lineno);
        } else if (f[0] == '>') {
            rc = para_append(t, GQ_B_NOTE, 0, 0, trim(f + 1), lineno);
        } else if (t->para && (t->para_kind == GQ_B_BULLET || t->para_kind == GQ_B_NUMBERED) && indent >= 2) {
            rc = bullet_continue(t, f);
        } else {
            rc = para_append(t, GQ_B_PARA, 0, 0, f, lineno);
        }
        free(f);
        free(raw);
    }
    if (!rc && depth) rc = terr(t, ifline[depth - 1], NULL, "{{if}} without {{endif}}");
    if (!rc && top) rc = flush_all(t);
    return rc;
}

int gq_template_build_text(const gq_report_ctx *x, const char *text, const char *path,
                           gq_doc **out, gq_error *err)
{
    *out = NULL;
    gq_doc *d = calloc(1, sizeof *d);
    tctx t;
    memset(&t, 0, sizeof t);
    t.x = x; t.d = d; t.path = path; t.err = err;
    t.placed = calloc((size_t)(x->figs && x->figs->n > 0 ? x->figs->n : 1), 1);
    if (!d || !t.placed) { free(d); free(t.placed); return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
    if (x->c) {
        gq_sfmt(d->title, sizeof d->title, "Verification report: %s", x->c->title[0] ? x->c->title : x->c->name);
        gq_sfmt(d->case_name, sizeof d->case_name, "%s", x->c->name);
    } else gq_sfmt(d->title, sizeof d->title, "Verification report");
    if (x->info) {
        /* the footer names the short commit (the full one is on the title page) */
        const char *gc = x->info->git_commit;
        gq_sfmt(d->footer_left, sizeof d->footer_left, "gearqual %s (%.12s%s)", x->info->version, gc,
                strstr(gc, "-dirty") ? "-dirty" : "");
        gq_sfmt(d->footer_right, sizeof d->footer_right, "%s", x->info->date_utc);
    } else gq_sfmt(d->footer_left, sizeof d->footer_left, "gearqual %s", GQ_VERSION);
    prescan(&t, text);
    int rc = process_text(&t, text, 1);
    for (int r = 0; r < t.ntrow; r++) free(t.trow[r]);
    free(t.trow);
    free(t.para);
    free(t.placed);
    if (rc) { gq_doc_free(d); return rc; }
    *out = d;
    return GQ_OK;
}

int gq_template_build(const gq_report_ctx *x, gq_doc **out, gq_error *err)
{
    char path[1200];
    gq_sfmt(path, sizeof path, "%s/report.tmpl", x->template_dir ? x->template_dir : "templates");
    char *text = read_file(path);
    if (!text) return gq_error_set(err, GQ_EIO, path, 0, NULL, "cannot read the report template");
    int rc = gq_template_build_text(x, text, path, out, err);
    free(text);
    return rc;
}
