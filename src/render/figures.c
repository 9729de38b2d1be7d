/*
** figures.c -- which figures a run makes, from which results keys, with
** which reference overlays. The figure set grows with the analyses: a figure
** whose keys are absent is skipped silently, and every curve value of the
** results store (named columns, first column the abscissa) that no special
** figure claims is plotted generically, so a new analysis appears in the
** report without a change here.
**
** Special figures (paper figure numbers in the captions):
**   stiffness.sJ_{sun,ring}_curve        mesh stiffness over a mesh cycle, per
**                                        planet with its mesh phase (figs 4-7)
**   freqset checks on modal.*            computed vs reference natural
**                                        frequencies and their deviations (table 2)
**   modal.*freq_vs_mesh*                 frequencies over one mesh cycle
**   mac / subspace checks (mac_row)      MAC matrix against the reference shapes (table 4)
**   modal.kinetic_share, strain_share    energy shares as heat maps
**   modal.shapes_unit                    3-D mode shapes (fig. 9), first 12 modes
**                                        and every mode a shape check names
** Generic curves: sun/ring pairs of keys share a figure as panels (a) and (b)
** (figs 19-20), columns of xi and eta go to separate panels (figs 13-14),
** spectra (abscissa in Hz, "psd" in the key) are log-log with the input PSD
** of the analysis above them (figs 15-16), load-sharing coefficients carry
** the equal-sharing line; scalar checks of the same analysis, stage and mesh
** with the curve's unit are drawn as reference lines.
**
** Reference values come from the checks only (never from expected.ini).
*/
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include <omp.h>
#include <nettle/sha2.h>

#include "gq_render.h"
#include "gq_modal.h"
#include "gq_core.h"

#define DPI 150.0
#define FIG_W_IN 6.5
#define MAX_MODE_FIGS 48


/* A figure planned and not yet drawn: the plan (which figures, with which
** data, captions and file names) is made on one thread in a fixed order; the
** drawing and writing of each figure is then a job any thread may take. */
typedef struct plot_job {
    gq_plot *p;             /* owned; freed once written */
    int fig;                /* index in the figure list */
    int reuse;              /* already drawn ahead, the same digest */
} plot_job;

typedef struct mode_job {
    int k;                  /* mode (0-based) */
    int fig;
    char title[160];
    int reuse;
} mode_job;

/* What a figure drawn ahead of the run's end was drawn from (its digest)
** and where it lies. */
typedef struct fc_entry {
    char png[1100], vec[1100], csv[1100];
    int kind;
    int valid;              /* the files are whole and drawn from dig */
    unsigned char dig[32];
} fc_entry;

struct gq_figcache {
    int n, cap;
    fc_entry *e;
    /* the 3-D renderer, kept from the figures drawn ahead for the render
    ** stage (never used by two threads at once: the render stage starts
    ** when drawing ahead has ended). An OSMesa context compiles its shaders
    ** at its first picture (~70 ms), so one context for the run saves that. */
    gq_ms3d *ms;
};

typedef struct figctx {
    const char *dir;
    const gq_case *c;
    const gq_model *m;
    const gq_results *r;
    const gq_checks *k;
    gq_figures *out;
    gq_error *err;
    char *claimed;          /* r->n flags: value already shown by a figure */
    plot_job *pj;
    int npj, cappj;
    mode_job *mj;
    int nmj, capmj;
    const char *const *mode_names;  /* coordinate names of the mode shapes */
    const char **mode_names_owned;
    int mode_w;
} figctx;


static const char *roman(int j)
{
    static const char *R[] = {"I", "II", "III", "IV", "V", "VI", "VII", "VIII"};
    return j >= 1 && j <= 8 ? R[j - 1] : "?";
}

static void claim(figctx *x, const char *key)
{
    for (int i = 0; i < x->r->n; i++)
        if (strcmp(x->r->v[i].key, key) == 0) x->claimed[i] = 1;
}

static int is_claimed(const figctx *x, const char *key)
{
    for (int i = 0; i < x->r->n; i++)
        if (strcmp(x->r->v[i].key, key) == 0) return x->claimed[i];
    return 0;
}

/* ------------------------------------------------------------ figure list */

static gq_figure *add_fig(figctx *x, const char *id, const char *section, int kind)
{
    gq_figures *f = x->out;
    if (f->n == f->cap) {
        int nc = f->cap ? 2 * f->cap : 32;
        gq_figure *nf = realloc(f->f, (size_t)nc * sizeof *nf);
        if (!nf) return NULL;
        f->f = nf;
        f->cap = nc;
    }
    gq_figure *g = &f->f[f->n++];
    memset(g, 0, sizeof *g);
    gq_sfmt(g->id, sizeof g->id, "%s", id);
    gq_sfmt(g->section, sizeof g->section, "%s", section);
    g->kind = kind;
    return g;
}

void gq_figures_free_contents(gq_figures *f)
{
    if (!f) return;
    free(f->f);
    f->f = NULL;
    f->n = f->cap = 0;
}

const gq_figure *gq_figures_find(const gq_figures *f, const char *id)
{
    if (!f || !id) return NULL;
    for (int i = 0; i < f->n; i++)
        if (strcmp(f->f[i].id, id) == 0) return &f->f[i];
    return NULL;
}

/* A file name from an id: letters, digits, '_' and '-'. */
static void safe_id(const char *id, char *out, size_t n)
{
    size_t k = 0;
    for (const char *p = id; *p && k + 1 < n; p++)
        out[k++] = (isalnum((unsigned char)*p) || *p == '-') ? (char)tolower((unsigned char)*p) : '_';
    out[k] = 0;
}

