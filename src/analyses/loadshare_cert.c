/*
** loadshare_cert.c -- a rigorous lower bound of the dynamic load-sharing
** coefficients (Xiao et al. 2018 eq. 34-37) over every phase of the error
** sources and an interval of input torques: a certificate built from a
** weighted average of affine minorants.
**
** The problem. Per mesh cycle cy of a stage with N planets, b_i = N pk_i /
** sum_j pk_j (pk the cycle's peak mesh force, eq. 34-36) and Pi_i = max_cy
** |b_i - 1| + 1 (eq. 37). Through the Floquet basis every mesh force is
** affine in the unit phasors z_g = e^{i phi_g} of the sources, F(t) = F_T(t)
** + s F_x(t) + s Re sum_g C_g(t) z_g, s = T0 / T (loadshare_dynamic.c). A
** lower bound of a maximum over z cannot come from one z; the triangle
** inequality per cycle gives only the deviation every phase must leave.
**
** The certificate. Since |b - 1| >= b - 1 and >= 1 - b, and sum pk > 0 where
** contact holds, Pi_i >= L for every z if for every z some cycle has
**     h+ = N pk_i - L sum_j pk_j >= 0   (b_i >= L)   or
**     h- = (2 - L) sum_j pk_j - N pk_i >= 0   (b_i <= 2 - L).
** Affine minorants in z, exact: pk_i >= F_i(t_c) at any sample t_c of the
** cycle (here the no-error peak), and pk_j <= U_j + s Re sum_g C_gj(t_c) z_g,
** U_j = max_t [F_T,j + s F_x,j + s sum_g |C_gj(t) - C_gj(t_c)|] over the
** samples that can hold the peak (the triangle inequality on the change of
** the coefficients only). With 1 <= L <= min(2, N) the coefficients of h on
** the bounds have the needed signs, so each piece k (cycle, planet, side)
** has h_k >= a_k + s Re sum_g c_kg z_g, and for weights w_k >= 0, sum w = 1,
**     max_k h_k >= sum_k w_k h_k >= sum_k w_k a_k - s sum_g |sum_k w_k c_kg|   (*)
** for every z. If (*) >= 0, Pi_i >= L for every phase. The maximum over
** planets (the stage's coefficient) takes the pieces of all its planets.
** The error phasors turn at their own rates from one parametric period to
** the next, so weights spread over the cycles near the no-error peak of
** every period cancel the c terms while the a terms stay near the peak.
**
** The torque interval. U_j(s) is convex in s (a maximum of affine
** functions), so each minorant of h, and their weighted infimum over z, is
** concave in s: (*) >= 0 at both ends of [s_lo, s_hi] with the same w holds
** on the whole interval. Contact (a positive force lower bound) is asked of
** a sample at both ends, affine in s, so it holds in between as well.
**
** The search (any w is valid; the search only looks for a good one): the
** pieces ranked by a_k at the hint level, uniform weights over the top k (k
** swept), then Frank-Wolfe steps on the concave (*) (largest-gradient
** vertex, golden-section line search), alternated with the exact largest L
** of the current w ((*) is concave in L: golden section for its maximum,
** bisection above it).
*/
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gq_core.h"
#include "loadshare_cert.h"

#define CERT_M 256        /* pieces weighed */
#define CERT_FW 60        /* Frank-Wolfe iterations per level */
#define CERT_ROUNDS 4     /* alternations of weights and level */

/* |z| without hypot's overflow guard (forces of order 1e3 N: no overflow) */
static inline double cmod(double complex z) { return sqrt(creal(z) * creal(z) + cimag(z) * cimag(z)); }

int gq_ls_cert_alloc(gq_ls_cert *c, int np, int ncyc, int nsrc, double s_lo, double s_hi)
{
    memset(c, 0, sizeof *c);
    c->np = np;
    c->ncyc = ncyc;
    c->nsrc = nsrc;
    c->s[0] = s_lo;
    c->s[1] = s_hi;
    size_t n = (size_t)2 * np * ncyc;
    c->la = gq_calloc(n + 1, sizeof(double));
    c->lx = gq_calloc(n + 1, sizeof(double));
    c->ua = gq_calloc(2 * n + 1, sizeof(double));
    c->C = gq_calloc(n * (size_t)nsrc + 1, sizeof(double complex));
    c->ok = gq_calloc(n + 1, 1);
    if (!c->la || !c->lx || !c->ua || !c->C || !c->ok) { gq_ls_cert_free(c); return GQ_ENOMEM; }
    return GQ_OK;
}

