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
** Physical outputs are formed chunk by chunk by a packed product of the
** output rows of phi (lti_pack below), not a dense dgemm.
*/
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <lapacke.h>

#include "gq_hot.h"
#include "gq_solvers.h"

#define NGL 12        /* Gauss-Legendre points per sub-interval */
#define LTI_CHUNK 256 /* steps per mode-to-physical product */

/* per mode: E11 E12 E21 E22, Hermite load responses of q (WQ0..3) and q'
** (WV0..3), linear (LQ0 LQ1 LV0 LV1). Stored by groups of LTI_G modes
** (lti_cf): group j's coefficient c of its 8 modes at coef[(j C_N + c) 8],
** one vector; the modes padded to a multiple of 8 with zero coefficients
** (a padded mode stays at rest). */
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

/* ---- the mode-to-physical product --------------------------------------- */
/*
** X = P Q for the ns x n output rows P of phi (all of phi, or the selection
** of gq_lti_select) and a chunk of modal states Q (n x nc), instead of a
** dense dgemm. P's rows are cut into granules of LTI_G = 8 rows (the last
** padded with zero rows); a granule keeps only the modes with a non-zero
** entry in it, each as a dense 8-row column. Entries of phi below
** LTI_ZERO_EPS n eps times the largest entry of their mode are set to zero:
** dsygvd's backward error is of order n eps of the mode, so they are the
** eigensolver's round-off where a mode has no motion (in the flagship: one
** stage's lateral modes in the other stage's coordinates, the rotational
** modes in the central members' lateral coordinates; 396 of the 1296 entries,
** the largest 1.3e-13 of its mode, while the smallest entry kept is 1e-11).
** LTI_KB steps share each granule column, their sums held in vector
** registers and swept mode by mode in ascending order: every output is one
** chain over its non-zero modes in that order (a zero a granule carries adds
** an exact +-0: the sum starts at +0 and never becomes -0), so a coordinate
** has the same bits whatever rows are output with it, and the clones
** (AVX-512, AVX2, default) give the same bits. A second packing
** (gq_lti_run_grouped) puts rows of the same mode pattern into the same
** granules (lti_group_rows), where that carries fewer columns: in the
** flagship the central members' lateral rows (12 modes), the rotational and
** second-stage rows (24) and the first stage's planet rows (36) fill 132
** columns a step instead of 156.
*/
#define LTI_G 8         /* rows per granule: one AVX-512 vector */
#define LTI_KB 8        /* steps per pass over a granule's modes */
#define LTI_ZERO_EPS 32 /* round-off zeros: below 32 n eps of the mode's largest entry */

typedef double lti_v8 __attribute__((vector_size(8 * LTI_G)));

/* coefficient c of mode group j (8 modes, one vector) */
static double *lti_cf(const gq_lti *s, int j, int c) { return s->coef + ((size_t)j * C_N + (size_t)c) * LTI_G; }

static double *lti_alloc64(size_t n)
{
    void *v = NULL;
    if (posix_memalign(&v, 64, (n > 0 ? n : 1) * sizeof(double))) return NULL;
    memset(v, 0, (n > 0 ? n : 1) * sizeof(double));
    return v;
}

struct lti_pack {
    int n, ns, ngran;
    int *r0, *nr; /* each granule's first output row and its rows (<= LTI_G) */
    int *row;     /* ns: output row r holds row row[r] of P (identity unless grouped) */
    int *nm;      /* modes kept per granule */
    int *mode;    /* ngran x n: each granule's kept modes, ascending */
    double *val;  /* ngran x n x LTI_G: each granule's kept modes' 8 rows (64-byte aligned) */
};

static void lti_pack_free(struct lti_pack *pk)
{
    if (!pk) return;
    free(pk->r0);
    free(pk->nr);
    free(pk->row);
    free(pk->nm);
    free(pk->mode);
    free(pk->val);
    free(pk);
}

