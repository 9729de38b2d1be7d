/*
** sweep_run.c -- the sine-sweep base excitation (eq. 18-22, decoded table 7)
** and its two solvers on one sampling grid: the LTI fast path (gq_lti) and
** ARKODE ERKStep Dormand-Prince 5(4) on the physical equations (gq_ode). The
** samples of either are reduced by the same code: per coordinate the peak
** |x| (refined between samples by the cubic Hermite interpolant of x and v)
** and the min/max per time bin (the decimated history and the envelope
** against instantaneous frequency of figs 13-14). See gq_sweep.h.
*/
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cblas.h>
#include <lapacke.h>

#include "gq_hot.h"
#include "gq_ode.h"
#include "gq_sweep.h"

int gq_sweep_generic_reduce = 0; /* see gq_sweep.h */

#define SW_CHUNK 2048 /* samples per reduction chunk: sample k's time is t0 + (k + 1) h from its start */
/* LTI steps per recursion, product and reduction pass inside a chunk: X and V
** (n x SW_SUB each) stay in the core's L2 between the product and the
** reduction; the sample times are still those of the chunk, so the results
** do not depend on SW_SUB (same bits) */
#define SW_SUB 256

/* ---- profile (eq. 21-22) ------------------------------------------------- */

static double kappa(const gq_sweep_profile *p) { return p->n_oct_per_min * log(2.0) / 60.0; }

int gq_sweep_profile_init(gq_sweep_profile *p, gq_error *err)
{
    if (p->phase != GQ_SWEEP_PHASE_PAPER && p->phase != GQ_SWEEP_PHASE_EXPONENTIAL)
        return gq_error_set(err, GQ_EINPUT, NULL, 0, "sweep.phase", "phase must be paper or exponential");
    if (!(p->n_oct_per_min > 0.0) || !gq_isfinite(p->n_oct_per_min))
        return gq_error_set(err, GQ_EINPUT, NULL, 0, "sweep.n_oct_per_min",
                            "sweep rate must be > 0 oct/min, got %g", p->n_oct_per_min);
    if (p->nseg < 1 || p->nseg > GQ_SWEEP_MAX_SEG)
        return gq_error_set(err, GQ_EINPUT, NULL, 0, "sweep.seg_f_hz",
                            "need 1 to %d segments (2 to %d limits), got %d", GQ_SWEEP_MAX_SEG,
                            GQ_SWEEP_MAX_SEG + 1, p->nseg);
    if (!(p->f_low_hz > 0.0))
        return gq_error_set(err, GQ_EINPUT, NULL, 0, "sweep.f_low_hz", "f_low must be > 0 Hz");
    if (fabs(p->seg_f_hz[0] - p->f_low_hz) > 1e-9 * p->f_low_hz)
        return gq_error_set(err, GQ_EINPUT, NULL, 0, "sweep.seg_f_hz",
                            "first segment limit %g Hz must equal f_low %g Hz", p->seg_f_hz[0], p->f_low_hz);
    for (int s = 0; s <= p->nseg; s++) {
        if (s > 0 && !(p->seg_f_hz[s] > p->seg_f_hz[s - 1]))
            return gq_error_set(err, GQ_EINPUT, NULL, 0, "sweep.seg_f_hz",
                                "segment limits must ascend (%g Hz after %g Hz)", p->seg_f_hz[s],
                                p->seg_f_hz[s - 1]);
        p->seg_t_s[s] = 60.0 / p->n_oct_per_min * log2(p->seg_f_hz[s] / p->f_low_hz); /* eq. 21 */
    }
    for (int s = 0; s < p->nseg; s++) {
        if (p->seg_kind[s] != GQ_SWEEP_DISPLACEMENT && p->seg_kind[s] != GQ_SWEEP_ACCEL)
            return gq_error_set(err, GQ_EINPUT, NULL, 0, "sweep.seg_kind",
                                "segment %d: kind must be displacement or accel", s + 1);
        if (!(p->seg_level[s] >= 0.0) || !gq_isfinite(p->seg_level[s]))
            return gq_error_set(err, GQ_EINPUT, NULL, 0, "sweep.seg_level",
                                "segment %d: level must be >= 0, got %g", s + 1, p->seg_level[s]);
    }
    p->t_end_s = p->seg_t_s[p->nseg];
    return GQ_OK;
}

/* phase and its first three derivatives at t */
static void phase(const gq_sweep_profile *p, double t, double ph[4])
{
    double k = kappa(p), F = p->f_low_hz * exp(k * t), w = 2.0 * GQ_PI * F;
    if (p->phase == GQ_SWEEP_PHASE_PAPER) { /* eq. 22 as printed: phi = 2 pi f(t) t */
        ph[0] = w * t;
        ph[1] = w * (1.0 + k * t);
        ph[2] = w * k * (2.0 + k * t);
        ph[3] = w * k * k * (3.0 + k * t);
    } else { /* exponential sweep: phi' = 2 pi f(t) */
        ph[0] = 2.0 * GQ_PI * p->f_low_hz * expm1(k * t) / k;
        ph[1] = w;
        ph[2] = w * k;
        ph[3] = w * k * k;
    }
}

double gq_sweep_accel_seg(const gq_sweep_profile *p, int seg, double t, double *da)
{
    double ph[4];
    phase(p, t, ph);
    double sn = sin(ph[0]), cs = cos(ph[0]), L = p->seg_level[seg], a, d;
    if (p->seg_kind[seg] == GQ_SWEEP_ACCEL) { /* eq. 22 branches 2-4 */
        a = L * sn;
        d = L * ph[1] * cs;
    } else { /* eq. 18-20, first branch of eq. 22: a = (A sin phi)'' */
        a = L * (ph[2] * cs - ph[1] * ph[1] * sn);
        d = L * ((ph[3] - ph[1] * ph[1] * ph[1]) * cs - 3.0 * ph[1] * ph[2] * sn);
    }
    if (da) *da = d;
    return a;
}

/* ---- a(t) and da/dt at up to 8 times at once ----------------------------- */
/*
** The same formulas as gq_sweep_accel_seg, with sin, cos and expm1 from
** glibc's vector math library (libmvec, part of libc6 and linked through
** -lm: 8 doubles per call on AVX-512, 4 on AVX2; its functions are within
** 4 ulp, measured within 2 ulp of libm's on the sweep's phases up to
** 2.6e4 rad), and exp(k t) formed as 1 + expm1(k t). The phase's own
** rounding (an ulp of phi, 4e-12 rad at the end of the flagship's sweep)
** bounds both evaluations alike, so the two agree to about that (unit
** test). Elsewhere (other compilers or CPUs) the scalar libm calls.
*/
enum { MV_SIN, MV_COS, MV_EXPM1 };

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#include <immintrin.h>
#pragma GCC push_options
#pragma GCC target("avx512f")
__m512d _ZGVeN8v_sin(__m512d);
__m512d _ZGVeN8v_cos(__m512d);
__m512d _ZGVeN8v_expm1(__m512d);
static void mv8(int fn, const double *x, double *y)
{
    __m512d v = _mm512_loadu_pd(x);
    v = fn == MV_SIN ? _ZGVeN8v_sin(v) : fn == MV_COS ? _ZGVeN8v_cos(v) : _ZGVeN8v_expm1(v);
    _mm512_storeu_pd(y, v);
}
#pragma GCC pop_options
#pragma GCC push_options
#pragma GCC target("avx2")
__m256d _ZGVdN4v_sin(__m256d);
__m256d _ZGVdN4v_cos(__m256d);
__m256d _ZGVdN4v_expm1(__m256d);
static void mv4(int fn, const double *x, double *y)
{
    __m256d v = _mm256_loadu_pd(x);
    v = fn == MV_SIN ? _ZGVdN4v_sin(v) : fn == MV_COS ? _ZGVdN4v_cos(v) : _ZGVdN4v_expm1(v);
    _mm256_storeu_pd(y, v);
}
#pragma GCC pop_options
static int mv_width(void)
{
    static int w = -1;
    if (w < 0) {
        __builtin_cpu_init();
        w = __builtin_cpu_supports("avx512f") ? 8 : __builtin_cpu_supports("avx2") ? 4 : 0;
    }
    return w;
}
#else
static int mv_width(void) { return 0; }
#endif

