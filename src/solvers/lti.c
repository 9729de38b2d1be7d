/*
** lti.c -- the fast path of the transport response: modal superposition of
** M x'' + C x' + K x = -M r a(t) (carrier at rest, fixed mesh stiffness,
** classical damping) with an exact per-step recursion for every mode.
**
** With x = Phi q (Phi^T M Phi = I, LAPACK dsygvd) each mode obeys
**     q'' + c q' + w^2 q = -gamma a(t),   c = 2 zeta w,  gamma = phi^T M r.
** Over one step [t_n, t_n + h] the load is the cubic Hermite interpolant of
** a and da/dt at both ends (or the linear interpolant of a), so the exact
** solution is
**     z(h) = E(h) z(0) + sum_j g_j w_j,   z = (q, q'),  E = exp(A h),
** with g = (a_n, h a'_n, a_n+1, h a'_n+1) and w_j the response from rest to
** the j-th Hermite basis load. E is the closed-form 2x2 exponential
** (under-, critically, over-damped and rigid modes alike). w_j comes from a
** polynomial particular solution (w h > 1) or, for slow and rigid modes
** (w h <= 1, where the particular solution would cancel badly), from
** Gauss-Legendre quadrature of the convolution integral, exact to rounding.
** Nothing is truncated or approximated except the load between samples:
** stability and phase are exact for any h.
**
** Physical outputs are formed chunk by chunk with one BLAS dgemm.
*/
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cblas.h>
#include <lapacke.h>

#include "gq_hot.h"
#include "gq_solvers.h"

#define NGL 12        /* Gauss-Legendre points per sub-interval */
#define LTI_CHUNK 256 /* steps per dgemm */

/* coefficient arrays (each of length n): E11 E12 E21 E22, Hermite load
** responses of q (WQ0..3) and q' (WV0..3), linear (LQ0 LQ1 LV0 LV1). */
enum { C_E11, C_E12, C_E21, C_E22, C_WQ0, C_WQ1, C_WQ2, C_WQ3, C_WV0, C_WV1, C_WV2, C_WV3,
       C_LQ0, C_LQ1, C_LV0, C_LV1, C_N };

typedef struct { double x[NGL], w[NGL]; } gl_rule;

/* Gauss-Legendre rule on [0, 1] by Golub-Welsch (LAPACK dstev). */
static int gl_init(gl_rule *g)
{
    double d[NGL], e[NGL], z[NGL * NGL];
    for (int k = 0; k < NGL; k++) {
        d[k] = 0.0;
        double kk = k + 1.0;
        e[k] = kk / sqrt(4.0 * kk * kk - 1.0);
    }
    if (LAPACKE_dstev(LAPACK_COL_MAJOR, 'V', NGL, d, e, z, NGL) != 0) return -1;
    for (int k = 0; k < NGL; k++) {
        g->x[k] = 0.5 * (d[k] + 1.0);
        g->w[k] = z[(size_t)k * NGL] * z[(size_t)k * NGL]; /* 2 v0^2 / 2 */
    }
    return 0;
}

/* E = exp(A t), A = [0 1; -w2 -c], t >= 0. */
static void prop(double w2, double c, double t, double E[4])
{
    double mu = -0.5 * c, d2 = 0.25 * c * c - w2, z = d2 * t * t;
    double ech, esh; /* e^(mu t) cosh(delta t), e^(mu t) sinh(delta t)/delta */
    if (fabs(z) < 1e-6) {
        double em = exp(mu * t);
        ech = em * (1.0 + z / 2.0 + z * z / 24.0);
        esh = em * t * (1.0 + z / 6.0 + z * z / 120.0);
    } else if (d2 < 0.0) {
        double nu = sqrt(-d2), em = exp(mu * t);
        ech = em * cos(nu * t);
        esh = em * sin(nu * t) / nu;
    } else {
        double de = sqrt(d2), e1 = exp((mu + de) * t), e2 = exp((mu - de) * t);
        ech = 0.5 * (e1 + e2);
        esh = (e1 - e2) / (2.0 * de);
    }
    E[0] = ech + 0.5 * c * esh; /* E11 */
    E[1] = esh;                 /* E12 */
    E[2] = -w2 * esh;           /* E21 */
    E[3] = ech - 0.5 * c * esh; /* E22 */
}

