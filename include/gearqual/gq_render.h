/*
** gq_render.h -- off-screen figures: a small cairo plotting module (gq_plot),
** 3-D mode-shape pictures rendered with OSMesa (gq_ms3d), and the figure set
** of a run (gq_render_figures), which the report places.
**
** Usage (plot):
**     gq_plot *p = gq_plot_alloc(1, 1, 6.5, 3.6);       // 1 x 1 panels, inches
**     gq_plot_labels(p, "Mesh stiffness", "mesh cycle fraction [-]", "k [N/m]");
**     gq_plot_style st = gq_plot_style_line(0);
**     gq_plot_line(p, n, x, y, "stage I sun-planet", &st);
**     gq_plot_hline(p, k_mean, "mean", NULL);
**     gq_plot_write(p, "fig.png", "fig.pdf", 150.0, &err);   // PNG at 150 dpi + vector PDF
**     gq_plot_free(p);
**
** Usage (3-D mode shape):
**     gq_ms3d *r = gq_ms3d_alloc(800, 400, 2, &err);          // 2x supersampled
**     gq_ms3d_render(r, c, names, ndof, shape, 0.0, "Mode 5", &err);
**     gq_ms3d_write_png(r, "mode_05.png", &err);
**     gq_ms3d_free(r);
**
** Usage (the figures of a run, called by the pipeline):
**     gq_figures figs = {0};
**     gq_render_figures("OUT/figures", c, m, r, k, &figs, &err);
**     ... figs.f[i].png_path, figs.f[i].caption, figs.f[i].section ...
**     gq_figures_free_contents(&figs);
**
** Everything here writes files (PNG, PDF/SVG, CSV) and is outside the
** numerical core. Pixels are deterministic: the same input gives the same
** image (cairo's and Mesa's software rasterisers, no clocks, no randomness).
*/
#ifndef GQ_RENDER_H
#define GQ_RENDER_H

#include <stdio.h>

#include "gq_core.h"
#include "gq_case.h"
#include "gq_model.h"
#include "gq_results.h"
#include "gq_check.h"

/* ------------------------------------------------------------------ plot */

typedef struct gq_plot gq_plot;

enum { GQ_SCALE_LINEAR = 0, GQ_SCALE_LOG = 1 };
enum { GQ_MARK_NONE = 0, GQ_MARK_CIRCLE, GQ_MARK_SQUARE, GQ_MARK_TRIANGLE, GQ_MARK_DIAMOND,
       GQ_MARK_CROSS, GQ_MARK_PLUS };
enum { GQ_DASH_SOLID = 0, GQ_DASH_DASHED, GQ_DASH_DOTTED, GQ_DASH_DASHDOT };
enum { GQ_LEGEND_AUTO = 0, GQ_LEGEND_NONE, GQ_LEGEND_NE, GQ_LEGEND_NW, GQ_LEGEND_SE, GQ_LEGEND_SW };

/* Number of colours of the palette (Okabe-Ito, colour-blind safe). */
#define GQ_PLOT_NCOLORS 8

typedef struct gq_plot_style {
    int color;            /* palette index (taken modulo GQ_PLOT_NCOLORS), or -1: use rgb */
    double rgb[3];        /* 0..1, when color == -1 */
    double line_width_pt; /* 0: no line */
    int dash;             /* GQ_DASH_* */
    int marker;           /* GQ_MARK_* */
    double marker_size_pt;
    int marker_filled;    /* 1 filled, 0 open */
    double alpha;         /* 0..1 opacity (0 is read as 1) */
} gq_plot_style;

/* A solid 1.2 pt line of palette colour i, no markers. */
gq_plot_style gq_plot_style_line(int color);
/* Markers only (no line) of palette colour i. */
gq_plot_style gq_plot_style_marker(int color, int marker, int filled);
/* Palette colour i (modulo GQ_PLOT_NCOLORS) as RGB in 0..1. */
void gq_plot_palette(int i, double rgb[3]);