/* y[k] = fn(x[k]) for k < 8 */
static void mv_apply(int fn, const double *x, double *y)
{
    switch (mv_width()) {
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
    case 8: mv8(fn, x, y); return;
    case 4: mv4(fn, x, y); mv4(fn, x + 4, y + 4); return;
#endif
    default:
        for (int k = 0; k < 8; k++) y[k] = fn == MV_SIN ? sin(x[k]) : fn == MV_COS ? cos(x[k]) : expm1(x[k]);
    }
}

void gq_sweep_accel_seg_batch(const gq_sweep_profile *p, int seg, int m, const double *t_s, double *a, double *da)
{
    const double k = kappa(p), w0 = 2.0 * GQ_PI * p->f_low_hz, L = p->seg_level[seg];
    const int disp = p->seg_kind[seg] != GQ_SWEEP_ACCEL, paper = p->phase == GQ_SWEEP_PHASE_PAPER;
    for (int k0 = 0; k0 < m; k0 += 8) {
        int mm = m - k0 < 8 ? m - k0 : 8;
        double x[8], em[8], ph0[8], ph1[8], ph2[8], ph3[8], sn[8], cs[8];
        for (int q = 0; q < 8; q++) x[q] = k * t_s[k0 + (q < mm ? q : 0)];
        mv_apply(MV_EXPM1, x, em);
        for (int q = 0; q < 8; q++) {
            double t = t_s[k0 + (q < mm ? q : 0)], w = w0 * (1.0 + em[q]);
            if (paper) { /* eq. 22 as printed */
                ph0[q] = w * t;
                ph1[q] = w * (1.0 + k * t);
                ph2[q] = w * k * (2.0 + k * t);
                ph3[q] = w * k * k * (3.0 + k * t);
            } else {
                ph0[q] = w0 * em[q] / k;
                ph1[q] = w;
                ph2[q] = w * k;
                ph3[q] = w * k * k;
            }
        }
        mv_apply(MV_SIN, ph0, sn);
        if (disp || da) mv_apply(MV_COS, ph0, cs);
        for (int q = 0; q < mm; q++)
            a[k0 + q] = disp ? L * (ph2[q] * cs[q] - ph1[q] * ph1[q] * sn[q]) : L * sn[q];
        if (da)
            for (int q = 0; q < mm; q++)
                da[k0 + q] = disp ? L * ((ph3[q] - ph1[q] * ph1[q] * ph1[q]) * cs[q] - 3.0 * ph1[q] * ph2[q] * sn[q])
                                  : L * ph1[q] * cs[q];
    }
}

double gq_sweep_accel(const gq_sweep_profile *p, double t, double *da)
{
    if (t < 0.0 || t >= p->t_end_s) {
        if (da) *da = 0.0;
        return 0.0;
    }
    int s = 0;
    while (s < p->nseg - 1 && t >= p->seg_t_s[s + 1]) s++;
    return gq_sweep_accel_seg(p, s, t, da);
}

double gq_sweep_finst(const gq_sweep_profile *p, double t)
{
    double ph[4];
    phase(p, t, ph);
    return ph[1] / (2.0 * GQ_PI);
}

/* ---- grid ---------------------------------------------------------------- */

void gq_sweep_grid_free(gq_sweep_grid *g)
{
    if (!g) return;
    free(g->b);
    free(g);
}

int gq_sweep_grid_build(const gq_sweep_profile *p, double spc, gq_sweep_grid **out, gq_error *err)
{
    *out = NULL;
    if (!(spc >= 4.0))
        return gq_error_set(err, GQ_EINPUT, NULL, 0, "sweep.samples_per_cycle",
                            "need at least 4 samples per cycle, got %g", spc);
    gq_sweep_grid *g = gq_calloc(1, sizeof *g);
    int cap = 64;
    if (g) g->b = malloc((size_t)cap * sizeof *g->b);
    if (!g || !g->b) {
        gq_sweep_grid_free(g);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "sweep grid: out of memory");
    }
    g->samples_per_cycle = spc;
    const double grow = pow(2.0, 1.0 / 16.0); /* f_inst rises at most 1/16 octave per block */
    const double dt0 = 60.0 / p->n_oct_per_min / 16.0;
    for (int s = 0; s < p->nseg; s++) {
        double t = p->seg_t_s[s], te = p->seg_t_s[s + 1];
        while (t < te) {
            double t1 = t + dt0 < te ? t + dt0 : te, f0 = gq_sweep_finst(p, t);
            while (gq_sweep_finst(p, t1) > grow * f0 && t1 - t > 1e-6) t1 = t + 0.5 * (t1 - t);
            if (te - t1 < 1e-9 * (te > 1.0 ? te : 1.0)) t1 = te;
            double fmax = gq_sweep_finst(p, t1);
            double hmax = 1.0 / (spc * (fmax > f0 ? fmax : f0));
            long ns = (long)ceil((t1 - t) / hmax);
            if (ns < 1) ns = 1;
            if (ns > 1000000000L) {
                gq_sweep_grid_free(g);
                return gq_error_set(err, GQ_EINPUT, NULL, 0, "sweep.samples_per_cycle",
                                    "sweep grid too fine (%ld steps in one block)", ns);
            }
            if (g->nblocks == cap) {
                cap *= 2;
                gq_sweep_block *nb = realloc(g->b, (size_t)cap * sizeof *nb);
                if (!nb) {
                    gq_sweep_grid_free(g);
                    return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "sweep grid: out of memory");
                }
                g->b = nb;
            }
            gq_sweep_block *b = &g->b[g->nblocks++];
            b->t0_s = t;
            b->t1_s = t1;
            b->nsteps = (int)ns;
            b->h_s = (t1 - t) / ns;
            b->seg = s;
            g->nsteps += ns;
            t = t1;
        }
    }
    *out = g;
    return GQ_OK;
}

/* ---- reduction ----------------------------------------------------------- */

void gq_sweep_out_free(gq_sweep_out *o)
{
    if (!o) return;
    free(o->bin_t_s);
    free(o->bin_f_hz);
    free(o->bin_min);
    free(o->bin_max);
    free(o->peak_m);
    free(o->peak_t_s);
    free(o->xl);
    free(o->vl);
    free(o->blk_x);
    free(o->blk_v);
    free(o);
}

int gq_sweep_out_keep_blocks(gq_sweep_out *o, int nblocks, gq_error *err)
{
    free(o->blk_x);
    free(o->blk_v);
    o->nblk = 0;
    o->blk_x = calloc((size_t)o->n * (size_t)(nblocks > 0 ? nblocks : 1), sizeof(double));
    o->blk_v = calloc((size_t)o->n * (size_t)(nblocks > 0 ? nblocks : 1), sizeof(double));
    if (!o->blk_x || !o->blk_v) {
        free(o->blk_x);
        free(o->blk_v);
        o->blk_x = o->blk_v = NULL;
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "sweep: out of memory (block states)");
    }
    o->nblk = nblocks;
    return GQ_OK;
}

gq_sweep_out *gq_sweep_out_alloc(int n, int nbins, double t_end_s, gq_error *err)
{
    if (n < 1 || nbins < 1 || !(t_end_s > 0.0)) {
        gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_sweep_out_alloc: bad arguments");
        return NULL;
    }
    gq_sweep_out *o = gq_calloc(1, sizeof *o);
    size_t nb = (size_t)n * (size_t)nbins;
    if (o) {
        o->n = n;
        o->nbins = nbins;
        o->t_end_s = t_end_s;
        o->bin_t_s = calloc((size_t)nbins, sizeof(double));
        o->bin_f_hz = calloc((size_t)nbins, sizeof(double));
        o->bin_min = calloc(nb, sizeof(double));
        o->bin_max = calloc(nb, sizeof(double));
        o->peak_m = calloc((size_t)n, sizeof(double));
        o->peak_t_s = calloc((size_t)n, sizeof(double));
        o->xl = calloc((size_t)n, sizeof(double));
        o->vl = calloc((size_t)n, sizeof(double));
    }
    if (!o || !o->bin_t_s || !o->bin_f_hz || !o->bin_min || !o->bin_max || !o->peak_m ||
        !o->peak_t_s || !o->xl || !o->vl) {
        gq_sweep_out_free(o);
        gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "gq_sweep_out_alloc: out of memory");
        return NULL;
    }
    for (int b = 0; b < nbins; b++) o->bin_t_s[b] = (b + 0.5) * t_end_s / nbins;
    for (size_t e = 0; e < nb; e++) {
        o->bin_min[e] = HUGE_VAL;
        o->bin_max[e] = -HUGE_VAL;
    }
    return o;
}

