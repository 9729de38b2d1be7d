/*
** plot.c -- a small plotting module on cairo: panels in a grid, linear and
** log axes with ticks, grid and units in the labels, legends, lines, markers,
** error bars, bars, reference lines and tolerance bands, heat maps with a
** colour bar. One drawing routine serves both outputs: a PNG at print
** resolution (image surface scaled by dpi/72) and a vector PDF or SVG.
**
** Lengths inside are PostScript points (1/72 in). Data are copied into the
** plot when added; nothing is drawn before gq_plot_write.
*/
#define __STDC_WANT_IEC_60559_BFP_EXT__ 1   /* strfromd (ISO/IEC TS 18661-1, glibc) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <stdint.h>

#include <cairo.h>
#include <nettle/sha2.h>
#include <cairo-pdf.h>
#include <cairo-svg.h>

#include "gq_render.h"

#define FONT "DejaVu Sans"
#define FS_TICK 7.5
#define FS_LABEL 8.5
#define FS_TITLE 9.0
#define FS_LEGEND 7.2

enum { S_LINE, S_ERR, S_BARS, S_HLINE, S_VLINE, S_HBAND, S_HEAT, S_TEXT };

typedef struct series {
    int kind;
    int n;
    double *x, *y, *ylo, *yhi;   /* n each (ylo/yhi for error bars) */
    double *rgb_each;            /* bars: n*3 or NULL */
    double width;                /* bars: width in x units */
    double v0, v1;               /* hline/vline position; band limits */
    char *label;
    gq_plot_style st;
    /* heat map */
    int nx, ny;
    double *z;
    double vmin, vmax;
    char *cbar;
    int annotate;
    char **xt, **yt;
    char *text;
} series;

typedef struct panel {
    char *title, *xlabel, *ylabel;
    int xscale, yscale;
    double xlo, xhi, ylo, yhi;   /* user limits, NaN = automatic */
    int legend;
    int int_xticks;
    int n, cap;
    series *s;
    int next_color;
} panel;

struct gq_plot {
    int nrows, ncols;
    double w_pt, h_pt;
    panel *pn;
    int cur;
    char *suptitle;
};

/* Okabe & Ito (2008) colour-blind safe palette, in the order used for lines. */
static const double PALETTE[GQ_PLOT_NCOLORS][3] = {
    {0.000, 0.447, 0.698},  /* blue */
    {0.835, 0.369, 0.000},  /* vermillion */
    {0.000, 0.620, 0.451},  /* bluish green */
    {0.902, 0.624, 0.000},  /* orange */
    {0.800, 0.475, 0.655},  /* reddish purple */
    {0.337, 0.706, 0.914},  /* sky blue */
    {0.000, 0.000, 0.000},  /* black */
    {0.600, 0.600, 0.600},  /* grey */
};

void gq_plot_palette(int i, double rgb[3])
{
    if (i < 0) i = -i;
    i %= GQ_PLOT_NCOLORS;
    rgb[0] = PALETTE[i][0]; rgb[1] = PALETTE[i][1]; rgb[2] = PALETTE[i][2];
}

/* Viridis (matplotlib's default map, by van der Walt & Smith), 9 samples. */
static const double VIRIDIS[9][3] = {
    {0.267, 0.005, 0.329}, {0.279, 0.175, 0.483}, {0.230, 0.322, 0.546},
    {0.173, 0.449, 0.558}, {0.128, 0.567, 0.551}, {0.153, 0.680, 0.510},
    {0.362, 0.786, 0.388}, {0.678, 0.864, 0.190}, {0.993, 0.906, 0.144},
};
/* Displacement map: still parts grey-blue, moving parts amber to red. */
static const double DISPMAP[5][3] = {
    {0.66, 0.71, 0.78}, {0.55, 0.72, 0.80}, {0.96, 0.80, 0.33},
    {0.93, 0.50, 0.18}, {0.78, 0.12, 0.10},
};

void gq_plot_colormap(int map, double t, double rgb[3])
{
    const double (*tab)[3] = map == GQ_CMAP_DISPLACEMENT ? DISPMAP : VIRIDIS;
    int nt = map == GQ_CMAP_DISPLACEMENT ? 5 : 9;
    if (!(t >= 0.0)) t = 0.0;   /* also NaN */
    if (t > 1.0) t = 1.0;
    double u = t * (nt - 1);
    int i = (int)floor(u);
    if (i >= nt - 1) i = nt - 2;
    double f = u - i;
    for (int k = 0; k < 3; k++) rgb[k] = tab[i][k] + f * (tab[i + 1][k] - tab[i][k]);
}

gq_plot_style gq_plot_style_line(int color)
{
    gq_plot_style s;
    memset(&s, 0, sizeof s);
    s.color = color;
    s.line_width_pt = 1.2;
    s.marker_size_pt = 4.0;
    s.alpha = 1.0;
    return s;
}

gq_plot_style gq_plot_style_marker(int color, int marker, int filled)
{
    gq_plot_style s = gq_plot_style_line(color);
    s.line_width_pt = 0.0;
    s.marker = marker;
    s.marker_filled = filled;
    return s;
}

static char *dupstr(const char *s)
{
    return (s && s[0]) ? strdup(s) : NULL;
}

gq_plot *gq_plot_alloc(int nrows, int ncols, double width_in, double height_in)
{
    if (nrows < 1 || ncols < 1 || nrows * ncols > 64 || !(width_in > 0) || !(height_in > 0))
        return NULL;
    gq_plot *p = calloc(1, sizeof *p);
    if (!p) return NULL;
    p->pn = calloc((size_t)(nrows * ncols), sizeof *p->pn);
    if (!p->pn) { free(p); return NULL; }
    p->nrows = nrows; p->ncols = ncols;
    p->w_pt = width_in * 72.0; p->h_pt = height_in * 72.0;
    for (int i = 0; i < nrows * ncols; i++) {
        panel *q = &p->pn[i];
        q->xlo = q->xhi = q->ylo = q->yhi = NAN;
    }
    return p;
}

static void series_clear(series *s)
{
    free(s->x); free(s->y); free(s->ylo); free(s->yhi); free(s->rgb_each);
    free(s->label); free(s->z); free(s->cbar); free(s->text);
    if (s->xt) for (int i = 0; i < s->nx; i++) free(s->xt[i]);
    if (s->yt) for (int i = 0; i < s->ny; i++) free(s->yt[i]);
    free(s->xt); free(s->yt);
}

void gq_plot_free(gq_plot *p)
{
    if (!p) return;
    for (int i = 0; i < p->nrows * p->ncols; i++) {
        panel *q = &p->pn[i];
        for (int k = 0; k < q->n; k++) series_clear(&q->s[k]);
        free(q->s); free(q->title); free(q->xlabel); free(q->ylabel);
    }
    free(p->pn); free(p->suptitle); free(p);
}

int gq_plot_select(gq_plot *p, int i)
{
    if (!p || i < 0 || i >= p->nrows * p->ncols) return GQ_EINTERNAL;
    p->cur = i;
    return GQ_OK;
}

static panel *cur(gq_plot *p) { return &p->pn[p->cur]; }

static void setstr(char **dst, const char *s)
{
    if (!s) return;
    free(*dst);
    *dst = dupstr(s);
}

void gq_plot_labels(gq_plot *p, const char *title, const char *xlabel, const char *ylabel)
{
    if (!p) return;
    setstr(&cur(p)->title, title);
    setstr(&cur(p)->xlabel, xlabel);
    setstr(&cur(p)->ylabel, ylabel);
}

void gq_plot_suptitle(gq_plot *p, const char *title)
{
    if (p) setstr(&p->suptitle, title);
}

void gq_plot_scales(gq_plot *p, int xscale, int yscale)
{
    if (!p) return;
    cur(p)->xscale = xscale == GQ_SCALE_LOG ? GQ_SCALE_LOG : GQ_SCALE_LINEAR;
    cur(p)->yscale = yscale == GQ_SCALE_LOG ? GQ_SCALE_LOG : GQ_SCALE_LINEAR;
}

void gq_plot_xlim(gq_plot *p, double lo, double hi)
{
    if (p) { cur(p)->xlo = lo; cur(p)->xhi = hi; }
}

void gq_plot_ylim(gq_plot *p, double lo, double hi)
{
    if (p) { cur(p)->ylo = lo; cur(p)->yhi = hi; }
}

void gq_plot_legend(gq_plot *p, int where)
{
    if (p) cur(p)->legend = where;
}

void gq_plot_integer_xticks(gq_plot *p, int on)
{
    if (p) cur(p)->int_xticks = on;
}

