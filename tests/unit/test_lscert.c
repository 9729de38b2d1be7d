/*
** test_lscert.c -- the rigorous lower bound of the dynamic load-sharing
** coefficients (src/analyses/loadshare_cert.c) on small synthetic stages
** whose coefficients are evaluated exactly (eq. 34-37 straight from the
** affine forces), independent of the dynamics and of the flagship:
**   - no errors: the bound is the exact value (per planet and the maximum);
**   - errors small against the parametric part: the bound lies below the
**     minimum over a dense phase grid, random phases and scales of the
**     range (including its middle), above the per-cycle triangle-inequality
**     bound and close to the grid minimum;
**   - larger errors (a quarter of the parametric bump at the largest
**     scale): still below every sample, and above 1 (not trivial);
**   - any weights: a nonnegative certificate value at L means every
**     evaluated input has Pi >= L (the inequality (*) itself);
**   - a cycle that may lose contact contributes no piece.
*/
#include <check.h>
#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gq_core.h"
#include "../../src/analyses/loadshare_cert.h"

/* A synthetic stage: np planets, ncyc cycles of ns samples, nsrc sources.
** The torque force has a parametric bump per cycle whose height differs
** between planets with a period of 7 cycles; source g acts with amplitude
** eps on every planet, its phasor turning by rate_g per cycle and slowly
** inside the cycle, plus a fixed (phase-less) part of amplitude eps / 4. */
#define NP 3
#define NCYC 42
#define NS 12
#define NSRC 3

typedef struct syn {
    double FT[2][NP][NCYC][NS], Fx[2][NP][NCYC][NS];
    double complex C[2][NP][NCYC][NS][NSRC];
    int nsrc;
} syn;

static void syn_make(syn *y, double eps, int nsrc)
{
    static const double rate[NSRC] = {0.9, 2.3, 0.37};
    y->nsrc = nsrc;
    for (int k = 0; k < 2; k++)
        for (int i = 0; i < NP; i++)
            for (int cy = 0; cy < NCYC; cy++)
                for (int p = 0; p < NS; p++) {
                    double x = (p + 0.5) / NS, ph = 2 * GQ_PI * (cy % 7) / 7.0 + 2 * GQ_PI * i / NP;
                    y->FT[k][i][cy][p] = 100.0 + (8.0 + 3.0 * cos(ph) + k) * sin(GQ_PI * x) +
                                         1.5 * cos(2 * GQ_PI * x + i);
                    y->Fx[k][i][cy][p] = 0.25 * eps * cos(0.7 * cy + i + 3 * x);
                    for (int g = 0; g < NSRC; g++)
                        y->C[k][i][cy][p][g] =
                            g < nsrc ? eps * (1.0 + 0.3 * g + 0.2 * i) *
                                           cexp(I * (rate[g] * cy + 0.4 * x + 2 * GQ_PI * i * (g + 1) / NP + k))
                                     : 0;
                }
}

static void syn_cert(const syn *y, double s_lo, double s_hi, gq_ls_cert *c)
{
    ck_assert_int_eq(gq_ls_cert_alloc(c, NP, NCYC, y->nsrc, s_lo, s_hi), GQ_OK);
    double complex Cs[NS * NSRC];
    for (int k = 0; k < 2; k++)
        for (int i = 0; i < NP; i++)
            for (int cy = 0; cy < NCYC; cy++) {
                for (int p = 0; p < NS; p++)
                    for (int g = 0; g < y->nsrc; g++) Cs[p * y->nsrc + g] = y->C[k][i][cy][p][g];
                gq_ls_cert_set(c, (k * NP + i) * NCYC + cy, NS, y->FT[k][i][cy], y->Fx[k][i][cy], Cs);
            }
}

/* The exact coefficients at phases phi and scale s: pi[k][i] (eq. 34-37). */
static void syn_pi(const syn *y, const double *phi, double s, double pi[2][NP])
{
    double complex z[NSRC];
    for (int g = 0; g < y->nsrc; g++) z[g] = cexp(I * phi[g]);
    for (int k = 0; k < 2; k++) {
        for (int i = 0; i < NP; i++) pi[k][i] = 1;
        for (int cy = 0; cy < NCYC; cy++) {
            double pk[NP], sum = 0;
            for (int i = 0; i < NP; i++) {
                pk[i] = -INFINITY;
                for (int p = 0; p < NS; p++) {
                    double f = y->FT[k][i][cy][p] + s * y->Fx[k][i][cy][p];
                    for (int g = 0; g < y->nsrc; g++) f += s * creal(y->C[k][i][cy][p][g] * z[g]);
                    if (f > pk[i]) pk[i] = f;
                }
                sum += pk[i];
            }
            for (int i = 0; i < NP; i++) pi[k][i] = fmax(pi[k][i], fabs(NP * pk[i] / sum - 1) + 1);
        }
    }
}

