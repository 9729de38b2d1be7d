/*
** test_report.c -- figures and the PDF report: plot ticks and pixels, the
** 3-D mode-shape renderer (it moves the parts a mode moves, deterministic
** pixels), the figure set of hand-built results, the template reader, and a
** produced PDF opened with poppler's tools and qpdf.
**
** Every test writes below a fresh folder in /tmp and removes nothing it did
** not create. The PDF tests need pdfinfo, pdftotext, pdfimages and qpdf
** (poppler-utils, qpdf: in scripts/deps.sh).
*/
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cairo.h>

#include "gq_io.h"
#include "gq_render.h"
#include "gq_report.h"
#include "gq_run.h"
#include "fixtures.h"

/* ------------------------------------------------------------ helpers */

static char g_tmp[256];

static const char *tmpdir(void)
{
    if (!g_tmp[0]) {
        snprintf(g_tmp, sizeof g_tmp, "/tmp/gq_test_report_XXXXXX");
        if (!mkdtemp(g_tmp)) snprintf(g_tmp, sizeof g_tmp, "/tmp");
    }
    return g_tmp;
}

static void tpath(char *buf, size_t n, const char *name)
{
    snprintf(buf, n, "%s/%s", tmpdir(), name);
}

static long file_size(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 ? (long)st.st_size : -1;
}

/* Run a shell command, capture stdout (up to n-1 bytes); exit status. */
static int run_capture(const char *cmd, char *out, size_t n)
{
    FILE *f = popen(cmd, "r");
    if (!f) return -1;
    size_t k = 0;
    if (out && n) {
        size_t r;
        while (k + 1 < n && (r = fread(out + k, 1, n - 1 - k, f)) > 0) k += r;
        out[k] = 0;
    } else {
        char tmp[4096];
        while (fread(tmp, 1, sizeof tmp, f) > 0) {}
    }
    int st = pclose(f);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

typedef struct pixstats {
    int w, h;
    long n_nonwhite;
    long n_colour;       /* pixels whose channels differ by > 60 (not grey) */
    double mean_luma;
} pixstats;

static int png_stats(const char *path, pixstats *ps)
{
    memset(ps, 0, sizeof *ps);
    cairo_surface_t *s = cairo_image_surface_create_from_png(path);
    if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) { cairo_surface_destroy(s); return -1; }
    cairo_surface_flush(s);
    ps->w = cairo_image_surface_get_width(s);
    ps->h = cairo_image_surface_get_height(s);
    int stride = cairo_image_surface_get_stride(s);
    const unsigned char *d = cairo_image_surface_get_data(s);
    double sum = 0;
    for (int y = 0; y < ps->h; y++)
        for (int x = 0; x < ps->w; x++) {
            unsigned v = *(const unsigned *)(d + (size_t)y * stride + 4 * (size_t)x);
            int r = (v >> 16) & 255, g = (v >> 8) & 255, b = v & 255;
            if (r < 245 || g < 245 || b < 245) ps->n_nonwhite++;
            int mx = r > g ? (r > b ? r : b) : (g > b ? g : b);
            int mn = r < g ? (r < b ? r : b) : (g < b ? g : b);
            if (mx - mn > 60) ps->n_colour++;
            sum += 0.299 * r + 0.587 * g + 0.114 * b;
        }
    ps->mean_luma = sum / ((double)ps->w * ps->h);
    cairo_surface_destroy(s);
    return 0;
}


/* CRC-like digest of a PNG's decoded pixels (RGB only), -1 when unreadable. */
static long long png_pixel_digest(const char *path, int *w, int *h)
{
    cairo_surface_t *s = cairo_image_surface_create_from_png(path);
    if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) { cairo_surface_destroy(s); return -1; }
    cairo_surface_flush(s);
    *w = cairo_image_surface_get_width(s);
    *h = cairo_image_surface_get_height(s);
    int stride = cairo_image_surface_get_stride(s);
    const unsigned char *d = cairo_image_surface_get_data(s);
    unsigned long long hsh = 1469598103934665603ULL;   /* FNV-1a over 0xRRGGBB */
    for (int y = 0; y < *h; y++)
        for (int x = 0; x < *w; x++) {
            unsigned v = *(const unsigned *)(d + (size_t)y * stride + 4 * (size_t)x) & 0xFFFFFFu;
            for (int b = 0; b < 3; b++) { hsh ^= (v >> (8 * b)) & 255u; hsh *= 1099511628211ULL; }
        }
    cairo_surface_destroy(s);
    return (long long)(hsh >> 2);
}

/* ------------------------------------------------------------ plot */

START_TEST(test_ticks_linear)
{
    double t[64];
    int n = gq_plot_ticks(0.0, 1.0, GQ_SCALE_LINEAR, 5, t, 64);
    ck_assert_int_eq(n, 6);
    for (int i = 0; i < n; i++) ck_assert_double_eq_tol(t[i], 0.2 * i, 1e-12);
    n = gq_plot_ticks(-3.7, 12.2, GQ_SCALE_LINEAR, 4, t, 64);
    /* step 15.9/4 = 3.98 -> 5: ticks 0, 5, 10 inside [-3.7, 12.2] */
    ck_assert_int_eq(n, 3);
    ck_assert_double_eq_tol(t[0], 0.0, 1e-12);
    ck_assert_double_eq_tol(t[2], 10.0, 1e-12);
    n = gq_plot_ticks(1.4e9, 2.7e9, GQ_SCALE_LINEAR, 6, t, 64);
    ck_assert_int_eq(n, 7);  /* step 1.3e9/6 = 2.2e8 -> 2e8: 1.4, 1.6, ..., 2.6 (x 1e9) */
    ck_assert_double_eq_tol(t[0], 1.4e9, 1.0);
    ck_assert_double_eq_tol(t[6], 2.6e9, 1.0);
}
END_TEST

START_TEST(test_ticks_log)
{
    double t[64];
    int n = gq_plot_ticks(1.0, 1000.0, GQ_SCALE_LOG, 6, t, 64);
    ck_assert_int_eq(n, 4);
    ck_assert_double_eq_tol(t[0], 1.0, 1e-12);
    ck_assert_double_eq_tol(t[3], 1000.0, 1e-9);
    /* 1e-16 .. 1e-4: 13 decades, at most target+1 = 7 labelled */
    n = gq_plot_ticks(1e-16, 1e-4, GQ_SCALE_LOG, 6, t, 64);
    ck_assert_int_le(n, 7);
    ck_assert_int_ge(n, 4);
    ck_assert_int_eq(gq_plot_ticks(-1.0, 10.0, GQ_SCALE_LOG, 6, t, 64), 0);
}
END_TEST

START_TEST(test_plot_pixels)
{
    gq_error err;
    gq_error_clear(&err);
    char png[512], pdf[512], svg[512], csv[512], blank[512];
    tpath(png, sizeof png, "plot.png");
    tpath(pdf, sizeof pdf, "plot.pdf");
    tpath(svg, sizeof svg, "plot.svg");
    tpath(csv, sizeof csv, "plot.csv");
    tpath(blank, sizeof blank, "blank.png");
    gq_plot *p = gq_plot_alloc(2, 1, 6.0, 4.0);
    ck_assert_ptr_nonnull(p);
    double x[100], y[100], f[100], psd[100];
    for (int i = 0; i < 100; i++) {
        x[i] = i / 99.0;
        y[i] = 2e9 + 3e8 * sin(2 * GQ_PI * x[i]);
        f[i] = 20.0 * pow(100.0, i / 99.0);
        psd[i] = 1e-10 / (1.0 + pow(f[i] / 300.0, 4));
    }
    gq_plot_labels(p, "mesh stiffness", "mesh cycle fraction [-]", "k [N/m]");
    ck_assert_int_eq(gq_plot_line(p, 100, x, y, "planet 1", NULL), GQ_OK);
    ck_assert_int_eq(gq_plot_hline(p, 2e9, "mean", NULL), GQ_OK);
    ck_assert_int_eq(gq_plot_select(p, 1), GQ_OK);
    ck_assert_int_ne(gq_plot_select(p, 2), GQ_OK);
    gq_plot_scales(p, GQ_SCALE_LOG, GQ_SCALE_LOG);
    gq_plot_labels(p, NULL, "f [Hz]", "PSD [m\u00b2/Hz]");
    ck_assert_int_eq(gq_plot_line(p, 100, f, psd, "\u03be", NULL), GQ_OK);
    ck_assert_int_eq(gq_plot_write(p, png, pdf, 100.0, &err), GQ_OK);
    ck_assert_int_eq(gq_plot_write(p, NULL, svg, 100.0, &err), GQ_OK);
    ck_assert_int_eq(gq_plot_write_csv(p, csv, &err), GQ_OK);
    gq_plot_free(p);

    pixstats ps;
    ck_assert_int_eq(png_stats(png, &ps), 0);
    ck_assert_int_eq(ps.w, 600);   /* 6 in at 100 dpi */
    ck_assert_int_eq(ps.h, 400);
    /* not blank: text, frame and curves cover a few percent; coloured curves present */
    ck_assert_int_gt(ps.n_nonwhite, 0.02 * ps.w * ps.h);
    ck_assert_int_lt(ps.n_nonwhite, 0.5 * ps.w * ps.h);
    ck_assert_int_gt(ps.n_colour, 300);
    ck_assert_int_gt(file_size(pdf), 1000);
    ck_assert_int_gt(file_size(svg), 1000);
    /* the CSV holds both curves and the reference line: header + 100 + 1 + 100 */
    char cmd[600], out[64];
    snprintf(cmd, sizeof cmd, "wc -l < %s", csv);
    ck_assert_int_eq(run_capture(cmd, out, sizeof out), 0);
    ck_assert_int_eq(atoi(out), 202);

    /* an empty plot is an error, not a blank picture */
    gq_plot *e = gq_plot_alloc(1, 1, 3, 2);
    ck_assert_int_eq(gq_plot_write(e, blank, NULL, 100, &err), GQ_EINTERNAL);
    gq_plot_free(e);
    /* an unwritable path is GQ_EIO naming the file */
    gq_plot *q = gq_plot_alloc(1, 1, 3, 2);
    gq_plot_line(q, 100, x, y, NULL, NULL);
    ck_assert_int_eq(gq_plot_write(q, "/nonexistent/dir/x.png", NULL, 100, &err), GQ_EIO);
    ck_assert_str_eq(err.file, "/nonexistent/dir/x.png");
    gq_plot_free(q);
}
END_TEST

