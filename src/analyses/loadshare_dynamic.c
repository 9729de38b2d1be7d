/*
** loadshare_dynamic.c -- dynamic planet load sharing (analysis A7; Xiao et
** al. 2018 sec. VI.B, eq. 32-37).
**
** The full time-varying model of eq. 15 at the input speed,
**     M q'' + (C + G) q' + (K_b' + K_g(t) + K_w) q
**         = F + sum_n b_n (k_n(t) Delta_n(t) + c_n Delta_n'(t)),
** with K_b' the supports of the load-sharing model (gq_ls_support_matrices:
** the same boundary conditions as the static analysis), K_g(t) from the
** mesh stiffness curves with their phasing (gq_model_mesh_k), G and K_w of the
** model, the errors of errors.c as mesh-line displacement excitation, and
** viscous damping C: a dashpot on every mesh, c_n = 2 zeta_mesh sqrt(k_mean
** m_eff) (case [damping] mesh_zeta), and on every kept support spring,
** 2 zeta_support sqrt(k m_eff) ([loadshare] support_zeta, default the case's
** modal_zeta). It is integrated with ARKODE's Dormand-Prince 5(4) (gq_ode)
** from the static equilibrium at t = 0, the transient is discarded, and over
** the recorded window (stage-1 carrier revolutions) the dynamic mesh forces
** F = k_n(t) (b_n . q - Delta_n) (eq. 32-33), b_i per mesh cycle (eq. 34-35)
** and Pi per planet (eq. 36-37) are evaluated. Pure: no I/O.
**
** Supports fixed in the housing. The coordinates of stage j turn with its
** carrier (Lin & Parker 1999). A lateral support diag(k_x, k_y) fixed in a
** frame that turns at rate r relative to the carrier (r = -omega_c for the
** housing, omega_cK - omega_cj for a support riding on carrier K) is, in the
** carrier frame, K(t) = R(r t) diag(k_x, k_y) R(r t)^T = kbar I + dk [cos 2rt,
** sin 2rt; sin 2rt, -cos 2rt] (kbar, dk the mean and half difference): an
** anisotropic housing support varies at twice the carrier speed. Its dashpot
** acts on the velocity relative to its own frame, q' - r J q (J the
** quarter-turn), so a housing dashpot also gives the circulatory term of a
** rotating frame. A support on the stage's own carrier (r = 0) is constant.
**
** Converged statistics. The system is linear with periodic coefficients;
** with tooth numbers every rate is an exact fraction of the input speed, so
** the response to the errors, meshes and rotating supports repeats after the
** least common multiple of their periods (the system period). The transient
** is transient_decays (5) decay times 1/min(-Re lambda) of the slowest mode of
** the mean system (eigenvalues by LAPACK dgeev), the recorded window is the
** system period (which holds a whole hunting period of every stage), and a
** span past the window is integrated to measure how well the mesh forces
** repeat, |F(t + T) - F(t)| (the periodic steady state has 0). The running
** maximum of every Pi against time is published as the convergence record.
*/
#include <lapacke.h>
#include <nlopt.h>
#include <pthread.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_analysis.h"
#include "gq_loadshare.h"
#include "gq_ode.h"
#include "loadshare_cert.h"
#include "loadshare_dyn.h"

/* Floquet: the bound on |lambda|_max h of a step spanning several output samples (gq_ls_dynamic_run) */
#define LS_LAMH_LONG 1.0

static double bdot(const gq_mesh *ms, const double *q)
{
    double v = 0;
    for (int a = 0; a < ms->nnz; a++) v += ms->coef[a] * q[ms->idx[a]];
    return v;
}

void gq_ls_support_rotated(double kx, double ky, double phi_rad, double out[3])
{
    double kbar = 0.5 * (kx + ky), dk = 0.5 * (kx - ky);
    double c2 = cos(2.0 * phi_rad), s2 = sin(2.0 * phi_rad);
    out[0] = kbar + dk * c2;
    out[1] = dk * s2;
    out[2] = kbar - dk * c2;
}

/* Force of a turning support on its member at time t (carrier-frame components). */
static void rot_force(const rot_support *r, double t, const double *q, const double *v, double f[2])
{
    double qx = q[r->ix], qy = q[r->ix + 1];
    /* velocity relative to the support's frame: q' - r J q, J q = (-q_y, q_x) */
    double vx = v[r->ix] + r->rate_rad_s * qy, vy = v[r->ix + 1] - r->rate_rad_s * qx;
    double kb = 0.5 * (r->kx + r->ky), dk = 0.5 * (r->kx - r->ky);
    double cb = 0.5 * (r->cx + r->cy), dc = 0.5 * (r->cx - r->cy);
    double c2 = 1, s2 = 0;
    if (dk != 0 || dc != 0) {           /* isotropic: no trigonometry */
        double phi2 = 2.0 * r->rate_rad_s * t;
        c2 = cos(phi2);
        s2 = sin(phi2);
    }
    /* K = kb I + dk [c2 s2; s2 -c2] (gq_ls_support_rotated), C likewise */
    f[0] = -((kb + dk * c2) * qx + dk * s2 * qy) - ((cb + dc * c2) * vx + dc * s2 * vy);
    f[1] = -(dk * s2 * qx + (kb - dk * c2) * qy) - (dc * s2 * vx + (cb - dc * c2) * vy);
}

void gq_ls_support_force(double kx, double ky, double cx, double cy, double rate_rad_s, double t_s,
                         const double q_m[2], const double v_m_per_s[2], double f_N[2])
{
    rot_support r = {0, kx, ky, cx, cy, rate_rad_s, {0, 1}};
    rot_force(&r, t_s, q_m, v_m_per_s, f_N);
}

/* y = [q, q'], the first-order form of eq. 15 with errors. */
static int rhs(double t, const double *z, double *ydot, void *user)
{
    dyn *d = user;
    int n = d->n;
    for (int a = 0; a < 2 * n; a++) d->yfull[a] = z[a] + d->ys[a];
    const double *y = d->yfull, *q = y, *v = y + n;
    double *acc = ydot + n;
    memcpy(ydot, v, sizeof(double) * (size_t)n);
    gq_errors_eval(d->D, d->nu, d->ncls, d->nm, d->w_in * t, d->delta, d->ddelta);
    for (int r = 0; r < n; r++) {
        double s = d->Fm[r];
        for (int a = d->rp[r]; a < d->rp[r + 1]; a++) s -= d->cv[a] * y[d->ci[a]];
        acc[r] = s;
    }
    for (int e = 0; e < d->nm; e++) {
        const gq_mesh *ms = &d->m->mesh[e];
        double k = gq_model_mesh_k(d->m, e, t * d->tscale);
        /* elastic and viscous force of the loaded mesh: k (Delta - b.q) + c (Delta' - b.q') */
        double f = k * (d->delta[e] - bdot(ms, q)) + d->cm[e] * (d->ddelta[e] * d->w_in - bdot(ms, v));
        for (int a = 0; a < ms->nnz; a++) acc[ms->idx[a]] += d->minv[ms->idx[a]] * ms->coef[a] * f;
    }
    for (int a = 0; a < d->nrot; a++) {
        double f[2];
        rot_force(&d->rot[a], t, q, v, f);
        acc[d->rot[a].ix] += d->minv[d->rot[a].ix] * f[0];
        acc[d->rot[a].ix + 1] += d->minv[d->rot[a].ix + 1] * f[1];
    }
    return 0;
}

void gq_ls_dynamic_out_clear(gq_ls_dynamic_out *o)
{
    if (!o) return;
    free(o->t_s);
    free(o->F_N);
    for (int j = 0; j < GQ_MAX_STAGES; j++) {
        for (int s = 0; s < 2; s++) free(o->b[j][s]);
        free(o->conv[j]);
    }
    if (o->basis) {
        for (int a = 0; a < o->n_bases; a++) gq_ls_floquet_free(&((ls_basis *)o->basis)[a]);
        free(o->basis);
    }
    memset(o, 0, sizeof *o);
}

static void dyn_free(dyn *d)
{
    free(d->A); free(d->B); free(d->rp); free(d->ci); free(d->cv); free(d->minv); free(d->Fm); free(d->D);
    free(d->cm); free(d->delta); free(d->ddelta); free(d->ys); free(d->yfull); free(d->zb);
}

/* First mesh of stage j. */
static int first_mesh(const gq_model *m, int j)
{
    int a = 0;
    for (int q = 0; q < j; q++) a += 2 * m->n_planets[q];
    return a;
}

/* ------------------------------------------------ exact rates and periods */

static long long gcd_ll(long long a, long long b)
{
    if (a < 0) a = -a;
    if (b < 0) b = -b;
    while (b) { long long t = a % b; a = b; b = t; }
    return a;
}

static gq_frac frac(long long num, long long den)
{
    if (den < 0) { num = -num; den = -den; }
    long long g = gcd_ll(num, den);
    if (g > 1) { num /= g; den /= g; }
    return (gq_frac){num, den};
}

/* a - b, a * b; 0/1 on overflow is avoided by the small tooth numbers */
static gq_frac frac_sub(gq_frac a, gq_frac b) { return frac(a.num * b.den - b.num * a.den, a.den * b.den); }
static gq_frac frac_mul(gq_frac a, gq_frac b) { return frac(a.num * b.num, a.den * b.den); }

/* Least common multiple of two periods (fractions of input revolutions, > 0);
** {0, 1} when it overflows or either is 0. */
static gq_frac frac_lcm(gq_frac a, gq_frac b)
{
    if (a.num <= 0) return b;
    if (b.num <= 0) return a;
    long long g = gcd_ll(a.num, b.num), n;
    if (__builtin_mul_overflow(a.num / g, b.num, &n)) return (gq_frac){0, 1};
    return frac(n, gcd_ll(a.den, b.den));
}

/* Period (input revolutions) of a rate in cycles per input revolution. */
static gq_frac frac_period(gq_frac rate)
{
    if (rate.num == 0) return (gq_frac){0, 1};
    return frac(rate.den, rate.num < 0 ? -rate.num : rate.num);
}

/* Exact carrier rates (cycles per input revolution) of every stage, rings held. */
static void carrier_rates(const gq_kinematics *k, int ns, gq_frac *car)
{
    gq_frac sun = {1, 1};
    for (int j = 0; j < ns; j++) {
        car[j] = frac_mul(sun, frac(k->z_s[j], k->z_s[j] + k->z_r[j]));
        sun = car[j];
    }
}

/* Rate of support frame code fr of stage j relative to stage j's carrier. */
static gq_frac frame_rate(int fr, int j, const gq_frac *car)
{
    if (fr == GQ_FRAME_OWN_CARRIER) return (gq_frac){0, 1};
    if (fr == GQ_FRAME_HOUSING) return frac(-car[j].num, car[j].den);
    return frac_sub(car[fr - 2], car[j]);
}

/* ------------------------------------------ modes of the mean system */

#define MAX_SLOW 8

/* Modes of the first-order mean system z' = A z, A = [0 I; -M^-1 K, -M^-1 C]
** (column-major n x n K and C): the slowest decay time 1/min(-Re lambda),
** and the right and left eigenvectors (LAPACK dgeev) of the modes that a
** period T_s leaves above 1e-10 (at most MAX_SLOW): the slow subspace of the
** shooting correction. */
typedef struct slow_modes {
    double tau_s;
    double lam_max;             /* largest |lambda|, rad/s (the stiffness of the first-order system) */
    int ns;
    double complex lam[MAX_SLOW];
    double complex *v, *u;      /* 2n x ns each */
} slow_modes;

static void slow_modes_free(slow_modes *s) { free(s->v); free(s->u); }

static int mean_modes(int n, const double *minv, const double *K, const double *C, double T_s,
                      slow_modes *out)
{
    memset(out, 0, sizeof *out);
    int n2 = 2 * n;
    double *A = gq_calloc((size_t)n2 * n2, sizeof(double));
    double *wr = gq_calloc((size_t)n2, sizeof(double)), *wi = gq_calloc((size_t)n2, sizeof(double));
    double *VL = gq_calloc((size_t)n2 * n2, sizeof(double)), *VR = gq_calloc((size_t)n2 * n2, sizeof(double));
    out->v = gq_calloc((size_t)n2 * MAX_SLOW, sizeof(double complex));
    out->u = gq_calloc((size_t)n2 * MAX_SLOW, sizeof(double complex));
    int rc = GQ_ENOMEM;
    if (A && wr && wi && VL && VR && out->v && out->u) {
        for (int r = 0; r < n; r++) {
            A[r + (size_t)(n + r) * n2] = 1.0;
            for (int c = 0; c < n; c++) {
                A[(n + r) + (size_t)c * n2] = -minv[r] * K[r + (size_t)c * n];
                A[(n + r) + (size_t)(n + c) * n2] = -minv[r] * C[r + (size_t)c * n];
            }
        }
        lapack_int info = LAPACKE_dgeev(LAPACK_COL_MAJOR, 'V', 'V', n2, A, n2, wr, wi, VL, n2, VR, n2);
        rc = info == 0 ? GQ_OK : GQ_ENUMERIC;
        if (info == 0) {
            double smin = INFINITY;
            for (int a = 0; a < n2; a++)
                if (-wr[a] < smin) smin = -wr[a];
            out->tau_s = smin > 0 && isfinite(smin) ? 1.0 / smin : 0.0;
            for (int a = 0; a < n2; a++)
                if (hypot(wr[a], wi[a]) > out->lam_max) out->lam_max = hypot(wr[a], wi[a]);
            for (int a = 0; a < n2; a++) {
                int pair = wi[a] != 0;
                if (-wr[a] * T_s < 23.0 && out->ns + (pair ? 2 : 1) <= MAX_SLOW) {
                    for (int h = 0; h < (pair ? 2 : 1); h++) {
                        double sg = h ? -1.0 : 1.0;
                        double complex *v = out->v + (size_t)out->ns * n2, *u = out->u + (size_t)out->ns * n2;
                        for (int r = 0; r < n2; r++) {
                            v[r] = pair ? VR[r + (size_t)a * n2] + sg * I * VR[r + (size_t)(a + 1) * n2]
                                        : VR[r + (size_t)a * n2];
                            u[r] = pair ? VL[r + (size_t)a * n2] + sg * I * VL[r + (size_t)(a + 1) * n2]
                                        : VL[r + (size_t)a * n2];
                        }
                        out->lam[out->ns++] = wr[a] + sg * I * wi[a];
                    }
                }
                if (pair) a++;
            }
        }
    }
    free(A); free(wr); free(wi); free(VL); free(VR);
    return rc;
}

/* Shooting correction on the slow subspace. In the coordinates a_i =
** (u_i^H z) / (u_i^H v_i) of the slow modes the period map is a_end =
** mu_i a_start + beta_i; its fixed point a* = (a_end - mu_i a_start) /
** (1 - mu_i) is where the next window starts (the other coordinates of z(T)
** are kept: the window has damped them). mu_i is the mean system's
** exp(lambda_i T) at the first correction (Newton's step with the mean
** system's period map), then the secant (a_end - a_end') / (a_start -
** a_start') of the last two windows, which is the time-varying system's own
** multiplier on that mode. zT (the state at the end of the window started at
** z0) is overwritten by the next start. */
typedef struct shoot_hist {
    int have;
    double complex a[MAX_SLOW], b[MAX_SLOW];
} shoot_hist;

static void shoot_correct(const slow_modes *sm, int n2, double T_s, const double *z0, double *zT,
                          shoot_hist *h)
{
    double complex corr[2 * 3 * (6 + 3 * GQ_MAX_PLANETS) * GQ_MAX_STAGES];
    if (n2 > (int)(sizeof corr / sizeof corr[0])) return;
    for (int r = 0; r < n2; r++) corr[r] = 0;
    for (int i = 0; i < sm->ns; i++) {
        const double complex *v = sm->v + (size_t)i * n2, *u = sm->u + (size_t)i * n2;
        double complex ua = 0, ub = 0, uv = 0;
        for (int r = 0; r < n2; r++) {
            ua += conj(u[r]) * z0[r];
            ub += conj(u[r]) * zT[r];
            uv += conj(u[r]) * v[r];
        }
        double complex a = ua / uv, b = ub / uv, mu = cexp(sm->lam[i] * T_s);
        if (h->have && cabs(a - h->a[i]) > 1e-12 * (cabs(a) + cabs(b)) + 1e-300) {
            double complex ms = (b - h->b[i]) / (a - h->a[i]);
            if (cabs(ms) < 1.0) mu = ms;     /* a damped mode; otherwise keep the mean system's */
        }
        double complex astar = (b - mu * a) / (1.0 - mu);
        h->a[i] = a;
        h->b[i] = b;
        for (int r = 0; r < n2; r++) corr[r] += (astar - b) * v[r];
    }
    h->have = 1;
    for (int r = 0; r < n2; r++) zT[r] += creal(corr[r]);
}