static int bin_of(const gq_sweep_out *o, double t)
{
    int b = (int)(t / o->t_end_s * o->nbins);
    return b < 0 ? 0 : (b >= o->nbins ? o->nbins - 1 : b);
}

static void note(gq_sweep_out *o, int i, double t, double x)
{
    int b = bin_of(o, t);
    double *mn = &o->bin_min[i + (size_t)b * o->n], *mx = &o->bin_max[i + (size_t)b * o->n];
    if (x < *mn) *mn = x;
    if (x > *mx) *mx = x;
    if (fabs(x) > o->peak_m[i]) {
        o->peak_m[i] = fabs(x);
        o->peak_t_s[i] = t;
    }
}

/* Extremum of the cubic Hermite interpolant on (0, 1) when v changes sign. */
static int hermite_extremum(double x0, double v0, double x1, double v1, double h, double *s_out,
                            double *x_out)
{
    double A = 6.0 * x0 + 3.0 * h * v0 - 6.0 * x1 + 3.0 * h * v1;
    double B = -6.0 * x0 - 4.0 * h * v0 + 6.0 * x1 - 2.0 * h * v1;
    double C = h * v0;
    double s = -1.0;
    if (fabs(A) < 1e-14 * (fabs(B) + fabs(C))) {
        if (B != 0.0) s = -C / B;
    } else {
        double disc = B * B - 4.0 * A * C;
        if (disc < 0.0) disc = 0.0;
        double q = -0.5 * (B + copysign(sqrt(disc), B));
        double r1 = q / A, r2 = q != 0.0 ? C / q : -1.0;
        if (r1 > 0.0 && r1 < 1.0) s = r1;
        if (r2 > 0.0 && r2 < 1.0 && (s < 0.0 || fabs(r2 - 0.5) < fabs(s - 0.5))) s = r2;
    }
    if (!(s > 0.0 && s < 1.0)) return 0;
    double s2 = s * s, s3 = s2 * s;
    *x_out = (2 * s3 - 3 * s2 + 1) * x0 + (s3 - 2 * s2 + s) * h * v0 + (-2 * s3 + 3 * s2) * x1 +
             (s3 - s2) * h * v1;
    *s_out = s;
    return 1;
}

/* Sample k of a reduction chunk (X, V rows k - k1): its time (the last one
** at t_last), the step from the sample before, the rows, the bin's min and
** max rows and the 4/27 h bound factor of pass 1 (both reductions). */
typedef struct sample_at {
    double t, hh, c427;
    const double *x, *v;
    double *mn, *mx;
} sample_at;

static inline sample_at sample_frame(const gq_sweep_out *o, const double *X, const double *V, int k, int k1,
                                     int ns, double t0, double h, double t_last)
{
    sample_at f;
    const int n = o->n;
    f.t = k == ns - 1 ? t_last : t0 + (k + 1) * h;
    f.hh = f.t - o->tl;
    f.x = X + (size_t)(k - k1) * n;
    f.v = V + (size_t)(k - k1) * n;
    int b = bin_of(o, f.t);
    f.mn = o->bin_min + (size_t)b * n;
    f.mx = o->bin_max + (size_t)b * n;
    f.c427 = 4.0 / 27.0 * f.hh * (1.0 + 1e-12);
    return f;
}

/* reduce_part on AVX-512, 8 coordinates a vector (GCC's x86-64-v4 clones
** prefer 4): the same operations lane by lane (ordered comparisons, exact
** selects, no fused multiply-add), so the same bits; the coordinates past
** the last multiple of 8 as in the generic version. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#pragma GCC push_options
#pragma GCC target("avx512f,avx512dq")
static void reduce_part_512(gq_sweep_out *o, const double *X, const double *V, int k1, int k2, int ns, double t0,
                            double h, double t_last)
{
    const int n = o->n, n8 = n / 8 * 8;
    double *restrict xl = o->xl, *restrict vl = o->vl, *restrict pk = o->peak_m, *restrict pt = o->peak_t_s;
    const __m512d one12 = _mm512_set1_pd(1.0 + 1e-12), zero = _mm512_setzero_pd(), sign = _mm512_set1_pd(-0.0);
    for (int k = k1; k < k2; k++) {
        sample_at f = sample_frame(o, X, V, k, k1, ns, t0, h, t_last);
        const double t = f.t, hh = f.hh, c427 = f.c427;
        const double *restrict x = f.x, *restrict v = f.v;
        double *restrict mn = f.mn, *restrict mx = f.mx;
        const __m512d C427 = _mm512_set1_pd(c427), T = _mm512_set1_pd(t);
        for (int i0 = 0; i0 < n8; i0 += 8) {
            const __m512d X1 = _mm512_loadu_pd(x + i0), V1 = _mm512_loadu_pd(v + i0), XL = _mm512_loadu_pd(xl + i0),
                          VL = _mm512_loadu_pd(vl + i0);
            __m512d MN = _mm512_loadu_pd(mn + i0), MX = _mm512_loadu_pd(mx + i0);
            const __m512d a0 = _mm512_abs_pd(XL), a1 = _mm512_abs_pd(X1);
            const __m512d ax = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(a0, a1, _CMP_GT_OQ), a1, a0);
            const __m512d ub = _mm512_add_pd(_mm512_mul_pd(ax, one12),
                                             _mm512_mul_pd(C427, _mm512_add_pd(_mm512_abs_pd(VL), _mm512_abs_pd(V1))));
            const __mmask8 cm = _mm512_cmp_pd_mask(_mm512_mul_pd(VL, V1), zero, _CMP_LT_OQ) &
                                (_mm512_cmp_pd_mask(ub, MX, _CMP_GT_OQ) |
                                 _mm512_cmp_pd_mask(_mm512_xor_pd(ub, sign), MN, _CMP_LT_OQ));
            if (cm) { /* pass 2 for these: the candidates' extrema, in memory */
                for (unsigned c = cm; c; c &= c - 1) {
                    const int i = i0 + __builtin_ctz(c);
                    double sx, xe;
                    if (hermite_extremum(xl[i], vl[i], x[i], v[i], hh, &sx, &xe)) note(o, i, o->tl + sx * hh, xe);
                }
                MN = _mm512_loadu_pd(mn + i0);
                MX = _mm512_loadu_pd(mx + i0);
            }
            const __m512d PK = _mm512_loadu_pd(pk + i0), PT = _mm512_loadu_pd(pt + i0);
            const __mmask8 up = _mm512_cmp_pd_mask(a1, PK, _CMP_GT_OQ);
            _mm512_storeu_pd(mn + i0, _mm512_mask_blend_pd(_mm512_cmp_pd_mask(X1, MN, _CMP_LT_OQ), MN, X1));
            _mm512_storeu_pd(mx + i0, _mm512_mask_blend_pd(_mm512_cmp_pd_mask(X1, MX, _CMP_GT_OQ), MX, X1));
            _mm512_storeu_pd(pt + i0, _mm512_mask_blend_pd(up, PT, T));
            _mm512_storeu_pd(pk + i0, _mm512_mask_blend_pd(up, PK, a1));
            _mm512_storeu_pd(xl + i0, X1);
            _mm512_storeu_pd(vl + i0, V1);
        }
        for (int i = n8; i < n; i++) { /* the rest one by one, the same operations */
            double a0 = fabs(xl[i]), a1 = fabs(x[i]), ax = a0 > a1 ? a0 : a1;
            double ub = ax * (1.0 + 1e-12) + c427 * (fabs(vl[i]) + fabs(v[i]));
            double sx, xe;
            if ((vl[i] * v[i] < 0.0) && ((ub > mx[i]) || (-ub < mn[i])) &&
                hermite_extremum(xl[i], vl[i], x[i], v[i], hh, &sx, &xe))
                note(o, i, o->tl + sx * hh, xe);
            double x1 = x[i], p = pk[i];
            mn[i] = x1 < mn[i] ? x1 : mn[i];
            mx[i] = x1 > mx[i] ? x1 : mx[i];
            pt[i] = a1 > p ? t : pt[i];
            pk[i] = a1 > p ? a1 : p;
            xl[i] = x1;
            vl[i] = v[i];
        }
        o->tl = t;
    }
}
#pragma GCC pop_options
static int reduce_has_512(void)
{
    static int w = -1;
    if (w < 0) {
        __builtin_cpu_init();
        w = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
    }
    return w;
}
#else
static int reduce_has_512(void) { return 0; }
static void reduce_part_512(gq_sweep_out *o, const double *X, const double *V, int k1, int k2, int ns, double t0,
                            double h, double t_last)
{
    (void)o, (void)X, (void)V, (void)k1, (void)k2, (void)ns, (void)t0, (void)h, (void)t_last;
}
#endif

