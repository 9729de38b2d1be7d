/*
** modeshape3d.c -- mode shapes of the planetary transmission as 3-D
** pictures, rendered off-screen with OSMesa (legacy fixed-function OpenGL,
** no display), antialiased by supersampling, annotated with cairo and
** written as PNG (the content of the paper's fig. 9).
**
** Each stage is drawn in its own viewport, stage 1 on the left: the sun, the
** planets at their angles psi_i, the ring (internal gear) and the carrier (a
** band through the planet centres with a boss at each planet pin, in front of
** the gears). With gear geometry in the case the bodies have teeth; without,
** they are discs and rings. Every body carries its pitch circle and a marker
** line, so that a rotation u/r is visible. The undeformed position is a
** dashed grey outline; the deformed bodies are lit solids coloured by their
** displacement magnitude sqrt(x^2 + y^2 + u^2) relative to the largest.
**
** Geometry drawn: operating pitch radii from the base radii and the centre
** distance r_c (involute gears: pitch radii are proportional to the base
** radii and add up to the centre distance), so the bodies touch whatever the
** pressure angle. Planet displacements xi, eta are radial and tangential at
** psi_i (carrier frame, Lin & Parker 1999), rotations are u/r with r the base
** radius (carrier: r_c), as in eq. 8-10 of the paper.
*/
#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <GL/osmesa.h>
#include <GL/gl.h>
#include <cairo.h>

#include "gq_render.h"

/* ---- OSMesa, loaded at its first use. Linked in, it would be loaded at
** the start of every process, and with it LLVM (llvmpipe): about 75 ms of
** relocations and constructors before main() on the machines measured, most
** of a command's start-up and paid also by every command that draws no mode
** shape. So the library is opened with dlopen(3) once (pthread_once), its
** functions taken by name with the types of <GL/gl.h> and <GL/osmesa.h>;
** a run that will draw starts the loading on a thread of its own
** (gq_ms3d_preload) so that it overlaps the analyses. */
#define GQ_GL_FUNCS(X) \
    X(glBegin) \
    X(glClear) \
    X(glClearColor) \
    X(glColor3d) \
    X(glColorMaterial) \
    X(glDepthFunc) \
    X(glDisable) \
    X(glEnable) \
    X(glEnd) \
    X(glFinish) \
    X(glGetError) \
    X(glLightModelfv) \
    X(glLightfv) \
    X(glLineWidth) \
    X(glLoadIdentity) \
    X(glMaterialf) \
    X(glMaterialfv) \
    X(glMatrixMode) \
    X(glNormal3d) \
    X(glOrtho) \
    X(glPixelStorei) \
    X(glPolygonOffset) \
    X(glPopMatrix) \
    X(glPushMatrix) \
    X(glReadPixels) \
    X(glRotated) \
    X(glShadeModel) \
    X(glTranslated) \
    X(glVertex3d) \
    X(glViewport) \
    X(OSMesaCreateContextExt) \
    X(OSMesaMakeCurrent) \
    X(OSMesaDestroyContext)

static struct {
#define X(f) __typeof__(&f) f;
    GQ_GL_FUNCS(X)
#undef X
} gl;

static pthread_once_t gl_once = PTHREAD_ONCE_INIT;
static char gl_error[300];   /* empty when loaded */

