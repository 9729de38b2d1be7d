/*
** test_transport.c -- unit tests of the transport-response solvers (helper H4):
** the ARKODE wrapper (gq_ode.h), the LTI fast path, the FRF, Welch and PSD
** synthesis (gq_solvers.h), the damping matrix, and the sweep and random
** analyses on small hand-made systems. Expected values are closed forms
** (harmonic oscillator, steady-state base excitation, Miles' equation) with a
** tolerance per quantity.
*/
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_analysis.h"
#include "gq_case.h"
#include "gq_ini.h"
#include "gq_model.h"
#include "gq_ode.h"
#include "gq_results.h"
#include "gq_solvers.h"
#include "gq_sweep.h"

static gq_damping modal_damping(double zeta)
{
    gq_damping d;
    memset(&d, 0, sizeof d);
    d.modal_zeta = zeta;
    d.model = 0;
    return d;
}

/* ---- gq_ode: y'' = -w^2 y ---------------------------------------------- */

typedef struct { double w2; int calls; } osc_user;

static int osc_rhs(double t, const double *y, double *ydot, void *user)
{
    (void)t;
    osc_user *u = user;
    u->calls++;
    ydot[0] = y[1];
    ydot[1] = -u->w2 * y[0];
    return 0;
}

static int fail_rhs(double t, const double *y, double *ydot, void *user)
{
    (void)y; (void)user;
    ydot[0] = ydot[1] = 0.0;
    return t > 0.5 ? -1 : 0;
}

START_TEST(test_ode_harmonic)
{
    /* y(0) = 1, y'(0) = 0: y = cos(w t), y' = -w sin(w t); w = 2 pi 3 rad/s. */
    const double w = 2.0 * GQ_PI * 3.0;
    osc_user u = { w * w, 0 };
    gq_error err;
    gq_error_clear(&err);
    gq_ode *o = gq_ode_alloc(2, osc_rhs, &u, 1e-9, 1e-12, &err);
    ck_assert_ptr_nonnull(o);
    double y0[2] = { 1.0, 0.0 }, y[2];
    ck_assert_int_eq(gq_ode_reset(o, 0.0, y0, &err), GQ_OK);
    double maxerr = 0.0;
    for (int k = 1; k <= 200; k++) {
        double t = 0.01 * k;
        ck_assert_int_eq(gq_ode_advance(o, t, y, &err), GQ_OK);
        double e0 = fabs(y[0] - cos(w * t));
        double e1 = fabs(y[1] + w * sin(w * t)) / w;
        if (e0 > maxerr) maxerr = e0;
        if (e1 > maxerr) maxerr = e1;
    }
    /* 6 periods at rtol 1e-9: global error well below 1e-6 of the amplitude. */
    ck_assert_double_lt(maxerr, 1e-6);
    long nrhs = gq_ode_num_rhs(o), nst = gq_ode_num_steps(o);
    ck_assert_int_gt(nst, 10);
    /* Dormand-Prince 5(4) with FSAL: about 6 evaluations per step, never 13 (a 7(8) table). */
    ck_assert_int_le(nrhs, 7 * nst + 20);
    ck_assert_int_ge(nrhs, 6 * nst);
    ck_assert_int_eq(nrhs, u.calls);

    /* Reset keeps the counters and restarts from the new state: y = sin(w t)/w shifted. */
    double y1[2] = { 0.0, 1.0 };
    ck_assert_int_eq(gq_ode_reset(o, 10.0, y1, &err), GQ_OK);
    ck_assert_int_eq(gq_ode_advance(o, 10.25, y, &err), GQ_OK);
    ck_assert_double_eq_tol(y[0], sin(w * 0.25) / w, 1e-8);
    ck_assert_int_ge(gq_ode_num_rhs(o), nrhs);

    /* Stop time: the right-hand side is never evaluated beyond it. */
    ck_assert_int_eq(gq_ode_set_stop_time(o, 10.3, &err), GQ_OK);
    ck_assert_int_eq(gq_ode_advance(o, 10.3, y, &err), GQ_OK);
    ck_assert_double_eq_tol(y[0], sin(w * 0.3) / w, 1e-8);
    gq_ode_free(o);
    gq_ode_free(NULL);
}
END_TEST

START_TEST(test_ode_errors)
{
    gq_error err;
    gq_error_clear(&err);
    ck_assert_ptr_null(gq_ode_alloc(0, osc_rhs, NULL, 1e-6, 1e-9, &err));
    ck_assert_int_eq(err.code, GQ_EINPUT);
    ck_assert_ptr_null(gq_ode_alloc(2, osc_rhs, NULL, -1.0, 1e-9, &err));

    gq_ode *o = gq_ode_alloc(2, fail_rhs, NULL, 1e-6, 1e-9, &err);
    ck_assert_ptr_nonnull(o);
    double y0[2] = { 1.0, 0.0 }, y[2];
    ck_assert_int_eq(gq_ode_reset(o, 0.0, y0, &err), GQ_OK);
    ck_assert_int_eq(gq_ode_set_stop_time(o, 0.4, &err), GQ_OK);
    ck_assert_int_eq(gq_ode_advance(o, 0.4, y, &err), GQ_OK);
    ck_assert_double_eq_tol(y[0], 1.0, 1e-12);
    gq_error_clear(&err);
    ck_assert_int_eq(gq_ode_advance(o, 1.0, y, &err), GQ_ESOLVER);
    ck_assert_ptr_nonnull(strstr(err.msg, "ERKStepEvolve"));
    gq_ode_free(o);
}
END_TEST

/* ---- LTI fast path -------------------------------------------------------- */

/* SDOF under harmonic base acceleration a = A sin(W t), started on the exact
** steady state x = Im(X e^{iWt}), X = -A / (wn^2 - W^2 + 2 i zeta wn W):
** the recursion must stay on it (closed form, 0.1 % required, far better
** expected). */
static double sdof_steady_err(int hermite, double spc)
{
    const double m = 2.0, k = m * pow(2.0 * GQ_PI * 50.0, 2), zeta = 0.05;
    const double wn = sqrt(k / m), W = 2.0 * GQ_PI * 37.0, A = 9.81;
    double complex X = -A / (wn * wn - W * W + 2.0 * I * zeta * wn * W);
    gq_damping d = modal_damping(zeta);
    double r = 1.0;
    gq_error err;
    gq_error_clear(&err);
    gq_lti *s = gq_lti_alloc(1, &m, &k, &d, &r, &err);
    ck_assert_ptr_nonnull(s);
    ck_assert_double_eq_tol(s->w_rad_s[0], wn, 1e-9 * wn);
    ck_assert_double_eq_tol(s->gamma[0] * s->gamma[0], m, 1e-12 * m);
    double h = 2.0 * GQ_PI / W / spc;
    int ns = (int)(20 * spc);
    double *a = malloc((ns + 1) * sizeof *a), *da = malloc((ns + 1) * sizeof *da);
    double *x = malloc(ns * sizeof *x), *v = malloc(ns * sizeof *v);
    for (int i = 0; i <= ns; i++) {
        a[i] = A * sin(W * h * i);
        da[i] = A * W * cos(W * h * i);
    }
    double x0 = cimag(X), v0 = cimag(I * W * X);
    ck_assert_int_eq(gq_lti_set_step(s, h, &err), GQ_OK);
    ck_assert_int_eq(gq_lti_reset(s, &x0, &v0, &err), GQ_OK);
    ck_assert_int_eq(gq_lti_run(s, ns, a, hermite ? da : NULL, x, v, &err), GQ_OK);
    double emax = 0.0, amp = cabs(X);
    for (int i = 0; i < ns; i++) {
        double t = h * (i + 1);
        double e = fabs(x[i] - cimag(X * cexp(I * W * t))) / amp;
        if (e > emax) emax = e;
    }
    free(a); free(da); free(x); free(v);
    gq_lti_free(s);
    return emax;
}

START_TEST(test_lti_sdof_harmonic)
{
    /* cubic Hermite load, 16 samples per cycle: error O((W h)^4) */
    double e16 = sdof_steady_err(1, 16.0);
    ck_assert_double_lt(e16, 1e-3);
    ck_assert_double_lt(e16, 2e-4);
    /* and it converges at fourth order */
    double e32 = sdof_steady_err(1, 32.0);
    ck_assert_double_lt(e32, e16 / 10.0);
    /* linear load: second order, 100 samples per cycle for 0.1 % */
    double el = sdof_steady_err(0, 100.0);
    ck_assert_double_lt(el, 1e-3);
}
END_TEST

/* The packed mode-to-physical product of gq_lti_run against the plain sum
** phi q over every mode, on two uncoupled chains of 7 and 6 masses whose
** coordinates alternate (13 DOF: a whole granule of 8 rows and a partial
** one; each mode moves one chain only, so phi has a zero block of
** eigensolver round-off, which the product drops). 203 steps (not a
** multiple of the 8 steps a pass shares) from a non-zero state. The
** outputs agree to rounding of the full sum; a selection of rows (9: a
** whole granule and one row, in another order) gives the same bits for each
** row as the full product. */
/* Two interleaved chains (i % 2) in K (n x n, column-major): springs
** k0 (1 + 0.3 i) between i and i + 2 and to the ground at each chain's
** first mass. */
static void two_chains(int n, double k0, double *K)
{
    for (int i = 0; i < n; i++) {
        double k = k0 * (1.0 + 0.3 * i);
        if (i < 2) K[i + n * i] += k;
        if (i + 2 < n) {
            K[i + n * i] += k;
            K[(i + 2) + n * (i + 2)] += k;
            K[i + n * (i + 2)] -= k;
            K[(i + 2) + n * i] -= k;
        }
    }
}