/* Colour maps for t in [0, 1] (clamped): viridis (heat maps) and a grey-blue
** to amber to red map for displacement magnitude (mode shapes). */
enum { GQ_CMAP_VIRIDIS = 0, GQ_CMAP_DISPLACEMENT = 1 };
void gq_plot_colormap(int map, double t, double rgb[3]);

/* A figure of nrows x ncols panels, width_in x height_in inches. The first
** panel is selected. NULL on ENOMEM or bad arguments. */
gq_plot *gq_plot_alloc(int nrows, int ncols, double width_in, double height_in);
void gq_plot_free(gq_plot *p);

/* Select panel i (row-major, 0-based) for the calls below. Returns 0, or
** GQ_EINTERNAL when i is out of range. */
int gq_plot_select(gq_plot *p, int panel);

/* Panel title and axis labels (units in the labels: "k [N/m]"). NULL keeps. */
void gq_plot_labels(gq_plot *p, const char *title, const char *xlabel, const char *ylabel);
/* A line of text over all panels (figure title); NULL or "" for none. */
void gq_plot_suptitle(gq_plot *p, const char *title);
/* Axis scales (GQ_SCALE_*). Log axes drop non-positive data. */
void gq_plot_scales(gq_plot *p, int xscale, int yscale);
/* Fixed axis ranges; NaN leaves that end automatic. */
void gq_plot_xlim(gq_plot *p, double lo, double hi);
void gq_plot_ylim(gq_plot *p, double lo, double hi);
/* Legend position (GQ_LEGEND_*; AUTO picks the emptiest corner). */
void gq_plot_legend(gq_plot *p, int where);
/* Integer x ticks only (e.g. mode order). */
void gq_plot_integer_xticks(gq_plot *p, int on);

/* Data series; the data are copied. label NULL or "": not in the legend.
** style NULL: next palette colour, solid line. NaN points break lines.
** Return 0 or GQ_ENOMEM / GQ_EINTERNAL (n < 1). */
int gq_plot_line(gq_plot *p, int n, const double *x, const double *y, const char *label,
                 const gq_plot_style *style);
/* Vertical error bars from ylo to yhi at x, with caps; marker at y if style has one. */
int gq_plot_errorbars(gq_plot *p, int n, const double *x, const double *y, const double *ylo,
                      const double *yhi, const char *label, const gq_plot_style *style);
/* Vertical bars from 0 to y, width in x units. rgb_each: NULL, or n*3 colours
** (0..1) overriding the style per bar. */
int gq_plot_bars(gq_plot *p, int n, const double *x, const double *y, double width,
                 const char *label, const gq_plot_style *style, const double *rgb_each);
/* Reference overlays: horizontal or vertical line across the panel, and a
** shaded horizontal band [y0, y1] (e.g. a tolerance). style NULL: grey dashed. */
int gq_plot_hline(gq_plot *p, double y, const char *label, const gq_plot_style *style);
int gq_plot_vline(gq_plot *p, double x, const char *label, const gq_plot_style *style);
int gq_plot_hband(gq_plot *p, double y0, double y1, const char *label, const double rgb[3]);
/* Heat map of z (ny rows x nx columns, row-major, row 0 drawn at the top)
** over cells; values mapped from vmin to vmax (viridis), a colour bar with
** cbar_label, cell values written when annotate. xticks/yticks: nx / ny
** labels or NULL (then 1..n). */
int gq_plot_heatmap(gq_plot *p, int nx, int ny, const double *z, double vmin, double vmax,
                    const char *cbar_label, int annotate, const char *const *xticks,
                    const char *const *yticks);
/* Text at data coordinates (x, y) of the current panel. */
int gq_plot_text(gq_plot *p, double x, double y, const char *text);

/* Draw and write: png_path (RGB, dpi pixels per inch) and vec_path (vector
** PDF, or SVG when it ends in ".svg"); either may be NULL. Errors: GQ_EIO
** naming the file, GQ_EINTERNAL (no data to draw). */
int gq_plot_write(gq_plot *p, const char *png_path, const char *vec_path, double dpi,
                  gq_error *err);
