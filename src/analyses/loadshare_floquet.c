/*
** loadshare_floquet.c -- the periodic steady state of the dynamic
** load-sharing model (eq. 15 with the errors of eq. 24-26) by Floquet theory
** and superposition; the default solver of loadshare_dynamic.c.
**
** The model is LINEAR with periodic coefficients: y' = A(t) y + f(t), A of
** period Tp (the common period of every mesh stiffness curve and of every
** anisotropic support turning relative to its carrier), and f a sum of
**     f_T(t)                       the input torque (with A(t), period Tp),
**     Re(e^{i phi_s} g_s(t) e^{i nu_s w t})  one error source s (eq. 24-26),
** g_s of period Tp (the mesh stiffness times the source's mesh-line phasors
** D_s, gq_errors_phasors_split) and nu_s the rate of its error class. By
** linearity the response to any phases phi_s and any torque T is
**     y(t) = (T / T0) y_T(t) + sum_s Re(e^{i phi_s} Y_s(t)),
** Y_s the complex response to g_s e^{i nu_s w t}. The steady state of each
** is exact over one Tp (Floquet): with Phi the monodromy matrix over [0, Tp]
** and Y_p the response from rest, Y(Tp) = Phi Y(0) + Y_p(Tp); periodicity in
** the Floquet sense, Y(Tp) = mu Y(0) with mu = e^{i nu w Tp}, gives
**     (mu I - Phi) Y(0) = Y_p(Tp)            (LAPACK zgesv; mu = 1: torque),
** and then Y(t + m Tp) = mu^m Y(t): the steady state over the whole system
** period (20 Tp on the flagship) is the first Tp's record times mu^m. No
** transient is integrated and nothing is left to decay: the steady state is
** exact up to the integration error over one Tp (the slowest decay time of
** the flagship, 1 s, is 11 Tp, so marching would need ~15 decay times).
**
** Integration: the classical 4th-order Runge-Kutta scheme with FIXED steps on
** a block of columns (pass 1: the 2n columns of Phi and every forced
** column; pass 2: the forced columns from their periodic initial state). The
** mesh stiffness is the linear interpolation of 256 samples per mesh cycle
** (gq_model_mesh_k): its derivative jumps at every sample, by far the most
** at the four samples around each change of the number of tooth pairs, and
** these kinks fall inside the steps. On each step the curve is replaced by
** the quadratic with its first three moments over the step (mesh_k_step,
** exact integrals over the curve's linear pieces): the step's propagator
** then agrees with the true one to fourth order (the fourth-order Magnus
** expansion depends on the first two moments only), and the measured error
** shrinks 16-19x per halving of the step. The moments of every step are
** computed once and serve both passes. The output samples are step nodes
** (substeps steps between two of them) or, on request, one step spans
** several samples and the records between the nodes come from the cubic
** Hermite interpolant of the displacements (the rates are the other half of
** the state; error O(h^4), RK4's order). Why a fixed
** step and not ARKODE: (1) the kinks are known in advance and the step's
** moments take them in exactly, where an error-controlled scheme finds them
** only by rejecting steps; (2) one step advances 2n + ~20 right-hand sides at once
** (the monodromy and the superposed responses), a matrix of columns that
** shares every coefficient evaluation, where ARKODE integrates one state
** vector; (3) the accuracy is measured, not controlled: the analysis runs the
** basis at the step and at twice the step and publishes the difference of
** every coefficient as its numerical uncertainty (u_num, step halving). The
** adaptive ARKODE path stays as the cross-check ([loadshare] dynamic_solver
** = arkode, and gearqual run --nightly). Pure: no I/O.
**
** How the march is laid out, and why (measured on the flagship: n = 36,
** pass 1 on 96 columns, pass 2 on 24, 10368 steps; one basis at the step,
** fastest of repeated runs, CPU time, on a 2-core AVX-512 machine):
**   - every block array starts on a 64-byte boundary (blk_calloc). With
**     calloc's 16-byte alignment every vector load and store of BLK_W
**     doubles straddled two cache lines: 0.325 s per basis before, 0.261 s
**     after (0.38-0.40 s against 0.33 s at a higher load);
**   - pass 1 is marched in slices of BLK_SLICE = 24 columns (blk_march_sliced:
**     each column is an ODE of its own), every step of a tile of 32 steps
**     before the next slice, so a step streams one slice's state and RK4
**     temporaries (62 KB), not the whole block's (245 KB): 0.242 s against
**     0.261 s whole; 32 columns the same, 16 columns 0.266 s and 8 columns
**     0.316 s (fewer chunks share each walk of the sparse structure). With
**     the four bases on two cores the difference is within the noise;
**   - what depends on t alone is formed once per distinct rate (blk_dups:
**     the flagship's 10 error groups have 6 rates, its 3 anisotropic turning
**     supports 2) and pass 2's records take the phasors of the step
**     they start: 0.221 s against 0.233 s without;
**   - the right-hand side is not bound by its arithmetic: the same time with
**     its multiplies and adds contracted to FMA (off in this ISO C build, and
**     kept off: it changes the bits), with the rows of the constant part
**     taken two at a time, and with 12 chunks per group instead of 6; each
**     row's constant, mesh and support terms summed in registers (no
**     read-modify-write of the accelerations per mesh) was 8 % slower.
** Every variant gives the same bits (tested: the whole block against the
** slices).
**
** Floquet (1883); for the periodic boundary condition of a linear periodic
** system see e.g. Nayfeh & Balachandran, Applied Nonlinear Dynamics (1995),
** sec. 3.3.
*/
#include <lapacke.h>
#include <sys/mman.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gq_loadshare.h"
#include "loadshare_dyn.h"

/* The two loops that carry the cost, built for AVX2+FMA as well where the
** compiler can dispatch at load time (GCC's target_clones); the default
** clone is the portable build. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
#define GQ_HOT __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"), optimize("O3")))
#else
#define GQ_HOT
#endif

/* n zeroed doubles on a 64-byte boundary (a cache line: the blocks' vector
** loads and stores of BLK_W doubles then never straddle two lines) */
static double *blk_calloc(size_t n)
{
    void *p = NULL;
    size_t bytes = (n > 0 ? n : 1) * sizeof(double);
    bytes = (bytes + 63) / 64 * 64;
    if (posix_memalign(&p, 64, bytes) != 0) return NULL;
    memset(p, 0, bytes);
    return p;
}

