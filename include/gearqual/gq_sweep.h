/*
** gq_sweep.h -- the sine-sweep base excitation of the transport analysis
** (Xiao et al. 2018 sec. V.B, eq. 18-22, the decoded table 7) and its two
** solvers: the LTI fast path (gq_lti, modal recursion) and ARKODE ERKStep
** Dormand-Prince 5(4) on the physical equations (gq_ode). Both are sampled on
** one grid and reduced by the same code (peaks, per-bin min/max), so the
** comparison of the two is a comparison of the integrators only.
**
** Profile. Eq. 21: f(t) = f_l 2^(n_s t / 60) (n_s octaves per minute); the
** segment limits seg_f_hz[] give the segment start times by eq. 21. Phase:
**   GQ_SWEEP_PHASE_PAPER        phi = 2 pi f(t) t                  (eq. 22 as printed)
**   GQ_SWEEP_PHASE_EXPONENTIAL  phi = 2 pi f_l (60/n_s)/ln 2 (2^(n_s t/60) - 1)
** (the true sweep, whose instantaneous frequency is f(t)). Segment kinds:
**   GQ_SWEEP_DISPLACEMENT  a = d^2/dt^2 [A sin phi] = A (phi'' cos phi - phi'^2 sin phi),
**                          level A in m (eq. 18-20 and the first branch of eq. 22)
**   GQ_SWEEP_ACCEL         a = L sin phi, level L in m/s^2 (branches 2-4 of eq. 22)
**
** Usage:
**     gq_sweep_profile p = {...}; gq_sweep_profile_init(&p, &err);
**     gq_sweep_grid *g = NULL; gq_sweep_grid_build(&p, 16.0, &g, &err);
**     gq_sweep_out *o = gq_sweep_out_alloc(n, 1000, p.t_end_s, &err);
**     gq_sweep_run_lti(&p, g, lti, o, &err);   or  gq_sweep_run_arkode(&p, g, &sys, o, &err);
**     ... o->peak_m[i] ...
**     gq_sweep_out_free(o); gq_sweep_grid_free(g);
*/
#ifndef GQ_SWEEP_H
#define GQ_SWEEP_H

#include "gq_core.h"
#include "gq_case.h"
#include "gq_model.h"
#include "gq_solvers.h"

#define GQ_SWEEP_MAX_SEG 16

enum { GQ_SWEEP_PHASE_PAPER = 0, GQ_SWEEP_PHASE_EXPONENTIAL = 1 };
enum { GQ_SWEEP_DISPLACEMENT = 0, GQ_SWEEP_ACCEL = 1 };

typedef struct gq_sweep_profile {
    int phase;                          /* GQ_SWEEP_PHASE_* */
    double f_low_hz;                    /* f_l of eq. 21 */
    double n_oct_per_min;               /* n_s of eq. 21 */
    int nseg;
    double seg_f_hz[GQ_SWEEP_MAX_SEG + 1]; /* segment limits by eq. 21 frequency; [0] = f_low */
    int seg_kind[GQ_SWEEP_MAX_SEG];     /* GQ_SWEEP_DISPLACEMENT or GQ_SWEEP_ACCEL */
    double seg_level[GQ_SWEEP_MAX_SEG]; /* m (displacement) or m/s^2 (accel), zero-to-peak */
    /* filled by gq_sweep_profile_init */
    double seg_t_s[GQ_SWEEP_MAX_SEG + 1]; /* segment start times, s; [nseg] = end */
    double t_end_s;
} gq_sweep_profile;

/* Validate and compute the segment times. GQ_EINPUT on a bad profile. */
int gq_sweep_profile_init(gq_sweep_profile *p, gq_error *err);

/* Base acceleration (m/s^2) of segment seg at time t (the segment's formula,
** no lookup: lets a step end on the left limit of a jump); *da (may be NULL)
** receives da/dt in m/s^3. */
double gq_sweep_accel_seg(const gq_sweep_profile *p, int seg, double t_s, double *da);