/* A plot's CSV rows are "panel,series,"label",x,y,ylo,yhi" with printf's
** %.10g digits, character for character, at the edges of the format too;
** a label's quotes doubled; ylo and yhi only for error bars. */
START_TEST(test_plot_csv_as_printf)
{
    static const double v[] = { -0.0, 4.9e-324, 1.7976931348623157e308, 9.99999999951, 0.0000999999999951,
                                1e-5, 1234567890.5, -1.0 / 3.0, 0.1 + 0.2, NAN, INFINITY, -2.5e-300 };
    enum { N = sizeof v / sizeof v[0] };
    double x[N], y[N], lo[N], hi[N];
    for (int i = 0; i < N; i++) {
        x[i] = i * 0.1;
        y[i] = v[i];
        lo[i] = -v[N - 1 - i];
        hi[i] = v[i] * 3;
    }
    gq_plot *p = gq_plot_alloc(1, 2, 6, 4);
    ck_assert_int_eq(gq_plot_line(p, N, x, y, "a \"b\", c", NULL), GQ_OK);
    ck_assert_int_eq(gq_plot_select(p, 1), GQ_OK);
    ck_assert_int_eq(gq_plot_errorbars(p, N, y, x, lo, hi, NULL, NULL), GQ_OK);
    char csv[512];
    tpath(csv, sizeof csv, "edge.csv");
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_plot_write_csv(p, csv, &err), GQ_OK);
    gq_plot_free(p);
    static char want[8192];
    size_t l = (size_t)snprintf(want, sizeof want, "panel,series,label,x,y,ylo,yhi\n");
    for (int i = 0; i < N; i++)
        l += (size_t)snprintf(want + l, sizeof want - l, "1,1,\"a \"\"b\"\", c\",%.10g,%.10g,,\n", x[i], y[i]);
    for (int i = 0; i < N; i++)
        l += (size_t)snprintf(want + l, sizeof want - l, "2,1,\"\",%.10g,%.10g,%.10g,%.10g\n", y[i], x[i], lo[i], hi[i]);
    long n = 0;
    char *t = gqt_slurp(csv, &n);
    ck_assert_ptr_nonnull(t);
    ck_assert_str_eq(t, want);
    free(t);
}
END_TEST

/* The PNG writer: the pixels read back are the pixels written (RGB24, any
** stride), the file is 8-bit RGB; an unwritable path is GQ_EIO naming it. */
START_TEST(test_png_writer_round_trip)
{
    gq_error err;
    gq_error_clear(&err);
    enum { W = 37, H = 23, STRIDE = 4 * W + 12 };
    static unsigned char img[STRIDE * H];
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            unsigned v = (unsigned)((x * 7 + y * 3) & 255) << 16 | (unsigned)((x * y) & 255) << 8 | (unsigned)((255 - x) & 255);
            memcpy(img + (size_t)y * STRIDE + 4 * (size_t)x, &v, 4);
        }
    char png[512];
    tpath(png, sizeof png, "roundtrip.png");
    ck_assert_int_eq(gq_png_write_rgb24(img, W, H, STRIDE, png, &err), GQ_OK);
    cairo_surface_t *s = cairo_image_surface_create_from_png(png);
    ck_assert_int_eq(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
    ck_assert_int_eq(cairo_image_surface_get_width(s), W);
    ck_assert_int_eq(cairo_image_surface_get_height(s), H);
    cairo_surface_flush(s);
    const unsigned char *d = cairo_image_surface_get_data(s);
    int st = cairo_image_surface_get_stride(s);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            unsigned a, b;
            memcpy(&a, img + (size_t)y * STRIDE + 4 * (size_t)x, 4);
            memcpy(&b, d + (size_t)y * st + 4 * (size_t)x, 4);
            ck_assert_msg((a & 0xFFFFFFu) == (b & 0xFFFFFFu), "pixel %d,%d: %06x read as %06x", x, y, a, b & 0xFFFFFFu);
        }
    cairo_surface_destroy(s);
    char cmd[700], out[256];
    snprintf(cmd, sizeof cmd, "file -b '%s'", png);
    if (run_capture(cmd, out, sizeof out) == 0) ck_assert_ptr_nonnull(strstr(out, "8-bit/color RGB, non-interlaced"));
    ck_assert_int_eq(gq_png_write_rgb24(img, W, H, STRIDE, "/nonexistent/dir/x.png", &err), GQ_EIO);
    ck_assert_str_eq(err.file, "/nonexistent/dir/x.png");
    ck_assert_int_eq(gq_png_write_rgb24(img, W, H, 4 * W - 1, png, &err), GQ_EINTERNAL);
}
END_TEST

START_TEST(test_plot_heatmap_colours)
{
    /* a 2 x 2 heat map with 0 and 1 on the diagonal: both ends of viridis appear */
    gq_error err;
    char png[512];
    tpath(png, sizeof png, "heat.png");
    gq_plot *p = gq_plot_alloc(1, 1, 4.0, 3.0);
    double z[4] = {1.0, 0.0, 0.0, 1.0};
    ck_assert_int_eq(gq_plot_heatmap(p, 2, 2, z, 0.0, 1.0, "MAC [-]", 1, NULL, NULL), GQ_OK);
    ck_assert_int_eq(gq_plot_write(p, png, NULL, 100.0, &err), GQ_OK);
    gq_plot_free(p);
    cairo_surface_t *s = cairo_image_surface_create_from_png(png);
    ck_assert_int_eq(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
    int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
    int stride = cairo_image_surface_get_stride(s);
    const unsigned char *d = cairo_image_surface_get_data(s);
    double lo[3], hi[3];
    gq_plot_colormap(GQ_CMAP_VIRIDIS, 0.0, lo);
    gq_plot_colormap(GQ_CMAP_VIRIDIS, 1.0, hi);
    long nlo = 0, nhi = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            unsigned v = *(const unsigned *)(d + (size_t)y * stride + 4 * (size_t)x);
            double r = ((v >> 16) & 255) / 255.0, g = ((v >> 8) & 255) / 255.0, b = (v & 255) / 255.0;
            if (fabs(r - lo[0]) + fabs(g - lo[1]) + fabs(b - lo[2]) < 0.03) nlo++;
            if (fabs(r - hi[0]) + fabs(g - hi[1]) + fabs(b - hi[2]) < 0.03) nhi++;
        }
    cairo_surface_destroy(s);
    ck_assert_int_gt(nlo, 1000);   /* two cells of ~60x60 px minus text */
    ck_assert_int_gt(nhi, 1000);
}
END_TEST


/* ------------------------------------------------------------ 3-D mode shapes */

/* A two-stage case by hand: involute gears, module m, teeth zs, zp, zr,
** three planets equally spaced; base radii with a 20 deg pressure angle. */
static void hand_stage(gq_stage_case *s, double m, int zs, int zp, int zr)
{
    memset(s, 0, sizeof *s);
    s->n_planets = 3;
    for (int i = 0; i < 3; i++) s->psi_rad[i] = 2 * GQ_PI * i / 3;
    double ca = cos(20.0 * GQ_PI / 180.0);
    s->r_s_m = 0.5 * m * zs * ca;
    s->r_p_m = 0.5 * m * zp * ca;
    s->r_r_m = 0.5 * m * zr * ca;
    s->r_c_m = 0.5 * m * (zs + zp);
    s->alpha_s_rad = s->alpha_r_rad = 20.0 * GQ_PI / 180.0;
    s->geom.present = 1;
    s->geom.module_m = m;
    s->geom.sun.z = zs; s->geom.planet.z = zp; s->geom.ring.z = zr;
    s->m_s_kg = s->m_p_kg = s->m_r_kg = s->m_c_kg = 1.0;
}

static gq_case *hand_case(void)
{
    gq_case *c = calloc(1, sizeof *c);
    snprintf(c->name, sizeof c->name, "hand");
    snprintf(c->title, sizeof c->title, "Two-stage test transmission (hand-built)");
    c->n_stages = 2;
    hand_stage(&c->stage[0], 1.0e-3, 18, 27, 72);
    hand_stage(&c->stage[1], 1.5e-3, 16, 20, 56);
    return c;
}