static void gl_load(void)
{
    static const char *const NAMES[] = {"libOSMesa.so.8", "libOSMesa.so"};
    void *h = NULL;
    for (size_t i = 0; i < sizeof NAMES / sizeof NAMES[0] && !h; i++) h = dlopen(NAMES[i], RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char *e = dlerror();
        snprintf(gl_error, sizeof gl_error, "cannot load OSMesa (libOSMesa.so.8, Debian package libosmesa6): %s",
                 e ? e : "not found");
        return;
    }
#define X(f)                                                                             \
    if (!gl_error[0]) {                                                                  \
        void *sym = dlsym(h, #f);                                                        \
        if (sym) memcpy(&gl.f, &sym, sizeof sym);   /* POSIX: a function's address */     \
        else snprintf(gl_error, sizeof gl_error, "OSMesa has no function %s", #f);       \
    }
    GQ_GL_FUNCS(X)
#undef X
    /* never closed: the library stays for the life of the process */
}

/* OSMesa loaded (waiting for a loading under way); GQ_EIO naming what is missing. */
static int gl_ready(gq_error *err)
{
    pthread_once(&gl_once, gl_load);
    return gl_error[0] ? gq_error_set(err, GQ_EIO, NULL, 0, NULL, "%s", gl_error) : GQ_OK;
}

static pthread_t preload_thread;
static int preload_started;

static void *preload_main(void *unused)
{
    (void)unused;
    pthread_once(&gl_once, gl_load);
    return NULL;
}

void gq_ms3d_preload(void)
{
    if (preload_started) return;
    preload_started = pthread_create(&preload_thread, NULL, preload_main, NULL) == 0;
}

void gq_ms3d_preload_wait(void)
{
    if (preload_started) pthread_join(preload_thread, NULL);
    preload_started = 0;
}

#define TILT_DEG 32.0       /* rotation of the view about the screen x axis */
#define TOP_BAND 30         /* final-image pixels reserved for the title */
#define BOTTOM_BAND 44      /* ... for the legend and colour bar */

typedef struct viewport {
    double vx, vy, vw, vh;  /* render pixels, GL (bottom-up) */
    double hw, hh;          /* ortho half extents, m */
    double T;               /* height of the gear faces, m */
} viewport;

struct gq_ms3d {
    OSMesaContext ctx;
    int W, H, ss, RW, RH;
    unsigned char *glbuf;   /* OSMesa colour buffer, RW*RH*4 */
    unsigned char *rb;      /* glReadPixels, RW*RH*4 */
    cairo_surface_t *img;   /* final W x H, RGB24 */
    double scale;
    int n_stages;
    viewport vp[GQ_MAX_STAGES];
};

/* Displacements of the bodies of one stage: [0] x (xi), [1] y (eta), [2] u. */
typedef struct stage_disp {
    double sun[3], ring[3], car[3], pl[GQ_MAX_PLANETS][3];
} stage_disp;

typedef struct stage_geo {
    double rs, rp, rr_in, rr_out, rc;  /* drawn pitch radii and ring outer radius, m */
    double rpr;                        /* planet pitch radius in the ring mesh, m */
    double rbs, rbp, rbr;              /* base radii (u = r_b theta), m */
    int zs, zp, zr;                    /* teeth, 0 = plain disc */
    double T;                          /* face width drawn, m */
    double R;                          /* framing radius, m */
    int np;
    double psi[GQ_MAX_PLANETS];
    double phase_p[GQ_MAX_PLANETS];    /* planet tooth phase, rad */
    double phase_r;
} stage_geo;

gq_ms3d *gq_ms3d_alloc(int width_px, int height_px, int ssaa, gq_error *err)
{
    if (width_px < 64 || height_px < 64 || width_px > 4096 || height_px > 4096) {
        gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_ms3d_alloc: bad size %dx%d", width_px, height_px);
        return NULL;
    }
    if (gl_ready(err)) return NULL;
    if (ssaa < 1) ssaa = 1;
    if (ssaa > 4) ssaa = 4;
    gq_ms3d *r = calloc(1, sizeof *r);
    if (!r) { gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); return NULL; }
    r->W = width_px; r->H = height_px; r->ss = ssaa;
    r->RW = width_px * ssaa; r->RH = height_px * ssaa;
    r->glbuf = malloc((size_t)r->RW * r->RH * 4);
    r->rb = malloc((size_t)r->RW * r->RH * 4);
    r->img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width_px, height_px);
    if (!r->glbuf || !r->rb || cairo_surface_status(r->img) != CAIRO_STATUS_SUCCESS) {
        gq_ms3d_free(r);
        gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory for a %dx%d rendering", width_px, height_px);
        return NULL;
    }
    r->ctx = gl.OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    if (!r->ctx) {
        gq_ms3d_free(r);
        gq_error_set(err, GQ_EIO, NULL, 0, NULL, "OSMesa: cannot create an off-screen context");
        return NULL;
    }
    return r;
}

void gq_ms3d_free(gq_ms3d *r)
{
    if (!r) return;
    if (r->ctx) gl.OSMesaDestroyContext(r->ctx);
    if (r->img) cairo_surface_destroy(r->img);
    free(r->glbuf);
    free(r->rb);
    free(r);
}

/* ------------------------------------------------------------ coordinates */

/* "s1.xi_2" -> stage 0, dir 0, member planet 1. Returns 0 when understood. */
static int parse_coord(const char *name, int *stage, int *dir, int *member, int *planet)
{
    if (!name || name[0] != 's') return -1;
    char *end;
    long j = strtol(name + 1, &end, 10);
    if (end == name + 1 || *end != '.' || j < 1 || j > GQ_MAX_STAGES) return -1;
    const char *d = end + 1;
    const char *us = strchr(d, '_');
    if (!us) return -1;
    size_t dl = (size_t)(us - d);
    if (dl == 1 && (d[0] == 'x')) *dir = 0;
    else if (dl == 1 && d[0] == 'y') *dir = 1;
    else if (dl == 1 && d[0] == 'u') *dir = 2;
    else if (dl == 2 && strncmp(d, "xi", 2) == 0) *dir = 0;
    else if (dl == 3 && strncmp(d, "eta", 3) == 0) *dir = 1;
    else return -1;
    const char *m = us + 1;
    *planet = -1;
    if (strcmp(m, "s") == 0) *member = GQ_MEMBER_SUN;
    else if (strcmp(m, "r") == 0) *member = GQ_MEMBER_RING;
    else if (strcmp(m, "c") == 0) *member = GQ_MEMBER_CARRIER;
    else {
        long i = strtol(m, &end, 10);
        if (end == m || *end || i < 1 || i > GQ_MAX_PLANETS) return -1;
        *member = GQ_MEMBER_PLANET;
        *planet = (int)i - 1;
    }
    *stage = (int)j - 1;
    return 0;
}