void gq_ls_cert_free(gq_ls_cert *c)
{
    if (!c) return;
    free(c->la); free(c->lx); free(c->ua); free(c->C); free(c->ok);
    memset(c, 0, sizeof *c);
}

void gq_ls_cert_set(gq_ls_cert *c, int x, int n, const double *FT, const double *Fx, const double complex *Cs)
{
    int ns = c->nsrc;
    c->ok[x] = 0;
    if (n <= 0) return;
    int tc = 0;
    for (int a = 1; a < n; a++) if (FT[a] > FT[tc]) tc = a;
    const double complex *C0 = Cs + (size_t)tc * ns;
    c->la[x] = FT[tc];
    c->lx[x] = Fx[tc];
    memcpy(c->C + (size_t)x * ns, C0, sizeof(double complex) * (size_t)ns);
    double u[2] = {-INFINITY, -INFINITY}, lpos = -INFINITY;
    for (int a = 0; a < n; a++) {
        const double complex *Ca = Cs + (size_t)a * ns;
        double d = 0, r = 0;
        for (int g = 0; g < ns; g++) { d += cmod(Ca[g] - C0[g]); r += cmod(Ca[g]); }
        for (int e = 0; e < 2; e++) {
            double v = FT[a] + c->s[e] * (Fx[a] + d);
            if (v > u[e]) u[e] = v;
        }
        double l = fmin(FT[a] + c->s[0] * (Fx[a] - r), FT[a] + c->s[1] * (Fx[a] - r));
        if (l > lpos) lpos = l;
    }
    c->ua[2 * x] = u[0];
    c->ua[2 * x + 1] = u[1];
    c->ok[x] = lpos > 0;
}

/* piece = ((cy * 2 + kind) * np + i) * 2 + side */
static int entry(const gq_ls_cert *c, int kind, int i, int cy) { return (kind * c->np + i) * c->ncyc + cy; }

int gq_ls_cert_pieces(const gq_ls_cert *c, int kind_mask, int planet, int *piece, int cap)
{
    int n = 0, np = c->np;
    for (int cy = 0; cy < c->ncyc; cy++)
        for (int kind = 0; kind < 2; kind++) {
            if (!(kind_mask & (1 << kind))) continue;
            int all = 1;
            for (int j = 0; j < np; j++) all &= c->ok[entry(c, kind, j, cy)];
            if (!all) continue;
            for (int i = 0; i < np; i++) {
                if (planet >= 0 && i != planet) continue;
                for (int side = 0; side < 2; side++) {
                    if (piece && n < cap) piece[n] = ((cy * 2 + kind) * np + i) * 2 + side;
                    n++;
                }
            }
        }
    return n;
}

/* The piece's minorant a + s Re sum c z = (a0 + L a1) + s Re sum (c0 + L c1) z at
** both ends e of the s range: a0[e], a1[e]; c0, c1 per source. */
static void piece_coef(const gq_ls_cert *c, int p, double a0[2], double a1[2], double complex *c0,
                       double complex *c1)
{
    int np = c->np, ns = c->nsrc, side = p & 1, i = (p >> 1) % np, kind = ((p >> 1) / np) & 1,
        cy = ((p >> 1) / np) >> 1;
    double N = np;
    int xi = entry(c, kind, i, cy);
    if (c0) {   /* NULL: the a terms alone */
        for (int g = 0; g < ns; g++) c1[g] = 0;
        for (int j = 0; j < np; j++) {
            const double complex *Cj = c->C + (size_t)entry(c, kind, j, cy) * ns;
            for (int g = 0; g < ns; g++) c1[g] -= Cj[g];   /* -Csum */
        }
        const double complex *Ci = c->C + (size_t)xi * ns;
        for (int g = 0; g < ns; g++) c0[g] = side ? N * Ci[g] : -2.0 * c1[g] - N * Ci[g];
    }
    for (int e = 0; e < 2; e++) {
        double s = c->s[e], lai = c->la[xi] + s * c->lx[xi], Ui = c->ua[2 * xi + e], so = 0;
        for (int j = 0; j < np; j++) {
            if (j == i) continue;
            int xj = entry(c, kind, j, cy);
            so += side ? c->ua[2 * xj + e] : c->la[xj] + s * c->lx[xj];
        }
        if (side) { a0[e] = N * lai; a1[e] = -(lai + so); }                /* h+ */
        else { a0[e] = 2.0 * so - (N - 2.0) * Ui; a1[e] = -(so + Ui); }   /* h- */
    }
}