START_TEST(test_lti_product_dense)
{
    enum { N = 13, NS = 203 };
    double M[N * N] = { 0 }, K[N * N] = { 0 }, r[N], x0[N], v0[N];
    for (int i = 0; i < N; i++) {
        M[i + N * i] = 1.0 + 0.1 * i;
        r[i] = 1.0;
        x0[i] = 1e-4 * sin(1.0 + i);
        v0[i] = 1e-2 * cos(2.0 + 3.0 * i);
    }
    two_chains(N, 1e5, K);
    gq_damping d = modal_damping(0.02);
    gq_error err;
    gq_lti *s = gq_lti_alloc(N, M, K, &d, r, &err);
    ck_assert_ptr_nonnull(s);
    int nzero = 0;
    for (int e = 0; e < N * N; e++) nzero += fabs(s->phi[e]) < 1e-12;
    ck_assert_int_ge(nzero, 2 * 7 * 6); /* each mode is zero on the other chain */
    double a[NS + 1], da[NS + 1], h = 2e-4;
    for (int k = 0; k <= NS; k++) {
        a[k] = 9.81 * sin(300.0 * k * h);
        da[k] = 9.81 * 300.0 * cos(300.0 * k * h);
    }
    static double X[N * NS], V[N * NS], Xs[N * NS], Vs[N * NS];
    ck_assert_int_eq(gq_lti_set_step(s, h, &err), GQ_OK);
    ck_assert_int_eq(gq_lti_reset(s, x0, v0, &err), GQ_OK);
    ck_assert_int_eq(gq_lti_run(s, NS, a, da, X, V, &err), GQ_OK);
    double cmax[N] = { 0 }, worst = 0.0;
    for (int m = 0; m < N; m++)
        for (int i = 0; i < N; i++) cmax[m] = fmax(cmax[m], fabs(s->phi[i + N * m]));
    for (int k = 0; k < NS; k++) /* the modal states of the run: the chunk buffers (leading dimension npad) */
        for (int i = 0; i < N; i++) {
            double xr = 0.0, vr = 0.0, sx = 0.0, sv = 0.0;
            for (int m = 0; m < N; m++) {
                xr += s->phi[i + N * m] * s->Qb[m + (size_t)s->npad * k];
                vr += s->phi[i + N * m] * s->Qdb[m + (size_t)s->npad * k];
                sx += cmax[m] * fabs(s->Qb[m + (size_t)s->npad * k]);
                sv += cmax[m] * fabs(s->Qdb[m + (size_t)s->npad * k]);
            }
            ck_assert_double_gt(sx, 0.0);
            double ex = fabs(X[i + N * k] - xr) / sx, ev = fabs(V[i + N * k] - vr) / sv;
            worst = fmax(worst, fmax(ex, ev));
            ck_assert_msg(ex <= 1e-13 && ev <= 1e-13, "step %d row %d: x %.17g (plain %.17g), v %.17g (plain %.17g)", k,
                          i, X[i + N * k], xr, V[i + N * k], vr);
        }
    ck_assert_double_gt(fabs(X[3 + N * (NS - 1)]), 0.0);
    /* grouped by modes (two patterns: 7 + 6 rows, 13 mode columns against 26
    ** for consecutive granules): a permutation, and the same bits per row */
    static double Xg[N * NS], Vg[N * NS];
    ck_assert_int_eq(gq_lti_reset(s, x0, v0, &err), GQ_OK);
    ck_assert_int_eq(gq_lti_run_grouped(s, NS, a, da, Xg, Vg, &err), GQ_OK);
    const int *rows = gq_lti_grouped_rows(s);
    int seen[N] = { 0 }, moved = 0;
    for (int r = 0; r < N; r++) {
        ck_assert(rows[r] >= 0 && rows[r] < N && !seen[rows[r]]);
        seen[rows[r]] = 1;
        moved |= rows[r] != r;
    }
    ck_assert(moved);
    for (int k = 0; k < NS; k++)
        for (int r = 0; r < N; r++) {
            ck_assert_double_eq(Xg[r + N * k], X[rows[r] + N * k]);
            ck_assert_double_eq(Vg[r + N * k], V[rows[r] + N * k]);
        }
    int idx[9] = { 12, 0, 5, 7, 1, 2, 3, 4, 6 };
    ck_assert_int_eq(gq_lti_select(s, 9, idx, &err), GQ_OK);
    ck_assert_int_eq(gq_lti_reset(s, x0, v0, &err), GQ_OK);
    ck_assert_int_eq(gq_lti_run(s, NS, a, da, Xs, Vs, &err), GQ_OK);
    for (int k = 0; k < NS; k++)
        for (int j = 0; j < 9; j++) {
            ck_assert_double_eq(Xs[j + 9 * k], X[idx[j] + N * k]);
            ck_assert_double_eq(Vs[j + 9 * k], V[idx[j] + N * k]);
        }
    gq_lti_free(s);
}
END_TEST

START_TEST(test_lti_rigid_and_stiff)
{
    /* 2 DOF: a free mass m1 (rigid mode) coupled to nothing and an SDOF, via
    ** diagonal M, K. Constant a: rigid x = -a t^2/2 exactly. */
    double M[4] = { 3.0, 0.0, 0.0, 1.0 }, K[4] = { 0.0, 0.0, 0.0, 4.0e6 };
    double r[2] = { 1.0, 1.0 };
    gq_damping d = modal_damping(0.02);
    gq_error err;
    gq_lti *s = gq_lti_alloc(2, M, K, &d, r, &err);
    ck_assert_ptr_nonnull(s);
    ck_assert_double_eq(s->w_rad_s[0], 0.0);
    /* big step relative to the stiff mode (w h = 200): still exact and stable */
    double h = 0.1, a[11], X[20];
    for (int i = 0; i <= 10; i++) a[i] = 2.0;
    ck_assert_int_eq(gq_lti_set_step(s, h, &err), GQ_OK);
    ck_assert_int_eq(gq_lti_run(s, 10, a, NULL, X, NULL, &err), GQ_OK);
    double t = 1.0;
    ck_assert_double_eq_tol(X[0 + 9 * 2], -0.5 * 2.0 * t * t, 1e-12);
    /* stiff SDOF settles at the static -a m / k */
    ck_assert_double_eq_tol(X[1 + 9 * 2], -2.0 * 1.0 / 4.0e6, 1e-12);
    gq_lti_free(s);
    gq_lti_free(NULL);
}
END_TEST

/* ---- damping, FRF, Miles, PSD, Welch --------------------------------------- */

/* 3-DOF chain fixed at one end: M diag, K tridiagonal. */
static void chain3(double *M, double *K)
{
    memset(M, 0, 9 * sizeof *M);
    memset(K, 0, 9 * sizeof *K);
    double m[3] = { 1.0, 2.0, 0.5 }, k[3] = { 4e5, 2e5, 1e5 };
    for (int i = 0; i < 3; i++) M[i + 3 * i] = m[i];
    K[0] = k[0] + k[1]; K[1] = K[3] = -k[1];
    K[4] = k[1] + k[2]; K[5] = K[7] = -k[2];
    K[8] = k[2];
}

START_TEST(test_damping_modal)
{
    double M[9], K[9], C[9];
    chain3(M, K);
    gq_damping d = modal_damping(0.03);
    gq_error err;
    ck_assert_int_eq(gq_damping_matrix(&d, 3, M, K, C, &err), GQ_OK);
    /* Phi^T C Phi = diag(2 zeta w): check through the modal model */
    double r[3] = { 1, 1, 1 };
    gq_lti *s = gq_lti_alloc(3, M, K, &d, r, &err);
    ck_assert_ptr_nonnull(s);
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            double v = 0.0;
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) v += s->phi[i + 3 * a] * C[i + 3 * j] * s->phi[j + 3 * b];
            double want = a == b ? 2.0 * 0.03 * s->w_rad_s[a] : 0.0;
            ck_assert_double_eq_tol(v, want, 1e-9 * s->w_rad_s[2]);
        }
    ck_assert_double_eq(C[1], C[3]);
    /* Rayleigh */
    d.model = 1; d.rayleigh_alpha = 2.0; d.rayleigh_beta = 1e-5;
    ck_assert_int_eq(gq_damping_matrix(&d, 3, M, K, C, &err), GQ_OK);
    ck_assert_double_eq_tol(C[0], 2.0 * M[0] + 1e-5 * K[0], 1e-9);
    ck_assert_double_eq_tol(gq_damping_mode_coef(&d, 100.0), 2.0 + 1e-5 * 1e4, 1e-12);
    d.rayleigh_alpha = -1.0;
    ck_assert_int_eq(gq_damping_matrix(&d, 3, M, K, C, &err), GQ_EINPUT);
    gq_lti_free(s);
}
END_TEST

START_TEST(test_frf_direct_modal_closed)
{
    /* SDOF: H = -1 / (wn^2 - w^2 + 2 i zeta wn w) */
    double m = 1.5, k = 1.5 * pow(2 * GQ_PI * 80.0, 2), r1 = 1.0, zeta = 0.02;
    gq_damping d = modal_damping(zeta);
    double c1;
    gq_error err;
    ck_assert_int_eq(gq_damping_matrix(&d, 1, &m, &k, &c1, &err), GQ_OK);
    double f[4] = { 10.0, 79.0, 80.0, 300.0 };
    double complex H[4];
    ck_assert_int_eq(gq_frf_direct(1, &m, &c1, &k, &r1, 4, f, H, &err), GQ_OK);
    double wn = 2 * GQ_PI * 80.0;
    for (int i = 0; i < 4; i++) {
        double w = 2 * GQ_PI * f[i];
        double complex want = -1.0 / (wn * wn - w * w + 2.0 * I * zeta * wn * w);
        ck_assert_double_lt(cabs(H[i] - want), 1e-10 * cabs(want));
    }
    /* 3 DOF: direct (zgesv with the modal C) equals modal superposition */
    double M[9], K[9], C[9], r[3] = { 1, 1, 1 };
    chain3(M, K);
    d.modal_zeta = 0.05;
    ck_assert_int_eq(gq_damping_matrix(&d, 3, M, K, C, &err), GQ_OK);
    gq_lti *s = gq_lti_alloc(3, M, K, &d, r, &err);
    double ff[50];
    double complex Hd[150], Hm[150];
    for (int i = 0; i < 50; i++) ff[i] = 5.0 + 10.0 * i;
    ck_assert_int_eq(gq_frf_direct(3, M, C, K, r, 50, ff, Hd, &err), GQ_OK);
    ck_assert_int_eq(gq_frf_modal(s, 50, ff, Hm, &err), GQ_OK);
    for (int i = 0; i < 150; i++) ck_assert_double_lt(cabs(Hd[i] - Hm[i]), 1e-9 * cabs(Hd[i]) + 1e-18);
    gq_lti_free(s);
}
END_TEST

START_TEST(test_miles)
{
    /* SDOF under a flat base-acceleration PSD W: relative displacement
    ** x_rms^2 = W g0^2 / (64 pi^3 zeta fn^3) (Miles); FRF integral on the
    ** resonance-refined grid must agree within 2 %. */
    const double fn = 150.0, zeta = 0.03, W = 0.04;
    double m = 1.0, k = pow(2 * GQ_PI * fn, 2), r1 = 1.0;
    gq_damping d = modal_damping(zeta);
    gq_error err;
    gq_lti *s = gq_lti_alloc(1, &m, &k, &d, &r1, &err);
    double *f = NULL;
    int nf = 0;
    double fz = fn, zz = zeta;
    ck_assert_int_eq(gq_frf_grid(1.0, 20000.0, 0.02, 1, &fz, &zz, 41, 0, NULL, &f, &nf, &err), GQ_OK);
    ck_assert_int_gt(nf, 100);
    double complex *H = malloc(nf * sizeof *H);
    double *S = malloc(nf * sizeof *S);
    ck_assert_int_eq(gq_frf_modal(s, nf, f, H, &err), GQ_OK);
    for (int i = 0; i < nf; i++) S[i] = creal(H[i] * conj(H[i])) * W * GQ_G0 * GQ_G0;
    double rms = sqrt(gq_trapz(nf, f, S));
    double miles = sqrt(W * GQ_G0 * GQ_G0 / (64.0 * pow(GQ_PI, 3) * zeta * pow(fn, 3)));
    ck_assert_double_lt(fabs(rms / miles - 1.0), 0.02);
    /* and the grid is fine enough for far better than 2 % */
    ck_assert_double_lt(fabs(rms / miles - 1.0), 0.003);
    free(f); free(H); free(S);
    gq_lti_free(s);
}
END_TEST