/* A new series slot in the current panel, zeroed; NULL on ENOMEM. */
static series *new_series(gq_plot *p, int kind, const char *label, const gq_plot_style *st)
{
    panel *q = cur(p);
    if (q->n == q->cap) {
        int nc = q->cap ? 2 * q->cap : 8;
        series *ns = realloc(q->s, (size_t)nc * sizeof *ns);
        if (!ns) return NULL;
        q->s = ns; q->cap = nc;
    }
    series *s = &q->s[q->n];
    memset(s, 0, sizeof *s);
    s->kind = kind;
    if (st) s->st = *st;
    else {
        s->st = gq_plot_style_line(q->next_color);
        if (kind == S_HLINE || kind == S_VLINE) {
            s->st.color = -1;
            s->st.rgb[0] = s->st.rgb[1] = s->st.rgb[2] = 0.35;
            s->st.dash = GQ_DASH_DASHED;
            s->st.line_width_pt = 0.9;
        }
    }
    if (!st && (kind == S_LINE || kind == S_ERR || kind == S_BARS)) q->next_color++;
    if (st && st->color >= 0 && st->color + 1 > q->next_color) q->next_color = st->color + 1;
    if (!(s->st.alpha > 0)) s->st.alpha = 1.0;
    if (label && label[0]) {
        s->label = strdup(label);
        if (!s->label) return NULL;
    }
    q->n++;
    return s;
}

static double *copyd(const double *a, int n)
{
    if (!a) return NULL;
    double *d = malloc((size_t)n * sizeof *d);
    if (d) memcpy(d, a, (size_t)n * sizeof *d);
    return d;
}

/* Drop the last series of the current panel (after a failed copy). */
static int undo_last(gq_plot *p)
{
    panel *q = cur(p);
    series_clear(&q->s[--q->n]);
    return GQ_ENOMEM;
}

int gq_plot_line(gq_plot *p, int n, const double *x, const double *y, const char *label,
                 const gq_plot_style *style)
{
    if (!p || n < 1 || !x || !y) return GQ_EINTERNAL;
    series *s = new_series(p, S_LINE, label, style);
    if (!s) return GQ_ENOMEM;
    s->n = n;
    s->x = copyd(x, n); s->y = copyd(y, n);
    if (!s->x || !s->y) return undo_last(p);
    return GQ_OK;
}

int gq_plot_errorbars(gq_plot *p, int n, const double *x, const double *y, const double *ylo,
                      const double *yhi, const char *label, const gq_plot_style *style)
{
    if (!p || n < 1 || !x || !y || !ylo || !yhi) return GQ_EINTERNAL;
    series *s = new_series(p, S_ERR, label, style);
    if (!s) return GQ_ENOMEM;
    s->n = n;
    s->x = copyd(x, n); s->y = copyd(y, n); s->ylo = copyd(ylo, n); s->yhi = copyd(yhi, n);
    if (!s->x || !s->y || !s->ylo || !s->yhi) return undo_last(p);
    return GQ_OK;
}

int gq_plot_bars(gq_plot *p, int n, const double *x, const double *y, double width,
                 const char *label, const gq_plot_style *style, const double *rgb_each)
{
    if (!p || n < 1 || !x || !y) return GQ_EINTERNAL;
    series *s = new_series(p, S_BARS, label, style);
    if (!s) return GQ_ENOMEM;
    s->n = n; s->width = width > 0 ? width : 0.8;
    s->x = copyd(x, n); s->y = copyd(y, n);
    if (!s->x || !s->y) return undo_last(p);
    if (rgb_each) {
        s->rgb_each = copyd(rgb_each, 3 * n);
        if (!s->rgb_each) return undo_last(p);
    }
    return GQ_OK;
}

int gq_plot_hline(gq_plot *p, double y, const char *label, const gq_plot_style *style)
{
    if (!p || !gq_isfinite(y)) return GQ_EINTERNAL;
    series *s = new_series(p, S_HLINE, label, style);
    if (!s) return GQ_ENOMEM;
    s->v0 = y;
    return GQ_OK;
}

int gq_plot_vline(gq_plot *p, double x, const char *label, const gq_plot_style *style)
{
    if (!p || !gq_isfinite(x)) return GQ_EINTERNAL;
    series *s = new_series(p, S_VLINE, label, style);
    if (!s) return GQ_ENOMEM;
    s->v0 = x;
    return GQ_OK;
}

int gq_plot_hband(gq_plot *p, double y0, double y1, const char *label, const double rgb[3])
{
    if (!p || !gq_isfinite(y0) || !gq_isfinite(y1)) return GQ_EINTERNAL;
    gq_plot_style st = gq_plot_style_line(-1);
    st.color = -1;
    if (rgb) { st.rgb[0] = rgb[0]; st.rgb[1] = rgb[1]; st.rgb[2] = rgb[2]; }
    else { st.rgb[0] = 0.0; st.rgb[1] = 0.62; st.rgb[2] = 0.45; }
    st.alpha = 0.14;
    series *s = new_series(p, S_HBAND, label, &st);
    if (!s) return GQ_ENOMEM;
    s->v0 = y0 < y1 ? y0 : y1;
    s->v1 = y0 < y1 ? y1 : y0;
    return GQ_OK;
}

static char **copy_labels(const char *const *src, int n, int *ok)
{
    *ok = 1;
    if (!src) return NULL;
    char **d = calloc((size_t)n, sizeof *d);
    if (!d) { *ok = 0; return NULL; }
    for (int i = 0; i < n; i++) {
        d[i] = strdup(src[i] ? src[i] : "");
        if (!d[i]) *ok = 0;
    }
    return d;
}

int gq_plot_heatmap(gq_plot *p, int nx, int ny, const double *z, double vmin, double vmax,
                    const char *cbar_label, int annotate, const char *const *xticks,
                    const char *const *yticks)
{
    if (!p || nx < 1 || ny < 1 || !z) return GQ_EINTERNAL;
    series *s = new_series(p, S_HEAT, NULL, NULL);
    if (!s) return GQ_ENOMEM;
    s->nx = nx; s->ny = ny;
    s->vmin = vmin; s->vmax = vmax > vmin ? vmax : vmin + 1.0;
    s->annotate = annotate;
    s->z = copyd(z, nx * ny);
    s->cbar = dupstr(cbar_label);
    int ok1, ok2;
    s->xt = copy_labels(xticks, nx, &ok1);
    s->yt = copy_labels(yticks, ny, &ok2);
    if (!s->z || !ok1 || !ok2 || (cbar_label && cbar_label[0] && !s->cbar)) return undo_last(p);
    return GQ_OK;
}

int gq_plot_text(gq_plot *p, double x, double y, const char *text)
{
    if (!p || !text) return GQ_EINTERNAL;
    series *s = new_series(p, S_TEXT, NULL, NULL);
    if (!s) return GQ_ENOMEM;
    s->v0 = x; s->v1 = y;
    s->text = strdup(text);
    if (!s->text) return undo_last(p);
    return GQ_OK;
}

/* ------------------------------------------------------------ ticks */

static double nice_step(double raw)
{
    if (!(raw > 0)) return 1.0;
    double mag = pow(10.0, floor(log10(raw)));
    double r = raw / mag;
    double f = r < 1.5 ? 1.0 : r < 3.0 ? 2.0 : r < 7.0 ? 5.0 : 10.0;
    return f * mag;
}

static int linear_ticks(double lo, double hi, int target, int integer, double *t, int max,
                        double *step_out)
{
    if (target < 2) target = 2;
    double step = nice_step((hi - lo) / target);
    if (integer && step < 1.0) step = 1.0;
    *step_out = step;
    int n = 0;
    double eps = 1e-9 * step;
    for (double k = ceil((lo - eps) / step); n < max; k += 1.0) {
        double v = k * step;
        if (v > hi + eps) break;
        if (fabs(v) < 1e-12 * step) v = 0.0;
        t[n++] = v;
    }
    return n;
}

/* Major log ticks: decades (every d-th when many). */
static int log_ticks(double lo, double hi, int target, double *t, int max, int *every)
{
    int k0 = (int)ceil(log10(lo) - 1e-9), k1 = (int)floor(log10(hi) + 1e-9);
    int nd = k1 - k0 + 1;
    int d = 1;
    if (target < 2) target = 2;
    while (nd / d > target + 1) d++;
    *every = d;
    int n = 0;
    for (int k = k0; k <= k1 && n < max; k++)
        if (((k % d) + d) % d == 0 || d == 1) t[n++] = pow(10.0, k);
    return n;
}