/* The aggregate of weighted pieces: V_e(L) = A0[e] + L A1[e] - s_e sum_g |T0_g + L T1_g|. */
typedef struct agg {
    double A0[2], A1[2];
    double complex *T0, *T1;
} agg;

static double agg_value(const gq_ls_cert *c, const agg *g, double L)
{
    double q = 0;
    for (int k = 0; k < c->nsrc; k++) q += cmod(g->T0[k] + L * g->T1[k]);
    return fmin(g->A0[0] + L * g->A1[0] - c->s[0] * q, g->A0[1] + L * g->A1[1] - c->s[1] * q);
}

/* The largest L in [1, Lcap] with V(L) >= 0 (V concave in L); 1 when none. */
static double agg_root(const gq_ls_cert *c, const agg *g, double Lcap)
{
    if (agg_value(c, g, Lcap) >= 0) return Lcap;
    double lo = 1, hi = Lcap;
    if (agg_value(c, g, lo) < 0) {   /* the maximum of V: golden section */
        double a = lo, b = hi, r = 0.6180339887498949;
        double x1 = b - r * (b - a), x2 = a + r * (b - a), f1 = agg_value(c, g, x1), f2 = agg_value(c, g, x2);
        for (int it = 0; it < 60 && f1 < 0 && f2 < 0; it++) {
            if (f1 < f2) { a = x1; x1 = x2; f1 = f2; x2 = a + r * (b - a); f2 = agg_value(c, g, x2); }
            else { b = x2; x2 = x1; f2 = f1; x1 = b - r * (b - a); f1 = agg_value(c, g, x1); }
        }
        if (f1 >= 0) lo = x1;
        else if (f2 >= 0) lo = x2;
        else return 1.0;
    }
    for (int it = 0; it < 60; it++) {   /* V(lo) >= 0 > V(hi), V decreasing between */
        double mid = 0.5 * (lo + hi);
        if (agg_value(c, g, mid) >= 0) lo = mid;
        else hi = mid;
    }
    return lo;
}

static void agg_of(const gq_ls_cert *c, const int *pc, const double *w, int n, agg *g, double complex *t0,
                   double complex *t1)
{
    int ns = c->nsrc;
    memset(g->A0, 0, sizeof g->A0);
    memset(g->A1, 0, sizeof g->A1);
    for (int k = 0; k < ns; k++) g->T0[k] = g->T1[k] = 0;
    for (int a = 0; a < n; a++) {
        if (w[a] == 0) continue;
        double a0[2], a1[2];
        piece_coef(c, pc[a], a0, a1, t0, t1);
        for (int e = 0; e < 2; e++) { g->A0[e] += w[a] * a0[e]; g->A1[e] += w[a] * a1[e]; }
        for (int k = 0; k < ns; k++) { g->T0[k] += w[a] * t0[k]; g->T1[k] += w[a] * t1[k]; }
    }
}

double gq_ls_cert_value(const gq_ls_cert *c, const int *piece, const double *w, int n, double L)
{
    int ns = c->nsrc;
    double complex *buf = gq_calloc((size_t)4 * ns + 4, sizeof(double complex));
    if (!buf) return -INFINITY;
    double sw = 0;
    for (int a = 0; a < n; a++) sw += w[a];
    agg g = {.T0 = buf, .T1 = buf + ns};
    agg_of(c, piece, w, n, &g, buf + 2 * ns, buf + 3 * ns);
    double v = sw > 0 ? agg_value(c, &g, L) / sw : -INFINITY;
    free(buf);
    return v;
}

typedef struct ranked { double score; int piece; } ranked;

/* a ranks before b: higher score, then lower piece (a total order: deterministic) */
static int ranks_before(const ranked *a, const ranked *b)
{
    return a->score > b->score || (a->score == b->score && a->piece < b->piece);
}

static int by_score_desc(const void *a, const void *b)
{
    return ranks_before(a, b) ? -1 : ranks_before(b, a) ? 1 : 0;
}