/* a block of columns: Y[r * nc + c], rows r < n the displacements, n..2n-1 the rates */
typedef struct blk {
    const dyn *d;
    int n, nc;
    int c0;                    /* first forced column (the columns before are homogeneous; may be < 0 or >= nc in a slice) */
    int ng;
    const ls_group *g;         /* forced groups: the torque 1 column, the others 2 (Re, Im) */
    const int *gcol;           /* first column of each group (in a slice: may lie outside [0, nc)) */
    double *f;                 /* the error forcing of the meshes at column 0 of the block (row e at f + e fnc) */
    int fnc;                   /* row stride of f (nc; in a slice the whole block's) */
    struct blk *force;         /* the block whose columns blk_force forms (itself; a slice: the whole block, or
                               ** NULL when the slice holds no forced column) */
    const double complex *ph;  /* per group e^{i nu w t} at the stage's t (blk_tv) */
    const double *rc;          /* per turning support cos, sin of 2 rate t at the stage's t (blk_tv) */
    const int *gdup, *rdup;    /* blk_dups */
} blk;

/* What the right-hand side needs of the time t alone, the same for every
** column: the phasor e^{i nu w t} of every error group and the cos, sin of
** 2 rate t of every turning support. */
static void blk_tv(const blk *b, double t, double complex *ph, double *rc)
{
    const dyn *d = b->d;
    for (int a = 0; a < b->ng; a++)
        if (b->g[a].src != LS_GROUP_TORQUE)
            ph[a] = b->gdup[a] < a ? ph[b->gdup[a]] : cexp(I * b->g[a].nu * d->w_in * t);
    for (int a = 0; a < d->nrot && rc; a++) {
        const rot_support *r = &d->rot[a];
        double dk = 0.5 * (r->kx - r->ky), dc = 0.5 * (r->cx - r->cy), rt = r->rate_rad_s;
        rc[2 * a] = 1;
        rc[2 * a + 1] = 0;
        if (b->rdup[a] < a) { rc[2 * a] = rc[2 * b->rdup[a]]; rc[2 * a + 1] = rc[2 * b->rdup[a] + 1]; }
        else if (dk != 0 || dc != 0) { rc[2 * a] = cos(2.0 * rt * t); rc[2 * a + 1] = sin(2.0 * rt * t); }
    }
}

/* The same functions of t twice are computed once: gdup[g] is the first
** group with group g's rate (g itself when none before), rdup[a] the first
** anisotropic turning support with support a's rate (a itself when none
** before, or when a is isotropic: its cos, sin are 1, 0). */
static void blk_dups(const dyn *d, const ls_group *g, int ng, int *gdup, int *rdup)
{
    for (int a = 0; a < ng; a++) {
        gdup[a] = a;
        for (int q = 0; q < a; q++)
            if (g[q].src != LS_GROUP_TORQUE && g[a].src != LS_GROUP_TORQUE && g[q].nu == g[a].nu) { gdup[a] = q; break; }
    }
    int an[3 * GQ_MAX_STAGES];
    for (int a = 0; a < d->nrot; a++) {
        const rot_support *r = &d->rot[a];
        double dk = 0.5 * (r->kx - r->ky), dc = 0.5 * (r->cx - r->cy);   /* as blk_tv */
        an[a] = dk != 0 || dc != 0;
        rdup[a] = a;
        for (int q = 0; q < a && an[a]; q++)
            if (an[q] && d->rot[q].rate_rad_s == r->rate_rad_s) { rdup[a] = q; break; }
    }
}

/* The accelerations Acc (n x nc) of y' = A(t) y + f(t) for every column (the
** displacement half of y' is the rate half of y: the stepper uses it directly).
** b->ph, b->rc: the stage's phasors and support angles (blk_tv). same_t: t
** and kv are those of the call before (RK4's two mid-step stages): the error
** forcing of the meshes (blk_force) is kept. The columns in
** chunks of BLK_W (nc a multiple of it: the blocks are padded with zero
** columns), up to BLK_G chunks at a time (blk_rhs_group): every sparse row,
** mesh and support is walked once per group, its coefficients applied to each
** chunk of the group in vector registers. Every column's arithmetic is that of
** the plain loops, term by term in the same order (the constant part, the
** torque, the meshes in order, the turning supports), so the grouping does not
** change a bit. */
enum { BLK_W = 8, BLK_G = 6 };
typedef double blk_v __attribute__((vector_size(BLK_W * sizeof(double))));
typedef double blk_vu __attribute__((vector_size(BLK_W * sizeof(double)), aligned(sizeof(double)), may_alias));
#define vld(p) (*(const blk_vu *)(p))
#define vst(p, v) (*(blk_vu *)(p) = (v))