/* The grouped order of the ns rows of P whose kept modes are keep[i n + m]:
** rows of the same pattern together, patterns of more modes first; each
** pattern fills whole granules, and its remainder fills the room left in an
** earlier granule whose modes include its own (the union, and so the
** granule's work, does not grow), else opens a granule. Fills row[] and the
** granules' r0, nr; returns the granule count. */
static int lti_group_rows(int n, int ns, const unsigned char *keep, int *row, int *r0, int *nr)
{
    int *cnt = malloc((size_t)ns * sizeof *cnt), *ord = malloc((size_t)ns * sizeof *ord);
    int *gof = malloc((size_t)ns * sizeof *gof), *seq = malloc((size_t)ns * sizeof *seq);
    int ng = 0;
    if (!cnt || !ord || !gof || !seq) {
        ng = -1;
        goto done;
    }
    for (int i = 0; i < ns; i++) {
        cnt[i] = 0;
        for (int m = 0; m < n; m++) cnt[i] += keep[(size_t)i * n + m];
        ord[i] = i;
    }
    for (int i = 1; i < ns; i++) /* insertion sort: more modes first, then by pattern, then by row */
        for (int j = i; j > 0; j--) {
            int a = ord[j - 1], b = ord[j];
            int c = cnt[b] != cnt[a] ? (cnt[b] > cnt[a] ? -1 : 1) : memcmp(keep + (size_t)b * n, keep + (size_t)a * n, (size_t)n);
            if (c < 0 || (c == 0 && b < a)) {
                ord[j - 1] = b;
                ord[j] = a;
            } else
                break;
        }
    /* gof[i]: the granule of sorted row i; a granule's modes are those of its first row */
    int *lead = seq;  /* per granule: the sorted index of its first row */
    int *fill = cnt;  /* per granule: its rows (cnt is not needed after the sort) */
    for (int i = 0; i < ns;) {
        int j = i;
        while (j < ns && memcmp(keep + (size_t)ord[j] * n, keep + (size_t)ord[i] * n, (size_t)n) == 0) j++;
        int c = j - i, q = i;
        for (; c >= LTI_G; c -= LTI_G) { /* whole granules */
            for (int r = 0; r < LTI_G; r++) gof[q++] = ng;
            lead[ng] = i;
            fill[ng++] = LTI_G;
        }
        for (int g = 0; g < ng && c > 0; g++) { /* the room of a granule that already has these modes */
            if (fill[g] == LTI_G) continue;
            const unsigned char *u = keep + (size_t)ord[lead[g]] * n, *w = keep + (size_t)ord[i] * n;
            int sub = 1;
            for (int m = 0; m < n && sub; m++) sub = !w[m] || u[m];
            for (; sub && c > 0 && fill[g] < LTI_G; c--, fill[g]++) gof[q++] = g;
        }
        if (c > 0) { /* a new granule, its room for later patterns */
            lead[ng] = i;
            fill[ng] = c;
            for (; c > 0; c--) gof[q++] = ng;
            ng++;
        }
        i = j;
    }
    /* output order: granule by granule, each granule's rows in sorted order */
    int r = 0;
    for (int g = 0; g < ng; g++) {
        r0[g] = r;
        for (int i = 0; i < ns; i++)
            if (gof[i] == g) row[r++] = ord[i];
        nr[g] = r - r0[g];
    }
done:
    free(cnt);
    free(ord);
    free(gof);
    free(seq);
    return ng;
}

/* modes kept by any of the nr rows rows[] */
static int lti_union(int n, const unsigned char *keep, const int *rows, int nr)
{
    int c = 0;
    for (int m = 0; m < n; m++) {
        int any = 0;
        for (int r = 0; r < nr; r++) any |= keep[(size_t)rows[r] * n + m];
        c += any;
    }
    return c;
}