/* The six basis loads on [0, h] as cubic polynomials in tau:
** 0..3 Hermite H00, H10, H01, H11 of s = tau/h; 4, 5 linear 1 - s, s. */
static void basis_poly(double h, double p[6][4])
{
    double h1 = 1.0 / h, h2 = h1 * h1, h3 = h2 * h1;
    double P[6][4] = {
        { 1.0, 0.0, -3.0 * h2, 2.0 * h3 },
        { 0.0, h1, -2.0 * h2, h3 },
        { 0.0, 0.0, 3.0 * h2, -2.0 * h3 },
        { 0.0, 0.0, -h2, h3 },
        { 1.0, -h1, 0.0, 0.0 },
        { 0.0, h1, 0.0, 0.0 },
    };
    memcpy(p, P, sizeof P);
}

static double basis_eval(const double p[4], double s_h)
{
    return p[0] + s_h * (p[1] + s_h * (p[2] + s_h * p[3]));
}

/* Response from rest at tau = h to each basis load: wq[j], wv[j]. */
static void load_resp(double w2, double c, double h, const gl_rule *gl, double wq[6],
                      double wv[6])
{
    double p[6][4];
    basis_poly(h, p);
    double w = sqrt(w2 > 0.0 ? w2 : 0.0);
    if (w2 > 0.0 && w * h > 1.0) {
        /* particular polynomial x_p'' + c x_p' + w2 x_p = P */
        double E[4];
        prop(w2, c, h, E);
        for (int j = 0; j < 6; j++) {
            double a3 = p[j][3] / w2;
            double a2 = (p[j][2] - 3.0 * c * a3) / w2;
            double a1 = (p[j][1] - 2.0 * c * a2 - 6.0 * a3) / w2;
            double a0 = (p[j][0] - c * a1 - 2.0 * a2) / w2;
            double xh = a0 + h * (a1 + h * (a2 + h * a3));
            double vh = a1 + h * (2.0 * a2 + h * 3.0 * a3);
            wq[j] = xh - (E[0] * a0 + E[1] * a1);
            wv[j] = vh - (E[2] * a0 + E[3] * a1);
        }
        return;
    }
    /* w_j = int_0^h E(h - tau) e2 P_j(tau) dtau, Gauss-Legendre on m pieces */
    int m = 1;
    double ch = c * h;
    if (ch > 1.0) m = (int)ceil(ch);
    for (int j = 0; j < 6; j++) wq[j] = wv[j] = 0.0;
    double hp = h / m;
    for (int piece = 0; piece < m; piece++) {
        for (int g = 0; g < NGL; g++) {
            double tau = hp * (piece + gl->x[g]);
            double E[4];
            prop(w2, c, h - tau, E);
            double wt = hp * gl->w[g];
            for (int j = 0; j < 6; j++) {
                double pj = basis_eval(p[j], tau) * wt;
                wq[j] += E[1] * pj;
                wv[j] += E[3] * pj;
            }
        }
    }
}

void gq_lti_free(gq_lti *s)
{
    if (!s) return;
    free(s->w_rad_s);
    free(s->cdamp);
    free(s->gamma);
    free(s->phi);
    free(s->coef);
    free(s->q);
    free(s->qd);
    free(s->Qb);
    free(s->Qdb);
    free(s->phisel);
    free(s);
}