/* The columns c0 .. c0 + G BLK_W - 1 of blk_rhs (G <= BLK_G, a constant where
** it is inlined: the loops over the group unroll into registers). */
static inline __attribute__((always_inline)) void blk_rhs_group(const blk *b, const double *kv, const double *Y,
                                                                double *Acc, int c0, int G)
{
    const dyn *d = b->d;
    int n = b->n, nc = b->nc;
    const blk_v zero = {0};
    blk_v x[BLK_G];
    /* the constant part, row by row */
    for (int r = 0; r < n; r++) {
        for (int j = 0; j < G; j++) x[j] = zero;
        for (int a = d->rp[r]; a < d->rp[r + 1]; a++) {
            const double *y = Y + (size_t)d->ci[a] * nc + c0;
            double cv = d->cv[a];
            for (int j = 0; j < G; j++) x[j] -= cv * vld(y + j * BLK_W);
        }
        for (int j = 0; j < G; j++) vst(Acc + (size_t)r * nc + c0 + j * BLK_W, x[j]);
    }
    for (int g = 0; g < b->ng; g++)
        if (b->g[g].src == LS_GROUP_TORQUE && b->gcol[g] >= c0 && b->gcol[g] < c0 + G * BLK_W)
            for (int r = 0; r < n; r++)
                if (d->Fm[r] != 0) Acc[(size_t)r * nc + b->gcol[g]] += d->Fm[r];
    const double *fe = b->f;
    for (int e = 0; e < d->nm; e++) {
        const gq_mesh *ms = &d->m->mesh[e];
        double k = kv[e], cm = d->cm[e];
        blk_v sq[BLK_G], sr[BLK_G];
        for (int j = 0; j < G; j++) { sq[j] = zero; sr[j] = zero; }
        for (int a = 0; a < ms->nnz; a++) {
            double cf = ms->coef[a];
            const double *yq = Y + (size_t)ms->idx[a] * nc + c0, *yr = Y + (size_t)(n + ms->idx[a]) * nc + c0;
            for (int j = 0; j < G; j++) {
                sq[j] += cf * vld(yq + j * BLK_W);
                sr[j] += cf * vld(yr + j * BLK_W);
            }
        }
        for (int j = 0; j < G; j++) {
            sq[j] = -k * sq[j] - cm * sr[j];
            if (c0 + (j + 1) * BLK_W > b->c0) sq[j] += vld(fe + (size_t)e * b->fnc + c0 + j * BLK_W);   /* 0 but at the forced columns */
        }
        for (int a = 0; a < ms->nnz; a++) {
            double w = d->minv[ms->idx[a]] * ms->coef[a];
            double *acc = Acc + (size_t)ms->idx[a] * nc + c0;
            for (int j = 0; j < G; j++) vst(acc + j * BLK_W, vld(acc + j * BLK_W) + w * sq[j]);
        }
    }
    /* supports turning relative to the carrier: K(t), C(t) of loadshare_dyn.h */
    for (int a = 0; a < d->nrot; a++) {
        const rot_support *r = &d->rot[a];
        double kb = 0.5 * (r->kx + r->ky), dk = 0.5 * (r->kx - r->ky);
        double cb = 0.5 * (r->cx + r->cy), dc = 0.5 * (r->cx - r->cy);
        double c2 = b->rc[2 * a], s2 = b->rc[2 * a + 1], rt = r->rate_rad_s;
        double kxx = kb + dk * c2, kxy = dk * s2, kyy = kb - dk * c2;
        double cxx = cb + dc * c2, cxy = dc * s2, cyy = cb - dc * c2;
        double mx = d->minv[r->ix], my = d->minv[r->ix + 1];
        for (int j = 0; j < G; j++) {
            int cj = c0 + j * BLK_W;
            blk_v qx = vld(Y + (size_t)r->ix * nc + cj), qy = vld(Y + (size_t)(r->ix + 1) * nc + cj);
            blk_v vx = vld(Y + (size_t)(n + r->ix) * nc + cj), vy = vld(Y + (size_t)(n + r->ix + 1) * nc + cj);
            double *ax = Acc + (size_t)r->ix * nc + cj, *ay = ax + nc;
            blk_v ux = vx + rt * qy, uy = vy - rt * qx;
            vst(ax, vld(ax) - mx * (kxx * qx + kxy * qy + cxx * ux + cxy * uy));
            vst(ay, vld(ay) - my * (kxy * qx + kyy * qy + cxy * ux + cyy * uy));
        }
    }
}

/* The forcing of the error groups on each mesh at the columns: k Delta + c Delta' (eq. 26). */
GQ_HOT __attribute__((noinline)) static void blk_force(blk *b, const double *kv)
{
    const dyn *d = b->d;
    int nc = b->nc;
    double *fe = b->f;   /* nm x nc: the error terms of each mesh at the columns (0 elsewhere) */
    for (int e = 0; e < d->nm; e++) {
        double k = kv[e], cm = d->cm[e];
        for (int g = 0; g < b->ng; g++) {
            if (b->g[g].src == LS_GROUP_TORQUE) continue;
            double complex z = b->g[g].D[e] * b->ph[g], zd = I * b->g[g].nu * d->w_in * z;
            int c = b->gcol[g];
            fe[(size_t)e * nc + c] = k * creal(z) + cm * creal(zd);
            fe[(size_t)e * nc + c + 1] = k * cimag(z) + cm * cimag(zd);
        }
    }
}

GQ_HOT static void blk_rhs(blk *b, int same_t, const double *kv, const double *Y, double *Acc)
{
    int nc = b->nc;
    if (!same_t && b->force) {
        b->force->ph = b->ph;
        blk_force(b->force, kv);
    }
    /* the chunks in groups of BLK_G, the last group the rest */
    int nch = nc / BLK_W;
    for (int c = 0; c < nch; c += BLK_G) {
        int c0 = c * BLK_W;
        switch (nch - c < BLK_G ? nch - c : BLK_G) {
        case 1: blk_rhs_group(b, kv, Y, Acc, c0, 1); break;
        case 2: blk_rhs_group(b, kv, Y, Acc, c0, 2); break;
        case 3: blk_rhs_group(b, kv, Y, Acc, c0, 3); break;
        case 4: blk_rhs_group(b, kv, Y, Acc, c0, 4); break;
        case 5: blk_rhs_group(b, kv, Y, Acc, c0, 5); break;
        default: blk_rhs_group(b, kv, Y, Acc, c0, BLK_G); break;
        }
    }
}

