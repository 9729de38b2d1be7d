/*
** bench_report.c -- speed of the figures and the PDF report on a synthetic
** case of the flagship's size (2 stages x 3 planets, 36 coordinates and
** modes, four mesh-stiffness curves, two frequency-over-mesh tables, sweep
** histories of 20000 samples, response spectra, load-sharing curves, a
** 36-frequency reference set and 6 mode-shape checks). Prints the wall
** time of each stage of rendering. Writes below a fresh folder in /tmp and
** removes it. Called by `gearqual bench` (src/cli/bench.c).
*/
#define _XOPEN_SOURCE 700   /* nftw */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <ftw.h>
#include <time.h>
#include <unistd.h>

#include <omp.h>

#include "gq_render.h"
#include "gq_report.h"
#include "gq_run.h"
#include "gq_core.h"


static void stage(gq_stage_case *s, double m, int zs, int zp, int zr)
{
    memset(s, 0, sizeof *s);
    s->n_planets = 3;
    for (int i = 0; i < 3; i++) s->psi_rad[i] = 2 * GQ_PI * i / 3;
    double ca = cos(20.0 * GQ_PI / 180.0);
    s->r_s_m = 0.5 * m * zs * ca;
    s->r_p_m = 0.5 * m * zp * ca;
    s->r_r_m = 0.5 * m * zr * ca;
    s->r_c_m = 0.5 * m * (zs + zp);
    s->geom.present = 1;
    s->geom.module_m = m;
    s->geom.sun.z = zs;
    s->geom.planet.z = zp;
    s->geom.ring.z = zr;
}

static const char *const MEM[6] = {"s", "1", "2", "3", "r", "c"};

static void coord_name(int k, char *out, size_t n)
{
    int j = k / 18, b = (k % 18) / 3, d = k % 3, pl = b >= 1 && b <= 3;
    const char *dn = d == 2 ? "u" : pl ? (d == 0 ? "xi" : "eta") : (d == 0 ? "x" : "y");
    snprintf(out, n, "s%d.%s_%s", j + 1, dn, MEM[b]);
}

/* A curve of nrow rows: x = t, columns named by fmt (planet index). */
static int put_curve(gq_results *r, const char *key, const char *desc, int nrow, int nc,
                     const char *xname, const char *const *names, double (*f)(int row, int col),
                     gq_error *err)
{
    double *d = malloc((size_t)nrow * (nc + 1) * sizeof *d);
    const char **cols = calloc((size_t)nc + 1, sizeof *cols);
    if (!d || !cols) { free(d); free(cols); return GQ_ENOMEM; }
    cols[0] = xname;
    for (int c = 0; c < nc; c++) cols[c + 1] = names[c];
    for (int i = 0; i < nrow; i++) {
        d[i * (nc + 1)] = f(i, -1);
        for (int c = 0; c < nc; c++) d[i * (nc + 1) + 1 + c] = f(i, c);
    }
    int rc = gq_results_put(r, key, "-", desc, nrow, nc + 1, d, cols, NULL, err);
    free(d);
    free(cols);
    return rc;
}

static double f_stiff(int i, int c)
{
    if (c < 0) return i / 200.0;
    if (c == 0) return 20.0 + 0.1 * i;
    return (i < 120 ? 1.2e8 : 0.8e8) + 2e6 * sin(i * 0.03);
}
static double f_hist(int i, int c)
{
    double t = i * 130.0 / 20000.0;
    if (c < 0) return t;
    double env = 1e-4 * (1 + 5 * exp(-pow((t - 122) / 2.0, 2)));
    return ((c % 2) ? 1 : -1) * env * (1 + 0.1 * (c / 2));
}
static double f_psd(int i, int c)
{
    double f = 20.0 * pow(100.0, i / 1999.0);
    if (c < 0) return f;
    return 1e-12 * (1 + c) / (pow(1 - pow(f / 320.0, 2), 2) + 0.002);
}
static double f_ls(int i, int c)
{
    if (c < 0) return 360.0 * i / 360.0;
    return 1.0 + 0.02 * sin(0.05 * i + 2.1 * c);
}