/* Pack the ns x n rows P (leading dimension ns) of the n x n phi: granules of
** LTI_G consecutive rows, or (grouped) of the rows of lti_group_rows' order
** when that carries fewer mode columns (else consecutive ones too).
** NULL: out of memory. */
static struct lti_pack *lti_pack_build(int n, int ns, const double *P, const double *phi, int grouped)
{
    struct lti_pack *pk = gq_calloc(1, sizeof *pk);
    if (!pk) return NULL;
    pk->n = n;
    pk->ns = ns;
    double *cmax = calloc((size_t)n, sizeof *cmax);
    unsigned char *keep = calloc((size_t)ns * (size_t)n, 1);
    pk->r0 = calloc((size_t)ns + 1, sizeof *pk->r0);
    pk->nr = calloc((size_t)ns + 1, sizeof *pk->nr);
    pk->row = calloc((size_t)ns + 1, sizeof *pk->row);
    if (!cmax || !keep || !pk->r0 || !pk->nr || !pk->row) goto nomem;
    for (int m = 0; m < n; m++)
        for (int i = 0; i < n; i++) {
            double a = fabs(phi[i + (size_t)m * n]);
            cmax[m] = a > cmax[m] ? a : cmax[m];
        }
    for (int i = 0; i < ns; i++)
        for (int m = 0; m < n; m++)
            keep[(size_t)i * n + m] = fabs(P[i + (size_t)m * ns]) > LTI_ZERO_EPS * n * DBL_EPSILON * cmax[m];
    if (grouped) {
        if ((pk->ngran = lti_group_rows(n, ns, keep, pk->row, pk->r0, pk->nr)) < 0) goto nomem;
        /* the grouping only where it carries fewer mode columns than consecutive granules */
        long cg = 0, ci = 0;
        for (int g = 0; g < pk->ngran; g++) cg += lti_union(n, keep, pk->row + pk->r0[g], pk->nr[g]);
        for (int r0 = 0; r0 < ns; r0 += LTI_G) {
            int id[LTI_G];
            for (int r = 0; r < LTI_G && r0 + r < ns; r++) id[r] = r0 + r;
            ci += lti_union(n, keep, id, ns - r0 < LTI_G ? ns - r0 : LTI_G);
        }
        if (cg >= ci) grouped = 0;
    }
    if (!grouped) {
        pk->ngran = (ns + LTI_G - 1) / LTI_G;
        for (int g = 0; g < pk->ngran; g++) {
            pk->r0[g] = g * LTI_G;
            pk->nr[g] = ns - g * LTI_G < LTI_G ? ns - g * LTI_G : LTI_G;
        }
        for (int i = 0; i < ns; i++) pk->row[i] = i;
    }
    size_t nv = (size_t)pk->ngran * (size_t)n * LTI_G;
    void *v = NULL;
    pk->nm = calloc((size_t)pk->ngran + 1, sizeof *pk->nm);
    pk->mode = calloc((size_t)pk->ngran * (size_t)n + 1, sizeof *pk->mode);
    if (posix_memalign(&v, 64, (nv + 1) * sizeof(double))) v = NULL;
    pk->val = v;
    if (!pk->nm || !pk->mode || !pk->val) goto nomem;
    memset(pk->val, 0, nv * sizeof(double));
    for (int g = 0; g < pk->ngran; g++) {
        for (int m = 0; m < n; m++) {
            double col[LTI_G] = { 0 };
            int any = 0;
            for (int r = 0; r < pk->nr[g]; r++) {
                const int i = pk->row[pk->r0[g] + r];
                col[r] = keep[(size_t)i * n + m] ? P[i + (size_t)m * ns] : 0.0;
                any |= col[r] != 0.0;
            }
            if (!any) continue;
            int j = pk->nm[g]++;
            pk->mode[(size_t)g * n + j] = m;
            memcpy(pk->val + ((size_t)g * n + j) * LTI_G, col, sizeof col);
        }
    }
    free(cmax);
    free(keep);
    return pk;
nomem:
    free(cmax);
    free(keep);
    lti_pack_free(pk);
    return NULL;
}