/* Coordinate names in the paper's order: sun, planets 1..3, ring, carrier. */
static char g_names[36][24];
static const char *g_name_ptr[36];

static const char *const *hand_names(void)
{
    static const char *mem[6] = {"s", "1", "2", "3", "r", "c"};
    int k = 0;
    for (int j = 0; j < 2; j++)
        for (int b = 0; b < 6; b++)
            for (int d = 0; d < 3; d++) {
                int pl = b >= 1 && b <= 3;
                const char *dn = d == 2 ? "u" : pl ? (d == 0 ? "xi" : "eta") : (d == 0 ? "x" : "y");
                snprintf(g_names[k], sizeof g_names[k], "s%d.%s_%s", j + 1, dn, mem[b]);
                g_name_ptr[k] = g_names[k];
                k++;
            }
    return g_name_ptr;
}

typedef struct diffstat {
    long n;                    /* changed pixels */
    long n_left, n_right;      /* in the stage 1 (left) / stage 2 (right) halves */
    long n_outside;            /* changed pixels outside the box */
    double cx, cy;             /* centroid of the changes */
} diffstat;

/* Compare two renderings; box = [x0, x1] x [y0, y1] in pixels. */
static diffstat pixdiff(const unsigned char *a, const unsigned char *b, int w, int h, int stride,
                        double x0, double x1, double y0, double y1)
{
    diffstat d;
    memset(&d, 0, sizeof d);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            unsigned va = *(const unsigned *)(a + (size_t)y * stride + 4 * (size_t)x);
            unsigned vb = *(const unsigned *)(b + (size_t)y * stride + 4 * (size_t)x);
            int dr = abs((int)((va >> 16) & 255) - (int)((vb >> 16) & 255));
            int dg = abs((int)((va >> 8) & 255) - (int)((vb >> 8) & 255));
            int db = abs((int)(va & 255) - (int)(vb & 255));
            if (dr + dg + db <= 24) continue;
            d.n++;
            if (x < w / 2) d.n_left++; else d.n_right++;
            if (x < x0 || x > x1 || y < y0 || y > y1) d.n_outside++;
            d.cx += x; d.cy += y;
        }
    if (d.n) { d.cx /= d.n; d.cy /= d.n; }
    return d;
}

/* Render shape q and the zero shape at the same magnification; compare. */
static diffstat render_vs_rest(gq_ms3d *r, const gq_case *c, const double *q, double scale,
                               int stage, double cx_m, double cy_m, double rad_m, double *pcx,
                               double *pcy)
{
    gq_error err;
    const char *const *names = hand_names();
    double zero[36] = {0};
    int w, h, stride;
    ck_assert_int_eq(gq_ms3d_render(r, c, names, 36, zero, scale, "test", &err), GQ_OK);
    const unsigned char *p = gq_ms3d_pixels(r, &w, &h, &stride);
    unsigned char *rest = malloc((size_t)h * stride);
    memcpy(rest, p, (size_t)h * stride);
    ck_assert_int_eq(gq_ms3d_render(r, c, names, 36, q, scale, "test", &err), GQ_OK);
    p = gq_ms3d_pixels(r, &w, &h, &stride);
    /* the box around the body: its radius in pixels from the projection, and
    ** room below for the side wall seen under the tilted view */
    double x0, y0, xr, yr, xt, yt;
    gq_ms3d_project(r, stage, cx_m, cy_m, &x0, &y0);
    gq_ms3d_project(r, stage, cx_m + rad_m, cy_m, &xr, &yr);
    gq_ms3d_project(r, stage, cx_m, cy_m + rad_m, &xt, &yt);
    double rx = fabs(xr - x0) + 3, ry = fabs(yt - y0) + 3;
    diffstat d = pixdiff(rest, p, w, h, stride, x0 - rx, x0 + rx, y0 - ry, y0 + ry + 0.6 * rx);
    free(rest);
    *pcx = x0;
    *pcy = y0;
    return d;
}

START_TEST(test_ms3d_sun_x_moves_only_the_sun)
{
    gq_error err;
    gq_case *c = hand_case();
    gq_ms3d *r = gq_ms3d_alloc(800, 420, 2, &err);
    ck_assert_ptr_nonnull(r);
    double q[36] = {0};
    q[0] = 1.0;                        /* s1.x_s */
    double scale = 2.0e-3;             /* 1 -> 2 mm, about a quarter of the sun radius */
    const gq_stage_case *s = &c->stage[0];
    double rs_tip = s->r_c_m * s->r_s_m / (s->r_s_m + s->r_p_m) + 1.0e-3;  /* pitch + addendum */
    double cx, cy;
    diffstat d = render_vs_rest(r, c, q, scale, 0, 0.0, 0.0, rs_tip + 2.0e-3 + 0.5e-3, &cx, &cy);
    ck_assert_int_gt(d.n, 500);        /* the sun moved visibly */
    ck_assert_int_eq(d.n_right, 0);    /* nothing in stage II changed */
    ck_assert_int_eq(d.n_outside, 0);  /* nothing outside the sun's neighbourhood changed */
    ck_assert(d.cx > cx);              /* the change lies towards +x */
    ck_assert_double_eq_tol(gq_ms3d_scale(r), scale, 1e-15);
    gq_ms3d_free(r);
    free(c);
}
END_TEST

START_TEST(test_ms3d_rotation_and_stage2)
{
    gq_error err;
    gq_case *c = hand_case();
    gq_ms3d *r = gq_ms3d_alloc(800, 420, 2, &err);
    ck_assert_ptr_nonnull(r);
    const gq_stage_case *s2 = &c->stage[1];
    /* stage II planet 2 turns (u only): only stage II changes, near planet 2 */
    double q[36] = {0};
    q[18 + 3 + 3 * 1 + 2] = 1.0;       /* s2.u_2 */
    double psi = s2->psi_rad[1];
    double rp_tip = s2->r_c_m * s2->r_p_m / (s2->r_s_m + s2->r_p_m) + 1.5e-3;
    double cx, cy;
    diffstat d = render_vs_rest(r, c, q, 1.0e-3, 1, s2->r_c_m * cos(psi), s2->r_c_m * sin(psi),
                                rp_tip + 0.5e-3, &cx, &cy);
    ck_assert_int_gt(d.n, 200);
    ck_assert_int_eq(d.n_left, 0);
    ck_assert_int_eq(d.n_outside, 0);
    /* a rotation about the planet's own centre: the changes stay around it */
    ck_assert_double_le(fabs(d.cx - cx), 0.6 * rp_tip / s2->r_c_m * 100.0 + 20.0);
    gq_ms3d_free(r);
    free(c);
}
END_TEST

START_TEST(test_ms3d_deterministic)
{
    gq_error err;
    gq_case *c = hand_case();
    const char *const *names = hand_names();
    double q[36];
    for (int i = 0; i < 36; i++) q[i] = 0.1 * sin(1.3 * i + 0.5);
    /* OSMesa loaded on a thread of its own (idempotent), then used here */
    gq_ms3d_preload();
    gq_ms3d_preload();
    gq_ms3d_preload_wait();
    gq_ms3d_preload_wait();
    gq_ms3d *a = gq_ms3d_alloc(400, 220, 2, &err);
    gq_ms3d *b = gq_ms3d_alloc(400, 220, 2, &err);
    ck_assert_ptr_nonnull(a);
    ck_assert_ptr_nonnull(b);
    ck_assert_int_eq(gq_ms3d_render(a, c, names, 36, q, 0.0, "Mode 1", &err), GQ_OK);
    ck_assert_int_eq(gq_ms3d_render(b, c, names, 36, q, 0.0, "Mode 1", &err), GQ_OK);
    int w, h, st;
    const unsigned char *pa = gq_ms3d_pixels(a, &w, &h, &st);
    const unsigned char *pb = gq_ms3d_pixels(b, NULL, NULL, NULL);
    ck_assert_int_eq(memcmp(pa, pb, (size_t)h * st), 0);
    /* and again in the same context after another picture */
    double z[36] = {0};
    ck_assert_int_eq(gq_ms3d_render(b, c, names, 36, z, 0.0, "rest", &err), GQ_OK);
    ck_assert_int_eq(gq_ms3d_render(b, c, names, 36, q, 0.0, "Mode 1", &err), GQ_OK);
    pb = gq_ms3d_pixels(b, NULL, NULL, NULL);
    ck_assert_int_eq(memcmp(pa, pb, (size_t)h * st), 0);
    /* a PNG that is not blank */
    char png[512];
    tpath(png, sizeof png, "mode.png");
    ck_assert_int_eq(gq_ms3d_write_png(a, png, &err), GQ_OK);
    pixstats ps;
    ck_assert_int_eq(png_stats(png, &ps), 0);
    ck_assert_int_eq(ps.w, 400);
    ck_assert_int_gt(ps.n_nonwhite, 0.15 * ps.w * ps.h);
    ck_assert_int_gt(ps.n_colour, 0.05 * ps.w * ps.h);
    gq_ms3d_free(a);
    gq_ms3d_free(b);
    free(c);
}
END_TEST

/* ------------------------------------------------------------ figures of a run */