/* Envelope repeat: the load-sharing envelope b_i of every mesh cycle in the
** span past the window (eq. 34-35) against the same cycle one window earlier,
** max |b_i(c + W) - b_i(c)| over stages, mesh kinds, planets and the span's
** whole cycles. The samples p of the window and nw + p of the span are one
** window apart (the window is nw samples). */
static double envelope_repeat(const gq_model *m, const gq_ls_dynamic_out *o, const double *Frep,
                              long nw, long nrep)
{
    int nm = o->n_mesh;
    double dmax = 0;
    for (int j = 0; j < m->n_stages; j++) {
        int np = m->n_planets[j], a0 = first_mesh(m, j);
        double Tm = o->mesh_period_s[j];
        int nc = (int)floor(nrep * o->dt_s / Tm + 1e-9);
        for (int kind = 0; kind < 2; kind++)
            for (int cy = 0; cy < nc; cy++) {
                double bw[GQ_MAX_PLANETS], br[GQ_MAX_PLANETS], sw = 0, sr = 0;
                for (int i = 0; i < np; i++) bw[i] = br[i] = -INFINITY;
                for (long p = 0; p <= nrep && p < nw; p++) {
                    long c = (long)floor(p * o->dt_s / Tm + 1e-12);
                    if (c != cy) continue;
                    const double *Fw = o->F_N + (size_t)p * nm;
                    const double *Fr = p == 0 ? o->F_N + (size_t)nw * nm : Frep + (size_t)(p - 1) * nm;
                    for (int i = 0; i < np; i++) {
                        int e = a0 + kind * np + i;
                        if (Fw[e] > bw[i]) bw[i] = Fw[e];
                        if (Fr[e] > br[i]) br[i] = Fr[e];
                    }
                }
                for (int i = 0; i < np; i++) { sw += bw[i]; sr += br[i]; }
                for (int i = 0; i < np; i++) {
                    double dv = fabs(np * br[i] / sr - np * bw[i] / sw);
                    if (dv > dmax) dmax = dv;
                }
            }
    }
    return dmax;
}

/* The supports of reading sup in the first-order system: K_b, C_b of the
** load-sharing model into Kb, Cb (n x n, column-major; the supports in a
** frame turning relative to the carrier taken out of them into d->rot, whose
** springs are single-coordinate), and d->A, d->B (n x n, allocated by the
** caller) and their row compression d->rp, d->ci, d->cv (allocated here).
** Needs d->n, d->minv. GQ_ENOMEM on allocation failure. */
static int dyn_supports(const gq_case *c, const gq_model *m, const gq_ls_dynamic_cfg *cfg,
                        const gq_ls_supports *sup, const gq_frac *car, double w_in, double scale,
                        dyn *d, double *Kb, double *Cb)
{
    int n = d->n;
    size_t nn = (size_t)n * n;
    gq_ls_support_matrices(c, m, sup, cfg->support_zeta, Kb, Cb, NULL);
    d->nrot = 0;
    for (int j = 0; j < m->n_stages; j++) {
        int base[3] = {gq_model_idx_sun(m, j), gq_model_idx_ring(m, j), gq_model_idx_carrier(m, j)};
        for (int mem = 0; mem < 3; mem++) {
            int fr = cfg->support_frame[j][mem];
            gq_frac r = frame_rate(fr, j, car);
            if (r.num == 0) continue;
            int ix = base[mem];
            rot_support *rs = &d->rot[d->nrot];
            memset(rs, 0, sizeof *rs);
            rs->ix = ix;
            for (int dir = 0; dir < 2; dir++) {
                size_t at = (size_t)(ix + dir) * (n + 1);
                double kk = Kb[at], cd = Cb[at];
                Kb[at] = 0;
                Cb[at] = 0;
                if (dir == 0) { rs->kx = kk; rs->cx = cd; } else { rs->ky = kk; rs->cy = cd; }
            }
            if (rs->kx == 0 && rs->ky == 0) continue;
            rs->rate_rad_s = (double)r.num / (double)r.den * w_in;  /* rad/s: r rad per input rad */
            rs->rate = r;
            d->nrot++;
        }
    }
    for (int r = 0; r < n; r++)
        for (int cc = 0; cc < n; cc++) {
            size_t at = r + (size_t)cc * n;  /* column-major model matrices */
            d->A[(size_t)r * n + cc] = d->minv[r] * (Kb[at] + scale * scale * m->Kw[at]);
            d->B[(size_t)r * n + cc] = d->minv[r] * (Cb[at] + scale * m->G[at]);
        }
    /* compress [A B] by rows */
    int nz = 0;
    for (size_t a = 0; a < nn; a++) nz += (d->A[a] != 0) + (d->B[a] != 0);
    d->rp = gq_calloc((size_t)n + 1, sizeof(int));
    d->ci = gq_calloc((size_t)(nz > 0 ? nz : 1), sizeof(int));
    d->cv = gq_calloc((size_t)(nz > 0 ? nz : 1), sizeof(double));
    if (!d->rp || !d->ci || !d->cv) return GQ_ENOMEM;
    nz = 0;
    for (int r = 0; r < n; r++) {
        d->rp[r] = nz;
        for (int cc = 0; cc < n; cc++) {
            if (d->A[(size_t)r * n + cc] != 0) { d->ci[nz] = cc; d->cv[nz++] = d->A[(size_t)r * n + cc]; }
            if (d->B[(size_t)r * n + cc] != 0) { d->ci[nz] = n + cc; d->cv[nz++] = d->B[(size_t)r * n + cc]; }
        }
    }
    d->rp[n] = nz;
    return GQ_OK;
}

/* The Floquet basis of a further support reading (the reachable set's model
** class): the system of d with the supports of reading sup (the masses,
** meshes, errors and forcing of d), over d's parametric period Tp and np
** samples at the step of the analysis (one basis: the bound needs no u_num).
** Tp is a whole multiple of this reading's own parametric period (an
** isotropic turning support is constant), so the Floquet steady state over
** it is exact. */
static int dyn_reading_basis(const gq_case *c, const gq_model *m, const gq_ls_dynamic_cfg *cfg,
                             const gq_ls_supports *sup, const gq_frac *car, double w_in, double scale,
                             const dyn *d, const gq_kinematics *k, const double *sign, double Tp_s, long np,
                             int sub, const double *kqt, ls_basis *b, gq_error *err)
{
    dyn di = *d;
    size_t nn = (size_t)d->n * d->n;
    di.rp = NULL; di.ci = NULL; di.cv = NULL;
    di.A = gq_calloc(nn, sizeof(double));
    di.B = gq_calloc(nn, sizeof(double));
    double *Kb = gq_calloc(nn, sizeof(double)), *Cb = gq_calloc(nn, sizeof(double));
    int rc = GQ_OK;
    if (!di.A || !di.B || !Kb || !Cb || dyn_supports(c, m, cfg, sup, car, w_in, scale, &di, Kb, Cb))
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare_dynamic: out of memory");
    else
        rc = gq_ls_floquet_basis_kt(&di, &cfg->errors, k, sign, c->input_torque_Nm, Tp_s, np, sub, 1, kqt, b, err);
    free(di.A); free(di.B); free(di.rp); free(di.ci); free(di.cv); free(Kb); free(Cb);
    return rc;
}

/* One Floquet basis as a job for a thread: the model's (sup NULL:
** gq_ls_floquet_basis on the system d) or a further support reading's
** (dyn_reading_basis). */
typedef struct basis_job {
    const gq_case *c;
    const gq_model *m;
    const gq_ls_dynamic_cfg *cfg;
    const gq_ls_supports *sup;
    const gq_frac *car;
    double w_in, scale;
    const dyn *d;
    const gq_kinematics *k;
    const double *sign;
    double Tp_s;
    long np;
    int substeps, stride;
    const double *kqt;          /* the step table shared by the bases at the step (NULL: their own) */
    ls_basis *b;
    gq_error err;
    int rc;
} basis_job;

static void *basis_job_run(void *arg)
{
    basis_job *j = arg;
    gq_error_clear(&j->err);
    j->rc = j->sup ? dyn_reading_basis(j->c, j->m, j->cfg, j->sup, j->car, j->w_in, j->scale, j->d, j->k, j->sign,
                                       j->Tp_s, j->np, j->substeps, j->kqt, j->b, &j->err)
                   : gq_ls_floquet_basis_kt(j->d, &j->cfg->errors, j->k, j->sign, j->c->input_torque_Nm, j->Tp_s,
                                            j->np, j->substeps, j->stride, j->kqt, j->b, &j->err);
    return NULL;
}