/* The mesh stiffness over one step [t, t + h] as the quadratic with its
** first three moments (the L2 projection on the step, Legendre P0..P2),
** evaluated at t, t + h/2, t + h: kq[3 * e + 0..2]. The curve is piecewise
** linear between its samples; the moments are exact (2-point Gauss-Legendre
** on every linear piece, exact for the cubic integrands). */
static void mesh_k_step(const dyn *d, double t, double h, double *kq)
{
    static const double gx = 0.57735026918962576451;   /* 1/sqrt(3) */
    const gq_model *m = d->m;
    for (int e = 0; e < d->nm; e++) {
        const gq_mesh *me = &m->mesh[e];
        if (!me->curve_N_per_m || me->ncurve <= 0) {
            kq[3 * e] = kq[3 * e + 1] = kq[3 * e + 2] = me->k_mean_N_per_m;
            continue;
        }
        double f = m->f_mesh_hz[me->stage] * d->tscale, ns = me->ncurve;
        /* sample nodes in (t, t + h): x = (f t + phase) ns integer */
        double x0 = (f * t + me->phase_cycles) * ns, x1 = (f * (t + h) + me->phase_cycles) * ns;
        double a0 = 0, a1 = 0, a2 = 0, xa = x0;
        const double *cv = me->curve_N_per_m;
        int nsi = me->ncurve;
        while (xa < x1) {
            double xf = floor(xa), xb = xf + 1.0;
            if (xb > x1) xb = x1;
            /* the curve between its samples i and i + 1 (periodic): linear in x */
            long i = (long)fmod(xf, (double)nsi);
            if (i < 0) i += nsi;
            double k0 = cv[i], dk = cv[(i + 1) % nsi] - k0;
            double xm = 0.5 * (xa + xb), xh = 0.5 * (xb - xa);
            for (int g = -1; g <= 1; g += 2) {
                double x = xm + g * gx * xh;
                double k = k0 + (x - xf) * dk;
                double u = 2.0 * (x - x0) / (x1 - x0) - 1.0, w = xh / (x1 - x0);   /* du/2 */
                a0 += w * k;
                a1 += w * k * u;
                a2 += w * k * 0.5 * (3.0 * u * u - 1.0);
            }
            xa = xb;
        }
        /* Legendre coefficients c_j = (2j + 1)/2 int_{-1}^{1} k P_j du; the sums are int/2 */
        double c0 = a0, c1 = 3.0 * a1, c2 = 5.0 * a2;
        kq[3 * e] = c0 - c1 + c2;
        kq[3 * e + 1] = c0 - 0.5 * c2;
        kq[3 * e + 2] = c0 + c1 + c2;
    }
}

void *gq_ls_alloc_large(size_t bytes)
{
    void *p = NULL;
    if (bytes == 0) return NULL;
    if (bytes < ((size_t)4 << 20)) return malloc(bytes);
    if (posix_memalign(&p, (size_t)2 << 20, bytes) != 0) return NULL;
#ifdef MADV_HUGEPAGE
    madvise(p, bytes, MADV_HUGEPAGE);
#endif
    return p;
}

void gq_ls_floquet_free(ls_basis *b)
{
    if (!b) return;
    free(b->g); free(b->Dstore); free(b->mu); free(b->P);
    memset(b, 0, sizeof *b);
}

/* The mesh projections S[e * nc + c] = b_e . q of every column (rows 0..n-1
** of Y: displacements; rows n..2n-1 with Y + n nc: rates). */
static void blk_project(const blk *b, const double *Y, double *S)
{
    int nc = b->nc;
    for (int e = 0; e < b->d->nm; e++) {
        const gq_mesh *ms = &b->d->m->mesh[e];
        double *Se = S + (size_t)e * nc;
        for (int c = 0; c < nc; c++) Se[c] = 0;
        for (int a = 0; a < ms->nnz; a++) {   /* the order of bdot1's sum, column by column */
            const double *y = Y + (size_t)ms->idx[a] * nc;
            double cf = ms->coef[a];
            for (int c = 0; c < nc; c++) Se[c] += cf * y[c];
        }
    }
}

/* The transmitted mesh forces of every group at recorded sample p of np (time t)
** from the mesh projections S of the columns (eq. 32-33, with the stiffness
** at the sample). */
static void blk_record(const blk *b, long p, long np, double t, const double *S, const double *sign,
                       double complex *P, int ngrp_out, const double complex *pht, double complex *phw)
{
    const dyn *d = b->d;
    int nm = d->nm, nc = b->nc;
    double kt[2 * GQ_MAX_STAGES * GQ_MAX_PLANETS];
    for (int e = 0; e < nm; e++) kt[e] = gq_model_mesh_k(d->m, e, t * d->tscale);
    if (!pht) {   /* between the step nodes: the phasors at t */
        blk_tv(b, t, phw, NULL);
        pht = phw;
    }
    for (int g = 0; g < ngrp_out; g++) {
        int c = b->gcol[g];
        double complex ph = b->g[g].src == LS_GROUP_TORQUE ? 0 : pht[g];
        for (int e = 0; e < nm; e++) {
            const double *Se = S + (size_t)e * nc;
            double complex v;
            if (b->g[g].src == LS_GROUP_TORQUE) v = Se[c];
            else v = Se[c] + I * Se[c + 1] - b->g[g].D[e] * ph;
            P[((size_t)g * np + p) * nm + e] = sign[e] * kt[e] * v;   /* eq. 32-33 */
        }
    }
}

/* The moment-matched stiffness of every step (mesh_k_step): kqt[s * 3 nm + 3 e + 0..2]. */
static void mesh_k_table(const dyn *d, long nstep, double h, double *kqt)
{
    for (long s = 0; s < nstep; s++) mesh_k_step(d, s * h, h, kqt + (size_t)s * 3 * d->nm);
}

/* One classical RK4 step of the block (step h) on [q, v] = [Y, Y + H]:
** the q-stages are the v of the stage before. kq: the step's moment-matched
** stiffness (3 per mesh); ph3, rc3: blk_tv at t, t + h/2, t + h (ng and
** 2 nrot entries apart). wk: 7 H doubles. */
static inline __attribute__((always_inline)) void blk_step(blk *b, double h, const double *kq, double *kv, double *Y,
                                                           double *wk, const double complex *ph3, const double *rc3)
{
    size_t H = (size_t)b->n * b->nc;
    int nm = b->d->nm, ng = b->ng, nr2 = 2 * b->d->nrot;
    double *a1 = wk, *a2 = wk + H, *a3 = wk + 2 * H, *a4 = wk + 3 * H, *yt = wk + 4 * H;
    double *q = Y, *v = Y + H, *qt = yt, *vt = yt + H, *vs = wk + 6 * H;
    double h2 = 0.5 * h, h6 = h / 6.0;
    /* stage 1 at (q, v); vs accumulates v + 2 v2 + 2 v3 + v4 for the q update */
    for (int e = 0; e < nm; e++) kv[e] = kq[3 * e];
    b->ph = ph3;
    b->rc = rc3;
    blk_rhs(b, 0, kv, Y, a1);
#pragma omp simd
    for (size_t a = 0; a < H; a++) {
        qt[a] = q[a] + h2 * v[a];
        vt[a] = v[a] + h2 * a1[a];
        vs[a] = v[a] + 2.0 * vt[a];
    }
    for (int e = 0; e < nm; e++) kv[e] = kq[3 * e + 1];
    b->ph = ph3 + ng;
    b->rc = rc3 + nr2;
    blk_rhs(b, 0, kv, yt, a2);
#pragma omp simd
    for (size_t a = 0; a < H; a++) {
        qt[a] = q[a] + h2 * vt[a];
        vt[a] = v[a] + h2 * a2[a];
        vs[a] += 2.0 * vt[a];
    }
    blk_rhs(b, 1, kv, yt, a3);
#pragma omp simd
    for (size_t a = 0; a < H; a++) {
        qt[a] = q[a] + h * vt[a];
        vt[a] = v[a] + h * a3[a];
        vs[a] += vt[a];
    }
    for (int e = 0; e < nm; e++) kv[e] = kq[3 * e + 2];
    b->ph = ph3 + 2 * ng;
    b->rc = rc3 + 2 * nr2;
    blk_rhs(b, 0, kv, yt, a4);
#pragma omp simd
    for (size_t a = 0; a < H; a++) {
        q[a] += h6 * vs[a];
        v[a] += h6 * (a1[a] + 2.0 * (a2[a] + a3[a]) + a4[a]);
    }
}

