/*
** gq_solvers.h -- solvers of the transport response (Xiao et al. 2018 sec. V):
** base-excitation load, damping matrix, the linear time-invariant fast path
** (modal superposition with an exact per-step recursion), frequency response
** functions, input PSD, Gaussian signal synthesis and Welch's PSD estimate.
**
** The equation of motion of the transmission on a shaker, in coordinates
** relative to the moving base (eq. 18-23 give the base acceleration a(t)):
**
**     M x'' + C x' + K x = -M r a(t)        x in m, a in m/s^2
**
** r is the influence vector of a unit base translation in direction x or y:
** central members' x (or y) = 1, u = 0; planet i, in the carrier frame,
** xi = sin(psi_i), eta = cos(psi_i) for y motion (xi = cos psi_i,
** eta = -sin psi_i for x motion), u = 0.
**
** Usage (fast path):
**     gq_lti *s = gq_lti_alloc(n, M, K, &c->damping, r, &err);
**     gq_lti_set_step(s, h_s, &err);             // plan: per-mode coefficients
**     gq_lti_run(s, nsteps, a, da, X, V, &err);  // execute, as often as needed
**     gq_lti_free(s);
** Usage (random):
**     gq_frf_direct(n, M, C, K, r, nf, f_hz, H, &err);
**     gq_welch *w = gq_welch_alloc(nseg, &err); gq_welch_run(w, x, n, fs, psd); gq_welch_free(w);
**
** Implemented in src/model/damping.c, src/solvers/lti.c, frf.c, welch.c.
** Matrices column-major n x n as in gq_model.h. No I/O, no printing.
*/
#ifndef GQ_SOLVERS_H
#define GQ_SOLVERS_H

#include <complex.h>
#include <stdint.h>

#include "gq_core.h"
#include "gq_case.h"
#include "gq_model.h"

/* ---- base excitation ---------------------------------------------------- */

enum { GQ_DIR_X = 0, GQ_DIR_Y = 1 };

/* Influence vector r (ndof) of a unit base translation in direction dir
** (GQ_DIR_X or GQ_DIR_Y) for the model m of case c (planet angles from
** c->stage[j].psi_rad). GQ_EINPUT on a bad direction or a model that does
** not match the case. */
int gq_base_influence(const gq_case *c, const gq_model *m, int dir, double *r, gq_error *err);

/* ---- damping (src/model/damping.c) ------------------------------------- */

/* Viscous damping coefficient 2 zeta_k w_k (1/s) of a mode of circular
** frequency w_rad_s under the case's damping model: modal (d->model 0):
** 2 modal_zeta w; Rayleigh (1): alpha + beta w^2. */
double gq_damping_mode_coef(const gq_damping *d, double w_rad_s);

/* Damping matrix C (n x n, N s/m, overwritten) for mass M and stiffness K:
** modal: C = M Phi diag(2 zeta w_k) Phi^T M with Phi mass-normalised
** (Phi^T M Phi = I, LAPACK dsygvd), so that Phi^T C Phi = diag(2 zeta w_k)
** exactly; Rayleigh: C = alpha M + beta K. GQ_EINPUT on negative
** parameters, GQ_ENUMERIC when M is not positive definite, GQ_ENOMEM. */
int gq_damping_matrix(const gq_damping *d, int n, const double *M, const double *K,
                      double *C, gq_error *err);

/* One line stating the damping choice ("modal, zeta = 0.02 on every mode"). */
const char *gq_damping_describe(const gq_damping *d, char *buf, size_t n);

/* ---- LTI fast path (src/solvers/lti.c) ---------------------------------- */