static void gather(const char *const *coord, int ndof, const double *shape, int n_stages,
                   stage_disp *sd)
{
    memset(sd, 0, sizeof *sd * (size_t)n_stages);
    for (int i = 0; i < ndof; i++) {
        int j, dir, mem, pl;
        if (!coord || parse_coord(coord[i], &j, &dir, &mem, &pl) || j >= n_stages) continue;
        double v = gq_isfinite(shape[i]) ? shape[i] : 0.0;
        switch (mem) {
        case GQ_MEMBER_SUN: sd[j].sun[dir] = v; break;
        case GQ_MEMBER_RING: sd[j].ring[dir] = v; break;
        case GQ_MEMBER_CARRIER: sd[j].car[dir] = v; break;
        default: sd[j].pl[pl][dir] = v; break;
        }
    }
}

static double frac(double x) { return x - floor(x); }

static void stage_geometry(const gq_stage_case *s, stage_geo *g)
{
    memset(g, 0, sizeof *g);
    g->np = s->n_planets < GQ_MAX_PLANETS ? s->n_planets : GQ_MAX_PLANETS;
    double rbs = s->r_s_m > 0 ? s->r_s_m : 0.02, rbp = s->r_p_m > 0 ? s->r_p_m : 0.02;
    double rbr = s->r_r_m > rbp ? s->r_r_m : rbs + 2 * rbp;
    double rc = s->r_c_m > 0 ? s->r_c_m : rbs + rbp;
    g->rc = rc;
    g->rbs = rbs; g->rbp = rbp; g->rbr = rbr;
    g->rs = rc * rbs / (rbs + rbp);
    g->rp = rc * rbp / (rbs + rbp);
    g->rr_in = rc * rbr / (rbr - rbp);
    g->rpr = rc * rbp / (rbr - rbp);
    if (s->geom.present && s->geom.sun.z > 0 && s->geom.planet.z > 0 && s->geom.ring.z > 0) {
        g->zs = s->geom.sun.z; g->zp = s->geom.planet.z; g->zr = s->geom.ring.z;
    }
    double mr = g->zr ? 2 * g->rr_in / g->zr : 0.05 * g->rr_in;
    g->rr_out = g->rr_in + 1.25 * mr + 0.09 * g->rr_in;
    g->R = g->rr_out;
    g->T = 0.13 * g->R;
    for (int i = 0; i < g->np; i++) g->psi[i] = s->psi_rad[i];
    if (g->zs) {
        /* planets phased so that tooth meets gap on the line of centres */
        for (int i = 0; i < g->np; i++) {
            double f = frac(g->psi[i] * g->zs / (2 * GQ_PI));
            g->phase_p[i] = g->psi[i] + GQ_PI - 2 * GQ_PI * frac(0.5 - f) / g->zp;
        }
        if (g->np > 0) {
            double gp = frac((g->psi[0] - g->phase_p[0]) * g->zp / (2 * GQ_PI));
            g->phase_r = g->psi[0] - 2 * GQ_PI * frac(gp + 0.5) / g->zr;
        }
    }
}

/* ------------------------------------------------------------ GL drawing */

/* Star-shaped outline of an external (sign +1) or internal (-1) gear, or a
** circle when z == 0. Writes up to max points (angle order, CCW). */
static int gear_outline(double rp, int z, double phase, int sign, double *px, double *py, int max)
{
    int n = 0;
    if (z <= 0) {
        int nseg = 120;
        for (int i = 0; i < nseg && n < max; i++) {
            double a = 2 * GQ_PI * i / nseg;
            px[n] = rp * cos(a); py[n] = rp * sin(a); n++;
        }
        return n;
    }
    double m = 2 * rp / z, p = 2 * GQ_PI / z;
    double rtip = rp + sign * 1.0 * m, rroot = rp - sign * 1.25 * m;
    for (int k = 0; k < z && n + 5 <= max; k++) {
        double c = phase + k * p;
        double a[5] = {c - 0.30 * p, c - 0.15 * p, c + 0.15 * p, c + 0.30 * p, c + 0.5 * p};
        double rr[5] = {rroot, rtip, rtip, rroot, rroot};
        for (int q = 0; q < 5; q++) { px[n] = rr[q] * cos(a[q]); py[n] = rr[q] * sin(a[q]); n++; }
    }
    return n;
}

#define MAXPTS 1600

/* Extruded external outline between z0 and z1 (top face and side walls). */
static void solid_external(const double *px, const double *py, int n, double z0, double z1)
{
    gl.glBegin(GL_TRIANGLE_FAN);
    gl.glNormal3d(0, 0, 1);
    gl.glVertex3d(0, 0, z1);
    for (int i = 0; i <= n; i++) gl.glVertex3d(px[i % n], py[i % n], z1);
    gl.glEnd();
    gl.glBegin(GL_QUADS);
    for (int i = 0; i < n; i++) {
        int j = (i + 1) % n;
        double ex = px[j] - px[i], ey = py[j] - py[i], l = hypot(ex, ey);
        if (l <= 0) continue;
        gl.glNormal3d(ey / l, -ex / l, 0);
        gl.glVertex3d(px[i], py[i], z0); gl.glVertex3d(px[j], py[j], z0);
        gl.glVertex3d(px[j], py[j], z1); gl.glVertex3d(px[i], py[i], z1);
    }
    gl.glEnd();
}