int gq_ls_dynamic_run(const gq_case *c, const gq_model *m, const gq_ls_dynamic_cfg *cfg,
                      gq_ls_dynamic_out *out, gq_error *err)
{
    memset(out, 0, sizeof *out);
    out->repeat_rel = NAN;
    int n = m->ndof, nm = m->n_mesh, rc = GQ_OK;
    double scale = cfg->speed_scale > 0 ? cfg->speed_scale : 1.0;
    double w_in = c->input_speed_rad_s * scale;
    if (!(w_in > 0))
        return gq_error_set(err, GQ_EINPUT, c->model_path, 0, "system.input_speed",
                            "dynamic load sharing needs a positive input speed");
    gq_kinematics k;
    if ((rc = gq_kinematics_from_case(c, m, &k, err))) return rc;
    for (int j = 0; j < m->n_stages; j++)
        if (!(k.mesh_cycles[j] > 0) || k.z_s[j] <= 0) {
            char key[32];
            snprintf(key, sizeof key, "stage.%d", j + 1);
            return gq_error_set(err, GQ_EINPUT, c->model_path, 0, key,
                                "dynamic load sharing needs the mesh frequency: give the "
                                "stage's tooth numbers (gear geometry)");
        }
    for (size_t r = 0; r < (size_t)n; r++)
        for (size_t cc = 0; cc < (size_t)n; cc++)
            if (r != cc && m->M[r + cc * n] != 0)
                return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL,
                                    "dynamic load sharing expects a diagonal mass matrix");
    /* signs of the transmitted loads from the static model */
    gq_ls_supports sup = {1, 0, GQ_LS_SUPPORTS_MODEL, 0, 0.0, 0};
    gq_ls_static *st = NULL;
    if ((rc = gq_ls_static_alloc(c, m, &sup, &st, err))) return rc;

    dyn d;
    memset(&d, 0, sizeof d);
    d.m = m;
    d.n = n;
    d.nm = nm;
    d.ncls = GQ_ERR_NCLASS(m->n_stages);
    d.nu = k.nu;
    d.w_in = w_in;
    d.tscale = scale;
    d.whole_block = cfg->whole_block_march;
    size_t nn = (size_t)n * n;
    double *Kb = gq_calloc(nn, sizeof(double)), *Cb = gq_calloc(nn, sizeof(double));
    double *K0 = gq_calloc(nn, sizeof(double)), *y = gq_calloc(2 * (size_t)n, sizeof(double));
    double *Km = gq_calloc(nn, sizeof(double)), *Cm = gq_calloc(nn, sizeof(double));
    double *rhs0 = gq_calloc(2 * (size_t)n, sizeof(double));
    lapack_int *ipiv = gq_calloc((size_t)n, sizeof(lapack_int));
    double *Frep = NULL;
    d.A = gq_calloc(nn, sizeof(double));
    d.B = gq_calloc(nn, sizeof(double));
    d.minv = gq_calloc((size_t)n, sizeof(double));
    d.Fm = gq_calloc((size_t)n, sizeof(double));
    d.D = gq_calloc((size_t)nm * d.ncls, sizeof(double complex));
    d.cm = gq_calloc((size_t)nm, sizeof(double));
    d.delta = gq_calloc((size_t)nm, sizeof(double));
    d.ddelta = gq_calloc((size_t)nm, sizeof(double));
    gq_ode *ode = NULL;
    if (!Kb || !Cb || !K0 || !Km || !Cm || !y || !rhs0 || !ipiv || !d.A || !d.B || !d.minv ||
        !d.Fm || !d.D || !d.cm || !d.delta || !d.ddelta) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare_dynamic: out of memory");
        goto done;
    }
    for (int r = 0; r < n; r++) d.minv[r] = 1.0 / m->M[r + (size_t)r * n];
    gq_frac car[GQ_MAX_STAGES];
    carrier_rates(&k, m->n_stages, car);
    for (int e = 0; e < nm; e++) d.cm[e] = gq_ls_mesh_damping(m, e, c->damping.mesh_zeta);
    if (dyn_supports(c, m, cfg, &sup, car, w_in, scale, &d, Kb, Cb)) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare_dynamic: out of memory");
        goto done;
    }
    d.Fm[gq_model_idx_sun(m, 0) + 2] = d.minv[gq_model_idx_sun(m, 0) + 2] *
                                       c->input_torque_Nm / c->stage[0].r_s_m;
    gq_errors_phasors(&cfg->errors, m, &k, d.D);

    /* the mean system (supports and meshes at their means) and its slowest decay */
    for (size_t a = 0; a < nn; a++) {
        Km[a] = Kb[a] + scale * scale * m->Kw[a];
        Cm[a] = Cb[a] + scale * m->G[a];
    }
    for (int a = 0; a < d.nrot; a++) {
        const rot_support *rs = &d.rot[a];
        int ix = rs->ix, iy = ix + 1;
        double kbar = 0.5 * (rs->kx + rs->ky), cbar = 0.5 * (rs->cx + rs->cy);
        Km[ix + (size_t)ix * n] += kbar;
        Km[iy + (size_t)iy * n] += kbar;
        Cm[ix + (size_t)ix * n] += cbar;
        Cm[iy + (size_t)iy * n] += cbar;
        /* mean circulatory term of the dashpot: -cbar (-r J q) = cbar r J q */
        Km[ix + (size_t)iy * n] += -cbar * rs->rate_rad_s;
        Km[iy + (size_t)ix * n] += cbar * rs->rate_rad_s;
    }
    for (int e = 0; e < nm; e++) {
        const gq_mesh *ms = &m->mesh[e];
        for (int p = 0; p < ms->nnz; p++)
            for (int q = 0; q < ms->nnz; q++) {
                size_t at = ms->idx[p] + (size_t)ms->idx[q] * n;
                Km[at] += ms->k_mean_N_per_m * ms->coef[p] * ms->coef[q];
                Cm[at] += d.cm[e] * ms->coef[p] * ms->coef[q];
            }
    }

    /* initial state: the static equilibrium at t = 0 and its rate from the errors */
    gq_errors_eval(d.D, d.nu, d.ncls, nm, 0.0, d.delta, d.ddelta);
    for (size_t a = 0; a < nn; a++) K0[a] = Kb[a] + scale * scale * m->Kw[a];
    for (int a = 0; a < d.nrot; a++) {
        int ix = d.rot[a].ix;
        K0[ix + (size_t)ix * n] += d.rot[a].kx;            /* frame angle 0 at t = 0 */
        K0[ix + 1 + (size_t)(ix + 1) * n] += d.rot[a].ky;
    }
    rhs0[gq_model_idx_sun(m, 0) + 2] = c->input_torque_Nm / c->stage[0].r_s_m;
    for (int e = 0; e < nm; e++) {
        const gq_mesh *ms = &m->mesh[e];
        double k0 = gq_model_mesh_k(m, e, 0.0);
        for (int p = 0; p < ms->nnz; p++) {
            rhs0[ms->idx[p]] += k0 * ms->coef[p] * d.delta[e];
            rhs0[n + ms->idx[p]] += k0 * ms->coef[p] * d.ddelta[e] * w_in;
            for (int q = 0; q < ms->nnz; q++)
                K0[ms->idx[p] + (size_t)ms->idx[q] * n] += k0 * ms->coef[p] * ms->coef[q];
        }
    }
    /* rhs0 holds two columns: F + k b Delta, and k b Delta' (velocity) */
    lapack_int info = LAPACKE_dgesv(LAPACK_COL_MAJOR, n, 2, K0, n, ipiv, rhs0, n);
    if (info != 0) {
        rc = gq_error_set(err, GQ_ENUMERIC, c->model_path, 0, NULL,
                          "loadshare_dynamic: singular stiffness at t = 0 (dgesv info %d)", (int)info);
        goto done;
    }
    memcpy(y, rhs0, sizeof(double) * 2 * (size_t)n);
    d.ys = gq_calloc(2 * (size_t)n, sizeof(double));
    d.yfull = gq_calloc(2 * (size_t)n, sizeof(double));
    d.zb = gq_calloc(2 * (size_t)n, sizeof(double));
    double *zb = d.zb;
    if (!d.ys || !d.yfull || !zb) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare_dynamic: out of memory");
        goto done;
    }
    memcpy(d.ys, st->q0_m, sizeof(double) * (size_t)n);

    /* periods: hunting period of each stage, system period (input revolutions) */
    double rev_s = 2.0 * GQ_PI / w_in;
    gq_frac P = {0, 1};
    int overflow = 0;
    for (int j = 0; j < m->n_stages; j++) {
        double h = gq_errors_hunting_revs(&cfg->errors, &k, j);   /* carrier revolutions */
        long long hl = (long long)llround(h);
        gq_frac hp = frac_mul(frac(hl > 0 ? hl : 1, 1), frac_period(car[j]));
        out->hunting_period_s[j] = (double)hp.num / (double)hp.den * rev_s;
        gq_frac mesh_rate = frac_mul(frac(k.z_s[j], 1), frac_sub(j ? car[j - 1] : (gq_frac){1, 1}, car[j]));
        gq_frac q1 = frac_lcm(P, hp);
        gq_frac q2 = frac_lcm(q1, frac_period(mesh_rate));
        if (q1.num == 0 || q2.num == 0) overflow = 1;
        P = q2;
        for (int mem = 0; mem < 3 && !overflow; mem++) {
            gq_frac r = frame_rate(cfg->support_frame[j][mem], j, car);
            if (r.num == 0) continue;
            gq_frac q3 = frac_lcm(P, frac_period(frac_mul(r, frac(2, 1))));
            if (q3.num == 0) overflow = 1; else P = q3;
        }
    }
    out->system_period_s = overflow ? 0.0 : (double)P.num / (double)P.den * rev_s;
    /* parametric period: the meshes and the anisotropic turning supports (what
    ** A(t) of the first-order system depends on; the errors only force it) */
    double Tp_s = 0;
    {
        gq_frac Q = {0, 1};
        int ovf = 0;
        for (int j = 0; j < m->n_stages && !ovf; j++) {
            gq_frac mesh_rate = frac_mul(frac(k.z_s[j], 1), frac_sub(j ? car[j - 1] : (gq_frac){1, 1}, car[j]));
            Q = frac_lcm(Q, frac_period(mesh_rate));
            if (Q.num == 0) ovf = 1;
        }
        for (int a = 0; a < d.nrot && !ovf; a++) {
            const rot_support *rs = &d.rot[a];
            if (rs->kx == rs->ky && rs->cx == rs->cy) continue;   /* isotropic: constant */
            gq_frac r = rs->rate;
            Q = frac_lcm(Q, frac_period(frac_mul(r, frac(2, 1))));
            if (Q.num == 0) ovf = 1;
        }
        if (!ovf && Q.num > 0) Tp_s = (double)Q.num / (double)Q.den * rev_s;
        out->parametric_period_s = Tp_s;
    }

    /* transient and window */
    double window;
    out->t0_s = cfg->transient_s;
    if (cfg->window_auto) {
        double hmax = 0;
        for (int j = 0; j < m->n_stages; j++)
            if (out->hunting_period_s[j] > hmax) hmax = out->hunting_period_s[j];
        double cap = cfg->max_window_s > 0 ? cfg->max_window_s : 20.0;
        if (out->system_period_s > 0 && out->system_period_s <= cap) {
            window = out->system_period_s;
            out->window_exact = 1;
        } else if (hmax <= cap) {
            window = hmax;
        } else {
            rc = gq_error_set(err, GQ_EINPUT, c->model_path, 0, "loadshare.max_window",
                              "the longest hunting period (%.4g s) exceeds max_window (%.4g s)",
                              hmax, cap);
            goto done;
        }
    } else {
        window = cfg->revs * 2.0 * GQ_PI / ((double)car[0].num / car[0].den * w_in);
        /* a whole number of system periods is as good as one */
        if (out->system_period_s > 0) {
            double r = window / out->system_period_s;
            if (r >= 1 - 1e-9 && fabs(r - floor(r + 0.5)) < 1e-9) out->window_exact = 1;
        }
    }
    out->window_s = window;
    slow_modes sm;
    if (mean_modes(n, d.minv, Km, Cm, window, &sm)) {
        slow_modes_free(&sm);
        rc = gq_error_set(err, GQ_ENUMERIC, c->model_path, 0, NULL,
                          "loadshare_dynamic: eigenvalues of the mean system failed (LAPACK dgeev)");
        goto done;
    }
    out->decay_time_s = sm.tau_s;
    if (cfg->transient_auto && !cfg->shooting) {
        out->t0_s = (cfg->transient_decays > 0 ? cfg->transient_decays : 5.0) * out->decay_time_s;
        /* whole windows: the mesh cycles of eq. 34-35 then start where each mesh cycle starts */
        if (out->window_exact) out->t0_s = ceil(out->t0_s / window - 1e-9) * window;
    }

    /* output grid: samples_per_cycle over the shortest mesh period, dt dividing the window */
    double tmin = INFINITY, tmax = 0;
    for (int j = 0; j < m->n_stages; j++) {
        out->mesh_period_s[j] = 1.0 / (k.mesh_cycles[j] * w_in);
        if (out->mesh_period_s[j] < tmin) tmin = out->mesh_period_s[j];
        if (out->mesh_period_s[j] > tmax) tmax = out->mesh_period_s[j];
    }
    int spc = cfg->samples_per_cycle > 0 ? cfg->samples_per_cycle : 32;
    long nw = (long)ceil(window / (tmin / spc) - 1e-9);
    if (nw < 1) nw = 1;
    int floquet = cfg->solver == GQ_LS_SOLVER_FLOQUET && Tp_s > 0 && Tp_s <= window * (1 + 1e-9);
    long npTp = 0;
    if (floquet) {
        /* the window as whole parametric periods, the samples dividing Tp */
        long M = (long)ceil(window / Tp_s - 1e-9);
        npTp = (long)ceil(Tp_s / (tmin / spc) - 1e-9);
        npTp += npTp % 2;   /* even: the step-halving estimate samples every other */
        window = M * Tp_s;
        out->window_s = window;
        nw = M * npTp;
        out->t0_s = 0;
    }
    out->floquet = floquet;
    out->dt_s = window / nw;
    out->nt = nw + 1;
    out->n_mesh = nm;
    out->n_stages = m->n_stages;
    out->t_s = gq_calloc((size_t)out->nt, sizeof(double));
    out->F_N = gq_calloc((size_t)out->nt * nm, sizeof(double));
    if (!out->t_s || !out->F_N) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare_dynamic: out of memory");
        goto done;
    }
    if (floquet) {
        for (long p = 0; p < out->nt; p++) out->t_s[p] = p * out->dt_s;
        int nextra = cfg->intervals && cfg->n_reach_supports > 1 ? cfg->n_reach_supports - 1 : 0;
        ls_basis *bf = gq_calloc((size_t)(2 + nextra), sizeof(ls_basis));
        if (!bf) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); slow_modes_free(&sm); goto done; }
        out->basis = bf;
        out->n_bases = 2 + nextra;
        /* the step: the case's substeps, at least enough for |lambda|_max h <= 0.4 (RK4's
        ** error on the fastest mode of the mean system (0.4)^5 / 120 < 1e-4 per step; the
        ** estimate at 2h stays well inside the stability bound 2.83). On request
        ** (floquet_samples_per_step = k > 1) one step spans k output samples, the records
        ** between the steps from the cubic Hermite interpolant of the displacements, as
        ** long as |lambda|_max h <= LS_LAMH_LONG = 1 (the estimate at 2h <= 2 inside the
        ** stability interval) and npTp is a multiple of 2k (the estimate at 2h records
        ** every other sample). Measured on the flagship at k = 2 (|lambda|h 0.75): the
        ** coefficients move by 3.5e-4 against a 4x finer step (u_num 1.4e-3), but single
        ** mesh-force values by up to 2 % (the minimum force, at a change of the number of
        ** tooth pairs): not the default. */
        double lam_dt = sm.lam_max * (Tp_s / npTp);
        int sub = cfg->substeps > 0 ? cfg->substeps : 1;
        int sub_min = (int)ceil(lam_dt / 0.4 - 1e-9);
        if (sub < sub_min) sub = sub_min;
        int sps = cfg->samples_per_step > 1 && cfg->substeps <= 1 ? cfg->samples_per_step : 1;
        if (sps > 1 && lam_dt > 0 && sps * lam_dt > LS_LAMH_LONG) sps = (int)floor(LS_LAMH_LONG / lam_dt + 1e-9);
        while (sps > 1 && npTp % (2L * sps) != 0) sps--;
        if (sps > 1) sub = -sps;
        out->lam_max_h = sub > 0 ? lam_dt / sub : lam_dt * -sub;
        /* the bases: at the step, at twice the step (u_num; the even samples) and one
        ** at the step per further support reading of the reachable set. Independent
        ** computations on disjoint memory, each on a thread of its own (the first on
        ** this one): the same results as one after the other, bit for bit */
        int two = cfg->estimate_unum && npTp % 2 == 0, nj = 0;
        basis_job jb[2 + GQ_LS_DYN_MAX_READINGS];
        pthread_t th[2 + GQ_LS_DYN_MAX_READINGS];
        int started[2 + GQ_LS_DYN_MAX_READINGS] = {0};
        /* the moment-matched stiffness at the step, once for the model's basis and
        ** every further reading's (the same meshes; NULL: each computes its own) */
        double *kqt = nextra > 0 && !cfg->own_step_tables ? gq_ls_floquet_step_table(&d, Tp_s, npTp, sub, 1) : NULL;
        jb[nj++] = (basis_job){c, m, cfg, NULL, car, w_in, scale, &d, &k, st->sign, Tp_s, npTp, sub, 1, kqt, &bf[0], {0}, GQ_OK};
        if (two) jb[nj++] = (basis_job){c, m, cfg, NULL, car, w_in, scale, &d, &k, st->sign, Tp_s, npTp, sub, 2, NULL, &bf[1], {0}, GQ_OK};
        for (int r = 0; r < nextra; r++)
            jb[nj++] = (basis_job){c, m, cfg, &cfg->reach_supports[1 + r], car, w_in, scale, &d, &k, st->sign, Tp_s, npTp,
                                   sub, 1, kqt, &bf[2 + r], {0}, GQ_OK};
        for (int a = 1; a < nj && !cfg->serial_bases; a++)
            started[a] = pthread_create(&th[a], NULL, basis_job_run, &jb[a]) == 0;
        basis_job_run(&jb[0]);
        for (int a = 1; a < nj; a++) {
            if (started[a]) pthread_join(th[a], NULL);
            else basis_job_run(&jb[a]);
        }
        free(kqt);
        for (int a = 0; a < nj && !rc; a++)
            if (jb[a].rc) {
                rc = jb[a].rc;
                if (err) *err = jb[a].err;
            }
        if (rc) { slow_modes_free(&sm); goto done; }
        gq_ls_floquet_forces(&bf[0], bf[0].phase0_rad, 1.0, out->nt, out->F_N);
        out->n_steps = bf[0].n_steps + bf[1].n_steps;
        /* column right-hand sides: n_rhs counts the stages of both passes, n_cols the
        ** columns of both (the passes integrate nc1 and nc2 columns over the same steps) */
        out->n_rhs = (bf[0].n_rhs * bf[0].n_cols + bf[1].n_rhs * bf[1].n_cols) / 2;
        out->repeat_rel = bf[0].periodic_rel;
        out->n_shots = 0;
        slow_modes_free(&sm);
        goto post;
    }
    /* span past the window for the repeat measure: 4 mesh cycles of the slowest stage */
    long nrep = 0;
    if (cfg->repeat_check && out->window_exact) {
        nrep = (long)ceil(4.0 * tmax / out->dt_s);
        if (nrep > nw) nrep = nw;
        Frep = gq_calloc((size_t)nrep * nm, sizeof(double));
        if (!Frep) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
    }
    ode = gq_ode_alloc(2 * n, rhs, &d, cfg->rtol, cfg->atol, err);
    if (!ode) { rc = err ? err->code : GQ_ESOLVER; slow_modes_free(&sm); goto done; }
#define TO_Z() for (int a_ = 0; a_ < 2 * n; a_++) zb[a_] = y[a_] - d.ys[a_]
#define FROM_Z() for (int a_ = 0; a_ < 2 * n; a_++) y[a_] = zb[a_] + d.ys[a_]
    TO_Z();
    if ((rc = gq_ode_reset(ode, 0.0, zb, err))) { slow_modes_free(&sm); goto done; }
    if (out->t0_s > 0) {
        if ((rc = gq_ode_advance(ode, out->t0_s, zb, err))) { slow_modes_free(&sm); goto done; }
        FROM_Z();
    }
    {
        int shots = cfg->shooting && out->window_exact ? (cfg->max_shots > 0 ? cfg->max_shots : 4) : 1;
        double *z0 = gq_calloc(2 * (size_t)n, sizeof(double)), *zT = gq_calloc(2 * (size_t)n, sizeof(double));
        shoot_hist hist;
        memset(&hist, 0, sizeof hist);
        if (!z0 || !zT) rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        for (int shot = 0; shot < shots && !rc; shot++) {
            memcpy(z0, y, sizeof(double) * 2 * (size_t)n);
            for (long p = 0; p < out->nt + nrep && !rc; p++) {
                double t = out->t0_s + p * out->dt_s;
                if (t > 0) {
                    if ((rc = gq_ode_advance(ode, t, zb, err))) break;
                    FROM_Z();
                }
                if (p == nw) memcpy(zT, y, sizeof(double) * 2 * (size_t)n);
                double *F = p < out->nt ? out->F_N + (size_t)p * nm : Frep + (size_t)(p - out->nt) * nm;
                if (p < out->nt) out->t_s[p] = t;
                gq_errors_eval(d.D, d.nu, d.ncls, nm, w_in * t, d.delta, NULL);
                for (int e = 0; e < nm; e++) {
                    const gq_mesh *ms = &m->mesh[e];
                    double kt = gq_model_mesh_k(m, e, t * scale);
                    F[e] = st->sign[e] * kt * (bdot(ms, y) - d.delta[e]); /* eq. 32-33 */
                }
            }
            if (rc) break;
            out->n_shots = shot + 1;
            if (nrep > 0) out->repeat_rel = envelope_repeat(m, out, Frep, nw, nrep);
            if (shot < 8) out->repeat_shot[shot] = out->repeat_rel;
            if (shot + 1 >= shots || !(out->repeat_rel > cfg->repeat_tol)) break;
            /* not yet periodic: Newton step on the slow modes, restart one window later */
            shoot_correct(&sm, 2 * n, window, z0, zT, &hist);
            memcpy(y, zT, sizeof(double) * 2 * (size_t)n);
            out->t0_s += window;
            TO_Z();
            if ((rc = gq_ode_reset(ode, out->t0_s, zb, err))) break;
        }
        free(z0);
        free(zT);
    }
    slow_modes_free(&sm);
#undef TO_Z
#undef FROM_Z
    if (rc) goto done;
    out->n_rhs = gq_ode_num_rhs(ode);
    out->n_steps = gq_ode_num_steps(ode);
post:

    /* eq. 34-37 per stage and mesh kind, with the running maximum of every Pi */
    for (int j = 0; j < m->n_stages; j++) {
        int np = m->n_planets[j], a0 = first_mesh(m, j);
        double Tm = out->mesh_period_s[j];
        int ncyc = (int)floor(window / Tm + 1e-9);
        out->ncycle[j] = ncyc;
        out->pi_max[j] = 1.0;
        for (int kind = 0; kind < 2; kind++) {
            for (int i = 0; i < np; i++) out->pi[j][kind][i] = 1.0;
            if (ncyc < 1) continue;
            double *bm = gq_calloc((size_t)ncyc * np, sizeof(double));
            if (!bm) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
            out->b[j][kind] = bm;
            for (size_t a = 0; a < (size_t)ncyc * np; a++) bm[a] = -INFINITY;
            for (long p = 0; p < out->nt; p++) {
                long cyc = (long)floor((out->t_s[p] - out->t0_s) / Tm + 1e-12);
                if (cyc >= ncyc) continue;
                for (int i = 0; i < np; i++) {
                    double f = out->F_N[(size_t)p * nm + a0 + kind * np + i];
                    if (f > bm[cyc * np + i]) bm[cyc * np + i] = f;
                }
            }
            for (int cy = 0; cy < ncyc; cy++) {
                double sum = 0;
                for (int i = 0; i < np; i++) sum += bm[cy * np + i];
                for (int i = 0; i < np; i++) bm[cy * np + i] = np * bm[cy * np + i] / sum; /* eq. 34-35 */
            }
        }
        /* running maximum (eq. 36-37 over the cycles so far), at most 400 rows */
        int nrow = ncyc < 400 ? ncyc : 400;
        out->nconv[j] = nrow;
        double *cv = nrow > 0 ? gq_calloc((size_t)nrow * (1 + 2 * np), sizeof(double)) : NULL;
        if (nrow > 0 && !cv) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto done; }
        out->conv[j] = cv;
        int row = 0;
        for (int cy = 0; cy < ncyc; cy++) {
            for (int kind = 0; kind < 2; kind++)
                for (int i = 0; i < np; i++) {
                    double pv = fabs(out->b[j][kind][cy * np + i] - 1.0) + 1.0;  /* eq. 36-37 */
                    if (pv > out->pi[j][kind][i]) out->pi[j][kind][i] = pv;
                }
            if (row < nrow && (long)(cy + 1) * nrow >= (long)(row + 1) * ncyc) {
                double *rr = cv + (size_t)row * (1 + 2 * np);
                rr[0] = (cy + 1) * Tm;
                for (int kind = 0; kind < 2; kind++)
                    for (int i = 0; i < np; i++) rr[1 + kind * np + i] = out->pi[j][kind][i];
                row++;
            }
        }
        for (int kind = 0; kind < 2; kind++)
            for (int i = 0; i < np; i++)
                if (out->pi[j][kind][i] > out->pi_max[j]) out->pi_max[j] = out->pi[j][kind][i];
    }