gq_lti *gq_lti_alloc(int n, const double *M, const double *K, const gq_damping *d,
                     const double *r, gq_error *err)
{
    if (n < 1 || !M || !K || !d || !r) {
        gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_lti_alloc: bad arguments");
        return NULL;
    }
    size_t nn = (size_t)n * (size_t)n;
    gq_lti *s = gq_calloc(1, sizeof *s);
    double *B = malloc(nn * sizeof *B);
    if (s) {
        s->n = n;
        s->chunk = LTI_CHUNK;
        s->nsel = n;
        s->w_rad_s = malloc((size_t)n * sizeof(double));
        s->cdamp = malloc((size_t)n * sizeof(double));
        s->gamma = malloc((size_t)n * sizeof(double));
        s->phi = malloc(nn * sizeof(double));
        s->coef = calloc((size_t)C_N * (size_t)n, sizeof(double));
        s->q = calloc((size_t)n, sizeof(double));
        s->qd = calloc((size_t)n, sizeof(double));
        s->Qb = malloc((size_t)n * LTI_CHUNK * sizeof(double));
        s->Qdb = malloc((size_t)n * LTI_CHUNK * sizeof(double));
    }
    if (!s || !B || !s->w_rad_s || !s->cdamp || !s->gamma || !s->phi || !s->coef || !s->q ||
        !s->qd || !s->Qb || !s->Qdb) {
        gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "gq_lti_alloc: out of memory");
        free(B);
        gq_lti_free(s);
        return NULL;
    }
    memcpy(s->phi, K, nn * sizeof(double));
    memcpy(B, M, nn * sizeof(double));
    lapack_int info = LAPACKE_dsygvd(LAPACK_COL_MAJOR, 1, 'V', 'U', n, s->phi, n, B, n,
                                     s->w_rad_s);
    free(B);
    if (info != 0) {
        gq_error_set(err, GQ_ENUMERIC, NULL, 0, NULL,
                     "LTI fast path: eigenproblem failed (dsygvd info %d; M not positive definite?)",
                     (int)info);
        gq_lti_free(s);
        return NULL;
    }
    double lmax = fabs(s->w_rad_s[n - 1]);
    if (s->w_rad_s[0] < -1e-6 * lmax) {
        gq_error_set(err, GQ_ENUMERIC, NULL, 0, NULL,
                     "LTI fast path: stiffness indefinite (lowest eigenvalue %g (rad/s)^2)",
                     s->w_rad_s[0]);
        gq_lti_free(s);
        return NULL;
    }
    for (int k = 0; k < n; k++) {
        double lam = s->w_rad_s[k];
        s->w_rad_s[k] = lam > 1e-12 * lmax ? sqrt(lam) : 0.0;
        s->cdamp[k] = gq_damping_mode_coef(d, s->w_rad_s[k]);
        /* gamma_k = phi_k^T M r */
        double g = 0.0;
        for (int j = 0; j < n; j++) {
            double mr = 0.0;
            for (int i = 0; i < n; i++) mr += M[j + (size_t)i * n] * r[i];
            g += s->phi[j + (size_t)k * n] * mr;
        }
        s->gamma[k] = g;
    }
    return s;
}

int gq_lti_set_step(gq_lti *s, double h_s, gq_error *err)
{
    if (!s || !(h_s > 0.0) || !gq_isfinite(h_s))
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_lti_set_step: bad step %g s", h_s);
    if (h_s == s->h_s) return GQ_OK;
    gl_rule gl;
    if (gl_init(&gl))
        return gq_error_set(err, GQ_ENUMERIC, NULL, 0, NULL, "Gauss-Legendre rule: dstev failed");
    int n = s->n;
    for (int k = 0; k < n; k++) {
        double w2 = s->w_rad_s[k] * s->w_rad_s[k], c = s->cdamp[k], E[4], wq[6], wv[6];
        prop(w2, c, h_s, E);
        load_resp(w2, c, h_s, &gl, wq, wv);
        double g = -s->gamma[k]; /* modal load = -gamma a(t) */
        double *cf = s->coef;
        cf[C_E11 * n + k] = E[0];
        cf[C_E12 * n + k] = E[1];
        cf[C_E21 * n + k] = E[2];
        cf[C_E22 * n + k] = E[3];
        for (int j = 0; j < 4; j++) {
            cf[(C_WQ0 + j) * n + k] = g * wq[j];
            cf[(C_WV0 + j) * n + k] = g * wv[j];
        }
        cf[C_LQ0 * n + k] = g * wq[4];
        cf[C_LQ1 * n + k] = g * wq[5];
        cf[C_LV0 * n + k] = g * wv[4];
        cf[C_LV1 * n + k] = g * wv[5];
    }
    s->h_s = h_s;
    return GQ_OK;
}

int gq_lti_reset(gq_lti *s, const double *x0, const double *v0, gq_error *err)
{
    (void)err;
    int n = s->n;
    memset(s->q, 0, (size_t)n * sizeof(double));
    memset(s->qd, 0, (size_t)n * sizeof(double));
    /* q = Phi^T M x0 would need M; use Phi^-1 = Phi^T M via the solve
    ** Phi q = x0 (LAPACK dgesv) to stay independent of M here. */
    const double *src[2] = { x0, v0 };
    double *dst[2] = { s->q, s->qd };
    for (int w = 0; w < 2; w++) {
        if (!src[w]) continue;
        size_t nn = (size_t)n * (size_t)n;
        double *A = malloc(nn * sizeof *A);
        lapack_int *ip = malloc((size_t)n * sizeof *ip);
        if (!A || !ip) {
            free(A);
            free(ip);
            return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "gq_lti_reset: out of memory");
        }
        memcpy(A, s->phi, nn * sizeof *A);
        memcpy(dst[w], src[w], (size_t)n * sizeof(double));
        lapack_int info = LAPACKE_dgesv(LAPACK_COL_MAJOR, n, 1, A, n, ip, dst[w], n);
        free(A);
        free(ip);
        if (info != 0)
            return gq_error_set(err, GQ_ENUMERIC, NULL, 0, NULL, "gq_lti_reset: singular modes");
    }
    return GQ_OK;
}