/* Results and checks by hand: a mesh-stiffness curve with phases, six
** modes with shapes, a load-sharing curve and a PSD; a frequency set with
** one failing member, a scalar check and a MAC check. */
static gq_results *hand_results(void)
{
    gq_error err;
    gq_results *r = gq_results_alloc();
    /* stiffness.s1_sun_curve: 64 samples, two contact zones */
    double k[64 * 3];
    for (int i = 0; i < 64; i++) {
        k[3 * i] = i / 64.0;
        k[3 * i + 1] = 20.0 + 10.0 * i / 64.0;
        k[3 * i + 2] = (i < 40 ? 2.6e9 : 1.7e9) + 5e7 * sin(2 * GQ_PI * i / 64.0);
    }
    const char *kc[3] = {"mesh cycle fraction [-]", "roll angle [deg]", "k [N/m]"};
    ck_assert_int_eq(gq_results_put(r, "stiffness.s1_sun_curve", "N/m", "sun-planet mesh stiffness",
                                    64, 3, k, kc, NULL, &err), GQ_OK);
    double ph[9] = {1, 0, 0.1, 2, 1.0 / 3, 0.4, 3, 2.0 / 3, 0.8};
    const char *pc[3] = {"planet [-]", "sun mesh phase [cycles]", "ring mesh phase [cycles]"};
    gq_results_put(r, "stiffness.s1_phases", "cycles", "", 3, 3, ph, pc, NULL, &err);
    gq_results_put_scalar(r, "stiffness.s1_sun_mean", "N/m", 2.25e9, &err);
    /* modal: 6 modes */
    double f[6] = {94.0, 153.0, 257.0, 326.0, 326.0, 427.0}, mu[6] = {1, 1, 1, 2, 2, 1};
    double ty[6] = {0, 0, 2, 1, 1, 3}, st[6] = {2, 1, 2, 1, 1, 2};
    gq_results_put_vector(r, "modal.frequencies_hz", "Hz", 6, f, &err);
    gq_results_put_vector(r, "modal.multiplicity", "-", 6, mu, &err);
    gq_results_put_vector(r, "modal.type", "-", 6, ty, &err);
    gq_results_put_vector(r, "modal.stage", "-", 6, st, &err);
    double phi[36 * 6];
    for (int i = 0; i < 36; i++)
        for (int m = 0; m < 6; m++) phi[i * 6 + m] = sin(0.7 * (i + 1) * (m + 1));
    ck_assert_int_eq(gq_results_put(r, "modal.shapes_unit", "-", "mode shapes", 36, 6, phi, NULL,
                                    hand_names(), &err), GQ_OK);
    /* a load-sharing curve per planet and a PSD */
    double ls[40 * 4], psd[50 * 3];
    for (int i = 0; i < 40; i++) {
        ls[4 * i] = 9.0 * i;
        for (int q = 0; q < 3; q++) ls[4 * i + 1 + q] = 1.0 + 0.02 * sin(0.2 * i + 2.1 * q);
    }
    const char *lc[4] = {"theta_c [deg]", "Omega_1 [-]", "Omega_2 [-]", "Omega_3 [-]"};
    gq_results_put(r, "loadshare_static.s1_omega", "-", "static load sharing coefficient per planet",
                   40, 4, ls, lc, NULL, &err);
    for (int i = 0; i < 50; i++) {
        psd[3 * i] = 20.0 * pow(100.0, i / 49.0);
        psd[3 * i + 1] = 1e-12 / (1 + pow(psd[3 * i] / 300.0, 4));
        psd[3 * i + 2] = 0.5 * psd[3 * i + 1];
    }
    const char *fc[3] = {"f [Hz]", "xi_1 [m^2/Hz]", "eta_1 [m^2/Hz]"};
    gq_results_put(r, "random.s1_psd", "m^2/Hz", "response PSD of planet 1, stage 1", 50, 3, psd, fc,
                   NULL, &err);
    gq_results_put_text(r, "modal.status", "ok", &err);
    gq_results_put_text(r, "stiffness.status", "ok", &err);
    return r;
}

static gq_checks *hand_checks(void)
{
    gq_checks *k = calloc(1, sizeof *k);
    k->cap = 16;
    k->c = calloc((size_t)k->cap, sizeof *k->c);
    static const double ref[6] = {94.05, 153.75, 257.19, 326.09, 326.09, 427.24};
    for (int i = 0; i < 6; i++) {
        gq_check *c = &k->c[k->n++];
        snprintf(c->id, sizeof c->id, "t2.frequencies.f%02d", i + 1);
        snprintf(c->analysis, sizeof c->analysis, "modal");
        snprintf(c->kind, sizeof c->kind, "freqset");
        snprintf(c->quantity, sizeof c->quantity, "modal.frequencies_hz");
        snprintf(c->unit, sizeof c->unit, "Hz");
        snprintf(c->tol_desc, sizeof c->tol_desc, "rel 2 %%");
        snprintf(c->source, sizeof c->source, "Xiao et al. 2018, table 2");
        snprintf(c->note, sizeof c->note, "ref order %d <- computed mode %d", i + 1, i + 1);
        static const double comp[6] = {94.0, 153.0, 257.0, 326.0, 326.0, 427.0};
        c->reference = ref[i];
        c->computed = i == 5 ? 460.0 : comp[i];   /* the last one fails */
        c->deviation = (c->computed - c->reference) / c->reference;
        c->tolerance = 0.02;
        c->verdict = fabs(c->deviation) <= 0.02 ? GQ_VERDICT_PASS : GQ_VERDICT_FAIL;
    }
    gq_check *c = &k->c[k->n++];
    snprintf(c->id, sizeof c->id, "ls.static_s1");
    snprintf(c->analysis, sizeof c->analysis, "loadshare_static");
    snprintf(c->kind, sizeof c->kind, "scalar");
    snprintf(c->quantity, sizeof c->quantity, "loadshare_static.s1_max");
    snprintf(c->unit, sizeof c->unit, "-");
    snprintf(c->tol_desc, sizeof c->tol_desc, "rel 1 %%");
    snprintf(c->source, sizeof c->source, "Xiao et al. 2018, sec. VI.A: 1.023");
    c->reference = 1.023; c->computed = 1.02; c->deviation = -0.003; c->tolerance = 0.01;
    c->verdict = GQ_VERDICT_PASS;
    c->role = GQ_ROLE_CALIBRATION;
    c = &k->c[k->n++];
    snprintf(c->id, sizeof c->id, "t4.f257");
    snprintf(c->analysis, sizeof c->analysis, "modal");
    snprintf(c->kind, sizeof c->kind, "mac");
    snprintf(c->quantity, sizeof c->quantity, "modal.shapes_unit");
    snprintf(c->unit, sizeof c->unit, "-");
    snprintf(c->tol_desc, sizeof c->tol_desc, "MAC >= 0.9");
    snprintf(c->source, sizeof c->source, "Xiao et al. 2018, table 4");
    c->reference = NAN; c->computed = 0.97; c->deviation = 0.97; c->tolerance = 0.9;
    c->verdict = GQ_VERDICT_PASS;
    c->n_mac_rows = 1;
    c->n_mac_modes = 6;
    for (int q = 0; q < 6; q++) c->mac_row[0][q] = q == 2 ? 0.97 : 0.05 * q;
    for (int i = 0; i < k->n; i++) {
        if (k->c[i].verdict == GQ_VERDICT_PASS) k->n_pass++;
        else k->n_fail++;
    }
    return k;
}

static int has_fig(const gq_figures *f, const char *id)
{
    return gq_figures_find(f, id) != NULL;
}

START_TEST(test_figures_of_a_run)
{
    gq_error err;
    gq_error_clear(&err);
    gq_case *c = hand_case();
    gq_results *r = hand_results();
    gq_checks *k = hand_checks();
    char dir[512];
    tpath(dir, sizeof dir, "figs");
    gq_figures figs;
    memset(&figs, 0, sizeof figs);
    ck_assert_int_eq(gq_render_figures(dir, c, NULL, r, k, &figs, &err), GQ_OK);
    ck_assert(has_fig(&figs, "stiffness_s1_sun"));
    ck_assert(has_fig(&figs, "modal_frequencies"));
    ck_assert(has_fig(&figs, "modal_mac"));
    ck_assert(has_fig(&figs, "loadshare_static_s1_omega"));
    ck_assert(has_fig(&figs, "random_s1_psd"));
    ck_assert(!has_fig(&figs, "stiffness_s1_ring"));   /* no such key: skipped silently */
    int nmodes = 0;
    for (int i = 0; i < figs.n; i++) nmodes += figs.f[i].kind == GQ_FIG_MODESHAPE;
    ck_assert_int_eq(nmodes, 6);                        /* every mode (fewer than 12) */
    for (int i = 0; i < figs.n; i++) {
        pixstats ps;
        ck_assert_msg(png_stats(figs.f[i].png_path, &ps) == 0, "%s unreadable", figs.f[i].png_path);
        ck_assert_msg(ps.n_nonwhite > 0.02 * ps.w * ps.h, "%s is blank", figs.f[i].id);
        ck_assert_msg(ps.n_colour > 200, "%s has no coloured data", figs.f[i].id);
        if (figs.f[i].kind == GQ_FIG_PLOT) {
            ck_assert_int_gt(file_size(figs.f[i].vec_path), 1000);
            ck_assert_int_gt(file_size(figs.f[i].csv_path), 20);
        }
        ck_assert(figs.f[i].caption[0] != 0);
    }
    /* the frequency figure's data hold the failing mode's deviation: (460 - 427.24) / 427.24 */
    const gq_figure *ff = gq_figures_find(&figs, "modal_frequencies");
    char cmd[1200], out[4096];
    snprintf(cmd, sizeof cmd, "grep -c '' %s", ff->csv_path);
    ck_assert_int_eq(run_capture(cmd, out, sizeof out), 0);
    ck_assert_int_ge(atoi(out), 1 + 6 + 6 + 6);
    snprintf(cmd, sizeof cmd, "grep -E '^2,[0-9]+,\"\",6,7\\.66' %s", ff->csv_path);
    ck_assert_int_eq(run_capture(cmd, out, sizeof out), 0);
    gq_figures_free_contents(&figs);
    gq_figures_free_contents(&figs);   /* twice: harmless */
    gq_results_free(r);
    free(k->c);
    free(k);
    free(c);
}
END_TEST