done:
    gq_ode_free(ode);
    gq_ls_static_free(st);
    dyn_free(&d);
    free(Kb); free(Cb); free(K0); free(Km); free(Cm); free(y); free(rhs0); free(ipiv); free(Frep);
    if (rc) gq_ls_dynamic_out_clear(out);
    return rc;
}

/* -------------------------------------------------------------- analysis */

/* One scaled reading of dynamic_reachable_supports: "anisotropy:A" (every
** central member's x/y half-difference scaled by A), "sun:A", "ring:A" or
** "carrier:A" (that member of every stage alone; the others as in the model).
** A in hundredths (the reading's result key names them), 0 <= A <= 4 (0 < A
** for anisotropy: isotropic says 0), A != 1 (1 is the model), and every
** scaled pair kbar +/- A dk must stay positive. */
static int dyn_scaled_reading(const gq_ini *ini, const gq_case *c, int line, const char *key, const char *word,
                              int len, const char *p, gq_ls_supports *r, gq_error *err)
{
    static const struct { const char *w; unsigned mask; } fam[] = {
        {"anisotropy:", 0}, {"sun:", GQ_LS_ANISO_BIT(GQ_MEMBER_SUN)},
        {"ring:", GQ_LS_ANISO_BIT(GQ_MEMBER_RING)}, {"carrier:", GQ_LS_ANISO_BIT(GQ_MEMBER_CARRIER)}};
    for (size_t f = 0; f < sizeof fam / sizeof fam[0]; f++) {
        size_t wl = strlen(fam[f].w);
        if (strncmp(word, fam[f].w, wl) != 0) continue;
        char *end = NULL;
        double a = strtod(word + wl, &end);
        if (end == word + wl || *end != 0 || !(a >= 0 && a <= 4) || (f == 0 && a == 0))
            return gq_error_set(err, GQ_EINPUT, ini->path, line, key,
                                "bad reading '%.*s': A must be a number in %s 4 (the fraction of the "
                                "model's x/y support half-difference kept)", len, p, f ? "[0," : "(0,");
        if (fabs(100 * a - nearbyint(100 * a)) > 1e-9)
            return gq_error_set(err, GQ_EINPUT, ini->path, line, key,
                                "bad reading '%.*s': give A in hundredths (its result key names them)", len, p);
        if (nearbyint(100 * a) == 100)
            return gq_error_set(err, GQ_EINPUT, ini->path, line, key,
                                "bad reading '%.*s': A = 1 is the model reading", len, p);
        static const char *const mw[4] = {"sun", "planet", "ring", "carrier"};
        for (int j = 0; j < c->n_stages; j++)
            for (int mem = 0; mem < 4; mem++) {
                if (mem == GQ_MEMBER_PLANET || (fam[f].mask && !(fam[f].mask & GQ_LS_ANISO_BIT(mem)))) continue;
                const gq_stage_case *s = &c->stage[j];
                double kx = mem == GQ_MEMBER_SUN ? s->k_sx : mem == GQ_MEMBER_RING ? s->k_rx : s->k_cx;
                double ky = mem == GQ_MEMBER_SUN ? s->k_sy : mem == GQ_MEMBER_RING ? s->k_ry : s->k_cy;
                double kbar = 0.5 * (kx + ky), dk = 0.5 * fabs(kx - ky);
                if (dk > 0 && !(kbar - a * dk > 0))
                    return gq_error_set(err, GQ_EINPUT, ini->path, line, key,
                                        "bad reading '%.*s': stage %d's %s bearing would get k = %g N/m "
                                        "(kbar - A |k_x - k_y| / 2 must stay > 0)", len, p, j + 1, mw[mem],
                                        kbar - a * dk);
            }
        r->reading = GQ_LS_SUPPORTS_ISOTROPIC;
        r->anisotropy = nearbyint(100 * a) / 100;
        r->aniso_members = fam[f].mask;
        return GQ_OK;
    }
    return gq_error_set(err, GQ_EINPUT, ini->path, line, key,
                        "bad reading '%.*s': expected model, isotropic, anisotropy:A (every sun, ring and "
                        "carrier), sun:A, ring:A or carrier:A (that member of every stage alone), A the "
                        "fraction of the model's x/y support half-difference kept (rigid and floating are "
                        "static readings)", len, p);
}

int gq_ls_dynamic_cfg_parse(gq_ini *ini, const gq_case *c, gq_ls_dynamic_cfg *cfg, gq_error *err)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->speed_scale = 1.0;
    int rc;
    cfg->window_auto = gq_ini_find(ini, "loadshare", "dynamic_revs") == NULL;
    cfg->transient_auto = gq_ini_find(ini, "loadshare", "transient") == NULL &&
                          gq_ini_find(ini, "loadshare", "transient_s") == NULL &&
                          gq_ini_find(ini, "loadshare", "transient_ms") == NULL;
    static const char *const yn[] = {"no", "yes", NULL};
    static const char *const steady[] = {"march", "shooting", NULL};
    static const char *const solvers[] = {"floquet", "arkode", NULL};
    if ((rc = gq_errors_parse(ini, c, &cfg->errors, err)) ||
        (rc = gq_ini_get_real(ini, "loadshare", "dynamic_revs", GQ_DIM_NONE, GQ_POS, 1.0, &cfg->revs, err)) ||
        (rc = gq_ini_get_real(ini, "loadshare", "transient", GQ_DIM_TIME, GQ_NONNEG, 0.0, &cfg->transient_s, err)) ||
        (rc = gq_ini_get_real(ini, "loadshare", "transient_decays", GQ_DIM_NONE, GQ_POS, 5.0,
                              &cfg->transient_decays, err)) ||
        (rc = gq_ini_get_real(ini, "loadshare", "max_window", GQ_DIM_TIME, GQ_POS, 20.0, &cfg->max_window_s, err)) ||
        (rc = gq_ini_get_choice(ini, "loadshare", "repeat_check", 0, yn, 1, &cfg->repeat_check, err)) ||
        (rc = gq_ini_get_choice(ini, "loadshare", "steady", 0, steady, 1, &cfg->shooting, err)) ||
        (rc = gq_ini_get_int(ini, "loadshare", "max_shots", 0, 1, 100, 3, &cfg->max_shots, err)) ||
        (rc = gq_ini_get_real(ini, "loadshare", "repeat_tol", GQ_DIM_NONE, GQ_POS, 1e-4, &cfg->repeat_tol, err)) ||
        (rc = gq_ini_get_int(ini, "loadshare", "dynamic_phase_samples", 0, 0, 100000, 0, &cfg->phase_samples, err)) ||
        (rc = gq_ini_get_real(ini, "loadshare", "rtol", GQ_DIM_NONE, GQ_POS, 1e-5, &cfg->rtol, err)) ||
        (rc = gq_ini_get_real(ini, "loadshare", "atol", GQ_DIM_NONE, GQ_POS, 1e-11, &cfg->atol, err)) ||
        (rc = gq_ini_get_int(ini, "loadshare", "samples_per_cycle", 0, 4, 10000, 32, &cfg->samples_per_cycle, err)) ||
        (rc = gq_ini_get_real(ini, "loadshare", "support_zeta", GQ_DIM_NONE, GQ_NONNEG,
                              c->damping.modal_zeta, &cfg->support_zeta, err)) ||
        (rc = gq_ini_get_int(ini, "loadshare", "force_cycles", 0, 1, 1000000, 5, &cfg->force_cycles, err)) ||
        (rc = gq_ini_get_choice(ini, "loadshare", "dynamic_solver", 0, solvers, GQ_LS_SOLVER_FLOQUET,
                                &cfg->solver, err)) ||
        (rc = gq_ini_get_int(ini, "loadshare", "floquet_substeps", 0, 1, 64, 1, &cfg->substeps, err)) ||
        (rc = gq_ini_get_int(ini, "loadshare", "floquet_samples_per_step", 0, 1, 8, 1, &cfg->samples_per_step, err)) ||
        (rc = gq_ini_get_choice(ini, "loadshare", "dynamic_intervals", 0, yn, 1, &cfg->intervals, err)) ||
        (rc = gq_ini_get_int(ini, "loadshare", "dynamic_interval_evals", 0, 1, 100000, 32,
                             &cfg->interval_max_eval, err)))
        return rc;
    cfg->estimate_unum = 1;
    if ((rc = gq_ls_static_cfg_parse(ini, c, &cfg->st, err))) return rc;   /* the calibration's conditioning */
    if (!(cfg->support_zeta < 1)) {
        const gq_ini_entry *e = gq_ini_find(ini, "loadshare", "support_zeta");
        return gq_error_set(err, GQ_EINPUT, ini->path, e ? e->line : 0, "loadshare.support_zeta",
                            "damping ratio must be in [0, 1) (got %g)", cfg->support_zeta);
    }
    double tr[3];
    int ntr = 0;
    if ((rc = gq_ini_get_reals(ini, "loadshare", "torque_range", GQ_DIM_TORQUE, GQ_POS, 3, tr, &ntr, err)))
        return rc;
    if (ntr == 2) {
        cfg->torque_range_Nm[0] = tr[0] < tr[1] ? tr[0] : tr[1];
        cfg->torque_range_Nm[1] = tr[0] < tr[1] ? tr[1] : tr[0];
    }
    /* support readings of the reachable set's model class: the model's first, always */
    cfg->n_reach_supports = 1;
    cfg->reach_supports[0] = (gq_ls_supports){1, 0, GQ_LS_SUPPORTS_MODEL, 0, 1.0, 0};
    {
        const char *list = NULL;
        if ((rc = gq_ini_get_str(ini, "loadshare", "dynamic_reachable_supports", 0, NULL, &list, err)))
            return rc;
        const gq_ini_entry *en = gq_ini_find(ini, "loadshare", "dynamic_reachable_supports");
        const char *key = "loadshare.dynamic_reachable_supports";
        int n = 0;
        for (const char *p = list ? list : ""; *p;) {
            while (*p == ' ' || *p == '\t' || *p == ',') p++;
            if (!*p) break;
            const char *q = p;
            while (*q && *q != ',' && *q != ' ' && *q != '\t') q++;
            int len = (int)(q - p);
            gq_ls_supports r = {1, 0, GQ_LS_SUPPORTS_ISOTROPIC, 0, 0.0, 0};
            char word[40] = "";
            if (len < (int)sizeof word) memcpy(word, p, (size_t)len);
            if (strcmp(word, "model") == 0) r = cfg->reach_supports[0];
            else if (strcmp(word, "isotropic") == 0) r.anisotropy = 0.0;
            else if ((rc = dyn_scaled_reading(ini, c, en ? en->line : 0, key, word, len, p, &r, err)))
                return rc;
            n++;
            for (int a = 0; a < cfg->n_reach_supports; a++)
                if (cfg->reach_supports[a].reading == r.reading && cfg->reach_supports[a].anisotropy == r.anisotropy &&
                    cfg->reach_supports[a].aniso_members == r.aniso_members) {
                    if (r.reading == GQ_LS_SUPPORTS_MODEL) goto next;   /* the model reading is always there */
                    return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0, key,
                                        "reading '%.*s' given twice", len, p);
                }
            if (cfg->n_reach_supports >= GQ_LS_DYN_MAX_READINGS)
                return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0, key,
                                    "at most %d readings, the model's included", GQ_LS_DYN_MAX_READINGS);
            cfg->reach_supports[cfg->n_reach_supports++] = r;
        next:
            p = q;
        }
        if (list && n == 0) return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0, key, "no reading given");
    }
    /* which admissible extremes gearqual fit-supports writes as readings */
    cfg->n_fit = 2;
    cfg->fit_members[0] = cfg->fit_members[1] = 0;
    cfg->fit_dir[0] = -1;
    cfg->fit_dir[1] = 1;
    {
        const char *list = NULL;
        if ((rc = gq_ini_get_str(ini, "loadshare", "dynamic_reachable_supports_fit", 0, NULL, &list, err)))
            return rc;
        const gq_ini_entry *en = gq_ini_find(ini, "loadshare", "dynamic_reachable_supports_fit");
        const char *key = "loadshare.dynamic_reachable_supports_fit";
        static const char *const fam[4] = {"anisotropy", "sun", "ring", "carrier"};
        static const unsigned famask[4] = {0, GQ_LS_ANISO_BIT(GQ_MEMBER_SUN), GQ_LS_ANISO_BIT(GQ_MEMBER_RING),
                                           GQ_LS_ANISO_BIT(GQ_MEMBER_CARRIER)};
        if (list) cfg->n_fit = 0;
        for (const char *p = list ? list : ""; *p;) {
            while (*p == ' ' || *p == '\t' || *p == ',') p++;
            if (!*p) break;
            const char *q = p;
            while (*q && *q != ',' && *q != ' ' && *q != '\t') q++;
            int len = (int)(q - p), f = -1, dir = 0;
            char word[40] = "";
            if (len < (int)sizeof word) memcpy(word, p, (size_t)len);
            char *colon = strchr(word, ':');
            if (colon) {
                *colon = 0;
                for (int a = 0; a < 4; a++)
                    if (strcmp(word, fam[a]) == 0) f = a;
                dir = strcmp(colon + 1, "min") == 0 ? -1 : strcmp(colon + 1, "max") == 0 ? 1 : 0;
            }
            if (f < 0 || dir == 0)
                return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0, key,
                                    "bad item '%.*s': expected FAMILY:min or FAMILY:max, FAMILY one of "
                                    "anisotropy, sun, ring, carrier", len, p);
            for (int a = 0; a < cfg->n_fit; a++)
                if (cfg->fit_members[a] == famask[f] && cfg->fit_dir[a] == dir)
                    return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0, key,
                                        "item '%.*s' given twice", len, p);
            if (cfg->n_fit >= GQ_LS_DYN_MAX_READINGS - 1)
                return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0, key,
                                    "at most %d items (the model's reading is always there)",
                                    GQ_LS_DYN_MAX_READINGS - 1);
            cfg->fit_members[cfg->n_fit] = famask[f];
            cfg->fit_dir[cfg->n_fit++] = dir;
            p = q;
        }
        if (list && cfg->n_fit == 0)
            return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0, key, "no item given");
    }
    /* [supports.J]: the frame of each central member's lateral support */
    static const char *const frames[] = {"carrier", "housing", "carrier.1", "carrier.2",
                                         "carrier.3", "carrier.4", NULL};
    static const char *const member[3] = {"sun", "ring", "carrier"};
    for (int j = 0; j < c->n_stages; j++) {
        char sec[32];
        snprintf(sec, sizeof sec, "supports.%d", j + 1);
        for (int mem = 0; mem < 3; mem++) {
            /* defaults: the ring and the carrier sit in the housing; the sun of
            ** stage 1 in the housing (motor bearings), a later sun on the
            ** previous stage's carrier, which drives it */
            int def = (mem == 0 && j > 0) ? GQ_FRAME_CARRIER_OF(j - 1) : GQ_FRAME_HOUSING;
            int v;
            if ((rc = gq_ini_get_choice(ini, sec, member[mem], 0, frames, def, &v, err))) return rc;
            if (v >= 2 && v - 2 >= c->n_stages) {
                const gq_ini_entry *e = gq_ini_find(ini, sec, member[mem]);
                char key[48];
                snprintf(key, sizeof key, "%s.%s", sec, member[mem]);
                return gq_error_set(err, GQ_EINPUT, ini->path, e ? e->line : 0, key,
                                    "'%s': the case has %d stage(s)", frames[v], c->n_stages);
            }
            if (v == GQ_FRAME_CARRIER_OF(j)) v = GQ_FRAME_OWN_CARRIER;
            cfg->support_frame[j][mem] = v;
        }
    }
    return GQ_OK;
}

/* ------------------------------------------------------------ intervals */

/* The quantities with intervals, per stage: sJ_max, sJ_sun_max, sJ_ring_max,
** sJ_sun_pi_i, sJ_ring_pi_i. */
#define QPER(np) (3 + 2 * (np))
#define GQ_ERR_MAX_SOURCES_DYN (GQ_MAX_STAGES * (3 + GQ_MAX_PLANETS))

static int n_quant(const gq_model *m)
{
    int n = 0;
    for (int j = 0; j < m->n_stages; j++) n += QPER(m->n_planets[j]);
    return n;
}

static void quant_values(const gq_model *m, double pi[GQ_MAX_STAGES][2][GQ_MAX_PLANETS], double *q)
{
    int a = 0;
    for (int j = 0; j < m->n_stages; j++) {
        int np = m->n_planets[j];
        double mx[2] = {1, 1};
        for (int kind = 0; kind < 2; kind++)
            for (int i = 0; i < np; i++)
                if (pi[j][kind][i] > mx[kind]) mx[kind] = pi[j][kind][i];
        q[a++] = mx[0] > mx[1] ? mx[0] : mx[1];
        q[a++] = mx[0];
        q[a++] = mx[1];
        for (int kind = 0; kind < 2; kind++)
            for (int i = 0; i < np; i++) q[a++] = pi[j][kind][i];
    }
}