int gq_plot_ticks(double lo, double hi, int scale, int target, double *ticks, int max_ticks)
{
    if (!(hi > lo) || max_ticks < 1) return 0;
    if (scale == GQ_SCALE_LOG) {
        if (!(lo > 0)) return 0;
        int every;
        return log_ticks(lo, hi, target, ticks, max_ticks, &every);
    }
    double step;
    return linear_ticks(lo, hi, target, 0, ticks, max_ticks, &step);
}

/* ------------------------------------------------------------ layout */

typedef struct axis {
    int scale;
    double lo, hi;       /* data range shown */
    double a, b;         /* pixel = a + b * f(v) */
    int nt;
    double t[64];        /* major ticks */
    char tl[64][32];     /* their labels ("" for log decades: drawn as 10^k) */
    int tl_pow[64];      /* log: exponent to draw as 10^k; INT_MIN-like sentinel otherwise */
    int nminor;
    double minor[128];
    int offset_exp;      /* linear: labels divided by 10^offset_exp (0: none) */
    double offset_val;   /* linear: labels show value - offset_val (0: none) */
} axis;

#define NO_POW (-9999)

static double fwd(const axis *ax, double v)
{
    return ax->scale == GQ_SCALE_LOG ? log10(v) : v;
}

static double to_px(const axis *ax, double v)
{
    return ax->a + ax->b * fwd(ax, v);
}

static int usable(int scale, double v)
{
    return gq_isfinite(v) && (scale != GQ_SCALE_LOG || v > 0);
}

static void extend(double *lo, double *hi, int scale, double v)
{
    if (!usable(scale, v)) return;
    if (v < *lo) *lo = v;
    if (v > *hi) *hi = v;
}

/* Data range of a panel on one axis (0 x, 1 y). */
static void data_range(const panel *q, int which, double *lo, double *hi, int *zero_anchor)
{
    int scale = which ? q->yscale : q->xscale;
    *lo = INFINITY; *hi = -INFINITY; *zero_anchor = 0;
    for (int k = 0; k < q->n; k++) {
        const series *s = &q->s[k];
        switch (s->kind) {
        case S_LINE: case S_ERR: case S_BARS:
            for (int i = 0; i < s->n; i++) {
                if (!usable(q->xscale, s->x[i]) || !usable(q->yscale, s->y[i])) continue;
                if (which == 0) {
                    double hw = s->kind == S_BARS ? 0.5 * s->width : 0.0;
                    extend(lo, hi, scale, s->x[i] - hw);
                    extend(lo, hi, scale, s->x[i] + hw);
                } else {
                    extend(lo, hi, scale, s->y[i]);
                    if (s->kind == S_ERR) {
                        extend(lo, hi, scale, s->ylo[i]);
                        extend(lo, hi, scale, s->yhi[i]);
                    }
                }
            }
            if (s->kind == S_BARS && which == 1 && scale == GQ_SCALE_LINEAR) {
                extend(lo, hi, scale, 0.0);
                *zero_anchor = 1;
            }
            break;
        case S_HLINE: if (which == 1) extend(lo, hi, scale, s->v0); break;
        case S_VLINE: if (which == 0) extend(lo, hi, scale, s->v0); break;
        case S_HBAND:
            if (which == 1) { extend(lo, hi, scale, s->v0); extend(lo, hi, scale, s->v1); }
            break;
        case S_TEXT:
            extend(lo, hi, scale, which ? s->v1 : s->v0);
            break;
        default: break;
        }
    }
}

static int panel_is_heat(const panel *q)
{
    for (int k = 0; k < q->n; k++)
        if (q->s[k].kind == S_HEAT) return k + 1;
    return 0;
}

/* Decide the range, ticks and labels of an axis. */
static void axis_setup(axis *ax, int scale, double ulo, double uhi, double dlo, double dhi,
                       int zero_anchor, int target, int integer)
{
    memset(ax, 0, sizeof *ax);
    ax->scale = scale;
    double lo = gq_isfinite(ulo) ? ulo : dlo, hi = gq_isfinite(uhi) ? uhi : dhi;
    if (!gq_isfinite(lo) || !gq_isfinite(hi)) { lo = scale == GQ_SCALE_LOG ? 1.0 : 0.0; hi = lo + (scale == GQ_SCALE_LOG ? 9.0 : 1.0); }
    if (scale == GQ_SCALE_LOG) {
        if (!(lo > 0)) lo = hi > 0 ? hi / 10.0 : 1.0;
        if (!(hi > lo)) { lo /= 2.0; hi = lo * 4.0; }
        double L0 = log10(lo), L1 = log10(hi), pad = 0.03 * (L1 - L0);
        if (!gq_isfinite(ulo)) lo = pow(10.0, L0 - pad);
        if (!gq_isfinite(uhi)) hi = pow(10.0, L1 + pad);
    } else {
        if (!(hi > lo)) {
            double d = fabs(lo) > 0 ? 0.1 * fabs(lo) : 1.0;
            lo -= d; hi += d;
        }
        double pad = 0.04 * (hi - lo);
        if (!gq_isfinite(ulo) && !(zero_anchor && lo == 0.0)) lo -= pad;
        if (!gq_isfinite(uhi) && !(zero_anchor && hi == 0.0)) hi += pad;
        if (integer && !gq_isfinite(ulo) && !gq_isfinite(uhi)) {
            /* half a unit beyond the outer integers */
            lo = floor(dlo + 1e-9) - 0.6; hi = ceil(dhi - 1e-9) + 0.6;
        }
    }
    ax->lo = lo; ax->hi = hi;
    if (scale == GQ_SCALE_LOG) {
        int every;
        ax->nt = log_ticks(lo, hi, target, ax->t, 64, &every);
        for (int i = 0; i < ax->nt; i++) {
            ax->tl[i][0] = 0;
            ax->tl_pow[i] = (int)lround(log10(ax->t[i]));
        }
        int ndec = (int)ceil(log10(hi)) - (int)floor(log10(lo));
        if (ndec <= 7) {
            for (int k = (int)floor(log10(lo)); k <= (int)ceil(log10(hi)) && ax->nminor < 128; k++)
                for (int m = 2; m <= 9 && ax->nminor < 128; m++) {
                    double v = m * pow(10.0, k);
                    if (v >= lo && v <= hi) ax->minor[ax->nminor++] = v;
                }
        }
        if (ax->nt < 2 || (ax->nt < 3 && lo > 1e-3 && hi < 1e6)) {
            /* short range: label 1-2-5 values instead */
            ax->nt = 0;
            for (int k = (int)floor(log10(lo)); k <= (int)ceil(log10(hi)); k++) {
                static const double m125[3] = {1.0, 2.0, 5.0};
                for (int j = 0; j < 3 && ax->nt < 64; j++) {
                    double v = m125[j] * pow(10.0, k);
                    if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) {
                        ax->t[ax->nt] = v;
                        snprintf(ax->tl[ax->nt], 32, "%g", v);
                        ax->tl_pow[ax->nt] = NO_POW;
                        ax->nt++;
                    }
                }
            }
        }
    } else {
        double step;
        ax->nt = linear_ticks(lo, hi, target, integer, ax->t, 64, &step);
        double amax = fmax(fabs(lo), fabs(hi));
        /* a narrow range far from zero: labels relative to an offset */
        double off = 0.0;
        if (amax > 0 && (hi - lo) < 1e-3 * amax) {
            double q = pow(10.0, floor(log10(hi - lo)) + 1.0);
            off = round(0.5 * (lo + hi) / q) * q;
            amax = fmax(fabs(lo - off), fabs(hi - off));
        }
        ax->offset_val = off;
        int E = 0;
        if (amax >= 1e5 || (amax > 0 && amax < 1e-2)) E = (int)floor(log10(amax));
        ax->offset_exp = E;
        double sc = pow(10.0, -E);
        int dec = (int)ceil(-log10(step * sc) - 1e-9);
        if (dec < 0) dec = 0;
        if (dec > 6) dec = 6;
        for (int i = 0; i < ax->nt; i++) {
            double v = (ax->t[i] - off) * sc;
            snprintf(ax->tl[i], 32, "%.*f", dec, v);
            if (strcmp(ax->tl[i], "-0") == 0 || (ax->tl[i][0] == '-' && atof(ax->tl[i]) == 0.0))
                snprintf(ax->tl[i], 32, "%.*f", dec, 0.0);
            ax->tl_pow[i] = NO_POW;
        }
    }
}