/* a(t) of segment seg at m times t_s[] into a[] and, when da is not NULL,
** da/dt into da[], several at once with glibc's vector sin, cos and expm1
** where the CPU has AVX2 or AVX-512: the same formulas, equal to
** gq_sweep_accel_seg within the rounding of the phase (the ARKODE path
** evaluates a step's stage times so, the LTI path its grid times). */
void gq_sweep_accel_seg_batch(const gq_sweep_profile *p, int seg, int m, const double *t_s, double *a, double *da);

/* Base acceleration at t with segment lookup (0 outside [0, t_end)). */
double gq_sweep_accel(const gq_sweep_profile *p, double t_s, double *da);

/* Instantaneous frequency phi'(t) / 2 pi, Hz (for the paper's phase
** f(t)(1 + t n_s ln2 / 60), which ends near 400 Hz for table 7). */
double gq_sweep_finst(const gq_sweep_profile *p, double t_s);

/* The sampling grid: blocks of constant step inside one segment, each step
** at most 1 / (samples_per_cycle * f_inst) over its block. */
typedef struct gq_sweep_block {
    double t0_s, t1_s, h_s;  /* t1 = t0 + nsteps h up to rounding; the exact block end */
    int nsteps, seg;
} gq_sweep_block;

typedef struct gq_sweep_grid {
    int nblocks;
    gq_sweep_block *b;
    long nsteps;            /* total */
    double samples_per_cycle;
} gq_sweep_grid;

int gq_sweep_grid_build(const gq_sweep_profile *p, double samples_per_cycle,
                        gq_sweep_grid **out, gq_error *err);
void gq_sweep_grid_free(gq_sweep_grid *g);

/* Reduced output of one solver run over all n coordinates. */
typedef struct gq_sweep_out {
    int n, nbins;
    double t_end_s;
    double *bin_t_s, *bin_f_hz;  /* bin centre time, instantaneous frequency there */
    double *bin_min, *bin_max;   /* n x nbins column-major by coordinate: [i + b n], m */
    double *peak_m;              /* n: max |x_i(t)| (cubic Hermite refined between samples) */
    double *peak_t_s;            /* n: time of that peak */
    long nsamples;               /* samples reduced */
    long nrhs, nsteps;           /* ARKODE: RHS evaluations, internal steps; LTI: 0, steps */
    long nfails;                 /* ARKODE: steps rejected by the error test; LTI: 0 */
    /* private: last sample per coordinate */
    double *xl, *vl;
    double tl;
    int have_last;
    /* optional (gq_sweep_out_keep_blocks): physical state x, v (n each) at the
    ** start of every grid block, filled by gq_sweep_run_lti; [ib * n + i] */
    double *blk_x, *blk_v;
    int nblk;
} gq_sweep_out;

gq_sweep_out *gq_sweep_out_alloc(int n, int nbins, double t_end_s, gq_error *err);
void gq_sweep_out_free(gq_sweep_out *o);
/* Ask gq_sweep_run_lti to keep the state at each of the grid's nblocks block
** starts (the restart points of gq_sweep_run_windows). GQ_ENOMEM. */
int gq_sweep_out_keep_blocks(gq_sweep_out *o, int nblocks, gq_error *err);

/* Fast path: the whole sweep through gq_lti (state reset to rest at t = 0).
** o has the outputs of s: every coordinate, or the s->nsel of gq_lti_select
** (o's coordinate i is then idx[i]; block states need every coordinate). */
int gq_sweep_run_lti(const gq_sweep_profile *p, const gq_sweep_grid *g, gq_lti *s,
                     gq_sweep_out *o, gq_error *err);

/* Testing hook: nonzero makes the reduction of samples take its generic
** loops even where the CPU has AVX-512 (both give the same bits). */
extern int gq_sweep_generic_reduce;