static void quant_name(const gq_model *m, int idx, char *buf, size_t n)
{
    for (int j = 0; j < m->n_stages; j++) {
        int np = m->n_planets[j];
        if (idx < QPER(np)) {
            if (idx == 0) snprintf(buf, n, "loadshare_dynamic.s%d_max", j + 1);
            else if (idx < 3) snprintf(buf, n, "loadshare_dynamic.s%d_%s_max", j + 1, idx == 1 ? "sun" : "ring");
            else {
                int k = (idx - 3) / np, i = (idx - 3) % np;
                snprintf(buf, n, "loadshare_dynamic.s%d_%s_pi_%d", j + 1, k ? "ring" : "sun", i + 1);
            }
            return;
        }
        idx -= QPER(np);
    }
    snprintf(buf, n, "?");
}

/* eq. 34-37 from a force record F (layout of o->F_N, the window of o). */
/* pi_of_forces on the samples p of o (times o->t_s[p]) with their forces at
** F[p * fstride * n_mesh] (fstride 2: every other row of a record) */
static void pi_of_forces_strided(const gq_model *m, const gq_ls_dynamic_out *o, const double *F, int fstride,
                                 double pi[GQ_MAX_STAGES][2][GQ_MAX_PLANETS])
{
    int nm = o->n_mesh;
    for (int j = 0; j < m->n_stages; j++) {
        int np = m->n_planets[j], a0 = first_mesh(m, j), ncyc = o->ncycle[j];
        double Tm = o->mesh_period_s[j];
        for (int kind = 0; kind < 2; kind++) {
            for (int i = 0; i < np; i++) pi[j][kind][i] = 1.0;
            double bm[GQ_MAX_PLANETS];
            long cur = -1;
            for (long p = 0; p <= o->nt; p++) {
                long cyc = p < o->nt ? (long)floor((o->t_s[p] - o->t0_s) / Tm + 1e-12) : -2;
                if (cyc != cur) {
                    if (cur >= 0 && cur < ncyc) {
                        double sum = 0;
                        for (int i = 0; i < np; i++) sum += bm[i];
                        for (int i = 0; i < np; i++) {
                            double pv = fabs(np * bm[i] / sum - 1.0) + 1.0;   /* eq. 34-37 */
                            if (pv > pi[j][kind][i]) pi[j][kind][i] = pv;
                        }
                    }
                    cur = cyc;
                    for (int i = 0; i < np; i++) bm[i] = -INFINITY;
                }
                if (p == o->nt) break;
                for (int i = 0; i < np; i++) {
                    double f = F[(size_t)p * fstride * nm + a0 + kind * np + i];
                    if (f > bm[i]) bm[i] = f;
                }
            }
        }
    }
}

static void pi_of_forces(const gq_model *m, const gq_ls_dynamic_out *o, const double *F,
                         double pi[GQ_MAX_STAGES][2][GQ_MAX_PLANETS])
{
    pi_of_forces_strided(m, o, F, 1, pi);
}

/* The phases of every eccentricity with a nonzero amplitude (sun, ring,
** carrier, each planet of each stage): pointers into e. */
static int phase_slots(gq_errors *e, const gq_model *m, double **slot)
{
    int n = 0;
    for (int j = 0; j < m->n_stages && j < e->n_stages; j++) {
        gq_stage_errors *s = &e->stage[j];
        if (s->sun.e_m > 0) slot[n++] = &s->sun.phase_rad;
        if (s->ring.e_m > 0) slot[n++] = &s->ring.phase_rad;
        if (s->carrier.e_m > 0) slot[n++] = &s->carrier.phase_rad;
        for (int i = 0; i < m->n_planets[j]; i++)
            if (s->planet[i].e_m > 0) slot[n++] = &s->planet[i].phase_rad;
    }
    return n;
}

/* Sampled intervals. Phase sets k = 1..N: phase_s = 2 pi frac(k alpha_s),
** alpha_s = frac(sqrt(prime_s)) (an additive low-discrepancy sequence), each
** a full run of the analysis. The record is linear in the torque and the
** errors, F = (T / T0) F_T + F_err, so one run without errors (F_T) gives
** every torque of torque_range at no further integration (7 torques,
** geometric). Q_phase_interval is over the case's phases and the N sets at
** the case's torque, Q_reachable over the same sets and the torques: sampled
** ranges, so lower bounds of the true ones. */
static int dyn_intervals(const gq_case *c, const gq_model *m, const gq_ls_dynamic_cfg *cfg,
                         const gq_ls_dynamic_out *o, gq_results *res, gq_error *err)
{
    int nq = n_quant(m), N = cfg->phase_samples, rc = GQ_OK;
    double *ph = gq_calloc((size_t)nq * 2, sizeof(double)), *re = gq_calloc((size_t)nq * 2, sizeof(double));
    double *q = gq_calloc((size_t)nq, sizeof(double));
    size_t nf = (size_t)o->nt * o->n_mesh;
    double *Fmix = gq_calloc(nf, sizeof(double));
    if (!ph || !re || !q || !Fmix) {
        free(ph); free(re); free(q); free(Fmix);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare_dynamic: out of memory");
    }
    double pi[GQ_MAX_STAGES][2][GQ_MAX_PLANETS];
    memcpy(pi, o->pi, sizeof pi);
    quant_values(m, pi, q);
    for (int a = 0; a < nq; a++) ph[2 * a] = ph[2 * a + 1] = re[2 * a] = re[2 * a + 1] = q[a];
    /* the torque-only record */
    double T0 = c->input_torque_Nm, tq[7];
    int ntq = 0;
    gq_ls_dynamic_out oT;
    memset(&oT, 0, sizeof oT);
    int torque = cfg->torque_range_Nm[1] > 0 && o->window_exact &&
                 (cfg->torque_range_Nm[0] != T0 || cfg->torque_range_Nm[1] != T0);
    if (torque) {
        gq_ls_dynamic_cfg c0 = *cfg;
        memset(&c0.errors, 0, sizeof c0.errors);
        c0.errors.n_stages = cfg->errors.n_stages;
        /* the same window (a multiple of the torque-only system period) */
        gq_kinematics kk;
        if ((rc = gq_kinematics_from_case(c, m, &kk, err))) goto out;
        c0.window_auto = 0;
        c0.revs = o->window_s * kk.carrier[0] * c->input_speed_rad_s *
                  (cfg->speed_scale > 0 ? cfg->speed_scale : 1.0) / (2.0 * GQ_PI);
        if ((rc = gq_ls_dynamic_run(c, m, &c0, &oT, err))) goto out;
        if (oT.nt != o->nt) torque = 0;
        for (int a = 0; a < 7 && torque; a++)
            tq[ntq++] = cfg->torque_range_Nm[0] *
                        pow(cfg->torque_range_Nm[1] / cfg->torque_range_Nm[0], a / 6.0);
    }
    static const int primes[] = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53,
                                 59, 61, 67, 71, 73, 79, 83, 89, 97, 101, 103, 107, 109, 113,
                                 127, 131, 137, 139, 149, 151, 157, 163, 167, 173, 179, 181};
    for (int k = 0; k <= N && !rc; k++) {
        gq_ls_dynamic_cfg ck = *cfg;
        ck.phase_samples = 0;
        const gq_ls_dynamic_out *ok = o;
        gq_ls_dynamic_out ow;
        memset(&ow, 0, sizeof ow);
        if (k > 0) {
            double *slot[GQ_ERR_MAX_SOURCES_DYN];
            int ns = phase_slots(&ck.errors, m, slot);
            for (int s2 = 0; s2 < ns; s2++) {
                double al = sqrt((double)primes[s2 % 42]);
                al -= floor(al);
                double f = k * al + 0.5 * (s2 / 42);
                *slot[s2] = 2.0 * GQ_PI * (f - floor(f));
            }
            if ((rc = gq_ls_dynamic_run(c, m, &ck, &ow, err))) break;
            ok = &ow;
            memcpy(pi, ow.pi, sizeof pi);
            quant_values(m, pi, q);
            for (int a = 0; a < nq; a++) {
                if (q[a] < ph[2 * a]) ph[2 * a] = q[a];
                if (q[a] > ph[2 * a + 1]) ph[2 * a + 1] = q[a];
                if (q[a] < re[2 * a]) re[2 * a] = q[a];
                if (q[a] > re[2 * a + 1]) re[2 * a + 1] = q[a];
            }
        }
        if (torque && ok->nt == o->nt) {
            for (int t = 0; t < ntq; t++) {
                double sc = tq[t] / T0;
                for (size_t a = 0; a < nf; a++) Fmix[a] = ok->F_N[a] + (sc - 1.0) * oT.F_N[a];
                pi_of_forces(m, o, Fmix, pi);
                quant_values(m, pi, q);
                for (int a = 0; a < nq; a++) {
                    if (q[a] < re[2 * a]) re[2 * a] = q[a];
                    if (q[a] > re[2 * a + 1]) re[2 * a + 1] = q[a];
                }
            }
        }
        gq_ls_dynamic_out_clear(&ow);
    }
    for (int a = 0; a < nq && !rc; a++) {
        char key[GQ_KEY_LEN], base[64];
        quant_name(m, a, base, sizeof base);
        snprintf(key, sizeof key, "%s_phase_interval", base);
        rc = gq_results_put_vector(res, key, "-", 2, ph + 2 * a, err);
        snprintf(key, sizeof key, "%s_reachable", base);
        if (!rc) rc = gq_results_put_vector(res, key, "-", 2, re + 2 * a, err);
    }
    if (!rc) {
        char text[600];
        snprintf(text, sizeof text,
                 "sampled: the case's phases and %d phase sets of every eccentricity (additive "
                 "low-discrepancy sequence), each a full run; reachable also over %d input torques "
                 "in [%.4g, %.4g] N m (by linearity in the torque), the dynamic supports as in the "
                 "model: lower bounds of the true ranges", N, torque ? ntq : 1,
                 torque ? cfg->torque_range_Nm[0] : T0, torque ? cfg->torque_range_Nm[1] : T0);
        rc = gq_results_put_text(res, "loadshare_dynamic.interval_method", text, err);
    }
out:
    gq_ls_dynamic_out_clear(&oT);
    free(ph); free(re); free(q); free(Fmix);
    return rc;
}

/* ------------------------------------------- reachable sets (superposition) */

/* Every dynamic coefficient is a function of the source phases phi and of
** the input torque T through the Floquet basis: F = (T / T0) F_T + sum_g
** Re(e^{i phi_g} mu_g^m P_g), and the coefficients depend on F / (T / T0)
** only, i.e. on the errors scaled by s = T0 / T. The model class of the
** reachable set: every phase of every eccentricity, T in torque_range (the
** case's torque when none), the supports of every reading of
** dynamic_reachable_supports (model; isotropic), frames as in the model.
**   inner bound  [min, max] of each coefficient over the evaluated inputs
**                (values that admissible inputs reach): per stage, NLopt's
**                LN_SBPLX from the best of the case's phases and 8
**                low-discrepancy phase sets, maximising the stage's
**                coefficient at the smallest and the case's torque and
**                minimising it at the largest and the case's torque; every
**                evaluation updates every coefficient of the stage;
**   outer bound  rigorous: with R = sum_g |P_g| (triangle inequality) every
**                force lies in [F_T - s R, F_T + s R] for any phases, so
**                b_i <= N U_i / (U_i + sum_{j != i} L_j) per cycle (U, L the
**                bounds of the cycle peaks); it grows with s, so the smallest
**                torque bounds the whole range. Lower outer bound: the
**                certificate of loadshare_cert.c (a weighted average over
**                cycles of affine minorants of the cycle deviations, valid
**                for every phase and every torque of the range), else 1.
** Evaluations use only the samples that can hold a cycle's peak for some
** phase (upper bound >= the largest lower bound of the cycle): exact. */
typedef struct dyn_eval {
    const gq_model *m;
    const gq_ls_dynamic_out *o;
    const ls_basis *b;
    int j, np, ncyc, nper;
    double s;
    long *cstart;               /* (kind, planet, cycle) -> first candidate; 2 np ncyc + 1 */
    long *cp;                   /* candidate sample */
    /* the basis at the candidates, packed for the evaluations by columns
    ** (column k of candidate a at cd[k * ncand + a]): column 0 the torque
    ** force, then Re, Im of every error group's force (cw columns); the
    ** candidates in runs of one parametric period: run r is [ra[r], ra[r + 1])
    ** in period rm[r]; fv[a] the force of the current evaluation */
    double *cd, *fv;
    long ncand, *ra;
    int *rm, nrun, cw;
    double *w;                  /* nper x 2 (ng - 1): cos, sin of the weights of the current evaluation */
    int target, maximise;       /* quantity of the stage and direction of the search */
    double *lo, *hi;            /* the stage's quantities: evaluated range */
    double *plo, *phi_;         /* at the case's torque (phase interval) */
    double *arg_lo, *arg_hi;    /* phases (nsrc) and the scale at the extreme of each quantity: nq x (nsrc + 1) */
    int nsrc;
    long n_eval;
} dyn_eval;

/* The force of every candidate at the current weights: fv[a] = torque force
** + s sum_g (cos w_g Re P_g - sin w_g Im P_g), the groups summed in order;
** by runs of one period and blocks of candidates (vectorised over them). */
static void dyn_forces(dyn_eval *v)
{
    long n = v->ncand;
    int nw = v->cw - 1;
    double x[256];
    for (int r = 0; r < v->nrun; r++) {
        const double *w = v->w + (size_t)v->rm[r] * nw;
        for (long a0 = v->ra[r]; a0 < v->ra[r + 1]; a0 += 256) {
            int nb = (int)(v->ra[r + 1] - a0 < 256 ? v->ra[r + 1] - a0 : 256);
            for (int a = 0; a < nb; a++) x[a] = 0;
            for (int g = 0; g < nw; g += 2) {
                const double *re = v->cd + (size_t)(1 + g) * n + a0, *im = re + n;
                double wr = w[g], wi = w[g + 1];
#pragma omp simd
                for (int a = 0; a < nb; a++) x[a] += wr * re[a] - wi * im[a];
            }
            const double *c0 = v->cd + a0;
            double *f = v->fv + a0;
#pragma omp simd
            for (int a = 0; a < nb; a++) f[a] = c0[a] + v->s * x[a];
        }
    }
}

/* One parametric period by mesh (each mesh's samples contiguous, as the
** searches read them cycle by cycle): the torque group's force T(pp, e) =
** Re P_0 at Rt[e np + pp], and R(pp, e) = sum over the error groups of |P_g|
** (the triangle inequality; summed group by group) at Rt[(n_mesh + e) np + pp]. */
static double *dyn_bound_table(const ls_basis *b)
{
    size_t np = (size_t)b->np, nm = (size_t)b->n_mesh;
    double *Rt = gq_calloc(2 * np * nm, sizeof(double));
    if (!Rt) return NULL;
    double *T = Rt, *R = Rt + np * nm;
    for (size_t pp = 0; pp < np; pp++)
        for (size_t e = 0; e < nm; e++) T[e * np + pp] = creal(b->P[pp * nm + e]);
    for (int g = 1; g < b->ng; g++) {
        const double complex *Pg = b->P + (size_t)g * np * nm;
        for (size_t pp = 0; pp < np; pp++)
            for (size_t e = 0; e < nm; e++) R[e * np + pp] += cabs(Pg[pp * nm + e]);
    }
    return Rt;
}
#define dyn_bound_T(b, pp, e) (Rt[(size_t)(e) * (b)->np + (pp)])
#define dyn_bound_R(b, pp, e) (Rt[((size_t)(b)->n_mesh + (e)) * (b)->np + (pp)])

/* sample range of cycle cy of the stage: [p0, p1) */
static void cycle_samples(const gq_ls_dynamic_out *o, int j, int cy, long *p0, long *p1)
{
    double Tm = o->mesh_period_s[j];
    *p0 = (long)ceil(cy * Tm / o->dt_s - 1e-9);
    *p1 = (long)ceil((cy + 1) * Tm / o->dt_s - 1e-9);
    if (*p1 > o->nt - 1) *p1 = o->nt - 1;
}