START_TEST(test_psd_eq23)
{
    /* eq. 23: 0.002 g^2/Hz at 20 Hz rising +6 dB/oct (3.98 = 10^0.6 per
    ** octave) to 200 Hz, 0.2 g^2/Hz to 2000 Hz: 13.1 + 360 g^2 = 19.3 g rms */
    double fb[3] = { 20.0, 200.0, 2000.0 }, lev[2] = { 0.002, 0.2 };
    double slope[2] = { 10.0 * log10(3.98), 0.0 };
    gq_psd p;
    gq_error err;
    ck_assert_int_eq(gq_psd_init(3, fb, 2, lev, slope, &p, "random.psd_g2_per_hz", &err), GQ_OK);
    ck_assert_double_eq_tol(gq_psd_eval(&p, 40.0), 0.002 * 3.98, 1e-12);
    ck_assert_double_eq_tol(gq_psd_eval(&p, 1000.0), 0.2, 1e-15);
    ck_assert_double_eq(gq_psd_eval(&p, 2001.0), 0.0);
    double i1 = gq_psd_integral(&p, 20.0, 200.0), tot = gq_psd_integral(&p, 0.0, 1e4);
    ck_assert_double_eq_tol(i1, 13.1, 0.05);
    ck_assert_double_eq_tol(sqrt(tot), 19.3, 0.05);
    /* breakpoint form, log-log interpolation */
    double lev3[3] = { 0.002, 0.2, 0.2 };
    ck_assert_int_eq(gq_psd_init(3, fb, 3, lev3, NULL, &p, NULL, &err), GQ_OK);
    ck_assert_double_eq_tol(p.b[0], 2.0, 1e-12);
    ck_assert_double_eq_tol(gq_psd_integral(&p, 20, 200), 0.002 * 20 / 3.0 * 999.0, 1e-9);
    /* bad input names the key */
    double bad[3] = { 20.0, 10.0, 2000.0 };
    ck_assert_int_eq(gq_psd_init(3, bad, 3, lev3, NULL, &p, "random.psd_f_hz", &err), GQ_EINPUT);
    ck_assert_str_eq(err.key, "random.psd_f_hz");
}
END_TEST

START_TEST(test_synth_welch)
{
    /* Flat 0.01 g^2/Hz over 100-1000 Hz, fs 4096 Hz, 2^17 samples (32 s):
    ** mean square equals the PSD integral within its statistical band, the
    ** derivative is the exact one, Welch recovers the level in the band. */
    double fb[2] = { 100.0, 1000.0 }, lev[2] = { 0.01, 0.01 };
    gq_psd p;
    gq_error err;
    ck_assert_int_eq(gq_psd_init(2, fb, 2, lev, NULL, &p, NULL, &err), GQ_OK);
    int N = 1 << 17;
    double fs = 4096.0;
    double *a = malloc(N * sizeof *a), *da = malloc(N * sizeof *da), *a2 = malloc(N * sizeof *a2);
    ck_assert_int_eq(gq_psd_synthesize(&p, fs, N, 42, a, da, &err), GQ_OK);
    ck_assert_int_eq(gq_psd_synthesize(&p, fs, N, 42, a2, NULL, &err), GQ_OK);
    ck_assert_int_eq(memcmp(a, a2, N * sizeof *a), 0); /* seeded */
    double ms = 0.0, m4 = 0.0;
    for (int i = 0; i < N; i++) ms += a[i] * a[i];
    ms /= N;
    for (int i = 0; i < N; i++) m4 += pow(a[i], 4);
    m4 /= N;
    double target = 9.0 * GQ_G0 * GQ_G0; /* 900 Hz * 0.01 g^2/Hz */
    /* relative sd of the mean square: 1/sqrt(B T), B = 900 Hz, T = 32 s */
    double band = 1.0 / sqrt(900.0 * N / fs);
    ck_assert_double_lt(fabs(ms / target - 1.0), 4.0 * band);
    ck_assert_double_lt(fabs(m4 / (ms * ms) - 3.0), 0.1); /* Gaussian kurtosis */
    /* derivative: central difference agrees to O((w h)^2) */
    double num = (a[101] - a[99]) * fs / 2.0;
    double scale = 2 * GQ_PI * 1000.0 * sqrt(target);
    ck_assert_double_lt(fabs(num - da[100]), 0.3 * scale);
    gq_welch *w = gq_welch_alloc(1024, &err);
    ck_assert_ptr_nonnull(w);
    double psd[513];
    int nav = 0;
    ck_assert_int_eq(gq_welch_run(w, a, N, fs, psd, &nav, &err), GQ_OK);
    ck_assert_int_eq(nav, 2 * (N / 1024) - 1);
    double tot = 0.0;
    for (int k = 0; k <= 512; k++) tot += psd[k] * fs / 1024.0;
    ck_assert_double_lt(fabs(tot / ms - 1.0), 0.01);
    /* mid-band level: 0.01 g^2/Hz within a few % (averaged 20 bins) */
    double lvl = 0.0;
    for (int k = 125; k < 175; k++) lvl += psd[k];
    lvl /= 50.0 * GQ_G0 * GQ_G0;
    ck_assert_double_lt(fabs(lvl / 0.01 - 1.0), 0.05);
    gq_welch_free(w);
    gq_welch_free(NULL);
    free(a); free(da); free(a2);
}
END_TEST

/* ---- sine sweep (eq. 21-22) ------------------------------------------------ */

START_TEST(test_sweep_profile_table7)
{
    /* decoded table 7: 5 Hz, 2 oct/min; limits 15, 45, 80, 100 Hz at
    ** 47.55, 95.10, 120, 129.66 s (notes.md) */
    gq_sweep_profile p;
    memset(&p, 0, sizeof p);
    p.phase = GQ_SWEEP_PHASE_PAPER;
    p.f_low_hz = 5.0;
    p.n_oct_per_min = 2.0;
    p.nseg = 4;
    double f[5] = { 5, 15, 45, 80, 100 }, lev[4] = { 0.228 / (GQ_PI * GQ_PI), 21 * GQ_G0, 30 * GQ_G0, 15 * GQ_G0 };
    int kind[4] = { GQ_SWEEP_DISPLACEMENT, GQ_SWEEP_ACCEL, GQ_SWEEP_ACCEL, GQ_SWEEP_ACCEL };
    memcpy(p.seg_f_hz, f, sizeof f);
    memcpy(p.seg_level, lev, sizeof lev);
    memcpy(p.seg_kind, kind, sizeof kind);
    gq_error err;
    ck_assert_int_eq(gq_sweep_profile_init(&p, &err), GQ_OK);
    ck_assert_double_eq_tol(p.seg_t_s[1], 47.55, 0.005);
    ck_assert_double_eq_tol(p.seg_t_s[2], 95.10, 0.005);
    ck_assert_double_eq_tol(p.seg_t_s[3], 120.0, 1e-9);
    ck_assert_double_eq_tol(p.t_end_s, 129.66, 0.005);
    /* eq. 22 first branch as printed, at t = 20 s */
    double t = 20.0, e = pow(2.0, t / 30.0), ph = 10.0 * GQ_PI * e * t, l2 = log(2.0);
    double want = 0.073 * cos(ph) * (l2 * l2 / 90.0 * e * t + 2.0 * l2 / 3.0 * e) -
                  0.228 * sin(ph) * pow(l2 / 3.0 * e * t + 10.0 * e, 2);
    double got = gq_sweep_accel(&p, t, NULL);
    /* 0.073 is the paper's rounding of 0.228/pi = 0.07258 */
    ck_assert_double_lt(fabs(got - want), 0.01 * 0.228 * pow(l2 / 3.0 * e * t + 10.0 * e, 2));
    /* branch 2 as printed: 21 g sin(10 pi 2^(t/30) t) */
    t = 60.0;
    ck_assert_double_eq_tol(gq_sweep_accel(&p, t, NULL),
                            21 * GQ_G0 * sin(10.0 * GQ_PI * pow(2.0, t / 30.0) * t), 1e-9);
    /* the printed phase ends near 400 Hz (notes.md); the true sweep at 100 Hz */
    ck_assert_double_eq_tol(gq_sweep_finst(&p, p.t_end_s), 100.0 * (1.0 + p.t_end_s * l2 / 30.0), 1e-6);
    p.phase = GQ_SWEEP_PHASE_EXPONENTIAL;
    ck_assert_double_eq_tol(gq_sweep_finst(&p, p.t_end_s), 100.0, 1e-6);
    /* da/dt is the derivative of a */
    double da, a1 = gq_sweep_accel(&p, 30.0 + 1e-6, NULL), a0 = gq_sweep_accel(&p, 30.0 - 1e-6, NULL);
    gq_sweep_accel(&p, 30.0, &da);
    ck_assert_double_lt(fabs((a1 - a0) / 2e-6 - da), 1e-5 * fabs(da) + 1e-3);
    /* bad input names the key */
    p.seg_f_hz[2] = 10.0;
    ck_assert_int_eq(gq_sweep_profile_init(&p, &err), GQ_EINPUT);
    ck_assert_str_eq(err.key, "sweep.seg_f_hz");
}
END_TEST

static void short_profile(gq_sweep_profile *p, int kind, double level, double f0, double f1)
{
    memset(p, 0, sizeof *p);
    p->phase = GQ_SWEEP_PHASE_EXPONENTIAL;
    p->f_low_hz = f0;
    p->n_oct_per_min = 60.0;
    p->nseg = 1;
    p->seg_f_hz[0] = f0;
    p->seg_f_hz[1] = f1;
    p->seg_kind[0] = kind;
    p->seg_level[0] = level;
}