static void axis_map(axis *ax, double p0, double p1)
{
    double f0 = fwd(ax, ax->lo), f1 = fwd(ax, ax->hi);
    ax->b = (p1 - p0) / (f1 - f0);
    ax->a = p0 - ax->b * f0;
}

/* ------------------------------------------------------------ drawing */

static void set_font(cairo_t *cr, double size, int bold)
{
    cairo_select_font_face(cr, FONT, CAIRO_FONT_SLANT_NORMAL,
                           bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
}

static double text_w(cairo_t *cr, const char *s)
{
    cairo_text_extents_t e;
    cairo_text_extents(cr, s, &e);
    return e.x_advance;
}

/* Draw text with its anchor: ha 0 left, 0.5 centre, 1 right; va 0 baseline
** at y, 0.5 centred on x-height, 1 top at y. */
static void text_at(cairo_t *cr, double x, double y, const char *s, double ha, double va)
{
    cairo_font_extents_t fe;
    cairo_font_extents(cr, &fe);
    double w = text_w(cr, s);
    double dy = va == 0 ? 0 : va >= 1 ? fe.ascent * 0.78 : fe.ascent * 0.36;
    cairo_move_to(cr, x - ha * w, y + dy);
    cairo_show_text(cr, s);
}

/* "10" with a raised exponent; returns the width. draw 0: measure only. */
static double pow_label(cairo_t *cr, double x, double y, int k, double size, double ha,
                        double va, int draw)
{
    char e[16];
    snprintf(e, sizeof e, "%d", k);
    set_font(cr, size, 0);
    double w1 = text_w(cr, "10");
    set_font(cr, size * 0.72, 0);
    double w2 = text_w(cr, e);
    double w = w1 + w2;
    if (draw) {
        cairo_font_extents_t fe;
        set_font(cr, size, 0);
        cairo_font_extents(cr, &fe);
        double dy = va == 0 ? 0 : va >= 1 ? fe.ascent * 0.78 : fe.ascent * 0.36;
        double x0 = x - ha * w;
        cairo_move_to(cr, x0, y + dy);
        cairo_show_text(cr, "10");
        set_font(cr, size * 0.72, 0);
        cairo_move_to(cr, x0 + w1, y + dy - size * 0.42);
        cairo_show_text(cr, e);
        set_font(cr, size, 0);
    }
    set_font(cr, size, 0);
    return w;
}

static double tick_label_w(cairo_t *cr, const axis *ax, int i)
{
    if (ax->tl_pow[i] != NO_POW) return pow_label(cr, 0, 0, ax->tl_pow[i], FS_TICK, 0, 0, 0);
    set_font(cr, FS_TICK, 0);
    return text_w(cr, ax->tl[i]);
}

static void style_rgb(const gq_plot_style *st, double rgb[3])
{
    if (st->color >= 0) gq_plot_palette(st->color, rgb);
    else { rgb[0] = st->rgb[0]; rgb[1] = st->rgb[1]; rgb[2] = st->rgb[2]; }
}

static void set_dash(cairo_t *cr, int dash, double lw)
{
    double u = lw > 0.6 ? lw : 0.6;
    double d1[2] = {4.0 * u + 1.5, 2.5 * u + 1.0};
    double d2[2] = {0.01, 2.2 * u + 0.8};
    double d3[4] = {4.0 * u + 1.5, 2.0 * u + 0.8, 0.01, 2.0 * u + 0.8};
    switch (dash) {
    case GQ_DASH_DASHED: cairo_set_dash(cr, d1, 2, 0); cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT); break;
    case GQ_DASH_DOTTED: cairo_set_dash(cr, d2, 2, 0); cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND); break;
    case GQ_DASH_DASHDOT: cairo_set_dash(cr, d3, 4, 0); cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND); break;
    default: cairo_set_dash(cr, NULL, 0, 0); cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT); break;
    }
}

static void marker_path(cairo_t *cr, int m, double x, double y, double s)
{
    double r = 0.5 * s;
    switch (m) {
    case GQ_MARK_CIRCLE: cairo_new_sub_path(cr); cairo_arc(cr, x, y, r, 0, 2 * GQ_PI); break;
    case GQ_MARK_SQUARE: cairo_rectangle(cr, x - r * 0.9, y - r * 0.9, 1.8 * r, 1.8 * r); break;
    case GQ_MARK_TRIANGLE:
        cairo_move_to(cr, x, y - 1.15 * r); cairo_line_to(cr, x + r, y + 0.75 * r);
        cairo_line_to(cr, x - r, y + 0.75 * r); cairo_close_path(cr); break;
    case GQ_MARK_DIAMOND:
        cairo_move_to(cr, x, y - 1.2 * r); cairo_line_to(cr, x + r, y);
        cairo_line_to(cr, x, y + 1.2 * r); cairo_line_to(cr, x - r, y); cairo_close_path(cr); break;
    case GQ_MARK_CROSS:
        cairo_move_to(cr, x - r, y - r); cairo_line_to(cr, x + r, y + r);
        cairo_move_to(cr, x - r, y + r); cairo_line_to(cr, x + r, y - r); break;
    case GQ_MARK_PLUS:
        cairo_move_to(cr, x - r, y); cairo_line_to(cr, x + r, y);
        cairo_move_to(cr, x, y - r); cairo_line_to(cr, x, y + r); break;
    default: break;
    }
}

static void draw_marker(cairo_t *cr, const gq_plot_style *st, double x, double y)
{
    double rgb[3];
    style_rgb(st, rgb);
    double s = st->marker_size_pt > 0 ? st->marker_size_pt : 4.0;
    cairo_set_dash(cr, NULL, 0, 0);
    cairo_new_path(cr);
    marker_path(cr, st->marker, x, y, s);
    cairo_set_line_width(cr, 0.8);
    if (st->marker == GQ_MARK_CROSS || st->marker == GQ_MARK_PLUS) {
        cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], st->alpha);
        cairo_set_line_width(cr, 1.0);
        cairo_stroke(cr);
        return;
    }
    if (st->marker_filled) cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], st->alpha);
    else cairo_set_source_rgba(cr, 1, 1, 1, st->alpha);
    cairo_fill_preserve(cr);
    cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], st->alpha);
    cairo_stroke(cr);
}

typedef struct rect { double x, y, w, h; } rect;

/* Legend entries of a panel. */
static int legend_count(const panel *q, double *maxw, cairo_t *cr)
{
    int n = 0;
    *maxw = 0;
    set_font(cr, FS_LEGEND, 0);
    for (int k = 0; k < q->n; k++)
        if (q->s[k].label) {
            n++;
            double w = text_w(cr, q->s[k].label);
            if (w > *maxw) *maxw = w;
        }
    return n;
}

/* How many drawn points of the panel fall into r (to place the legend). */
static int points_in(const panel *q, const axis *ax, const axis *ay, rect r)
{
    int cnt = 0;
    for (int k = 0; k < q->n; k++) {
        const series *s = &q->s[k];
        if (s->kind == S_HLINE) {
            double py = to_px(ay, s->v0);
            if (py >= r.y && py <= r.y + r.h) cnt += 20;
            continue;
        }
        if (s->kind != S_LINE && s->kind != S_ERR && s->kind != S_BARS) continue;
        int step = s->n > 400 ? s->n / 400 : 1;
        for (int i = 0; i < s->n; i += step) {
            if (!usable(ax->scale, s->x[i]) || !usable(ay->scale, s->y[i])) continue;
            double px = to_px(ax, s->x[i]), py = to_px(ay, s->y[i]);
            int in = px >= r.x && px <= r.x + r.w && py >= r.y && py <= r.y + r.h;
            if (s->kind == S_BARS) {
                double base = to_px(ay, ay->scale == GQ_SCALE_LOG ? ay->lo : 0.0);
                double t = fmin(py, base), b = fmax(py, base);
                in = px >= r.x && px <= r.x + r.w && b >= r.y && t <= r.y + r.h;
            }
            cnt += in;
        }
    }
    return cnt;
}