/* The time tables of a step from t = s h (blk_tv at t, t + h/2, t + h; the
** times as blk_step's stages form them). */
static void blk_tv3(const blk *b, double t, double h, double complex *ph3, double *rc3)
{
    int ng = b->ng, nr2 = 2 * b->d->nrot;
    double h2 = 0.5 * h;
    blk_tv(b, t, ph3, rc3);
    blk_tv(b, t + h2, ph3 + ng, rc3 + nr2);
    blk_tv(b, t + h, ph3 + 2 * ng, rc3 + 2 * nr2);
}

/* RK4 with fixed steps over [0, np dt]: h = stride dt / substeps (substeps
** >= 1 steps per recorded sample) or, with substeps = 1 and sps > 1, h = sps
** stride dt (one step per sps recorded samples). The mesh stiffness of each
** step is its moment-matched quadratic (mesh_k_step; kqt of mesh_k_table). When P is given, the
** transmitted mesh forces of every group at every recorded sample (every
** stride-th): at the step nodes from the state, between them (sps > 1) from
** the cubic Hermite interpolant of the displacements on the step (the
** displacements and rates at both ends; error O(h^4), the order of RK4).
** ph3, rc3: room for one step's time tables (blk_tv3). */
GQ_HOT static void blk_march(blk *b, long np, int substeps, int sps, int stride, double dt, double *Y,
                             double *wk, const double *kqt, double *kv, const double *sign, double complex *P,
                             int ngrp_out, double *S0, double *S1, double complex *ph3, double *rc3)
{
    const dyn *d = b->d;
    size_t H = (size_t)b->n * b->nc;
    double *v = Y + H;
    double h = dt * stride * sps / substeps;
    long nstep = np / stride / sps * substeps;
    size_t ns = (size_t)d->nm * b->nc;
    int nm = d->nm;
    for (long s = 0; s < nstep; s++) {
        double t = s * h;
        blk_tv3(b, t, h, ph3, rc3);
        if (P && s % substeps == 0) {   /* a node: the phasors at t are the step's first */
            blk_project(b, Y, S0);
            blk_record(b, s / substeps * sps, np / stride, t, S0, sign, P, ngrp_out, ph3, NULL);
            if (sps > 1) blk_project(b, v, S0 + ns);   /* the rates at the node */
        }
        blk_step(b, h, kqt + (size_t)s * 3 * nm, kv, Y, wk, ph3, rc3);
        if (P && sps > 1) {
            /* the samples inside the step: cubic Hermite of the projections */
            blk_project(b, Y, S1);
            blk_project(b, v, S1 + ns);
            for (int j = 1; j < sps; j++) {
                double th = (double)j / sps, t2 = th * th, t3 = t2 * th;
                double h00 = 2 * t3 - 3 * t2 + 1, h10 = (t3 - 2 * t2 + th) * h, h01 = 3 * t2 - 2 * t3,
                       h11 = (t3 - t2) * h;
                double *Si = S1 + 2 * ns;
                for (size_t a = 0; a < ns; a++)
                    Si[a] = h00 * S0[a] + h10 * S0[ns + a] + h01 * S1[a] + h11 * S1[ns + a];
                blk_record(b, s * sps + j, np / stride, t + th * h, Si, sign, P, ngrp_out, NULL, ph3);
            }
        }
    }
}

