/*
** loadshare_box.h -- private to the static load-sharing analysis: the term
** kernel of the phase bound's box evaluation (loadshare_static.c,
** gq_ls_static_phase_bound), exposed for its unit test.
*/
#ifndef GQ_LOADSHARE_BOX_H
#define GQ_LOADSHARE_BOX_H

#include <complex.h>

#include "gq_loadshare.h"

/* The terms q < pn of a box: candidate pc[q] = i npos + p (planet i,
** position p; pc ascending). With the fixed part F[i npos + p], the class
** phasors Er + i Ei (nk x npos), the box centre's class sums br, bi
** (planet x class) and the sources' terms u (source x planet, of class
** kof[a], half-width h[a]):
**     w[q]    = scale (F + sum_k br[i][k] Er[k][p] - bi[i][k] Ei[k][p])
**     rise[q] = min(sum_a |Im u_ai Er[kof a][p] + Re u_ai Ei[kof a][p]| h_a + d2[i], dsum[i])
** each sum in the order of its index, as a plain loop over q computes it:
** the kernel gathers the class phasors of a chunk of one planet's terms once
** (a source's class is shared by the planets' sources) and runs its loops
** over the classes and sources outside and over the chunk's terms inside, on
** contiguous arrays, so that they vectorise without changing a bit. */
void gq_ls_box_terms(int npos, int nk, int na, const int *kof, const double *F, const double *Er,
                     const double *Ei, double scale, const double (*br)[GQ_ERR_MAX_CLASS],
                     const double (*bi)[GQ_ERR_MAX_CLASS], const double complex (*u)[GQ_MAX_PLANETS],
                     const double *h, const double *d2, const double *dsum, const int *pc, int pn, double *w,
                     double *rise);

#endif