/* Reduce samples k1 .. k2-1 of a chunk of ns samples at times t0 + (k+1) h
** (the last one, k = ns - 1, at t_last); X, V (n x (k2 - k1)) hold them.
**
** Per sample, three passes over the coordinates:
**   1. candidates for refinement: v changes sign between the samples AND
**      the Hermite interpolant can leave the bin's current [min, max]:
**      |p(s)| <= max(|x0|, |x1|) + (4/27) h (|v0| + |v1|) on [0, 1]
**      (H00 + H01 = 1, both in [0, 1]; |H10|, |H11| <= 4/27), so an
**      extremum below that bound changes neither the bin nor the peak
**      (the peak is at least the bin's max |x|) and is not computed;
**   2. the extremum of each candidate (scalar);
**   3. bin min/max, peak and its time from the sample (vectorised).
** The order of the updates is that of the plain loop (extremum, then the
** sample), so the result is the same as refining every sign change. */
GQ_HOT
static void reduce_part(gq_sweep_out *o, const double *X, const double *V, int k1, int k2, int ns, double t0,
                        double h, double t_last)
{
    const int n = o->n;
    if (!o->have_last) { /* at rest at t = 0 */
        o->tl = 0.0;
        for (int i = 0; i < n; i++) {
            o->xl[i] = o->vl[i] = 0.0;
            note(o, i, 0.0, 0.0);
        }
        o->have_last = 1;
    }
    if (!gq_sweep_generic_reduce && reduce_has_512()) {
        reduce_part_512(o, X, V, k1, k2, ns, t0, h, t_last);
        o->nsamples += k2 - k1;
        return;
    }
    double *restrict xl = o->xl, *restrict vl = o->vl, *restrict pk = o->peak_m,
           *restrict pt = o->peak_t_s;
    enum { MAXC = 64 }; /* coordinates per candidate mask */
    for (int k = k1; k < k2; k++) {
        sample_at f = sample_frame(o, X, V, k, k1, ns, t0, h, t_last);
        const double t = f.t, hh = f.hh, c427 = f.c427;
        const double *restrict x = f.x, *restrict v = f.v;
        double *restrict mn = f.mn, *restrict mx = f.mx;
        for (int i0 = 0; i0 < n; i0 += MAXC) {
            int i1 = i0 + MAXC < n ? i0 + MAXC : n;
            uint64_t cm = 0; /* bit i - i0: coordinate i is a candidate */
#pragma omp simd reduction(| : cm)
            for (int i = i0; i < i1; i++) { /* pass 1, branch-free */
                double a0 = fabs(xl[i]), a1 = fabs(x[i]), ax = a0 > a1 ? a0 : a1;
                double ub = ax * (1.0 + 1e-12) + c427 * (fabs(vl[i]) + fabs(v[i]));
                uint64_t c = (vl[i] * v[i] < 0.0) & ((ub > mx[i]) | (-ub < mn[i]));
                cm |= c << (i - i0);
            }
            for (; cm; cm &= cm - 1) { /* pass 2, the candidates in ascending order */
                const int i = i0 + __builtin_ctzll(cm);
                double sx, xe;
                if (hermite_extremum(xl[i], vl[i], x[i], v[i], hh, &sx, &xe)) note(o, i, o->tl + sx * hh, xe);
            }
        }
#pragma omp simd
        for (int i = 0; i < n; i++) { /* pass 3 */
            double x1 = x[i], a1 = fabs(x1), tp = pt[i], p = pk[i];
            mn[i] = x1 < mn[i] ? x1 : mn[i];
            mx[i] = x1 > mx[i] ? x1 : mx[i];
            pt[i] = a1 > p ? t : tp;
            pk[i] = a1 > p ? a1 : p;
            xl[i] = x1;
            vl[i] = v[i];
        }
        o->tl = t;
    }
    o->nsamples += k2 - k1;
}

static void reduce(gq_sweep_out *o, const double *X, const double *V, int ns, double t0, double h, double t_last)
{
    reduce_part(o, X, V, 0, ns, ns, t0, h, t_last);
}

static void finish(const gq_sweep_profile *p, gq_sweep_out *o)
{
    for (int b = 0; b < o->nbins; b++) o->bin_f_hz[b] = gq_sweep_finst(p, o->bin_t_s[b]);
    size_t nb = (size_t)o->n * (size_t)o->nbins;
    for (size_t e = 0; e < nb; e++) { /* a bin without samples (only if bins < steps) */
        if (o->bin_min[e] == HUGE_VAL) o->bin_min[e] = 0.0;
        if (o->bin_max[e] == -HUGE_VAL) o->bin_max[e] = 0.0;
    }
}

/* ---- fast path ----------------------------------------------------------- */

/* Grid time of step k of block b (the exact block end for k = nsteps). */
static double grid_t(const gq_sweep_block *b, int k)
{
    return k == b->nsteps ? b->t1_s : b->t0_s + k * b->h_s;
}

/* LTI over steps k0 .. k0 + nc of block b (step planned): samples into X, V;
** a and da (nc + 1 each) receive the load at the grid times, evaluated
** several at once (gq_sweep_accel_seg_batch). */
static int lti_chunk_rows(const gq_sweep_profile *p, const gq_sweep_block *b, int k0, int nc, gq_lti *s,
                          double *a, double *da, double *X, double *V, int grouped, gq_error *err)
{
    double t[64];
    for (int k1 = 0; k1 <= nc; k1 += 64) {
        int m = nc + 1 - k1 < 64 ? nc + 1 - k1 : 64;
        for (int k = 0; k < m; k++) t[k] = grid_t(b, k0 + k1 + k);
        gq_sweep_accel_seg_batch(p, b->seg, m, t, a + k1, da + k1);
    }
    return grouped ? gq_lti_run_grouped(s, nc, a, da, X, V, err) : gq_lti_run(s, nc, a, da, X, V, err);
}

static int lti_chunk(const gq_sweep_profile *p, const gq_sweep_block *b, int k0, int nc, gq_lti *s,
                     double *a, double *da, double *X, double *V, gq_error *err)
{
    return lti_chunk_rows(p, b, k0, nc, s, a, da, X, V, 0, err);
}

/* o's per-coordinate arrays into the order rows (entry r: coordinate rows[r]),
** or back (inverse); tmp holds n x nbins doubles. */
static void out_permute(gq_sweep_out *o, const int *rows, int inverse, double *tmp)
{
    const size_t n = (size_t)o->n;
    double *a1[4] = { o->peak_m, o->peak_t_s, o->xl, o->vl }, *an[2] = { o->bin_min, o->bin_max };
    for (int w = 0; w < 6; w++) {
        double *a = w < 4 ? a1[w] : an[w - 4];
        size_t nb = w < 4 ? 1 : (size_t)o->nbins;
        memcpy(tmp, a, n * nb * sizeof *tmp);
        for (size_t b = 0; b < nb; b++)
            for (size_t r = 0; r < n; r++) {
                if (inverse) a[b * n + (size_t)rows[r]] = tmp[b * n + r];
                else a[b * n + r] = tmp[b * n + (size_t)rows[r]];
            }
    }
}