/* the quantity: kind k, planet i (-1 the maximum over the planets) */
static double q_of(double pi[2][NP], int k, int i)
{
    if (i >= 0) return pi[k][i];
    double m = 1;
    for (int a = 0; a < NP; a++) m = fmax(m, pi[k][a]);
    return m;
}

/* The minimum over a phase grid (every source, n points each) and random
** phases, at both ends and the middle of the scale range. */
static double syn_min(const syn *y, int k, int i, double s_lo, double s_hi, int n, int nrand)
{
    double mn = INFINITY, pi[2][NP], phi[NSRC] = {0};
    const double sv[3] = {s_lo, 0.5 * (s_lo + s_hi), s_hi};
    long tot = 1;
    for (int g = 0; g < y->nsrc; g++) tot *= n;
    for (int e = 0; e < 3; e++) {
        for (long t = 0; t < tot; t++) {
            long r = t;
            for (int g = 0; g < y->nsrc; g++) { phi[g] = 2 * GQ_PI * (r % n) / n; r /= n; }
            syn_pi(y, phi, sv[e], pi);
            mn = fmin(mn, q_of(pi, k, i));
        }
        unsigned long long x = 0x2545F4914F6CDD1Dull + (unsigned long long)e;
        for (int t = 0; t < nrand; t++) {
            for (int g = 0; g < y->nsrc; g++) {
                x ^= x << 13; x ^= x >> 7; x ^= x << 17;
                phi[g] = 2 * GQ_PI * (double)(x >> 11) / 9007199254740992.0;
            }
            syn_pi(y, phi, sv[e], pi);
            mn = fmin(mn, q_of(pi, k, i));
        }
    }
    return mn;
}

/* The per-cycle triangle-inequality lower bound (the bound this certificate
** replaces): every phase must leave at least this deviation in some cycle. */
static double syn_triangle(const syn *y, int k, int i, double s)
{
    double best = 1;
    for (int cy = 0; cy < NCYC; cy++) {
        double U[NP], L[NP], su = 0, sl = 0;
        for (int j = 0; j < NP; j++) {
            U[j] = L[j] = -INFINITY;
            for (int p = 0; p < NS; p++) {
                double r = 0;
                for (int g = 0; g < y->nsrc; g++) r += cabs(y->C[k][j][cy][p][g]);
                double c = y->FT[k][j][cy][p] + s * y->Fx[k][j][cy][p];
                U[j] = fmax(U[j], c + s * r);
                L[j] = fmax(L[j], c - s * r);
            }
            su += U[j];
            sl += L[j];
        }
        double bh = NP * U[i] / (U[i] + sl - L[i]), bl = NP * L[i] / (L[i] + su - U[i]);
        double dev = bl > 1 ? bl - 1 : bh < 1 ? 1 - bh : 0;
        best = fmax(best, 1 + dev);
    }
    return best;
}

START_TEST(test_no_errors_exact)
{
    syn *y = calloc(1, sizeof *y);
    syn_make(y, 0.0, 0);
    gq_ls_cert c;
    syn_cert(y, 0.5, 4.0, &c);
    double pi[2][NP];
    syn_pi(y, NULL, 1.0, pi);
    for (int k = 0; k < 2; k++)
        for (int i = -1; i < NP; i++) {
            double ex = q_of(pi, k, i);
            ck_assert_msg(ex > 1.01, "the synthetic stage must share unequally (%g)", ex);
            double L = gq_ls_cert_bound(&c, 1 << k, i, ex, 1.5, NULL);
            ck_assert_msg(fabs(L - ex) < 1e-9, "kind %d planet %d: bound %.12g, exact %.12g", k, i, L, ex);
        }
    gq_ls_cert_free(&c);
    free(y);
}
END_TEST