static void draw_legend(cairo_t *cr, const panel *q, const axis *ax, const axis *ay, rect pr)
{
    if (q->legend == GQ_LEGEND_NONE) return;
    double maxw;
    int n = legend_count(q, &maxw, cr);
    if (n == 0) return;
    double lh = FS_LEGEND * 1.45, sw = 18.0, pad = 4.0;
    /* more than 6 entries: columns of at most 6, so that a legend of a dozen
    ** curves stays small enough to leave the data visible */
    int ncolumns = (n + 5) / 6, nrows = (n + ncolumns - 1) / ncolumns;
    double colw = sw + 4 + maxw + pad;
    double w = pad + ncolumns * colw, h = pad + nrows * lh + pad - 2;
    double inset = 5.0;
    rect cand[4] = {
        {pr.x + pr.w - inset - w, pr.y + inset, w, h},          /* NE */
        {pr.x + inset, pr.y + inset, w, h},                      /* NW */
        {pr.x + pr.w - inset - w, pr.y + pr.h - inset - h, w, h},/* SE */
        {pr.x + inset, pr.y + pr.h - inset - h, w, h},           /* SW */
    };
    int pick = 0;
    if (q->legend >= GQ_LEGEND_NE) pick = q->legend - GQ_LEGEND_NE;
    else {
        int best = -1;
        for (int i = 0; i < 4; i++) {
            int c = points_in(q, ax, ay, cand[i]);
            if (best < 0 || c < best) { best = c; pick = i; }
        }
    }
    rect r = cand[pick];
    cairo_save(cr);
    cairo_rectangle(cr, r.x, r.y, r.w, r.h);
    cairo_set_source_rgba(cr, 1, 1, 1, 0.88);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.75, 0.75, 0.75);
    cairo_set_line_width(cr, 0.5);
    cairo_set_dash(cr, NULL, 0, 0);
    cairo_stroke(cr);
    int entry = 0;
    for (int k = 0; k < q->n; k++) {
        const series *s = &q->s[k];
        if (!s->label) continue;
        double y = r.y + pad + (0.5 + entry % nrows) * lh;
        double x0 = r.x + pad + (entry / nrows) * colw, rgb[3];
        entry++;
        style_rgb(&s->st, rgb);
        if (s->kind == S_BARS || s->kind == S_HBAND) {
            cairo_rectangle(cr, x0 + 2, y - 3.2, sw - 4, 6.4);
            double a = s->kind == S_HBAND ? 0.35 : s->st.alpha;
            cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], a);
            cairo_fill(cr);
        } else {
            if (s->st.line_width_pt > 0 || s->kind == S_ERR) {
                cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], s->st.alpha);
                double lw = s->st.line_width_pt > 0 ? s->st.line_width_pt : 0.8;
                cairo_set_line_width(cr, lw);
                set_dash(cr, s->st.dash, lw);
                cairo_move_to(cr, x0, y);
                cairo_line_to(cr, x0 + sw, y);
                cairo_stroke(cr);
            }
            if (s->st.marker) draw_marker(cr, &s->st, x0 + 0.5 * sw, y);
        }
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        set_font(cr, FS_LEGEND, 0);
        text_at(cr, x0 + sw + 4, y, s->label, 0, 0.5);
    }
    cairo_restore(cr);
}

static void draw_series(cairo_t *cr, const series *s, const axis *ax, const axis *ay, rect pr)
{
    double rgb[3];
    style_rgb(&s->st, rgb);
    double lw = s->st.line_width_pt;
    switch (s->kind) {
    case S_HBAND: {
        double y0 = to_px(ay, usable(ay->scale, s->v0) ? s->v0 : ay->lo);
        double y1 = to_px(ay, s->v1);
        cairo_rectangle(cr, pr.x, fmin(y0, y1), pr.w, fabs(y1 - y0));
        cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], s->st.alpha);
        cairo_fill(cr);
        break;
    }
    case S_HLINE: case S_VLINE: {
        if (!usable(s->kind == S_HLINE ? ay->scale : ax->scale, s->v0)) break;
        cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], s->st.alpha);
        cairo_set_line_width(cr, lw > 0 ? lw : 0.9);
        set_dash(cr, s->st.dash, lw);
        if (s->kind == S_HLINE) {
            double y = to_px(ay, s->v0);
            cairo_move_to(cr, pr.x, y); cairo_line_to(cr, pr.x + pr.w, y);
        } else {
            double x = to_px(ax, s->v0);
            cairo_move_to(cr, x, pr.y); cairo_line_to(cr, x, pr.y + pr.h);
        }
        cairo_stroke(cr);
        break;
    }
    case S_BARS: {
        double base = ay->scale == GQ_SCALE_LOG ? ay->lo : 0.0;
        for (int i = 0; i < s->n; i++) {
            if (!usable(ax->scale, s->x[i]) || !gq_isfinite(s->y[i])) continue;
            double xa = to_px(ax, s->x[i] - 0.5 * s->width), xb = to_px(ax, s->x[i] + 0.5 * s->width);
            double yv = usable(ay->scale, s->y[i]) ? s->y[i] : base;
            double ya = to_px(ay, base), yb = to_px(ay, yv);
            cairo_rectangle(cr, fmin(xa, xb), fmin(ya, yb), fabs(xb - xa), fabs(yb - ya));
            if (s->rgb_each)
                cairo_set_source_rgba(cr, s->rgb_each[3 * i], s->rgb_each[3 * i + 1],
                                      s->rgb_each[3 * i + 2], s->st.alpha);
            else cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], s->st.alpha);
            cairo_fill(cr);
        }
        break;
    }
    case S_ERR: {
        cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], s->st.alpha);
        cairo_set_line_width(cr, 0.8);
        cairo_set_dash(cr, NULL, 0, 0);
        for (int i = 0; i < s->n; i++) {
            if (!usable(ax->scale, s->x[i]) || !usable(ay->scale, s->ylo[i]) ||
                !usable(ay->scale, s->yhi[i])) continue;
            double x = to_px(ax, s->x[i]), ya = to_px(ay, s->ylo[i]), yb = to_px(ay, s->yhi[i]);
            cairo_move_to(cr, x, ya); cairo_line_to(cr, x, yb);
            cairo_move_to(cr, x - 2, ya); cairo_line_to(cr, x + 2, ya);
            cairo_move_to(cr, x - 2, yb); cairo_line_to(cr, x + 2, yb);
        }
        cairo_stroke(cr);
    }   /* fall through: markers / line at y */
    /* FALLTHROUGH */
    case S_LINE: {
        if (lw > 0 && s->kind == S_LINE) {
            cairo_set_source_rgba(cr, rgb[0], rgb[1], rgb[2], s->st.alpha);
            cairo_set_line_width(cr, lw);
            cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
            set_dash(cr, s->st.dash, lw);
            int pen = 0;
            for (int i = 0; i < s->n; i++) {
                if (!usable(ax->scale, s->x[i]) || !usable(ay->scale, s->y[i])) { pen = 0; continue; }
                double x = to_px(ax, s->x[i]), y = to_px(ay, s->y[i]);
                if (pen) cairo_line_to(cr, x, y); else cairo_move_to(cr, x, y);
                pen = 1;
            }
            cairo_stroke(cr);
        }
        if (s->st.marker) {
            for (int i = 0; i < s->n; i++) {
                if (!usable(ax->scale, s->x[i]) || !usable(ay->scale, s->y[i])) continue;
                double x = to_px(ax, s->x[i]), y = to_px(ay, s->y[i]);
                if (x < pr.x - 1 || x > pr.x + pr.w + 1 || y < pr.y - 1 || y > pr.y + pr.h + 1) continue;
                draw_marker(cr, &s->st, x, y);
            }
        }
        break;
    }
    case S_TEXT: {
        if (!usable(ax->scale, s->v0) || !usable(ay->scale, s->v1)) break;
        cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
        set_font(cr, FS_LEGEND, 0);
        text_at(cr, to_px(ax, s->v0), to_px(ay, s->v1), s->text, 0.5, 0.5);
        break;
    }
    default: break;
    }
}

