/*
** loadshare_cert.h -- private to the dynamic load-sharing analysis: a
** rigorous lower bound of the dynamic load-sharing coefficients over every
** phase of the error sources and a torque interval, by a certificate (a
** weighted average of affine minorants; loadshare_cert.c).
*/
#ifndef GQ_LOADSHARE_CERT_H
#define GQ_LOADSHARE_CERT_H

#include <complex.h>

/* The affine data of one stage's mesh cycles. Entry x = (kind * np + i) *
** ncyc + cy (kind 0 sun meshes, 1 ring meshes; planet i; cycle cy). With the
** sources' unit phasors z and the scale s in [s[0], s[1]], the cycle peak pk
** of the entry's mesh force satisfies, for every z,
**     la[x] + s lx[x] + s Re sum_g C[x nsrc + g] z_g  <=  pk
**         <=  U_x(s) + s Re sum_g C[x nsrc + g] z_g,
** with U_x(s) convex in s and ua[2 x + e] = U_x(s[e]); ok[x] = 1 where the
** force has a positive lower bound for every phase and every s of the range
** (contact holds). */
typedef struct gq_ls_cert {
    int np, ncyc, nsrc;
    double s[2];
    double *la, *lx, *ua;
    double complex *C;
    unsigned char *ok;
} gq_ls_cert;

/* Search statistics of one bound. */
typedef struct gq_ls_cert_stats {
    int n_pieces;       /* admissible affine pieces (cycles x planets x 2 sides) */
    int n_used;         /* pieces the search weighed */
    int n_iter;         /* Frank-Wolfe iterations */
} gq_ls_cert_stats;

int gq_ls_cert_alloc(gq_ls_cert *c, int np, int ncyc, int nsrc, double s_lo, double s_hi);
void gq_ls_cert_free(gq_ls_cert *c);

/* Fill entry x from the n samples of its cycle that can hold the cycle's
** peak for some phase and scale of the range (at least every sample whose
** force upper bound reaches the largest lower bound of the cycle): FT[a] the
** torque part, Fx[a] the part of the errors without a free phase (per unit
** s), Cs[a nsrc + g] the complex coefficient of source g (per unit s). The
** reference sample is the no-error peak (largest FT). */
void gq_ls_cert_set(gq_ls_cert *c, int x, int n, const double *FT, const double *Fx, const double complex *Cs);

/* The largest L the search certifies: Pi >= L for every phase and every s of
** the range, Pi the maximum over the cycles of |b_i - 1| + 1 of the planets
** i of the given kinds (kind_mask bit 0 sun, bit 1 ring meshes) and the given
** planet (-1: every planet), i.e. the per-planet coefficient or the stage's
** maximum. L_hint: a value the search aims at (e.g. the lowest value
** reached); L_cap: above every possible L (e.g. the outer upper bound).
** Returns 1 when no piece is admissible (no bound above the trivial one). */
double gq_ls_cert_bound(const gq_ls_cert *c, int kind_mask, int planet, double L_hint, double L_cap,
                        gq_ls_cert_stats *st);

/* The certificate value (*) of the file's header for given weights w over
** the admissible pieces in the order of gq_ls_cert_pieces at level L: the
** smaller over the two ends of the s range. Exposed for tests. */
int gq_ls_cert_pieces(const gq_ls_cert *c, int kind_mask, int planet, int *piece, int cap);
double gq_ls_cert_value(const gq_ls_cert *c, const int *piece, const double *w, int n, double L);

#endif