static void run_both(const gq_sweep_profile *p, int n, const double *M, const double *K,
                     const double *r, double zeta, double spc, gq_sweep_out **ol,
                     gq_sweep_out **oa)
{
    gq_error err;
    gq_damping d = modal_damping(zeta);
    double *C = malloc(n * n * sizeof *C);
    ck_assert_int_eq(gq_damping_matrix(&d, n, M, K, C, &err), GQ_OK);
    gq_sweep_grid *g = NULL;
    ck_assert_int_eq(gq_sweep_grid_build(p, spc, &g, &err), GQ_OK);
    gq_lti *s = gq_lti_alloc(n, M, K, &d, r, &err);
    ck_assert_ptr_nonnull(s);
    *ol = gq_sweep_out_alloc(n, 50, p->t_end_s, &err);
    ck_assert_int_eq(gq_sweep_run_lti(p, g, s, *ol, &err), GQ_OK);
    ck_assert_int_eq((*ol)->nsteps, g->nsteps);
    if (oa) {
        gq_sweep_sys sys = { n, M, C, K, r, GQ_DIR_Y, 0, NULL, NULL, 1e-8, 1e-14 };
        *oa = gq_sweep_out_alloc(n, 50, p->t_end_s, &err);
        int rc = gq_sweep_run_arkode(p, g, &sys, *oa, &err);
        ck_assert_msg(rc == GQ_OK, "%s", err.msg);
        ck_assert_int_gt((*oa)->nrhs, 6 * (*oa)->nsteps - 1);
    }
    gq_lti_free(s);
    gq_sweep_grid_free(g);
    free(C);
}

START_TEST(test_sweep_sdof_quasistatic)
{
    /* fn = 1000 Hz well above the 20-80 Hz sweep: the response follows the
    ** steady state, peak = L / |wn^2 - W^2 + 2 i zeta wn W| at the end
    ** frequency (closed form; 0.1 % for both solvers). */
    double m = 1.0, k = pow(2 * GQ_PI * 1000.0, 2), r1 = 1.0, zeta = 0.02, L = 10.0;
    gq_sweep_profile p;
    short_profile(&p, GQ_SWEEP_ACCEL, L, 20.0, 80.0);
    gq_error err;
    ck_assert_int_eq(gq_sweep_profile_init(&p, &err), GQ_OK);
    gq_sweep_out *ol, *oa;
    run_both(&p, 1, &m, &k, &r1, zeta, 16.0, &ol, &oa);
    double wn = 2 * GQ_PI * 1000.0, W = 2 * GQ_PI * 80.0;
    double want = L / cabs(wn * wn - W * W + 2.0 * I * zeta * wn * W);
    ck_assert_double_lt(fabs(ol->peak_m[0] / want - 1.0), 1e-3);
    ck_assert_double_lt(fabs(oa->peak_m[0] / want - 1.0), 1e-3);
    ck_assert_double_gt(ol->peak_t_s[0], p.t_end_s - 0.02);
    /* the envelope of the last bin holds the peak; bins carry f_inst */
    ck_assert_double_eq_tol(ol->bin_f_hz[49], gq_sweep_finst(&p, ol->bin_t_s[49]), 1e-12);
    gq_sweep_out_free(ol);
    gq_sweep_out_free(oa);

    /* constant-displacement segment: a = (A sin phi)'', steady amplitude
    ** A W^2 / |...| grows with W, so compare at the frequency of the last
    ** crest, which lies within the last half cycle */
    double A = 1e-3;
    short_profile(&p, GQ_SWEEP_DISPLACEMENT, A, 20.0, 80.0);
    ck_assert_int_eq(gq_sweep_profile_init(&p, &err), GQ_OK);
    run_both(&p, 1, &m, &k, &r1, zeta, 16.0, &ol, NULL);
    ck_assert_double_gt(ol->peak_t_s[0], p.t_end_s - 0.5 / 80.0);
    W = 2 * GQ_PI * gq_sweep_finst(&p, ol->peak_t_s[0]);
    want = A * W * W / cabs(wn * wn - W * W + 2.0 * I * zeta * wn * W);
    ck_assert_double_lt(fabs(ol->peak_m[0] / want - 1.0), 1e-3);
    gq_sweep_out_free(ol);
}
END_TEST

START_TEST(test_sweep_lti_vs_arkode)
{
    /* 3-DOF chain swept through its resonances: the two solvers agree on
    ** every peak within 0.5 % (the requirement; far better expected). */
    double M[9], K[9], r[3] = { 1, 1, 1 };
    chain3(M, K);
    gq_sweep_profile p;
    short_profile(&p, GQ_SWEEP_ACCEL, GQ_G0, 10.0, 320.0);
    gq_error err;
    ck_assert_int_eq(gq_sweep_profile_init(&p, &err), GQ_OK);
    gq_sweep_out *ol, *oa, *of;
    run_both(&p, 3, M, K, r, 0.02, 16.0, &ol, &oa);
    run_both(&p, 3, M, K, r, 0.02, 64.0, &of, NULL);
    for (int i = 0; i < 3; i++) {
        ck_assert_double_gt(ol->peak_m[i], 0.0);
        ck_assert_double_lt(fabs(oa->peak_m[i] / ol->peak_m[i] - 1.0), 5e-3);
        ck_assert_double_lt(fabs(oa->peak_m[i] / ol->peak_m[i] - 1.0), 5e-4);
        ck_assert_double_lt(fabs(of->peak_m[i] / ol->peak_m[i] - 1.0), 5e-4);
    }
    gq_sweep_out_free(ol);
    gq_sweep_out_free(oa);
    gq_sweep_out_free(of);
}
END_TEST

/* The plain reduction the sweep's reduce() must equal: every sample, and the
** extremum of the cubic Hermite interpolant wherever v changes sign (the one
** root in (0, 1) of its derivative), into per-bin min/max and the peak. */
static void plain_note(int n, int nbins, double t_end, double *mn, double *mx, double *pk, double *pt, int i,
                       double t, double x)
{
    int b = (int)(t / t_end * nbins);
    b = b < 0 ? 0 : b >= nbins ? nbins - 1 : b;
    if (x < mn[i + b * n]) mn[i + b * n] = x;
    if (x > mx[i + b * n]) mx[i + b * n] = x;
    if (fabs(x) > pk[i]) { pk[i] = fabs(x); pt[i] = t; }
}

/* The sweep on two uncoupled chains whose coordinates alternate (the LTI
** product groups each chain's rows, gq_lti_run_grouped): peaks, their times,
** bins and block states of every coordinate are the bits of a run that
** outputs one chain alone (gq_lti_select: one mode pattern, no regrouping),
** and of the reduction's generic loops (13 coordinates: one vector of 8 and
** 5 one by one in the AVX-512 form). */
/* A 2 %-damped LTI system (M, K, r) and a short acceleration sweep from
** 10 Hz to f1_hz with its grid at 16 samples a cycle: the set-up of the
** reduction tests. */
static gq_lti *sweep_fixture(int n, const double *M, const double *K, const double *r, double f1_hz,
                             gq_sweep_profile *p, gq_sweep_grid **g)
{
    gq_error err;
    short_profile(p, GQ_SWEEP_ACCEL, GQ_G0, 10.0, f1_hz);
    ck_assert_int_eq(gq_sweep_profile_init(p, &err), GQ_OK);
    gq_damping d = modal_damping(0.02);
    *g = NULL;
    ck_assert_int_eq(gq_sweep_grid_build(p, 16.0, g, &err), GQ_OK);
    gq_lti *s = gq_lti_alloc(n, M, K, &d, r, &err);
    ck_assert_ptr_nonnull(s);
    return s;
}

START_TEST(test_sweep_lti_grouped_rows)
{
    enum { N = 13, NB = 30 };
    double M[N * N] = { 0 }, K[N * N] = { 0 }, r[N];
    for (int i = 0; i < N; i++) {
        M[i + N * i] = 1.0 + 0.1 * i;
        r[i] = 1.0;
    }
    two_chains(N, 4e5, K);
    gq_sweep_profile p;
    gq_sweep_grid *g = NULL;
    gq_error err;
    gq_lti *s = sweep_fixture(N, M, K, r, 200.0, &p, &g);
    const int *rows = gq_lti_grouped_rows(s);
    int moved = 0;
    for (int q = 0; q < N; q++) moved |= rows[q] != q;
    ck_assert(moved); /* the product runs in another order than the coordinates' */
    gq_sweep_out *o = gq_sweep_out_alloc(N, NB, p.t_end_s, &err), *oc = gq_sweep_out_alloc(7, NB, p.t_end_s, &err);
    ck_assert_int_eq(gq_sweep_out_keep_blocks(o, g->nblocks, &err), GQ_OK);
    ck_assert_int_eq(gq_sweep_run_lti(&p, g, s, o, &err), GQ_OK);
    /* the reduction's AVX-512 form (where the CPU has it) and its generic loops: the same bits */
    gq_sweep_out *og = gq_sweep_out_alloc(N, NB, p.t_end_s, &err);
    gq_sweep_generic_reduce = 1;
    ck_assert_int_eq(gq_sweep_run_lti(&p, g, s, og, &err), GQ_OK);
    gq_sweep_generic_reduce = 0;
    for (int q = 0; q < N; q++) {
        ck_assert_double_eq(o->peak_m[q], og->peak_m[q]);
        ck_assert_double_eq(o->peak_t_s[q], og->peak_t_s[q]);
        for (int b = 0; b < NB; b++) {
            ck_assert_double_eq(o->bin_min[q + b * N], og->bin_min[q + b * N]);
            ck_assert_double_eq(o->bin_max[q + b * N], og->bin_max[q + b * N]);
        }
    }
    gq_sweep_out_free(og);
    int idx[7] = { 0, 2, 4, 6, 8, 10, 12 }; /* chain 0 */
    ck_assert_int_eq(gq_lti_select(s, 7, idx, &err), GQ_OK);
    ck_assert_int_eq(gq_sweep_run_lti(&p, g, s, oc, &err), GQ_OK);
    for (int j = 0; j < 7; j++) {
        int q = idx[j];
        ck_assert_double_gt(o->peak_m[q], 0.0);
        ck_assert_double_eq(o->peak_m[q], oc->peak_m[j]);
        ck_assert_double_eq(o->peak_t_s[q], oc->peak_t_s[j]);
        ck_assert_double_eq(o->xl[q], oc->xl[j]);
        ck_assert_double_eq(o->vl[q], oc->vl[j]);
        for (int b = 0; b < NB; b++) {
            ck_assert_double_eq(o->bin_min[q + b * N], oc->bin_min[j + b * 7]);
            ck_assert_double_eq(o->bin_max[q + b * N], oc->bin_max[j + b * 7]);
        }
    }
    /* block states in coordinate order: the last sample of gq_lti_run (every
    ** row, consecutive granules) before each block, the load as the sweep's */
    ck_assert_int_eq(gq_lti_select(s, 0, NULL, &err), GQ_OK);
    ck_assert_int_eq(gq_lti_reset(s, NULL, NULL, &err), GQ_OK);
    ck_assert_int_gt(g->nblocks, 2);
    for (int ib = 0; ib + 1 < g->nblocks; ib++) {
        const gq_sweep_block *b = &g->b[ib];
        int ns = b->nsteps;
        double *a = malloc((size_t)(ns + 1) * sizeof *a), *da = malloc((size_t)(ns + 1) * sizeof *da),
               *t = malloc((size_t)(ns + 1) * sizeof *t);
        double *X = malloc((size_t)N * ns * sizeof *X), *V = malloc((size_t)N * ns * sizeof *V);
        for (int k = 0; k <= ns; k++) t[k] = k == ns ? b->t1_s : b->t0_s + k * b->h_s;
        for (int k = 0; k <= ns; k += 64) gq_sweep_accel_seg_batch(&p, b->seg, ns + 1 - k < 64 ? ns + 1 - k : 64, t + k, a + k, da + k);
        ck_assert_int_eq(gq_lti_set_step(s, b->h_s, &err), GQ_OK);
        ck_assert_int_eq(gq_lti_run(s, ns, a, da, X, V, &err), GQ_OK);
        for (int q = 0; q < N; q++) {
            ck_assert_double_eq(o->blk_x[(size_t)(ib + 1) * N + q], X[(size_t)(ns - 1) * N + q]);
            ck_assert_double_eq(o->blk_v[(size_t)(ib + 1) * N + q], V[(size_t)(ns - 1) * N + q]);
        }
        free(a); free(da); free(t); free(X); free(V);
    }
    gq_sweep_out_free(o);
    gq_sweep_out_free(oc);
    gq_lti_free(s);
    gq_sweep_grid_free(g);
}
END_TEST