/* A heat-map panel inside cell. */
static void draw_heat_panel(cairo_t *cr, const panel *q, const series *s, rect cell)
{
    double title_h = q->title ? 14.0 : 2.0;
    /* y tick label width */
    set_font(cr, FS_TICK, 0);
    double ytw = 0;
    for (int j = 0; j < s->ny; j++) {
        char b[32];
        const char *t = s->yt ? s->yt[j] : (snprintf(b, sizeof b, "%d", j + 1), b);
        double w = text_w(cr, t);
        if (w > ytw) ytw = w;
    }
    double xtw = 0;
    for (int i = 0; i < s->nx; i++) {
        char b[32];
        const char *t = s->xt ? s->xt[i] : (snprintf(b, sizeof b, "%d", i + 1), b);
        double w = text_w(cr, t);
        if (w > xtw) xtw = w;
    }
    double cbw = 60.0;
    double left = cell.x + (q->ylabel ? 14.0 : 2.0) + ytw + 5.0;
    double availw = cell.x + cell.w - cbw - left;
    double bottom_room = (q->xlabel ? 14.0 : 2.0) + 6.0;
    double top = cell.y + title_h + 4.0;
    double availh = cell.y + cell.h - bottom_room - top;
    double cw = availw / s->nx;
    int rot = xtw > cw - 2;
    bottom_room += rot ? 0.72 * xtw + 4 : FS_TICK + 4;
    availh = cell.y + cell.h - bottom_room - top;
    double ch = availh / s->ny;
    double cs = fmin(cw, ch);
    /* square cells, centred in the available room */
    double gw = cs * s->nx, gh = cs * s->ny;
    double gx = left + 0.5 * (availw - gw), gy = top + 0.5 * (availh - gh);
    set_font(cr, cs > 26 ? FS_TICK : 0.30 * cs, 0);
    for (int j = 0; j < s->ny; j++)
        for (int i = 0; i < s->nx; i++) {
            double v = s->z[j * s->nx + i], rgb[3];
            double t = (v - s->vmin) / (s->vmax - s->vmin);
            if (gq_isfinite(v)) gq_plot_colormap(GQ_CMAP_VIRIDIS, t, rgb);
            else rgb[0] = rgb[1] = rgb[2] = 0.85;
            cairo_rectangle(cr, gx + i * cs, gy + j * cs, cs, cs);
            cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
            cairo_fill(cr);
            if (s->annotate && gq_isfinite(v) && cs >= 12) {
                char b[32];
                snprintf(b, sizeof b, "%.2f", v);
                double lum = 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2];
                if (lum < 0.5) cairo_set_source_rgb(cr, 1, 1, 1);
                else cairo_set_source_rgb(cr, 0, 0, 0);
                text_at(cr, gx + (i + 0.5) * cs, gy + (j + 0.5) * cs, b, 0.5, 0.5);
            }
        }
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_line_width(cr, 0.6);
    cairo_rectangle(cr, gx, gy, gw, gh);
    cairo_stroke(cr);
    set_font(cr, FS_TICK, 0);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    for (int j = 0; j < s->ny; j++) {
        char b[32];
        const char *t = s->yt ? s->yt[j] : (snprintf(b, sizeof b, "%d", j + 1), b);
        text_at(cr, gx - 4, gy + (j + 0.5) * cs, t, 1.0, 0.5);
    }
    for (int i = 0; i < s->nx; i++) {
        char b[32];
        const char *t = s->xt ? s->xt[i] : (snprintf(b, sizeof b, "%d", i + 1), b);
        double x = gx + (i + 0.5) * cs, y = gy + gh + 4;
        if (rot) {
            cairo_save(cr);
            cairo_translate(cr, x, y);
            cairo_rotate(cr, -GQ_PI / 4);
            text_at(cr, 0, 0, t, 1.0, 1.0);
            cairo_restore(cr);
        } else text_at(cr, x, y, t, 0.5, 1.0);
    }
    if (q->xlabel) {
        set_font(cr, FS_LABEL, 0);
        double yl = gy + gh + 4 + (rot ? 0.72 * xtw + 4 : FS_TICK + 4) + FS_LABEL + 1;
        text_at(cr, gx + 0.5 * gw, fmin(yl, cell.y + cell.h - 3), q->xlabel, 0.5, 0);
    }
    if (q->ylabel) {
        set_font(cr, FS_LABEL, 0);
        cairo_save(cr);
        cairo_translate(cr, gx - ytw - 14, gy + 0.5 * gh);
        cairo_rotate(cr, -GQ_PI / 2);
        text_at(cr, 0, 0, q->ylabel, 0.5, 0);
        cairo_restore(cr);
    }
    if (q->title) {
        set_font(cr, FS_TITLE, 1);
        text_at(cr, gx + 0.5 * gw, cell.y + 11, q->title, 0.5, 0);
    }
    /* colour bar */
    double bx = gx + gw + 12, bw = 9, by = gy, bh = gh;
    for (int i = 0; i < 64; i++) {
        double rgb[3];
        gq_plot_colormap(GQ_CMAP_VIRIDIS, (i + 0.5) / 64.0, rgb);
        cairo_rectangle(cr, bx, by + bh - (i + 1) * bh / 64.0, bw, bh / 64.0 + 0.3);
        cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
        cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_rectangle(cr, bx, by, bw, bh);
    cairo_stroke(cr);
    axis ac;
    axis_setup(&ac, GQ_SCALE_LINEAR, s->vmin, s->vmax, s->vmin, s->vmax, 0, 5, 0);
    axis_map(&ac, by + bh, by);
    set_font(cr, FS_TICK, 0);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    for (int i = 0; i < ac.nt; i++) {
        double y = to_px(&ac, ac.t[i]);
        cairo_move_to(cr, bx + bw, y); cairo_line_to(cr, bx + bw + 2.5, y);
        cairo_stroke(cr);
        text_at(cr, bx + bw + 4, y, ac.tl[i], 0, 0.5);
    }
    if (s->cbar) {
        set_font(cr, FS_LABEL, 0);
        cairo_save(cr);
        cairo_translate(cr, bx + bw + 36, by + 0.5 * bh);
        cairo_rotate(cr, -GQ_PI / 2);
        text_at(cr, 0, 0, s->cbar, 0.5, 0);
        cairo_restore(cr);
    }
}