/* Modal model of M x'' + C x' + K x = -M r a(t) under classical (modal or
** Rayleigh) damping. Every mode is kept (no truncation): the recursion is
** exact for a load that is a cubic Hermite (a and da/dt given at the
** samples) or linear (da == NULL) interpolant of a(t) over each step, for
** any step size and any mode frequency (unconditionally stable, no
** dispersion). */
typedef struct gq_lti {
    int n;              /* physical coordinates */
    double *w_rad_s;    /* n circular frequencies, ascending (0 for rigid modes) */
    double *cdamp;      /* n modal damping coefficients 2 zeta w, 1/s */
    double *gamma;      /* n participation factors phi_k^T M r, kg^0.5 */
    double *phi;        /* n x n mass-normalised modes, column-major */
    /* private below */
    double h_s;         /* current step, 0 before gq_lti_set_step */
    double *coef;       /* per mode: E(2x2) and the load responses */
    double *q, *qd;     /* modal state */
    double *Qb, *Qdb;   /* modal chunk buffers */
    int chunk;
    int npad;           /* modes padded to a multiple of 8 (the layout of coef, q, qd, Qb, Qdb) */
    int nsel;           /* outputs per step (n, or the selection of gq_lti_select) */
    double *phisel;     /* nsel x n rows of phi for the selected outputs, or NULL */
    struct lti_pack *pack; /* the outputs' rows of phi packed for the product (lti.c) */
    struct lti_pack *gpack; /* the same rows grouped by their modes (gq_lti_run_grouped) */
} gq_lti;

/* Eigen-solve (K - w^2 M) phi = 0 (LAPACKE dsygvd), damping per mode from d,
** participation of r. M symmetric positive definite, K symmetric positive
** semidefinite (modes with w^2 < 1e-12 max w^2 are rigid, w = 0).
** GQ_ENUMERIC (M not positive definite, K indefinite), GQ_ENOMEM. */
gq_lti *gq_lti_alloc(int n, const double *M, const double *K, const gq_damping *d,
                     const double *r, gq_error *err);
void gq_lti_free(gq_lti *s);

/* Plan the step h_s > 0: exact per-mode propagators and load responses.
** Cheap (O(n) transcendental evaluations); call again to change h. */
int gq_lti_set_step(gq_lti *s, double h_s, gq_error *err);

/* Set the state (physical x0, v0 in m and m/s; NULL for zero). */
int gq_lti_reset(gq_lti *s, const double *x0, const double *v0, gq_error *err);

/* Output only the nsel coordinates idx[] (0-based) from gq_lti_run: X and
** V become nsel x nsteps. nsel = 0 (or idx NULL) restores all n. */
int gq_lti_select(gq_lti *s, int nsel, const int *idx, gq_error *err);

/* Advance nsteps steps of the planned size. a[0..nsteps] are the base
** accelerations (m/s^2) at the current time and the nsteps following
** samples, da[0..nsteps] their time derivatives (m/s^3), or da == NULL for a
** piecewise-linear load. X and V (nsel x nsteps, column-major; V may be NULL)
** receive the physical displacement (m) and velocity (m/s) after each step. */
int gq_lti_run(gq_lti *s, int nsteps, const double *a, const double *da,
               double *X, double *V, gq_error *err);

/* The same with the output rows in the order gq_lti_grouped_rows gives
** (row r of X and V is output row rows[r]: coordinate, or selection entry):
** rows whose modes are the same share the product's vectors, so fewer round-
** off zeros are carried (in the flagship 132 of 156 mode columns a step).
** Each row has the same bits as from gq_lti_run. */
int gq_lti_run_grouped(gq_lti *s, int nsteps, const double *a, const double *da, double *X, double *V,
                       gq_error *err);
const int *gq_lti_grouped_rows(const gq_lti *s);

/* ---- frequency response (src/solvers/frf.c) ----------------------------- */

/* Relative-displacement response to unit base acceleration,
** H(f) = (K - w^2 M + i w C)^-1 (-M r), s^2 (m per m/s^2), by LAPACKE zgesv
** at each of nf frequencies f_hz. H is n x nf column-major (H[i + k n]).
** GQ_ENUMERIC when the dynamic stiffness is singular at some f. */
int gq_frf_direct(int n, const double *M, const double *C, const double *K,
                  const double *r, int nf, const double *f_hz, double complex *H,
                  gq_error *err);

/* The same by modal superposition from a gq_lti (all modes):
** H(f) = -sum_k phi_k gamma_k / (w_k^2 - w^2 + i w c_k). */
int gq_frf_modal(const gq_lti *s, int nf, const double *f_hz, double complex *H,
                 gq_error *err);