/* The march of blk_march without records (pass 1), in slices of columns:
** every column is an ODE of its own (A(t) acts column by column), so each
** slice of W columns (a multiple of BLK_W) is copied into a compact 2n x W
** block and marched over a tile of BLK_TILE steps before the next slice
** takes the same steps: a slice's state and RK4 temporaries stay in L1
** across its steps. The time tables of the tile (blk_tv3) are formed once and
** serve every slice. Each column's arithmetic is blk_march's, term by term,
** so the result does not change a bit. GQ_ENOMEM on failure. */
enum { BLK_TILE = 32, BLK_SLICE = 3 * BLK_W };
GQ_HOT static int blk_march_sliced(const blk *b, long nstep, double h, double *Y, const double *kqt, double *kv,
                                   int W)
{
    const dyn *d = b->d;
    int n = b->n, nc = b->nc, nm = d->nm, ng = b->ng, nr2 = 2 * d->nrot;
    /* the slices: the homogeneous chunks and the forced ones apart (blk_force
    ** then runs in the forced slices only), each part in slices of at most W
    ** columns, as even as whole chunks allow */
    int wch = W / BLK_W > 0 ? W / BLK_W : 1, nch = nc / BLK_W, hch = b->c0 / BLK_W < nch ? b->c0 / BLK_W : nch;
    if (hch < 0) hch = 0;
    int *cut = gq_calloc((size_t)nch + 2, sizeof(int)), nsl = 0;   /* slice sl: columns cut[sl] .. cut[sl + 1] - 1 */
    if (!cut) return GQ_ENOMEM;
    for (int part = 0; part < 2; part++) {
        int a = part ? hch : 0, z = part ? nch : hch, k = (z - a + wch - 1) / wch;
        for (int q = 1; q <= k; q++) cut[++nsl] = (a + (int)((long)(z - a) * q / k)) * BLK_W;
    }
    double *Ys = blk_calloc((size_t)2 * n * nc);
    double *fs = blk_calloc((size_t)nm * nc);   /* the whole block's forcing, shared by the slices */
    double *wk = blk_calloc((size_t)7 * n * wch * BLK_W);   /* the RK4 temporaries of the widest slice */
    int *gcs = gq_calloc((size_t)nsl * ng, sizeof(int));
    blk *bs = gq_calloc((size_t)nsl, sizeof(blk));
    double complex *pht = gq_calloc((size_t)BLK_TILE * 3 * ng, sizeof(double complex));
    double *rct = gq_calloc((size_t)BLK_TILE * 3 * (nr2 > 0 ? nr2 : 1), sizeof(double));
    int rc = GQ_OK;
    if (!Ys || !fs || !wk || !gcs || !bs || !pht || !rct) { rc = GQ_ENOMEM; goto out; }
    blk bf = *b;   /* blk_force on the whole block's columns */
    bf.f = fs;
    bf.fnc = nc;
    bf.force = &bf;
    for (int sl = 0; sl < nsl; sl++) {
        int cs = cut[sl], ws = cut[sl + 1] - cs;
        for (int g = 0; g < ng; g++) gcs[(size_t)sl * ng + g] = b->gcol[g] - cs;
        bs[sl] = *b;
        bs[sl].nc = ws;
        bs[sl].c0 = b->c0 - cs;
        bs[sl].gcol = gcs + (size_t)sl * ng;
        bs[sl].f = fs + cs;
        bs[sl].fnc = nc;
        bs[sl].force = bs[sl].c0 < ws ? &bf : NULL;
        double *y = Ys + (size_t)2 * n * cs;
        for (int r = 0; r < 2 * n; r++) memcpy(y + (size_t)r * ws, Y + (size_t)r * nc + cs, sizeof(double) * ws);
    }
    for (long s0 = 0; s0 < nstep; s0 += BLK_TILE) {
        int nk = nstep - s0 < BLK_TILE ? (int)(nstep - s0) : BLK_TILE;
        for (int k = 0; k < nk; k++)
            blk_tv3(b, (s0 + k) * h, h, pht + (size_t)k * 3 * ng, rct + (size_t)k * 3 * nr2);
        for (int sl = 0; sl < nsl; sl++) {
            double *y = Ys + (size_t)2 * n * cut[sl];
            for (int k = 0; k < nk; k++) {
                long s = s0 + k;
                blk_step(&bs[sl], h, kqt + (size_t)s * 3 * nm, kv, y, wk, pht + (size_t)k * 3 * ng,
                         rct + (size_t)k * 3 * nr2);
            }
        }
    }
    for (int sl = 0; sl < nsl; sl++) {
        int cs = cut[sl], ws = cut[sl + 1] - cs;
        const double *y = Ys + (size_t)2 * n * cs;
        for (int r = 0; r < 2 * n; r++) memcpy(Y + (size_t)r * nc + cs, y + (size_t)r * ws, sizeof(double) * ws);
    }
out:
    free(cut); free(Ys); free(fs); free(wk); free(gcs); free(bs); free(pht); free(rct);
    return rc;
}

/* The forced groups of an error set: the torque, then every error class of
** the fixed errors and of each source with a nonzero phasor. */
static int make_groups(const dyn *d, const gq_errors *e, const gq_kinematics *k, ls_basis *b)
{
    const gq_model *m = d->m;
    int nm = m->n_mesh, ncls = GQ_ERR_NCLASS(m->n_stages);
    b->nsrc = gq_errors_sources(e, b->src);
    for (int s = 0; s < b->nsrc; s++) b->phase0_rad[s] = gq_errors_source_ecc((gq_errors *)e, &b->src[s])->phase_rad;
    size_t blkn = (size_t)nm * ncls;
    double complex *Df = gq_calloc(blkn, sizeof(double complex));
    double complex *Ds = gq_calloc(blkn * (b->nsrc > 0 ? b->nsrc : 1), sizeof(double complex));
    int maxg = 1 + ncls * (1 + b->nsrc);
    b->g = gq_calloc((size_t)maxg, sizeof(ls_group));
    b->Dstore = gq_calloc((size_t)maxg * nm, sizeof(double complex));
    if (!Df || !Ds || !b->g || !b->Dstore) { free(Df); free(Ds); return GQ_ENOMEM; }
    gq_errors_phasors_split(e, m, k, b->src, b->nsrc, Df, Ds);
    b->ng = 1;
    b->g[0].src = LS_GROUP_TORQUE;
    for (int s = -1; s < b->nsrc; s++) {
        const double complex *D = s < 0 ? Df : Ds + (size_t)s * blkn;
        for (int c = 0; c < ncls; c++) {
            int any = 0;
            for (int n = 0; n < nm; n++) any |= D[(size_t)n * ncls + c] != 0;
            if (!any) continue;
            ls_group *g = &b->g[b->ng];
            g->src = s < 0 ? LS_GROUP_FIXED : s;
            g->nu = k->nu[c];
            g->D = b->Dstore + (size_t)b->ng * nm;
            for (int n = 0; n < nm; n++) g->D[n] = D[(size_t)n * ncls + c];
            b->ng++;
        }
    }
    free(Df);
    free(Ds);
    return GQ_OK;
}

/* The RK4 steps over [0, Tp] of a basis (np samples, substeps, stride as
** gq_ls_floquet_basis), and the step h. */
static long floquet_steps(double Tp_s, long np, int substeps, int stride, double *h_s)
{
    int sps = substeps < 0 ? -substeps : 1, sub = substeps < 0 ? 1 : substeps;
    *h_s = Tp_s / (double)np * stride * sps / sub;
    return np / stride / sps * sub;
}

double *gq_ls_floquet_step_table(const dyn *d, double Tp_s, long np, int substeps, int stride)
{
    if (substeps == 0 || stride < 1 || np <= 0 || np % ((long)stride * (substeps < 0 ? -substeps : 1)) != 0)
        return NULL;
    double h;
    long nstep = floquet_steps(Tp_s, np, substeps, stride, &h);
    double *kq = gq_calloc(3 * (size_t)d->nm * (size_t)nstep + 1, sizeof(double));
    if (kq) mesh_k_table(d, nstep, h, kq);
    return kq;
}