/* The physical system for ARKODE:
**   at rest:  M x'' + C x' + K x = -M r a(t)
**   running:  M x'' + (C + G) x' + (Kb + Kw + Kg(t)) x = -M r(t) a(t), with the
**             model's gyroscopic and centripetal terms at the input speed,
**             mesh stiffness from its curves, and r rotating with each carrier. */
typedef struct gq_sweep_sys {
    int n;
    const double *M, *C, *K, *r; /* K used at rest; running uses the model's Kb, Kw, meshes */
    int dir;                     /* GQ_DIR_X or GQ_DIR_Y (running: r of the planets rotates) */
    int running;
    const gq_model *m;           /* running only */
    const gq_case *c;            /* running only (planet angles) */
    double rtol, atol;           /* ARKODE tolerances (atol in m and m/s) */
} gq_sweep_sys;

int gq_sweep_run_arkode(const gq_sweep_profile *p, const gq_sweep_grid *g,
                        const gq_sweep_sys *sys, gq_sweep_out *o, gq_error *err);

/* One evaluation of the ARKODE path's right-hand side y' = f(t, y) (2n
** states x, v) in segment seg. vector_width: -1 the packed product the
** solver uses (its vector width chosen for the CPU), 4 or 8 that product with
** this width (the same bits either way), 0 the reference with the dense
** -M^-1 [K C] (dgemv). They agree to round-off (unit test). GQ_EINPUT,
** GQ_ENOMEM, GQ_ENUMERIC. */
int gq_sweep_arkode_rhs(const gq_sweep_profile *p, const gq_sweep_sys *sys, int seg, double t_s,
                        const double *y, double *ydot, int vector_width, gq_error *err);

/* The windowed cross-check. The LTI run `full` (made with
** gq_sweep_out_keep_blocks) gives the exact state at any grid instant: for
** each window [tw0[w], tw1[w]] (ascending, disjoint, inside [0, t_end]) both
** solvers start from that state at the last grid point <= tw0 (the LTI path
** from its block-start state, ARKODE DP5(4) from the same x, v) and cover
** the grid points up to the first >= tw1. Their samples are reduced into ol
** and oa (the same samples: peaks and bins over the windows only; a bin no
** window touches stays 0). s is the LTI model of `full` (its state is
** overwritten). GQ_EINPUT on windows that are not ascending and disjoint. */
int gq_sweep_run_windows(const gq_sweep_profile *p, const gq_sweep_grid *g, gq_lti *s,
                         const gq_sweep_out *full, const gq_sweep_sys *sys, int nwin,
                         const double *tw0, const double *tw1, gq_sweep_out *ol,
                         gq_sweep_out *oa, gq_error *err);

/* ---- the sweep analysis' settings ([sweep] of model.ini) ----------------- */

enum { GQ_SWEEP_SOLVER_LTI = 1, GQ_SWEEP_SOLVER_ARKODE = 2, GQ_SWEEP_SOLVER_BOTH = 3 };

typedef struct gq_sweep_settings {
    int requested;      /* the case has a [sweep] section (even empty); else the analysis does not run */
    gq_sweep_profile prof;
    int dir;            /* GQ_DIR_X / GQ_DIR_Y */
    int solvers;        /* GQ_SWEEP_SOLVER_* mask */
    int running;        /* 0 at rest (transport), 1 running model (ARKODE only) */
    double spc;         /* samples per cycle of f_inst */
    int bins;           /* output points */
    double rtol, atol;  /* ARKODE */
    double sig_frac;    /* coordinates with peak >= sig_frac * max peak enter the solver comparison */
    int crosscheck;     /* GQ_SWEEP_CROSSCHECK_*: with solver = both, ARKODE over windows or the whole sweep */
    double cc_cycles;   /* window half-width, cycles of f_inst at the peak (the start window: this many of f_low) */
} gq_sweep_settings;

enum { GQ_SWEEP_CROSSCHECK_WINDOWS = 0, GQ_SWEEP_CROSSCHECK_FULL = 1 };

/* Read [sweep] (every key optional, defaults = decoded table 7 and the
** documented values, docs/case-format.md). Implemented in
** src/analyses/sweep.c. GQ_EINPUT naming file, line and key. */
int gq_sweep_settings_read(gq_ini *ini, gq_sweep_settings *s, gq_error *err);

#endif