static int dyn_eval_init(dyn_eval *v, const gq_model *m, const gq_ls_dynamic_out *o, const ls_basis *b,
                         const double *Rt, int j, double s)
{
    v->m = m; v->o = o; v->b = b; v->j = j; v->s = s;
    v->np = m->n_planets[j];
    v->ncyc = o->ncycle[j];
    v->nper = (int)((o->nt - 1 + b->np - 1) / b->np);
    int np = v->np, a0 = first_mesh(m, j);
    size_t ng = (size_t)2 * np * v->ncyc;
    v->cstart = gq_calloc(ng + 1, sizeof(long));
    v->cw = 1 + 2 * (b->ng - 1);
    v->w = gq_calloc((size_t)v->nper * (v->cw - 1) + 1, sizeof(double));
    if (!v->cstart || !v->w) return GQ_ENOMEM;
    size_t cap = 1024, n = 0;
    v->cp = gq_calloc(cap, sizeof(long));
    if (!v->cp) return GQ_ENOMEM;
    for (int kind = 0; kind < 2; kind++)
        for (int i = 0; i < np; i++)
            for (int cy = 0; cy < v->ncyc; cy++) {
                int e = a0 + kind * np + i;
                long p0, p1;
                cycle_samples(o, j, cy, &p0, &p1);
                double lmax = -INFINITY;
                long pp0 = p0 % b->np;   /* p % np, stepped along (no division per sample) */
                for (long p = p0, pp = pp0; p < p1; p++, pp = pp + 1 == b->np ? 0 : pp + 1) {
                    double l = dyn_bound_T(b, pp, e) - s * dyn_bound_R(b, pp, e);
                    if (l > lmax) lmax = l;
                }
                v->cstart[((size_t)kind * np + i) * v->ncyc + cy] = (long)n;
                for (long p = p0, pp = pp0; p < p1; p++, pp = pp + 1 == b->np ? 0 : pp + 1) {
                    double u = dyn_bound_T(b, pp, e) + s * dyn_bound_R(b, pp, e);
                    if (u < lmax) continue;
                    if (n == cap) {
                        long *x = realloc(v->cp, 2 * cap * sizeof(long));
                        if (!x) return GQ_ENOMEM;
                        v->cp = x;
                        cap *= 2;
                    }
                    v->cp[n++] = p;
                }
            }
    v->cstart[ng] = (long)n;
    v->ncand = (long)n;
    v->cd = gq_ls_alloc_large((n * v->cw + 1) * sizeof(double));   /* written in full below */
    v->fv = gq_calloc(n + 1, sizeof(double));
    v->ra = gq_calloc(n + 2, sizeof(long));
    v->rm = gq_calloc(n + 1, sizeof(int));
    if (!v->cd || !v->fv || !v->ra || !v->rm) return GQ_ENOMEM;
    v->nrun = 0;
    for (size_t a = 0; a < n; a++) {
        int m = (int)(v->cp[a] / b->np);
        if (a == 0 || m != v->rm[v->nrun - 1]) {
            v->ra[v->nrun] = (long)a;
            v->rm[v->nrun++] = m;
        }
    }
    v->ra[v->nrun] = (long)n;
    /* group by group: each group's record is read in sample order */
    for (int g = 0; g < b->ng; g++)
        for (int kind = 0; kind < 2; kind++)
            for (int i = 0; i < np; i++) {
                int e = a0 + kind * np + i;
                size_t c0 = ((size_t)kind * np + i) * v->ncyc;
                for (long a = v->cstart[c0]; a < v->cstart[c0 + v->ncyc]; a++) {
                    long p = v->cp[a], pp = p % b->np;
                    double complex P = b->P[((size_t)g * b->np + pp) * b->n_mesh + e];
                    if (g == 0) v->cd[a] = creal(P);
                    else {
                        v->cd[(size_t)(2 * g - 1) * n + a] = creal(P);
                        v->cd[(size_t)(2 * g) * n + a] = cimag(P);
                    }
                }
            }
    return GQ_OK;
}

static void dyn_eval_free(dyn_eval *v)
{
    free(v->cstart); free(v->cp); free(v->cd); free(v->fv); free(v->ra); free(v->rm); free(v->w);
}

/* The stage's quantities (quant_values order) at phases phi[nsrc]. */
static void dyn_eval_q(dyn_eval *v, const double *phi, double *q)
{
    const ls_basis *b = v->b;
    int np = v->np;
    for (int g = 1; g < b->ng; g++) {
        double ph = b->g[g].src >= 0 ? phi[b->g[g].src] : 0.0, th = b->g[g].nu * b->w_in * b->Tp_s;
        for (int m = 0; m < v->nper; m++) {
            v->w[(size_t)m * (v->cw - 1) + 2 * (g - 1)] = cos(ph + m * th);
            v->w[(size_t)m * (v->cw - 1) + 2 * (g - 1) + 1] = sin(ph + m * th);
        }
    }
    dyn_forces(v);
    double pi[2][GQ_MAX_PLANETS];
    for (int kind = 0; kind < 2; kind++) {
        for (int i = 0; i < np; i++) pi[kind][i] = 1.0;
        for (int cy = 0; cy < v->ncyc; cy++) {
            double pk[GQ_MAX_PLANETS], sum = 0;
            for (int i = 0; i < np; i++) {
                size_t c = ((size_t)kind * np + i) * v->ncyc + cy;
                pk[i] = -INFINITY;
                for (long a = v->cstart[c]; a < v->cstart[c + 1]; a++) {
                    double f = v->fv[a];
                    if (f > pk[i]) pk[i] = f;
                }
                sum += pk[i];
            }
            for (int i = 0; i < np; i++) {
                double pv = fabs(np * pk[i] / sum - 1.0) + 1.0;   /* eq. 34-37 */
                if (pv > pi[kind][i]) pi[kind][i] = pv;
            }
        }
    }
    double mx[2] = {1, 1};
    for (int kind = 0; kind < 2; kind++)
        for (int i = 0; i < np; i++) if (pi[kind][i] > mx[kind]) mx[kind] = pi[kind][i];
    q[0] = fmax(mx[0], mx[1]);
    q[1] = mx[0];
    q[2] = mx[1];
    for (int kind = 0; kind < 2; kind++)
        for (int i = 0; i < np; i++) q[3 + kind * np + i] = pi[kind][i];
    v->n_eval++;
    int nq = QPER(np);
    for (int a = 0; a < nq; a++) {
        if (q[a] < v->lo[a]) {
            v->lo[a] = q[a];
            memcpy(v->arg_lo + (size_t)a * (v->nsrc + 1), phi, sizeof(double) * (size_t)v->nsrc);
            v->arg_lo[(size_t)a * (v->nsrc + 1) + v->nsrc] = v->s;
        }
        if (q[a] > v->hi[a]) {
            v->hi[a] = q[a];
            memcpy(v->arg_hi + (size_t)a * (v->nsrc + 1), phi, sizeof(double) * (size_t)v->nsrc);
            v->arg_hi[(size_t)a * (v->nsrc + 1) + v->nsrc] = v->s;
        }
        if (v->s == 1.0 && v->plo) {
            if (q[a] < v->plo[a]) v->plo[a] = q[a];
            if (q[a] > v->phi_[a]) v->phi_[a] = q[a];
        }
    }
}

static double dyn_objective(unsigned n, const double *x, double *grad, void *user)
{
    (void)grad;
    dyn_eval *v = user;
    double q[3 + 2 * GQ_MAX_PLANETS];
    (void)n;
    dyn_eval_q(v, x, q);
    return v->maximise ? -q[v->target] : q[v->target];
}

/* Rigorous outer upper bound of every quantity of the stage at scale s. */
static void dyn_outer(const gq_model *m, const gq_ls_dynamic_out *o, const ls_basis *b, const double *Rt,
                      int j, double s, double *qlo, double *qhi)
{
    int np = m->n_planets[j], a0 = first_mesh(m, j);
    double pi[2][GQ_MAX_PLANETS], pl[2][GQ_MAX_PLANETS];
    for (int kind = 0; kind < 2; kind++) {
        for (int i = 0; i < np; i++) pi[kind][i] = pl[kind][i] = 1.0;
        for (int cy = 0; cy < o->ncycle[j]; cy++) {
            long p0, p1;
            cycle_samples(o, j, cy, &p0, &p1);
            double U[GQ_MAX_PLANETS], L[GQ_MAX_PLANETS], su = 0, sl = 0;
            for (int i = 0; i < np; i++) {
                int e = a0 + kind * np + i;
                U[i] = L[i] = -INFINITY;
                long pp0 = p0 % b->np;   /* p % np, stepped along */
                for (long p = p0, pp = pp0; p < p1; p++, pp = pp + 1 == b->np ? 0 : pp + 1) {
                    double c = dyn_bound_T(b, pp, e), r = s * dyn_bound_R(b, pp, e);
                    if (c + r > U[i]) U[i] = c + r;
                    if (c - r > L[i]) L[i] = c - r;
                }
                su += U[i];
                sl += L[i];
            }
            for (int i = 0; i < np; i++) {
                double bh = np * U[i] / (U[i] + sl - L[i]), bl = np * L[i] / (L[i] + su - U[i]);
                if (L[i] > 0 && sl - L[i] > 0) {   /* every phase: |b - 1| at least this */
                    double dev = bl > 1 ? bl - 1 : bh < 1 ? 1 - bh : 0;
                    if (1 + dev > pl[kind][i]) pl[kind][i] = 1 + dev;
                }
                double pv = (sl - L[i] + U[i] > 0 && L[i] + su - U[i] > 0) ? fmax(fabs(bh - 1), fabs(bl - 1)) + 1
                                                                            : INFINITY;
                if (!(L[i] > 0)) pv = INFINITY;   /* contact may be lost: no bound */
                if (pv > pi[kind][i]) pi[kind][i] = pv;
            }
        }
    }
    double mx[2] = {1, 1};
    for (int kind = 0; kind < 2; kind++)
        for (int i = 0; i < np; i++) if (pi[kind][i] > mx[kind]) mx[kind] = pi[kind][i];
    qhi[0] = fmax(mx[0], mx[1]);
    qhi[1] = mx[0];
    qhi[2] = mx[1];
    double ml[2] = {1, 1};
    for (int kind = 0; kind < 2; kind++)
        for (int i = 0; i < np; i++) {
            qhi[3 + kind * np + i] = pi[kind][i];
            qlo[3 + kind * np + i] = pl[kind][i];
            if (pl[kind][i] > ml[kind]) ml[kind] = pl[kind][i];
        }
    /* the maximum over planets is at least the largest planet's lower bound */
    qlo[0] = fmax(ml[0], ml[1]);
    qlo[1] = ml[0];
    qlo[2] = ml[1];
}

/* The rigorous lower outer bound (loadshare_cert.c): the affine data of every
** mesh cycle of the stage from an evaluator at s_hi, the largest scale of
** the range (its candidate samples, those that can hold a cycle's peak, are
** a superset of those at any smaller s), for every s in [s_lo, s_hi]. */
static int dyn_cert_build(const dyn_eval *v, double s_lo, double s_hi, gq_ls_cert *ct)
{
    const ls_basis *b = v->b;
    int np = v->np, ns = b->nsrc, nper = v->nper, rc;
    size_t nx = (size_t)2 * np * v->ncyc, n = (size_t)v->ncand;
    long mx = 0;
    for (size_t x = 0; x < nx; x++)
        if (v->cstart[x + 1] - v->cstart[x] > mx) mx = v->cstart[x + 1] - v->cstart[x];
    if ((rc = gq_ls_cert_alloc(ct, np, v->ncyc, ns, s_lo, s_hi))) return rc;
    double *FT = gq_calloc((size_t)mx + 1, sizeof(double)), *Fx = gq_calloc((size_t)mx + 1, sizeof(double));
    double complex *Cs = gq_calloc(((size_t)mx + 1) * (ns > 0 ? ns : 1), sizeof(double complex));
    double complex *mu = gq_calloc((size_t)b->ng * nper + 1, sizeof(double complex));
    if (!FT || !Fx || !Cs || !mu) rc = GQ_ENOMEM;
    for (int g = 1; g < b->ng && !rc; g++)   /* mu_g^k: the group's turn from period to period */
        for (int k = 0; k < nper; k++) mu[(size_t)g * nper + k] = cexp(I * (k * b->g[g].nu * b->w_in * b->Tp_s));
    for (size_t x = 0; x < nx && !rc; x++) {
        long a0 = v->cstart[x], na = v->cstart[x + 1] - a0;
        for (long a = 0; a < na; a++) {
            int k = (int)(v->cp[a0 + a] / b->np);
            double complex *C = Cs + (size_t)a * ns;
            FT[a] = v->cd[a0 + a];
            Fx[a] = 0;
            for (int g = 0; g < ns; g++) C[g] = 0;
            for (int g = 1; g < b->ng; g++) {
                double re = v->cd[(size_t)(2 * g - 1) * n + a0 + a], im = v->cd[(size_t)(2 * g) * n + a0 + a];
                double complex z = mu[(size_t)g * nper + k];
                double pr = re * creal(z) - im * cimag(z), pi = re * cimag(z) + im * creal(z);
                if (b->g[g].src >= 0) C[b->g[g].src] += pr + I * pi;
                else Fx[a] += pr;
            }
        }
        gq_ls_cert_set(ct, (int)x, (int)na, FT, Fx, Cs);
    }
    free(FT); free(Fx); free(Cs); free(mu);
    return rc;
}

/* Raise the lower outer bound qlo of every quantity of the stage (order of
** quant_values) to the certified one, searched from the lowest value reached
** lo below the outer upper bound hi; the stage's maximum (quantity 0) is the
** larger of its sun and ring meshes' bounds. */
static void dyn_cert_bounds(const gq_ls_cert *ct, const double *lo, const double *hi, double *qlo)
{
    int np = ct->np;
    for (int a = 1; a < QPER(np); a++) {
        int mask = a == 1 ? 1 : a == 2 ? 2 : 1 << ((a - 3) / np), pl = a < 3 ? -1 : (a - 3) % np;
        if (!isfinite(hi[a]) || !isfinite(lo[a])) continue;
        double L = gq_ls_cert_bound(ct, mask, pl, lo[a], hi[a], NULL);
        if (L > qlo[a]) qlo[a] = L;
    }
    if (fmax(qlo[1], qlo[2]) > qlo[0]) qlo[0] = fmax(qlo[1], qlo[2]);
}

void gq_ls_dyn_reading_key(const gq_ls_supports *sup, char *buf, size_t n)
{
    const char *who = sup->aniso_members == GQ_LS_ANISO_BIT(GQ_MEMBER_SUN)       ? "sun"
                      : sup->aniso_members == GQ_LS_ANISO_BIT(GQ_MEMBER_RING)    ? "ring"
                      : sup->aniso_members == GQ_LS_ANISO_BIT(GQ_MEMBER_CARRIER) ? "carrier"
                                                                                : "aniso";
    if (sup->reading != GQ_LS_SUPPORTS_ISOTROPIC) snprintf(buf, n, "model");
    else if (sup->anisotropy == 0 && !sup->aniso_members) snprintf(buf, n, "isotropic");
    else snprintf(buf, n, "%s%02.0f", who, 100.0 * sup->anisotropy);
}

/* The union of n closed intervals iv[2n] ({lo, hi} pairs; sorted by lo in
** place) as k disjoint intervals in iv[2k], ascending; returns k. */
static int union_intervals(double *iv, int n)
{
    for (int a = 1; a < n; a++)
        for (int b = a; b > 0 && iv[2 * b] < iv[2 * (b - 1)]; b--) {
            double t0 = iv[2 * b], t1 = iv[2 * b + 1];
            iv[2 * b] = iv[2 * (b - 1)]; iv[2 * b + 1] = iv[2 * (b - 1) + 1];
            iv[2 * (b - 1)] = t0; iv[2 * (b - 1) + 1] = t1;
        }
    int k = 0;
    for (int a = 0; a < n; a++) {
        if (k > 0 && iv[2 * a] <= iv[2 * (k - 1) + 1]) {
            if (iv[2 * a + 1] > iv[2 * (k - 1) + 1]) iv[2 * (k - 1) + 1] = iv[2 * a + 1];
        } else {
            iv[2 * k] = iv[2 * a];
            iv[2 * k + 1] = iv[2 * a + 1];
            k++;
        }
    }
    return k;
}

/* A union of k disjoint intervals: a 2-vector [lo, hi] when k = 1, else a
** k x 2 table (rows ascending): the values between its rows are reached by
** no evaluated input (inner bound) / by no admissible input (outer bound). */
static int put_union(gq_results *res, const char *key, const double *iv, int k, gq_error *err)
{
    if (k == 1) return gq_results_put_vector(res, key, "-", 2, iv, err);
    static const char *const cols[2] = {"lo [-]", "hi [-]"};
    return gq_results_put(res, key, "-", "union of disjoint intervals over the support readings (rows)", k, 2,
                          iv, cols, NULL, err);
}

#define NQ_MAX (3 + 2 * GQ_MAX_PLANETS)