int gq_sweep_run_lti(const gq_sweep_profile *p, const gq_sweep_grid *g, gq_lti *s,
                     gq_sweep_out *o, gq_error *err)
{
    int n = s->nsel, rc = GQ_OK; /* the outputs: every coordinate or the selection (gq_lti_select) */
    if (o->n != n || (o->blk_x && (o->nblk != g->nblocks || n != s->n)))
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "sweep: output size mismatch");
    double *a = malloc((SW_CHUNK + 1) * sizeof *a), *da = malloc((SW_CHUNK + 1) * sizeof *da);
    double *X = malloc((size_t)n * SW_CHUNK * sizeof *X), *V = malloc((size_t)n * SW_CHUNK * sizeof *V);
    double *tmp = malloc((size_t)n * (size_t)o->nbins * sizeof *tmp);
    /* the product's rows grouped by their modes (gq_lti_run_grouped): the
    ** reduction runs in that order, o is permuted into it and back */
    const int *rows = gq_lti_grouped_rows(s);
    int permuted = 0;
    if (!a || !da || !X || !V || !tmp) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "sweep: out of memory");
        goto done;
    }
    if ((rc = gq_lti_reset(s, NULL, NULL, err))) goto done;
    out_permute(o, rows, 0, tmp);
    permuted = 1;
    for (int ib = 0; ib < g->nblocks; ib++) {
        const gq_sweep_block *b = &g->b[ib];
        if (o->blk_x && ib > 0) /* the state at this block's start: the last sample */
            for (int r = 0; r < n; r++) {
                o->blk_x[(size_t)ib * n + rows[r]] = o->xl[r];
                o->blk_v[(size_t)ib * n + rows[r]] = o->vl[r];
            }
        if ((rc = gq_lti_set_step(s, b->h_s, err))) goto done;
        for (int k0 = 0; k0 < b->nsteps; k0 += SW_CHUNK) {
            int nc = b->nsteps - k0 < SW_CHUNK ? b->nsteps - k0 : SW_CHUNK;
            for (int k1 = 0; k1 < nc; k1 += SW_SUB) {
                int k2 = nc - k1 < SW_SUB ? nc : k1 + SW_SUB;
                if ((rc = lti_chunk_rows(p, b, k0 + k1, k2 - k1, s, a, da, X, V, 1, err))) goto done;
                reduce_part(o, X, V, k1, k2, nc, grid_t(b, k0), b->h_s, grid_t(b, k0 + nc));
            }
            o->nsteps += nc;
        }
    }
    out_permute(o, rows, 1, tmp);
    permuted = 0;
    finish(p, o);
done:
    if (permuted) out_permute(o, rows, 1, tmp);
    free(a);
    free(da);
    free(X);
    free(V);
    free(tmp);
    return rc;
}

/* ---- ARKODE path ----------------------------------------------------------- */
/*
** The right-hand side y' = [v; B y - r a(t)] with B = -M^-1 [K C] (n x 2n) is
** applied by a packed product instead of a dense dgemv. B's rows are cut into
** granules of ARK_G = 8 rows and panels of at most ARK_PG granules; in each
** panel every column that is not all zero there is kept with the span of
** granules that holds its non-zeros, and columns of the same span form a
** group (in order of first appearance): M is diagonal in the lumped models,
** so the stiffness half keeps K's structure (the two stages: in the
** flagship two groups of 18 columns over 3 of the 5 granules) while the
** damping half (modal damping) is one dense group. A group is a dense
** panel of rows x columns, swept column by column with the whole row span
** held in vector registers (one broadcast of y_j per column, no index per
** row block): the form that keeps the multiply and add units busy without
** a reduction. Each row's sum is one chain over its groups' columns in
** order, so the vector width (8 on AVX-512, 4 otherwise) changes nothing:
** the result is the same bits on every machine and in every clone, and
** differs from dgemv's order only by round-off. Entries skipped are exact
** zeros, and the zeros a group carries add +-0. Any matrix is a valid input;
** ark_rhs_dense is the reference of the unit test.
*/

#define ARK_G 8  /* rows per granule */
#define ARK_PG 6 /* granules per panel at most: 6 x 8 doubles in registers */

typedef struct {
    int r0;        /* first row (a multiple of ARK_G) */
    int nv;        /* vectors of the panel's width per column */
    int ncol;
    int *col;      /* column of y of each */
    double *val;   /* ncol x (nv x vw) values, rows past n 0; 64-byte aligned */
} ark_grp;

typedef struct {
    int vw;        /* doubles per vector: 8 or 4 */
    int ngrp;
    ark_grp *grp;
    int nrow;      /* rows rounded up to granules */
    double *acc;   /* ngrp x nrow: each group's sums (64-byte aligned) */
} ark_op;

typedef struct {
    const gq_sweep_profile *p;
    const gq_sweep_sys *sys;
    int n, seg;
    double *B;      /* n x 2n: -M^-1 [K C] (at rest) or -M^-1 [Kb+Kw, C+G] (running) */
    ark_op op;      /* B packed (see above) */
    double *minvb;  /* running: n x n_mesh, M^-1 b_m */
    double *rcur;   /* running: r(t) */
    /* a(t) at the stage times of the step ARKODE is taking (ark_accel): the
    ** method's abscissae c, the times and values evaluated, the start of
    ** the step they belong to and of the one after it, the stop time */
    gq_ode *ode;
    int nc;
    double c[8];
    int st_n;
    double st_t[8], st_a[8];
    double tn, tn_next, tstop;
} ark_user;

/* Doubles per vector: 8 (one AVX-512 register) where the CPU has AVX-512,
** else 4 (one AVX2 register). Measured on the flagship's 36 x 72 operator
** (one core of the 2-core CI-like machine, AVX-512, loaded): width 8 about
** 110 ns a product, width 4 140 ns, the earlier block-sparse form with dense
** rate tiles 150-165 ns in the same minutes. Both widths give the same bits. */
static int ark_vector_width(void)
{
#if defined(__GNUC__) && defined(__x86_64__)
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") ? 8 : 4;
#else
    return 4;
#endif
}

static void ark_op_free(ark_op *op)
{
    for (int g = 0; g < op->ngrp; g++) {
        free(op->grp[g].col);
        free(op->grp[g].val);
    }
    free(op->grp);
    free(op->acc);
    memset(op, 0, sizeof *op);
}

static double *ark_alloc64(size_t n)
{
    void *p = NULL;
    if (posix_memalign(&p, 64, (n > 0 ? n : 1) * sizeof(double))) return NULL;
    memset(p, 0, (n > 0 ? n : 1) * sizeof(double));
    return p;
}

/* Pack the n x nc column-major A (leading dimension n) into op with vectors of
** vw doubles (4 or 8). GQ_ENOMEM. */
static int ark_op_build(int n, int nc, const double *A, int vw, ark_op *op)
{
    memset(op, 0, sizeof *op);
    op->vw = vw;
    int ngran = (n + ARK_G - 1) / ARK_G, cap = 0;
    op->nrow = ngran * ARK_G;
    int *g0 = malloc((size_t)(nc > 0 ? nc : 1) * sizeof *g0), *g1 = malloc((size_t)(nc > 0 ? nc : 1) * sizeof *g1);
    if (!g0 || !g1) goto nomem;
    for (int p0 = 0; p0 < ngran; p0 += ARK_PG) { /* panels */
        int p1 = p0 + ARK_PG < ngran ? p0 + ARK_PG : ngran;
        for (int j = 0; j < nc; j++) { /* granule span of column j's non-zeros in the panel */
            g0[j] = -1;
            g1[j] = -2;
            for (int i = p0 * ARK_G; i < p1 * ARK_G && i < n; i++)
                if (A[i + (size_t)j * n] != 0.0) {
                    if (g0[j] < 0) g0[j] = i / ARK_G;
                    g1[j] = i / ARK_G;
                }
        }
        for (int j = 0; j < nc; j++) {
            if (g0[j] < 0) continue;
            int dup = 0;
            for (int k = 0; k < j; k++) dup |= g0[k] == g0[j] && g1[k] == g1[j];
            if (dup) continue; /* a new span: a group of every column with it */
            if (op->ngrp == cap) {
                cap = cap ? 2 * cap : 8;
                ark_grp *ng = realloc(op->grp, (size_t)cap * sizeof *ng);
                if (!ng) goto nomem;
                op->grp = ng;
            }
            ark_grp *gr = &op->grp[op->ngrp++];
            memset(gr, 0, sizeof *gr);
            gr->r0 = g0[j] * ARK_G;
            int rows = (g1[j] - g0[j] + 1) * ARK_G;
            gr->nv = rows / vw;
            for (int k = j; k < nc; k++) gr->ncol += g0[k] == g0[j] && g1[k] == g1[j];
            gr->col = malloc((size_t)gr->ncol * sizeof *gr->col);
            gr->val = ark_alloc64((size_t)gr->ncol * (size_t)rows);
            if (!gr->col || !gr->val) goto nomem;
            int q = 0;
            for (int k = j; k < nc; k++) {
                if (!(g0[k] == g0[j] && g1[k] == g1[j])) continue;
                gr->col[q] = k;
                for (int i = gr->r0; i < gr->r0 + rows && i < n; i++)
                    gr->val[(size_t)q * rows + (i - gr->r0)] = A[i + (size_t)k * n];
                q++;
            }
        }
    }
    free(g0);
    free(g1);
    if (!(op->acc = ark_alloc64((size_t)op->nrow))) goto nomem2;
    return GQ_OK;
nomem:
    free(g0);
    free(g1);
nomem2:
    ark_op_free(op);
    return GQ_ENOMEM;
}