START_TEST(test_sweep_reduction_plain)
{
    /* The 3-DOF chain through its resonances: gq_sweep_run_lti's pruned,
    ** vectorised reduction gives the peaks, peak times and bins of the plain
    ** loop above on the same LTI samples; an output selection
    ** (gq_lti_select) gives the same peaks for the coordinates it keeps. */
    enum { N = 3, NB = 40 };
    double M[9], K[9], r[N] = { 1, 1, 1 };
    chain3(M, K);
    gq_sweep_profile p;
    gq_sweep_grid *g = NULL;
    gq_error err;
    gq_lti *s = sweep_fixture(N, M, K, r, 320.0, &p, &g);
    gq_sweep_out *o = gq_sweep_out_alloc(N, NB, p.t_end_s, &err);
    ck_assert_int_eq(gq_sweep_run_lti(&p, g, s, o, &err), GQ_OK);
    /* the plain loop */
    double mn[N * NB], mx[N * NB], pk[N] = { 0 }, pt[N] = { 0 }, xl[N] = { 0 }, vl[N] = { 0 }, tl = 0.0;
    for (int e = 0; e < N * NB; e++) { mn[e] = HUGE_VAL; mx[e] = -HUGE_VAL; }
    for (int i = 0; i < N; i++) plain_note(N, NB, p.t_end_s, mn, mx, pk, pt, i, 0.0, 0.0);
    ck_assert_int_eq(gq_lti_reset(s, NULL, NULL, &err), GQ_OK);
    long nref = 0, nrefined = 0;
    for (int ib = 0; ib < g->nblocks; ib++) {
        const gq_sweep_block *b = &g->b[ib];
        int ns = b->nsteps;
        double *a = malloc((size_t)(ns + 1) * sizeof *a), *da = malloc((size_t)(ns + 1) * sizeof *da);
        double *X = malloc((size_t)N * ns * sizeof *X), *V = malloc((size_t)N * ns * sizeof *V);
        for (int k = 0; k <= ns; k++)
            a[k] = gq_sweep_accel_seg(&p, b->seg, k == ns ? b->t1_s : b->t0_s + k * b->h_s, &da[k]);
        ck_assert_int_eq(gq_lti_set_step(s, b->h_s, &err), GQ_OK);
        ck_assert_int_eq(gq_lti_run(s, ns, a, da, X, V, &err), GQ_OK);
        for (int k = 0; k < ns; k++) {
            double t = k == ns - 1 ? b->t1_s : b->t0_s + (k + 1) * b->h_s, h = t - tl;
            for (int i = 0; i < N; i++) {
                double x0 = xl[i], v0 = vl[i], x1 = X[k * N + i], v1 = V[k * N + i];
                if (v0 * v1 < 0.0) { /* p'(s) = 0: A s^2 + B s + C, one root in (0, 1) */
                    double A = 6 * x0 + 3 * h * v0 - 6 * x1 + 3 * h * v1, B = -6 * x0 - 4 * h * v0 + 6 * x1 - 2 * h * v1,
                           C = h * v0, sr = -1.0;
                    if (fabs(A) < 1e-14 * (fabs(B) + fabs(C))) sr = -C / B;
                    else {
                        double dsc = sqrt(fmax(B * B - 4 * A * C, 0.0));
                        double r1 = (-B + dsc) / (2 * A), r2 = (-B - dsc) / (2 * A);
                        sr = (r1 > 0 && r1 < 1) ? r1 : r2;
                    }
                    if (sr > 0.0 && sr < 1.0) {
                        double s2 = sr * sr, s3 = s2 * sr;
                        double xe = (2 * s3 - 3 * s2 + 1) * x0 + (s3 - 2 * s2 + sr) * h * v0 + (-2 * s3 + 3 * s2) * x1 +
                                    (s3 - s2) * h * v1;
                        plain_note(N, NB, p.t_end_s, mn, mx, pk, pt, i, tl + sr * h, xe);
                        nrefined++;
                    }
                }
                plain_note(N, NB, p.t_end_s, mn, mx, pk, pt, i, t, x1);
                xl[i] = x1;
                vl[i] = v1;
            }
            tl = t;
            nref++;
        }
        free(a); free(da); free(X); free(V);
    }
    ck_assert_int_eq(o->nsamples, nref);
    ck_assert_int_gt(nrefined, 100); /* the sweep refines many sign changes */
    for (int i = 0; i < N; i++) {
        ck_assert_double_gt(pk[i], 0.0);
        ck_assert_double_le(fabs(o->peak_m[i] - pk[i]), 1e-12 * pk[i]);
        ck_assert_double_le(fabs(o->peak_t_s[i] - pt[i]), 1e-9 * p.t_end_s);
        for (int bb = 0; bb < NB; bb++) {
            ck_assert_double_le(fabs(o->bin_min[i + bb * N] - mn[i + bb * N]), 1e-12 * pk[i]);
            ck_assert_double_le(fabs(o->bin_max[i + bb * N] - mx[i + bb * N]), 1e-12 * pk[i]);
        }
    }
    /* selection: coordinates 2 and 0 */
    int idx[2] = { 2, 0 };
    gq_sweep_out *os = gq_sweep_out_alloc(2, NB, p.t_end_s, &err);
    ck_assert_int_eq(gq_lti_select(s, 2, idx, &err), GQ_OK);
    ck_assert_int_eq(gq_sweep_run_lti(&p, g, s, os, &err), GQ_OK);
    for (int k = 0; k < 2; k++) {
        ck_assert_double_le(fabs(os->peak_m[k] - o->peak_m[idx[k]]), 1e-13 * o->peak_m[idx[k]]);
        ck_assert_double_eq(os->peak_t_s[k], o->peak_t_s[idx[k]]);
    }
    /* a selection cannot keep block states (they are whole states) */
    ck_assert_int_eq(gq_sweep_out_keep_blocks(os, g->nblocks, &err), GQ_OK);
    ck_assert_int_eq(gq_sweep_run_lti(&p, g, s, os, &err), GQ_EINTERNAL);
    gq_sweep_out_free(os);
    gq_sweep_out_free(o);
    gq_lti_free(s);
    gq_sweep_grid_free(g);
}
END_TEST

START_TEST(test_sweep_windows)
{
    /* The windowed cross-check on the 3-DOF chain: both solvers restart from
    ** the LTI path's block-start states. The LTI side over the windows
    ** reproduces the full run's samples (peaks inside the windows and bins
    ** the windows cover wholly, to rounding); ARKODE agrees on the windowed
    ** peaks as it does on the full sweep; it integrates only the windows. */
    double M[9], K[9], C[9], r[3] = { 1, 1, 1 };
    chain3(M, K);
    gq_sweep_profile p;
    short_profile(&p, GQ_SWEEP_ACCEL, GQ_G0, 10.0, 320.0);
    gq_error err;
    ck_assert_int_eq(gq_sweep_profile_init(&p, &err), GQ_OK);
    gq_damping d = modal_damping(0.02);
    ck_assert_int_eq(gq_damping_matrix(&d, 3, M, K, C, &err), GQ_OK);
    gq_sweep_grid *g = NULL;
    ck_assert_int_eq(gq_sweep_grid_build(&p, 16.0, &g, &err), GQ_OK);
    gq_lti *s = gq_lti_alloc(3, M, K, &d, r, &err);
    gq_sweep_out *ol = gq_sweep_out_alloc(3, 50, p.t_end_s, &err);
    ck_assert_int_eq(gq_sweep_out_keep_blocks(ol, g->nblocks, &err), GQ_OK);
    ck_assert_int_eq(gq_sweep_run_lti(&p, g, s, ol, &err), GQ_OK);
    /* windows: the start and -+ 10 cycles around each peak (merged) */
    double tw0[4], tw1[4];
    int nw = 0;
    tw0[nw] = 0.0;
    tw1[nw++] = 10.0 / p.f_low_hz;
    for (int i = 0; i < 3; i++) {
        double tp = ol->peak_t_s[i], h = 10.0 / gq_sweep_finst(&p, tp);
        int merged = 0;
        for (int w = 1; w < nw; w++)
            if (tp - h <= tw1[w] && tp + h >= tw0[w]) {
                tw0[w] = fmin(tw0[w], tp - h);
                tw1[w] = fmax(tw1[w], tp + h);
                merged = 1;
            }
        if (!merged) {
            tw0[nw] = tp - h;
            tw1[nw++] = tp + h;
        }
    }
    for (int i = 1; i < nw; i++) /* ascending */
        for (int j = i; j > 1 && tw0[j] < tw0[j - 1]; j--) {
            double a = tw0[j], b = tw1[j];
            tw0[j] = tw0[j - 1]; tw1[j] = tw1[j - 1];
            tw0[j - 1] = a; tw1[j - 1] = b;
        }
    ck_assert_double_gt(tw0[1], tw1[0]);
    gq_sweep_sys sys = { 3, M, C, K, r, GQ_DIR_Y, 0, NULL, NULL, 1e-8, 1e-14 };
    gq_sweep_out *lw = gq_sweep_out_alloc(3, 50, p.t_end_s, &err), *aw = gq_sweep_out_alloc(3, 50, p.t_end_s, &err);
    int rc = gq_sweep_run_windows(&p, g, s, ol, &sys, nw, tw0, tw1, lw, aw, &err);
    ck_assert_msg(rc == GQ_OK, "%s", err.msg);
    gq_sweep_out *full = gq_sweep_out_alloc(3, 50, p.t_end_s, &err);
    ck_assert_int_eq(gq_sweep_run_arkode(&p, g, &sys, full, &err), GQ_OK);
    double sim = 0.0;
    for (int w = 0; w < nw; w++) sim += tw1[w] - tw0[w];
    ck_assert_double_lt(sim, 0.5 * p.t_end_s);
    ck_assert_int_lt(aw->nsteps, full->nsteps * (sim / p.t_end_s + 0.05));
    ck_assert_int_lt(lw->nsamples, ol->nsamples / 2);
    for (int i = 0; i < 3; i++) {
        ck_assert_double_lt(fabs(lw->peak_m[i] / ol->peak_m[i] - 1.0), 1e-9);
        ck_assert_double_lt(fabs(aw->peak_m[i] / lw->peak_m[i] - 1.0), 5e-4);
    }
    int ncov = 0;
    for (int b = 0; b < 50; b++) {
        double b0 = b * p.t_end_s / 50, b1 = (b + 1) * p.t_end_s / 50;
        for (int w = 0; w < nw; w++) {
            if (!(tw0[w] <= b0 && tw1[w] >= b1)) continue;
            ncov++;
            for (int i = 0; i < 3; i++) {
                ck_assert_double_lt(fabs(lw->bin_max[i + 3 * b] - ol->bin_max[i + 3 * b]), 1e-9 * ol->peak_m[i]);
                ck_assert_double_lt(fabs(lw->bin_min[i + 3 * b] - ol->bin_min[i + 3 * b]), 1e-9 * ol->peak_m[i]);
            }
        }
    }
    ck_assert_int_gt(ncov, 0);
    /* windows out of order or overlapping are refused */
    double b0[2] = { 0.5, 0.1 }, b1[2] = { 0.6, 0.2 };
    ck_assert_int_eq(gq_sweep_run_windows(&p, g, s, ol, &sys, 2, b0, b1, lw, aw, &err), GQ_EINPUT);
    gq_sweep_out_free(ol);
    gq_sweep_out_free(lw);
    gq_sweep_out_free(aw);
    gq_sweep_out_free(full);
    gq_lti_free(s);
    gq_sweep_grid_free(g);
}
END_TEST