/* keep the M best of a stream in a heap whose root is the worst kept */
static void heap_push(ranked *h, int *n, int M, ranked x)
{
    int i;
    if (*n < M) {
        i = (*n)++;
        while (i > 0 && ranks_before(&h[(i - 1) / 2], &x)) { h[i] = h[(i - 1) / 2]; i = (i - 1) / 2; }
        h[i] = x;
        return;
    }
    if (!ranks_before(&x, &h[0])) return;
    i = 0;
    for (;;) {
        int l = 2 * i + 1, r = l + 1, w = i;
        const ranked *hw = &x;
        if (l < M && ranks_before(hw, &h[l])) { w = l; hw = &h[l]; }
        if (r < M && ranks_before(hw, &h[r])) { w = r; hw = &h[r]; }
        if (w == i) break;
        h[i] = h[w];
        i = w;
    }
    h[i] = x;
}

/* Frank-Wolfe on V(w) = min_e [sum w pa_e - s_e sum_g |sum w pc_g|] at a fixed level. */
static int fw_run(const gq_ls_cert *c, int M, const double *pa, const double complex *pcz, double *w, int iters,
                  double complex *S, double complex *u)
{
    int ns = c->nsrc, it;
    double A[2] = {0, 0};
    for (int g = 0; g < ns; g++) S[g] = 0;
    for (int k = 0; k < M; k++) {
        if (w[k] == 0) continue;
        A[0] += w[k] * pa[2 * k];
        A[1] += w[k] * pa[2 * k + 1];
        for (int g = 0; g < ns; g++) S[g] += w[k] * pcz[(size_t)k * ns + g];
    }
    for (it = 0; it < iters; it++) {
        double q = 0;
        for (int g = 0; g < ns; g++) {
            double m = cmod(S[g]);
            q += m;
            u[g] = m > 0 ? conj(S[g]) / m : 0;
        }
        double V[2] = {A[0] - c->s[0] * q, A[1] - c->s[1] * q};
        int e = V[1] < V[0];
        int kb = -1;
        double gb = -INFINITY;
        for (int k = 0; k < M; k++) {
            double r = 0;
            const double complex *pk = pcz + (size_t)k * ns;
            for (int g = 0; g < ns; g++) r += creal(u[g]) * creal(pk[g]) - cimag(u[g]) * cimag(pk[g]);
            double gr = pa[2 * k + e] - c->s[e] * r;
            if (gr > gb) { gb = gr; kb = k; }
        }
        if (kb < 0 || gb - V[e] <= 1e-12 * (fabs(V[e]) + 1e-300)) break;
        /* line search on gamma in [0, 1]: concave */
        const double complex *pk = pcz + (size_t)kb * ns;
        double lo = 0, hi = 1, r = 0.6180339887498949;
#define FW_F(gm, out)                                                                                          \
    do {                                                                                                       \
        double qq = 0;                                                                                         \
        for (int g = 0; g < ns; g++) qq += cmod((1 - (gm)) * S[g] + (gm) * pk[g]);                             \
        (out) = fmin((1 - (gm)) * A[0] + (gm) * pa[2 * kb] - c->s[0] * qq,                                     \
                     (1 - (gm)) * A[1] + (gm) * pa[2 * kb + 1] - c->s[1] * qq);                                \
    } while (0)
        double x1 = hi - r * (hi - lo), x2 = lo + r * (hi - lo), f1, f2;
        FW_F(x1, f1);
        FW_F(x2, f2);
        for (int k = 0; k < 30; k++) {
            if (f1 < f2) { lo = x1; x1 = x2; f1 = f2; x2 = lo + r * (hi - lo); FW_F(x2, f2); }
            else { hi = x2; x2 = x1; f2 = f1; x1 = hi - r * (hi - lo); FW_F(x1, f1); }
        }
#undef FW_F
        double gm = f1 > f2 ? x1 : x2;
        if (gm <= 0) break;
        for (int k = 0; k < M; k++) w[k] *= 1 - gm;
        w[kb] += gm;
        A[0] = (1 - gm) * A[0] + gm * pa[2 * kb];
        A[1] = (1 - gm) * A[1] + gm * pa[2 * kb + 1];
        for (int g = 0; g < ns; g++) S[g] = (1 - gm) * S[g] + gm * pk[g];
    }
    return it;
}