/* The figures are the same bytes on one thread as on two or three (plots
** drawn as jobs on every thread, the 3-D shapes beside them): PNG, CSV and
** vector PDF of every figure compared; in the PDFs only cairo's creation
** time stamp may differ (the runs are not in the same second). */
static int same_file(const char *a, const char *b)
{
    char cmd[2400], out[64];
    snprintf(cmd, sizeof cmd, "cmp -s '%s' '%s'", a, b);
    return run_capture(cmd, out, sizeof out) == 0;
}

static void mask_creation_date(char *b, long n)
{
    static const char key[] = "/CreationDate (";
    for (long i = 0; i + (long)sizeof key < n; i++)
        if (memcmp(b + i, key, sizeof key - 1) == 0)
            for (long j = i + (long)sizeof key - 1; j < n && b[j] != ')'; j++) b[j] = '0';
}

static int same_pdf_but_date(const char *a, const char *b)
{
    long na = 0, nb = 0;
    char *x = gqt_slurp(a, &na), *y = gqt_slurp(b, &nb);
    int same = x && y && na == nb;
    if (same) {
        mask_creation_date(x, na);
        mask_creation_date(y, nb);
        same = memcmp(x, y, (size_t)na) == 0;
    }
    free(x);
    free(y);
    return same;
}

/* A side job of gq_render_figures_side: the data files of the results, counted. */
typedef struct side_data { char dir[600]; const gq_results *r; int calls, fail; } side_data;

static int side_write_data(void *user)
{
    side_data *d = user;
    gq_error e;
    gq_error_clear(&e);
    int rc = gq_io_write_data_csv(d->dir, d->r, &e);
#pragma omp atomic
    d->calls++;
    return d->fail ? GQ_EIO : rc;
}

START_TEST(test_figures_thread_count)
{
    gq_error err;
    gq_error_clear(&err);
    gq_case *c = hand_case();
    gq_results *r = hand_results();
    gq_checks *k = hand_checks();
    static const int threads[3] = {1, 2, 3};
    char d[3][512];
    gq_figures f[3];
    for (int t = 0; t < 3; t++) {
        char name[64];
        snprintf(name, sizeof name, "figs_%dthreads", threads[t]);
        tpath(d[t], sizeof d[t], name);
        memset(&f[t], 0, sizeof f[t]);
        omp_set_num_threads(threads[t]);
        /* with the data files as the side job: run once, the same files on any thread count */
        side_data sd;
        memset(&sd, 0, sizeof sd);
        snprintf(sd.dir, sizeof sd.dir, "%s_data", d[t]);
        ck_assert_int_eq(mkdir(sd.dir, 0777), 0);
        sd.r = r;
        sd.fail = t == 2; /* its failure is reported, the figures are still drawn */
        int src = -1;
        ck_assert_int_eq(gq_render_figures_side(d[t], c, NULL, r, k, NULL, side_write_data, &sd, &src, &f[t], &err),
                         GQ_OK);
        ck_assert_int_eq(sd.calls, 1);
        ck_assert_int_eq(src, t == 2 ? GQ_EIO : GQ_OK);
        if (t > 0) {
            char cmd[1400], out[256];
            snprintf(cmd, sizeof cmd, "diff -r '%s_data' '%s'", d[0], sd.dir);
            ck_assert_msg(run_capture(cmd, out, sizeof out) == 0, "data files differ (%d threads)", threads[t]);
        }
    }
    ck_assert_int_gt(f[0].n, 5);
    for (int t = 1; t < 3; t++) {
        ck_assert_int_eq(f[0].n, f[t].n);
        for (int i = 0; i < f[0].n; i++) {
            const gq_figure *a = &f[0].f[i], *b = &f[t].f[i];
            ck_assert_str_eq(a->id, b->id);
            ck_assert_str_eq(a->caption, b->caption);
            ck_assert_msg(same_file(a->png_path, b->png_path), "%s: PNG differs (%d threads)", a->id, threads[t]);
            if (a->kind == GQ_FIG_PLOT) {
                ck_assert_msg(same_file(a->csv_path, b->csv_path), "%s: CSV differs", a->id);
                ck_assert_msg(same_pdf_but_date(a->vec_path, b->vec_path), "%s: PDF differs (%d threads)", a->id,
                              threads[t]);
            }
        }
    }
    /* the mask is not blind: two different plots' PDFs differ */
    ck_assert(!same_pdf_but_date(f[0].f[0].vec_path, f[0].f[1].vec_path) || f[0].f[1].kind != GQ_FIG_PLOT);
    for (int t = 0; t < 3; t++) gq_figures_free_contents(&f[t]);
    gq_results_free(r);
    free(k->c);
    free(k);
    free(c);
}
END_TEST

/* A copy of src without the value skip (NULL: all), with the data of
** scale_key multiplied by 2 (NULL: none). */
static gq_results *copy_results(const gq_results *src, const char *skip, const char *scale_key)
{
    gq_results *d = gq_results_alloc();
    gq_error err;
    for (int i = 0; i < src->n; i++) {
        const gq_value *v = &src->v[i];
        if (skip && !strcmp(v->key, skip)) continue;
        if (v->text) { ck_assert_int_eq(gq_results_put_text(d, v->key, v->text, &err), GQ_OK); continue; }
        double *x = malloc((size_t)v->nrow * v->ncol * sizeof *x);
        for (int q = 0; q < v->nrow * v->ncol; q++)
            x[q] = v->data[q] * (scale_key && !strcmp(v->key, scale_key) && q % v->ncol ? 2.0 : 1.0);
        ck_assert_int_eq(gq_results_put(d, v->key, v->unit, v->desc, v->nrow, v->ncol, x,
                                        (const char *const *)v->col_names, (const char *const *)v->row_names, &err), GQ_OK);
        free(x);
    }
    return d;
}

/* Two renders give the same figures (fa.n == fb.n checked by the caller):
** ids and captions, PNG and CSV bytes, vector PDFs but cairo's time stamp. */
static void expect_same_figures(const gq_figures *fa, const gq_figures *fb)
{
    for (int i = 0; i < fa->n; i++) {
        const gq_figure *a = &fa->f[i], *b = &fb->f[i];
        ck_assert_str_eq(a->id, b->id);
        ck_assert_str_eq(a->caption, b->caption);
        ck_assert_msg(same_file(a->png_path, b->png_path), "%s: PNG differs from a plain run", a->id);
        if (a->kind == GQ_FIG_PLOT) {
            ck_assert_msg(same_file(a->csv_path, b->csv_path), "%s: CSV differs", a->id);
            ck_assert_msg(same_pdf_but_date(a->vec_path, b->vec_path), "%s: PDF differs", a->id);
        }
    }
}

/* The hand-made run of the drawing-ahead tests: its final results r and
** checks k, a partial run (part: one value missing, one with other data;
** kp: without the last check, the MAC check), an empty figure cache and
** the two figure folders (drawn ahead, plain). */
typedef struct ahead_fx {
    gq_case *c;
    gq_results *r, *part;
    gq_checks *k, kp;
    gq_figcache *fc;
    char d1[512], d2[512];
} ahead_fx;

static void ahead_fx_init(ahead_fx *f, const char *ahead_dir, const char *plain_dir)
{
    f->c = hand_case();
    f->r = hand_results();
    f->k = hand_checks();
    f->part = copy_results(f->r, "loadshare_static.s1_omega", "random.s1_psd");
    f->kp = *f->k;
    f->kp.n = f->k->n - 1;
    tpath(f->d1, sizeof f->d1, ahead_dir);
    tpath(f->d2, sizeof f->d2, plain_dir);
    f->fc = gq_figcache_alloc();
    ck_assert_ptr_nonnull(f->fc);
}

static void ahead_fx_free(ahead_fx *f)
{
    gq_figcache_free(f->fc);
    gq_results_free(f->part);
    gq_results_free(f->r);
    free(f->k->c);
    free(f->k);
    free(f->c);
}

static int stop_after_two(void *user)
{
    int *calls = user;
    return ++*calls > 2;
}