/* Every series of every panel as CSV (panel,series,label,x,y,ylo,yhi). */
int gq_plot_write_csv(const gq_plot *p, const char *csv_path, gq_error *err);

/* The number of points (heat-map cells) of every series of p: what the
** drawing costs grow with (the render stage starts the dearest first). */
long gq_plot_n_points(const gq_plot *p);

/* Tick positions the plot would use on an axis from lo to hi (linear or
** log), at most max_ticks; returns the count (exposed for tests). */
int gq_plot_ticks(double lo, double hi, int scale, int target, double *ticks, int max_ticks);

/* Write a cairo RGB24 image (width x height pixels, 32 bit per pixel
** 0x00RRGGBB native-endian, stride bytes per row) as an 8-bit RGB PNG
** (src/render/png.c: zlib level 2, no row filter; deterministic). Errors:
** GQ_EIO naming the file (nothing left behind), GQ_ENOMEM, GQ_EINTERNAL. */
int gq_png_write_rgb24(const unsigned char *data, int width, int height, int stride,
                       const char *path, gq_error *err);

/* SHA-256 of everything gq_plot_write draws from p (sizes, panels, series
** data, labels, styles): two plots with the same digest give the same
** files. */
void gq_plot_digest(const gq_plot *p, unsigned char out[32]);

/* ---------------------------------------------------- 3-D mode shapes */

typedef struct gq_ms3d gq_ms3d;

/* An off-screen OSMesa renderer producing width_px x height_px images,
** rendered at ssaa (1..4) times the size and box-filtered (antialiasing).
** Plan once, render many. NULL with err filled when OSMesa fails. */
gq_ms3d *gq_ms3d_alloc(int width_px, int height_px, int ssaa, gq_error *err);
/* OSMesa is loaded at the first gq_ms3d_alloc (dlopen; GQ_EIO when it
** cannot be). gq_ms3d_preload starts the loading on a thread of its own, so
** that a run that will draw mode shapes has it loaded by then (about 75 ms
** of relocations and constructors of OSMesa and LLVM); gq_ms3d_preload_wait
** joins that thread (call it before the process ends). Both are idempotent. */
void gq_ms3d_preload(void);
void gq_ms3d_preload_wait(void);
void gq_ms3d_free(gq_ms3d *r);

/* Render one mode shape of the case's transmission: every stage side by side
** (stage 1 left), each with its sun, planets (at psi_rad), ring and carrier as
** gear bodies (teeth when the case gives gear geometry), the undeformed
** position as a faint dashed ghost, the deformed position lit and coloured by
** the displacement magnitude of each body, with a colour scale.
**   coord[ndof]: coordinate names "s1.x_s", "s1.xi_2", "s2.u_c", ...
**   shape[ndof]: displacements in the case's coordinates (m; u = r theta).
**   Translations x, y (sun, ring, carrier) and xi, eta (planets, radial and
**   tangential in the carrier frame) move the bodies; u turns a body by u/r
**   (r: base radius; carrier: r_c). Unknown names are ignored.
**   scale: drawing magnification; <= 0 picks one so that the largest
**   displacement is 12 % of the largest carrier radius.
**   title: line at the top, may be NULL.
** Errors: GQ_EINTERNAL (no stage), GQ_EIO (GL error). */
int gq_ms3d_render(gq_ms3d *r, const gq_case *c, const char *const *coord, int ndof,
                   const double *shape, double scale, const char *title, gq_error *err);
/* The last rendering: width x height pixels, cairo RGB24 layout (32 bit per
** pixel, 0x00RRGGBB native-endian), row stride in bytes in *stride. */
const unsigned char *gq_ms3d_pixels(const gq_ms3d *r, int *width, int *height, int *stride);
/* The magnification the last rendering used. */
double gq_ms3d_scale(const gq_ms3d *r);
/* Pixel position (x right, y down, final image) of the point (x_m, y_m) in
** the plane of the gear faces of stage j (0-based) of the last rendering. */
int gq_ms3d_project(const gq_ms3d *r, int stage, double x_m, double y_m, double *px, double *py);
int gq_ms3d_write_png(const gq_ms3d *r, const char *png_path, gq_error *err);