/* Ring: inner toothed outline to an outer circle of radius ro. */
static void solid_ring(const double *px, const double *py, int n, double ro, double z0, double z1)
{
    gl.glBegin(GL_QUAD_STRIP);
    gl.glNormal3d(0, 0, 1);
    for (int i = 0; i <= n; i++) {
        int k = i % n;
        double a = atan2(py[k], px[k]);
        gl.glVertex3d(px[k], py[k], z1);
        gl.glVertex3d(ro * cos(a), ro * sin(a), z1);
    }
    gl.glEnd();
    gl.glBegin(GL_QUADS);
    for (int i = 0; i < n; i++) {
        int j = (i + 1) % n;
        double ex = px[j] - px[i], ey = py[j] - py[i], l = hypot(ex, ey);
        if (l <= 0) continue;
        gl.glNormal3d(-ey / l, ex / l, 0);  /* facing the centre */
        gl.glVertex3d(px[i], py[i], z0); gl.glVertex3d(px[i], py[i], z1);
        gl.glVertex3d(px[j], py[j], z1); gl.glVertex3d(px[j], py[j], z0);
    }
    int nseg = 160;
    for (int i = 0; i < nseg; i++) {
        double a0 = 2 * GQ_PI * i / nseg, a1 = 2 * GQ_PI * (i + 1) / nseg;
        gl.glNormal3d(cos(0.5 * (a0 + a1)), sin(0.5 * (a0 + a1)), 0);
        gl.glVertex3d(ro * cos(a0), ro * sin(a0), z0); gl.glVertex3d(ro * cos(a1), ro * sin(a1), z0);
        gl.glVertex3d(ro * cos(a1), ro * sin(a1), z1); gl.glVertex3d(ro * cos(a0), ro * sin(a0), z1);
    }
    gl.glEnd();
}

static void solid_disc(double r, double z0, double z1)
{
    double px[96], py[96];
    for (int i = 0; i < 96; i++) { px[i] = r * cos(2 * GQ_PI * i / 96); py[i] = r * sin(2 * GQ_PI * i / 96); }
    solid_external(px, py, 96, z0, z1);
}

/* Annulus ri..ro as a solid between z0 and z1. */
static void solid_annulus(double ri, double ro, double z0, double z1)
{
    int nseg = 160;
    gl.glBegin(GL_QUAD_STRIP);
    gl.glNormal3d(0, 0, 1);
    for (int i = 0; i <= nseg; i++) {
        double a = 2 * GQ_PI * i / nseg;
        gl.glVertex3d(ri * cos(a), ri * sin(a), z1);
        gl.glVertex3d(ro * cos(a), ro * sin(a), z1);
    }
    gl.glEnd();
    gl.glBegin(GL_QUADS);
    for (int i = 0; i < nseg; i++) {
        double a0 = 2 * GQ_PI * i / nseg, a1 = 2 * GQ_PI * (i + 1) / nseg, am = 0.5 * (a0 + a1);
        gl.glNormal3d(cos(am), sin(am), 0);
        gl.glVertex3d(ro * cos(a0), ro * sin(a0), z0); gl.glVertex3d(ro * cos(a1), ro * sin(a1), z0);
        gl.glVertex3d(ro * cos(a1), ro * sin(a1), z1); gl.glVertex3d(ro * cos(a0), ro * sin(a0), z1);
        gl.glNormal3d(-cos(am), -sin(am), 0);
        gl.glVertex3d(ri * cos(a0), ri * sin(a0), z0); gl.glVertex3d(ri * cos(a0), ri * sin(a0), z1);
        gl.glVertex3d(ri * cos(a1), ri * sin(a1), z1); gl.glVertex3d(ri * cos(a1), ri * sin(a1), z0);
    }
    gl.glEnd();
}

static void outline_line(const double *px, const double *py, int n, double z);

static void circle_line(double r, double z)
{
    double px[128], py[128];
    for (int i = 0; i < 128; i++) { px[i] = r * cos(2 * GQ_PI * i / 128); py[i] = r * sin(2 * GQ_PI * i / 128); }
    outline_line(px, py, 128, z);
}

/* Dash pattern of the ghost, in m (set per stage); 0: solid loops. The
** dashes are drawn as separate segments rather than with glLineStipple:
** Mesa splits long immediate-mode loops where its vertex buffer wraps, which
** restarts a stipple pattern at a place that depends on earlier frames. */
static double g_dash_m, g_gap_m;

static void outline_line(const double *px, const double *py, int n, double z)
{
    if (!(g_dash_m > 0)) {
        gl.glBegin(GL_LINE_LOOP);
        for (int i = 0; i < n; i++) gl.glVertex3d(px[i], py[i], z);
        gl.glEnd();
        return;
    }
    double period = g_dash_m + g_gap_m, pos = 0.0;  /* arc length into the period */
    gl.glBegin(GL_LINES);
    for (int i = 0; i < n; i++) {
        int j = (i + 1) % n;
        double ex = px[j] - px[i], ey = py[j] - py[i], L = hypot(ex, ey), t = 0.0;
        while (t < L) {
            int on = pos < g_dash_m;
            double left = on ? g_dash_m - pos : period - pos;
            double step = fmin(left, L - t);
            if (on) {
                gl.glVertex3d(px[i] + ex * t / L, py[i] + ey * t / L, z);
                gl.glVertex3d(px[i] + ex * (t + step) / L, py[i] + ey * (t + step) / L, z);
            }
            t += step;
            pos += step;
            if (pos >= period - 1e-15) pos = 0.0;
        }
    }
    gl.glEnd();
}