/* X (ns x nc, column-major) = P Q for the chunk Q (modes x nc, leading dimension ldq) */
GQ_HOT static void lti_product(const struct lti_pack *pk, int nc, const double *restrict Q, int ldq, double *restrict X)
{
    const int n = pk->n, ns = pk->ns;
    for (int g = 0; g < pk->ngran; g++) {
        const int nm = pk->nm[g], r0 = pk->r0[g], nr = pk->nr[g];
        const int *restrict md = pk->mode + (size_t)g * n;
        const lti_v8 *restrict P = (const lti_v8 *)__builtin_assume_aligned(pk->val + (size_t)g * n * LTI_G, 64);
        int k = 0;
        for (; k + LTI_KB <= nc; k += LTI_KB) {
            lti_v8 acc[LTI_KB];
            const double *q0 = Q + (size_t)k * ldq, *q1 = q0 + ldq, *q2 = q1 + ldq, *q3 = q2 + ldq, *q4 = q3 + ldq,
                         *q5 = q4 + ldq, *q6 = q5 + ldq, *q7 = q6 + ldq; /* one base per step: no index arithmetic */
            _Pragma("GCC unroll 8") for (int t = 0; t < LTI_KB; t++) acc[t] = (lti_v8){ 0 };
            for (int j = 0; j < nm; j++) {
                const lti_v8 p = P[j];
                const int m = md[j];
                acc[0] += p * q0[m];
                acc[1] += p * q1[m];
                acc[2] += p * q2[m];
                acc[3] += p * q3[m];
                acc[4] += p * q4[m];
                acc[5] += p * q5[m];
                acc[6] += p * q6[m];
                acc[7] += p * q7[m];
            }
            for (int t = 0; t < LTI_KB; t++) {
                double *x = X + (size_t)(k + t) * ns + r0;
                if (nr == LTI_G) memcpy(x, &acc[t], sizeof acc[t]);
                else
                    for (int r = 0; r < nr; r++) x[r] = acc[t][r];
            }
        }
        for (; k < nc; k++) {
            lti_v8 acc = { 0 };
            const double *restrict q = Q + (size_t)k * ldq;
            for (int j = 0; j < nm; j++) acc += P[j] * q[md[j]];
            double *x = X + (size_t)k * ns + r0;
            for (int r = 0; r < nr; r++) x[r] = acc[r];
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
    lti_pack_free(s->pack);
    lti_pack_free(s->gpack);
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
        s->npad = (n + LTI_G - 1) / LTI_G * LTI_G;
        s->coef = lti_alloc64((size_t)C_N * (size_t)s->npad);
        s->q = lti_alloc64((size_t)s->npad);
        s->qd = lti_alloc64((size_t)s->npad);
        s->Qb = lti_alloc64((size_t)s->npad * LTI_CHUNK);
        s->Qdb = lti_alloc64((size_t)s->npad * LTI_CHUNK);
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
    if (!(s->pack = lti_pack_build(n, n, s->phi, s->phi, 0)) || !(s->gpack = lti_pack_build(n, n, s->phi, s->phi, 1))) {
        gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "gq_lti_alloc: out of memory");
        gq_lti_free(s);
        return NULL;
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
        const int jg = k / LTI_G, l = k % LTI_G;
        lti_cf(s, jg, C_E11)[l] = E[0];
        lti_cf(s, jg, C_E12)[l] = E[1];
        lti_cf(s, jg, C_E21)[l] = E[2];
        lti_cf(s, jg, C_E22)[l] = E[3];
        for (int j = 0; j < 4; j++) {
            lti_cf(s, jg, C_WQ0 + j)[l] = g * wq[j];
            lti_cf(s, jg, C_WV0 + j)[l] = g * wv[j];
        }
        lti_cf(s, jg, C_LQ0)[l] = g * wq[4];
        lti_cf(s, jg, C_LQ1)[l] = g * wq[5];
        lti_cf(s, jg, C_LV0)[l] = g * wv[4];
        lti_cf(s, jg, C_LV1)[l] = g * wv[5];
    }
    s->h_s = h_s;
    return GQ_OK;
}

int gq_lti_reset(gq_lti *s, const double *x0, const double *v0, gq_error *err)
{
    (void)err;
    int n = s->n;
    memset(s->q, 0, (size_t)s->npad * sizeof(double));
    memset(s->qd, 0, (size_t)s->npad * sizeof(double));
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
    int n = s->n;
    double *ps = NULL;
    if (nsel > 0 && idx) {
        ps = malloc((size_t)nsel * (size_t)n * sizeof(double));
        if (!ps) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "gq_lti_select: out of memory");
        for (int k = 0; k < nsel; k++) {
            if (idx[k] < 0 || idx[k] >= n) {
                free(ps);
                return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_lti_select: index %d out of range", idx[k]);
            }
            for (int m = 0; m < n; m++) ps[k + (size_t)m * nsel] = s->phi[idx[k] + (size_t)m * n];
        }
    } else
        nsel = n;
    struct lti_pack *pk = lti_pack_build(n, nsel, ps ? ps : s->phi, s->phi, 0);
    struct lti_pack *gp = pk ? lti_pack_build(n, nsel, ps ? ps : s->phi, s->phi, 1) : NULL;
    if (!pk || !gp) {
        free(ps);
        lti_pack_free(pk);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "gq_lti_select: out of memory");
    }
    free(s->phisel);
    lti_pack_free(s->pack);
    lti_pack_free(s->gpack);
    s->phisel = ps;
    s->pack = pk;
    s->gpack = gp;
    s->nsel = nsel;
    return GQ_OK;
}