/* One reading's search of stage j: the inner bound lo/hi (the phase interval
** plo/phh at the case's torque when given) and the inputs at its extremes. */
static int dyn_search(const gq_model *m, const gq_ls_dynamic_out *o, const ls_basis *b, const double *Rt, int j,
                      double s_lo, double s_hi, const double s_cert[2], int budget, double *lo, double *hi,
                      double *plo, double *phh, double *alo, double *ahi, long *nev, gq_ls_cert *ct)
{
    int have_ct = ct == NULL;   /* NULL: no certificate wanted */
    int nsrc = b->nsrc;
    if (!have_ct && s_cert[1] != s_hi) {   /* the certificate over a wider range than the search's */
        dyn_eval v;   /* only its candidates and packed basis: no evaluation */
        memset(&v, 0, sizeof v);
        int bad = dyn_eval_init(&v, m, o, b, Rt, j, s_cert[1]) || dyn_cert_build(&v, s_cert[0], s_cert[1], ct);
        dyn_eval_free(&v);
        if (bad) return GQ_ENOMEM;
        have_ct = 1;
    }
    /* searches: (scale, maximise) */
    const double sc[4] = {s_hi, 1.0, s_lo, 1.0};
    const int mx[4] = {1, 1, 0, 0};
    /* the evaluator at the case's torque (scale 1) serves both of its searches:
    ** its candidates and packed basis depend on the scale alone */
    dyn_eval v1;
    int have_v1 = 0;
    memset(&v1, 0, sizeof v1);
    for (int r = 0; r < 4; r++) {
        if (r == 0 && s_hi == 1.0) continue;
        if (r == 2 && s_lo == 1.0) continue;
        dyn_eval v;
        if (sc[r] == 1.0 && have_v1) v = v1;
        else {
            memset(&v, 0, sizeof v);
            v.lo = lo; v.hi = hi; v.plo = plo; v.phi_ = phh; v.arg_lo = alo; v.arg_hi = ahi; v.nsrc = nsrc;
            if (dyn_eval_init(&v, m, o, b, Rt, j, sc[r])) {
                dyn_eval_free(&v);
                if (have_v1) dyn_eval_free(&v1);
                return GQ_ENOMEM;
            }
        }
        v.n_eval = 0;
        if (!have_ct && sc[r] == s_hi) {   /* the certificate's data from the evaluator at the largest scale */
            if (dyn_cert_build(&v, s_cert[0], s_hi, ct)) {
                dyn_eval_free(&v);
                if (have_v1 && sc[r] != 1.0) dyn_eval_free(&v1);
                return GQ_ENOMEM;
            }
            have_ct = 1;
        }
        v.target = 0;
        v.maximise = mx[r];
        double x[GQ_ERR_MAX_SOURCES], best[GQ_ERR_MAX_SOURCES], fb;
        memcpy(best, b->phase0_rad, sizeof(double) * (size_t)nsrc);
        fb = dyn_objective((unsigned)nsrc, best, NULL, &v);
        for (int k = 1; k <= 8; k++) {   /* additive low-discrepancy starts */
            for (int a = 0; a < nsrc; a++) {
                double al = sqrt(2.0 + a * 1.618033988749895 + 3.0 * a * a);
                al -= floor(al);
                double f = k * al + 0.37 * a;
                x[a] = 2.0 * GQ_PI * (f - floor(f));
            }
            double f = dyn_objective((unsigned)nsrc, x, NULL, &v);
            if (f < fb) { fb = f; memcpy(best, x, sizeof(double) * (size_t)nsrc); }
        }
        if (nsrc > 0 && budget > 9) {
            nlopt_opt l = nlopt_create(NLOPT_LN_SBPLX, (unsigned)nsrc);
            if (l) {
                double lb[GQ_ERR_MAX_SOURCES], ub[GQ_ERR_MAX_SOURCES];
                for (int a = 0; a < nsrc; a++) { lb[a] = best[a] - GQ_PI; ub[a] = best[a] + GQ_PI; }
                nlopt_set_min_objective(l, dyn_objective, &v);
                nlopt_set_lower_bounds(l, lb);
                nlopt_set_upper_bounds(l, ub);
                nlopt_set_maxeval(l, budget - 9);
                nlopt_set_initial_step1(l, 0.5);
                nlopt_optimize(l, best, &fb);   /* a stop on maxeval is the normal end */
                nlopt_destroy(l);
            }
        }
        *nev += v.n_eval;
        if (sc[r] == 1.0) { v1 = v; have_v1 = 1; }
        else dyn_eval_free(&v);
    }
    if (have_v1) dyn_eval_free(&v1);
    return GQ_OK;
}

/* The reachable sets over the model class: every phase of every
** eccentricity, every torque of torque_range, every support reading of
** dynamic_reachable_supports (each with its own Floquet basis). Within one
** reading the inputs (the phase torus times the torque interval) form a
** connected set and the coefficient is continuous in them, so the values it
** reaches form an interval; the inner bound of the reading is the evaluated
** range. The model class' reachable set is the union over the readings: an
** interval when the readings' intervals overlap, else a union of disjoint
** intervals (published as rows). Its rigorous outer bound is the union of
** the readings' outer bounds. Per reading (when there are several): the
** inner and outer intervals and the inputs at the extremes (_by_<reading>). */
/* a result key into k[GQ_KEY_LEN] (the names are far below it) */
static void keyf(char *k, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void keyf(char *k, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(k, GQ_KEY_LEN, fmt, ap);
    va_end(ap);
}

static int dyn_reach(const gq_case *c, const gq_model *m, const gq_ls_dynamic_cfg *cfg,
                     const gq_ls_dynamic_out *o, gq_results *res, gq_error *err)
{
    const ls_basis *bases = o->basis;
    int nread = cfg->n_reach_supports > 0 ? cfg->n_reach_supports : 1;
    if (o->n_bases < 1 + nread) nread = 1;   /* no basis of the further readings: the model's alone */
    const ls_basis *rb[GQ_LS_DYN_MAX_READINGS];
    char rname[GQ_LS_DYN_MAX_READINGS][24], rtext[GQ_LS_DYN_MAX_READINGS][40];
    for (int r = 0; r < nread; r++) {
        rb[r] = r ? &bases[1 + r] : &bases[0];
        gq_ls_dyn_reading_key(&cfg->reach_supports[r], rname[r], sizeof rname[r]);
        gq_ls_supports_name(&cfg->reach_supports[r], c->n_stages, rtext[r], sizeof rtext[r]);
    }
    int nsrc = rb[0]->nsrc, rc = GQ_OK;
    double T0 = c->input_torque_Nm, Tlo = T0, Thi = T0;
    if (cfg->torque_range_Nm[1] > 0) { Tlo = cfg->torque_range_Nm[0]; Thi = cfg->torque_range_Nm[1]; }
    /* conditioned on the one load calibration: only the torques with which
    ** some phase set reproduces the target are the study's; the search runs
    ** over those admissible inputs reach (tin), the outer bound over a
    ** rigorous superset (tout) */
    double tin[2], tout[2], Tlo_o, Thi_o;
    char adm[1200];
    if ((rc = gq_ls_static_torque_window(c, m, &cfg->st, tin, tout, adm, sizeof adm, err))) return rc;
    int cond = isfinite(tin[0]) && isfinite(tout[0]);
    if (cond) { Tlo = tin[0]; Thi = tin[1]; }
    if (T0 < Tlo) Tlo = T0;
    if (T0 > Thi) Thi = T0;
    Tlo_o = cond ? fmin(tout[0], Tlo) : Tlo;
    Thi_o = cond ? fmax(tout[1], Thi) : Thi;
    double s_hi = T0 / Tlo, s_lo = T0 / Thi;
    const double s_cert[2] = {T0 / Thi_o, T0 / Tlo_o};
    if (cond) {
        char text[1600];
        snprintf(text, sizeof text, "the input torques of the admissible inputs, those with which some phase "
                 "set reproduces the calibration target %s (as the static sets are conditioned): "
                 "%.4g .. %.4g N m reached, %.4g .. %.4g N m rigorous (%s); the searches run over the first, "
                 "the rigorous outer bounds hold over the second", cfg->st.torque_target, tin[0], tin[1],
                 tout[0], tout[1], adm);
        double v1[2] = {Tlo, Thi}, v2[2] = {Tlo_o, Thi_o};
        if ((rc = gq_results_put_text(res, "loadshare_dynamic.reachable_condition", text, err)) ||
            (rc = gq_results_put_vector(res, "loadshare_dynamic.torque_window_Nm", "N m", 2, v1, err)) ||
            (rc = gq_results_put_vector(res, "loadshare_dynamic.torque_window_outer_Nm", "N m", 2, v2, err)))
            return rc;
    }
    int budget = cfg->interval_max_eval > 0 ? cfg->interval_max_eval : 32;
    long nev = 0;
    double *Rt[GQ_LS_DYN_MAX_READINGS] = {NULL};
    for (int r = 0; r < nread; r++)
        if (!(Rt[r] = dyn_bound_table(rb[r]))) {
            for (int a = 0; a < r; a++) free(Rt[a]);
            return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare_dynamic: out of memory");
        }
    for (int j = 0; j < m->n_stages && !rc; j++) {
        int np = m->n_planets[j], nq = QPER(np);
        double lo[GQ_LS_DYN_MAX_READINGS][NQ_MAX], hi[GQ_LS_DYN_MAX_READINGS][NQ_MAX],
            qo[GQ_LS_DYN_MAX_READINGS][NQ_MAX], qol[GQ_LS_DYN_MAX_READINGS][NQ_MAX], plo[NQ_MAX], phh[NQ_MAX];
        double *alo[GQ_LS_DYN_MAX_READINGS] = {NULL}, *ahi[GQ_LS_DYN_MAX_READINGS] = {NULL};
        for (int r = 0; r < nread; r++) {
            alo[r] = gq_calloc((size_t)nq * (nsrc + 1), sizeof(double));
            ahi[r] = gq_calloc((size_t)nq * (nsrc + 1), sizeof(double));
            if (!alo[r] || !ahi[r]) rc = GQ_ENOMEM;
        }
        for (int a = 0; a < nq; a++) {
            plo[a] = INFINITY;
            phh[a] = -INFINITY;
            for (int r = 0; r < GQ_LS_DYN_MAX_READINGS; r++) { lo[r][a] = INFINITY; hi[r][a] = -INFINITY; }
        }
        for (int r = 0; r < nread && !rc; r++) {
            double xlo[NQ_MAX], xhi[NQ_MAX];   /* the phase interval is the model reading's alone */
            for (int a = 0; a < nq; a++) { xlo[a] = INFINITY; xhi[a] = -INFINITY; }
            gq_ls_cert ct;
            memset(&ct, 0, sizeof ct);
            rc = dyn_search(m, o, rb[r], Rt[r], j, s_lo, s_hi, s_cert, budget, lo[r], hi[r], r ? xlo : plo,
                            r ? xhi : phh, alo[r], ahi[r], &nev, cfg->no_outer_lower ? NULL : &ct);
            if (!rc) dyn_outer(m, o, rb[r], Rt[r], j, s_cert[1], qol[r], qo[r]);
            if (!rc && ct.la) dyn_cert_bounds(&ct, lo[r], qo[r], qol[r]);
            gq_ls_cert_free(&ct);
        }
        if (rc) {
            for (int r = 0; r < nread; r++) { free(alo[r]); free(ahi[r]); }
            rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare_dynamic: out of memory");
            break;
        }
        /* the case's value belongs to the model reading's intervals (the same basis: equal up to round-off) */
        double q0[NQ_MAX];
        int off = 0;
        for (int jj = 0; jj < j; jj++) off += QPER(m->n_planets[jj]);
        {
            double pi[GQ_MAX_STAGES][2][GQ_MAX_PLANETS], qa[GQ_MAX_STAGES * NQ_MAX];
            memcpy(pi, o->pi, sizeof pi);
            quant_values(m, pi, qa);
            memcpy(q0, qa + off, sizeof(double) * (size_t)nq);
        }
        for (int a = 0; a < nq && !rc; a++) {
            char key[GQ_KEY_LEN], base[64], txt[900], ph[700];
            double p2[2] = {fmin(plo[a], q0[a]), fmax(phh[a], q0[a])};
            double in[2 * GQ_LS_DYN_MAX_READINGS], out_[2 * GQ_LS_DYN_MAX_READINGS];
            int nin = 0, nout = 0, outer_ok = 1;
            for (int r = 0; r < nread; r++) {
                double r2[2] = {lo[r][a], hi[r][a]};
                if (r == 0) { r2[0] = fmin(r2[0], q0[a]); r2[1] = fmax(r2[1], q0[a]); }
                lo[r][a] = r2[0];
                hi[r][a] = r2[1];
                double o2[2] = {fmin(qol[r][a], r2[0]), fmax(qo[r][a], r2[1])};
                qol[r][a] = o2[0];
                qo[r][a] = o2[1];
                if (isfinite(r2[0]) && isfinite(r2[1])) { in[2 * nin] = r2[0]; in[2 * nin + 1] = r2[1]; nin++; }
                /* where a planet may lose contact (a mesh force bound below 0) the triangle
                ** inequality bounds nothing: no outer key, the check then has the inner one alone */
                if (isfinite(o2[0]) && isfinite(o2[1])) { out_[2 * nout] = o2[0]; out_[2 * nout + 1] = o2[1]; nout++; }
                else outer_ok = 0;
            }
            quant_name(m, off + a, base, sizeof base);
            keyf(key, "%s_reachable", base);
            if (nin > 0) rc = put_union(res, key, in, union_intervals(in, nin), err);
            keyf(key, "%s_phase_interval", base);
            if (!rc) rc = gq_results_put_vector(res, key, "-", 2, p2, err);
            keyf(key, "%s_reachable_outer", base);
            if (!rc && outer_ok && nout > 0) rc = put_union(res, key, out_, union_intervals(out_, nout), err);
            /* the inputs at the union's extremes, and per reading */
            for (int side = 0; side < 2 && !rc; side++) {
                int best = -1;
                for (int r = 0; r < nread; r++) {
                    double v = side ? hi[r][a] : lo[r][a];
                    if (!isfinite(v)) continue;
                    if (best < 0 || (side ? v > hi[best][a] : v < lo[best][a])) best = r;
                }
                for (int r = -1; r < (nread > 1 ? nread : 0) && !rc; r++) {
                    int rr = r < 0 ? best : r;
                    if (rr < 0 || !isfinite(side ? hi[rr][a] : lo[rr][a])) continue;
                    const double *ar = (side ? ahi[rr] : alo[rr]) + (size_t)a * (nsrc + 1);
                    gq_errors_phase_text(rb[rr]->src, nsrc, ar, ph, sizeof ph);
                    if (nread > 1)
                        snprintf(txt, sizeof txt, "supports %s, input torque %.4g N m, phases %s", rtext[rr],
                                 T0 / ar[nsrc], ph);
                    else
                        snprintf(txt, sizeof txt, "input torque %.4g N m, phases %s", T0 / ar[nsrc], ph);
                    if (r < 0)
                        keyf(key, "%s_reachable_%s", base, side ? "argmax" : "argmin");
                    else
                        keyf(key, "%s_reachable_%s_by_%s", base, side ? "argmax" : "argmin",
                                 rname[rr]);
                    rc = gq_results_put_text(res, key, txt, err);
                }
            }
            for (int r = 0; r < nread && nread > 1 && !rc; r++) {
                double r2[2] = {lo[r][a], hi[r][a]}, o2[2] = {qol[r][a], qo[r][a]};
                keyf(key, "%s_reachable_by_%s", base, rname[r]);
                if (isfinite(r2[0]) && isfinite(r2[1])) rc = gq_results_put_vector(res, key, "-", 2, r2, err);
                keyf(key, "%s_reachable_outer_by_%s", base, rname[r]);
                if (!rc && isfinite(o2[0]) && isfinite(o2[1])) rc = gq_results_put_vector(res, key, "-", 2, o2, err);
            }
        }
        for (int r = 0; r < nread; r++) { free(alo[r]); free(ahi[r]); }
    }
    for (int r = 0; r < nread; r++) free(Rt[r]);
    if (!rc) {
        char text[2400], reads[200] = "";
        for (int r = 0; r < nread; r++) {
            size_t l = strlen(reads);
            snprintf(reads + l, sizeof reads - l, "%s%s", r ? ", " : "", rtext[r]);
        }
        snprintf(text, sizeof text,
                 "superposition of the Floquet basis: every phase of every eccentricity, input torques "
                 "%.4g .. %.4g N m (the rigorous outer bounds: %.4g .. %.4g N m%s), the support readings %s "
                 "(%s; frames as in the model); per reading "
                 "reachable = the range over the evaluated inputs (NLopt LN_SBPLX from the best of the case's "
                 "phases and 8 low-discrepancy sets, maximising each stage's coefficient at the smallest and "
                 "the case's torque, minimising it at the largest and the case's torque; %ld evaluations in all): "
                 "inner bounds, values admissible inputs reach, an interval per reading (connected inputs); "
                 "the published reachable set is their union (rows when disjoint); "
                 "reachable_outer = [certified lower bound, triangle-inequality bound over all phases at the "
                 "smallest torque], the union over the readings: no admissible input lies outside it (the lower "
                 "end: a weighted average over the mesh cycles of affine minorants of the deviation of b from 1, "
                 "nonnegative for every phase and every torque of the range; not published where a planet may "
                 "lose contact: then no such bound exists)",
                 Tlo, Thi, Tlo_o, Thi_o, cond ? "; conditioned on the calibration target: reachable_condition" : "",
                 reads,
                 nread > 1 ? "isotropic: every sun, ring and carrier's lateral bearings at k_x = k_y = "
                             "their mean kbar; anisotropy A: at kbar +/- A (k_x - k_y) / 2; each reading its "
                             "own Floquet basis at the analysis' step"
                           : "the case's supports",
                 nev);
        rc = gq_results_put_text(res, "loadshare_dynamic.interval_method", text, err);
    }
    return rc;
}

int gq_ls_dynamic_reach(const gq_case *c, const gq_model *m, const gq_ls_dynamic_cfg *cfg,
                        const gq_ls_dynamic_out *o, gq_results *res, gq_error *err)
{
    if (!o->floquet || o->n_bases < 1)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_ls_dynamic_reach: no Floquet basis");
    return dyn_reach(c, m, cfg, o, res, err);
}

/* Numerical uncertainty by step halving (Richardson). The basis at twice the
** step gives the mesh forces at the even samples; every coefficient is
** evaluated on the even samples from both records (the same sampling, so the
** difference is the integration error alone). RK4 is of order 4 with the
** moment-matched stiffness (on the flagship the coefficients' changes shrink
** 16-17x per halving of the step), but the even-sample difference of a single
** coefficient is a noisy estimate (against a 4x finer step it was low by up
** to 8x for one coefficient), so the published u_num of every coefficient of
** a stage is the stage's largest |Q_h - Q_2h| / (2^2 - 1): the Richardson
** estimate of a second-order method, taken over the stage. Published as
** "<quantity>.u_num", which the check engine reads beside the quantity. */
static int put_unum(const gq_model *m, const gq_ls_dynamic_out *o, gq_results *res, gq_error *err)
{
    const ls_basis *bf = o->basis;
    if (!bf || bf[1].np <= 0) return GQ_OK;
    int nm = o->n_mesh, nq = n_quant(m), rc = GQ_OK;
    long ne = (o->nt + 1) / 2;
    double *Fe2 = gq_calloc((size_t)ne * nm, sizeof(double));
    double *te = gq_calloc((size_t)ne, sizeof(double));
    double *q1 = gq_calloc((size_t)nq, sizeof(double)), *q2 = gq_calloc((size_t)nq, sizeof(double));
    if (!Fe2 || !te || !q1 || !q2) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare_dynamic: out of memory");
        goto out;
    }
    gq_ls_floquet_forces_every(&bf[1], bf[1].phase0_rad, 1.0, o->nt, 2, Fe2);   /* the even samples */
    for (long p = 0; p < ne; p++) te[p] = o->t_s[2 * p];
    gq_ls_dynamic_out oe = *o;
    oe.nt = ne;
    oe.t_s = te;
    oe.dt_s = 2 * o->dt_s;
    double pi[GQ_MAX_STAGES][2][GQ_MAX_PLANETS];
    pi_of_forces_strided(m, &oe, o->F_N, 2, pi);
    quant_values(m, pi, q1);
    pi_of_forces(m, &oe, Fe2, pi);
    quant_values(m, pi, q2);
    for (int j = 0, a0 = 0; j < m->n_stages && !rc; a0 += QPER(m->n_planets[j]), j++) {
        double dmax = 0;
        for (int a = a0; a < a0 + QPER(m->n_planets[j]); a++) dmax = fmax(dmax, fabs(q1[a] - q2[a]));
        for (int a = a0; a < a0 + QPER(m->n_planets[j]) && !rc; a++) {
            char key[GQ_KEY_LEN], base[64];
            quant_name(m, a, base, sizeof base);
            snprintf(key, sizeof key, "%s.u_num", base);
            rc = gq_results_put_scalar(res, key, "-", dmax / 3.0, err);
        }
    }
out:
    free(Fe2); free(te); free(q1); free(q2);
    return rc;
}