/* ------------------------------------------------- figures of a run */

enum { GQ_FIG_PLOT = 0, GQ_FIG_MODESHAPE = 1 };

typedef struct gq_figure {
    char id[64];          /* "modal_frequencies", "stiffness_s1_sun", "modeshape_05" */
    char section[32];     /* the analysis it belongs to: "modal", "stiffness", ... */
    int kind;             /* GQ_FIG_* */
    char png_path[1100];
    char vec_path[1100];  /* PDF or SVG beside the PNG, "" if none */
    char csv_path[1100];  /* data of the plotted curves, "" if none */
    char caption[640];
    int width_px, height_px;
    int order;            /* mode order (1-based) for mode shapes, else 0 */
} gq_figure;

typedef struct gq_figures {
    int n, cap;
    gq_figure *f;
    double time_plots_s;     /* wall time spent on plots (summed over the jobs) */
    double time_modes_s;     /* wall time spent on 3-D mode shapes */
    int n_reused;            /* figures drawn ahead and kept (gq_render_figures_cached) */
} gq_figures;

/* Make every figure the results allow, in fig_dir (created if missing):
** <id>.png (150 dpi), <id>.pdf (vector) and <id>.csv (plotted data) per
** plot, <id>.png per mode shape. A figure whose results keys are absent is
** skipped silently; reference values come from the checks k (may be NULL),
** never from expected.ini. m may be NULL. out is appended to (start from a
** zeroed struct). Errors: GQ_EIO (a file could not be written, names it),
** GQ_ENOMEM. */
int gq_render_figures(const char *fig_dir, const gq_case *c, const gq_model *m,
                      const gq_results *r, const gq_checks *k, gq_figures *out, gq_error *err);

/* Figures drawn ahead of the run's end. While the last analyses still run,
** a thread with nothing else to do may draw the figures that the results
** so far allow (gq_render_figures_ahead, on that thread alone, stopping
** between two figures when stop(stop_user) returns nonzero); fc remembers
** each drawn file set with the digest of what it was drawn from (one entry
** per file set: called again with later results, it draws only the figures
** whose digest changed, over their files). The final
** gq_render_figures_cached plans the whole set from the final results and
** checks and draws only the figures whose digest differs from what was
** drawn ahead (a figure that depends on a late analysis, or on a check of
** one), and removes files drawn ahead that the final set does not have. So
** the files are those gq_render_figures would write, whatever was drawn
** ahead. Errors ahead are the caller's to ignore: the final call redraws. */
typedef struct gq_figcache gq_figcache;
gq_figcache *gq_figcache_alloc(void);
void gq_figcache_free(gq_figcache *fc);
/* Number of figures drawn ahead so far. */
int gq_figcache_count(const gq_figcache *fc);
int gq_render_figures_ahead(const char *fig_dir, const gq_case *c, const gq_model *m,
                            const gq_results *r, const gq_checks *k, gq_figcache *fc,
                            int (*stop)(void *), void *stop_user, gq_error *err);
/* gq_render_figures reusing what fc holds (fc NULL: draw everything). */
int gq_render_figures_cached(const char *fig_dir, const gq_case *c, const gq_model *m,
                             const gq_results *r, const gq_checks *k, const gq_figcache *fc,
                             gq_figures *out, gq_error *err);
/* The same, with one more job: side(side_user) runs on one of the drawing
** threads beside the figures (a job that writes other files of the package),
** its status into *side_rc (set only when the drawing started: GQ_OK before). */
int gq_render_figures_side(const char *fig_dir, const gq_case *c, const gq_model *m,
                           const gq_results *r, const gq_checks *k, const gq_figcache *fc,
                           int (*side)(void *), void *side_user, int *side_rc, gq_figures *out,
                           gq_error *err);

/* Free the list held by f (not f itself); accepts NULL. */
void gq_figures_free_contents(gq_figures *f);

/* Find a figure by id; NULL if absent. */
const gq_figure *gq_figures_find(const gq_figures *f, const char *id);

#endif