int gq_ls_floquet_basis(const dyn *d, const gq_errors *e, const gq_kinematics *k, const double *sign,
                        double torque_Nm, double Tp_s, long np, int substeps, int stride, ls_basis *b,
                        gq_error *err)
{
    return gq_ls_floquet_basis_kt(d, e, k, sign, torque_Nm, Tp_s, np, substeps, stride, NULL, b, err);
}

int gq_ls_floquet_basis_kt(const dyn *d, const gq_errors *e, const gq_kinematics *k, const double *sign,
                           double torque_Nm, double Tp_s, long np, int substeps, int stride, const double *kqt,
                           ls_basis *b, gq_error *err)
{
    memset(b, 0, sizeof *b);
    if (substeps == 0 || stride < 1 || np <= 0 || np % ((long)stride * (substeps < 0 ? -substeps : 1)) != 0)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL,
                            "gq_ls_floquet_basis: %ld samples are not whole steps (substeps %d, stride %d)", np,
                            substeps, stride);
    int n = d->n, n2 = 2 * n, nm = d->nm, rc;
    double *kq = NULL, *kv = NULL, *Y = NULL, *wk = NULL, *s = NULL, *Y0 = NULL, *Yst = NULL;
    double complex *Z = NULL, *Zr = NULL, *ph = NULL;
    lapack_int *ipiv = NULL;
    double rc3[3 * 2 * 3 * GQ_MAX_STAGES];
    double *S0 = NULL;
    int sps = substeps < 0 ? -substeps : 1;   /* recorded samples per step */
    int sub = substeps < 0 ? 1 : substeps;    /* steps per recorded sample */
    b->n_mesh = nm;
    b->np = np;
    b->Tp_s = Tp_s;
    b->dt_s = Tp_s / (double)np;
    b->w_in = d->w_in;
    b->substeps = substeps;
    b->stride = stride;
    b->samples_per_step = sps;
    b->h_s = b->dt_s * stride * sps / sub;
    b->torque0_Nm = torque_Nm;
    if ((rc = make_groups(d, e, k, b))) goto nomem;
    int ng = b->ng, nf = 1 + 2 * (ng - 1);      /* forced columns */
    int *gcol1 = gq_calloc((size_t)ng, sizeof(int)), *gcol2 = gq_calloc((size_t)ng, sizeof(int));
    int *gdup = gq_calloc((size_t)ng, sizeof(int));
    /* the blocks padded with zero columns to whole chunks of blk_rhs */
    int nc1 = (n2 + nf + BLK_W - 1) / BLK_W * BLK_W, nc2 = (nf + BLK_W - 1) / BLK_W * BLK_W;
    size_t N1 = (size_t)n2 * nc1;
    Y = blk_calloc(N1);
    long nstep = np / stride / sps * sub;
    if (!kqt) kq = gq_calloc(3 * (size_t)nm * nstep, sizeof(double));
    kv = gq_calloc((size_t)nm, sizeof(double));
    wk = blk_calloc(7 * N1 / 2 + 1);
    s = blk_calloc((size_t)nm * nc1);
    b->mu = gq_calloc((size_t)ng, sizeof(double complex));
    b->P = gq_ls_alloc_large((size_t)ng * (np / stride) * nm * sizeof(double complex));
    Z = gq_calloc((size_t)n2 * n2, sizeof(double complex));
    Zr = gq_calloc((size_t)n2, sizeof(double complex));
    ipiv = gq_calloc((size_t)n2, sizeof(lapack_int));
    ph = gq_calloc(3 * (size_t)ng, sizeof(double complex));
    Y0 = gq_calloc((size_t)n2 * nc2, sizeof(double));
    Yst = blk_calloc((size_t)n2 * nc2);
    S0 = blk_calloc(5 * (size_t)nm * nc2);
    if (!S0 || !gcol1 || !gcol2 || !gdup || (!kq && !kqt) || !kv || !Y || !wk || !s || !b->mu || !b->P || !Z || !Zr || !ipiv || !ph || !Y0 || !Yst) {
        free(gcol1); free(gcol2); free(gdup);
        goto nomem;
    }
    for (int g = 0, c = 0; g < ng; g++) {
        gcol1[g] = n2 + c;
        gcol2[g] = c;
        c += g == 0 ? 1 : 2;
    }
    /* pass 1: Phi (identity start) and the forced columns from rest */
    for (int r = 0; r < n2; r++) Y[(size_t)r * nc1 + r] = 1.0;
    int rdup[3 * GQ_MAX_STAGES];
    blk_dups(d, b->g, ng, gdup, rdup);
    blk b1 = {d, n, nc1, n2, ng, b->g, gcol1, s, nc1, NULL, NULL, NULL, gdup, rdup};
    b1.force = &b1;
    if (!kqt) {
        mesh_k_table(d, nstep, b->dt_s * stride * sps / sub, kq);
        kqt = kq;
    }
    if (!d->whole_block) {
        if (blk_march_sliced(&b1, nstep, b->h_s, Y, kqt, kv, BLK_SLICE))
            rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare_dynamic: out of memory");
    } else
        blk_march(&b1, np, sub, sps, stride, b->dt_s, Y, wk, kqt, kv, sign, NULL, 0, NULL, NULL, ph, rc3);
    /* periodic initial states: (mu I - Phi) Y0 = Yp(Tp) */
    for (int g = 0; g < ng && !rc; g++) {
        double complex mu = g == 0 ? 1.0 : cexp(I * b->g[g].nu * d->w_in * Tp_s);
        b->mu[g] = mu;
        for (int r = 0; r < n2; r++)
            for (int c = 0; c < n2; c++)
                Z[r + (size_t)c * n2] = (r == c ? mu : 0) - Y[(size_t)r * nc1 + c];
        for (int r = 0; r < n2; r++)
            Zr[r] = Y[(size_t)r * nc1 + gcol1[g]] + (g ? I * Y[(size_t)r * nc1 + gcol1[g] + 1] : 0);
        lapack_int info = LAPACKE_zgesv(LAPACK_COL_MAJOR, n2, 1, (lapack_complex_double *)Z, n2, ipiv,
                                        (lapack_complex_double *)Zr, n2);
        if (info != 0) {
            rc = gq_error_set(err, GQ_ENUMERIC, NULL, 0, NULL,
                              "loadshare_dynamic: mu I - Phi is singular (a Floquet multiplier on the unit "
                              "circle: an undamped or unsupported mode; zgesv info %d)", (int)info);
            break;
        }
        for (int r = 0; r < n2; r++) {
            Y0[(size_t)r * nc2 + gcol2[g]] = creal(Zr[r]);
            if (g) Y0[(size_t)r * nc2 + gcol2[g] + 1] = cimag(Zr[r]);
        }
    }
    if (!rc) {
        /* pass 2: the steady states over [0, Tp], recorded */
        memcpy(Yst, Y0, sizeof(double) * (size_t)n2 * nc2);
        memset(s, 0, sizeof(double) * (size_t)nm * nc1);
        blk b2 = {d, n, nc2, 0, ng, b->g, gcol2, s, nc2, NULL, NULL, NULL, gdup, rdup};
        b2.force = &b2;
        blk_march(&b2, np, sub, sps, stride, b->dt_s, Yst, wk, kqt, kv, sign, b->P, ng, S0, S0 + 2 * (size_t)nm * nc2,
                  ph, rc3);
        /* the Floquet condition after pass 2: Y(Tp) = mu Y(0) */
        double dmax = 0, ymax = 0;
        for (int g = 0; g < ng; g++)
            for (int r = 0; r < n2; r++) {
                double complex y0 = Y0[(size_t)r * nc2 + gcol2[g]] + (g ? I * Y0[(size_t)r * nc2 + gcol2[g] + 1] : 0);
                double complex yT = Yst[(size_t)r * nc2 + gcol2[g]] + (g ? I * Yst[(size_t)r * nc2 + gcol2[g] + 1] : 0);
                if (cabs(yT - b->mu[g] * y0) > dmax) dmax = cabs(yT - b->mu[g] * y0);
                if (cabs(y0) > ymax) ymax = cabs(y0);
            }
        b->periodic_rel = ymax > 0 ? dmax / ymax : 0;
        b->n_steps = 2 * (np / stride / sps) * sub;
        b->n_rhs = 4 * b->n_steps;
        b->n_cols = n2 + 2 * nf;   /* the columns that carry the analysis (the padding left out) */
    }
    free(gcol1); free(gcol2); free(gdup);
    goto out;