/* Figures drawn ahead from a partial run (one value missing, one with other
** data, one check missing, a curve the final run does not have) and then
** completed by gq_render_figures_cached are the files gq_render_figures
** writes from the final results: the same names (the extra curve's files
** removed), PNG and CSV bytes, PDFs but cairo's time stamp; only figures
** with an unchanged digest are kept. */
START_TEST(test_figures_drawn_ahead)
{
    gq_error err;
    gq_error_clear(&err);
    ahead_fx fx;
    ahead_fx_init(&fx, "figs_ahead", "figs_plain");
    gq_case *c = fx.c;
    gq_results *r = fx.r, *part = fx.part;
    gq_checks *k = fx.k, kp = fx.kp;
    gq_figcache *fc = fx.fc;
    const char *d1 = fx.d1, *d2 = fx.d2;
    double ex[16 * 2];
    for (int i = 0; i < 16; i++) { ex[2 * i] = i; ex[2 * i + 1] = sin(0.3 * i); }
    const char *exc[2] = {"t [s]", "q [m]"};
    ck_assert_int_eq(gq_results_put(part, "sweep.only_ahead", "m", "a curve of the partial run", 16, 2, ex, exc,
                                    NULL, &err), GQ_OK);
    int calls = 0;
    ck_assert_int_eq(gq_render_figures_ahead(d1, c, NULL, part, &kp, fc, stop_after_two, &calls, &err), GQ_OK);
    ck_assert_int_eq(gq_figcache_count(fc), 2);          /* stopped after two figures */
    ck_assert_int_eq(gq_render_figures_ahead(d1, c, NULL, part, &kp, fc, NULL, NULL, &err), GQ_OK);
    int nahead = gq_figcache_count(fc);
    ck_assert_int_gt(nahead, 6);
    char only[600];
    snprintf(only, sizeof only, "%s/sweep_only_ahead.png", d1);
    ck_assert_int_gt(file_size(only), 0);
    gq_figures fa, fb;
    memset(&fa, 0, sizeof fa);
    memset(&fb, 0, sizeof fb);
    ck_assert_int_eq(gq_render_figures_cached(d1, c, NULL, r, k, fc, &fa, &err), GQ_OK);
    ck_assert_int_eq(gq_render_figures(d2, c, NULL, r, k, &fb, &err), GQ_OK);
    ck_assert_int_lt(file_size(only), 0);                 /* not in the final set: removed */
    ck_assert_int_gt(fa.n_reused, 3);
    ck_assert_int_lt(fa.n_reused, fa.n);                  /* the changed ones were drawn again */
    ck_assert_int_eq(fb.n_reused, 0);
    ck_assert_int_eq(fa.n, fb.n);
    expect_same_figures(&fa, &fb);
    /* the same file names in both folders */
    char cmd[1400], o1[8192], o2[8192];
    snprintf(cmd, sizeof cmd, "ls %s", d1);
    ck_assert_int_eq(run_capture(cmd, o1, sizeof o1), 0);
    snprintf(cmd, sizeof cmd, "ls %s", d2);
    ck_assert_int_eq(run_capture(cmd, o2, sizeof o2), 0);
    ck_assert_str_eq(o1, o2);
    gq_figures_free_contents(&fa);
    gq_figures_free_contents(&fb);
    gq_figcache_free(NULL);
    ahead_fx_free(&fx);
}
END_TEST

/* Figures drawn ahead again from a later, larger set of results (the
** drawing thread goes on as further analyses finish) redraw only what
** changed, in place: the cache keeps one entry per file set, the final
** render then reuses every figure, and the files are those of a plain
** render. */
START_TEST(test_figures_drawn_ahead_again)
{
    gq_error err;
    gq_error_clear(&err);
    ahead_fx fx;
    ahead_fx_init(&fx, "figs_ahead_again", "figs_plain_again");
    gq_case *c = fx.c;
    gq_results *r = fx.r, *part = fx.part;
    gq_checks *k = fx.k, kp = fx.kp;
    gq_figcache *fc = fx.fc;
    const char *d1 = fx.d1, *d2 = fx.d2;
    ck_assert_int_eq(gq_render_figures_ahead(d1, c, NULL, part, &kp, fc, NULL, NULL, &err), GQ_OK);
    int n1 = gq_figcache_count(fc);
    ck_assert_int_gt(n1, 6);
    /* the same results again: nothing to draw, nothing added */
    ck_assert_int_eq(gq_render_figures_ahead(d1, c, NULL, part, &kp, fc, NULL, NULL, &err), GQ_OK);
    ck_assert_int_eq(gq_figcache_count(fc), n1);
    /* the final results: the changed figures drawn again in place, the new one added */
    ck_assert_int_eq(gq_render_figures_ahead(d1, c, NULL, r, k, fc, NULL, NULL, &err), GQ_OK);
    int n2 = gq_figcache_count(fc);
    ck_assert_int_ge(n2, n1);
    gq_figures fa, fb;
    memset(&fa, 0, sizeof fa);
    memset(&fb, 0, sizeof fb);
    ck_assert_int_eq(gq_render_figures_cached(d1, c, NULL, r, k, fc, &fa, &err), GQ_OK);
    ck_assert_int_eq(gq_render_figures(d2, c, NULL, r, k, &fb, &err), GQ_OK);
    ck_assert_int_eq(fa.n, n2);
    ck_assert_int_eq(fa.n_reused, fa.n);                  /* all drawn ahead, the last time from the final data */
    ck_assert_int_eq(fa.n, fb.n);
    expect_same_figures(&fa, &fb);
    gq_figures_free_contents(&fa);
    gq_figures_free_contents(&fb);
    ahead_fx_free(&fx);
}
END_TEST

/* Figures a reviewer can read: a dozen curves get a legend with one
** distinct entry per curve (stage named); a mode-shape caption quotes that
** mode's own MAC, never the MAC of the mode the check compared; a Welch
** estimate is drawn over its target FRF; the transport figures carry no
** reference lines of checks on other quantities. */
START_TEST(test_figures_legends_and_captions)
{
    gq_error err;
    gq_error_clear(&err);
    gq_case *c = hand_case();
    gq_results *r = hand_results();
    /* the central members of two stages, x and y: 12 curves */
    double env[30 * 13];
    const char *ec[13] = {"f [Hz]", "s1.x_s [m]", "s1.y_s [m]", "s1.x_r [m]", "s1.y_r [m]", "s1.x_c [m]",
                          "s1.y_c [m]", "s2.x_s [m]", "s2.y_s [m]", "s2.x_r [m]", "s2.y_r [m]", "s2.x_c [m]",
                          "s2.y_c [m]"};
    for (int i = 0; i < 30; i++) {
        env[13 * i] = 5.0 + 3.0 * i;
        for (int q = 1; q < 13; q++) env[13 * i + q] = 1e-4 * q * (1 + sin(0.3 * i + q));
    }
    ck_assert_int_eq(gq_results_put(r, "sweep.envelope_central", "m", "central members", 30, 13, env, ec, NULL,
                                    &err), GQ_OK);
    double dev[30 * 2];
    for (int i = 0; i < 30; i++) { dev[2 * i] = 5.0 + 3.0 * i; dev[2 * i + 1] = 1e-5 * (1 + i % 3); }
    const char *dc[2] = {"f [Hz]", "ARKODE vs LTI envelope deviation [-]"};
    gq_results_put(r, "sweep.solver_envelope_dev", "-", "solver deviation", 30, 2, dev, dc, NULL, &err);
    /* a Welch estimate of random.s1_psd under the same column names */
    const gq_value *frf = gq_results_get(r, "random.s1_psd");
    ck_assert_ptr_nonnull(frf);
    double *w = malloc((size_t)frf->nrow * frf->ncol * sizeof *w);
    for (int i = 0; i < frf->nrow * frf->ncol; i++) w[i] = frf->data[i] * (i % 3 ? 1.1 : 1.0);
    const char *fc[3] = {"f [Hz]", "xi_1 [m^2/Hz]", "eta_1 [m^2/Hz]"};
    gq_results_put(r, "random.welch_s1_psd", "m^2/Hz", "Welch PSD", frf->nrow, 3, w, fc, NULL, &err);
    free(w);
    gq_checks *k = hand_checks();
    /* a scalar sweep check on a derived ratio (unit "-") */
    gq_check *s = &k->c[k->n++];
    snprintf(s->id, sizeof s->id, "sweep_ratio");
    snprintf(s->analysis, sizeof s->analysis, "sweep");
    snprintf(s->kind, sizeof s->kind, "scalar");
    snprintf(s->quantity, sizeof s->quantity, "sweep.central_cross_ratio_max");
    snprintf(s->unit, sizeof s->unit, "-");
    s->reference = 0; s->computed = 0.6; s->verdict = GQ_VERDICT_FAIL;
    /* the MAC check compares mode 1 (MAC 0.02), while mode 4 matches its shape best (0.41) */
    gq_check *m = &k->c[7];
    ck_assert_str_eq(m->kind, "mac");
    for (int q = 0; q < 6; q++) m->mac_row[0][q] = q == 3 ? 0.41 : q == 0 ? 0.02 : 0.01;
    m->computed = 0.02;
    m->verdict = GQ_VERDICT_FAIL;
    m->role = GQ_ROLE_CALIBRATION;
    snprintf(m->note, sizeof m->note, "computed mode 1 (94 Hz)");
    char dir[512];
    tpath(dir, sizeof dir, "figs-legends");
    gq_figures figs;
    memset(&figs, 0, sizeof figs);
    ck_assert_int_eq(gq_render_figures(dir, c, NULL, r, k, &figs, &err), GQ_OK);

    const gq_figure *fe = gq_figures_find(&figs, "sweep_envelope_central");
    ck_assert_ptr_nonnull(fe);
    char cmd[3000], out[8192];
    snprintf(cmd, sizeof cmd, "cut -d, -f2,3 %s | sort -u | grep -v '^series' | cut -d, -f2 | sort | uniq -d | wc -l; "
                              "cut -d, -f2,3 %s | sort -u | grep -c '\"stage I'", fe->csv_path, fe->csv_path);
    ck_assert_int_eq(run_capture(cmd, out, sizeof out), 0);
    int dup = -1, nst = -1;
    ck_assert_int_eq(sscanf(out, "%d %d", &dup, &nst), 2);
    ck_assert_int_eq(dup, 0);      /* every curve its own label */
    ck_assert_int_eq(nst, 12);     /* and every label names its stage */

    const gq_figure *fd = gq_figures_find(&figs, "sweep_solver_envelope_dev");
    ck_assert_ptr_nonnull(fd);
    snprintf(cmd, sizeof cmd, "grep -c reference %s", fd->csv_path);
    run_capture(cmd, out, sizeof out);
    ck_assert_int_eq(atoi(out), 0);  /* no unrelated check drawn */

    const gq_figure *fw = gq_figures_find(&figs, "random_welch_s1_psd");
    ck_assert_ptr_nonnull(fw);
    snprintf(cmd, sizeof cmd, "grep -c 'FRF' %s", fw->csv_path);
    ck_assert_int_eq(run_capture(cmd, out, sizeof out), 0);
    ck_assert_int_gt(atoi(out), 0);

    const gq_figure *f4 = gq_figures_find(&figs, "modeshape_04");
    ck_assert_ptr_nonnull(f4);
    ck_assert_msg(strstr(f4->caption, "0.41"), "caption of mode 4: %s", f4->caption);
    ck_assert_msg(strstr(f4->caption, "compares mode 1"), "caption of mode 4: %s", f4->caption);
    ck_assert_msg(strstr(f4->caption, "calibration target"), "caption of mode 4: %s", f4->caption);
    const gq_figure *f1 = gq_figures_find(&figs, "modeshape_01");
    ck_assert_ptr_nonnull(f1);
    ck_assert_msg(strstr(f1->caption, "MAC 0.02, FAIL"), "caption of mode 1: %s", f1->caption);
    gq_figures_free_contents(&figs);
    gq_results_free(r);
    free(k->c);
    free(k);
    free(c);
}
END_TEST