static void draw_panel(cairo_t *cr, const panel *q, rect cell)
{
    int hk = panel_is_heat(q);
    if (hk) { draw_heat_panel(cr, q, &q->s[hk - 1], cell); return; }

    double dxlo, dxhi, dylo, dyhi;
    int zx, zy;
    data_range(q, 0, &dxlo, &dxhi, &zx);
    data_range(q, 1, &dylo, &dyhi, &zy);
    axis ax, ay;
    int tx = (int)(cell.w / 62.0), ty = (int)(cell.h / 38.0);
    if (tx < 3) tx = 3;
    if (ty < 3) ty = 3;
    if (tx > 10) tx = 10;
    if (ty > 8) ty = 8;
    axis_setup(&ax, q->xscale, q->xlo, q->xhi, dxlo, dxhi, zx, tx, q->int_xticks);
    axis_setup(&ay, q->yscale, q->ylo, q->yhi, dylo, dyhi, zy, ty, 0);

    /* margins from the tick labels */
    double ytw = 0;
    for (int i = 0; i < ay.nt; i++) {
        double w = tick_label_w(cr, &ay, i);
        if (w > ytw) ytw = w;
    }
    double title_h = q->title ? 15.0 : 4.0;
    double exp_h = ay.offset_exp || ay.offset_val != 0 ? 9.0 : 0.0;
    rect pr;
    pr.x = cell.x + (q->ylabel ? 14.0 : 3.0) + ytw + 5.0;
    pr.y = cell.y + fmax(title_h, exp_h + 4.0);
    pr.w = cell.x + cell.w - 8.0 - pr.x - (ax.offset_exp ? 22.0 : 0.0) - (ax.offset_val != 0 ? 24.0 : 0.0);
    pr.h = cell.y + cell.h - pr.y - (FS_TICK + 6.0) - (q->xlabel ? 13.0 : 2.0);
    if (pr.w < 20 || pr.h < 20) return;
    axis_map(&ax, pr.x, pr.x + pr.w);
    axis_map(&ay, pr.y + pr.h, pr.y);

    /* background and grid */
    cairo_set_dash(cr, NULL, 0, 0);
    cairo_set_line_width(cr, 0.4);
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    for (int i = 0; i < ax.nt; i++) {
        double x = to_px(&ax, ax.t[i]);
        if (x < pr.x || x > pr.x + pr.w) continue;
        cairo_move_to(cr, x, pr.y); cairo_line_to(cr, x, pr.y + pr.h);
    }
    for (int i = 0; i < ay.nt; i++) {
        double y = to_px(&ay, ay.t[i]);
        if (y < pr.y || y > pr.y + pr.h) continue;
        cairo_move_to(cr, pr.x, y); cairo_line_to(cr, pr.x + pr.w, y);
    }
    cairo_stroke(cr);
    if (ax.nminor || ay.nminor) {
        cairo_set_source_rgb(cr, 0.94, 0.94, 0.94);
        cairo_set_line_width(cr, 0.3);
        for (int i = 0; i < ax.nminor; i++) {
            double x = to_px(&ax, ax.minor[i]);
            cairo_move_to(cr, x, pr.y); cairo_line_to(cr, x, pr.y + pr.h);
        }
        for (int i = 0; i < ay.nminor; i++) {
            double y = to_px(&ay, ay.minor[i]);
            cairo_move_to(cr, pr.x, y); cairo_line_to(cr, pr.x + pr.w, y);
        }
        cairo_stroke(cr);
    }

    /* data, clipped: bands, bars, reference lines, then curves */
    cairo_save(cr);
    cairo_rectangle(cr, pr.x, pr.y, pr.w, pr.h);
    cairo_clip(cr);
    static const int order[] = {S_HBAND, S_BARS, S_HLINE, S_VLINE, S_ERR, S_LINE, S_TEXT};
    for (size_t o = 0; o < sizeof order / sizeof order[0]; o++)
        for (int k = 0; k < q->n; k++)
            if (q->s[k].kind == order[o]) draw_series(cr, &q->s[k], &ax, &ay, pr);
    cairo_restore(cr);

    /* frame, ticks, tick labels */
    cairo_set_dash(cr, NULL, 0, 0);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    cairo_set_line_width(cr, 0.7);
    cairo_rectangle(cr, pr.x, pr.y, pr.w, pr.h);
    cairo_stroke(cr);
    cairo_set_line_width(cr, 0.6);
    for (int i = 0; i < ax.nt; i++) {
        double x = to_px(&ax, ax.t[i]);
        if (x < pr.x - 0.5 || x > pr.x + pr.w + 0.5) continue;
        cairo_move_to(cr, x, pr.y + pr.h); cairo_line_to(cr, x, pr.y + pr.h + 3);
    }
    for (int i = 0; i < ay.nt; i++) {
        double y = to_px(&ay, ay.t[i]);
        if (y < pr.y - 0.5 || y > pr.y + pr.h + 0.5) continue;
        cairo_move_to(cr, pr.x, y); cairo_line_to(cr, pr.x - 3, y);
    }
    cairo_stroke(cr);
    cairo_set_line_width(cr, 0.4);
    for (int i = 0; i < ax.nminor; i++) {
        double x = to_px(&ax, ax.minor[i]);
        cairo_move_to(cr, x, pr.y + pr.h); cairo_line_to(cr, x, pr.y + pr.h + 1.6);
    }
    for (int i = 0; i < ay.nminor; i++) {
        double y = to_px(&ay, ay.minor[i]);
        cairo_move_to(cr, pr.x, y); cairo_line_to(cr, pr.x - 1.6, y);
    }
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    set_font(cr, FS_TICK, 0);
    for (int i = 0; i < ax.nt; i++) {
        double x = to_px(&ax, ax.t[i]);
        if (x < pr.x - 0.5 || x > pr.x + pr.w + 0.5) continue;
        if (ax.tl_pow[i] != NO_POW) pow_label(cr, x, pr.y + pr.h + 5, ax.tl_pow[i], FS_TICK, 0.5, 1, 1);
        else text_at(cr, x, pr.y + pr.h + 5, ax.tl[i], 0.5, 1);
    }
    for (int i = 0; i < ay.nt; i++) {
        double y = to_px(&ay, ay.t[i]);
        if (y < pr.y - 0.5 || y > pr.y + pr.h + 0.5) continue;
        if (ay.tl_pow[i] != NO_POW) pow_label(cr, pr.x - 5, y, ay.tl_pow[i], FS_TICK, 1, 0.5, 1);
        else text_at(cr, pr.x - 5, y, ay.tl[i], 1, 0.5);
    }
    /* "x10^E" and "+offset" labels */
    if (ax.offset_exp || ax.offset_val != 0) {
        set_font(cr, FS_TICK, 0);
        double x0 = pr.x + pr.w + 2, w = 0;
        if (ax.offset_exp) {
            w = text_w(cr, "\u00d7");
            text_at(cr, x0, pr.y + pr.h + 5, "\u00d7", 0, 1);
            w += pow_label(cr, x0 + w, pr.y + pr.h + 5, ax.offset_exp, FS_TICK, 0, 1, 1);
        }
        if (ax.offset_val != 0) {
            char b[40];
            snprintf(b, sizeof b, "%+.10g", ax.offset_val);
            text_at(cr, x0 + w + 2, pr.y + pr.h + 5, b, 0, 1);
        }
    }
    if (ay.offset_exp || ay.offset_val != 0) {
        set_font(cr, FS_TICK, 0);
        double w = 0;
        if (ay.offset_exp) {
            w = text_w(cr, "\u00d7");
            text_at(cr, pr.x, pr.y - 3, "\u00d7", 0, 0);
            w += pow_label(cr, pr.x + w, pr.y - 3, ay.offset_exp, FS_TICK, 0, 0, 1);
        }
        if (ay.offset_val != 0) {
            char b[40];
            snprintf(b, sizeof b, "%+.10g", ay.offset_val);
            text_at(cr, pr.x + w + 2, pr.y - 3, b, 0, 0);
        }
    }
    /* axis labels and title */
    if (q->xlabel) {
        set_font(cr, FS_LABEL, 0);
        text_at(cr, pr.x + 0.5 * pr.w, cell.y + cell.h - 3, q->xlabel, 0.5, 0);
    }
    if (q->ylabel) {
        set_font(cr, FS_LABEL, 0);
        cairo_save(cr);
        cairo_translate(cr, cell.x + 10, pr.y + 0.5 * pr.h);
        cairo_rotate(cr, -GQ_PI / 2);
        text_at(cr, 0, 0, q->ylabel, 0.5, 0);
        cairo_restore(cr);
    }
    if (q->title) {
        set_font(cr, FS_TITLE, 1);
        text_at(cr, pr.x + 0.5 * pr.w, pr.y - 5, q->title, 0.5, 0);
    }
    draw_legend(cr, q, &ax, &ay, pr);
}

static void draw_all(cairo_t *cr, const gq_plot *p)
{
    cairo_font_options_t *fo = cairo_font_options_create();
    cairo_font_options_set_hint_metrics(fo, CAIRO_HINT_METRICS_OFF);
    cairo_font_options_set_hint_style(fo, CAIRO_HINT_STYLE_NONE);
    cairo_set_font_options(cr, fo);
    cairo_font_options_destroy(fo);

    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    double top = 0;
    if (p->suptitle) {
        set_font(cr, FS_TITLE + 1, 1);
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        text_at(cr, 0.5 * p->w_pt, 13, p->suptitle, 0.5, 0);
        top = 18;
    }
    double cw = p->w_pt / p->ncols, ch = (p->h_pt - top) / p->nrows;
    for (int r = 0; r < p->nrows; r++)
        for (int c = 0; c < p->ncols; c++) {
            rect cell = {c * cw + 2, top + r * ch + 2, cw - 4, ch - 4};
            draw_panel(cr, &p->pn[r * p->ncols + c], cell);
        }
}

static int ends_with(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && strcmp(s + a - b, suf) == 0;
}

int gq_plot_write(gq_plot *p, const char *png_path, const char *vec_path, double dpi,
                  gq_error *err)
{
    if (!p) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_plot_write: no plot");
    int any = 0;
    for (int i = 0; i < p->nrows * p->ncols; i++) any += p->pn[i].n;
    if (!any) return gq_error_set(err, GQ_EINTERNAL, png_path, 0, NULL, "plot has no data");
    if (png_path) {
        if (!(dpi > 10 && dpi < 2400)) dpi = 150.0;
        int W = (int)lround(p->w_pt / 72.0 * dpi), H = (int)lround(p->h_pt / 72.0 * dpi);
        cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
        if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
            cairo_surface_destroy(s);
            return gq_error_set(err, GQ_ENOMEM, png_path, 0, NULL, "cannot create a %dx%d image", W, H);
        }
        cairo_t *cr = cairo_create(s);
        cairo_scale(cr, dpi / 72.0, dpi / 72.0);
        draw_all(cr, p);
        cairo_destroy(cr);
        cairo_surface_flush(s);
        int rc = gq_png_write_rgb24(cairo_image_surface_get_data(s), W, H,
                                    cairo_image_surface_get_stride(s), png_path, err);
        cairo_surface_destroy(s);
        if (rc) return rc;
    }
    if (vec_path) {
        cairo_surface_t *s = ends_with(vec_path, ".svg")
                                 ? cairo_svg_surface_create(vec_path, p->w_pt, p->h_pt)
                                 : cairo_pdf_surface_create(vec_path, p->w_pt, p->h_pt);
        if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
            cairo_status_t st = cairo_surface_status(s);
            cairo_surface_destroy(s);
            return gq_error_set(err, GQ_EIO, vec_path, 0, NULL, "cannot write vector figure: %s",
                                cairo_status_to_string(st));
        }
        cairo_t *cr = cairo_create(s);
        draw_all(cr, p);
        cairo_destroy(cr);
        cairo_surface_finish(s);
        cairo_status_t st = cairo_surface_status(s);
        cairo_surface_destroy(s);
        if (st != CAIRO_STATUS_SUCCESS)
            return gq_error_set(err, GQ_EIO, vec_path, 0, NULL, "cannot write vector figure: %s",
                                cairo_status_to_string(st));
    }
    return GQ_OK;
}