static void set_colour(double t)
{
    double rgb[3];
    gq_plot_colormap(GQ_CMAP_DISPLACEMENT, t, rgb);
    gl.glColor3d(rgb[0], rgb[1], rgb[2]);
}

/* Line details on the top face of a body (local frame): pitch circle and a
** marker from the hub towards +x. */
static void body_marks(double rp, double r_marker0, double r_marker1, double z)
{
    gl.glDisable(GL_LIGHTING);
    gl.glColor3d(0.18, 0.18, 0.22);
    circle_line(rp, z);
    gl.glBegin(GL_LINES);
    gl.glVertex3d(r_marker0, 0, z);
    gl.glVertex3d(r_marker1, 0, z);
    gl.glEnd();
    gl.glEnable(GL_LIGHTING);
}

typedef struct pose { double x, y, th_deg; } pose;

static void push_pose(pose p)
{
    gl.glPushMatrix();
    gl.glTranslated(p.x, p.y, 0);
    gl.glRotated(p.th_deg, 0, 0, 1);
}

/* Draw one stage: deformed solids (ghost == 0) or the undeformed dashed
** outline (ghost == 1). d: scaled displacements; colour t per body. */
static void draw_stage(const stage_geo *g, const stage_disp *d, double scale, const double *tcol,
                       int ghost, double lw)
{
    static double px[MAXPTS], py[MAXPTS];
    double T = g->T, eps = 0.004 * g->R;
    double k = ghost ? 0.0 : scale;
    double rad = 180.0 / GQ_PI;
    /* sun */
    {
        pose p = {k * d->sun[0], k * d->sun[1], k * d->sun[2] / g->rbs * rad};
        push_pose(p);
        int n = gear_outline(g->rs, g->zs, 0.0, 1, px, py, MAXPTS);
        if (ghost) outline_line(px, py, n, T + eps);
        else {
            set_colour(tcol[0]);
            solid_external(px, py, n, 0, T);
            body_marks(g->rs, 0.0, 0.82 * g->rs, T + eps);
        }
        (void)lw;
        gl.glPopMatrix();
    }
    /* planets */
    for (int i = 0; i < g->np; i++) {
        double c = cos(g->psi[i]), s = sin(g->psi[i]);
        double xi = k * d->pl[i][0], eta = k * d->pl[i][1];
        pose p = {g->rc * c + xi * c - eta * s, g->rc * s + xi * s + eta * c,
                  k * d->pl[i][2] / g->rbp * rad + g->phase_p[i] * rad};
        push_pose(p);
        int n = gear_outline(g->rp, g->zp, 0.0, 1, px, py, MAXPTS);
        if (ghost) outline_line(px, py, n, T + eps);
        else {
            set_colour(tcol[1 + i]);
            solid_external(px, py, n, 0, T);
            body_marks(g->rp, 0.30 * g->rp, 0.82 * g->rp, T + eps);
        }
        gl.glPopMatrix();
    }
    /* ring */
    {
        pose p = {k * d->ring[0], k * d->ring[1], k * d->ring[2] / g->rbr * rad + g->phase_r * rad};
        push_pose(p);
        int n = gear_outline(g->rr_in, g->zr, 0.0, -1, px, py, MAXPTS);
        if (ghost) {
            outline_line(px, py, n, T + eps);
            circle_line(g->rr_out, T + eps);
        } else {
            set_colour(tcol[1 + g->np]);
            solid_ring(px, py, n, g->rr_out, 0, T);
            double mr = g->zr ? 2 * g->rr_in / g->zr : 0.0;
            gl.glPushMatrix();
            gl.glRotated(90.0 - g->phase_r * rad, 0, 0, 1);
            body_marks(g->rr_in, g->rr_in + 1.5 * mr + 0.01 * g->R, g->rr_out - 0.01 * g->R, T + eps);
            gl.glPopMatrix();
        }
        gl.glPopMatrix();
    }
    /* carrier: a band through the planet centres and a boss on every pin, in front */
    {
        double z0 = T + 0.006 * g->R, z1 = T + 0.018 * g->R;
        double bw = 0.075 * g->rp, boss = 0.22 * g->rp;
        pose p = {k * d->car[0], k * d->car[1], k * d->car[2] / (g->rc > 0 ? g->rc : 1) * rad};
        push_pose(p);
        if (ghost) {
            circle_line(g->rc - bw, z1 + eps);
            circle_line(g->rc + bw, z1 + eps);
        } else {
            set_colour(tcol[2 + g->np]);
            solid_annulus(g->rc - bw, g->rc + bw, z0, z1);
            for (int i = 0; i < g->np; i++) {
                gl.glPushMatrix();
                gl.glTranslated(g->rc * cos(g->psi[i]), g->rc * sin(g->psi[i]), 0);
                solid_disc(boss, z0, z1 + 0.005 * g->R);
                gl.glPopMatrix();
            }
            /* marker: a dark dot between planet 1 and 2 */
            double am = g->np > 1 ? 0.5 * (g->psi[0] + g->psi[1]) : g->psi[0] + GQ_PI;
            gl.glDisable(GL_LIGHTING);
            gl.glColor3d(0.18, 0.18, 0.22);
            gl.glPushMatrix();
            gl.glTranslated(g->rc * cos(am), g->rc * sin(am), 0);
            gl.glBegin(GL_TRIANGLE_FAN);
            gl.glVertex3d(0, 0, z1 + eps);
            for (int q = 0; q <= 24; q++)
                gl.glVertex3d(0.9 * bw * cos(2 * GQ_PI * q / 24), 0.9 * bw * sin(2 * GQ_PI * q / 24), z1 + eps);
            gl.glEnd();
            gl.glPopMatrix();
            gl.glEnable(GL_LIGHTING);
        }
        gl.glPopMatrix();
    }
}