/* Frequency grid over [f_lo, f_hi] Hz resolving every resonance: a
** geometric base grid of ratio (1 + base_step) plus, around each natural
** frequency fn[k] (Hz) with damping ratio zeta[k] > 0 inside the band,
** n_per_res points spread over fn (1 +- 10 zeta) and densest at fn; the
** band edges and the extra frequencies extra[0..nextra-1] (e.g. PSD
** breakpoints) are included. Ascending, unique. *f_out is malloc'ed (caller
** frees), *nf its length. */
int gq_frf_grid(double f_lo, double f_hi, double base_step, int nmodes, const double *fn,
                const double *zeta, int n_per_res, int nextra, const double *extra,
                double **f_out, int *nf, gq_error *err);

/* Integral of y(f) over the ascending grid f (trapezoid rule). */
double gq_trapz(int n, const double *f, const double *y);

/* ---- input PSD (src/solvers/welch.c) ------------------------------------ */

#define GQ_PSD_MAX_SEG 32

/* Acceleration PSD given by breakpoints: segment s covers [f[s], f[s+1]) Hz
** with W(f) = w0[s] (f / f[s])^b[s] g^2/Hz, b = slope in dB/oct / (10 log10 2)
** (eq. 23: 20-200 Hz +6 dB/oct from 0.002 g^2/Hz, 200-2000 Hz 0.2 g^2/Hz).
** W = 0 outside [f[0], f[nseg]]. */
typedef struct gq_psd {
    int nseg;
    double f_hz[GQ_PSD_MAX_SEG + 1];
    double w0_g2_per_hz[GQ_PSD_MAX_SEG]; /* level at the start of each segment */
    double b[GQ_PSD_MAX_SEG];            /* log-log slope, - */
} gq_psd;

/* Build from breakpoints: levels at every breakpoint (nlev = nbrk, log-log
** interpolation) or, when slopes_db_oct != NULL, a start level per segment
** (nlev = nbrk - 1) and a slope per segment. GQ_EINPUT (naming key, when
** given) on non-ascending or non-positive values. */
int gq_psd_init(int nbrk, const double *f_hz, int nlev, const double *level_g2_per_hz,
                const double *slopes_db_oct, gq_psd *p, const char *key, gq_error *err);
/* W(f) in g^2/Hz. */
double gq_psd_eval(const gq_psd *p, double f_hz);
/* Exact integral of W over [f_a, f_b] (power-law segments), g^2. */
double gq_psd_integral(const gq_psd *p, double f_a_hz, double f_b_hz);

/* ---- synthesis and Welch (src/solvers/welch.c, FFTW3) -------------------- */

/* A stationary Gaussian signal of N samples at fs_hz whose one-sided PSD is
** W(f) * GQ_G0^2 ((m/s^2)^2/Hz): complex normal spectral lines at
** k fs / N (seeded, reproducible: the same seed gives the same signal on
** every platform), inverse real FFT (FFTW). The signal is periodic with
** period N / fs. a receives m/s^2, da (may be NULL) the exact derivative
** m/s^3 from the same spectrum. N even >= 16. */
int gq_psd_synthesize(const gq_psd *p, double fs_hz, int N, uint64_t seed, double *a,
                      double *da, gq_error *err);

/* Welch's one-sided PSD estimate: Hann window, 50 % overlap, segment mean
** removed, scaled so that sum(psd) * fs / nseg is the mean square. */
typedef struct gq_welch gq_welch;
gq_welch *gq_welch_alloc(int nseg, gq_error *err);  /* nseg even >= 8, FFTW plan */
void gq_welch_free(gq_welch *w);
/* x[0..n-1] sampled at fs_hz -> psd[0..nseg/2] in unit^2/Hz at f = k fs/nseg.
** *nav receives the number of averaged segments. GQ_EINPUT when n < nseg. */
int gq_welch_run(gq_welch *w, const double *x, long n, double fs_hz, double *psd,
                 int *nav, gq_error *err);

#endif