nomem:
    rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare_dynamic: out of memory");
out:
    free(kq); free(kv); free(Y); free(wk); free(s); free(Z); free(Zr); free(ipiv); free(ph); free(Y0); free(Yst); free(S0);
    if (rc) gq_ls_floquet_free(b);
    return rc;
}

void gq_ls_floquet_forces_every(const ls_basis *b, const double *phase_rad, double torque_factor, long nt,
                                int every, double *F)
{
    enum { BATCH = 16, CHUNK = 512 };
    int nm = b->n_mesh;
    long nr = b->np / b->stride;   /* recorded samples per parametric period */
    long nper = nt > 0 ? (nt - 1) / b->np + 1 : 0;
    double complex w[BATCH][1 + GQ_ERR_MAX_CLASS * (1 + GQ_ERR_MAX_SOURCES)];
    if (every != b->stride) {   /* any sampling: sample by sample */
        for (long p = 0; p < nt; p += every) {
            long mper = p / b->np, pp = p % b->np / b->stride;
            for (int g = 1; g < b->ng; g++)
                w[0][g] = cexp(I * ((b->g[g].src >= 0 ? phase_rad[b->g[g].src] : 0.0) +
                                    b->g[g].nu * b->w_in * b->Tp_s * (double)mper));
            double *Fp = F + (size_t)(p / every) * nm;
            const double complex *P0 = b->P + (size_t)pp * nm;
            for (int e = 0; e < nm; e++) Fp[e] = torque_factor * creal(P0[e]);
            for (int g = 1; g < b->ng; g++) {
                const double complex *Pg = b->P + ((size_t)g * nr + pp) * nm;
                double wr = creal(w[0][g]), wi = cimag(w[0][g]);
                for (int e = 0; e < nm; e++) Fp[e] += wr * creal(Pg[e]) - wi * cimag(Pg[e]);
            }
        }
        return;
    }
    /* every == stride: the recorded rows of one period are consecutive rows of
    ** P and of F. The (sample, mesh) range of a period in blocks that stay in
    ** cache while every period of a batch is formed from them (P is read once
    ** per batch, not once per period) */
    for (long m0 = 0; m0 < nper; m0 += BATCH) {
        int nb = nper - m0 < BATCH ? (int)(nper - m0) : BATCH;
        for (int k = 0; k < nb; k++)   /* the weights of each period: e^{i phi} mu^m */
            for (int g = 1; g < b->ng; g++)
                w[k][g] = cexp(I * ((b->g[g].src >= 0 ? phase_rad[b->g[g].src] : 0.0) +
                                    b->g[g].nu * b->w_in * b->Tp_s * (double)(m0 + k)));
        for (size_t a0 = 0; a0 < (size_t)nr * nm; a0 += CHUNK) {
            for (int k = 0; k < nb; k++) {
                long pstart = (m0 + k) * b->np, pend = pstart + b->np < nt ? pstart + b->np : nt;
                size_t len = (size_t)((pend - pstart + every - 1) / every) * nm;
                if (a0 >= len) continue;
                size_t na = len - a0 < CHUNK ? len - a0 : CHUNK;
                double *f = F + (size_t)(pstart / every) * nm + a0;
                const double *p0 = (const double *)b->P + 2 * a0;
                for (size_t a = 0; a < na; a++) f[a] = torque_factor * p0[2 * a];
                for (int g = 1; g < b->ng; g++) {
                    const double *pg = (const double *)(b->P + (size_t)g * nr * nm) + 2 * a0;
                    double wr = creal(w[k][g]), wi = cimag(w[k][g]);
#pragma omp simd
                    for (size_t a = 0; a < na; a++) f[a] += wr * pg[2 * a] - wi * pg[2 * a + 1];
                }
            }
        }
    }
}

void gq_ls_floquet_forces(const ls_basis *b, const double *phase_rad, double torque_factor, long nt,
                          double *F)
{
    gq_ls_floquet_forces_every(b, phase_rad, torque_factor, nt, 1, F);
}