/* Projection of a stage-plane point to final-image pixels. */
static void project(const gq_ms3d *r, int j, double x, double y, double z, double *px, double *py)
{
    const viewport *v = &r->vp[j];
    double t = TILT_DEG * GQ_PI / 180.0;
    /* gl.glRotated(-TILT, 1, 0, 0): y' = y cos t + z sin t */
    double xe = x, ye = y * cos(t) + z * sin(t);
    double gx = v->vx + (xe / v->hw * 0.5 + 0.5) * v->vw;
    double gy = v->vy + (ye / v->hh * 0.5 + 0.5) * v->vh;
    *px = gx / r->ss;
    *py = (r->RH - gy) / r->ss;
}

static const char *roman(int j)
{
    static const char *R[] = {"I", "II", "III", "IV", "V", "VI"};
    return j >= 0 && j < 6 ? R[j] : "?";
}

static void cairo_text(cairo_t *cr, double x, double y, const char *s, double size, int bold,
                       double ha)
{
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                           bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
    cairo_text_extents_t e;
    cairo_text_extents(cr, s, &e);
    cairo_move_to(cr, x - ha * e.x_advance, y);
    cairo_show_text(cr, s);
}

int gq_ms3d_render(gq_ms3d *r, const gq_case *c, const char *const *coord, int ndof,
                   const double *shape, double scale, const char *title, gq_error *err)
{
    if (!r || !c || c->n_stages < 1 || !shape || ndof < 1)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_ms3d_render: nothing to draw");
    int ns = c->n_stages > GQ_MAX_STAGES ? GQ_MAX_STAGES : c->n_stages;
    r->n_stages = ns;
    stage_geo geo[GQ_MAX_STAGES];
    stage_disp sd[GQ_MAX_STAGES];
    for (int j = 0; j < ns; j++) stage_geometry(&c->stage[j], &geo[j]);
    gather(coord, ndof, shape, ns, sd);

    /* magnification and colours */
    double qmax = 0, rcmax = 0, tmax = 0;
    double mag[GQ_MAX_STAGES][GQ_MAX_PLANETS + 3];
    for (int j = 0; j < ns; j++) {
        if (geo[j].rc > rcmax) rcmax = geo[j].rc;
        const stage_disp *d = &sd[j];
        const double *b[GQ_MAX_PLANETS + 3];
        b[0] = d->sun;
        for (int i = 0; i < geo[j].np; i++) b[1 + i] = d->pl[i];
        b[1 + geo[j].np] = d->ring;
        b[2 + geo[j].np] = d->car;
        for (int q = 0; q < geo[j].np + 3; q++) {
            mag[j][q] = sqrt(b[q][0] * b[q][0] + b[q][1] * b[q][1] + b[q][2] * b[q][2]);
            if (mag[j][q] > tmax) tmax = mag[j][q];
            for (int a = 0; a < 3; a++) if (fabs(b[q][a]) > qmax) qmax = fabs(b[q][a]);
        }
    }
    int auto_scale = !(scale > 0);
    if (auto_scale) scale = qmax > 0 ? 0.12 * rcmax / qmax : 0.0;
    r->scale = scale;
    double tcol[GQ_MAX_STAGES][GQ_MAX_PLANETS + 3];
    for (int j = 0; j < ns; j++)
        for (int q = 0; q < geo[j].np + 3; q++) tcol[j][q] = tmax > 0 ? mag[j][q] / tmax : 0.0;

    if (!gl.OSMesaMakeCurrent(r->ctx, r->glbuf, GL_UNSIGNED_BYTE, r->RW, r->RH))
        return gq_error_set(err, GQ_EIO, NULL, 0, NULL, "OSMesa: cannot bind the %dx%d buffer", r->RW, r->RH);
    gl.glViewport(0, 0, r->RW, r->RH);
    gl.glClearColor(1, 1, 1, 1);
    gl.glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    gl.glEnable(GL_DEPTH_TEST);
    gl.glDepthFunc(GL_LEQUAL);
    gl.glEnable(GL_NORMALIZE);
    gl.glShadeModel(GL_SMOOTH);
    gl.glEnable(GL_LIGHTING);
    gl.glEnable(GL_LIGHT0);
    gl.glEnable(GL_COLOR_MATERIAL);
    gl.glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
    GLfloat amb[4] = {0.38f, 0.38f, 0.40f, 1}, dif[4] = {0.72f, 0.72f, 0.70f, 1};
    GLfloat spe[4] = {0.28f, 0.28f, 0.28f, 1}, lpos[4] = {-0.35f, 0.55f, 1.0f, 0};
    GLfloat mspe[4] = {0.35f, 0.35f, 0.35f, 1};
    gl.glLightModelfv(GL_LIGHT_MODEL_AMBIENT, amb);
    gl.glLightfv(GL_LIGHT0, GL_DIFFUSE, dif);
    gl.glLightfv(GL_LIGHT0, GL_SPECULAR, spe);
    gl.glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, mspe);
    gl.glMaterialf(GL_FRONT_AND_BACK, GL_SHININESS, 28.0f);

    double band_t = TOP_BAND * r->ss + 14 * r->ss, band_b = BOTTOM_BAND * r->ss;
    double vw = (double)r->RW / ns, vh = r->RH - band_t - band_b;
    for (int j = 0; j < ns; j++) {
        viewport *v = &r->vp[j];
        v->vx = j * vw; v->vy = band_b; v->vw = vw; v->vh = vh;
        double E = 1.06 * geo[j].R, mn = fmin(vw, vh);
        v->hw = E * vw / mn; v->hh = E * vh / mn;
        v->T = geo[j].T;
        gl.glViewport((GLint)lround(v->vx), (GLint)lround(v->vy), (GLsizei)lround(v->vw), (GLsizei)lround(v->vh));
        gl.glMatrixMode(GL_PROJECTION);
        gl.glLoadIdentity();
        gl.glOrtho(-v->hw, v->hw, -v->hh, v->hh, -10 * E, 10 * E);
        gl.glMatrixMode(GL_MODELVIEW);
        gl.glLoadIdentity();
        gl.glLightfv(GL_LIGHT0, GL_POSITION, lpos);
        gl.glRotated(-TILT_DEG, 1, 0, 0);
        /* solids pushed back a little so the outlines on their faces show */
        gl.glEnable(GL_POLYGON_OFFSET_FILL);
        gl.glPolygonOffset(1.0f, 2.0f);
        gl.glLineWidth((GLfloat)(1.1 * r->ss));
        draw_stage(&geo[j], &sd[j], scale, tcol[j], 0, 0);
        gl.glDisable(GL_POLYGON_OFFSET_FILL);
        /* ghost: undeformed, dashed grey */
        gl.glDisable(GL_LIGHTING);
        gl.glLineWidth((GLfloat)(1.0 * r->ss));
        gl.glColor3d(0.40, 0.40, 0.44);
        g_dash_m = 0.010 * geo[j].R;
        g_gap_m = 0.008 * geo[j].R;
        draw_stage(&geo[j], &sd[j], 0.0, tcol[j], 1, 0);
        g_dash_m = g_gap_m = 0.0;
        gl.glEnable(GL_LIGHTING);
    }
    gl.glFinish();
    GLenum ge = gl.glGetError();
    if (ge != GL_NO_ERROR)
        return gq_error_set(err, GQ_EIO, NULL, 0, NULL, "OpenGL error 0x%04x while drawing", (unsigned)ge);
    gl.glPixelStorei(GL_PACK_ALIGNMENT, 1);
    gl.glReadPixels(0, 0, r->RW, r->RH, GL_RGBA, GL_UNSIGNED_BYTE, r->rb);
    /* released from this thread: the renderer may draw its next picture on another */
    gl.OSMesaMakeCurrent(NULL, NULL, 0, 0, 0);

    /* box filter ss x ss, flip to top-down, into the cairo image */
    cairo_surface_flush(r->img);
    unsigned char *dst = cairo_image_surface_get_data(r->img);
    int stride = cairo_image_surface_get_stride(r->img);
    int ss = r->ss, n2 = ss * ss;
    for (int y = 0; y < r->H; y++) {
        uint32_t *row = (uint32_t *)(dst + (size_t)y * stride);
        int gy0 = (r->H - 1 - y) * ss;
        if (ss == 2) {   /* the figures' factor: the same sums, (acc + 2) / 4 as a shift (no division per channel) */
            const unsigned char *p = r->rb + (size_t)gy0 * r->RW * 4, *q = p + (size_t)r->RW * 4;
            for (int x = 0; x < r->W; x++, p += 8, q += 8) {
                unsigned R = (p[0] + p[4] + q[0] + q[4] + 2u) >> 2, G = (p[1] + p[5] + q[1] + q[5] + 2u) >> 2,
                         B = (p[2] + p[6] + q[2] + q[6] + 2u) >> 2;
                row[x] = (R << 16) | (G << 8) | B;
            }
            continue;
        }
        for (int x = 0; x < r->W; x++) {
            unsigned acc[3] = {0, 0, 0};
            for (int a = 0; a < ss; a++) {
                const unsigned char *p = r->rb + ((size_t)(gy0 + a) * r->RW + (size_t)x * ss) * 4;
                for (int b = 0; b < ss; b++, p += 4) { acc[0] += p[0]; acc[1] += p[1]; acc[2] += p[2]; }
            }
            unsigned R = (acc[0] + n2 / 2) / n2, G = (acc[1] + n2 / 2) / n2, B = (acc[2] + n2 / 2) / n2;
            row[x] = (R << 16) | (G << 8) | B;
        }
    }
    cairo_surface_mark_dirty(r->img);

    /* annotations */
    cairo_t *cr = cairo_create(r->img);
    cairo_font_options_t *fo = cairo_font_options_create();
    cairo_font_options_set_hint_metrics(fo, CAIRO_HINT_METRICS_OFF);
    cairo_font_options_set_hint_style(fo, CAIRO_HINT_STYLE_NONE);
    cairo_set_font_options(cr, fo);
    cairo_font_options_destroy(fo);
    cairo_set_source_rgb(cr, 0.08, 0.08, 0.1);
    if (title && title[0]) cairo_text(cr, 12, 20, title, 14, 1, 0);
    for (int j = 0; j < ns; j++) {
        char lab[64];
        snprintf(lab, sizeof lab, "Stage %s", roman(j));
        double cx = (j + 0.5) * r->W / (double)ns;
        cairo_set_source_rgb(cr, 0.25, 0.25, 0.3);
        cairo_text(cr, cx, TOP_BAND + 14, lab, 11.5, 1, 0.5);
        if (j > 0) {
            cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
            cairo_set_line_width(cr, 1.0);
            cairo_move_to(cr, j * r->W / (double)ns + 0.5, TOP_BAND + 4);
            cairo_line_to(cr, j * r->W / (double)ns + 0.5, r->H - BOTTOM_BAND + 4);
            cairo_stroke(cr);
        }
    }
    /* legend (left, two lines) and colour bar (right) */
    double ly1 = r->H - 26, ly2 = r->H - 11;
    cairo_set_source_rgb(cr, 0.40, 0.40, 0.44);
    cairo_set_line_width(cr, 1.0);
    double dsh[2] = {3, 3};
    cairo_set_dash(cr, dsh, 2, 0);
    cairo_move_to(cr, 12, ly1 - 4); cairo_line_to(cr, 36, ly1 - 4);
    cairo_stroke(cr);
    cairo_set_dash(cr, NULL, 0, 0);
    {
        double rgb[3];
        gq_plot_colormap(GQ_CMAP_DISPLACEMENT, 0.8, rgb);
        cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
        cairo_set_line_width(cr, 4.0);
        cairo_move_to(cr, 12, ly2 - 4); cairo_line_to(cr, 36, ly2 - 4);
        cairo_stroke(cr);
    }
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.18);
    cairo_text(cr, 42, ly1, "undeformed", 9.5, 0, 0);
    char leg[200];
    if (auto_scale)
        snprintf(leg, sizeof leg, "deformed (largest displacement = 12 %% of r_c)");
    else
        snprintf(leg, sizeof leg, "deformed, magnified %.3g\u00d7", scale);
    cairo_text(cr, 42, ly2, leg, 9.5, 0, 0);
    double bw = 150, bh = 9, bx = r->W - bw - 30, by = r->H - 30;
    for (int i = 0; i < 60; i++) {
        double rgb[3];
        gq_plot_colormap(GQ_CMAP_DISPLACEMENT, (i + 0.5) / 60.0, rgb);
        cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
        cairo_rectangle(cr, bx + i * bw / 60.0, by, bw / 60.0 + 0.4, bh);
        cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_line_width(cr, 0.6);
    cairo_rectangle(cr, bx, by, bw, bh);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.18);
    cairo_text(cr, bx, by + bh + 11, "0", 9, 0, 0.5);
    cairo_text(cr, bx + 0.5 * bw, by + bh + 11, "0.5", 9, 0, 0.5);
    cairo_text(cr, bx + bw, by + bh + 11, "1", 9, 0, 0.5);
    cairo_text(cr, bx + 0.5 * bw, by - 4, "displacement |q| / max |q|", 9.0, 0, 0.5);
    cairo_destroy(cr);
    cairo_surface_flush(r->img);
    return GQ_OK;
}

const unsigned char *gq_ms3d_pixels(const gq_ms3d *r, int *width, int *height, int *stride)
{
    if (!r) return NULL;
    if (width) *width = r->W;
    if (height) *height = r->H;
    if (stride) *stride = cairo_image_surface_get_stride(r->img);
    return cairo_image_surface_get_data(r->img);
}

double gq_ms3d_scale(const gq_ms3d *r)
{
    return r ? r->scale : 0.0;
}

int gq_ms3d_project(const gq_ms3d *r, int stage, double x_m, double y_m, double *px, double *py)
{
    if (!r || stage < 0 || stage >= r->n_stages) return GQ_EINTERNAL;
    project(r, stage, x_m, y_m, r->vp[stage].T, px, py);
    return GQ_OK;
}

int gq_ms3d_write_png(const gq_ms3d *r, const char *png_path, gq_error *err)
{
    if (!r || !png_path) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_ms3d_write_png: bad arguments");
    cairo_surface_flush(r->img);
    return gq_png_write_rgb24(cairo_image_surface_get_data(r->img), cairo_image_surface_get_width(r->img),
                              cairo_image_surface_get_height(r->img), cairo_image_surface_get_stride(r->img),
                              png_path, err);
}