double gq_ls_cert_bound(const gq_ls_cert *c, int kind_mask, int planet, double L_hint, double L_cap,
                        gq_ls_cert_stats *st)
{
    if (st) memset(st, 0, sizeof *st);
    int ns = c->nsrc, np = c->np;
    if (np < 2) return 1.0;
    double cap = fmin(L_cap, fmin(2.0, (double)np));
    if (!(cap > 1)) return 1.0;
    double hint = fmin(fmax(L_hint, 1.0), cap);
    int n = gq_ls_cert_pieces(c, kind_mask, planet, NULL, 0);
    if (st) st->n_pieces = n;
    if (n == 0) return 1.0;
    int *all = gq_calloc((size_t)n, sizeof(int));
    int M = n < CERT_M ? n : CERT_M, nh = 0;
    ranked *rk = gq_calloc((size_t)M, sizeof(ranked));
    int *pc = gq_calloc((size_t)M, sizeof(int));
    double *w = gq_calloc((size_t)M, sizeof(double)), *wb = gq_calloc((size_t)M, sizeof(double));
    double *pa = gq_calloc((size_t)2 * M, sizeof(double));
    double complex *pcz = gq_calloc((size_t)M * ns + 1, sizeof(double complex));
    double complex *buf = gq_calloc((size_t)6 * ns + 6, sizeof(double complex));
    double best = 1.0;
    if (!all || !rk || !pc || !w || !wb || !pa || !pcz || !buf) goto done;
    gq_ls_cert_pieces(c, kind_mask, planet, all, n);
    double complex *t0 = buf, *t1 = buf + ns, *T0 = buf + 2 * ns, *T1 = buf + 3 * ns, *S = buf + 4 * ns,
                   *u = buf + 5 * ns;
    /* rank by the a term at the hint level (the worse end) */
    for (int a = 0; a < n; a++) {
        double a0[2], a1[2];
        piece_coef(c, all[a], a0, a1, NULL, NULL);
        ranked x = {fmin(a0[0] + hint * a1[0], a0[1] + hint * a1[1]), all[a]};
        heap_push(rk, &nh, M, x);
    }
    qsort(rk, (size_t)M, sizeof *rk, by_score_desc);
    for (int a = 0; a < M; a++) pc[a] = rk[a].piece;
    if (st) st->n_used = M;
    /* uniform over the top k, k swept (geometric) */
    agg g = {.T0 = T0, .T1 = T1};
    for (int k = 1; k <= M; k = k < 4 ? k + 1 : (k * 5) / 4 + 1) {
        for (int a = 0; a < M; a++) w[a] = a < k ? 1.0 / k : 0.0;
        agg_of(c, pc, w, M, &g, t0, t1);
        double L = agg_root(c, &g, cap);
        if (L > best) { best = L; memcpy(wb, w, sizeof(double) * (size_t)M); }
    }
    if (best <= 1.0) { for (int a = 0; a < M; a++) wb[a] = 1.0 / M; }
    /* Frank-Wolfe at the current level, then the exact level of the weights */
    for (int round = 0; round < CERT_ROUNDS && best < hint - 1e-9 * (hint - 1.0); round++) {
        double L = best > 1.0 ? best : hint;
        for (int a = 0; a < M; a++) {
            double a0[2], a1[2];
            piece_coef(c, pc[a], a0, a1, t0, t1);
            pa[2 * a] = a0[0] + L * a1[0];
            pa[2 * a + 1] = a0[1] + L * a1[1];
            for (int k = 0; k < ns; k++) pcz[(size_t)a * ns + k] = t0[k] + L * t1[k];
        }
        memcpy(w, wb, sizeof(double) * (size_t)M);
        int it = fw_run(c, M, pa, pcz, w, CERT_FW, S, u);
        if (st) st->n_iter += it;
        agg_of(c, pc, w, M, &g, t0, t1);
        double Ln = agg_root(c, &g, cap);
        int small = Ln < best + 1e-4 * (best - 1.0);
        if (Ln > best) { best = Ln; memcpy(wb, w, sizeof(double) * (size_t)M); }
        if (small) break;
    }
done:
    free(all); free(rk); free(pc); free(w); free(wb); free(pa); free(pcz); free(buf);
    return best;
}