/* List a plot as id.png, id.pdf and id.csv and queue it for drawing; takes
** p (freed here on failure, by the job once written). */
static int save_plot(figctx *x, gq_plot *p, const char *id, const char *section,
                     const char *caption, double w_in, double h_in)
{
    char sid[80];
    safe_id(id, sid, sizeof sid);
    if (x->npj == x->cappj) {
        int nc = x->cappj ? 2 * x->cappj : 32;
        plot_job *nj = realloc(x->pj, (size_t)nc * sizeof *nj);
        if (!nj) { gq_plot_free(p); return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
        x->pj = nj;
        x->cappj = nc;
    }
    gq_figure *g = add_fig(x, sid, section, GQ_FIG_PLOT);
    if (!g) { gq_plot_free(p); return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
    gq_sfmt(g->png_path, sizeof g->png_path, "%s/%s.png", x->dir, sid);
    gq_sfmt(g->vec_path, sizeof g->vec_path, "%s/%s.pdf", x->dir, sid);
    gq_sfmt(g->csv_path, sizeof g->csv_path, "%s/%s.csv", x->dir, sid);
    gq_sfmt(g->caption, sizeof g->caption, "%s", caption);
    g->width_px = (int)lround(w_in * DPI);
    g->height_px = (int)lround(h_in * DPI);
    x->pj[x->npj].p = p;
    x->pj[x->npj].fig = x->out->n - 1;
    x->pj[x->npj].reuse = 0;
    x->npj++;
    return GQ_OK;
}

/* ------------------------------------------------------------ names */

/* "k [N/m]" -> unit "N/m" (or "" when none). */
static void col_unit(const char *name, char *u, size_t n)
{
    u[0] = 0;
    const char *a = strrchr(name ? name : "", '[');
    if (!a) return;
    const char *b = strchr(a, ']');
    if (!b) return;
    gq_sfmt(u, n, "%.*s", (int)(b - a - 1), a + 1);
}

/* "Omega_1 [-]" -> "Omega_1". */
static void col_stem(const char *name, char *s, size_t n)
{
    const char *a = strstr(name ? name : "", " [");
    if (a) gq_sfmt(s, n, "%.*s", (int)(a - name), name);
    else gq_sfmt(s, n, "%s", name ? name : "");
}

/* Greek names for symbols written out in column names. */
static void pretty(const char *in, char *out, size_t n)
{
    static const char *const from[] = {"Omega", "omega", "theta", "xi", "eta", "psi", "alpha", "zeta", "Pi", "delta"};
    static const char *const to[] = {"\u03a9", "\u03c9", "\u03b8", "\u03be", "\u03b7", "\u03c8", "\u03b1", "\u03b6", "\u03a0", "\u03b4"};
    size_t k = 0;
    const char *p = in;
    while (*p && k + 4 < n) {
        int done = 0;
        if (p == in || !isalpha((unsigned char)p[-1])) {
            for (size_t t = 0; t < sizeof from / sizeof from[0]; t++) {
                size_t L = strlen(from[t]);
                if (strncmp(p, from[t], L) == 0 && !isalpha((unsigned char)p[L])) {
                    size_t m = strlen(to[t]);
                    if (k + m + 1 >= n) break;
                    memcpy(out + k, to[t], m);
                    k += m;
                    p += L;
                    done = 1;
                    break;
                }
            }
        }
        if (!done) out[k++] = *p++;
    }
    out[k] = 0;
}

/* Stage number (1-based) of a key "analysis.sJ_...", 0 if none. */
static int key_stage(const char *key)
{
    const char *d = strchr(key, '.');
    if (!d || d[1] != 's' || !isdigit((unsigned char)d[2])) return 0;
    int j = atoi(d + 2);
    const char *e = d + 2;
    while (isdigit((unsigned char)*e)) e++;
    return (*e == '_' || *e == 0) ? j : 0;
}

/* Whole-token search: tok appears in s delimited by '.', '_' or the ends. */
static int has_token(const char *s, const char *tok)
{
    size_t L = strlen(tok);
    for (const char *p = strstr(s, tok); p; p = strstr(p + 1, tok)) {
        int a = p == s || p[-1] == '.' || p[-1] == '_' || p[-1] == ' ';
        int b = p[L] == 0 || p[L] == '.' || p[L] == '_' || p[L] == ' ' || isdigit((unsigned char)p[L]);
        if (a && b) return 1;
    }
    return 0;
}

static void analysis_of(const char *key, char *a, size_t n)
{
    const char *d = strchr(key, '.');
    gq_sfmt(a, n, "%.*s", d ? (int)(d - key) : (int)strlen(key), key);
}

/* "cf. paper fig. N" for the known analyses, "" otherwise. */
static void paper_fig(const char *analysis, int stage, const char *key, char *out, size_t n)
{
    out[0] = 0;
    int f = 0;
    if (stage == 1 || stage == 2) {
        if (strcmp(analysis, "sweep") == 0) f = 12 + stage;
        else if (strcmp(analysis, "random") == 0) f = 14 + stage;
        else if (strcmp(analysis, "loadshare_static") == 0 && strstr(key, "omega")) f = 16 + stage;
        else if (strcmp(analysis, "loadshare_dynamic") == 0 && strstr(key, "_b")) f = 18 + stage;
    }
    if (f) gq_sfmt(out, n, " Compare paper fig. %d.", f);
}


/* %.4g with a superscript power of ten: 1.056e+08 -> 1.056×10⁸. */
static void fmt_num(double v, char *out, size_t n)
{
    char b[48];
    gq_sfmt(b, sizeof b, "%.4g", v);
    char *e = strchr(b, 'e');
    if (!e) { gq_sfmt(out, n, "%s", b); return; }
    static const char *const sup[10] = {"\u2070", "\u00b9", "\u00b2", "\u00b3", "\u2074",
                                        "\u2075", "\u2076", "\u2077", "\u2078", "\u2079"};
    int x = atoi(e + 1);
    char ex[40] = "";
    if (x < 0) { strcat(ex, "\u207b"); x = -x; }
    char d[8];
    gq_sfmt(d, sizeof d, "%d", x);
    for (char *q = d; *q; q++) strcat(ex, sup[*q - '0']);
    gq_sfmt(out, n, "%.*s\u00d710%s", (int)(e - b), b, ex);
}

/* ------------------------------------------------------------ overlays */

static const double RGB_PASS[3] = {0.000, 0.620, 0.451};
static const double RGB_FAIL[3] = {0.835, 0.369, 0.000};
static const double RGB_OTHER[3] = {0.55, 0.55, 0.55};

/* Scalar checks that belong on a curve of key with unit: same analysis,
** same stage token, compatible mesh token (sun/ring), same unit. */
static int overlay_checks(figctx *x, gq_plot *p, const char *key, const char *unit, const char *mesh_tok)
{
    if (!x->k) return 0;
    char an[64];
    analysis_of(key, an, sizeof an);
    /* the transport checks compare derived ratios (x/y of peaks, spread of
    ** planets, solver deviation), not values of any plotted curve */
    if (!strcmp(an, "sweep") || !strcmp(an, "random")) return 0;
    int st = key_stage(key), n = 0;
    for (int i = 0; i < x->k->n && n < 4; i++) {
        const gq_check *c = &x->k->c[i];
        if (strcmp(c->kind, "scalar") != 0 || !gq_isfinite(c->reference)) continue;
        char qa[64];
        analysis_of(c->quantity, qa, sizeof qa);
        if (strcmp(qa, an) != 0 || key_stage(c->quantity) != st) continue;
        if (strcmp(c->unit, unit) != 0 && !(c->unit[0] == 0 && strcmp(unit, "-") == 0)) continue;
        int qs = has_token(c->quantity, "sun"), qr = has_token(c->quantity, "ring");
        if (mesh_tok && ((qs && strcmp(mesh_tok, "sun") != 0) || (qr && strcmp(mesh_tok, "ring") != 0))) continue;
        if (!mesh_tok && (qs || qr)) continue;
        gq_plot_style s = gq_plot_style_line(-1);
        s.color = 6;
        s.dash = GQ_DASH_DASHDOT;
        s.line_width_pt = 1.0;
        char lab[200], num[48];
        fmt_num(c->reference, num, sizeof num);
        gq_sfmt(lab, sizeof lab, "reference %s (%s, %s)", num, c->id,
                 c->verdict == GQ_VERDICT_PASS ? "PASS" : gq_verdict_name(c->verdict));
        gq_plot_hline(p, c->reference, lab, &s);
        n++;
    }
    return n;
}

/* ------------------------------------------------------------ stiffness (figs 4-7) */

static double curve_at(const double *tab, int n, int ncol, int col, double f)
{
    /* periodic linear interpolation of column col at cycle fraction f */
    f -= floor(f);
    double u = f * n;
    int i = (int)floor(u);
    double w = u - i;
    int a = i % n, b = (i + 1) % n;
    return (1 - w) * tab[a * ncol + col] + w * tab[b * ncol + col];
}

static int fig_stiffness(figctx *x)
{
    if (!x->c) return 0;
    for (int j = 1; j <= x->c->n_stages; j++)
        for (int kind = 0; kind < 2; kind++) {
            const char *kn = kind ? "ring" : "sun";
            char key[GQ_KEY_LEN], kk[GQ_KEY_LEN];
            gq_sfmt(key, sizeof key, "stiffness.s%d_%s_curve", j, kn);
            const gq_value *v = gq_results_get(x->r, key);
            if (!v || !v->data || v->ncol < 2 || v->nrow < 2) continue;
            claim(x, key);
            int n = v->nrow, ncol = v->ncol, yc = ncol - 1;
            double *xs = malloc((size_t)(n + 1) * sizeof *xs), *ys = malloc((size_t)(n + 1) * sizeof *ys);
            if (!xs || !ys) { free(xs); free(ys); return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
            gq_plot *p = gq_plot_alloc(1, 1, FIG_W_IN, 3.1);
            if (!p) { free(xs); free(ys); return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
            char yl[64], xl[64];
            gq_sfmt(xl, sizeof xl, "%s", v->col_names ? v->col_names[0] : "mesh cycle fraction [-]");
            gq_sfmt(yl, sizeof yl, "%s", v->col_names ? v->col_names[yc] : "k [N/m]");
            gq_plot_labels(p, NULL, xl, yl);
            gq_sfmt(kk, sizeof kk, "stiffness.s%d_phases", j);
            const gq_value *ph = gq_results_get(x->r, kk);
            int np = ph && ph->data && ph->ncol >= 3 ? ph->nrow : 0;
            if (np > 8) np = 8;
            if (np == 0) {
                for (int i = 0; i < n; i++) { xs[i] = v->data[i * ncol]; ys[i] = v->data[i * ncol + yc]; }
                xs[n] = 1.0; ys[n] = v->data[yc];
                gq_plot_line(p, n + 1, xs, ys, "mesh stiffness", NULL);
            } else {
                /* planets in phase share one curve */
                int done_q[8] = {0}, ncurve = 0;
                for (int q = 0; q < np; q++) {
                    if (done_q[q]) continue;
                    double phase = ph->data[q * ph->ncol + 1 + kind];
                    char who[64];
                    int len = 0;
                    len += snprintf(who + len, sizeof who - (size_t)len, "%d", q + 1);
                    int nin = 1;
                    for (int q2 = q + 1; q2 < np; q2++) {
                        double p2 = ph->data[q2 * ph->ncol + 1 + kind];
                        if (fabs(remainder(p2 - phase, 1.0)) < 1e-9 && len < 50) {
                            done_q[q2] = 1;
                            nin++;
                            len += snprintf(who + len, sizeof who - (size_t)len, ", %d", q2 + 1);
                        }
                    }
                    for (int i = 0; i <= n; i++) {
                        xs[i] = (double)i / n;
                        ys[i] = curve_at(v->data, n, ncol, yc, xs[i] + phase);
                    }
                    char lab[96];
                    gq_sfmt(lab, sizeof lab, "planet%s %s (mesh phase %.3f)", nin > 1 ? "s" : "", who, phase - floor(phase));
                    gq_plot_style s = gq_plot_style_line(ncurve);
                    s.line_width_pt = ncurve == 0 ? 1.4 : 1.0;
                    gq_plot_line(p, n + 1, xs, ys, lab, &s);
                    ncurve++;
                }
            }
            free(xs);
            free(ys);
            gq_sfmt(kk, sizeof kk, "stiffness.s%d_%s_mean", j, kn);
            double mean = gq_results_scalar(x->r, kk, NAN);
            if (gq_isfinite(mean)) {
                char lab[64], num[48];
                fmt_num(mean, num, sizeof num);
                gq_sfmt(lab, sizeof lab, "mean %s N/m", num);
                gq_plot_hline(p, mean, lab, NULL);
            }
            gq_sfmt(kk, sizeof kk, "stiffness.s%d_%s_iso_cgamma_N_per_m", j, kn);
            double iso = gq_results_scalar(x->r, kk, NAN);
            if (gq_isfinite(iso)) {
                gq_plot_style s = gq_plot_style_line(2);
                s.dash = GQ_DASH_DOTTED;
                s.line_width_pt = 1.3;
                char lab[80], num[48];
                fmt_num(iso, num, sizeof num);
                gq_sfmt(lab, sizeof lab, "ISO 6336-1 c\u03b3\u00b7b = %s N/m (cross-check)", num);
                gq_plot_hline(p, iso, lab, &s);
            }
            overlay_checks(x, p, key, "N/m", kn);
            gq_plot_legend(p, GQ_LEGEND_AUTO);
            static const int figno[2][2] = {{4, 6}, {5, 7}};
            char cap[640], id[64];
            gq_sfmt(cap, sizeof cap,
                     "Time-varying mesh stiffness of the stage %s %s meshes over one mesh cycle, "
                     "Ishikawa method (eq. 1-7). Each planet's curve is shifted by its mesh phase; "
                     "dashed: mean over the cycle%s. Data: %s.",
                     roman(j), kind ? "ring-planet (internal)" : "sun-planet (external)",
                     gq_isfinite(iso) ? "; dotted: ISO 6336-1 estimate" : "", key);
            if (j <= 2) {
                char tmp[640];
                gq_sfmt(tmp, sizeof tmp, "%s Compare paper fig. %d.", cap, figno[j - 1][kind]);
                gq_sfmt(cap, sizeof cap, "%s", tmp);
            }
            gq_sfmt(id, sizeof id, "stiffness_s%d_%s", j, kn);
            int rc = save_plot(x, p, id, "stiffness", cap, FIG_W_IN, 3.1);
            if (rc) return rc;
        }
    return 0;
}

/* The paper's method, the potential-energy method and ISO on one plot per mesh. */
static int fig_stiffness_methods(figctx *x)
{
    if (!x->c) return 0;
    for (int j = 1; j <= x->c->n_stages; j++)
        for (int kind = 0; kind < 2; kind++) {
            const char *kn = kind ? "ring" : "sun";
            char key[GQ_KEY_LEN];
            gq_sfmt(key, sizeof key, "stiffness.s%d_%s_methods", j, kn);
            const gq_value *v = gq_results_get(x->r, key);
            if (!v || !v->data || v->ncol < 5 || v->nrow < 2) continue;
            claim(x, key);
            int n = v->nrow, nc = v->ncol;
            double *xs = malloc((size_t)(n + 1) * sizeof *xs), *ys = malloc((size_t)(n + 1) * sizeof *ys);
            gq_plot *p = gq_plot_alloc(1, 1, FIG_W_IN, 3.1);
            if (!xs || !ys || !p) {
                free(xs); free(ys); gq_plot_free(p);
                return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
            }
            gq_plot_labels(p, NULL, "roll angle of the driver [deg]", "k [N/m]");
            double dx = v->data[nc + 1] - v->data[1];
            static const char *const lab[2] = { "paper's method (Ishikawa, eq. 1-7)", "potential-energy method" };
            for (int c = 0; c < 2; c++) {
                for (int i = 0; i < n; i++) { xs[i] = v->data[i * nc + 1]; ys[i] = v->data[i * nc + 2 + c]; }
                xs[n] = xs[n - 1] + dx;
                ys[n] = v->data[2 + c];
                gq_plot_style s = gq_plot_style_line(c);
                s.line_width_pt = 1.3;
                gq_plot_line(p, n + 1, xs, ys, lab[c], &s);
            }
            gq_plot_style s = gq_plot_style_line(2);
            s.dash = GQ_DASH_DOTTED;
            s.line_width_pt = 1.3;
            char l2[96], num[48];
            fmt_num(v->data[4], num, sizeof num);
            gq_sfmt(l2, sizeof l2, "ISO 6336-1 c\u03b3\u03b1\u00b7b = %s N/m", num);
            gq_plot_hline(p, v->data[4], l2, &s);
            free(xs);
            free(ys);
            gq_plot_legend(p, GQ_LEGEND_AUTO);
            char cap[640], id[64];
            gq_sfmt(cap, sizeof cap,
                     "Stage %s %s mesh: the mesh stiffness of the reference tooth pair's cycle by the paper's "
                     "method (Ishikawa beam with eq. 7's linear contact term) and by the potential-energy method "
                     "(bending, shear, axial compression, Sainsot's fillet foundation, with the case's contact "
                     "model), against the roll angle of the driver; dotted: ISO 6336-1's c\u03b3\u03b1 b. "
                     "Physical values, before mesh_scale. Data: %s.",
                     roman(j), kind ? "ring-planet (internal)" : "sun-planet (external)", key);
            gq_sfmt(id, sizeof id, "stiffness_methods_s%d_%s", j, kn);
            int rc = save_plot(x, p, id, "stiffness", cap, FIG_W_IN, 3.1);
            if (rc) return rc;
        }
    return 0;
}

/* ------------------------------------------------------------ frequencies (table 2) */


static int fig_frequencies(figctx *x)
{
    const gq_value *fv = gq_results_get(x->r, "modal.frequencies_hz");
    char sets[8][GQ_KEY_LEN];
    int nsets = 0;
    for (int i = 0; x->k && i < x->k->n; i++) {
        char s[GQ_KEY_LEN];
        if (!gq_check_freqset_member(&x->k->c[i], s, sizeof s)) continue;
        int seen = 0;
        for (int q = 0; q < nsets; q++) if (strcmp(sets[q], s) == 0) seen = 1;
        if (!seen && nsets < 8) gq_sfmt(sets[nsets++], GQ_KEY_LEN, "%s", s);
    }
    int made_main = 0;
    for (int q = 0; q < nsets; q++) {
        int n = 0, nmem = 0;
        for (int i = 0; i < x->k->n; i++) {
            char s[GQ_KEY_LEN];
            if (gq_check_freqset_member(&x->k->c[i], s, sizeof s) && strcmp(s, sets[q]) == 0) nmem++;
        }
        double *o = calloc((size_t)nmem, sizeof *o), *fr = calloc((size_t)nmem, sizeof *fr);
        double *fc = calloc((size_t)nmem, sizeof *fc), *dev = calloc((size_t)nmem, sizeof *dev);
        double *rgb = calloc((size_t)nmem * 3, sizeof *rgb);
        if (!o || !fr || !fc || !dev || !rgb) {
            free(o); free(fr); free(fc); free(dev); free(rgb);
            return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        }
        double tol_pct = NAN;
        char section[32] = "modal", quantity[GQ_KEY_LEN] = "", source[256] = "";
        int npass = 0, nfail = 0, ncal = 0;
        for (int i = 0; i < x->k->n; i++) {
            const gq_check *c = &x->k->c[i];
            char s[GQ_KEY_LEN];
            int ord = gq_check_freqset_member(c, s, sizeof s);
            if (!ord || strcmp(s, sets[q]) != 0) continue;
            o[n] = ord;
            fr[n] = c->reference;
            fc[n] = c->computed;
            int rel = strncmp(c->tol_desc, "rel", 3) == 0;
            dev[n] = rel && gq_isfinite(c->deviation) ? 100.0 * c->deviation : NAN;
            if (rel && gq_isfinite(c->tolerance) && !gq_isfinite(tol_pct)) tol_pct = 100.0 * c->tolerance;
            const double *col = c->verdict == GQ_VERDICT_PASS ? RGB_PASS
                              : c->verdict == GQ_VERDICT_FAIL ? RGB_FAIL : RGB_OTHER;
            memcpy(rgb + 3 * n, col, sizeof RGB_PASS);
            npass += c->verdict == GQ_VERDICT_PASS;
            nfail += c->verdict == GQ_VERDICT_FAIL;
            ncal += c->role == GQ_ROLE_CALIBRATION;
            gq_sfmt(section, sizeof section, "%s", c->analysis);
            gq_sfmt(quantity, sizeof quantity, "%s", c->quantity);
            gq_sfmt(source, sizeof source, "%s", c->source);
            n++;
        }
        gq_plot *p = gq_plot_alloc(2, 1, FIG_W_IN, 4.6);
        if (!p) { free(o); free(fr); free(fc); free(dev); free(rgb); return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
        /* log scale only for positive references spanning a decade */
        double fmin = INFINITY, fmax = 0;
        for (int i = 0; i < n; i++) if (fr[i] > 0) { fmin = fmin < fr[i] ? fmin : fr[i]; fmax = fmax > fr[i] ? fmax : fr[i]; }
        int logy = fmax > 0 && fmax / fmin > 8.0;
        gq_plot_labels(p, NULL, "mode order [-]", "natural frequency [Hz]");
        gq_plot_scales(p, GQ_SCALE_LINEAR, logy ? GQ_SCALE_LOG : GQ_SCALE_LINEAR);
        gq_plot_integer_xticks(p, 1);
        gq_plot_style sr = gq_plot_style_marker(6, GQ_MARK_CIRCLE, 0);
        sr.marker_size_pt = 5.5;
        /* a log axis shows only modes with a positive reference (not the rigid mode) */
        double *o2 = malloc((size_t)(n ? n : 1) * sizeof *o2), *r2 = malloc((size_t)(n ? n : 1) * sizeof *r2);
        double *c2 = malloc((size_t)(n ? n : 1) * sizeof *c2);
        int n2 = 0;
        for (int i = 0; o2 && r2 && c2 && i < n; i++)
            if (!logy || fr[i] > 0) { o2[n2] = o[i]; r2[n2] = fr[i]; c2[n2] = fc[i]; n2++; }
        if (n2) {
            gq_plot_line(p, n2, o2, r2, "reference", &sr);
            gq_plot_style sc = gq_plot_style_marker(0, GQ_MARK_CROSS, 1);
            sc.marker_size_pt = 4.5;
            gq_plot_line(p, n2, o2, c2, "computed", &sc);
        }
        free(o2); free(r2); free(c2);
        gq_plot_legend(p, GQ_LEGEND_AUTO);
        gq_plot_select(p, 1);
        gq_plot_labels(p, NULL, "mode order [-]", "deviation [%]");
        gq_plot_integer_xticks(p, 1);
        if (gq_isfinite(tol_pct)) {
            char tl[64];
            gq_sfmt(tl, sizeof tl, "tolerance \u00b1%.3g %%", tol_pct);
            gq_plot_hband(p, -tol_pct, tol_pct, tl, RGB_PASS);
        }
        gq_plot_style sb = gq_plot_style_line(2);
        gq_plot_bars(p, n, o, dev, 0.7, NULL, &sb, rgb);
        gq_plot_hline(p, 0.0, NULL, NULL);
        gq_plot_legend(p, GQ_LEGEND_AUTO);
        char cap[640], id[64];
        gq_sfmt(cap, sizeof cap,
                 "Natural frequencies by mode order: computed (%s, crosses) against the reference "
                 "values of check set %s (circles; %s). Below: the deviation (computed - reference) / "
                 "reference of each mode, green within the tolerance band, orange outside; %d pass, "
                 "%d fail of %d.%s%s",
                 quantity, sets[q], source, npass, nfail, n,
                 ncal == n && n > 0 ? " These references were calibration targets: their agreement is the "
                                      "fit, not a prediction." : "",
                 logy && n2 < n ? " Modes with a zero reference (rigid-body) are checked against an "
                                  "absolute tolerance and not drawn on the logarithmic axis." : "");
        if (!made_main && strncmp(quantity, "modal.", 6) == 0) { gq_sfmt(id, sizeof id, "modal_frequencies"); made_main = 1; }
        else gq_sfmt(id, sizeof id, "freqset_%s", sets[q]);
        int rc = save_plot(x, p, id, section, cap, FIG_W_IN, 4.6);
        free(o); free(fr); free(fc); free(dev); free(rgb);
        if (rc) return rc;
    }
    if (!made_main && fv && fv->data && fv->nrow * fv->ncol > 0) {
        /* no reference set: the computed spectrum alone, coloured by stage */
        int n = fv->nrow * fv->ncol;
        const gq_value *sv = gq_results_get(x->r, "modal.stage");
        double *o = malloc((size_t)n * sizeof *o);
        if (!o) return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        for (int i = 0; i < n; i++) o[i] = i + 1;
        gq_plot *p = gq_plot_alloc(1, 1, FIG_W_IN, 3.0);
        gq_plot_labels(p, NULL, "mode order [-]", "natural frequency [Hz]");
        gq_plot_integer_xticks(p, 1);
        gq_plot_style s = gq_plot_style_marker(0, GQ_MARK_CIRCLE, 1);
        if (sv && sv->data && sv->nrow * sv->ncol == n) {
            for (int st = 1; st <= GQ_MAX_STAGES; st++) {
                double *xo = malloc((size_t)n * sizeof *xo), *yo = malloc((size_t)n * sizeof *yo);
                int m = 0;
                for (int i = 0; xo && yo && i < n; i++)
                    if ((int)lround(sv->data[i]) == st) { xo[m] = o[i]; yo[m] = fv->data[i]; m++; }
                if (m) {
                    char lab[48];
                    gq_sfmt(lab, sizeof lab, "stage %s dominant", roman(st));
                    s.color = st - 1;
                    gq_plot_line(p, m, xo, yo, lab, &s);
                }
                free(xo);
                free(yo);
            }
        } else gq_plot_line(p, n, o, fv->data, "computed", &s);
        free(o);
        int rc = save_plot(x, p, "modal_frequencies", "modal",
                           "Computed natural frequencies by mode order, coloured by the stage that "
                           "holds most of the mode's kinetic energy (no reference frequency set in this case).",
                           FIG_W_IN, 3.0);
        if (rc) return rc;
    }
    return 0;
}

/* ------------------------------------------------------------ frequencies over a mesh cycle */

static int fig_freq_vs_mesh(figctx *x)
{
    const gq_value *sv = gq_results_get(x->r, "modal.stage");
    for (int i = 0; i < x->r->n; i++) {
        const gq_value *v = &x->r->v[i];
        if (strncmp(v->key, "modal.", 6) != 0 || !strstr(v->key, "freq_vs_mesh")) continue;
        if (!v->data || v->ncol < 2 || v->nrow < 2) continue;
        x->claimed[i] = 1;
        int n = v->nrow, nm = v->ncol - 1, st = key_stage(v->key);
        double *xs = malloc((size_t)n * sizeof *xs), *ys = malloc((size_t)n * sizeof *ys);
        gq_plot *p = gq_plot_alloc(1, 1, FIG_W_IN, 3.6);
        if (!xs || !ys || !p) { free(xs); free(ys); gq_plot_free(p); return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
        for (int r = 0; r < n; r++) xs[r] = v->data[r * v->ncol];
        double lo = INFINITY, hi = 0;
        for (int q = 0; q < n * v->ncol; q++)
            if (q % v->ncol && v->data[q] > 0) { lo = fmin(lo, v->data[q]); hi = fmax(hi, v->data[q]); }
        int logy = hi > 0 && hi / lo > 8.0;
        gq_plot_labels(p, NULL, v->col_names ? v->col_names[0] : "mesh position [-]", "natural frequency [Hz]");
        gq_plot_scales(p, GQ_SCALE_LINEAR, logy ? GQ_SCALE_LOG : GQ_SCALE_LINEAR);
        int labelled[GQ_MAX_STAGES + 1] = {0};
        for (int k = 0; k < nm; k++) {
            for (int r = 0; r < n; r++) ys[r] = v->data[r * v->ncol + 1 + k];
            int ms = sv && sv->data && sv->nrow * sv->ncol == nm ? (int)lround(sv->data[k]) : 0;
            if (ms < 0 || ms > GQ_MAX_STAGES) ms = 0;
            gq_plot_style s = gq_plot_style_line(ms > 0 ? ms - 1 : 7);
            s.line_width_pt = 0.9;
            char lab[48] = "";
            if (!labelled[ms]) {
                if (ms) gq_sfmt(lab, sizeof lab, "modes of stage %s", roman(ms));
                else gq_sfmt(lab, sizeof lab, "modes");
                labelled[ms] = 1;
            }
            gq_plot_line(p, n, xs, ys, lab[0] ? lab : NULL, &s);
        }
        free(xs);
        free(ys);
        gq_plot_legend(p, GQ_LEGEND_SE);
        char cap[640], id[64];
        if (st)
            gq_sfmt(cap, sizeof cap,
                     "All %d natural frequencies over one mesh cycle of stage %s (its mesh stiffness "
                     "taken at each position, the other stages at their snapshot); each line is one "
                     "mode, coloured by the stage that dominates it at the nominal position. Data: %s.",
                     nm, roman(st), v->key);
        else
            gq_sfmt(cap, sizeof cap, "All %d natural frequencies over one mesh cycle. Data: %s.", nm, v->key);
        gq_sfmt(id, sizeof id, "modal_freq_vs_mesh%s%d", st ? "_s" : "", st);
        int rc = save_plot(x, p, id, "modal", cap, FIG_W_IN, 3.6);
        if (rc) return rc;
    }
    return 0;
}

/* ------------------------------------------------------------ MAC matrix (table 4) */

static int mac_valid(const gq_check *c)
{
    if (c->n_mac_modes < 1 || c->n_mac_modes > GQ_CHECK_MAC_MODES) return 0;
    if (c->n_mac_rows < 1 || c->n_mac_rows > 2) return 0;
    for (int r = 0; r < c->n_mac_rows; r++)
        for (int q = 0; q < c->n_mac_modes; q++)
            if (!(c->mac_row[r][q] >= -1e-9 && c->mac_row[r][q] <= 1 + 1e-9)) return 0;
    return 1;
}

static int fig_mac(figctx *x)
{
    if (!x->k) return 0;
    int nrow = 0, nm = 0, best = 0;
    for (int i = 0; i < x->k->n; i++) {
        const gq_check *c = &x->k->c[i];
        if ((strcmp(c->kind, "mac") && strcmp(c->kind, "subspace")) || !mac_valid(c)) continue;
        nrow += c->n_mac_rows;
        if (!nm || c->n_mac_modes < nm) nm = c->n_mac_modes;
        for (int r = 0; r < c->n_mac_rows; r++) {
            int a = 0;
            for (int q = 1; q < c->n_mac_modes; q++) if (c->mac_row[r][q] > c->mac_row[r][a]) a = q;
            if (a > best) best = a;
        }
    }
    if (nrow == 0 || nm == 0) return 0;
    /* every computed mode up to one past the best match of any reference
    ** shape, so that no best match is cut off (a cap once hid mode 34) */
    int ncol = best + 2 > 12 ? best + 2 : 12;
    if (ncol > nm) ncol = nm;
    double *z = calloc((size_t)nrow * ncol, sizeof *z);
    char (*yl)[64] = calloc((size_t)nrow, sizeof *yl);
    char (*xl)[24] = calloc((size_t)ncol, sizeof *xl);
    const char **yp = calloc((size_t)nrow, sizeof *yp), **xp = calloc((size_t)ncol, sizeof *xp);
    if (!z || !yl || !xl || !yp || !xp) {
        free(z); free(yl); free(xl); free(yp); free(xp);
        return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    }
    const gq_value *fv = gq_results_get(x->r, "modal.frequencies_hz");
    for (int q = 0; q < ncol; q++) {
        if (ncol <= 24 && fv && fv->data && q < fv->nrow * fv->ncol) gq_sfmt(xl[q], sizeof xl[q], "%d (%.0f)", q + 1, fv->data[q]);
        else gq_sfmt(xl[q], sizeof xl[q], "%d", q + 1);
        xp[q] = xl[q];
    }
    int row = 0;
    char section[32] = "modal";
    for (int i = 0; i < x->k->n; i++) {
        const gq_check *c = &x->k->c[i];
        if ((strcmp(c->kind, "mac") && strcmp(c->kind, "subspace")) || !mac_valid(c)) continue;
        gq_sfmt(section, sizeof section, "%s", c->analysis);
        const char *sid = strrchr(c->id, '.');
        sid = sid ? sid + 1 : c->id;
        const char *tg = c->role == GQ_ROLE_CALIBRATION ? " [target]" : "";
        for (int r = 0; r < c->n_mac_rows; r++) {
            if (c->n_mac_rows == 2) gq_sfmt(yl[row], sizeof yl[row], "%.44s (%c)%s", sid, 'a' + r, tg);
            else gq_sfmt(yl[row], sizeof yl[row], "%.50s%s", sid, tg);
            yp[row] = yl[row];
            for (int q = 0; q < ncol; q++) z[row * ncol + q] = c->mac_row[r][q];
            row++;
        }
    }
    /* square cells over the width left by the labels and the colour bar */
    double cell_in = 4.2 / ncol;
    if (cell_in > 0.45) cell_in = 0.45;
    double h = nrow * cell_in + 1.45;
    if (h < 2.2) h = 2.2;
    if (h > 7.5) h = 7.5;
    gq_plot *p = gq_plot_alloc(1, 1, FIG_W_IN, h);
    gq_plot_labels(p, NULL, ncol <= 24 ? "computed mode (frequency, Hz)" : "computed mode", "reference shape");
    gq_plot_heatmap(p, ncol, nrow, z, 0.0, 1.0, "MAC [-]", 1, xp, yp);
    char cap[640];
    gq_sfmt(cap, sizeof cap,
             "Modal assurance criterion of each reference mode shape (rows, from the mode-shape "
             "checks; a degenerate pair as its two shapes a and b) with the first %d computed modes "
             "(columns). 1: the same shape; a pair's shapes share their MAC between the two modes "
             "of the computed pair. Rows marked [target] were calibration targets: their agreement "
             "is the fit, not a prediction. The verdicts are in the check table.", ncol);
    int rc = save_plot(x, p, "modal_mac", section, cap, FIG_W_IN, h);
    free(z); free(yl); free(xl); free(yp); free(xp);
    return rc;
}

/* ------------------------------------------------------------ energy shares */

static int fig_shares(figctx *x, const char *key, const char *id, const char *what)
{
    const gq_value *v = gq_results_get(x->r, key);
    if (!v || !v->data || v->nrow < 1 || v->ncol < 1) return 0;
    claim(x, key);
    /* transpose: rows = members / families, columns = modes */
    int nm = v->nrow, nb = v->ncol;
    if (nm > 60) nm = 60;
    double *z = malloc((size_t)nm * nb * sizeof *z);
    char (*xl)[12] = calloc((size_t)nm, sizeof *xl);
    const char **xp = calloc((size_t)nm, sizeof *xp), **yp = calloc((size_t)nb, sizeof *yp);
    if (!z || !xl || !xp || !yp) { free(z); free(xl); free(xp); free(yp); return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
    for (int b = 0; b < nb; b++) {
        yp[b] = v->col_names ? v->col_names[b] : "";
        for (int q = 0; q < nm; q++) z[b * nm + q] = v->data[q * v->ncol + b];
    }
    for (int q = 0; q < nm; q++) { gq_sfmt(xl[q], sizeof xl[q], "%d", q + 1); xp[q] = xl[q]; }
    double h = 1.3 + 0.19 * nb;
    if (h < 2.6) h = 2.6;
    gq_plot *p = gq_plot_alloc(1, 1, FIG_W_IN, h);
    gq_plot_labels(p, NULL, "mode order [-]", NULL);
    gq_plot_heatmap(p, nm, nb, z, 0.0, 1.0, "share [-]", 0, xp, v->col_names ? yp : NULL);
    char cap[640];
    gq_sfmt(cap, sizeof cap, "%s of every mode (columns add up to 1); it shows which bodies or "
             "springs a mode lives in. Data: %s.", what, key);
    int rc = save_plot(x, p, id, "modal", cap, FIG_W_IN, h);
    free(z); free(xl); free(xp); free(yp);
    return rc;
}

/* ------------------------------------------------------------ reachable sets */

/* The reachable intervals of the load-sharing coefficients (static and
** dynamic, stage by stage: the checks on loadshare_*.sJ_max), with this
** model's value and the reference marked. Per coefficient, left to right:
** the model class as stated (Q_reachable_free: every torque of the range,
** static only), the values admissible inputs reach (the check's reachable
** set; static: conditioned on the one load calibration), the rigorous outer
** bound of the admissible inputs (Q_reachable_outer), the paper's value. */
static int interval_hull(const gq_value *v, double *lo, double *hi);

static int fig_reachable(figctx *x)
{
    if (!x->k) return 0;
    static const char *const qs[4] = {"loadshare_static.s1_max", "loadshare_static.s2_max",
                                      "loadshare_dynamic.s1_max", "loadshare_dynamic.s2_max"};
    static const char *const names[4] = {"static I", "static II", "dynamic I", "dynamic II"};
    double xs[4], lo[4], hi[4], cv[4], ref[4], xr[4], xo[4], co[4];
    double xf[4], flo[4], fhi[4], fc[4], xu[4], ulo[4], uhi[4], uc[4];
    int n = 0, nr = 0, no = 0, nf = 0, nu = 0;
    char cap[1400] = "", part[300], key[128];
    for (int q = 0; q < 4; q++) {
        const gq_check *c = NULL;
        for (int i = 0; i < x->k->n; i++)
            if (strcmp(x->k->c[i].quantity, qs[q]) == 0) c = &x->k->c[i];
        if (!c) continue;
        double fl = NAN, fh = NAN, ol = NAN, oh = NAN;
        gq_sfmt(key, sizeof key, "%s_reachable_free", qs[q]);
        int has_free = interval_hull(gq_results_get(x->r, key), &fl, &fh);
        gq_sfmt(key, sizeof key, "%s_reachable_outer", qs[q]);
        int has_outer = interval_hull(gq_results_get(x->r, key), &ol, &oh);
        if (has_free) { xf[nf] = q + 1 - 0.24; flo[nf] = fl; fhi[nf] = fh; fc[nf] = 0.5 * (fl + fh); nf++; }
        if (has_outer) { xu[nu] = q + 1 + 0.08; ulo[nu] = ol; uhi[nu] = oh; uc[nu] = 0.5 * (ol + oh); nu++; }
        if (c->has_reachable && gq_isfinite(c->computed)) {
            xs[n] = q + 1 - 0.08; lo[n] = c->reachable[0]; hi[n] = c->reachable[1]; cv[n] = c->computed;
            n++;
        } else if (gq_isfinite(c->computed)) {
            xo[no] = q + 1 - 0.08; co[no] = c->computed; no++;
        }
        if (gq_isfinite(c->reference)) { xr[nr] = q + 1 + 0.24; ref[nr] = c->reference; nr++; }
        size_t l = strlen(cap);
        part[0] = 0;
        if (has_free) gq_sfmt(part + strlen(part), sizeof part - strlen(part),
                              "model class as stated %.5g..%.5g, ", fl, fh);
        if (c->has_reachable)
            gq_sfmt(part + strlen(part), sizeof part - strlen(part), "reached by admissible inputs %.5g..%.5g, ",
                    c->reachable[0], c->reachable[1]);
        else if (c->role == GQ_ROLE_CALIBRATION)
            gq_sfmt(part + strlen(part), sizeof part - strlen(part), "the calibration target (admissible "
                    "inputs reproduce it), ");
        if (has_outer) gq_sfmt(part + strlen(part), sizeof part - strlen(part),
                               "rigorous outer bound %.5g..%.5g, ", ol, oh);
        gq_sfmt(cap + l, sizeof cap - l, "%s%d = %s: %sthis model %.5g, paper %.5g", l ? "; " : "", q + 1,
                names[q], part, c->computed, c->reference);
    }
    if (n == 0 && nf == 0) return 0;
    /* a second panel: static II alone, on the scale of its excess (the paper's
    ** point against the outer bound's lower end) */
    int zoom = 0;
    double zy = 1.0;
    for (int i = 0; i < n; i++) if (xs[i] > 1.5 && xs[i] < 2.5) { zoom = 1; zy = fmax(zy, cv[i]); }
    for (int i = 0; i < nr; i++) if (xr[i] > 1.5 && xr[i] < 2.5) zy = fmax(zy, ref[i]);
    gq_plot *p = gq_plot_alloc(zoom ? 2 : 1, 1, FIG_W_IN, zoom ? 5.6 : 3.4);
    if (!p) return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    gq_plot_labels(p, NULL, "coefficient: 1 static I, 2 static II, 3 dynamic I, 4 dynamic II",
                   "load sharing coefficient [-]");
    gq_plot_integer_xticks(p, 1);
    gq_plot_xlim(p, 0.5, 4.5);
    gq_plot_style sf = gq_plot_style_marker(7, GQ_MARK_NONE, 0);
    gq_plot_style sb = gq_plot_style_marker(0, GQ_MARK_CIRCLE, 1);
    gq_plot_style so = gq_plot_style_marker(0, GQ_MARK_CIRCLE, 0);
    gq_plot_style su = gq_plot_style_marker(2, GQ_MARK_NONE, 0);
    gq_plot_style sr = gq_plot_style_marker(1, GQ_MARK_DIAMOND, 1);
    sr.marker_size_pt = 7;
    int rc = 0;
    if (nf) rc = gq_plot_errorbars(p, nf, xf, fc, flo, fhi, "model class as stated (every torque)", &sf);
    if (!rc && n)
        rc = gq_plot_errorbars(p, n, xs, cv, lo, hi, "reached by admissible inputs; marker: this model", &sb);
    if (!rc && no) rc = gq_plot_line(p, no, xo, co, "this model", &so);
    if (!rc && nu) rc = gq_plot_errorbars(p, nu, xu, uc, ulo, uhi, "rigorous outer bound", &su);
    if (!rc && nr) rc = gq_plot_line(p, nr, xr, ref, "paper", &sr);
    if (!rc) rc = gq_plot_hline(p, 1.0, "equal sharing", NULL);
    gq_plot_legend(p, GQ_LEGEND_AUTO);
    if (!rc && zoom) {   /* the same series, static II's range only */
        rc = gq_plot_select(p, 1);
        gq_plot_labels(p, "static II on the scale of its excess", "coefficient 2, static II",
                       "load sharing coefficient [-]");
        gq_plot_xlim(p, 1.6, 2.4);
        gq_plot_ylim(p, 1.0, 1.0 + 1.15 * (zy - 1.0));
        gq_plot_integer_xticks(p, 1);
        if (!rc && nf) rc = gq_plot_errorbars(p, nf, xf, fc, flo, fhi, NULL, &sf);
        if (!rc && n) rc = gq_plot_errorbars(p, n, xs, cv, lo, hi, NULL, &sb);
        if (!rc && nu) rc = gq_plot_errorbars(p, nu, xu, uc, ulo, uhi, NULL, &su);
        if (!rc && nr) rc = gq_plot_line(p, nr, xr, ref, NULL, &sr);
        for (int i = 0; i < nu && !rc; i++)
            if (xu[i] > 1.5 && xu[i] < 2.5) rc = gq_plot_hline(p, ulo[i], "outer bound's lower end", NULL);
        gq_plot_legend(p, GQ_LEGEND_AUTO);
    }
    if (rc) { gq_plot_free(p); return gq_error_set(x->err, rc, NULL, 0, NULL, "reachable figure"); }
    char full[2000];
    gq_sfmt(full, sizeof full, "Reachable sets of the load-sharing coefficients. Per coefficient, left to "
            "right: the model class as stated in model.ini [loadshare] (every phase of every eccentricity, "
            "the support readings, every torque of the range; static only), the values admissible inputs "
            "reach (static: only inputs that reproduce the one load calibration's target are admissible, "
            "loadshare_static.reachable_condition; the dynamic ones where the dynamic analysis publishes "
            "them), the rigorous outer bound of every admissible input, and the paper's value. A paper value "
            "outside the outer bar is reached by no admissible input. Lower panel: static II alone, on the scale of "
            "its excess. %s.", cap);
    rc = save_plot(x, p, "loadshare_reachable", "loadshare_static", full, FIG_W_IN, zoom ? 5.6 : 3.4);
    return rc;
}

/* ------------------------------------------------------------ validation uncertainty */

/* The check's tolerance in the unit of E (0 when it has none): the deviation
** is proportional to E for scalar and frequency checks; a MAC's band is
** E >= min_mac - 1. */
static double tol_in_E(const gq_check *c)
{
    if (!strcmp(c->kind, "mac")) return 1.0 - c->tolerance;
    if (!strcmp(c->kind, "subspace") || !gq_isfinite(c->deviation) || !gq_isfinite(c->tolerance)) return 0.0;
    if (c->deviation != 0.0) return fabs(c->E * c->tolerance / c->deviation);
    return gq_isfinite(c->reference) && c->reference != 0.0 && strncmp(c->tol_desc, "abs", 3)
               ? fabs(c->tolerance * c->reference) : c->tolerance;
}

/* E with its +-2 u_val bar per prediction, both over the check's tolerance,
** against the band +-1 (ASME V&V 20 read beside the verdict). */
static int fig_uncertainty(figctx *x)
{
    if (!x->k) return 0;
    int n = 0;
    for (int i = 0; i < x->k->n; i++) {
        const gq_check *c = &x->k->c[i];
        n += c->role == GQ_ROLE_PREDICTION && gq_isfinite(c->E) && gq_isfinite(c->u_val) && tol_in_E(c) > 0;
    }
    if (n == 0) return 0;
    double *xs = malloc((size_t)n * 6 * sizeof *xs);
    if (!xs) { free(xs); return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
    double *y = xs + n, *lo = y + n, *hi = lo + n, *xl = hi + n, *yl = xl + n;
    int m = 0, nl = 0;
    char first_id[GQ_KEY_LEN] = "", last_id[GQ_KEY_LEN] = "";
    for (int i = 0; i < x->k->n; i++) {
        const gq_check *c = &x->k->c[i];
        double t = tol_in_E(c);
        if (!(c->role == GQ_ROLE_PREDICTION && gq_isfinite(c->E) && gq_isfinite(c->u_val) && t > 0)) continue;
        xs[m] = m + 1;
        y[m] = c->E / t;
        lo[m] = (c->E - 2.0 * c->u_val) / t;
        hi[m] = (c->E + 2.0 * c->u_val) / t;
        if (c->u_missing) { xl[nl] = m + 1; yl[nl] = y[m]; nl++; }
        if (!m) gq_sfmt(first_id, sizeof first_id, "%s", c->id);
        gq_sfmt(last_id, sizeof last_id, "%s", c->id);
        m++;
    }
    gq_plot *p = gq_plot_alloc(1, 1, FIG_W_IN, 3.4);
    if (!p) { free(xs); return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
    gq_plot_labels(p, NULL, "prediction (row of the uncertainty table)", "E / tolerance [-]");
    gq_plot_integer_xticks(p, 1);
    gq_plot_xlim(p, 0.5, m + 0.5);
    double band[3] = { 0.70, 0.86, 0.70 };
    gq_plot_style sb = gq_plot_style_marker(0, GQ_MARK_CIRCLE, 1);
    gq_plot_style sm = gq_plot_style_marker(5, GQ_MARK_CIRCLE, 0);
    sm.marker_size_pt = 9;
    int rc = gq_plot_hband(p, -1.0, 1.0, "tolerance band", band);
    if (!rc) rc = gq_plot_errorbars(p, m, xs, y, lo, hi, "E +- 2 u_val", &sb);
    if (!rc && nl) rc = gq_plot_line(p, nl, xl, yl, "u_val a lower bound (a component missing)", &sm);
    if (!rc) rc = gq_plot_hline(p, 0.0, NULL, NULL);
    gq_plot_legend(p, GQ_LEGEND_AUTO);
    if (rc) { gq_plot_free(p); free(xs); return gq_error_set(x->err, rc, NULL, 0, NULL, "uncertainty figure"); }
    char *full = malloc(9000);
    if (!full) { gq_plot_free(p); free(xs); return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
    gq_sfmt(full, 9000, "Comparison error E = S - D of each independent prediction with its bar of +-2 u_val (ASME V&V "
            "20-2009), both over the check's tolerance in E's unit, against the tolerance band +-1 (a MAC: its lower "
            "edge only). A bar that misses the band: the known uncertainties cannot make it pass. Open circles: u_val "
            "a lower bound. Numbered as the rows of the table of the validation uncertainty (%d predictions: 1 = %s, "
            "%d = %s).", m, first_id, m, last_id);
    rc = save_plot(x, p, "validation_uncertainty", "summary", full, FIG_W_IN, 3.4);   /* takes p */
    free(full);
    free(xs);
    return rc;
}

/* Hull [lo, hi] of a reachable-set value: a 2-vector, or a k x 2 table of
** disjoint intervals (a union over support readings). 0 when not such a value. */
static int interval_hull(const gq_value *v, double *lo, double *hi)
{
    if (!v || !v->data) return 0;
    int k = v->nrow * v->ncol == 2 ? 1 : v->ncol == 2 ? v->nrow : 0;
    if (k < 1 || !gq_isfinite(v->data[0]) || !gq_isfinite(v->data[2 * k - 1])) return 0;
    *lo = v->data[0];
    *hi = v->data[2 * k - 1];
    return 1;
}

/* The dynamic coefficients one by one (each stage's coefficient and the
** twelve per-planet values of sec. VI.B): per support reading of the model
** class the range its admissible inputs reach (inner bound,
** loadshare_dynamic.Q_reachable_by_<reading>; one reading: Q_reachable), the
** rigorous outer bound of the union (Q_reachable_outer), this model's value
** (on the model reading's bar) and the paper's. */
static int fig_reachable_dynamic(figctx *x)
{
    if (!x->k || !x->m) return 0;
    enum { MAXQ = GQ_MAX_STAGES * (1 + 2 * GQ_MAX_PLANETS), MAXR = 4 };
    /* the support readings: the per-reading keys of the first coefficient, in their order */
    char rd[MAXR][24];
    int nrd = 0;
    {
        const char *pre = "loadshare_dynamic.s1_max_reachable_by_";
        size_t pl = strlen(pre);
        for (int i = 0; i < x->r->n && nrd < MAXR; i++)
            if (strncmp(x->r->v[i].key, pre, pl) == 0) gq_sfmt(rd[nrd++], sizeof rd[0], "%s", x->r->v[i].key + pl);
    }
    int nbar = nrd > 0 ? nrd : 1;
    double xs[MAXQ], olo[MAXQ], ohi[MAXQ], xr[MAXQ], ref[MAXQ];
    double bx[MAXR][MAXQ], blo[MAXR][MAXQ], bhi[MAXR][MAXQ], bc[MAXR][MAXQ];
    double tx[MAXR][MAXQ], tlo[MAXR][MAXQ], thi[MAXR][MAXQ];   /* each reading's rigorous outer bound */
    int nb[MAXR] = {0}, nt[MAXR] = {0};
    int n = 0, nr = 0, pos = 0;
    const double dx = 0.5 / (nbar + 2);   /* outer bar, the readings' bars, the paper's point */
    for (int j = 0; j < x->m->n_stages; j++)
        for (int a = -1; a < 2 * x->m->n_planets[j]; a++) {
            char q[96], key[128];
            int np = x->m->n_planets[j];
            if (a < 0) gq_sfmt(q, sizeof q, "loadshare_dynamic.s%d_max", j + 1);
            else gq_sfmt(q, sizeof q, "loadshare_dynamic.s%d_%s_pi_%d", j + 1, a < np ? "sun" : "ring", a % np + 1);
            pos++;
            const gq_check *c = NULL;
            for (int i = 0; i < x->k->n; i++)
                if (strcmp(x->k->c[i].quantity, q) == 0) c = &x->k->c[i];
            gq_sfmt(key, sizeof key, "%s_reachable_outer", q);
            double ol, oh;
            if (!c || !c->has_reachable || !gq_isfinite(c->computed) ||
                !interval_hull(gq_results_get(x->r, key), &ol, &oh))
                continue;
            double x0 = pos - 0.5 + dx;
            xs[n] = x0; olo[n] = ol; ohi[n] = oh;
            for (int r = 0; r < nbar; r++) {
                double l = c->reachable[0], h = c->reachable[1];
                if (nrd > 0) {
                    gq_sfmt(key, sizeof key, "%s_reachable_by_%s", q, rd[r]);
                    if (!interval_hull(gq_results_get(x->r, key), &l, &h)) continue;
                }
                int first = r == 0;   /* the model reading (the analysis' own) comes first */
                bx[r][nb[r]] = x0 + (r + 1) * dx;
                blo[r][nb[r]] = l;
                bhi[r][nb[r]] = h;
                bc[r][nb[r]] = first ? c->computed : 0.5 * (l + h);
                gq_sfmt(key, sizeof key, "%s_reachable_outer_by_%s", q, rd[r]);
                if (nrd > 1 && interval_hull(gq_results_get(x->r, key), &tlo[r][nt[r]], &thi[r][nt[r]]))
                    tx[r][nt[r]++] = bx[r][nb[r]];
                nb[r]++;
            }
            if (gq_isfinite(c->reference)) { xr[nr] = x0 + (nbar + 1) * dx; ref[nr] = c->reference; nr++; }
            n++;
        }
    if (n == 0) return 0;
    gq_plot *p = gq_plot_alloc(1, 1, FIG_W_IN, 3.6);
    if (!p) return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    gq_plot_labels(p, NULL, "coefficient (numbered in the caption)", "dynamic load sharing coefficient [-]");
    double ytop = 1.0;
    for (int i = 0; i < n; i++) ytop = fmax(ytop, ohi[i]);
    gq_plot_ylim(p, 0.99, 1.0 + 1.7 * (ytop - 1.0));   /* room for the legend above the bars */
    gq_plot_integer_xticks(p, 1);
    gq_plot_xlim(p, 0.5, pos + 0.5);
    gq_plot_style so = gq_plot_style_marker(2, GQ_MARK_NONE, 0);
    gq_plot_style sr = gq_plot_style_marker(1, GQ_MARK_DIAMOND, 1);
    sr.marker_size_pt = 7;
    double co[MAXQ];
    for (int i = 0; i < n; i++) co[i] = 0.5 * (olo[i] + ohi[i]);
    int rc = gq_plot_errorbars(p, n, xs, co, olo, ohi, "hull of the rigorous outer bounds (left)", &so);
    static const int color[MAXR] = {0, 4, 5, 6};
    for (int r = 0; r < nbar && !rc; r++) {
        if (nb[r] == 0) continue;
        char label[96];
        if (nrd == 0) gq_sfmt(label, sizeof label, "reached by admissible inputs; marker: this model");
        else if (r == 0) gq_sfmt(label, sizeof label, "reached, supports %s; marker: this model", rd[r]);
        else if (strncmp(rd[r], "aniso", 5) == 0)
            gq_sfmt(label, sizeof label, "reached, supports with %s %% of the x/y difference", rd[r] + 5);
        else if (strncmp(rd[r], "carrier", 7) == 0 || strncmp(rd[r], "ring", 4) == 0 || strncmp(rd[r], "sun", 3) == 0) {
            size_t w = strcspn(rd[r], "0123456789");
            gq_sfmt(label, sizeof label, "reached, %.*s with %s %% of its x/y difference", (int)w, rd[r], rd[r] + w);
        }
        else gq_sfmt(label, sizeof label, "reached, supports %s", rd[r]);
        gq_plot_style sb = gq_plot_style_marker(color[r], r == 0 ? GQ_MARK_CIRCLE : GQ_MARK_NONE, 1);
        rc = gq_plot_errorbars(p, nb[r], bx[r], bc[r], blo[r], bhi[r], label, &sb);
        if (!rc && nt[r] > 0) {   /* the reading's own outer bound: open triangles at its ends */
            gq_plot_style st = gq_plot_style_marker(color[r], GQ_MARK_TRIANGLE, 0);
            st.marker_size_pt = 3.5;
            rc = gq_plot_line(p, nt[r], tx[r], tlo[r], r == 0 ? "outer bound per reading (triangles)" : NULL, &st);
            if (!rc) rc = gq_plot_line(p, nt[r], tx[r], thi[r], NULL, &st);
        }
    }
    if (!rc && nr) rc = gq_plot_line(p, nr, xr, ref, "paper (right)", &sr);
    if (!rc) rc = gq_plot_hline(p, 1.0, "equal sharing", NULL);
    gq_plot_legend(p, GQ_LEGEND_NW);
    if (rc) { gq_plot_free(p); return gq_error_set(x->err, rc, NULL, 0, NULL, "dynamic reachable figure"); }
    char full[1600];
    if (nrd > 1)
        gq_sfmt(full, sizeof full, "Dynamic load sharing over the model class (every phase, the admissible "
                "torques: those of the inputs that reproduce the load calibration when the case declares one, "
                "else the torque range of [loadshare]; the support readings of dynamic_reachable_supports: "
                "model = the case's bearings, isotropic = k_x = k_y = their mean, anisoNN = NN %% of the x/y "
                "difference kept, carrierNN (ringNN, sunNN) the same for that member alone): per reading a bar of the range its admissible inputs reach, its own rigorous "
                "outer bound as open triangles at its ends, left the hull of the readings' rigorous outer bounds "
                "(their union can have gaps). Paper inside a reading's bar: reached by that reading's inputs; "
                "outside every reading's triangles: reached by no input, even inside the hull; otherwise "
                "undecided. x runs stage by stage: the stage's coefficient, then its sun meshes "
                "and its ring meshes planet by planet (values: the check table, and this figure's CSV).");
    else
        gq_sfmt(full, sizeof full, "Dynamic load sharing over the model class (every phase, the admissible "
                "torques: those of the inputs that reproduce the load calibration when the case declares one, "
                "else the torque range of [loadshare]; supports as in the model): inner bar the range admissible inputs reach, outer "
                "(left) bar the rigorous bound. Paper outside the outer bar: reached by no input; between the "
                "bars: undecided. x runs stage by stage: the stage's coefficient, then its sun meshes and its "
                "ring meshes planet by planet (values: the check table, and this figure's CSV).");
    return save_plot(x, p, "loadshare_dynamic_reachable", "loadshare_dynamic", full, FIG_W_IN, 3.6);
}

/* ------------------------------------------------------------ 3-D mode shapes (fig. 9) */

/* Modes a mac/subspace check names: argmax of its MAC rows, or the note's
** "computed mode N" / "pair A/B" / "modes A (...) and B". */
static int check_modes(const gq_check *c, int *modes, int max)
{
    int n = 0;
    if (mac_valid(c)) {
        for (int r = 0; r < c->n_mac_rows && n < max; r++) {
            int a = 0;
            for (int q = 1; q < c->n_mac_modes; q++) if (c->mac_row[r][q] > c->mac_row[r][a]) a = q;
            modes[n++] = a;
        }
        return n;
    }
    const char *p = strstr(c->note, "computed mode");
    if (!p) p = strstr(c->note, "pair ");
    for (; p && *p && n < max; p++) {
        if (isdigit((unsigned char)*p)) {
            modes[n++] = atoi(p) - 1;
            while (isdigit((unsigned char)*p)) p++;
            if (*p != '/' && strncmp(p, " (", 2) != 0) break;
            if (*p == ' ') { p = strstr(p, " and "); if (!p) break; }
        }
    }
    return n;
}

/* The mode the check evaluated (its note's "computed mode N" or "pair A/B",
** 0-based), -1 when the note does not say. */
static int evaluated_mode(const gq_check *c)
{
    const char *p = strstr(c->note, "computed mode ");
    if (p) return atoi(p + 14) - 1;
    p = strstr(c->note, "pair ");
    return p ? atoi(p + 5) - 1 : -1;
}

/* What a figure of mode k says about the shape check c that names it: this
** mode's own MAC with the reference shape (never the MAC of another mode),
** which mode the check compares, and whether the reference was a
** calibration target. */
static void mode_check_note(const gq_check *c, int k, char *out, size_t n)
{
    int ev = evaluated_mode(c);
    int is_mac = strcmp(c->kind, "mac") == 0;
    const char *role = c->role == GQ_ROLE_CALIBRATION ? " (a calibration target: the fit, not a prediction)" : "";
    double own = NAN;
    if (mac_valid(c) && k < c->n_mac_modes)
        for (int r = 0; r < c->n_mac_rows; r++) own = gq_isfinite(own) && own > c->mac_row[r][k] ? own : c->mac_row[r][k];
    if (ev == k || (!is_mac && !gq_isfinite(own))) {
        gq_sfmt(out, n, " Compared with reference shape %s%s (%s): %s %.3g, %s.", c->id, role, c->source,
                is_mac ? "MAC" : "principal angle", c->computed, gq_verdict_name(c->verdict));
    } else if (ev >= 0) {
        gq_sfmt(out, n, " Its MAC with reference shape %s%s is %.3g, the highest of the computed modes; the check "
                "compares mode %d instead (%s %.3g, %s).", c->id, role, own, ev + 1,
                is_mac ? "MAC" : "principal angle", c->computed, gq_verdict_name(c->verdict));
    } else {
        gq_sfmt(out, n, " Its MAC with reference shape %s%s is %.3g.", c->id, role, own);
    }
}

/* Plan the 3-D mode shapes: which modes (the first 12 and every mode a
** shape check names), their titles and captions; drawn by draw_modes. */
static int fig_modeshapes(figctx *x)
{
    const gq_value *v = gq_results_get(x->r, "modal.shapes_unit");
    if (!v || !v->data || !x->c || v->nrow < 1 || v->ncol < 1) return 0;
    int ndof = v->nrow, nm = v->ncol;
    const char *const *names = (const char *const *)v->row_names;
    if (!names && x->m && x->m->ndof == ndof) {
        x->mode_names_owned = calloc((size_t)ndof, sizeof *x->mode_names_owned);
        if (!x->mode_names_owned) return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        for (int i = 0; i < ndof; i++) x->mode_names_owned[i] = x->m->coord[i];
        names = x->mode_names_owned;
    }
    if (!names) return 0;
    x->mode_names = names;
    /* which modes: the first 12 and every mode a shape check names */
    char want[GQ_CHECK_MAC_MODES * 2 + 64];
    int nwant = nm < (int)sizeof want ? nm : (int)sizeof want;
    memset(want, 0, sizeof want);
    for (int q = 0; q < nwant && q < 12; q++) want[q] = 1;
    const gq_check *named_by[sizeof want] = {0};
    for (int i = 0; x->k && i < x->k->n; i++) {
        const gq_check *c = &x->k->c[i];
        if (strcmp(c->kind, "mac") && strcmp(c->kind, "subspace")) continue;
        int ms[9], n = check_modes(c, ms, 8);
        ms[n++] = evaluated_mode(c);   /* the mode the check compared, beside its best matches */
        for (int q = 0; q < n; q++)
            if (ms[q] >= 0 && ms[q] < nwant) { want[ms[q]] = 1; if (!named_by[ms[q]]) named_by[ms[q]] = c; }
    }
    int W = x->c->n_stages <= 1 ? 520 : x->c->n_stages == 2 ? 800 : 380 * x->c->n_stages;
    if (W > 1600) W = 1600;
    x->mode_w = W;
    const gq_value *fv = gq_results_get(x->r, "modal.frequencies_hz");
    const gq_value *tv = gq_results_get(x->r, "modal.type");
    const gq_value *sv = gq_results_get(x->r, "modal.stage");
    const gq_value *mv = gq_results_get(x->r, "modal.multiplicity");
    int nfig = 0;
    for (int k = 0; k < nwant && nfig < MAX_MODE_FIGS; k++) {
        if (!want[k]) continue;
        double f = fv && fv->data && k < fv->nrow * fv->ncol ? fv->data[k] : NAN;
        int type = tv && tv->data && k < tv->nrow * tv->ncol ? (int)lround(tv->data[k]) : -1;
        int st = sv && sv->data && k < sv->nrow * sv->ncol ? (int)lround(sv->data[k]) : 0;
        int mult = mv && mv->data && k < mv->nrow * mv->ncol ? (int)lround(mv->data[k]) : 1;
        char tname[48] = "";
        if (type >= 0) gq_sfmt(tname, sizeof tname, "%s", gq_mode_type_name(type));
        if (x->nmj == x->capmj) {
            int nc = x->capmj ? 2 * x->capmj : 16;
            mode_job *nj = realloc(x->mj, (size_t)nc * sizeof *nj);
            if (!nj) return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
            x->mj = nj;
            x->capmj = nc;
        }
        mode_job *j = &x->mj[x->nmj];
        j->k = k;
        j->reuse = 0;
        gq_sfmt(j->title, sizeof j->title, "Mode %d  \u00b7  %.5g Hz%s%s%s%s", k + 1, f,
                 tname[0] ? "  \u00b7  " : "", tname, st > 0 ? ", stage " : "", st > 0 ? roman(st) : "");
        char id[64];
        gq_sfmt(id, sizeof id, "modeshape_%02d", k + 1);
        gq_figure *g = add_fig(x, id, "modal", GQ_FIG_MODESHAPE);
        if (!g) return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        j->fig = x->out->n - 1;
        x->nmj++;
        gq_sfmt(g->png_path, sizeof g->png_path, "%s/%s.png", x->dir, id);
        g->width_px = W;
        g->height_px = 420;
        g->order = k + 1;
        char extra[480] = "";
        if (named_by[k]) mode_check_note(named_by[k], k, extra, sizeof extra);
        gq_sfmt(g->caption, sizeof g->caption,
                 "Mode %d, %.5g Hz%s%s%s%s. Dashed: undeformed; solid: deformed, coloured by each body's "
                 "displacement relative to the largest; the line on each body shows its rotation u/r.%s%s",
                 k + 1, f, tname[0] ? ", " : "", tname, st > 0 ? " mode of stage " : "", st > 0 ? roman(st) : "",
                 mult > 1 ? " One of a repeated root: any rotation within its group is an equally valid shape." : "",
                 extra);
        nfig++;
    }
    return 0;
}

#define MODE_H 420
#define MODE_SS 2

/* The renderer of fc when it has one of the mode shapes' size, else a new
** one (*own set: the caller frees it). */
static gq_ms3d *mode_renderer(const gq_figcache *fc, int w, int *own, gq_error *err)
{
    int ww, hh;
    *own = 0;
    if (fc && fc->ms && gq_ms3d_pixels(fc->ms, &ww, &hh, NULL) && ww == w && hh == MODE_H) return fc->ms;
    *own = 1;
    return gq_ms3d_alloc(w, MODE_H, MODE_SS, err);
}

/* Draw the planned mode shapes in order with one OSMesa context (one
** thread; fc's when it has one). rc of the first failure, err filled. */
static int draw_modes(const figctx *x, const gq_figcache *fc, gq_error *err)
{
    if (x->nmj == 0) return GQ_OK;
    const gq_value *v = gq_results_get(x->r, "modal.shapes_unit");
    int ndof = v->nrow, nm = v->ncol, own = 0;
    gq_ms3d *r = mode_renderer(fc, x->mode_w, &own, err);
    if (!r) return err && err->code ? err->code : GQ_EIO;
    double *shape = malloc((size_t)ndof * sizeof *shape);
    int rc = shape ? 0 : gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    for (int j = 0; !rc && j < x->nmj; j++) {
        const mode_job *mj = &x->mj[j];
        if (mj->reuse) continue;
        for (int i = 0; i < ndof; i++) shape[i] = v->data[i * nm + mj->k];
        rc = gq_ms3d_render(r, x->c, x->mode_names, ndof, shape, 0.0, mj->title, err);
        if (!rc) rc = gq_ms3d_write_png(r, x->out->f[mj->fig].png_path, err);
    }
    free(shape);
    if (own) gq_ms3d_free(r);
    return rc;
}

/* ------------------------------------------------------------ generic curves */

static int is_curve(const gq_value *v)
{
    if (!v->data || !v->col_names || v->row_names || v->ncol < 2 || v->nrow < 8) return 0;
    const char *nm = strchr(v->key, '.');
    nm = nm ? nm + 1 : v->key;
    if (strstr(nm, "table") || strstr(nm, "phases") || strstr(nm, "harmonics")) return 0;
    for (int r = 1; r < v->nrow; r++)
        if (!(v->data[r * v->ncol] >= v->data[(r - 1) * v->ncol])) return 0;
    return 1;
}

/* Plot indices: every row, or min/max per bucket when there are many. */
static int decimate(const gq_value *v, int col, double *xs, double *ys, int maxpts)
{
    int n = v->nrow, nc = v->ncol;
    if (n <= maxpts) {
        for (int r = 0; r < n; r++) { xs[r] = v->data[r * nc]; ys[r] = v->data[r * nc + col]; }
        return n;
    }
    int nb = maxpts / 2, k = 0;
    for (int b = 0; b < nb; b++) {
        int r0 = (int)((long)b * n / nb), r1 = (int)((long)(b + 1) * n / nb);
        int imin = r0, imax = r0;
        for (int r = r0; r < r1; r++) {
            if (v->data[r * nc + col] < v->data[imin * nc + col]) imin = r;
            if (v->data[r * nc + col] > v->data[imax * nc + col]) imax = r;
        }
        int a = imin < imax ? imin : imax, c2 = imin < imax ? imax : imin;
        xs[k] = v->data[a * nc]; ys[k] = v->data[a * nc + col]; k++;
        xs[k] = v->data[c2 * nc]; ys[k] = v->data[c2 * nc + col]; k++;
    }
    return k;
}

/* A column name taken apart: "s1.xi_2 max [m^2/Hz]" -> stage 1, symbol
** "xi", planet 2, rest "max", unit "m^2/Hz". */
typedef struct colinfo { int stage; char sym[48]; int planet; char rest[64]; char unit[32]; } colinfo;

static void col_parse(const char *name, colinfo *ci)
{
    memset(ci, 0, sizeof *ci);
    char stem[128];
    col_stem(name, stem, sizeof stem);
    col_unit(name, ci->unit, sizeof ci->unit);
    const char *p = stem;
    if (p[0] == 's' && isdigit((unsigned char)p[1])) {
        const char *d = p + 1;
        while (isdigit((unsigned char)*d)) d++;
        if (*d == '.') { ci->stage = atoi(p + 1); p = d + 1; }
    }
    const char *sp = strchr(p, ' ');
    char tok[64];
    gq_sfmt(tok, sizeof tok, "%.*s", sp ? (int)(sp - p) : (int)strlen(p), p);
    if (sp) gq_sfmt(ci->rest, sizeof ci->rest, "%s", sp + 1);
    char *u = strrchr(tok, '_');
    if (u && u[1] && strspn(u + 1, "0123456789") == strlen(u + 1)) {
        ci->planet = atoi(u + 1);
        *u = 0;
    }
    gq_sfmt(ci->sym, sizeof ci->sym, "%s", tok);
}

/* Units as printed: m^2/Hz -> m²/Hz. */
static void pretty_unit(const char *u, char *out, size_t n)
{
    static const char *const from[] = {"^-1/2", "^-1", "^-2", "^2", "^3", "^4"};
    static const char *const to[] = {"\u207b\u00b9\u2044\u00b2", "\u207b\u00b9", "\u207b\u00b2", "\u00b2", "\u00b3", "\u2074"};
    size_t k = 0;
    for (const char *p = u; *p && k + 8 < n;) {
        int done = 0;
        for (size_t t = 0; t < sizeof from / sizeof from[0]; t++) {
            size_t L = strlen(from[t]);
            if (!strncmp(p, from[t], L)) {
                size_t m = strlen(to[t]);
                memcpy(out + k, to[t], m);
                k += m;
                p += L;
                done = 1;
                break;
            }
        }
        if (!done) out[k++] = *p++;
    }
    out[k] = 0;
}

static const char *quantity_of_unit(const char *u, int psd)
{
    if (psd) return "PSD";
    if (!strcmp(u, "m")) return "displacement";
    if (!strcmp(u, "m/s^2") || !strcmp(u, "g")) return "acceleration";
    if (!strcmp(u, "N")) return "force";
    if (!strcmp(u, "N/m")) return "stiffness";
    if (!strcmp(u, "-")) return "coefficient";
    if (!strcmp(u, "Hz")) return "frequency";
    return "value";
}

/* Legend label and colour of column col among the panel's columns. */
static void series_label(const colinfo *ci, int multi_stage, int *color, char *out, size_t n)
{
    int envelope_low = !strcmp(ci->rest, "min") || !strcmp(ci->rest, "lower") || !strcmp(ci->rest, "lo");
    int envelope = envelope_low || !strcmp(ci->rest, "max") || !strcmp(ci->rest, "upper") || !strcmp(ci->rest, "hi");
    char sym[96];
    pretty(ci->sym, sym, sizeof sym);
    if (!strcmp(ci->sym, "input")) { *color = 6; gq_sfmt(out, n, "input"); return; }
    if (ci->planet > 0) {
        *color = ci->planet - 1 + (multi_stage && ci->stage > 1 ? 3 * (ci->stage - 1) : 0);
        char st[24] = "";
        if (multi_stage && ci->stage > 0) gq_sfmt(st, sizeof st, "stage %s ", roman(ci->stage));
        if (envelope_low) out[0] = 0;            /* one legend entry per envelope */
        else if (envelope || !ci->rest[0]) gq_sfmt(out, n, "%splanet %d", st, ci->planet);
        else gq_sfmt(out, n, "%splanet %d %s", st, ci->planet, ci->rest);
        return;
    }
    char st[24] = "";
    if (multi_stage && ci->stage > 0) gq_sfmt(st, sizeof st, "stage %s ", roman(ci->stage));
    if (ci->rest[0]) gq_sfmt(out, n, "%s%s %s", st, sym, ci->rest);
    else gq_sfmt(out, n, "%s%s", st, sym);
}

/* The y label of a panel: the common symbol, or the quantity of the unit. */
static void y_label(const colinfo *ci, int nc, int psd, char *out, size_t n)
{
    int same = 1;
    for (int i = 1; i < nc; i++) if (strcmp(ci[i].sym, ci[0].sym)) same = 0;
    char u[48], sym[96];
    pretty_unit(ci[0].unit, u, sizeof u);
    pretty(ci[0].sym, sym, sizeof sym);
    const char *q = same && strcmp(ci[0].sym, "input") ? sym : quantity_of_unit(ci[0].unit, psd);
    char whole[200];
    if (nc == 1 && ci[0].rest[0] && strcmp(ci[0].sym, "input")) {
        /* one column named by a phrase ("ARKODE vs LTI envelope deviation"): the whole phrase */
        gq_sfmt(whole, sizeof whole, "%s %s", sym, ci[0].rest);
        q = whole;
    }
    if (same && psd && strcmp(q, "PSD")) {
        char t[128];
        gq_sfmt(t, sizeof t, "%s PSD", q);
        if (u[0]) gq_sfmt(out, n, "%s [%s]", t, u); else gq_sfmt(out, n, "%s", t);
        return;
    }
    if (u[0]) gq_sfmt(out, n, "%s [%s]", q, u);
    else gq_sfmt(out, n, "%s", q);
}

static int is_psd(const gq_value *v)
{
    char ux[32], uy[32];
    col_unit(v->col_names[0], ux, sizeof ux);
    col_unit(v->col_names[1], uy, sizeof uy);
    if (strcmp(ux, "Hz") != 0) return 0;
    return strstr(v->key, "psd") || strstr(v->key, "PSD") || strstr(uy, "/Hz");
}

/* One panel of a generic figure: the columns cols of v. */
static void panel_curves(figctx *x, gq_plot *p, const gq_value *v, const int *cols, int nc,
                         const char *mesh_tok, double *xs, double *ys)
{
    char an[64];
    analysis_of(v->key, an, sizeof an);
    colinfo ci[16];
    int stage0 = -1, multi_stage = 0;
    for (int i = 0; i < nc && i < 16; i++) {
        col_parse(v->col_names[cols[i]], &ci[i]);
        if (ci[i].stage && stage0 < 0) stage0 = ci[i].stage;
        if (ci[i].stage && stage0 >= 0 && ci[i].stage != stage0) multi_stage = 1;
    }
    int psd = is_psd(v);
    int bars = strstr(v->key, "hist") != NULL;
    char xl[128], yl[160], xu[48];
    colinfo cx;
    col_parse(v->col_names[0], &cx);
    pretty(cx.sym, xl, sizeof xl);
    pretty_unit(cx.unit, xu, sizeof xu);
    if (cx.rest[0]) { char t[128]; gq_sfmt(t, sizeof t, "%s %s", xl, cx.rest); gq_sfmt(xl, sizeof xl, "%s", t); }
    if (xu[0]) { char t[160]; gq_sfmt(t, sizeof t, "%s [%s]", xl, xu); gq_sfmt(xl, sizeof xl, "%s", t); }
    y_label(ci, nc < 16 ? nc : 16, psd, yl, sizeof yl);
    gq_plot_labels(p, NULL, xl, yl);
    if (psd) {
        int pos = 1;
        for (int r = 0; r < v->nrow && pos; r++)
            for (int i = 0; i < nc; i++) if (!(v->data[r * v->ncol + cols[i]] > 0)) { pos = 0; break; }
        gq_plot_scales(p, GQ_SCALE_LOG, pos ? GQ_SCALE_LOG : GQ_SCALE_LINEAR);
    }
    int nlab = 0;
    for (int i = 0; i < nc; i++) {
        int n = decimate(v, cols[i], xs, ys, 4000);
        char lab[96];
        int color = i;
        series_label(&ci[i < 16 ? i : 15], multi_stage, &color, lab, sizeof lab);
        nlab += lab[0] != 0;
        gq_plot_style s = gq_plot_style_line(color);
        s.line_width_pt = v->nrow > 2000 ? 0.7 : 1.1;
        if (color == 6) s.line_width_pt = 1.3;
        /* past the palette, the colours repeat: a dash tells the curves apart */
        if (color >= GQ_PLOT_NCOLORS && color != 6) s.dash = GQ_DASH_DASHED + (color / GQ_PLOT_NCOLORS - 1) % 3;
        if (bars && nc == 1) {
            double w = v->nrow > 1 ? (v->data[(v->nrow - 1) * v->ncol] - v->data[0]) / (v->nrow - 1) * 0.9 : 1.0;
            gq_plot_bars(p, n, xs, ys, w, NULL, &s, NULL);
        } else gq_plot_line(p, n, xs, ys, lab[0] && nc > 1 ? lab : NULL, &s);
    }
    char uy[32];
    col_unit(v->col_names[cols[0]], uy, sizeof uy);
    int nref = 0;
    if (strncmp(an, "loadshare", 9) == 0 && (strcmp(uy, "-") == 0 || uy[0] == 0) &&
        (strstr(v->key, "omega") || strstr(v->key, "_b"))) {
        gq_plot_style s = gq_plot_style_line(-1);
        s.color = 7;
        s.dash = GQ_DASH_DOTTED;
        s.line_width_pt = 1.0;
        gq_plot_hline(p, 1.0, "equal sharing", &s);
        nref++;
    }
    nref += overlay_checks(x, p, v->key, uy[0] ? uy : "-", mesh_tok);
    gq_plot_legend(p, (nlab + nref) < 2 ? GQ_LEGEND_NONE : GQ_LEGEND_AUTO);
}

/* The input PSD of an analysis (a PSD key with "input" in it), or NULL. */
static const gq_value *input_psd(const gq_results *r, const char *analysis)
{
    size_t L = strlen(analysis);
    for (int i = 0; i < r->n; i++) {
        const gq_value *v = &r->v[i];
        if (strncmp(v->key, analysis, L) || v->key[L] != '.' || !strstr(v->key, "input")) continue;
        if (is_curve(v) && is_psd(v)) return v;
    }
    return NULL;
}

/* A Welch estimate ("<a>.welch_<rest>") is drawn over the spectrum it
** estimates ("<a>.<rest>", the FRF's exact PSD), dashed black: the target the
** time-domain cross-check must meet. Columns are matched by name. */
static int overlay_target_psd(figctx *x, gq_plot *p, const gq_value *v, const int *cols, int nc)
{
    const char *w = strstr(v->key, ".welch_");
    if (!w || !is_psd(v)) return 0;
    char key[GQ_KEY_LEN];
    gq_sfmt(key, sizeof key, "%.*s.%s", (int)(w - v->key), v->key, w + 7);
    const gq_value *t = gq_results_get(x->r, key);
    if (!t || !is_curve(t)) return 0;
    double *xs = malloc((size_t)(t->nrow + 8) * sizeof *xs), *ys = malloc((size_t)(t->nrow + 8) * sizeof *ys);
    if (!xs || !ys) { free(xs); free(ys); return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
    int labelled = 0;
    for (int i = 0; i < nc; i++) {
        for (int c = 1; c < t->ncol; c++) {
            if (strcmp(t->col_names[c], v->col_names[cols[i]]) != 0) continue;
            int n = decimate(t, c, xs, ys, 4000);
            gq_plot_style s = gq_plot_style_line(-1);
            s.dash = GQ_DASH_DASHED;
            s.line_width_pt = 0.8;
            gq_plot_line(p, n, xs, ys, labelled ? NULL : "FRF (exact PSD, the target)", &s);
            labelled = 1;
        }
    }
    free(xs);
    free(ys);
    if (labelled) gq_plot_legend(p, GQ_LEGEND_AUTO);
    return 0;
}

static int fig_generic(figctx *x)
{
    for (int i = 0; i < x->r->n; i++) {
        const gq_value *v = &x->r->v[i];
        if (x->claimed[i] || !is_curve(v)) continue;
        char an[64];
        analysis_of(v->key, an, sizeof an);
        /* the sun/ring partner of this key, if any */
        const gq_value *pair[2] = {v, NULL};
        const char *tok[2] = {NULL, NULL};
        char other[GQ_KEY_LEN];
        const char *ps = strstr(v->key, "_sun_"), *pr = strstr(v->key, "_ring_");
        if (ps || pr) {
            const char *at = ps ? ps : pr;
            gq_sfmt(other, sizeof other, "%.*s%s%s", (int)(at - v->key), v->key, ps ? "_ring_" : "_sun_",
                     at + (ps ? 5 : 6));
            const gq_value *o = gq_results_get(x->r, other);
            tok[0] = ps ? "sun" : "ring";
            if (o && is_curve(o) && !is_claimed(x, other)) {
                pair[1] = o;
                tok[1] = ps ? "ring" : "sun";
                if (pr) { pair[0] = o; pair[1] = v; tok[0] = "sun"; tok[1] = "ring"; }
            }
        }
        claim(x, pair[0]->key);
        if (pair[1]) claim(x, pair[1]->key);
        /* panels: per key of the pair; within a key, xi / eta columns apart,
        ** or one panel per unit */
        typedef struct pan { const gq_value *v; int cols[16]; int nc; const char *tok; char title[96]; } pan;
        pan P[6];
        memset(P, 0, sizeof P);
        int np = 0;
        for (int q = 0; q < 2 && pair[q]; q++) {
            const gq_value *w = pair[q];
            int nxi = 0, neta = 0;
            for (int c2 = 1; c2 < w->ncol; c2++) {
                char st[96];
                col_stem(w->col_names[c2], st, sizeof st);
                if (has_token(st, "xi")) nxi++;
                if (has_token(st, "eta")) neta++;
            }
            if (nxi && neta && np + 2 <= 6) {
                for (int side = 0; side < 2; side++) {
                    pan *a = &P[np++];
                    memset(a, 0, sizeof *a);
                    a->v = w; a->tok = tok[q];
                    for (int c2 = 1; c2 < w->ncol && a->nc < 16; c2++) {
                        char st[96];
                        col_stem(w->col_names[c2], st, sizeof st);
                        if (has_token(st, side ? "eta" : "xi")) a->cols[a->nc++] = c2;
                    }
                    gq_sfmt(a->title, sizeof a->title, "%s", side ? "tangential \u03b7" : "radial \u03be");
                }
                continue;
            }
            /* group columns by unit */
            char units[4][32];
            int nu = 0;
            for (int c2 = 1; c2 < w->ncol; c2++) {
                char u[32];
                col_unit(w->col_names[c2], u, sizeof u);
                int f = -1;
                for (int t = 0; t < nu; t++) if (strcmp(units[t], u) == 0) f = t;
                if (f < 0 && nu < 4 && np + nu < 6) { gq_sfmt(units[nu], 32, "%s", u); f = nu++; }
                if (f < 0) continue;
                pan *a = &P[np + f];
                if (a->nc == 0) { memset(a, 0, sizeof *a); a->v = w; a->tok = tok[q]; }
                if (a->nc < 16) a->cols[a->nc++] = c2;
            }
            np += nu;
        }
        if (pair[1]) {
            for (int t = 0; t < np; t++) {
                char pre[64];
                gq_sfmt(pre, sizeof pre, "(%c) %s", P[t].tok && strcmp(P[t].tok, "ring") == 0 ? 'b' : 'a',
                         P[t].tok && strcmp(P[t].tok, "ring") == 0 ? "ring-planet meshes" : "sun-planet meshes");
                if (P[t].title[0]) {
                    char tmp[96];
                    gq_sfmt(tmp, sizeof tmp, "%s, %s", pre, P[t].title);
                    gq_sfmt(P[t].title, sizeof P[t].title, "%s", tmp);
                } else gq_sfmt(P[t].title, sizeof P[t].title, "%s", pre);
            }
        }
        if (np == 0) continue;
        const gq_value *inp = NULL;
        if (is_psd(v) && !strstr(v->key, "input")) inp = input_psd(x->r, an);
        int rows = np + (inp ? 1 : 0);
        double h = rows == 1 ? 3.0 : rows == 2 ? 4.3 : 1.85 * rows;   /* two 2-panel figures fit a page */
        if (h > 8.6) h = 8.6;
        gq_plot *p = gq_plot_alloc(rows, 1, FIG_W_IN, h);
        int nmax = 0;
        for (int t = 0; t < np; t++) if (P[t].v->nrow > nmax) nmax = P[t].v->nrow;
        if (inp && inp->nrow > nmax) nmax = inp->nrow;
        double *xs = malloc((size_t)(nmax + 8) * sizeof *xs), *ys = malloc((size_t)(nmax + 8) * sizeof *ys);
        if (!p || !xs || !ys) { gq_plot_free(p); free(xs); free(ys); return gq_error_set(x->err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
        int panel = 0;
        if (inp) {
            int ic[15], nic = 0;
            for (int c2 = 1; c2 < inp->ncol && nic < 15; c2++) ic[nic++] = c2;
            gq_plot_select(p, panel++);
            panel_curves(x, p, inp, ic, nic, NULL, xs, ys);
            gq_plot_labels(p, "input PSD", NULL, NULL);
        }
        for (int t = 0; t < np; t++) {
            gq_plot_select(p, panel++);
            panel_curves(x, p, P[t].v, P[t].cols, P[t].nc, P[t].tok, xs, ys);
            if (P[t].title[0]) gq_plot_labels(p, P[t].title, NULL, NULL);
            int rc = overlay_target_psd(x, p, P[t].v, P[t].cols, P[t].nc);
            if (rc) { gq_plot_free(p); free(xs); free(ys); return rc; }
        }
        free(xs);
        free(ys);
        int st = key_stage(v->key);
        char cap[640], fig[64], id[GQ_KEY_LEN + 8], desc[200];
        paper_fig(an, st, pair[0]->key, fig, sizeof fig);
        gq_sfmt(desc, sizeof desc, "%s", pair[0]->desc[0] ? pair[0]->desc : pair[0]->key);
        desc[0] = (char)toupper((unsigned char)desc[0]);
        if (pair[1]) {
            /* "... stage 1 sun meshes (eq. 34)" -> say both */
            gq_sfmt(cap, sizeof cap, "%s; (a) sun-planet and (b) ring-planet meshes.%s%s Data: %s, %s.", desc,
                     inp ? " Top: the input PSD." : "", fig, pair[0]->key, pair[1]->key);
        } else
            gq_sfmt(cap, sizeof cap, "%s.%s%s Data: %s.", desc, inp ? " Top: the input PSD." : "", fig, v->key);
        if (pair[1]) {
            char base[GQ_KEY_LEN];
            gq_sfmt(base, sizeof base, "%s", pair[0]->key);
            char *s2 = strstr(base, "_sun_");
            if (s2) memmove(s2, s2 + 4, strlen(s2 + 4) + 1);
            gq_sfmt(id, sizeof id, "%s", base);
        } else gq_sfmt(id, sizeof id, "%s", v->key);
        int rc = save_plot(x, p, id, an, cap, FIG_W_IN, h);
        if (rc) return rc;
    }
    return 0;
}

/* ------------------------------------------------------------ driver */

static int mkdir_p(const char *dir, gq_error *err)
{
    char tmp[1100];
    gq_sfmt(tmp, sizeof tmp, "%s", dir);
    for (char *p = tmp + 1; *p; p++) {
        if (*p != '/') continue;
        *p = 0;
        if (mkdir(tmp, 0777) != 0 && errno != EEXIST)
            return gq_error_set(err, GQ_EIO, tmp, 0, NULL, "cannot create folder: %s", strerror(errno));
        *p = '/';
    }
    if (mkdir(tmp, 0777) != 0 && errno != EEXIST)
        return gq_error_set(err, GQ_EIO, tmp, 0, NULL, "cannot create folder: %s", strerror(errno));
    return GQ_OK;
}

/* Append the figures of src to dst (src is emptied). */
static int merge(gq_figures *dst, gq_figures *src)
{
    if (src->n == 0) return GQ_OK;
    if (dst->n + src->n > dst->cap) {
        int nc = dst->n + src->n;
        gq_figure *nf = realloc(dst->f, (size_t)nc * sizeof *nf);
        if (!nf) return GQ_ENOMEM;
        dst->f = nf;
        dst->cap = nc;
    }
    memcpy(dst->f + dst->n, src->f, (size_t)src->n * sizeof *src->f);
    dst->n += src->n;
    gq_figures_free_contents(src);
    return GQ_OK;
}

/* The digest of what a mode-shape job draws: size, title, the mode's
** column and the coordinate names (the case is the run's one case). */
static void mode_digest(const figctx *x, const mode_job *j, unsigned char out[32])
{
    const gq_value *v = gq_results_get(x->r, "modal.shapes_unit");
    struct sha256_ctx h;
    sha256_init(&h);
    int hdr[3] = {x->mode_w, v->nrow, v->ncol};
    sha256_update(&h, sizeof hdr, (const uint8_t *)hdr);
    sha256_update(&h, strlen(j->title) + 1, (const uint8_t *)j->title);
    for (int i = 0; i < v->nrow; i++) {
        double q = v->data[i * v->ncol + j->k];
        sha256_update(&h, sizeof q, (const uint8_t *)&q);
        const char *nm = x->mode_names[i] ? x->mode_names[i] : "";
        sha256_update(&h, strlen(nm) + 1, (const uint8_t *)nm);
    }
    sha256_digest(&h, SHA256_DIGEST_SIZE, out);
}

/* The plan of a figure set (step 1 of gq_render_figures), into x->out. */
static int plan(figctx *x)
{
    claim(x, "modal.shapes_unit");
    claim(x, "modal.shapes_mass");
    int rc = fig_stiffness(x);
    if (!rc) rc = fig_stiffness_methods(x);
    if (!rc) rc = fig_frequencies(x);
    if (!rc) rc = fig_freq_vs_mesh(x);
    if (!rc) rc = fig_mac(x);
    if (!rc) rc = fig_shares(x, "modal.kinetic_share", "modal_kinetic_share", "Kinetic energy share per body");
    if (!rc) rc = fig_shares(x, "modal.strain_share", "modal_strain_share", "Strain energy share per spring family");
    if (!rc) rc = fig_reachable(x);
    if (!rc) rc = fig_uncertainty(x);
    if (!rc) rc = fig_reachable_dynamic(x);
    if (!rc) rc = fig_generic(x);
    if (!rc) rc = fig_modeshapes(x);
    return rc;
}

static void ctx_free(figctx *x)
{
    for (int j = 0; j < x->npj; j++) gq_plot_free(x->pj[j].p);   /* those not drawn */
    free(x->pj);
    free(x->mj);
    free(x->mode_names_owned);
    free(x->claimed);
    x->pj = NULL;
    x->mj = NULL;
    x->mode_names_owned = NULL;
    x->claimed = NULL;
}

static int ctx_init(figctx *x, const char *fig_dir, const gq_case *c, const gq_model *m,
                    const gq_results *r, const gq_checks *k, gq_figures *list, gq_error *ep)
{
    memset(x, 0, sizeof *x);
    x->dir = fig_dir;
    x->c = c;
    x->m = m;
    x->r = r;
    x->k = k;
    x->out = list;
    x->err = ep;
    x->claimed = calloc((size_t)(r->n > 0 ? r->n : 1), 1);
    return x->claimed ? GQ_OK : gq_error_set(ep, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
}

gq_figcache *gq_figcache_alloc(void)
{
    return calloc(1, sizeof(gq_figcache));
}

void gq_figcache_free(gq_figcache *fc)
{
    if (!fc) return;
    gq_ms3d_free(fc->ms);
    free(fc->e);
    free(fc);
}

int gq_figcache_count(const gq_figcache *fc)
{
    int n = 0;
    for (int i = 0; fc && i < fc->n; i++) n += fc->e[i].valid;
    return n;
}

/* The entry of fc for the files of g (the same three paths and kind), or NULL. */
static fc_entry *fc_find(const gq_figcache *fc, const gq_figure *g)
{
    for (int i = 0; fc && i < fc->n; i++) {
        fc_entry *e = &fc->e[i];
        if (e->kind == g->kind && !strcmp(e->png, g->png_path) && !strcmp(e->vec, g->vec_path) &&
            !strcmp(e->csv, g->csv_path))
            return e;
    }
    return NULL;
}

/* The entry for the files of g, added when there is none, marked not
** valid (its files are about to be written); NULL when out of memory. */
static fc_entry *fc_claim(gq_figcache *fc, const gq_figure *g)
{
    fc_entry *e = fc_find(fc, g);
    if (!e) {
        if (fc->n == fc->cap) {
            int nc = fc->cap ? 2 * fc->cap : 64;
            fc_entry *ne = realloc(fc->e, (size_t)nc * sizeof *ne);
            if (!ne) return NULL;
            fc->e = ne;
            fc->cap = nc;
        }
        e = &fc->e[fc->n++];
        memset(e, 0, sizeof *e);
        gq_sfmt(e->png, sizeof e->png, "%s", g->png_path);
        gq_sfmt(e->vec, sizeof e->vec, "%s", g->vec_path);
        gq_sfmt(e->csv, sizeof e->csv, "%s", g->csv_path);
        e->kind = g->kind;
    }
    e->valid = 0;
    return e;
}

/* The entry of fc drawn for the files of g from the same digest, or NULL. */
static const fc_entry *fc_match(const gq_figcache *fc, const gq_figure *g, const unsigned char dig[32])
{
    const fc_entry *e = fc_find(fc, g);
    return e && e->valid && memcmp(e->dig, dig, 32) == 0 ? e : NULL;
}

/* The files of e are whole and drawn from dig. */
static void fc_valid(fc_entry *e, const unsigned char dig[32])
{
    memcpy(e->dig, dig, 32);
    e->valid = 1;
}

int gq_render_figures_ahead(const char *fig_dir, const gq_case *c, const gq_model *m,
                            const gq_results *r, const gq_checks *k, gq_figcache *fc,
                            int (*stop)(void *), void *stop_user, gq_error *err)
{
    if (!fig_dir || !r || !fc)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_render_figures_ahead: NULL argument");
    int rc = mkdir_p(fig_dir, err);
    if (rc) return rc;
    gq_figures list;
    memset(&list, 0, sizeof list);
    figctx x;
    rc = ctx_init(&x, fig_dir, c, m, r, k, &list, err);
    if (!rc) rc = plan(&x);
    /* the 3-D mode shapes first: they need the modal results alone, and the
    ** render stage draws them on one thread only (one OSMesa context), so
    ** drawn here they leave it plots, which it shares among all threads */
    unsigned char dig[32];
    if (!rc && x.nmj > 0) {
        const gq_value *v = gq_results_get(r, "modal.shapes_unit");
        gq_ms3d *ms = NULL;
        int own = 0;
        double *shape = NULL;
        for (int j = 0; !rc && j < x.nmj && !(stop && stop(stop_user)); j++) {
            const mode_job *mj = &x.mj[j];
            const gq_figure *g = &list.f[mj->fig];
            mode_digest(&x, mj, dig);
            if (fc_match(fc, g, dig)) continue;   /* drawn ahead before, from the same data */
            if (!ms) { /* the context once (kept in fc for the render stage), when there is a first shape to draw */
                ms = mode_renderer(fc, x.mode_w, &own, err);
                if (ms && own && !fc->ms) {
                    fc->ms = ms;
                    own = 0;
                }
                shape = malloc((size_t)v->nrow * sizeof *shape);
                if (!ms || !shape) {
                    rc = ms ? gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory") : (err && err->code ? err->code : GQ_EIO);
                    break;
                }
            }
            fc_entry *e = fc_claim(fc, g);
            if (!e) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); break; }
            for (int i = 0; i < v->nrow; i++) shape[i] = v->data[i * v->ncol + mj->k];
            rc = gq_ms3d_render(ms, c, x.mode_names, v->nrow, shape, 0.0, mj->title, err);
            if (!rc) rc = gq_ms3d_write_png(ms, g->png_path, err);
            if (!rc) fc_valid(e, dig);
        }
        free(shape);
        if (own) gq_ms3d_free(ms);
    }
    for (int j = 0; !rc && j < x.npj && !(stop && stop(stop_user)); j++) {
        const gq_figure *g = &list.f[x.pj[j].fig];
        gq_plot_digest(x.pj[j].p, dig);
        if (!fc_match(fc, g, dig)) {   /* not drawn ahead before from the same data */
            fc_entry *e = fc_claim(fc, g);
            if (!e) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); break; }
            rc = gq_plot_write(x.pj[j].p, g->png_path, g->vec_path, DPI, err);
            if (!rc) rc = gq_plot_write_csv(x.pj[j].p, g->csv_path, err);
            if (!rc) fc_valid(e, dig);
        }
        gq_plot_free(x.pj[j].p);
        x.pj[j].p = NULL;
    }
    ctx_free(&x);
    gq_figures_free_contents(&list);
    return rc;
}

int gq_render_figures(const char *fig_dir, const gq_case *c, const gq_model *m,
                      const gq_results *r, const gq_checks *k, gq_figures *out, gq_error *err)
{
    return gq_render_figures_cached(fig_dir, c, m, r, k, NULL, out, err);
}

int gq_render_figures_cached(const char *fig_dir, const gq_case *c, const gq_model *m,
                             const gq_results *r, const gq_checks *k, const gq_figcache *fc,
                             gq_figures *out, gq_error *err)
{
    return gq_render_figures_side(fig_dir, c, m, r, k, fc, NULL, NULL, NULL, out, err);
}

/* One drawing job of the render stage: plot job's PNG (part 0) or its
** vector PDF and CSV (part 1); points: the plot's size, for the order. */
typedef struct draw_item {
    int job, part;
    long points;
} draw_item;

/* The most points first; then list order (a fixed order; the files do not
** depend on it). */
static int item_cmp(const void *a, const void *b)
{
    const draw_item *p = a, *q = b;
    if (p->points != q->points) return p->points > q->points ? -1 : 1;
    if (p->job != q->job) return p->job < q->job ? -1 : 1;
    return q->part - p->part;   /* the vector part (the dearer one) first */
}

int gq_render_figures_side(const char *fig_dir, const gq_case *c, const gq_model *m,
                           const gq_results *r, const gq_checks *k, const gq_figcache *fc,
                           int (*side)(void *), void *side_user, int *side_rc, gq_figures *out,
                           gq_error *err)
{
    if (side_rc) *side_rc = GQ_OK;
    if (!fig_dir || !r || !out)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_render_figures: NULL argument");
    int rc = mkdir_p(fig_dir, err);
    if (rc) return rc;
    /* 1. The plan, on this thread, in a fixed order: every figure with its
    ** data, caption and files (plots first, then the 3-D mode shapes, as
    ** listed). Only the plots mark results as shown. */
    gq_figures list;
    memset(&list, 0, sizeof list);
    gq_error ep;
    gq_error_clear(&ep);
    figctx x;
    rc = ctx_init(&x, fig_dir, c, m, r, k, &list, &ep);
    if (!rc) rc = plan(&x);
    /* Figures drawn ahead (gq_render_figures_ahead, while the last analyses
    ** ran) from the same digest are already the right files: not drawn
    ** again. Files drawn ahead that this set does not have are removed. */
    int nreuse = 0;
    if (!rc && fc) {
        unsigned char dig[32];
        for (int j = 0; j < x.npj; j++) {
            gq_plot_digest(x.pj[j].p, dig);
            if ((x.pj[j].reuse = fc_match(fc, &list.f[x.pj[j].fig], dig) != NULL)) nreuse++;
        }
        for (int j = 0; j < x.nmj; j++) {
            mode_digest(&x, &x.mj[j], dig);
            if ((x.mj[j].reuse = fc_match(fc, &list.f[x.mj[j].fig], dig) != NULL)) nreuse++;
        }
        for (int i = 0; i < fc->n; i++) {
            const fc_entry *e = &fc->e[i];
            int listed = 0;
            for (int q = 0; q < list.n && !listed; q++) listed = !strcmp(list.f[q].png_path, e->png);
            if (listed) continue;
            unlink(e->png);
            if (e->vec[0]) unlink(e->vec);
            if (e->csv[0]) unlink(e->csv);
        }
    }
    /* 2. The drawing, on every thread the process may use (OMP_NUM_THREADS,
    ** omp_set_num_threads): each job writes its own files only, so the files
    ** do not depend on the schedule. A plot is two jobs, its PNG and its
    ** vector PDF with its CSV (the two cost about the same, and the drawing
    ** only reads the plot), started the plots with the most points first, so
    ** that the last few figures of a run share the threads instead of one
    ** thread drawing a large plot alone at the end. The mode shapes share
    ** one OSMesa context and stay on one thread, which takes plot jobs when
    ** it is done with them; the other threads take plot jobs from the start. */
    int nitem = 0;
    draw_item *item = rc ? NULL : calloc((size_t)(2 * x.npj + 1), sizeof *item);
    int *jrc = rc ? NULL : calloc((size_t)(2 * x.npj + 1), sizeof *jrc);
    gq_error *jerr = rc ? NULL : calloc((size_t)(2 * x.npj + 1), sizeof *jerr);
    double *jt = rc ? NULL : calloc((size_t)(2 * x.npj + 1), sizeof *jt);
    if (!rc && (!item || !jrc || !jerr || !jt)) rc = gq_error_set(&ep, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    for (int j = 0; !rc && j < x.npj; j++) {
        if (x.pj[j].reuse) continue;
        long np = gq_plot_n_points(x.pj[j].p);
        for (int part = 0; part < 2; part++)
            item[nitem++] = (draw_item){ j, part, np };
    }
    if (nitem > 1) qsort(item, (size_t)nitem, sizeof *item, item_cmp);
    int mrc = 0, next = 0, nmodes_draw = 0;
    for (int j = 0; j < x.nmj; j++) nmodes_draw += !x.mj[j].reuse;
    double tm = 0.0;
    gq_error em;
    gq_error_clear(&em);
    if (!rc) {
        int nthreads = omp_get_max_threads(), njobs = nitem + (nmodes_draw > 0) + (side != NULL);
        if (nthreads > njobs) nthreads = njobs;
        if (nthreads < 1) nthreads = 1;
#pragma omp parallel num_threads(nthreads)
        {
            /* the side job on the last thread (the one that draws no mode shapes, if there are two) */
            if (side && omp_get_thread_num() == omp_get_num_threads() - 1) {
                int src = side(side_user);
                if (side_rc) *side_rc = src;
            }
            if (omp_get_thread_num() == 0 && nmodes_draw > 0) {
                double t0 = gq_wall_s();
                mrc = draw_modes(&x, fc, &em);
                tm = gq_wall_s() - t0;
            }
            for (;;) {
                int i;
#pragma omp atomic capture
                i = next++;
                if (i >= nitem) break;
                const draw_item *it = &item[i];
                const gq_figure *g = &list.f[x.pj[it->job].fig];
                int q = 2 * it->job + it->part;   /* the job's slot: list order */
                double t0 = gq_wall_s();
                gq_error_clear(&jerr[q]);
                if (it->part == 0) {
                    jrc[q] = gq_plot_write(x.pj[it->job].p, g->png_path, NULL, DPI, &jerr[q]);
                } else {
                    jrc[q] = gq_plot_write(x.pj[it->job].p, NULL, g->vec_path, DPI, &jerr[q]);
                    if (!jrc[q]) jrc[q] = gq_plot_write_csv(x.pj[it->job].p, g->csv_path, &jerr[q]);
                }
                jt[q] = gq_wall_s() - t0;
            }
        }
        /* the first failure in list order, whatever the schedule */
        for (int q = 0; q < 2 * x.npj && !rc; q++)
            if (jrc[q]) { rc = jrc[q]; ep = jerr[q]; }
        if (!rc && mrc) { rc = mrc; ep = em; }
        for (int q = 0; q < 2 * x.npj; q++) out->time_plots_s += jt[q];
        out->time_modes_s += tm;
        out->n_reused += nreuse;
    }
    ctx_free(&x);
    free(item);
    free(jrc);
    free(jerr);
    free(jt);
    if (rc) {
        if (err) *err = ep;
        gq_figures_free_contents(&list);
        return rc;
    }
    if (merge(out, &list)) {
        gq_figures_free_contents(&list);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    }
    return GQ_OK;
}