static int build(gq_results *r, gq_checks *k, gq_error *err)
{
    int rc = GQ_OK;
    static const char *const kc[3] = {"mesh cycle fraction [-]", "roll angle [deg]", "k [N/m]"};
    for (int j = 1; j <= 2 && !rc; j++)
        for (int m = 0; m < 2 && !rc; m++) {
            char key[GQ_KEY_LEN];
            snprintf(key, sizeof key, "stiffness.s%d_%s_curve", j, m ? "ring" : "sun");
            double d[200 * 3];
            for (int i = 0; i < 200; i++) for (int c = 0; c < 3; c++) d[3 * i + c] = f_stiff(i, c - 1);
            rc = gq_results_put(r, key, "N/m", "mesh stiffness over one mesh cycle", 200, 3, d, kc, NULL, err);
        }
    double f[36], mu[36], ty[36], st[36];
    for (int q = 0; q < 36; q++) {
        f[q] = 94.0 * pow(3665.0 / 94.0, q / 35.0);
        mu[q] = 1; ty[q] = q % 4; st[q] = 1 + q % 2;
    }
    if (!rc) rc = gq_results_put_vector(r, "modal.frequencies_hz", "Hz", 36, f, err);
    if (!rc) rc = gq_results_put_vector(r, "modal.multiplicity", "-", 36, mu, err);
    if (!rc) rc = gq_results_put_vector(r, "modal.type", "-", 36, ty, err);
    if (!rc) rc = gq_results_put_vector(r, "modal.stage", "-", 36, st, err);
    char names[36][24];
    const char *np[36];
    for (int q = 0; q < 36; q++) { coord_name(q, names[q], sizeof names[q]); np[q] = names[q]; }
    double *phi = malloc(36 * 36 * sizeof *phi);
    if (!phi) return GQ_ENOMEM;
    for (int i = 0; i < 36; i++) for (int q = 0; q < 36; q++) phi[i * 36 + q] = sin(0.37 * (i + 1) * (q + 1));
    if (!rc) rc = gq_results_put(r, "modal.shapes_unit", "-", "mode shapes", 36, 36, phi, NULL, np, err);
    free(phi);
    double fm[32 * 37];
    const char *fmc[37];
    char fmn[37][16];
    for (int c = 0; c < 37; c++) { snprintf(fmn[c], 16, c ? "f%d [Hz]" : "mesh position [-]", c); fmc[c] = fmn[c]; }
    for (int i = 0; i < 32; i++)
        for (int c = 0; c < 37; c++) fm[i * 37 + c] = c ? f[c - 1] * (1 + 0.01 * sin(i * 0.4 + c)) : i / 32.0;
    for (int j = 1; j <= 2 && !rc; j++) {
        char key[GQ_KEY_LEN];
        snprintf(key, sizeof key, "modal.s%d_freq_vs_mesh_position", j);
        rc = gq_results_put(r, key, "Hz", "natural frequencies over one mesh cycle", 32, 37, fm, fmc, NULL, err);
    }
    static const char *const hn[12] = {"s1.xi_1 min [m]", "s1.xi_1 max [m]", "s1.xi_2 min [m]", "s1.xi_2 max [m]",
                                       "s1.xi_3 min [m]", "s1.xi_3 max [m]", "s1.eta_1 min [m]", "s1.eta_1 max [m]",
                                       "s1.eta_2 min [m]", "s1.eta_2 max [m]", "s1.eta_3 min [m]", "s1.eta_3 max [m]"};
    if (!rc) rc = put_curve(r, "sweep.history_s1", "sweep response envelope, stage 1", 20000, 12, "t [s]", hn, f_hist, err);
    if (!rc) rc = put_curve(r, "sweep.history_s2", "sweep response envelope, stage 2", 20000, 12, "t [s]", hn, f_hist, err);
    static const char *const pn[6] = {"s1.xi_1 [m^2/Hz]", "s1.xi_2 [m^2/Hz]", "s1.xi_3 [m^2/Hz]",
                                      "s1.eta_1 [m^2/Hz]", "s1.eta_2 [m^2/Hz]", "s1.eta_3 [m^2/Hz]"};
    if (!rc) rc = put_curve(r, "random.psd_s1", "response PSD, stage 1", 2000, 6, "f [Hz]", pn, f_psd, err);
    if (!rc) rc = put_curve(r, "random.psd_s2", "response PSD, stage 2", 2000, 6, "f [Hz]", pn, f_psd, err);
    static const char *const in[1] = {"W [g^2/Hz]"};
    if (!rc) rc = put_curve(r, "random.input_psd", "input PSD (eq. 23)", 2000, 1, "f [Hz]", in, f_psd, err);
    static const char *const ln[3] = {"Omega_1 [-]", "Omega_2 [-]", "Omega_3 [-]"};
    if (!rc) rc = put_curve(r, "loadshare_static.s1_omega", "static load sharing", 360, 3, "theta_c [deg]", ln, f_ls, err);
    if (!rc) rc = put_curve(r, "loadshare_static.s2_omega", "static load sharing", 360, 3, "theta_c [deg]", ln, f_ls, err);
    static const char *const bn[3] = {"b_1 [-]", "b_2 [-]", "b_3 [-]"};
    for (int j = 1; j <= 2 && !rc; j++)
        for (int m = 0; m < 2 && !rc; m++) {
            char key[GQ_KEY_LEN];
            snprintf(key, sizeof key, "loadshare_dynamic.s%d_%s_b", j, m ? "ring" : "sun");
            rc = put_curve(r, key, "dynamic load sharing per mesh cycle", 200, 3, "t [s]", bn, f_ls, err);
        }
    /* checks: table 2 and six shapes */
    k->cap = 64;
    k->c = calloc((size_t)k->cap, sizeof *k->c);
    if (!k->c) return GQ_ENOMEM;
    for (int q = 0; q < 36; q++) {
        gq_check *c = &k->c[k->n++];
        snprintf(c->id, sizeof c->id, "table2.f%02d", q + 1);
        snprintf(c->analysis, sizeof c->analysis, "modal");
        snprintf(c->kind, sizeof c->kind, "freqset");
        snprintf(c->quantity, sizeof c->quantity, "modal.frequencies_hz");
        snprintf(c->unit, sizeof c->unit, "Hz");
        snprintf(c->tol_desc, sizeof c->tol_desc, "rel 2 %%");
        snprintf(c->source, sizeof c->source, "Xiao et al. 2018, table 2");
        c->reference = f[q] * (1 + 0.015 * sin(q));
        c->computed = f[q];
        c->deviation = c->computed / c->reference - 1;
        c->tolerance = 0.02;
        c->verdict = fabs(c->deviation) <= 0.02 ? GQ_VERDICT_PASS : GQ_VERDICT_FAIL;
    }
    for (int q = 0; q < 6; q++) {
        gq_check *c = &k->c[k->n++];
        snprintf(c->id, sizeof c->id, "table4.shape%d", q + 1);
        snprintf(c->analysis, sizeof c->analysis, "modal");
        snprintf(c->kind, sizeof c->kind, "mac");
        snprintf(c->quantity, sizeof c->quantity, "modal.shapes_unit");
        snprintf(c->tol_desc, sizeof c->tol_desc, "MAC >= 0.9");
        snprintf(c->source, sizeof c->source, "Xiao et al. 2018, table 4");
        c->reference = NAN;
        c->computed = c->deviation = 0.95;
        c->verdict = GQ_VERDICT_PASS;
        c->n_mac_rows = 1;
        c->n_mac_modes = 36;
        for (int m = 0; m < 36; m++) c->mac_row[0][m] = m == q + 1 ? 0.95 : 0.02;
    }
    for (int i = 0; i < k->n; i++) {
        if (k->c[i].verdict == GQ_VERDICT_PASS) k->n_pass++;
        else k->n_fail++;
    }
    return rc;
}