/* acc[0 .. NV*W) += sum over the group's columns of val_j y[col_j], column by
** column (one chain per row), the NV vectors of W doubles in registers. */
#define ARK_GRP_KERNEL(W, NV)                                                                            \
    static inline __attribute__((always_inline)) void ark_grp_##W##_##NV(const ark_grp *g, const double *restrict y, \
                                                                         double *restrict acc)          \
    {                                                                                                    \
        typedef double vec __attribute__((vector_size(8 * W)));                                          \
        vec s[NV];                                                                                       \
        _Pragma("GCC unroll 16") for (int q = 0; q < NV; q++) memcpy(&s[q], acc + q * W, sizeof(vec));  \
        const vec *restrict v = (const vec *)__builtin_assume_aligned(g->val, 64);                      \
        const int *restrict col = g->col;                                                                \
        for (int j = 0; j < g->ncol; j++, v += NV) {                                                     \
            const double yj = y[col[j]];                                                                 \
            _Pragma("GCC unroll 16") for (int q = 0; q < NV; q++) s[q] += v[q] * yj;                     \
        }                                                                                                \
        _Pragma("GCC unroll 16") for (int q = 0; q < NV; q++) memcpy(acc + q * W, &s[q], sizeof(vec));  \
    }
ARK_GRP_KERNEL(8, 1)
ARK_GRP_KERNEL(8, 2)
ARK_GRP_KERNEL(8, 3)
ARK_GRP_KERNEL(8, 4)
ARK_GRP_KERNEL(8, 5)
ARK_GRP_KERNEL(8, 6)
ARK_GRP_KERNEL(4, 2)
ARK_GRP_KERNEL(4, 4)
ARK_GRP_KERNEL(4, 6)
ARK_GRP_KERNEL(4, 8)
ARK_GRP_KERNEL(4, 10)
ARK_GRP_KERNEL(4, 12)

/* out = B y - r a (out and r: n entries); 1 when an entry of out is not finite,
** else 0. The kernels are inlined into each clone of this function. */
GQ_HOT static int ark_op_apply(const ark_op *op, int n, const double *restrict y, const double *restrict r, double a,
                               double *restrict out)
{
    double *restrict acc = op->acc;
    memset(acc, 0, (size_t)op->nrow * sizeof *acc);
    for (int g = 0; g < op->ngrp; g++) {
        const ark_grp *gr = &op->grp[g];
        double *s = acc + gr->r0;
        switch (op->vw == 8 ? gr->nv : 8 + gr->nv / 2) { /* 8 x 1..6 or 4 x 2..12 */
        case 1: ark_grp_8_1(gr, y, s); break;
        case 2: ark_grp_8_2(gr, y, s); break;
        case 3: ark_grp_8_3(gr, y, s); break;
        case 4: ark_grp_8_4(gr, y, s); break;
        case 5: ark_grp_8_5(gr, y, s); break;
        case 6: ark_grp_8_6(gr, y, s); break;
        case 9: ark_grp_4_2(gr, y, s); break;
        case 10: ark_grp_4_4(gr, y, s); break;
        case 11: ark_grp_4_6(gr, y, s); break;
        case 12: ark_grp_4_8(gr, y, s); break;
        case 13: ark_grp_4_10(gr, y, s); break;
        default: ark_grp_4_12(gr, y, s); break;
        }
    }
    double z = 0.0; /* x * 0 is NaN exactly when x is NaN or inf */
#pragma omp simd reduction(+ : z)
    for (int i = 0; i < n; i++) {
        out[i] = acc[i] - r[i] * a;
        z += out[i] * 0.0;
    }
    return z == 0.0 ? 0 : 1;
}


static void r_running(const gq_sweep_sys *sys, double t, double *r)
{
    const gq_model *m = sys->m;
    for (int q = 0; q < sys->n; q++) {
        if (m->coord_member[q] != GQ_MEMBER_PLANET || m->coord_dir[q] == 2) {
            r[q] = sys->r[q];
            continue;
        }
        int j = m->coord_stage[q], i = m->coord_planet[q];
        double psi = sys->c->stage[j].psi_rad[i] + m->omega_c_rad_s[j] * t;
        if (sys->dir == GQ_DIR_Y)
            r[q] = m->coord_dir[q] == 0 ? sin(psi) : cos(psi);
        else
            r[q] = m->coord_dir[q] == 0 ? cos(psi) : -sin(psi);
    }
}

/* a(t) of the current segment. ARKODE evaluates the stages of a step from
** t_n at t_n + c_i * h: on the first call of a step (t = t_n + c_1 h, where
** t_n is the end of the last step, its start after a rejection, or the stop
** time) every stage time of the step is evaluated at once
** (gq_sweep_accel_seg_batch) and the later calls find their value; a time
** that is not predicted is evaluated alone. Either way a(t) is that of t. */
static double ark_accel(ark_user *u, double t)
{
    for (int k = 0; k < u->st_n; k++)
        if (u->st_t[k] == t) return u->st_a[k];
    if (u->ode && u->nc > 1) {
        const double h = gq_ode_current_step(u->ode), cand[3] = { u->tn_next, u->tn, u->tstop };
        for (int q = 0; q < 3; q++) {
            const double tn = cand[q];
            if (tn + u->c[1] * h != t) continue;
            int m = 0;
            for (int i = 0; i < u->nc; i++) { /* the distinct stage times */
                double ti = tn + u->c[i] * h;
                int dup = 0;
                for (int k = 0; k < m; k++) dup |= u->st_t[k] == ti;
                if (!dup) u->st_t[m++] = ti;
            }
            gq_sweep_accel_seg_batch(u->p, u->seg, m, u->st_t, u->st_a, NULL);
            u->st_n = m;
            u->tn = tn;
            u->tn_next = tn + h;
            for (int k = 0; k < m; k++)
                if (u->st_t[k] == t) return u->st_a[k];
        }
    }
    u->st_n = 1;
    u->st_t[0] = t;
    u->st_a[0] = gq_sweep_accel_seg(u->p, u->seg, t, NULL);
    return u->st_a[0];
}

/* Restart ARKODE at t0 with y0 in segment seg, not past tstop; the stage
** times are predicted from t0 on. */
static int ark_restart(ark_user *u, double t0, const double *y0, int seg, double tstop, gq_error *err)
{
    u->seg = seg;
    u->st_n = 0;
    u->tn = u->tn_next = t0;
    u->tstop = tstop;
    int rc = gq_ode_reset(u->ode, t0, y0, err);
    return rc ? rc : gq_ode_set_stop_time(u->ode, tstop, err);
}

/* r(t): the running model's rotating influence vector, else the fixed one */
static const double *ark_r(ark_user *u, double t)
{
    if (!u->sys->running) return u->sys->r;
    r_running(u->sys, t, u->rcur);
    return u->rcur;
}