START_TEST(test_small_errors_tight_and_valid)
{
    syn *y = calloc(1, sizeof *y);
    syn_make(y, 0.15, 2);
    const double s_lo = 0.5, s_hi = 3.0;
    gq_ls_cert c;
    syn_cert(y, s_lo, s_hi, &c);
    double pi0[2][NP];
    syn_make(y, 0.15, 0);   /* the no-error value, for scale */
    syn_pi(y, NULL, 1.0, pi0);
    syn_make(y, 0.15, 2);
    for (int k = 0; k < 2; k++)
        for (int i = -1; i < NP; i++) {
            double mn = syn_min(y, k, i, s_lo, s_hi, 48, 300);
            double L = gq_ls_cert_bound(&c, 1 << k, i, mn, 1.5, NULL);
            ck_assert_msg(L <= mn, "kind %d planet %d: bound %.9g above an evaluated %.9g", k, i, L, mn);
            double tri = i >= 0 ? syn_triangle(y, k, i, s_hi) : 1.0;
            ck_assert_msg(L > tri, "kind %d planet %d: bound %.9g not above the triangle bound %.9g", k, i, L, tri);
            /* close: within a fifth of the no-error excess */
            ck_assert_msg(mn - L < 0.2 * (q_of(pi0, k, i) - 1), "kind %d planet %d: bound %.9g, grid min %.9g",
                          k, i, L, mn);
        }
    gq_ls_cert_free(&c);
    free(y);
}
END_TEST

START_TEST(test_large_errors_valid)
{
    syn *y = calloc(1, sizeof *y);
    syn_make(y, 0.4, 3);
    const double s_lo = 1.0, s_hi = 4.0;
    gq_ls_cert c;
    syn_cert(y, s_lo, s_hi, &c);
    for (int k = 0; k < 2; k++)
        for (int i = -1; i < NP; i++) {
            double mn = syn_min(y, k, i, s_lo, s_hi, 12, 400);
            double L = gq_ls_cert_bound(&c, 1 << k, i, mn, 2.0, NULL);
            ck_assert_msg(L > 1 && L <= mn, "kind %d planet %d: bound %.9g, evaluated min %.9g", k, i, L, mn);
        }
    gq_ls_cert_free(&c);
    free(y);
}
END_TEST

/* (*) for arbitrary weights: wherever the value at L is >= 0, every
** evaluated input has Pi >= L. */
START_TEST(test_any_weights)
{
    syn *y = calloc(1, sizeof *y);
    syn_make(y, 0.4, 2);
    const double s_lo = 0.5, s_hi = 2.0;
    gq_ls_cert c;
    syn_cert(y, s_lo, s_hi, &c);
    int n = gq_ls_cert_pieces(&c, 1, 1, NULL, 0);
    ck_assert_int_eq(n, 2 * NCYC);
    int *pc = calloc((size_t)n, sizeof(int));
    double *w = calloc((size_t)n, sizeof(double));
    gq_ls_cert_pieces(&c, 1, 1, pc, n);
    double mn = syn_min(y, 0, 1, s_lo, s_hi, 24, 200);
    unsigned long long x = 88172645463325252ull;
    int nonneg = 0;
    for (int t = 0; t < 400; t++) {
        for (int a = 0; a < n; a++) {
            x ^= x << 13; x ^= x >> 7; x ^= x << 17;
            double u = (double)(x >> 11) / 9007199254740992.0;
            w[a] = u < 0.8 ? 0 : u;   /* sparse random weights */
        }
        for (double L = 1.0; L < 1.2; L += 0.01) {
            double v = gq_ls_cert_value(&c, pc, w, n, L);
            if (v >= 0) {
                nonneg++;
                ck_assert_msg(mn >= L, "weights certify %.3f but an evaluated input has %.9g", L, mn);
            }
        }
    }
    ck_assert_msg(nonneg > 0, "no random weight certifies anything: the test would not test");
    free(pc);
    free(w);
    gq_ls_cert_free(&c);
    free(y);
}
END_TEST

/* A cycle whose force may vanish for some phase gives no piece: with
** errors larger than the forces every cycle is excluded and the bound is 1. */
START_TEST(test_contact_loss_no_piece)
{
    syn *y = calloc(1, sizeof *y);
    syn_make(y, 60.0, 2);
    gq_ls_cert c;
    syn_cert(y, 1.0, 2.0, &c);
    ck_assert_int_eq(gq_ls_cert_pieces(&c, 3, -1, NULL, 0), 0);
    ck_assert(gq_ls_cert_bound(&c, 3, -1, 1.2, 1.5, NULL) == 1.0);
    gq_ls_cert_free(&c);
    free(y);
}
END_TEST

Suite *suite_lscert(void)
{
    Suite *s = suite_create("lscert");
    TCase *tc = tcase_create("certificate");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, test_no_errors_exact);
    tcase_add_test(tc, test_small_errors_tight_and_valid);
    tcase_add_test(tc, test_large_errors_valid);
    tcase_add_test(tc, test_any_weights);
    tcase_add_test(tc, test_contact_loss_no_piece);
    suite_add_tcase(s, tc);
    return s;
}