static void csv_field(FILE *f, const char *s)
{
    fputc('"', f);
    for (; s && *s; s++) {
        if (*s == '"') fputc('"', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

/* ",v" with v as %.10g into o (strfromd: the digits of printf's %.10g,
** without a format parsed for every number); returns the length. */
static int put_g10(char *o, double v)
{
    o[0] = ',';
    return 1 + strfromd(o + 1, 40, "%.10g", v);
}

/* The points of a line, error-bar or bar series: one row each,
** "panel,series,"label",x,y,ylo,yhi" (ylo, yhi empty but for error bars). */
static int csv_points(FILE *f, int panel_no, int series_no, const series *s)
{
    const char *lab = s->label ? s->label : "";
    size_t nl = strlen(lab), np = 0;
    char *pre = malloc(2 * nl + 32);   /* the row's start, the same for every point */
    if (!pre) return -1;
    np = (size_t)snprintf(pre, 32, "%d,%d,\"", panel_no, series_no);
    for (const char *c = lab; *c; c++) {
        if (*c == '"') pre[np++] = '"';
        pre[np++] = *c;
    }
    pre[np++] = '"';
    for (int j = 0; j < s->n; j++) {
        char num[4 * 48 + 8];
        int w = put_g10(num, s->x[j]);
        w += put_g10(num + w, s->y[j]);
        if (s->kind == S_ERR) {
            w += put_g10(num + w, s->ylo[j]);
            w += put_g10(num + w, s->yhi[j]);
            num[w++] = '\n';
        } else {
            memcpy(num + w, ",,\n", 3);
            w += 3;
        }
        fwrite(pre, 1, np, f);
        fwrite(num, 1, (size_t)w, f);
    }
    free(pre);
    return 0;
}

int gq_plot_write_csv(const gq_plot *p, const char *csv_path, gq_error *err)
{
    if (!p || !csv_path) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_plot_write_csv: bad arguments");
    FILE *f = fopen(csv_path, "w");
    if (!f) return gq_error_set(err, GQ_EIO, csv_path, 0, NULL, "cannot open for writing");
    int bad = setvbuf(f, NULL, _IOFBF, 1 << 16) != 0;   /* large files: fewer writes */
    fprintf(f, "panel,series,label,x,y,ylo,yhi\n");
    for (int i = 0; i < p->nrows * p->ncols; i++) {
        const panel *q = &p->pn[i];
        for (int k = 0; k < q->n; k++) {
            const series *s = &q->s[k];
            if (s->kind == S_LINE || s->kind == S_ERR || s->kind == S_BARS) {
                if (csv_points(f, i + 1, k + 1, s)) bad = 1;
            } else if (s->kind == S_HLINE || s->kind == S_VLINE || s->kind == S_HBAND) {
                fprintf(f, "%d,%d,", i + 1, k + 1);
                csv_field(f, s->label ? s->label : (s->kind == S_HBAND ? "band" : "reference line"));
                if (s->kind == S_HLINE) fprintf(f, ",,%.10g,,\n", s->v0);
                else if (s->kind == S_VLINE) fprintf(f, ",%.10g,,,\n", s->v0);
                else fprintf(f, ",,,%.10g,%.10g\n", s->v0, s->v1);
            } else if (s->kind == S_HEAT) {
                for (int r = 0; r < s->ny; r++)
                    for (int c = 0; c < s->nx; c++) {
                        fprintf(f, "%d,%d,", i + 1, k + 1);
                        char lab[160];
                        snprintf(lab, sizeof lab, "%s | %s", s->yt ? s->yt[r] : "", s->xt ? s->xt[c] : "");
                        csv_field(f, lab);
                        fprintf(f, ",%d,%.10g,,\n", c + 1, s->z[r * s->nx + c]);
                    }
            }
        }
    }
    if (ferror(f)) bad = 1;
    if (fclose(f) != 0 || bad) return gq_error_set(err, GQ_EIO, csv_path, 0, NULL, "write failed");
    return GQ_OK;
}

/* ------------------------------------------------------------ cost */

long gq_plot_n_points(const gq_plot *p)
{
    long n = 0;
    for (int i = 0; p && i < p->nrows * p->ncols; i++) {
        const panel *q = &p->pn[i];
        for (int k = 0; k < q->n; k++)
            n += q->s[k].kind == S_HEAT ? (long)q->s[k].nx * q->s[k].ny : q->s[k].n;
    }
    return n;
}

/* ------------------------------------------------------------ digest */

static void dg_bytes(struct sha256_ctx *h, const void *p, size_t n) { sha256_update(h, n, (const uint8_t *)p); }
static void dg_int(struct sha256_ctx *h, long long v) { dg_bytes(h, &v, sizeof v); }
static void dg_dbl(struct sha256_ctx *h, double v) { dg_bytes(h, &v, sizeof v); }

static void dg_str(struct sha256_ctx *h, const char *s)
{
    if (!s) { dg_int(h, -1); return; }
    size_t n = strlen(s);
    dg_int(h, (long long)n);
    dg_bytes(h, s, n);
}

static void dg_arr(struct sha256_ctx *h, const double *a, long long n)
{
    if (!a || n < 0) { dg_int(h, -1); return; }
    dg_int(h, n);
    dg_bytes(h, a, (size_t)n * sizeof *a);
}

static void dg_strs(struct sha256_ctx *h, char *const *s, int n)
{
    if (!s) { dg_int(h, -1); return; }
    dg_int(h, n);
    for (int i = 0; i < n; i++) dg_str(h, s[i]);
}

void gq_plot_digest(const gq_plot *p, unsigned char out[32])
{
    struct sha256_ctx h;
    sha256_init(&h);
    if (p) {
        dg_int(&h, p->nrows);
        dg_int(&h, p->ncols);
        dg_dbl(&h, p->w_pt);
        dg_dbl(&h, p->h_pt);
        dg_str(&h, p->suptitle);
        for (int i = 0; i < p->nrows * p->ncols; i++) {
            const panel *q = &p->pn[i];
            dg_str(&h, q->title);
            dg_str(&h, q->xlabel);
            dg_str(&h, q->ylabel);
            dg_int(&h, q->xscale);
            dg_int(&h, q->yscale);
            dg_dbl(&h, q->xlo);
            dg_dbl(&h, q->xhi);
            dg_dbl(&h, q->ylo);
            dg_dbl(&h, q->yhi);
            dg_int(&h, q->legend);
            dg_int(&h, q->int_xticks);
            dg_int(&h, q->next_color);
            dg_int(&h, q->n);
            for (int k = 0; k < q->n; k++) {
                const series *s = &q->s[k];
                dg_int(&h, s->kind);
                dg_int(&h, s->n);
                dg_arr(&h, s->x, s->n);
                dg_arr(&h, s->y, s->n);
                dg_arr(&h, s->ylo, s->n);
                dg_arr(&h, s->yhi, s->n);
                dg_arr(&h, s->rgb_each, 3LL * s->n);
                dg_dbl(&h, s->width);
                dg_dbl(&h, s->v0);
                dg_dbl(&h, s->v1);
                dg_str(&h, s->label);
                const gq_plot_style *st = &s->st;
                dg_int(&h, st->color);
                for (int c = 0; c < 3; c++) dg_dbl(&h, st->rgb[c]);
                dg_dbl(&h, st->line_width_pt);
                dg_int(&h, st->dash);
                dg_int(&h, st->marker);
                dg_dbl(&h, st->marker_size_pt);
                dg_int(&h, st->marker_filled);
                dg_dbl(&h, st->alpha);
                dg_int(&h, s->nx);
                dg_int(&h, s->ny);
                dg_arr(&h, s->z, (long long)s->nx * s->ny);
                dg_dbl(&h, s->vmin);
                dg_dbl(&h, s->vmax);
                dg_str(&h, s->cbar);
                dg_int(&h, s->annotate);
                dg_strs(&h, s->xt, s->nx);
                dg_strs(&h, s->yt, s->ny);
                dg_str(&h, s->text);
            }
        }
    }
    sha256_digest(&h, SHA256_DIGEST_SIZE, out);
}