static int dy_configure(gq_ini *ini, const gq_case *c, void **cfg, gq_error *err)
{
    gq_ls_dynamic_cfg *x = gq_calloc(1, sizeof *x);
    if (!x) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare: out of memory");
    int rc = gq_ls_dynamic_cfg_parse(ini, c, x, err);
    if (rc) { free(x); return rc; }
    *cfg = x;
    return GQ_OK;
}

static void dy_cfg_free(void *cfg) { free(cfg); }

static int put_curve(gq_results *res, const char *key, const char *unit, const char *desc,
                     int nrow, int np, const double *data, const char *colfmt, gq_error *err)
{
    char names[1 + GQ_MAX_PLANETS][32];
    const char *cols[1 + GQ_MAX_PLANETS];
    snprintf(names[0], sizeof names[0], "t [s]");
    for (int i = 0; i < np; i++) snprintf(names[1 + i], sizeof names[1 + i], colfmt, i + 1);
    for (int i = 0; i <= np; i++) cols[i] = names[i];
    return gq_results_put(res, key, unit, desc, nrow, 1 + np, data, cols, NULL, err);
}

static int dy_run(const gq_case *c, const gq_model *m, const void *cfgv, gq_results *res,
                  gq_error *err)
{
    const gq_ls_dynamic_cfg *cfg = cfgv;
    const char *na = NULL;
    if (!(fabs(c->input_torque_Nm) > 0)) na = "the case has no input torque: no load to share";
    else if (!(c->input_speed_rad_s > 0)) na = "the case has no input speed";
    for (int j = 0; j < c->n_stages && !na; j++)
        if (!(c->stage[j].geom.present && c->stage[j].geom.sun.z > 0))
            na = "a stage has no tooth numbers: the mesh frequency is unknown";
    if (na) return gq_results_put_text(res, "loadshare_dynamic.not_applicable", na, err);
    gq_ls_dynamic_out o;
    int rc = gq_ls_dynamic_run(c, m, cfg, &o, err);
    if (rc) return rc;
    char text[3400], sup[1024], frm[600];
    gq_ls_supports s = {1, 0, GQ_LS_SUPPORTS_MODEL, 0, 0.0, 0};
    gq_ls_support_text(c, &s, sup, sizeof sup);
    static const char *const mname[3] = {"sun", "ring", "carrier"};
    size_t fl = 0;
    frm[0] = 0;
    for (int j = 0; j < m->n_stages; j++)
        for (int mem = 0; mem < 3; mem++) {
            int fr = cfg->support_frame[j][mem];
            char where[32];
            if (fr == GQ_FRAME_OWN_CARRIER) snprintf(where, sizeof where, "on its carrier");
            else if (fr == GQ_FRAME_HOUSING) snprintf(where, sizeof where, "in the housing");
            else snprintf(where, sizeof where, "on carrier %d", fr - 1);
            int w = snprintf(frm + fl, sizeof frm - fl, "%s%s %d %s", fl ? ", " : "", mname[mem], j + 1, where);
            if (w > 0 && (size_t)w < sizeof frm - fl) fl += (size_t)w;
        }
    char how[900];
    if (o.floquet) {
        const ls_basis *bf = o.basis;
        char stp[160];
        if (bf[0].samples_per_step > 1)
            snprintf(stp, sizeof stp, "one per %d output samples, |lambda|_max h %.2f; the samples between "
                     "from the cubic Hermite interpolant of the displacements", bf[0].samples_per_step, o.lam_max_h);
        else
            snprintf(stp, sizeof stp, "%d per output sample, |lambda|_max h %.2f", bf[0].dt_s > 0 ?
                     (int)lround(bf[0].dt_s * bf[0].stride / bf[0].h_s) : 1, o.lam_max_h);
        snprintf(how, sizeof how,
                 "periodic steady state by Floquet theory and superposition: the responses to the "
                 "torque and to every error source (%d forced right-hand sides) and the monodromy "
                 "matrix over one parametric period Tp = %.5g s (the meshes and the anisotropic turning "
                 "supports), the periodic initial states from (mu I - Phi) y0 = y_p(Tp), the record over "
                 "the window as the first Tp times mu^m; classical RK4 with fixed steps of %.4g s (%s), "
                 "the mesh stiffness of each step its moment-matched quadratic; no "
                 "transient; the steady state repeats after Tp to %.2g (|y(Tp) - mu y(0)| / |y(0)|); "
                 "u_num by step halving",
                 2 * bf[0].ng - 1, o.parametric_period_s, bf[0].h_s, stp, o.repeat_rel);
    } else {
        snprintf(how, sizeof how,
                 "Dormand-Prince 5(4) (ARKODE) rtol %.2g atol %.2g from the static equilibrium; %s %.4g s; "
                 "the load-sharing envelope b_i (eq. 34-35) repeats one window later to %.2g",
                 cfg->rtol, cfg->atol,
                 cfg->shooting && o.window_exact
                     ? "periodic steady state by shooting (Newton steps on the slow modes of the mean "
                       "system, one window each), record after"
                     : cfg->transient_auto ? "transient of 5 decay times of the slowest mode of the mean system"
                                           : "transient (given)",
                 o.t0_s, o.repeat_rel);
    }
    snprintf(text, sizeof text,
             "%s; time-varying mesh stiffness, gyroscopic and centripetal terms at the input "
             "speed; lateral supports: %s (a support in a frame turning relative to the carrier "
             "is K(t) = R diag(k_x, k_y) R^T in the carrier frame); dashpots on every mesh (zeta "
             "%.3g) and kept support (zeta %.3g); %s; window %.4g s (%s)",
             sup, frm, c->damping.mesh_zeta, cfg->support_zeta, how, o.window_s,
             o.window_exact ? "the common period of every error, mesh and turning support"
             : cfg->window_auto ? "the longest hunting period" : "given in stage-1 carrier revolutions");
    rc = gq_results_put_text(res, "loadshare_dynamic.model_choice", text, err);
    double *tmp = NULL;
    static const char *const kname[2] = {"sun", "ring"};
    for (int j = 0; j < m->n_stages && !rc; j++) {
        int np = m->n_planets[j], nc = o.ncycle[j], a0 = first_mesh(m, j);
        char key[GQ_KEY_LEN], desc[160];
        for (int kind = 0; kind < 2 && !rc; kind++) {
            free(tmp);
            int nb = nc < 2000 ? nc : 2000;   /* published cycles (the Pi are over all nc) */
            tmp = gq_calloc((size_t)(nc > 0 ? nc : 1) * (1 + np), sizeof(double));
            if (!tmp) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); break; }
            for (int cy = 0; cy < nb; cy++) {
                tmp[cy * (1 + np)] = o.t0_s + (cy + 0.5) * o.mesh_period_s[j];
                for (int i = 0; i < np; i++) tmp[cy * (1 + np) + 1 + i] = o.b[j][kind][cy * np + i];
            }
            snprintf(key, sizeof key, "loadshare_dynamic.s%d_%s_b", j + 1, kname[kind]);
            snprintf(desc, sizeof desc, "dynamic load sharing coefficient b_i per mesh cycle, "
                     "stage %d %s meshes (eq. %s), first %d of %d cycles", j + 1, kname[kind],
                     kind ? "35" : "34", nb, nc);
            if (nb > 0 && (rc = put_curve(res, key, "-", desc, nb, np, tmp, "b_%d [-]", err))) break;
            double pmax = 1.0;
            for (int i = 0; i < np && !rc; i++) {
                snprintf(key, sizeof key, "loadshare_dynamic.s%d_%s_pi_%d", j + 1, kname[kind], i + 1);
                rc = gq_results_put_scalar(res, key, "-", o.pi[j][kind][i], err);
                if (o.pi[j][kind][i] > pmax) pmax = o.pi[j][kind][i];
            }
            snprintf(key, sizeof key, "loadshare_dynamic.s%d_%s_max", j + 1, kname[kind]);
            if (!rc) rc = gq_results_put_scalar(res, key, "-", pmax, err);
            /* force curves over the first force_cycles mesh cycles of the stage */
            long nr = (long)ceil(cfg->force_cycles * o.mesh_period_s[j] / o.dt_s);
            if (nr > o.nt) nr = o.nt;
            free(tmp);
            tmp = gq_calloc((size_t)nr * (1 + np), sizeof(double));
            if (!tmp) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); break; }
            for (long p = 0; p < nr; p++) {
                tmp[p * (1 + np)] = o.t_s[p];
                for (int i = 0; i < np; i++)
                    tmp[p * (1 + np) + 1 + i] = o.F_N[(size_t)p * o.n_mesh + a0 + kind * np + i];
            }
            snprintf(key, sizeof key, "loadshare_dynamic.s%d_%s_force", j + 1, kname[kind]);
            snprintf(desc, sizeof desc, "dynamic mesh force per planet, stage %d %s meshes (eq. %s)",
                     j + 1, kname[kind], kind ? "33" : "32");
            if (!rc) rc = put_curve(res, key, "N", desc, (int)nr, np, tmp, "F_%d [N]", err);
        }
        snprintf(key, sizeof key, "loadshare_dynamic.s%d_max", j + 1);
        if (!rc) rc = gq_results_put_scalar(res, key, "-", o.pi_max[j], err);
        /* smallest mesh force of the stage over the window: < 0 is a loss of contact
        ** that the linear mesh model does not represent */
        double fmin = INFINITY;
        for (long p = 0; p < o.nt; p++)
            for (int e = a0; e < a0 + 2 * np; e++)
                if (o.F_N[(size_t)p * o.n_mesh + e] < fmin) fmin = o.F_N[(size_t)p * o.n_mesh + e];
        snprintf(key, sizeof key, "loadshare_dynamic.s%d_min_force", j + 1);
        if (!rc) rc = gq_results_put_scalar(res, key, "N", fmin, err);
        snprintf(key, sizeof key, "loadshare_dynamic.s%d_mesh_period", j + 1);
        if (!rc) rc = gq_results_put_scalar(res, key, "s", o.mesh_period_s[j], err);
        snprintf(key, sizeof key, "loadshare_dynamic.s%d_cycles", j + 1);
        if (!rc) rc = gq_results_put_scalar(res, key, "-", nc, err);
        snprintf(key, sizeof key, "loadshare_dynamic.s%d_window_s", j + 1);
        if (!rc) rc = gq_results_put_scalar(res, key, "s", o.window_s, err);
        snprintf(key, sizeof key, "loadshare_dynamic.s%d_hunting_period_s", j + 1);
        if (!rc) rc = gq_results_put_scalar(res, key, "s", o.hunting_period_s[j], err);
        /* convergence record: running maximum of every Pi against recorded time */
        if (!rc && o.nconv[j] > 0) {
            char names[1 + 2 * GQ_MAX_PLANETS][40];
            const char *cols[1 + 2 * GQ_MAX_PLANETS];
            snprintf(names[0], sizeof names[0], "t - t0 [s]");
            for (int kind = 0; kind < 2; kind++)
                for (int i = 0; i < np; i++)
                    snprintf(names[1 + kind * np + i], sizeof names[0], "Pi_%s%d [-]", kind ? "r" : "s", i + 1);
            for (int a = 0; a < 1 + 2 * np; a++) cols[a] = names[a];
            snprintf(key, sizeof key, "loadshare_dynamic.s%d_pi_running_max", j + 1);
            snprintf(desc, sizeof desc, "convergence: running max of each Pi (eq. 36-37) over the window, "
                     "stage %d (%s)", j + 1,
                     o.floquet ? "exact steady state: final at the last rise" : "flat at the end: converged");
            rc = gq_results_put(res, key, "-", desc, o.nconv[j], 1 + 2 * np, o.conv[j], cols, NULL, err);
        }
        /* last time the running maximum rose, as a fraction of the window */
        if (!rc && o.nconv[j] > 1) {
            double last = 0;
            const double *cv = o.conv[j];
            for (int r = 1; r < o.nconv[j]; r++)
                for (int a = 1; a < 1 + 2 * np; a++)
                    if (cv[r * (1 + 2 * np) + a] > cv[(r - 1) * (1 + 2 * np) + a]) last = cv[r * (1 + 2 * np)];
            snprintf(key, sizeof key, "loadshare_dynamic.s%d_last_rise_fraction", j + 1);
            rc = gq_results_put_scalar(res, key, "-", o.window_s > 0 ? last / o.window_s : 0, err);
        }
    }
    free(tmp);
    if (!rc) rc = gq_results_put_scalar(res, "loadshare_dynamic.transient_s", "s", o.t0_s, err);
    if (!rc) rc = gq_results_put_scalar(res, "loadshare_dynamic.decay_time_s", "s", o.decay_time_s, err);
    if (!rc) rc = gq_results_put_scalar(res, "loadshare_dynamic.system_period_s", "s", o.system_period_s, err);
    if (!rc) rc = gq_results_put_scalar(res, "loadshare_dynamic.window_exact", "-", o.window_exact, err);
    if (!rc && isfinite(o.repeat_rel))
        rc = gq_results_put_scalar(res, "loadshare_dynamic.repeat_rel", "-", o.repeat_rel, err);
    if (!rc) rc = gq_results_put_scalar(res, "loadshare_dynamic.shots", "-", o.n_shots, err);
    if (!rc && o.n_shots > 0 && isfinite(o.repeat_shot[0]))
        rc = gq_results_put_vector(res, "loadshare_dynamic.repeat_by_window", "-",
                                   o.n_shots < 8 ? o.n_shots : 8, o.repeat_shot, err);
    if (!rc) rc = gq_results_put_text(res, "loadshare_dynamic.solver",
                                      o.floquet ? "floquet" : "arkode", err);
    if (!rc && o.parametric_period_s > 0)
        rc = gq_results_put_scalar(res, "loadshare_dynamic.parametric_period_s", "s", o.parametric_period_s, err);
    if (!rc) rc = gq_results_put_scalar(res, "loadshare_dynamic.steps", "-", (double)o.n_steps, err);
    if (!rc) rc = gq_results_put_scalar(res, "loadshare_dynamic.rhs_evaluations", "-", (double)o.n_rhs, err);
    if (!rc && o.floquet) rc = put_unum(m, &o, res, err);
    if (!rc && o.floquet && cfg->intervals) rc = dyn_reach(c, m, cfg, &o, res, err);
    else if (!rc && cfg->phase_samples > 0) rc = dyn_intervals(c, m, cfg, &o, res, err);
    gq_ls_dynamic_out_clear(&o);
    return rc;
}

const gq_analysis gq_analysis_loadshare_dynamic = {
    "loadshare_dynamic",
    "Dynamic planet load sharing (A7)",
    dy_configure,
    dy_run,
    dy_cfg_free,
};