/* ---- on the Lin & Parker N = 3 model (published benchmark case) ------------ */

extern const gq_analysis gq_analysis_sweep;
extern const gq_analysis gq_analysis_random;

#define LP3 "reference/lin_parker1999/n3"

/* Read the LP N = 3 case, add extra [section] key = value pairs (NULL-ended). */
static void lp3_load(const char *const *extra, gq_ini **ini, gq_case **c, gq_model **m)
{
    gq_error err;
    gq_error_clear(&err);
    ck_assert_msg(gq_ini_read(LP3 "/model.ini", ini, &err) == GQ_OK, "%s", err.msg);
    for (int k = 0; extra && extra[k]; k += 3)
        ck_assert_int_eq(gq_ini_add(*ini, extra[k], extra[k + 1], extra[k + 2], 900 + k, &err), GQ_OK);
    ck_assert_msg(gq_case_parse(*ini, LP3, c, &err) == GQ_OK, "%s", err.msg);
    ck_assert_msg(gq_model_build(*c, m, &err) == GQ_OK, "%s", err.msg);
}

START_TEST(test_base_influence_rigid)
{
    /* a rigid base translation stretches no mesh (b . r = 0) and no planet
    ** bearing: K r holds only the central members' support reactions
    ** k_support * r (LP: 1e8 N/m in x and y for sun, ring, carrier). */
    gq_ini *ini = NULL;
    gq_case *c = NULL;
    gq_model *m = NULL;
    lp3_load(NULL, &ini, &c, &m);
    int n = m->ndof;
    double *K = malloc(n * n * sizeof *K), r[64], Kr[64];
    gq_model_stiffness(m, K);
    gq_error err;
    for (int dir = 0; dir < 2; dir++) {
        ck_assert_int_eq(gq_base_influence(c, m, dir, r, &err), GQ_OK);
        for (int e = 0; e < m->n_mesh; e++) {
            double d = 0.0;
            for (int z = 0; z < m->mesh[e].nnz; z++) d += m->mesh[e].coef[z] * r[m->mesh[e].idx[z]];
            ck_assert_double_lt(fabs(d), 1e-12);
        }
        for (int i = 0; i < n; i++) {
            Kr[i] = 0.0;
            for (int j = 0; j < n; j++) Kr[i] += K[i + j * n] * r[j];
            double want = 0.0;
            if (m->coord_member[i] != GQ_MEMBER_PLANET && m->coord_dir[i] == dir) want = 1.0e8;
            ck_assert_double_lt(fabs(Kr[i] - want), 1e-6 * 1e8);
        }
        /* unit translation: |r| of each planet is 1 */
        for (int i = 0; i < c->stage[0].n_planets; i++) {
            int p = gq_model_idx_planet(m, 0, i);
            ck_assert_double_eq_tol(r[p] * r[p] + r[p + 1] * r[p + 1], 1.0, 1e-14);
            ck_assert_double_eq(r[p + 2], 0.0);
        }
    }
    ck_assert_int_eq(gq_base_influence(c, m, 7, r, &err), GQ_EINPUT);
    free(K);
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(ini);
}
END_TEST

START_TEST(test_sweep_analysis_lp3)
{
    /* The sweep analysis on a real model, swept 500 -> 900 Hz through the
    ** 743.2 Hz translational pair at 60 oct/min: both solvers, agreement on
    ** every responding peak within 0.5 % (the requirement), results
    ** published with the documented shapes. */
    static const char *const extra[] = {
        "sweep", "phase", "exponential", "sweep", "n_oct_per_min", "60",
        "sweep", "seg_f_hz", "500, 900", "sweep", "seg_kind", "accel",
        "sweep", "seg_level", "1", "sweep", "output_points", "100", NULL };
    gq_ini *ini = NULL;
    gq_case *c = NULL;
    gq_model *m = NULL;
    lp3_load(extra, &ini, &c, &m);
    gq_error err;
    gq_error_clear(&err);
    void *cfg = NULL;
    ck_assert_msg(gq_analysis_sweep.configure(ini, c, &cfg, &err) == GQ_OK, "%s", err.msg);
    gq_results *res = gq_results_alloc();
    ck_assert_msg(gq_analysis_sweep.run(c, m, cfg, res, &err) == GQ_OK, "%s", err.msg);
    double dev = gq_results_scalar(res, "sweep.arkode_vs_lti_max_rel_dev", NAN);
    ck_assert(dev == dev);
    ck_assert_double_lt(dev, 5e-3);
    const gq_value *pk = gq_results_get(res, "sweep.lti.peaks");
    ck_assert_ptr_nonnull(pk);
    ck_assert_int_eq(pk->nrow, m->ndof);
    ck_assert_int_eq(pk->ncol, 3);
    const gq_value *h = gq_results_get(res, "sweep.history_s1");
    ck_assert_ptr_nonnull(h);
    ck_assert_int_eq(h->nrow, 100);
    ck_assert_int_eq(h->ncol, 1 + 4 * 3);
    ck_assert_str_eq(h->col_names[0], "t [s]");
    ck_assert_str_eq(h->col_names[1], "s1.xi_1 min [m]");
    const gq_value *env = gq_results_get(res, "sweep.envelope_s1");
    ck_assert_ptr_nonnull(env);
    ck_assert_int_eq(env->ncol, 1 + 6);
    for (int b = 1; b < env->nrow; b++) ck_assert_double_ge(env->data[b * env->ncol], env->data[(b - 1) * env->ncol]);
    /* default cross-check: windows (the start and the resonance passages) */
    const gq_value *ev = gq_results_get(res, "sweep.solver_envelope_dev");
    ck_assert_ptr_nonnull(ev);
    ck_assert_int_gt(ev->nrow, 0);
    ck_assert_int_lt(ev->nrow, 100);
    for (int b = 0; b < ev->nrow; b++) ck_assert_double_lt(ev->data[b * 2 + 1], 5e-3);
    const gq_value *wv = gq_results_get(res, "sweep.crosscheck_windows");
    ck_assert_ptr_nonnull(wv);
    ck_assert_int_ge(wv->nrow, 2);
    ck_assert_double_eq(wv->data[0], 0.0);
    double sim = gq_results_scalar(res, "sweep.crosscheck_simulated_s", NAN);
    ck_assert_double_gt(sim, 0.0);
    ck_assert_double_lt(sim, 0.5 * gq_results_scalar(res, "sweep.duration_s", NAN));
    const gq_value *cc = gq_results_get(res, "sweep.crosscheck");
    ck_assert_ptr_nonnull(cc);
    ck_assert_ptr_nonnull(strstr(cc->text, "windows"));
    /* the largest response lies near the translational resonance: the
    ** sweep crosses 743.2 Hz; peak of a translational coordinate (sun y)
    ** at an instantaneous frequency within 5 % of it */
    int qy = gq_model_idx_sun(m, 0) + 1;
    double fpk = pk->data[qy * 3 + 2];
    ck_assert_double_lt(fabs(fpk / 743.2 - 1.0), 0.05);
    /* rotational coordinates are not excited by a translation of a
    ** symmetric stage: sun u peak negligible against sun y */
    ck_assert_double_lt(pk->data[(qy + 1) * 3], 1e-6 * pk->data[qy * 3]);
    ck_assert_ptr_nonnull(gq_results_get(res, "sweep.central_xy"));
    ck_assert_ptr_nonnull(gq_results_get(res, "sweep.planet_spread"));
    gq_results_free(res);
    gq_analysis_sweep.cfg_free(cfg);

    /* crosscheck = full: ARKODE over the whole sweep, every bin compared */
    ck_assert_int_eq(gq_ini_set(ini, "sweep", "crosscheck", "full", &err), GQ_OK);
    ck_assert_msg(gq_analysis_sweep.configure(ini, c, &cfg, &err) == GQ_OK, "%s", err.msg);
    res = gq_results_alloc();
    ck_assert_msg(gq_analysis_sweep.run(c, m, cfg, res, &err) == GQ_OK, "%s", err.msg);
    ck_assert_double_lt(gq_results_scalar(res, "sweep.arkode_vs_lti_max_rel_dev", NAN), 5e-3);
    ck_assert_int_eq(gq_results_get(res, "sweep.solver_envelope_dev")->nrow, 100);
    ck_assert_double_lt(gq_results_at(res, "sweep.solver_envelope_dev", 50, 1, NAN), 5e-3);
    ck_assert_ptr_null(gq_results_get(res, "sweep.crosscheck_windows"));
    ck_assert_ptr_nonnull(strstr(gq_results_get(res, "sweep.crosscheck")->text, "full"));
    gq_results_free(res);
    gq_analysis_sweep.cfg_free(cfg);

    /* a case without [sweep] / [random] (the free-vibration benchmark as
    ** shipped) does not run them */
    gq_ini_free(ini);
    gq_case_free(c);
    gq_model_free(m);
    lp3_load(NULL, &ini, &c, &m);
    res = gq_results_alloc();
    void *rcfg = NULL;
    ck_assert_int_eq(gq_analysis_sweep.configure(ini, c, &cfg, &err), GQ_OK);
    ck_assert_int_eq(gq_analysis_random.configure(ini, c, &rcfg, &err), GQ_OK);
    ck_assert_int_eq(gq_analysis_sweep.run(c, m, cfg, res, &err), GQ_OK);
    ck_assert_int_eq(gq_analysis_random.run(c, m, rcfg, res, &err), GQ_OK);
    ck_assert_ptr_null(gq_results_get(res, "sweep.lti.peaks"));
    ck_assert_ptr_null(gq_results_get(res, "random.rms"));
    ck_assert_ptr_nonnull(gq_results_get(res, "sweep.setup"));
    gq_results_free(res);
    gq_analysis_sweep.cfg_free(cfg);
    gq_analysis_random.cfg_free(rcfg);

    /* a bad key names file, line and key */
    gq_ini_free(ini);
    gq_case_free(c);
    gq_model_free(m);
    static const char *const bad[] = { "sweep", "seg_f_hz", "5, 15, 10", "sweep", "seg_kind", "accel, accel",
                                       "sweep", "seg_level", "1, 1", NULL };
    lp3_load(bad, &ini, &c, &m);
    cfg = NULL;
    ck_assert_int_eq(gq_analysis_sweep.configure(ini, c, &cfg, &err), GQ_EINPUT);
    ck_assert_str_eq(err.key, "sweep.seg_f_hz");
    ck_assert_int_gt(err.line, 0);
    ck_assert_ptr_nonnull(strstr(err.file, "model.ini"));
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(ini);
}
END_TEST