static int rm_entry(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb; (void)flag; (void)ftw;
    return remove(path);
}

int gq_bench_report(FILE *out)
{
    gq_error err;
    gq_error_clear(&err);
    char dir[64] = "/tmp/gq_bench_report_XXXXXX";
    if (!mkdtemp(dir)) return GQ_EIO;
    gq_case *c = calloc(1, sizeof *c);
    gq_results *r = gq_results_alloc();
    gq_checks k;
    memset(&k, 0, sizeof k);
    int rc = c && r ? GQ_OK : GQ_ENOMEM;
    if (!rc) {
        snprintf(c->name, sizeof c->name, "bench");
        snprintf(c->title, sizeof c->title, "Synthetic flagship-sized case (benchmark)");
        snprintf(c->dir, sizeof c->dir, "%s", dir);
        c->n_stages = 2;
        stage(&c->stage[0], 0.5e-3, 18, 27, 72);
        stage(&c->stage[1], 0.8e-3, 20, 25, 70);
        double t0 = gq_wall_s();
        rc = build(r, &k, &err);
        if (!rc) fprintf(out, "report: synthetic results built in %.3f s\n", gq_wall_s() - t0);
    }
    gq_figures figs;
    memset(&figs, 0, sizeof figs);
    char fig_dir[128], pdf[128];
    snprintf(fig_dir, sizeof fig_dir, "%s/figures", dir);
    snprintf(pdf, sizeof pdf, "%s/report.pdf", dir);
    if (!rc) {
        double t0 = gq_wall_s();
        rc = gq_render_figures(fig_dir, c, NULL, r, &k, &figs, &err);
        double t1 = gq_wall_s();
        int nplot = 0, nmode = 0;
        for (int i = 0; i < figs.n; i++) {
            if (figs.f[i].kind == GQ_FIG_MODESHAPE) nmode++;
            else nplot++;
        }
        if (!rc) {
            fprintf(out, "report: figures total            %7.3f s wall (%d figures, up to %d threads)\n", t1 - t0, figs.n,
                    omp_get_max_threads());
            fprintf(out, "report:   plots (PNG+PDF+CSV)    %7.3f s  (%d, %.1f ms each; summed over the threads)\n",
                    figs.time_plots_s, nplot, nplot ? 1e3 * figs.time_plots_s / nplot : 0.0);
            fprintf(out, "report:   3-D mode shapes        %7.3f s  (%d, %.1f ms each, 800x420 px, 2x2 supersampled)\n",
                    figs.time_modes_s, nmode, nmode ? 1e3 * figs.time_modes_s / nmode : 0.0);
        }
    }
    if (!rc) {
        gq_run_info info;
        memset(&info, 0, sizeof info);
        snprintf(info.version, sizeof info.version, "%s", GQ_VERSION);
        snprintf(info.git_commit, sizeof info.git_commit, "bench");
        snprintf(info.date_utc, sizeof info.date_utc, "bench");
        double t0 = gq_wall_s();
        rc = gq_report_write(pdf, "templates", c, NULL, r, &k, &info, &figs, &err);
        double t1 = gq_wall_s();
        gq_report_times tm;
        gq_report_last_times(&tm);
        struct stat sb;
        long size = stat(pdf, &sb) == 0 ? (long)sb.st_size : -1;
        if (!rc) {
            fprintf(out, "report: PDF total                %7.3f s wall (%d pages, %.2f MB)\n", t1 - t0, tm.n_pages,
                    size / 1048576.0);
            fprintf(out, "report:   template fill          %7.3f s\n", tm.template_s);
            fprintf(out, "report:   layout and drawing     %7.3f s\n", tm.layout_s);
            fprintf(out, "report:   save (compress, embed) %7.3f s\n", tm.save_s);
        }
    }
    if (rc) {
        char b[1400];
        fprintf(out, "report: bench failed: %s\n", gq_error_format(&err, b, sizeof b));
    }
    gq_figures_free_contents(&figs);
    if (nftw(dir, rm_entry, 16, FTW_DEPTH | FTW_PHYS) != 0) fprintf(out, "report: could not remove %s\n", dir);
    free(k.c);
    gq_results_free(r);
    free(c);
    return rc;
}