int gq_lti_select(gq_lti *s, int nsel, const int *idx, gq_error *err)
{
    free(s->phisel);
    s->phisel = NULL;
    s->nsel = s->n;
    if (nsel <= 0 || !idx) return GQ_OK;
    int n = s->n;
    s->phisel = malloc((size_t)nsel * (size_t)n * sizeof(double));
    if (!s->phisel) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "gq_lti_select: out of memory");
    for (int k = 0; k < nsel; k++) {
        if (idx[k] < 0 || idx[k] >= n) {
            free(s->phisel);
            s->phisel = NULL;
            return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_lti_select: index %d out of range", idx[k]);
        }
        for (int m = 0; m < n; m++) s->phisel[k + (size_t)m * nsel] = s->phi[idx[k] + (size_t)m * n];
    }
    s->nsel = nsel;
    return GQ_OK;
}

GQ_HOT
int gq_lti_run(gq_lti *s, int nsteps, const double *a, const double *da, double *X,
               double *V, gq_error *err)
{
    if (!s || nsteps < 0 || !a || !X)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_lti_run: bad arguments");
    if (!(s->h_s > 0.0))
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_lti_run: step not planned");
    const int n = s->n;
    const double h = s->h_s;
    const double *cf = s->coef;
    const double *E11 = cf + C_E11 * n, *E12 = cf + C_E12 * n, *E21 = cf + C_E21 * n,
                 *E22 = cf + C_E22 * n;
    double *q = s->q, *qd = s->qd;
    for (int k0 = 0; k0 < nsteps; k0 += s->chunk) {
        int nc = nsteps - k0 < s->chunk ? nsteps - k0 : s->chunk;
        for (int kk = 0; kk < nc; kk++) {
            int k = k0 + kk;
            double *Qc = s->Qb + (size_t)kk * n, *Qdc = s->Qdb + (size_t)kk * n;
            if (da) {
                const double g0 = a[k], g1 = h * da[k], g2 = a[k + 1], g3 = h * da[k + 1];
                const double *q0 = cf + C_WQ0 * n, *q1 = cf + C_WQ1 * n, *q2 = cf + C_WQ2 * n,
                             *q3 = cf + C_WQ3 * n, *v0 = cf + C_WV0 * n, *v1 = cf + C_WV1 * n,
                             *v2 = cf + C_WV2 * n, *v3 = cf + C_WV3 * n;
#pragma omp simd
                for (int m = 0; m < n; m++) {
                    double x = q[m], v = qd[m];
                    double xn = E11[m] * x + E12[m] * v + q0[m] * g0 + q1[m] * g1 + q2[m] * g2 + q3[m] * g3;
                    double vn = E21[m] * x + E22[m] * v + v0[m] * g0 + v1[m] * g1 + v2[m] * g2 + v3[m] * g3;
                    q[m] = Qc[m] = xn;
                    qd[m] = Qdc[m] = vn;
                }
            } else {
                const double g0 = a[k], g1 = a[k + 1];
                const double *q0 = cf + C_LQ0 * n, *q1 = cf + C_LQ1 * n, *v0 = cf + C_LV0 * n,
                             *v1 = cf + C_LV1 * n;
#pragma omp simd
                for (int m = 0; m < n; m++) {
                    double x = q[m], v = qd[m];
                    double xn = E11[m] * x + E12[m] * v + q0[m] * g0 + q1[m] * g1;
                    double vn = E21[m] * x + E22[m] * v + v0[m] * g0 + v1[m] * g1;
                    q[m] = Qc[m] = xn;
                    qd[m] = Qdc[m] = vn;
                }
            }
        }
        const int ns = s->nsel;
        const double *P = s->phisel ? s->phisel : s->phi;
        cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, ns, nc, n, 1.0, P, ns, s->Qb,
                    n, 0.0, X + (size_t)k0 * ns, ns);
        if (V)
            cblas_dgemm(CblasColMajor, CblasNoTrans, CblasNoTrans, ns, nc, n, 1.0, P, ns,
                        s->Qdb, n, 0.0, V + (size_t)k0 * ns, ns);
    }
    return GQ_OK;
}