/* ------------------------------------------------------------ template */

#include "../../src/report/report_doc.h"

static int doc_has(const gq_doc *d, int kind, const char *text)
{
    for (int i = 0; i < d->n; i++)
        if (d->b[i].kind == kind && (!text || (d->b[i].text && strstr(d->b[i].text, text)))) return 1;
    return 0;
}

START_TEST(test_template_fill_and_errors)
{
    gq_error err;
    gq_case *c = hand_case();
    gq_results *r = hand_results();
    gq_checks *k = hand_checks();
    gq_report_ctx x = {c, NULL, r, k, NULL, NULL, "templates", NULL, NULL, NULL};
    gq_doc *d = NULL;
    const char *t1 =
        "# Chapter {#ch}\n"
        "Case {{case.name}} has {{summary.n_checks}} checks, {{summary.n_fail}} failing: {{summary.verdict}}.\n"
        "{{if analysis:sweep}}\nSWEEP RAN\n{{else}}\nno sweep\n{{endif}}\n"
        "{{if not fail}}\nALL GOOD\n{{endif}}\n"
        "- a bullet with {{check:ls.static_s1:verdict}}\n"
        "  continued\n"
        "{{table:checks}}\n"
        "| a | b |\n|---|---|\n| 1 | 2 |\n";
    ck_assert_int_eq(gq_template_build_text(&x, t1, "t1", &d, &err), GQ_OK);
    ck_assert(doc_has(d, GQ_B_HEADING, "Chapter"));
    ck_assert_str_eq(d->b[0].anchor, "ch");
    ck_assert(doc_has(d, GQ_B_PARA, "Case hand has 8 checks, 1 failing: FAIL."));
    ck_assert(doc_has(d, GQ_B_PARA, "no sweep"));
    ck_assert(!doc_has(d, GQ_B_PARA, "SWEEP RAN"));
    ck_assert(!doc_has(d, GQ_B_PARA, "ALL GOOD"));
    ck_assert(doc_has(d, GQ_B_BULLET, "PASS continued"));
    int ntab = 0;
    for (int i = 0; i < d->n; i++) ntab += d->b[i].kind == GQ_B_TABLE;
    ck_assert_int_eq(ntab, 2);
    gq_doc_free(d);

    /* data are escaped: a '*' in a value is not markup */
    snprintf(c->name, sizeof c->name, "a*b");
    ck_assert_int_eq(gq_template_build_text(&x, "{{case.name}}\n", "t2", &d, &err), GQ_OK);
    ck_assert(doc_has(d, GQ_B_PARA, "a\\*b"));
    gq_doc_free(d);

    /* errors name the template file and line */
    ck_assert_int_eq(gq_template_build_text(&x, "ok\n\nbad {{case.nmae}}\n", "t3.tmpl", &d, &err), GQ_EINPUT);
    ck_assert_ptr_null(d);
    ck_assert_str_eq(err.file, "t3.tmpl");
    ck_assert_int_eq(err.line, 3);
    ck_assert_ptr_nonnull(strstr(err.msg, "case.nmae"));
    ck_assert_int_eq(gq_template_build_text(&x, "{{if fail}}\nx\n", "t4", &d, &err), GQ_EINPUT);
    ck_assert_int_eq(err.line, 1);
    ck_assert_int_eq(gq_template_build_text(&x, "{{endif}}\n", "t5", &d, &err), GQ_EINPUT);
    ck_assert_int_eq(gq_template_build_text(&x, "{{if sunshine}}\n{{endif}}\n", "t6", &d, &err), GQ_EINPUT);
    ck_assert_int_eq(gq_template_build_text(&x, "{{table:nonsense}}\n", "t7", &d, &err), GQ_EINPUT);
    ck_assert_int_eq(gq_template_build_text(&x, "{{frobnicate}}\n", "t8", &d, &err), GQ_EINPUT);
    /* the shipped template is valid with these data */
    ck_assert_int_eq(gq_template_build(&x, &d, &err), GQ_OK);
    gq_doc_free(d);
    gq_results_free(r);
    free(k->c);
    free(k);
    free(c);
}
END_TEST

/* ------------------------------------------------------------ the PDF */

static void hand_info(gq_run_info *in)
{
    memset(in, 0, sizeof *in);
    snprintf(in->version, sizeof in->version, "%s", GQ_VERSION);
    snprintf(in->git_commit, sizeof in->git_commit, "0123456789ab");
    snprintf(in->command_line, sizeof in->command_line, "gearqual run hand -o out");
    snprintf(in->host, sizeof in->host, "testhost");
    snprintf(in->date_utc, sizeof in->date_utc, "2025-01-01T00:00:00Z");
    in->n_inputs = 1;
    snprintf(in->input_path[0], sizeof in->input_path[0], "hand/model.ini");
    snprintf(in->input_sha256[0], sizeof in->input_sha256[0], "%064d", 0);
    in->n_times = 1;
    snprintf(in->time_name[0], sizeof in->time_name[0], "modal");
    in->time_s[0] = 0.01;
}

