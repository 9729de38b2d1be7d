/*
** loadshare_dyn.h -- private to the dynamic load-sharing analysis: the
** assembled first-order system of eq. 15 with errors (loadshare_dynamic.c)
** that both solvers integrate, ARKODE's adaptive Dormand-Prince 5(4) and the
** Floquet solver of loadshare_floquet.c.
*/
#ifndef GQ_LOADSHARE_DYN_H
#define GQ_LOADSHARE_DYN_H

#include <complex.h>

#include "gq_loadshare.h"
#include "gq_model.h"

/* A lateral support of a central member in a frame turning relative to the
** carrier frame (see the top of this file). */
typedef struct rot_support {
    int ix;                 /* x coordinate; y is ix + 1 */
    double kx, ky;          /* N/m in the support's own axes */
    double cx, cy;          /* N s/m */
    double rate_rad_s;      /* rate of the support frame relative to the carrier frame */
    gq_frac rate;           /* the same, cycles per input revolution (exact) */
} rot_support;

typedef struct dyn {
    const gq_model *m;
    int n, nm, ncls;
    double *A;        /* n x n row-major: M^-1 (K_b' + K_w) */
    double *B;        /* n x n row-major: M^-1 (C_b + G), supports only */
    /* the same, compressed by rows over the pair [q, q'] (the model is sparse:
    ** block-diagonal stages plus couplings) */
    int *rp, *ci;     /* row pointers (n + 1), column indices into y = [q, q'] */
    double *cv;       /* values */
    double *minv;     /* diagonal of M^-1 */
    double *Fm;       /* M^-1 F */
    double complex *D;
    const double *nu;
    double w_in;      /* input speed, rad/s */
    double tscale;    /* time factor for the stiffness curves (speed scale) */
    double *cm;       /* mesh dashpots, N s/m */
    double *delta, *ddelta;
    int nrot;
    rot_support rot[3 * GQ_MAX_STAGES];
    /* the integrated state is z = y - ys, ys = [q_s, 0] the static displacement
    ** without errors: the torsional wind-up (large u) is taken out, so the
    ** relative tolerance applies to the motion about it, not to the wind-up */
    double *ys, *yfull, *zb;
    int whole_block;  /* tests: 1 = the Floquet solver's pass 1 as one block, not in slices (the same bits) */
} dyn;

/* ------------------------------------------------ Floquet solver */

/* One forced right-hand side of the superposition: the input torque (real,
** src = LS_GROUP_TORQUE), or the mesh-line errors of one error class of one
** source, Delta_n(t) = Re(D_n exp(i nu w t)) (src >= 0: the source index, its
** phase free; LS_GROUP_FIXED: errors without a free phase, the pin-hole
** errors). */
enum { LS_GROUP_TORQUE = -2, LS_GROUP_FIXED = -1 };
typedef struct ls_group {
    int src;
    double nu;                  /* rate, rad per input rad */
    double complex *D;          /* n_mesh mesh-line amplitudes, m (NULL for the torque) */
} ls_group;

/* The periodic steady state of every group over the parametric period Tp
** (the common period of the meshes and the anisotropic turning supports):
** the transmitted mesh force of group g at sample p (time p dt; p a
** multiple of stride) is P[(g (np / stride) + p / stride) n_mesh + e]; the steady state repeats as P(t + Tp) = mu_g P(t),
** mu_g = exp(i nu_g w Tp) (torque: mu = 1, P real). */
typedef struct ls_basis {
    int ng, n_mesh, nsrc;
    ls_group *g;
    double complex *Dstore;
    gq_err_source src[GQ_ERR_MAX_SOURCES];
    double phase0_rad[GQ_ERR_MAX_SOURCES];  /* the case's phases */
    double torque0_Nm;
    long np;
    double Tp_s, dt_s, w_in;
    int substeps;               /* as given to gq_ls_floquet_basis (the step: h_s) */
    int stride;                 /* 1: every output sample; 2: every other (the step-halving estimate) */
    int samples_per_step;       /* recorded samples per step (1, or -substeps) */
    double h_s;                 /* the RK4 step, s */
    double complex *mu;         /* ng */
    double complex *P;          /* ng x np x n_mesh */
    double periodic_rel;        /* max |X(Tp) - mu X(0)| / max |X(0)| of the second pass */
    long n_steps, n_rhs;        /* per column, both passes */
    int n_cols;                 /* integrated columns, both passes */
} ls_basis;

/* Build the basis over np output samples of Tp (time step dt = Tp / np),
** recording every stride-th; the RK4 step is h = stride dt / substeps
** (substeps >= 1 steps per recorded sample) or, substeps = -k <= -2, h = k
** stride dt (one step per k recorded samples, the samples between from the
** cubic Hermite interpolant of the displacements); np must be a multiple of
** stride (and of k stride). With stride 2 only the even samples are recorded: monodromy and particular solutions over [0, Tp] (pass 1),
** the periodic initial states (LAPACK zgesv), the steady states over [0, Tp]
** (pass 2). sign: transmitted-load signs of the meshes (gq_ls_static). */
int gq_ls_floquet_basis(const dyn *d, const gq_errors *e, const gq_kinematics *k, const double *sign,
                        double torque_Nm, double Tp_s, long np, int substeps, int stride, ls_basis *b,
                        gq_error *err);
void gq_ls_floquet_free(ls_basis *b);
/* The moment-matched mesh stiffness of every RK4 step of a basis with these
** np, substeps and stride (3 n_mesh values per step: at the step's start,
** middle and end), which depends on the meshes alone: the bases of systems
** that differ only in their supports (the further support readings) share
** it. Allocated (free()); NULL on bad arguments or out of memory. */
double *gq_ls_floquet_step_table(const dyn *d, double Tp_s, long np, int substeps, int stride);
/* gq_ls_floquet_basis with that table given (kqt from
** gq_ls_floquet_step_table with the same meshes, Tp_s, np, substeps and
** stride; NULL: computed here): the same basis, bit for bit. */
int gq_ls_floquet_basis_kt(const dyn *d, const gq_errors *e, const gq_kinematics *k, const double *sign,
                           double torque_Nm, double Tp_s, long np, int substeps, int stride, const double *kqt,
                           ls_basis *b, gq_error *err);

/* A large array that is written in full before it is read (no zeroing): 2 MB
** aligned and, where the kernel offers it, backed by transparent huge pages
** (one page fault per 2 MB instead of per 4 kB); below 4 MB plain malloc.
** Freed by free(); NULL for 0 bytes or when out of memory. */
void *gq_ls_alloc_large(size_t bytes);

/* Mesh forces F[p * n_mesh + e], p = 0..nt-1 (time p dt, over as many
** parametric periods as nt asks) for the source phases phase_rad[nsrc] and
** the input torque torque_factor x the basis torque. */
void gq_ls_floquet_forces(const ls_basis *b, const double *phase_rad, double torque_factor, long nt,
                          double *F);
/* The same at every every-th sample only (every a multiple of the basis'
** stride): F[(p / every) * n_mesh + e], p = 0, every, .. < nt. */
void gq_ls_floquet_forces_every(const ls_basis *b, const double *phase_rad, double torque_factor, long nt,
                                int every, double *F);

#endif