/* The running model's mesh terms: acc -= M^-1 b_m k_m(t) (b_m . x) per mesh. */
static void ark_mesh(ark_user *u, double t, const double *y, double *acc)
{
    const gq_model *m = u->sys->m;
    const int n = u->n;
    for (int e = 0; e < m->n_mesh; e++) {
        const gq_mesh *me = &m->mesh[e];
        double d = 0.0;
        for (int z = 0; z < me->nnz; z++) d += me->coef[z] * y[me->idx[z]];
        double f = gq_model_mesh_k(m, e, t) * d;
        const double *mb = u->minvb + (size_t)e * n;
        for (int q = 0; q < n; q++) acc[q] -= mb[q] * f;
    }
}

/* out = x (n entries); 1 when an entry is not finite, else 0 */
GQ_HOT static int ark_copy_finite(const double *restrict x, double *restrict out, int n)
{
    double z = 0.0; /* x * 0 is NaN exactly when x is NaN or inf */
#pragma omp simd reduction(+ : z)
    for (int i = 0; i < n; i++) {
        out[i] = x[i];
        z += x[i] * 0.0;
    }
    return z == 0.0 ? 0 : 1;
}

/* 1 when an entry of x (n) is not finite, else 0 */
GQ_HOT static int ark_not_finite(const double *restrict x, int n)
{
    double z = 0.0;
#pragma omp simd reduction(+ : z)
    for (int i = 0; i < n; i++) z += x[i] * 0.0;
    return z == 0.0 ? 0 : 1;
}

/* ARKODE's right-hand side; 1 (recoverable: ARKODE retries with a smaller
** step, then fails) when a derivative is not finite, which the object does
** not check again (gq_ode_rhs_checks_finite). */
static int ark_rhs(double t, const double *y, double *ydot, void *user)
{
    ark_user *u = user;
    const int n = u->n;
    double a = ark_accel(u, t);
    int bad = ark_copy_finite(y + n, ydot, n);
    bad |= ark_op_apply(&u->op, n, y, ark_r(u, t), a, ydot + n);
    if (u->sys->running) {
        ark_mesh(u, t, y, ydot + n);
        bad |= ark_not_finite(ydot + n, n);
    }
    return bad;
}

/* The same right-hand side with the dense B (OpenBLAS dgemv) and a(t) evaluated every call. */
static int ark_rhs_dense(double t, const double *y, double *ydot, void *user)
{
    ark_user *u = user;
    const int n = u->n;
    double a = gq_sweep_accel_seg(u->p, u->seg, t, NULL);
    memcpy(ydot, y + n, (size_t)n * sizeof(double));
    double *acc = ydot + n;
    cblas_dgemv(CblasColMajor, CblasNoTrans, n, 2 * n, 1.0, u->B, n, y, 1, 0.0, acc, 1);
    const double *r = ark_r(u, t);
    if (u->sys->running) ark_mesh(u, t, y, acc);
    for (int q = 0; q < n; q++) acc[q] -= r[q] * a;
    return 0;
}

/* -M^-1 A for A (n x n) into B (n x n, leading dimension ldb) with the Cholesky factor of M. */
static int minv_times(int n, const double *Mchol, const double *A, double *B, int ldb)
{
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) B[i + (size_t)j * ldb] = -A[i + (size_t)j * n];
    return (int)LAPACKE_dpotrs(LAPACK_COL_MAJOR, 'L', n, n, Mchol, n, B, ldb);
}

/* Build the right-hand side's constant matrices of sys into u; vw doubles per
** vector of the packed operator (0: the machine's choice). */
static int ark_setup(const gq_sweep_profile *p, const gq_sweep_sys *sys, int vw, ark_user *u, gq_error *err)
{
    const int n = sys->n;
    size_t nn = (size_t)n * (size_t)n;
    int rc = GQ_OK;
    memset(u, 0, sizeof *u);
    u->p = p;
    u->sys = sys;
    u->n = n;
    double *Mc = malloc(nn * sizeof *Mc), *T = calloc(nn, sizeof *T);
    u->B = malloc(2 * nn * sizeof *u->B);
    int nmesh = sys->running ? sys->m->n_mesh : 0;
    u->minvb = calloc((size_t)n * (size_t)(nmesh > 0 ? nmesh : 1), sizeof *u->minvb);
    u->rcur = calloc((size_t)n, sizeof *u->rcur);
    if (!Mc || !T || !u->B || !u->minvb || !u->rcur) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "sweep (ARKODE): out of memory");
        goto done;
    }
    memcpy(Mc, sys->M, nn * sizeof *Mc);
    if (LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', n, Mc, n) != 0) {
        rc = gq_error_set(err, GQ_ENUMERIC, NULL, 0, NULL, "sweep (ARKODE): M not positive definite");
        goto done;
    }
    if (!sys->running) {
        if (minv_times(n, Mc, sys->K, u->B, n) || minv_times(n, Mc, sys->C, u->B + nn, n)) goto numfail;
    } else {
        const gq_model *m = sys->m;
        for (size_t e = 0; e < nn; e++) T[e] = m->Kb[e] + m->Kw[e];
        if (minv_times(n, Mc, T, u->B, n)) goto numfail;
        for (size_t e = 0; e < nn; e++) T[e] = sys->C[e] + m->G[e];
        if (minv_times(n, Mc, T, u->B + nn, n)) goto numfail;
        for (int e = 0; e < nmesh; e++) {
            double *mb = u->minvb + (size_t)e * n;
            for (int z = 0; z < m->mesh[e].nnz; z++) mb[m->mesh[e].idx[z]] += m->mesh[e].coef[z];
            if (LAPACKE_dpotrs(LAPACK_COL_MAJOR, 'L', n, 1, Mc, n, mb, n) != 0) goto numfail;
        }
    }
    if (ark_op_build(n, 2 * n, u->B, vw > 0 ? vw : ark_vector_width(), &u->op)) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "sweep (ARKODE): out of memory");
        goto done;
    }
    goto done;
numfail:
    rc = gq_error_set(err, GQ_ENUMERIC, NULL, 0, NULL, "sweep (ARKODE): dpotrs failed");
done:
    free(Mc);
    free(T);
    return rc;
}

static void ark_teardown(ark_user *u)
{
    free(u->B);
    free(u->minvb);
    free(u->rcur);
    ark_op_free(&u->op);
    u->B = u->minvb = u->rcur = NULL;
}

int gq_sweep_arkode_rhs(const gq_sweep_profile *p, const gq_sweep_sys *sys, int seg, double t_s,
                        const double *y, double *ydot, int vector_width, gq_error *err)
{
    if (!p || !sys || !y || !ydot || seg < 0 || seg >= p->nseg ||
        !(vector_width == -1 || vector_width == 0 || vector_width == 4 || vector_width == 8))
        return gq_error_set(err, GQ_EINPUT, NULL, 0, NULL, "gq_sweep_arkode_rhs: bad argument");
    if (sys->running && (!sys->m || !sys->c))
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "sweep: running model needs the model and case");
    ark_user u;
    int rc = ark_setup(p, sys, vector_width > 0 ? vector_width : 0, &u, err);
    if (!rc) {
        u.seg = seg;
        rc = vector_width == 0 ? ark_rhs_dense(t_s, y, ydot, &u) : ark_rhs(t_s, y, ydot, &u);
    }
    ark_teardown(&u);
    return rc;
}

/* ARKODE through grid steps k0+1 .. k0+nc of block b: samples into X, V; y the state. */
static int ark_chunk(gq_ode *ode, const gq_sweep_block *b, int k0, int nc, int n, double *y, double *X,
                     double *V, gq_error *err)
{
    for (int k = 1; k <= nc; k++) {
        int rc = gq_ode_advance(ode, grid_t(b, k0 + k), y, err);
        if (rc) return rc;
        memcpy(X + (size_t)(k - 1) * n, y, (size_t)n * sizeof *y);
        memcpy(V + (size_t)(k - 1) * n, y + n, (size_t)n * sizeof *y);
    }
    return GQ_OK;
}