START_TEST(test_sweep_running_model_lp3)
{
    /* The running-model RHS (mesh list, G, Kw, rotating r) at zero speed and
    ** constant mesh stiffness is the model at rest: same peaks. At a modest
    ** carrier speed the gyroscopic terms change the peaks only slightly. */
    gq_ini *ini = NULL;
    gq_case *c = NULL;
    gq_model *m = NULL;
    lp3_load(NULL, &ini, &c, &m);
    int n = m->ndof;
    double *K = malloc(n * n * sizeof *K), *C = malloc(n * n * sizeof *C), r[64];
    gq_error err;
    gq_model_stiffness(m, K);
    ck_assert_int_eq(gq_damping_matrix(&c->damping, n, m->M, K, C, &err), GQ_OK);
    ck_assert_int_eq(gq_base_influence(c, m, GQ_DIR_Y, r, &err), GQ_OK);
    gq_sweep_profile p;
    short_profile(&p, GQ_SWEEP_ACCEL, GQ_G0, 600.0, 900.0);
    ck_assert_int_eq(gq_sweep_profile_init(&p, &err), GQ_OK);
    gq_sweep_grid *g = NULL;
    ck_assert_int_eq(gq_sweep_grid_build(&p, 16.0, &g, &err), GQ_OK);
    gq_sweep_sys rest = { n, m->M, C, K, r, GQ_DIR_Y, 0, m, c, 1e-8, 1e-14 };
    gq_sweep_sys run = rest;
    run.running = 1;
    gq_sweep_out *o1 = gq_sweep_out_alloc(n, 20, p.t_end_s, &err), *o2 = gq_sweep_out_alloc(n, 20, p.t_end_s, &err);
    ck_assert_int_eq(gq_sweep_run_arkode(&p, g, &rest, o1, &err), GQ_OK);
    ck_assert_msg(gq_sweep_run_arkode(&p, g, &run, o2, &err) == GQ_OK, "%s", err.msg);
    double pmax = 0.0;
    for (int q = 0; q < n; q++) pmax = o1->peak_m[q] > pmax ? o1->peak_m[q] : pmax;
    for (int q = 0; q < n; q++) ck_assert_double_lt(fabs(o2->peak_m[q] - o1->peak_m[q]), 1e-6 * pmax);
    gq_sweep_out_free(o1);
    gq_sweep_out_free(o2);
    gq_sweep_grid_free(g);
    free(K);
    free(C);
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(ini);
}
END_TEST

/* max_i |a_i - b_i| / max_i |b_i| over n entries */
static double rel_maxdiff(const double *a, const double *b, int n)
{
    double d = 0.0, s = 0.0;
    for (int i = 0; i < n; i++) {
        d = fmax(d, fabs(a[i] - b[i]));
        s = fmax(s, fabs(b[i]));
    }
    return s > 0.0 ? d / s : d;
}

/* The packed right-hand side of the ARKODE path (vectors of 4 and 8 doubles,
** which must give the same bits, and the solver's own choice) against the dense reference
** -M^-1 [K C] y - r a (dgemv) at random states: equal to round-off, the
** rates half equal to v exactly. Systems: a 5-DOF chain with a full mass
** matrix (n not a multiple of 4: a partial block; M not diagonal: B dense,
** so with 8-row blocks its damping half goes to a partial dense tile), the
** same lumped with stiffness-proportional damping (a sparse damping half),
** and Lin & Parker N = 3 (18 DOF, sparse K) at rest and as the running
** model (the mesh terms one by one, rotating r) with the carrier turning
** at 200 rad/s, at a time where r differs from its value at t = 0. A wrong column, block or chunk gives
** an O(1) difference. */
START_TEST(test_sweep_arkode_rhs_packed)
{
    gq_error err;
    gq_sweep_profile p;
    short_profile(&p, GQ_SWEEP_DISPLACEMENT, 1e-4, 20.0, 200.0);
    ck_assert_int_eq(gq_sweep_profile_init(&p, &err), GQ_OK);
    double y[128], f0[128], f1[128];
    unsigned long long s = 12345;
    for (int i = 0; i < 128; i++) { /* deterministic pseudo-random state in [-1, 1) */
        s = s * 6364136223846793005ULL + 1442695040888963407ULL;
        y[i] = (double)(s >> 11) / 9007199254740992.0 * 2.0 - 1.0;
    }
    /* 5-DOF chain, full (consistent-like) mass matrix */
    enum { N5 = 5 };
    double M[N5 * N5] = { 0 }, K[N5 * N5] = { 0 }, C[N5 * N5], r[N5];
    for (int i = 0; i < N5; i++) {
        M[i + i * N5] = 2.0 + i;
        if (i + 1 < N5) M[i + (i + 1) * N5] = M[i + 1 + i * N5] = 0.3;
        K[i + i * N5] = 2e6;
        if (i + 1 < N5) K[i + (i + 1) * N5] = K[i + 1 + i * N5] = -1e6;
        r[i] = 1.0;
    }
    gq_damping d = modal_damping(0.02);
    ck_assert_int_eq(gq_damping_matrix(&d, N5, M, K, C, &err), GQ_OK);
    gq_sweep_sys chain = { N5, M, C, K, r, GQ_DIR_Y, 0, NULL, NULL, 1e-8, 1e-14 };
    ck_assert_int_eq(gq_sweep_arkode_rhs(&p, &chain, 0, 0.37, y, f0, 0, &err), GQ_OK);
    static const int rbs[] = { -1, 4, 8 };
    double f4[128];
    for (int k = 0; k < 3; k++) {
        ck_assert_int_eq(gq_sweep_arkode_rhs(&p, &chain, 0, 0.37, y, f1, rbs[k], &err), GQ_OK);
        ck_assert_mem_eq(f1, y + N5, N5 * sizeof *f1);
        ck_assert_double_lt(rel_maxdiff(f1 + N5, f0 + N5, N5), 1e-13);
        if (k == 1) memcpy(f4, f1, 2 * N5 * sizeof *f1);
        if (k == 2) ck_assert_mem_eq(f1, f4, 2 * N5 * sizeof *f1); /* the vector width changes no bit */
    }
    /* lumped (diagonal) mass and stiffness-proportional damping C = 1e-4 K:
    ** a sparse damping half (13 of 25 entries, no dense tiles) */
    double Cs[N5 * N5], Md[N5 * N5] = { 0 };
    for (int e = 0; e < N5 * N5; e++) Cs[e] = 1e-4 * K[e];
    for (int i = 0; i < N5; i++) Md[i + i * N5] = M[i + i * N5];
    chain.M = Md;
    chain.C = Cs;
    ck_assert_int_eq(gq_sweep_arkode_rhs(&p, &chain, 0, 0.37, y, f0, 0, &err), GQ_OK);
    for (int k = 0; k < 3; k++) {
        ck_assert_int_eq(gq_sweep_arkode_rhs(&p, &chain, 0, 0.37, y, f1, rbs[k], &err), GQ_OK);
        ck_assert_double_lt(rel_maxdiff(f1 + N5, f0 + N5, N5), 1e-13);
    }
    /* Lin & Parker N = 3, at rest and running */
    gq_ini *ini = NULL;
    gq_case *c = NULL;
    gq_model *m = NULL;
    lp3_load(NULL, &ini, &c, &m);
    int n = m->ndof;
    ck_assert_int_le(2 * n, 128);
    double *Kl = malloc(n * n * sizeof *Kl), *Cl = malloc(n * n * sizeof *Cl), rl[64];
    gq_model_stiffness(m, Kl);
    ck_assert_int_eq(gq_damping_matrix(&c->damping, n, m->M, Kl, Cl, &err), GQ_OK);
    ck_assert_int_eq(gq_base_influence(c, m, GQ_DIR_Y, rl, &err), GQ_OK);
    gq_sweep_sys rest = { n, m->M, Cl, Kl, rl, GQ_DIR_Y, 0, m, c, 1e-8, 1e-14 };
    gq_sweep_sys run = rest;
    run.running = 1;
    m->omega_c_rad_s[0] = 200.0; /* a turning carrier (LP 1999 has it at rest): r(t) rotates */
    const gq_sweep_sys *systems[2] = { &rest, &run };
    for (int q = 0; q < 2; q++) {
        for (int i = 0; i < n; i++) y[i] *= 1e-5; /* displacements of the order of the mesh deflections */
        ck_assert_msg(gq_sweep_arkode_rhs(&p, systems[q], 0, 0.0123, y, f0, 0, &err) == GQ_OK, "%s", err.msg);
        for (int k = 0; k < 3; k++) {
            ck_assert_int_eq(gq_sweep_arkode_rhs(&p, systems[q], 0, 0.0123, y, f1, rbs[k], &err), GQ_OK);
            ck_assert_mem_eq(f1, y + n, n * sizeof *f1);
            ck_assert_double_lt(rel_maxdiff(f1 + n, f0 + n, n), 1e-13);
            if (k == 1) memcpy(f4, f1, 2 * n * sizeof *f1);
            if (k == 2) ck_assert_mem_eq(f1, f4, 2 * n * sizeof *f1);
        }
    }
    /* the running model differs from the model at rest here (the branch is exercised) */
    double f2[128];
    ck_assert_int_eq(gq_sweep_arkode_rhs(&p, &rest, 0, 0.0123, y, f2, -1, &err), GQ_OK);
    ck_assert_double_gt(rel_maxdiff(f1 + n, f2 + n, n), 1e-9);
    /* bad arguments */
    ck_assert_int_eq(gq_sweep_arkode_rhs(&p, &rest, 1, 0.0, y, f1, -1, &err), GQ_EINPUT);
    ck_assert_int_eq(gq_sweep_arkode_rhs(&p, &rest, 0, 0.0, y, f1, 5, &err), GQ_EINPUT);
    free(Kl);
    free(Cl);
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(ini);
}
END_TEST