START_TEST(test_report_pdf_poppler)
{
    gq_error err;
    gq_error_clear(&err);
    gq_case *c = hand_case();
    char casedir[512];
    tpath(casedir, sizeof casedir, "case");
    mkdir(casedir, 0777);
    snprintf(c->dir, sizeof c->dir, "%s", casedir);
    /* the case's own gaps file wins over templates/gaps.md */
    char gp[600];
    snprintf(gp, sizeof gp, "%s/gaps.md", casedir);
    FILE *g = fopen(gp, "w");
    ck_assert_ptr_nonnull(g);
    fprintf(g, "## Case gaps\n\nThe case's own statement: ZETAGAP42 is assumed.\n");
    fclose(g);
    gq_results *r = hand_results();
    gq_checks *k = hand_checks();
    gq_run_info info;
    hand_info(&info);
    char dir[512], pdf[600], tmpf[700];
    tpath(dir, sizeof dir, "figs_pdf");
    gq_figures figs;
    memset(&figs, 0, sizeof figs);
    ck_assert_int_eq(gq_render_figures(dir, c, NULL, r, k, &figs, &err), GQ_OK);
    {
        /* one PNG of a kind not embedded as it is (8-bit RGBA, opaque): libharu's
        ** loader takes it, and its pixels must arrive too */
        gq_figure extra = figs.f[0];
        gq_sfmt(extra.id, sizeof extra.id, "rgba_figure");
        gq_sfmt(extra.section, sizeof extra.section, "modal");
        gq_sfmt(extra.png_path, sizeof extra.png_path, "%s/rgba_figure.png", dir);
        extra.vec_path[0] = extra.csv_path[0] = 0;
        cairo_surface_t *a = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 120, 80);
        cairo_t *cr = cairo_create(a);
        cairo_set_source_rgb(cr, 1, 1, 1);
        cairo_paint(cr);
        cairo_set_source_rgb(cr, 0.8, 0.2, 0.1);
        cairo_rectangle(cr, 10, 10, 60, 40);
        cairo_fill(cr);
        cairo_destroy(cr);
        ck_assert_int_eq(cairo_surface_write_to_png(a, extra.png_path), CAIRO_STATUS_SUCCESS);
        cairo_surface_destroy(a);
        gq_figure *nf = realloc(figs.f, (size_t)(figs.n + 1) * sizeof *nf);
        ck_assert_ptr_nonnull(nf);
        figs.f = nf;
        figs.cap = figs.n + 1;
        figs.f[figs.n++] = extra;
    }
    tpath(pdf, sizeof pdf, "report.pdf");
    ck_assert_msg(gq_report_write(pdf, "templates", c, NULL, r, k, &info, &figs, &err) == GQ_OK,
                  "%s", err.msg);
    snprintf(tmpf, sizeof tmpf, "%s.tmp", pdf);
    ck_assert_int_lt(file_size(tmpf), 0);           /* renamed into place */
    ck_assert_int_gt(file_size(pdf), 10000);

    char cmd[1400];
    static char out[1 << 20];
    snprintf(cmd, sizeof cmd, "pdfinfo %s 2>/dev/null", pdf);
    ck_assert_int_eq(run_capture(cmd, out, sizeof out), 0);
    const char *pg = strstr(out, "Pages:");
    ck_assert_ptr_nonnull(pg);
    int pages = atoi(pg + 6);
    ck_assert_int_ge(pages, 8);
    gq_report_times tm;
    gq_report_last_times(&tm);
    ck_assert_int_eq(tm.n_pages, pages);

    snprintf(cmd, sizeof cmd, "qpdf --check %s >/dev/null 2>&1", pdf);
    ck_assert_int_eq(run_capture(cmd, NULL, 0), 0);

    /* every check id and the verdicts as text; the title page verdict */
    snprintf(cmd, sizeof cmd, "pdftotext -layout %s - 2>/dev/null", pdf);
    ck_assert_int_eq(run_capture(cmd, out, sizeof out), 0);
    for (int i = 0; i < k->n; i++) ck_assert_msg(strstr(out, k->c[i].id) != NULL, "check %s not in the PDF", k->c[i].id);
    ck_assert_ptr_nonnull(strstr(out, "PASS"));
    ck_assert_ptr_nonnull(strstr(out, "FAIL"));
    ck_assert_ptr_nonnull(strstr(out, "VERIFICATION VERDICT"));
    ck_assert_ptr_nonnull(strstr(out, "ZETAGAP42"));       /* the case's gaps file */
    ck_assert_ptr_nonnull(strstr(out, "Sign-off"));
    ck_assert_ptr_nonnull(strstr(out, "Page 1 of"));
    ck_assert_ptr_nonnull(strstr(out, "0123456789ab"));    /* commit */
    ck_assert_ptr_nonnull(strstr(out, "calibration"));     /* the role of ls.static_s1 */
    /* the failing frequency row: order 6, FAIL */
    ck_assert_ptr_nonnull(strstr(out, "460"));
    /* count PASS / FAIL words: 7 pass and 1 fail checks appear at least that often */
    int np = 0, nf = 0;
    for (const char *p = strstr(out, "PASS"); p; p = strstr(p + 1, "PASS")) np++;
    for (const char *p = strstr(out, "FAIL"); p; p = strstr(p + 1, "FAIL")) nf++;
    ck_assert_int_ge(np, 7);
    ck_assert_int_ge(nf, 1);

    /* images: one per figure at least */
    snprintf(cmd, sizeof cmd, "pdfimages -list %s 2>/dev/null | tail -n +3 | wc -l", pdf);
    ck_assert_int_eq(run_capture(cmd, out, sizeof out), 0);
    ck_assert_int_ge(atoi(out), figs.n);
    /* ... and each figure's pixels are in the PDF unchanged (its PNG stream is
    ** embedded without decoding: a wrong predictor or width would garble them) */
    {
        char idir[600];
        tpath(idir, sizeof idir, "pdf_images");
        mkdir(idir, 0777);
        snprintf(cmd, sizeof cmd, "pdfimages -png %s %s/img 2>/dev/null", pdf, idir);
        ck_assert_int_eq(run_capture(cmd, NULL, 0), 0);
        int nimg = 0;
        long long dig[256];
        for (int i = 0; i < 256; i++) {
            char ip[700];
            int w, h;
            snprintf(ip, sizeof ip, "%s/img-%03d.png", idir, i);
            if (file_size(ip) < 0) break;
            dig[nimg++] = png_pixel_digest(ip, &w, &h);
        }
        ck_assert_int_ge(nimg, figs.n);
        for (int i = 0; i < figs.n; i++) {
            int w, h, found = 0;
            long long d = png_pixel_digest(figs.f[i].png_path, &w, &h);
            ck_assert(d >= 0);
            for (int q = 0; q < nimg; q++) found |= dig[q] == d;
            ck_assert_msg(found, "%s: its pixels are not among the PDF's images", figs.f[i].id);
        }
    }
    /* fonts embedded */
    snprintf(cmd, sizeof cmd, "pdffonts %s 2>/dev/null | tail -n +3 | grep -c ' no '", pdf);
    run_capture(cmd, out, sizeof out);
    ck_assert_int_eq(atoi(out), 0);

    /* the report's PDF document made ahead on another thread gives the same
    ** file; once spent, a second write with it makes its own, alike */
    {
        char pdf2[700];
        snprintf(pdf2, sizeof pdf2, "%s.pre.pdf", pdf);
        gq_report_pre *pre = NULL;
#pragma omp parallel num_threads(2)
        if (omp_get_thread_num() == omp_get_num_threads() - 1) pre = gq_report_pre_alloc();
        ck_assert_ptr_nonnull(pre);
        for (int rep = 0; rep < 2; rep++) {
            ck_assert_msg(gq_report_write_pre(pdf2, "templates", c, NULL, r, k, NULL, &info, &figs, NULL, NULL,
                                              pre, &err) == GQ_OK, "%s", err.msg);
            ck_assert_msg(same_pdf_but_date(pdf, pdf2), "report made with a document made ahead differs (write %d)", rep);
        }
        gq_report_pre_free(pre);
        gq_report_pre_free(NULL);
    }

    /* a failed write leaves no file and an earlier report untouched */
    long before = file_size(pdf);
    ck_assert_int_eq(gq_report_write(pdf, "/nonexistent/templates", c, NULL, r, k, &info, &figs, &err), GQ_EIO);
    ck_assert_int_eq(file_size(pdf), before);
    ck_assert_int_ne(gq_report_write("/nonexistent/dir/r.pdf", "templates", c, NULL, r, k, &info, &figs, &err), GQ_OK);

    gq_figures_free_contents(&figs);
    gq_results_free(r);
    free(k->c);
    free(k);
    free(c);
}
END_TEST

START_TEST(test_overall_verdict)
{
    gq_checks k;
    memset(&k, 0, sizeof k);
    ck_assert_str_eq(gq_check_overall_verdict(NULL), "NO CHECKS");
    ck_assert_str_eq(gq_check_overall_verdict(&k), "NO CHECKS");
    k.n = 3; k.n_pass = 2; k.n_skip = 1;
    ck_assert_str_eq(gq_check_overall_verdict(&k), "PASS");
    k.n_error = 1;
    ck_assert_str_eq(gq_check_overall_verdict(&k), "FAIL");
    k.n_error = 0; k.n_fail = 1;
    ck_assert_str_eq(gq_check_overall_verdict(&k), "FAIL");
    /* only skipped checks: nothing ran, never PASS */
    k.n_fail = 0; k.n_pass = 0; k.n_skip = 3;
    ck_assert_str_eq(gq_check_overall_verdict(&k), "NO CHECKS");
}
END_TEST

Suite *suite_report(void)
{
    Suite *s = suite_create("report");
    TCase *tp = tcase_create("plot");
    tcase_add_test(tp, test_ticks_linear);
    tcase_add_test(tp, test_ticks_log);
    tcase_add_test(tp, test_plot_pixels);
    tcase_add_test(tp, test_plot_csv_as_printf);
    tcase_add_test(tp, test_png_writer_round_trip);
    tcase_add_test(tp, test_plot_heatmap_colours);
    suite_add_tcase(s, tp);
    TCase *tm = tcase_create("modeshape3d");
    tcase_set_timeout(tm, 30);
    tcase_add_test(tm, test_ms3d_sun_x_moves_only_the_sun);
    tcase_add_test(tm, test_ms3d_rotation_and_stage2);
    tcase_add_test(tm, test_ms3d_deterministic);
    suite_add_tcase(s, tm);
    TCase *tr = tcase_create("report");
    tcase_set_timeout(tr, 60);
    tcase_add_test(tr, test_figures_of_a_run);
    tcase_add_test(tr, test_figures_legends_and_captions);
    tcase_add_test(tr, test_figures_thread_count);
    tcase_add_test(tr, test_figures_drawn_ahead);
    tcase_add_test(tr, test_figures_drawn_ahead_again);
    tcase_add_test(tr, test_template_fill_and_errors);
    tcase_add_test(tr, test_report_pdf_poppler);
    tcase_add_test(tr, test_overall_verdict);
    suite_add_tcase(s, tr);
    return s;
}