int gq_sweep_run_arkode(const gq_sweep_profile *p, const gq_sweep_grid *g,
                        const gq_sweep_sys *sys, gq_sweep_out *o, gq_error *err)
{
    const int n = sys->n;
    int rc = GQ_OK;
    if (o->n != n) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "sweep: output size mismatch");
    if (sys->running && (!sys->m || !sys->c))
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "sweep: running model needs the model and case");
    ark_user u;
    double *y = calloc(2 * (size_t)n, sizeof *y);
    double *X = malloc((size_t)n * SW_CHUNK * sizeof *X), *V = malloc((size_t)n * SW_CHUNK * sizeof *V);
    gq_ode *ode = NULL;
    if ((rc = ark_setup(p, sys, 0, &u, err))) goto done;
    if (!y || !X || !V) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "sweep (ARKODE): out of memory");
        goto done;
    }
    ode = gq_ode_alloc(2 * n, ark_rhs, &u, sys->rtol, sys->atol, err);
    if (!ode) {
        rc = err ? err->code : GQ_ESOLVER;
        goto done;
    }
    gq_ode_rhs_checks_finite(ode);
    u.ode = ode;
    u.nc = gq_ode_stage_times(ode, u.c, 8);
    int seg = -1;
    for (int ib = 0; ib < g->nblocks; ib++) {
        const gq_sweep_block *b = &g->b[ib];
        if (b->seg != seg) { /* new segment: restart at the (possible) jump of a(t) */
            seg = b->seg;
            if ((rc = ark_restart(&u, b->t0_s, y, seg, p->seg_t_s[seg + 1], err))) goto done;
        }
        for (int k0 = 0; k0 < b->nsteps; k0 += SW_CHUNK) {
            int nc = b->nsteps - k0 < SW_CHUNK ? b->nsteps - k0 : SW_CHUNK;
            if ((rc = ark_chunk(ode, b, k0, nc, n, y, X, V, err))) goto done;
            reduce(o, X, V, nc, grid_t(b, k0), b->h_s, grid_t(b, k0 + nc));
        }
    }
    o->nrhs = gq_ode_num_rhs(ode);
    o->nsteps = gq_ode_num_steps(ode);
    o->nfails = gq_ode_num_err_fails(ode);
    finish(p, o);
done:
    gq_ode_free(ode);
    free(y);
    free(X);
    free(V);
    ark_teardown(&u);
    return rc;
}

/* ---- windowed cross-check ------------------------------------------------ */

/* Start a reduction at grid time t from the state x, v (n each): the sample
** itself enters the bins and peaks, and is the "last sample" of reduce(). */
static void win_begin(gq_sweep_out *o, double t, const double *x, const double *v)
{
    for (int i = 0; i < o->n; i++) {
        o->xl[i] = x[i];
        o->vl[i] = v[i];
        note(o, i, t, x[i]);
    }
    o->tl = t;
    o->have_last = 1;
}

int gq_sweep_run_windows(const gq_sweep_profile *p, const gq_sweep_grid *g, gq_lti *s,
                         const gq_sweep_out *full, const gq_sweep_sys *sys, int nwin,
                         const double *tw0, const double *tw1, gq_sweep_out *ol,
                         gq_sweep_out *oa, gq_error *err)
{
    const int n = sys->n;
    int rc = GQ_OK;
    if (ol->n != n || oa->n != n || s->n != n || s->nsel != n || full->n != n || !full->blk_x ||
        full->nblk != g->nblocks || sys->running)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "sweep windows: size mismatch or no block states");
    for (int w = 0; w < nwin; w++)
        if (!(tw0[w] >= 0.0 && tw1[w] > tw0[w] && tw1[w] <= p->t_end_s * (1.0 + 1e-12)) ||
            (w > 0 && !(tw0[w] > tw1[w - 1])))
            return gq_error_set(err, GQ_EINPUT, NULL, 0, NULL,
                                "sweep windows: window %d [%g, %g] s is not ascending, disjoint, inside the sweep",
                                w + 1, tw0[w], tw1[w]);
    ark_user u;
    double *y = calloc(2 * (size_t)n, sizeof *y);
    double *X = malloc((size_t)n * SW_CHUNK * sizeof *X), *V = malloc((size_t)n * SW_CHUNK * sizeof *V);
    double *a = malloc((SW_CHUNK + 1) * sizeof *a), *da = malloc((SW_CHUNK + 1) * sizeof *da);
    gq_ode *ode = NULL;
    if ((rc = ark_setup(p, sys, 0, &u, err))) goto done;
    if (!y || !X || !V || !a || !da) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "sweep windows: out of memory");
        goto done;
    }
    ode = gq_ode_alloc(2 * n, ark_rhs, &u, sys->rtol, sys->atol, err);
    if (!ode) {
        rc = err ? err->code : GQ_ESOLVER;
        goto done;
    }
    gq_ode_rhs_checks_finite(ode);
    u.ode = ode;
    u.nc = gq_ode_stage_times(ode, u.c, 8);
    long lsteps = 0;
    for (int w = 0; w < nwin; w++) {
        /* the block holding tw0 and the last grid step k0 <= tw0 in it */
        int ib = 0;
        while (ib < g->nblocks - 1 && g->b[ib].t1_s <= tw0[w]) ib++;
        const gq_sweep_block *b = &g->b[ib];
        int k0 = (int)floor((tw0[w] - b->t0_s) / b->h_s);
        if (k0 < 0) k0 = 0;
        if (k0 >= b->nsteps) k0 = b->nsteps - 1;
        /* exact state at grid_t(b, k0): the LTI path from the block start */
        if ((rc = gq_lti_reset(s, full->blk_x + (size_t)ib * n, full->blk_v + (size_t)ib * n, err)) ||
            (rc = gq_lti_set_step(s, b->h_s, err)))
            goto done;
        memcpy(y, full->blk_x + (size_t)ib * n, (size_t)n * sizeof *y);
        memcpy(y + n, full->blk_v + (size_t)ib * n, (size_t)n * sizeof *y);
        for (int k = 0; k < k0; k += SW_CHUNK) {
            int nc = k0 - k < SW_CHUNK ? k0 - k : SW_CHUNK;
            if ((rc = lti_chunk(p, b, k, nc, s, a, da, X, V, err))) goto done;
            memcpy(y, X + (size_t)(nc - 1) * n, (size_t)n * sizeof *y);
            memcpy(y + n, V + (size_t)(nc - 1) * n, (size_t)n * sizeof *y);
        }
        double t = grid_t(b, k0);
        win_begin(ol, t, y, y + n);
        win_begin(oa, t, y, y + n);
        if ((rc = ark_restart(&u, t, y, b->seg, p->seg_t_s[b->seg + 1], err))) goto done;
        /* both solvers through the grid points up to the first >= tw1 */
        for (int done_w = 0; !done_w;) {
            if (k0 >= b->nsteps) { /* next block */
                if (++ib >= g->nblocks) break;
                const gq_sweep_block *nb = &g->b[ib];
                if (nb->seg != b->seg) { /* a(t) may jump: restart at the segment start */
                    if ((rc = ark_restart(&u, nb->t0_s, y, nb->seg, p->seg_t_s[nb->seg + 1], err))) goto done;
                }
                b = nb;
                k0 = 0;
                if ((rc = gq_lti_set_step(s, b->h_s, err))) goto done;
            }
            int nc = b->nsteps - k0 < SW_CHUNK ? b->nsteps - k0 : SW_CHUNK;
            /* stop at the first grid point >= tw1 */
            double kend = ceil((tw1[w] - b->t0_s) / b->h_s);
            if (kend <= (double)(k0 + nc)) {
                nc = (int)kend - k0;
                if (nc < 1) nc = 1;
                done_w = 1;
            }
            if (k0 + nc == b->nsteps && ib == g->nblocks - 1) done_w = 1;
            if ((rc = lti_chunk(p, b, k0, nc, s, a, da, X, V, err))) goto done;
            reduce(ol, X, V, nc, grid_t(b, k0), b->h_s, grid_t(b, k0 + nc));
            /* y is ARKODE's own state from the window start on */
            if ((rc = ark_chunk(ode, b, k0, nc, n, y, X, V, err))) goto done;
            reduce(oa, X, V, nc, grid_t(b, k0), b->h_s, grid_t(b, k0 + nc));
            lsteps += nc;
            k0 += nc;
        }
    }
    oa->nrhs = gq_ode_num_rhs(ode);
    oa->nsteps = gq_ode_num_steps(ode);
    oa->nfails = gq_ode_num_err_fails(ode);
    ol->nsteps = lsteps;
    finish(p, ol);
    finish(p, oa);
done:
    gq_ode_free(ode);
    free(y);
    free(X);
    free(V);
    free(a);
    free(da);
    ark_teardown(&u);
    return rc;
}