/* gq_sweep_accel_seg_batch (a step's stage times at once, glibc's vector sin,
** cos and expm1 where the CPU has them) against gq_sweep_accel_seg: both
** kinds and both phases, up to 8 times and more per call (two batches), at
** times out to the end of a long sweep where the phase is about 2.6e4 rad.
** They may differ by the rounding of the phase (an ulp of phi times phi'
** and phi'^2 for the displacement kind), not more: the bound below is 4
** ulp of phi. The derivative da/dt (asked in two calls of three) carries
** one more factor phi' (the displacement kind's phi'' terms are smaller). */
START_TEST(test_sweep_accel_batch)
{
    gq_error err;
    for (int ph = 0; ph < 2; ph++)
        for (int kind = 0; kind < 2; kind++) {
            gq_sweep_profile p;
            memset(&p, 0, sizeof p);
            p.phase = ph == 0 ? GQ_SWEEP_PHASE_EXPONENTIAL : GQ_SWEEP_PHASE_PAPER;
            p.f_low_hz = 5.0;
            p.n_oct_per_min = 2.0;
            p.nseg = 1;
            p.seg_f_hz[0] = 5.0;
            p.seg_f_hz[1] = 100.0;
            p.seg_kind[0] = kind == 0 ? GQ_SWEEP_ACCEL : GQ_SWEEP_DISPLACEMENT;
            p.seg_level[0] = kind == 0 ? 9.81 : 1e-3;
            ck_assert_int_eq(gq_sweep_profile_init(&p, &err), GQ_OK);
            double worst = 0.0;
            for (int rep = 0; rep < 400; rep++) {
                double t[11], a[11], da[11], t0 = p.t_end_s * rep / 400.0, h = 7e-5;
                static const double c[11] = { 0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 2.0 / 3.0, 0.1, 0.5, 0.7, 0.95 };
                int m = rep % 2 ? 11 : 6;
                for (int k = 0; k < m; k++) t[k] = t0 + c[k] * h;
                gq_sweep_accel_seg_batch(&p, 0, m, t, a, rep % 3 ? da : NULL);
                for (int k = 0; k < m; k++) {
                    double ref = gq_sweep_accel_seg(&p, 0, t[k], NULL);
                    double w = 2.0 * GQ_PI * gq_sweep_finst(&p, t[k]); /* phi' */
                    /* |phi| <= phi' t (both phases): 4 ulp of it, times phi'^2 for the displacement kind */
                    double phi = w * t[k];
                    double tol = 4.0 * 2.3e-16 * (phi > 1.0 ? phi : 1.0) * p.seg_level[0] * (kind == 0 ? 1.0 : w * w) +
                                 1e-15 * p.seg_level[0] * (kind == 0 ? 1.0 : w * w);
                    double d = fabs(a[k] - ref);
                    worst = fmax(worst, d / tol);
                    ck_assert_msg(d <= tol, "phase %d kind %d t %.17g: batch %.17g scalar %.17g (tol %g)", ph, kind,
                                  t[k], a[k], ref, tol);
                    if (rep % 3) { /* da/dt: one more factor phi' (and the phase's rounding times it) */
                        double dref;
                        gq_sweep_accel_seg(&p, 0, t[k], &dref);
                        double dd = fabs(da[k] - dref), dtol = tol * w * 1.5;
                        worst = fmax(worst, dd / dtol);
                        ck_assert_msg(dd <= dtol, "phase %d kind %d t %.17g: batch da %.17g scalar %.17g (tol %g)", ph,
                                      kind, t[k], da[k], dref, dtol);
                    }
                }
            }
            ck_assert_double_le(worst, 1.0);
        }
}
END_TEST

START_TEST(test_random_analysis_lp3)
{
    /* eq. 23 on LP N = 3: FRF direct = modal, input 19.3 g rms, Welch RMS of
    ** every planet coordinate within its statistical band (3 sigma of
    ** 1/(2 sqrt(B_e T))) of the FRF RMS, for three seeds. */
    for (int seed = 1; seed <= 3; seed++) {
        char sd[16];
        snprintf(sd, sizeof sd, "%d", seed);
        const char *const extra[] = { "random", "td_duration_s", "4", "random", "seed", sd, NULL };
        gq_ini *ini = NULL;
        gq_case *c = NULL;
        gq_model *m = NULL;
        lp3_load(extra, &ini, &c, &m);
        gq_error err;
        gq_error_clear(&err);
        void *cfg = NULL;
        ck_assert_msg(gq_analysis_random.configure(ini, c, &cfg, &err) == GQ_OK, "%s", err.msg);
        gq_results *res = gq_results_alloc();
        ck_assert_msg(gq_analysis_random.run(c, m, cfg, res, &err) == GQ_OK, "%s", err.msg);
        ck_assert_double_eq_tol(gq_results_scalar(res, "random.input_grms", NAN), 19.3, 0.05);
        ck_assert_double_lt(gq_results_scalar(res, "random.frf_direct_vs_modal_max_rel_dev", NAN), 1e-8);
        const gq_value *w = gq_results_get(res, "random.welch");
        ck_assert_ptr_nonnull(w);
        ck_assert_int_eq(w->nrow, 7); /* 6 planet coordinates + input */
        for (int k = 0; k < w->nrow; k++) {
            double d = w->data[k * 6 + 2], band = w->data[k * 6 + 3];
            ck_assert_double_gt(band, 0.0);
            ck_assert_double_lt(band, 0.2); /* the band is informative */
            ck_assert_msg(fabs(d) <= band, "seed %d row %d: dev %g outside band %g", seed, k, d, band);
        }
        ck_assert_double_le(gq_results_scalar(res, "random.welch_max_dev_over_band", NAN), 1.0);
        /* RMS of sun y against an independent modal-sum evaluation is implied by
        ** direct == modal; the PSD curve for figs 15-16 is there */
        const gq_value *ps = gq_results_get(res, "random.psd_s1");
        ck_assert_ptr_nonnull(ps);
        ck_assert_int_eq(ps->ncol, 1 + 6);
        ck_assert_ptr_nonnull(gq_results_get(res, "random.welch_psd_s1"));
        ck_assert_ptr_nonnull(gq_results_get(res, "random.welch_input_psd"));
        ck_assert_ptr_nonnull(gq_results_get(res, "random.psd_central"));
        /* planet spread table: xi, eta and the lateral magnitude, recomputed here */
        const gq_value *sp = gq_results_get(res, "random.planet_spread");
        ck_assert_ptr_nonnull(sp);
        ck_assert_int_eq(sp->nrow, 3);
        double lmax = 0.0, lmin = HUGE_VAL;
        for (int i = 0; i < 3; i++) {
            int p = gq_model_idx_planet(m, 0, i);
            double a = hypot(gq_results_at(res, "random.rms", p, 0, NAN), gq_results_at(res, "random.rms", p + 1, 0, NAN));
            lmax = a > lmax ? a : lmax;
            lmin = a < lmin ? a : lmin;
        }
        ck_assert_double_eq_tol(sp->data[2 * 3 + 1], lmax, 1e-12 * lmax);
        ck_assert_double_eq_tol(gq_results_scalar(res, "random.planet_lateral_spread_max", NAN), (lmax - lmin) / lmax, 1e-12);
        gq_results_free(res);
        gq_analysis_random.cfg_free(cfg);
        gq_model_free(m);
        gq_case_free(c);
        gq_ini_free(ini);
    }
}
END_TEST

Suite *suite_transport(void)
{
    Suite *s = suite_create("transport");
    TCase *tc = tcase_create("ode");
    tcase_add_test(tc, test_ode_harmonic);
    tcase_add_test(tc, test_ode_errors);
    suite_add_tcase(s, tc);
    tc = tcase_create("lti");
    tcase_add_test(tc, test_lti_sdof_harmonic);
    tcase_add_test(tc, test_lti_rigid_and_stiff);
    tcase_add_test(tc, test_lti_product_dense);
    suite_add_tcase(s, tc);
    tc = tcase_create("frf");
    tcase_add_test(tc, test_damping_modal);
    tcase_add_test(tc, test_frf_direct_modal_closed);
    tcase_add_test(tc, test_miles);
    tcase_add_test(tc, test_psd_eq23);
    tcase_add_test(tc, test_synth_welch);
    suite_add_tcase(s, tc);
    tc = tcase_create("sweep");
    tcase_add_test(tc, test_sweep_profile_table7);
    tcase_add_test(tc, test_sweep_sdof_quasistatic);
    tcase_add_test(tc, test_sweep_lti_vs_arkode);
    tcase_add_test(tc, test_sweep_windows);
    tcase_add_test(tc, test_sweep_reduction_plain);
    tcase_add_test(tc, test_sweep_lti_grouped_rows);
    suite_add_tcase(s, tc);
    tc = tcase_create("model");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_base_influence_rigid);
    tcase_add_test(tc, test_sweep_analysis_lp3);
    tcase_add_test(tc, test_sweep_running_model_lp3);
    tcase_add_test(tc, test_sweep_arkode_rhs_packed);
    tcase_add_test(tc, test_sweep_accel_batch);
    tcase_add_test(tc, test_random_analysis_lp3);
    suite_add_tcase(s, tc);
    return s;
}