/* One step of every mode group: (q, q') from (x, v) and the load terms g
** (4 Hermite or 2 linear), in the order of the recursion's formula. */
static int lti_run(gq_lti *s, const struct lti_pack *pk, int nsteps, const double *a, const double *da, double *X,
                   double *V, gq_error *err);

int gq_lti_run(gq_lti *s, int nsteps, const double *a, const double *da, double *X, double *V, gq_error *err)
{
    return lti_run(s, s ? s->pack : NULL, nsteps, a, da, X, V, err);
}

int gq_lti_run_grouped(gq_lti *s, int nsteps, const double *a, const double *da, double *X, double *V, gq_error *err)
{
    return lti_run(s, s ? s->gpack : NULL, nsteps, a, da, X, V, err);
}

const int *gq_lti_grouped_rows(const gq_lti *s) { return s->gpack->row; }

GQ_HOT
static int lti_run(gq_lti *s, const struct lti_pack *pk, int nsteps, const double *a, const double *da, double *X,
                   double *V, gq_error *err)
{
    if (!s || nsteps < 0 || !a || !X)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_lti_run: bad arguments");
    if (!(s->h_s > 0.0))
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_lti_run: step not planned");
    const int np = s->npad, ng = np / LTI_G;
    const double h = s->h_s;
    const lti_v8 *restrict cf = (const lti_v8 *)__builtin_assume_aligned(s->coef, 64);
    for (int k0 = 0; k0 < nsteps; k0 += s->chunk) {
        int nc = nsteps - k0 < s->chunk ? nsteps - k0 : s->chunk;
        for (int kk = 0; kk < nc; kk++) {
            int k = k0 + kk;
            /* the previous state: the chunk's previous row, or (q, q') */
            const lti_v8 *restrict xp = (const lti_v8 *)__builtin_assume_aligned(kk ? s->Qb + (size_t)(kk - 1) * np : s->q, 64);
            const lti_v8 *restrict vp = (const lti_v8 *)__builtin_assume_aligned(kk ? s->Qdb + (size_t)(kk - 1) * np : s->qd, 64);
            lti_v8 *restrict xo = (lti_v8 *)__builtin_assume_aligned(s->Qb + (size_t)kk * np, 64);
            lti_v8 *restrict vo = (lti_v8 *)__builtin_assume_aligned(s->Qdb + (size_t)kk * np, 64);
            if (da) {
                const double g0 = a[k], g1 = h * da[k], g2 = a[k + 1], g3 = h * da[k + 1];
                for (int j = 0; j < ng; j++) {
                    const lti_v8 *c = cf + (size_t)j * C_N, x = xp[j], v = vp[j];
                    xo[j] = c[C_E11] * x + c[C_E12] * v + c[C_WQ0] * g0 + c[C_WQ1] * g1 + c[C_WQ2] * g2 + c[C_WQ3] * g3;
                    vo[j] = c[C_E21] * x + c[C_E22] * v + c[C_WV0] * g0 + c[C_WV1] * g1 + c[C_WV2] * g2 + c[C_WV3] * g3;
                }
            } else {
                const double g0 = a[k], g1 = a[k + 1];
                for (int j = 0; j < ng; j++) {
                    const lti_v8 *c = cf + (size_t)j * C_N, x = xp[j], v = vp[j];
                    xo[j] = c[C_E11] * x + c[C_E12] * v + c[C_LQ0] * g0 + c[C_LQ1] * g1;
                    vo[j] = c[C_E21] * x + c[C_E22] * v + c[C_LV0] * g0 + c[C_LV1] * g1;
                }
            }
        }
        memcpy(s->q, s->Qb + (size_t)(nc - 1) * np, (size_t)np * sizeof(double));
        memcpy(s->qd, s->Qdb + (size_t)(nc - 1) * np, (size_t)np * sizeof(double));
        const int ns = s->nsel;
        lti_product(pk, nc, s->Qb, np, X + (size_t)k0 * ns);
        if (V) lti_product(pk, nc, s->Qdb, np, V + (size_t)k0 * ns);
    }
    return GQ_OK;
}
