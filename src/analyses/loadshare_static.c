/*
** loadshare_static.c -- static planet load sharing with manufacturing errors
** (analysis A6; Xiao et al. 2018 sec. VI.A, eq. 24-31).
**
** The quasi-static equilibrium K q = F + sum_n k_n b_n Delta_n (K = K_b of the
** load-sharing model + K_g at the mean mesh stiffness; eq. 26-28 with the
** errors as mesh-line displacement excitation) is factored once (Cholesky);
** the mesh loads are then W = W0 + S Delta with the influence matrix S. Each
** stage is swept over its carrier positions (by default one full hunting
** period of its errors), with every error evaluated at the physical instant
** of the position; Omega_i = N W_spi r_s / T_s (eq. 31 with 3 -> N).
** Also the supports of the load-sharing model shared with the dynamic
** analysis (gq_ls_support_matrix) and the worst-phase bound the Monte Carlo
** uses. Numerical uncertainty of s_J_max (loadshare_static.u_num.sJ_max):
** the position sweep by step halving and the solve's round-off. Pure: no I/O.
*/
#include <lapacke.h>
#include <nlopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_analysis.h"
#include "gq_loadshare.h"
#include "loadshare_box.h"

/* The loops that carry the phase searches' cost (the phase interval's
** evaluation, the phase bound's box terms), built for AVX2/AVX-512 as well where the
** compiler can dispatch at load time (GCC's target_clones; ISO C: no
** contraction into FMA, so every clone gives the same bits). */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
#define GQ_HOT_ST __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"), optimize("O3")))
#else
#define GQ_HOT_ST
#endif

/* ------------------------------------------------------------- supports */

/* Member whose lateral bearing spring sp is (GQ_MEMBER_*), -1 when sp is not
** a central lateral bearing. */
static int central_member(const gq_model *m, const gq_spring *sp)
{
    if (sp->family != GQ_SPRING_CENTRAL_BEARING || sp->nnz < 1) return -1;
    return m->coord_member[sp->idx[0]];
}

/* 1 when the load-sharing model keeps spring sp of the model's K_b. */
static int keep_spring(const gq_model *m, const gq_spring *sp, const gq_ls_supports *sup)
{
    int j = sp->stage;
    int mem = central_member(m, sp);
    if (sup && sup->reading == GQ_LS_SUPPORTS_FLOATING && mem >= 0 &&
        (sup->floating & GQ_LS_FLOAT_BIT(j, mem)))
        return 0;                             /* a floating member */
    if (sp->nnz != 1) return 1;               /* planet bearings, coupling */
    int q = sp->idx[0];
    int is = gq_model_idx_sun(m, j), ic = gq_model_idx_carrier(m, j);
    if (q == is + 2) return 0;                /* k_su: the input torque must pass the meshes */
    if (q == ic + 2 && j < m->n_stages - 1) return 0; /* k_cu of an intermediate carrier */
    if (m->coord_member[q] == GQ_MEMBER_PLANET && m->coord_dir[q] == 2) return 0; /* k_pu */
    if (sup && sup->float_sun && (q == is || q == is + 1)) return 0;
    return 1;
}

/* 1 when spring sp is a lateral bearing (central member or planet pin, not
** the planets' torsional k_pu): the springs the RIGID reading stiffens. */
static int lateral_bearing(const gq_model *m, const gq_spring *sp)
{
    if (sp->family == GQ_SPRING_CENTRAL_BEARING) return 1;
    if (sp->family != GQ_SPRING_PLANET_BEARING) return 0;
    for (int a = 0; a < sp->nnz; a++)
        if (m->coord_member[sp->idx[a]] == GQ_MEMBER_PLANET && m->coord_dir[sp->idx[a]] == 2)
            return 0;
    return 1;
}

/* 1 when reading sup is the case's static one (its gq_ls_static is the analysis' own). */
static int st_is_case_reading(const gq_ls_static_cfg *cfg, const gq_ls_supports *sup)
{
    return sup->reading == cfg->supports.reading && sup->floating == cfg->supports.floating;
}

static const char *const MEMBER_WORD[4] = {"sun", "planet", "ring", "carrier"};

int gq_ls_supports_parse(gq_ini *ini, const gq_case *c, const char *section,
                         const char *prefix, gq_ls_supports *sup, gq_error *err)
{
    static const char *const readings[] = {"model", "rigid", "floating", NULL};
    char key[64], fkey[64];
    snprintf(key, sizeof key, "%ssupports", prefix);
    snprintf(fkey, sizeof fkey, "%sfloating", prefix);
    int rc = gq_ini_get_choice(ini, section, key, 0, readings, GQ_LS_SUPPORTS_MODEL,
                               &sup->reading, err);
    if (rc) return rc;
    sup->floating = 0;
    const char *list = NULL;
    if ((rc = gq_ini_get_str(ini, section, fkey, 0, NULL, &list, err))) return rc;
    const gq_ini_entry *en = gq_ini_find(ini, section, fkey);
    char full[160];
    snprintf(full, sizeof full, "%s.%s", section, fkey);
    if (list && sup->reading != GQ_LS_SUPPORTS_FLOATING)
        return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0, full,
                            "%s is read only with %s = floating", fkey, key);
    if (sup->reading != GQ_LS_SUPPORTS_FLOATING) return GQ_OK;
    if (!list) {  /* default: every sun floats */
        for (int j = 0; j < c->n_stages; j++) sup->floating |= GQ_LS_FLOAT_BIT(j, GQ_MEMBER_SUN);
        return GQ_OK;
    }
    const char *p = list;
    while (*p) {
        while (*p == ' ' || *p == '\t' || *p == ',') p++;
        if (!*p) break;
        const char *q = p;
        while (*q && *q != ',' && *q != ' ' && *q != '\t') q++;
        int j = 0, mem = -1, len = (int)(q - p);
        char word[32] = "";
        if (len < (int)sizeof word && sscanf(p, "s%d_", &j) == 1 && j >= 1 && j <= c->n_stages) {
            const char *u = memchr(p, '_', (size_t)len);
            if (u) {
                snprintf(word, sizeof word, "%.*s", (int)(q - u - 1), u + 1);
                for (int a = 0; a < 4; a++)
                    if (a != GQ_MEMBER_PLANET && strcmp(word, MEMBER_WORD[a]) == 0) mem = a;
            }
        }
        if (mem < 0)
            return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0, full,
                                "bad floating member '%.*s': expected sJ_sun, sJ_ring or "
                                "sJ_carrier with J = 1..%d", len, p, c->n_stages);
        sup->floating |= GQ_LS_FLOAT_BIT(j - 1, mem);
        p = q;
    }
    if (!sup->floating)
        return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0, full,
                            "no floating member given");
    return GQ_OK;
}

void gq_ls_supports_name(const gq_ls_supports *sup, int n_stages, char *buf, size_t n)
{
    if (!sup || sup->reading == GQ_LS_SUPPORTS_MODEL) { snprintf(buf, n, "model"); return; }
    if (sup->reading == GQ_LS_SUPPORTS_RIGID) { snprintf(buf, n, "rigid"); return; }
    if (sup->reading == GQ_LS_SUPPORTS_ISOTROPIC) {
        char who[40] = "";
        for (int a = 0; a < 4; a++)
            if (sup->aniso_members & GQ_LS_ANISO_BIT(a)) {
                size_t l = strlen(who);
                snprintf(who + l, sizeof who - l, "%s%s", l ? "+" : "", MEMBER_WORD[a]);
            }
        if (sup->anisotropy == 0) snprintf(buf, n, "%s%sisotropic", who, who[0] ? " " : "");
        else snprintf(buf, n, "%s%sanisotropy %.3g %%", who, who[0] ? " " : "", 100.0 * sup->anisotropy);
        return;
    }
    snprintf(buf, n, "floating (");
    int first = 1;
    for (int j = 0; j < n_stages; j++)
        for (int a = 0; a < 4; a++)
            if (sup->floating & GQ_LS_FLOAT_BIT(j, a)) {
                size_t l = strlen(buf);
                snprintf(buf + l, n - l, "%ss%d_%s", first ? "" : ", ", j + 1, MEMBER_WORD[a]);
                first = 0;
            }
    size_t l = strlen(buf);
    snprintf(buf + l, n - l, ")");
}

/* Effective mass of a spring or mesh b with a diagonal M: 1 / sum b_a^2 / M_aa. */
static double m_eff(const gq_model *m, int nnz, const int *idx, const double *coef)
{
    double s = 0;
    int n = m->ndof;
    for (int a = 0; a < nnz; a++) {
        double mm = m->M[idx[a] + (size_t)idx[a] * n];
        if (mm > 0) s += coef[a] * coef[a] / mm;
    }
    return s > 0 ? 1.0 / s : 0.0;
}

double gq_ls_mesh_damping(const gq_model *m, int n, double zeta)
{
    const gq_mesh *ms = &m->mesh[n];
    double me = m_eff(m, ms->nnz, ms->idx, ms->coef);
    return 2.0 * zeta * sqrt(ms->k_mean_N_per_m * me);  /* N s/m */
}

void gq_ls_support_matrix(const gq_case *c, const gq_model *m, const gq_ls_supports *sup,
                          double *Kb, double *hold_N_per_m)
{
    gq_ls_support_matrices(c, m, sup, 0.0, Kb, NULL, hold_N_per_m);
}

/* ISOTROPIC reading: the stiffness of a central member's lateral bearing
** spring sp (one coordinate, x or y) is kbar + a (k - kbar), kbar the
** arithmetic mean of the member's x and y bearing springs (an absent partner
** counts as 0) and a the fraction of the half-difference kept (0: isotropic).
** Other springs: their own. */
static double isotropic_k(const gq_model *m, const gq_spring *sp, double a, unsigned members)
{
    if (sp->family != GQ_SPRING_CENTRAL_BEARING || sp->nnz != 1) return sp->k_N_per_m;
    int q = sp->idx[0], dir = m->coord_dir[q];
    if (dir != 0 && dir != 1) return sp->k_N_per_m;
    if (members && !(members & GQ_LS_ANISO_BIT(m->coord_member[q]))) return sp->k_N_per_m;
    int partner = dir == 0 ? q + 1 : q - 1;
    double other = 0;
    for (int a = 0; a < m->n_spring; a++) {
        const gq_spring *o = &m->spring[a];
        if (o->family == GQ_SPRING_CENTRAL_BEARING && o->nnz == 1 && o->idx[0] == partner)
            other += o->k_N_per_m * o->coef[0] * o->coef[0];
    }
    double kme = sp->k_N_per_m * sp->coef[0] * sp->coef[0], kbar = 0.5 * (kme + other);
    return (kbar + a * (kme - kbar)) / (sp->coef[0] * sp->coef[0]);
}

void gq_ls_support_matrices(const gq_case *c, const gq_model *m, const gq_ls_supports *sup,
                            double zeta, double *Kb, double *Cb, double *hold_N_per_m)
{
    int n = m->ndof;
    size_t nn = (size_t)n * n;
    memset(Kb, 0, nn * sizeof *Kb);
    if (Cb) memset(Cb, 0, nn * sizeof *Cb);
    double kmax = 0;
    for (int a = 0; a < m->n_mesh; a++)
        if (m->mesh[a].k_mean_N_per_m > kmax) kmax = m->mesh[a].k_mean_N_per_m;
    double hold = 1e3 * (kmax > 0 ? kmax : 1e8);
    if (hold_N_per_m) *hold_N_per_m = hold;
    for (int a = 0; a < m->n_spring; a++) {
        const gq_spring *sp = &m->spring[a];
        if (!keep_spring(m, sp, sup)) continue;
        /* RIGID: every lateral bearing at 1e6 x the largest mesh stiffness
        ** (bearing stiffness infinite; the excess is then within ~1e-5 of its
        ** value with the bearings as exact constraints, and K stays well
        ** conditioned for the Cholesky factorisation) */
        double k = sup && sup->reading == GQ_LS_SUPPORTS_RIGID && lateral_bearing(m, sp)
                       ? 1e3 * hold
                   : sup && sup->reading == GQ_LS_SUPPORTS_ISOTROPIC ? isotropic_k(m, sp, sup->anisotropy, sup->aniso_members)
                                                                     : sp->k_N_per_m;
        if (k == 0) continue;
        double cdamp = Cb ? 2.0 * zeta * sqrt(k * m_eff(m, sp->nnz, sp->idx, sp->coef)) : 0;
        for (int p = 0; p < sp->nnz; p++)
            for (int r = 0; r < sp->nnz; r++) {
                size_t at = sp->idx[p] + (size_t)sp->idx[r] * n;
                Kb[at] += k * sp->coef[p] * sp->coef[r];
                if (Cb) Cb[at] += cdamp * sp->coef[p] * sp->coef[r];
            }
    }
    /* holds where the case gives no ring or output-carrier torsional support */
    for (int j = 0; j < m->n_stages; j++) {
        int ir = gq_model_idx_ring(m, j) + 2, ic = gq_model_idx_carrier(m, j) + 2;
        if (!(c->stage[j].k_ru > 0)) Kb[ir + (size_t)ir * n] += hold;
        if (j == m->n_stages - 1 && !(c->stage[j].k_cu > 0)) Kb[ic + (size_t)ic * n] += hold;
    }
}

void gq_ls_support_text(const gq_case *c, const gq_ls_supports *sup, char *buf, size_t n)
{
    int last = c->n_stages - 1;
    char name[160], lateral[320];
    gq_ls_supports_name(sup, c->n_stages, name, sizeof name);
    if (sup && sup->reading == GQ_LS_SUPPORTS_RIGID)
        snprintf(lateral, sizeof lateral, "every lateral bearing rigid (sun, ring, carrier, planet "
                 "pins at 1e6 x the largest mesh stiffness)");
    else if (sup && sup->reading == GQ_LS_SUPPORTS_ISOTROPIC)
        snprintf(lateral, sizeof lateral, "lateral bearings of the %s at kbar +/- "
                 "%.3g x (k_x - k_y) / 2 (kbar = (k_x + k_y) / 2 of the model; 0: isotropic), dashpots "
                 "from those; planet pins%s as in the model",
                 sup->aniso_members == GQ_LS_ANISO_BIT(GQ_MEMBER_SUN) ? "suns"
                 : sup->aniso_members == GQ_LS_ANISO_BIT(GQ_MEMBER_RING) ? "rings"
                 : sup->aniso_members == GQ_LS_ANISO_BIT(GQ_MEMBER_CARRIER) ? "carriers"
                                                                            : "sun, ring and carrier",
                 sup->anisotropy, sup->aniso_members ? " and the other members" : "");
    else if (sup && (sup->float_sun || sup->reading == GQ_LS_SUPPORTS_FLOATING))
        snprintf(lateral, sizeof lateral, "lateral bearings as in the model but none under %s",
                 sup->float_sun ? "the suns (floating suns)" : "the floating members");
    else
        snprintf(lateral, sizeof lateral, "lateral bearings as in the model: sun (k_sx, k_sy), "
                 "ring (k_rx, k_ry), carrier (k_cx, k_cy), planet pins (k_pr, k_pt)");
    snprintf(buf, n,
             "supports: %s. Input torque on the sun of stage 1; torsional supports of suns "
             "(k_su), planets (k_pu) and intermediate carriers (k_cu) removed so the whole "
             "torque passes the meshes; rings held by k_ru%s; output carrier held by %s; %s; "
             "mesh stiffness at its mean%s",
             name, c->stage[0].k_ru > 0 ? "" : " (1e3 x max mesh stiffness where 0)",
             c->stage[last].k_cu > 0 ? "its k_cu" : "a hold of 1e3 x the largest mesh stiffness",
             lateral, sup && sup->centripetal ? "; centripetal stiffness included" : "");
}

/* --------------------------------------------------------- static system */

void gq_ls_static_free(gq_ls_static *s)
{
    if (!s) return;
    free(s->W0_N);
    free(s->S_N_per_m);
    free(s->sign);
    free(s->q0_m);
    free(s->Z);
    free(s);
}

static double bdot(const gq_mesh *ms, const double *q)
{
    double v = 0;
    for (int a = 0; a < ms->nnz; a++) v += ms->coef[a] * q[ms->idx[a]];
    return v;
}

int gq_ls_static_alloc(const gq_case *c, const gq_model *m, const gq_ls_supports *sup,
                       gq_ls_static **out, gq_error *err)
{
    *out = NULL;
    if (!(fabs(c->input_torque_Nm) > 0))
        return gq_error_set(err, GQ_EINPUT, c->model_path, 0, "system.input_torque",
                            "load sharing needs a nonzero input torque");
    int n = m->ndof, nm = m->n_mesh, nr = 1 + nm;
    gq_ls_static *s = gq_calloc(1, sizeof *s);
    double *K = gq_calloc((size_t)n * n, sizeof *K);
    double *R = gq_calloc((size_t)n * nr, sizeof *R);
    if (s) {
        s->W0_N = gq_calloc((size_t)nm, sizeof(double));
        s->S_N_per_m = gq_calloc((size_t)nm * nm, sizeof(double));
        s->sign = gq_calloc((size_t)nm, sizeof(double));
        s->q0_m = gq_calloc((size_t)n, sizeof(double));
        s->Z = gq_calloc((size_t)n * nm, sizeof(double));
    }
    if (!s || !K || !R || !s->W0_N || !s->S_N_per_m || !s->sign || !s->q0_m || !s->Z) {
        gq_ls_static_free(s);
        free(K);
        free(R);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare: out of memory");
    }
    s->ndof = n;
    s->n_mesh = nm;
    s->n_stages = m->n_stages;

    /* K = K_b(load sharing) + K_g(mean) [+ K_w] */
    gq_ls_support_matrix(c, m, sup, K, &s->hold_N_per_m);
    for (int a = 0; a < nm; a++) {
        const gq_mesh *ms = &m->mesh[a];
        double k = ms->k_mean_N_per_m;
        for (int p = 0; p < ms->nnz; p++)
            for (int r = 0; r < ms->nnz; r++)
                K[ms->idx[p] + (size_t)ms->idx[r] * n] += k * ms->coef[p] * ms->coef[r];
    }
    if (sup && sup->centripetal)
        for (size_t a = 0; a < (size_t)n * n; a++) K[a] += m->Kw[a];

    /* right-hand sides: F (T / r_s on u_s of stage 1) and k_m b_m per mesh */
    R[gq_model_idx_sun(m, 0) + 2] = c->input_torque_Nm / c->stage[0].r_s_m;
    for (int a = 0; a < nm; a++) {
        const gq_mesh *ms = &m->mesh[a];
        for (int p = 0; p < ms->nnz; p++)
            R[ms->idx[p] + (size_t)(1 + a) * n] += ms->k_mean_N_per_m * ms->coef[p];
    }
    double *K1 = sup && sup->centripetal ? gq_calloc((size_t)n * n, sizeof *K1) : NULL;
    if (K1) memcpy(K1, K, sizeof(double) * (size_t)n * n);
    lapack_int info = LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', n, K, n);
    if (info == 0) info = LAPACKE_dpotrs(LAPACK_COL_MAJOR, 'L', n, nr, K, n, R, n);
    if (info != 0) {
        /* Diagnosis: with the centripetal term, does K factor without it? The
        ** planets' tangential coordinates take part in the near-rigid torsional
        ** mode (eta_i = u_c), so -omega_c^2 m_p on them lowers that mode by
        ** about N m_p omega_c^2 eta^2; when the output hold (k_cu) is softer,
        ** K + K_w is indefinite. The linearised K_Omega lacks the geometric
        ** stiffness of the centrifugal preload that cancels this for a rigid
        ** rotation (a rigid rotation costs no centrifugal energy). */
        int without = 0;
        if (K1) {
            for (size_t a = 0; a < (size_t)n * n; a++) K1[a] -= m->Kw[a];
            without = LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', n, K1, n) == 0;
        }
        free(K1);
        gq_ls_static_free(s);
        free(K);
        free(R);
        if (without)
            return gq_error_set(err, GQ_ENUMERIC, c->model_path, 0, NULL,
                                "loadshare: the static stiffness K_b + K_g is positive definite "
                                "but K_b + K_g + omega_c^2 K_Omega is not (LAPACK dpotrf info %d, "
                                "coordinate %s): the centripetal softening of the planets' "
                                "tangential motion exceeds the output hold of the near-rigid "
                                "torsional mode (a small output k_cu)",
                                (int)info, info > 0 && info <= n ? m->coord[info - 1] : "?");
        return gq_error_set(err, GQ_ENUMERIC, c->model_path, 0, NULL,
                            "loadshare: the static stiffness is not positive definite "
                            "(LAPACK dpotrf info %d, coordinate %s): a member has no support",
                            (int)info, info > 0 && info <= n ? m->coord[info - 1] : "?");
    }
    free(K1);
    memcpy(s->q0_m, R, sizeof(double) * (size_t)n);
    memcpy(s->Z, R + n, sizeof(double) * (size_t)n * nm);

    /* W0 and S (eq. 27-28): W_n = k_n (b_n . q - Delta_n), signed to be positive */
    for (int a = 0; a < nm; a++) {
        const gq_mesh *ms = &m->mesh[a];
        double w = ms->k_mean_N_per_m * bdot(ms, s->q0_m);
        s->sign[a] = w < 0 ? -1.0 : 1.0;
        s->W0_N[a] = s->sign[a] * w;
        for (int b = 0; b < nm; b++)
            s->S_N_per_m[(size_t)a * nm + b] =
                s->sign[a] * ms->k_mean_N_per_m * (bdot(ms, s->Z + (size_t)b * n) - (a == b));
    }

    /* torque on each sun: T on stage 1; the coupling spring's torque on the next */
    s->torque_sun_Nm[0] = fabs(c->input_torque_Nm);
    for (int j = 0; j + 1 < m->n_stages; j++) {
        double th_c = s->q0_m[gq_model_idx_carrier(m, j) + 2] / c->stage[j].r_c_m;
        double th_s = s->q0_m[gq_model_idx_sun(m, j + 1) + 2] / c->stage[j + 1].r_s_m;
        double tq = c->k_couple_Nm_per_rad[j] * (th_c - th_s);
        s->torque_sun_Nm[j + 1] = (c->input_torque_Nm < 0 ? -tq : tq);
    }
    free(K);
    free(R);
    *out = s;
    return GQ_OK;
}

void gq_ls_static_loads(const gq_ls_static *s, const double *delta_m, double *W_N)
{
    int nm = s->n_mesh;
    for (int a = 0; a < nm; a++) {
        double w = s->W0_N[a];
        const double *row = s->S_N_per_m + (size_t)a * nm;
        for (int b = 0; b < nm; b++) w += row[b] * delta_m[b];
        W_N[a] = w;
    }
}

void gq_ls_static_q(const gq_ls_static *s, const double *delta_m, double *q_m)
{
    int n = s->ndof, nm = s->n_mesh;
    memcpy(q_m, s->q0_m, sizeof(double) * (size_t)n);
    for (int b = 0; b < nm; b++)
        for (int r = 0; r < n; r++) q_m[r] += s->Z[r + (size_t)b * n] * delta_m[b];
}

/* Index of the first mesh of stage j (sun meshes 0..N-1, then ring meshes). */
static int first_mesh(const gq_model *m, int j)
{
    int a = 0;
    for (int q = 0; q < j; q++) a += 2 * m->n_planets[q];
    return a;
}

void gq_ls_static_omega(const gq_model *m, const gq_case *c, int j, const double *W_N,
                        double *omega)
{
    int np = m->n_planets[j], a0 = first_mesh(m, j);
    double sum = 0;
    for (int i = 0; i < np; i++) sum += W_N[a0 + i];
    (void)c;
    for (int i = 0; i < np; i++) omega[i] = sum != 0 ? np * W_N[a0 + i] / sum : NAN;
}

/* Omega against the torque T_s of the stage (eq. 31 literally). */
static void omega_eq31(const gq_model *m, const gq_case *c, const gq_ls_static *s, int j,
                       const double *W_N, double *omega)
{
    int np = m->n_planets[j], a0 = first_mesh(m, j);
    double rs = c->stage[j].r_s_m, ts = s->torque_sun_Nm[j];
    for (int i = 0; i < np; i++) omega[i] = np * W_N[a0 + i] * rs / ts;
}

int gq_ls_static_sweep(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                       const gq_kinematics *k, const gq_ls_static_cfg *cfg, int j,
                       gq_ls_static_stage *st, gq_error *err)
{
    memset(st, 0, sizeof *st);
    int np = m->n_planets[j], nm = m->n_mesh, a0 = first_mesh(m, j);
    int ncls = GQ_ERR_NCLASS(m->n_stages);
    st->n_planets = np;
    double revs = cfg->revs > 0 ? cfg->revs : gq_errors_hunting_revs(&cfg->errors, k, j);
    if (!(revs > 0)) revs = 1.0;  /* tooth numbers unknown: one carrier revolution */
    st->revs = revs;
    long npos = (long)llround(revs * cfg->positions_per_rev);
    if (npos < 1) npos = 1;
    if (npos > cfg->max_positions)
        return gq_error_set(err, GQ_EINPUT, c->model_path, 0, "loadshare.max_positions",
                            "stage %d: %g carrier revolutions x %d positions = %ld positions "
                            "exceeds max_positions %ld; lower [loadshare] positions_per_rev, "
                            "set revs, or raise max_positions",
                            j + 1, revs, cfg->positions_per_rev, npos, cfg->max_positions);
    st->npos = npos;
    long ncurve = (long)llround(cfg->curve_revs * cfg->positions_per_rev);
    if (ncurve > npos) ncurve = npos;
    if (ncurve < 1) ncurve = 1;
    double complex *D = gq_calloc((size_t)nm * ncls, sizeof *D);
    double *delta = gq_calloc((size_t)nm, sizeof *delta);
    double *W = gq_calloc((size_t)nm, sizeof *W);
    st->curve = gq_calloc((size_t)ncurve * (1 + np), sizeof(double));
    if (!D || !delta || !W || !st->curve) {
        free(D); free(delta); free(W); free(st->curve);
        st->curve = NULL;
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare: out of memory");
    }
    st->ncurve = ncurve;
    gq_errors_phasors(&cfg->errors, m, k, D);
    st->omega_max = -INFINITY;
    st->omega_max_half = -INFINITY;
    st->omega_min = INFINITY;
    for (int i = 0; i < np; i++) {
        st->planet_max[i] = -INFINITY;
        st->planet_min[i] = INFINITY;
    }
    double ts = s->torque_sun_Nm[j], rs = c->stage[j].r_s_m, wmean = ts / (np * rs);
    for (long p = 0; p < npos; p++) {
        double th_c = 2.0 * GQ_PI * (double)p / cfg->positions_per_rev; /* carrier angle, rad */
        double th_in = th_c / k->carrier[j];
        gq_errors_eval(D, k->nu, ncls, nm, th_in, delta, NULL);
        gq_ls_static_loads(s, delta, W);
        double om[GQ_MAX_PLANETS];
        omega_eq31(m, c, s, j, W, om);
        double sum = 0;
        for (int i = 0; i < np; i++) {
            sum += W[a0 + i] * rs;
            if (om[i] > st->planet_max[i]) st->planet_max[i] = om[i];
            if (p % 2 == 0 && om[i] > st->omega_max_half) st->omega_max_half = om[i];
            if (om[i] < st->planet_min[i]) st->planet_min[i] = om[i];
            double d = fabs(W[a0 + np + i] - W[a0 + i]) / wmean;
            if (d > st->ring_sun_rel) st->ring_sun_rel = d;
        }
        double tb = fabs(sum - ts) / ts;
        if (tb > st->torque_balance_rel) st->torque_balance_rel = tb;
        if (p < ncurve) {
            double *row = st->curve + (size_t)p * (1 + np);
            row[0] = th_c * 180.0 / GQ_PI;
            for (int i = 0; i < np; i++) row[1 + i] = om[i];
        }
    }
    for (int i = 0; i < np; i++) {
        if (st->planet_max[i] > st->omega_max) st->omega_max = st->planet_max[i];
        if (st->planet_min[i] < st->omega_min) st->omega_min = st->planet_min[i];
    }
    st->bound = gq_ls_static_bound(c, m, s, k, D, j);
    free(D);
    free(delta);
    free(W);
    return GQ_OK;
}

double gq_ls_static_bound(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                          const gq_kinematics *k, const double complex *D, int j)
{
    int np = m->n_planets[j], nm = m->n_mesh, a0 = first_mesh(m, j);
    int ncls = GQ_ERR_NCLASS(m->n_stages);
    /* group the classes by |rate| (a phasor at -nu is the conjugate at +nu) */
    int group[GQ_ERR_MAX_CLASS];
    double rate[GQ_ERR_MAX_CLASS];
    int ng = 0;
    double numax = 0;
    for (int cl = 0; cl < ncls; cl++)
        if (fabs(k->nu[cl]) > numax) numax = fabs(k->nu[cl]);
    double tol = 1e-12 * (numax > 0 ? numax : 1);
    for (int cl = 0; cl < ncls; cl++) {
        double a = fabs(k->nu[cl]);
        if (a <= tol) a = 0;
        int g = -1;
        for (int q = 0; q < ng; q++)
            if (fabs(rate[q] - a) <= tol) g = q;
        if (g < 0) { rate[ng] = a; g = ng++; }
        group[cl] = g;
    }
    double best = -INFINITY;
    double rs = c->stage[j].r_s_m, ts = s->torque_sun_Nm[j];
    for (int i = 0; i < np; i++) {
        int a = a0 + i;
        double complex A[GQ_ERR_MAX_CLASS] = {0};
        const double *row = s->S_N_per_m + (size_t)a * nm;
        for (int b = 0; b < nm; b++) {
            if (row[b] == 0) continue;
            for (int cl = 0; cl < ncls; cl++) {
                double complex z = row[b] * D[(size_t)b * ncls + cl];
                A[group[cl]] += k->nu[cl] < 0 ? conj(z) : z;
            }
        }
        double w = s->W0_N[a];
        for (int g = 0; g < ng; g++) w += rate[g] == 0 ? creal(A[g]) : cabs(A[g]);
        double om = np * w * rs / ts;
        if (om > best) best = om;
    }
    return best;
}

/* ------------------------------------------------ intervals over phases */

/* Stage j's sweep maximum as a function of the source phases, precomputed:
** Omega_i(p) = scale (W0_i + Re sum_cl B_icl(phi) E_cl(p)) with
** B_icl = Afix_icl + sum_{s in cl} A_si exp(i phi_s) (eq. 27-31 with the
** errors of eq. 24-26 as phasors). */
typedef struct ls_eval {
    int np, ncls, nsrc;
    long npos;
    double scale;                                  /* N r_s / T_s, 1/N */
    double W0[GQ_MAX_PLANETS];
    double complex Afix[GQ_MAX_PLANETS][GQ_ERR_MAX_CLASS];
    double complex As[GQ_ERR_MAX_SOURCES][GQ_MAX_PLANETS];
    int cls[GQ_ERR_MAX_SOURCES];
    double complex *E;                             /* npos x ncls */
    double *Ec;                                    /* the same by class: Re, Im of class cl at 2 cl npos, (2 cl + 1) npos */
    double *wk;                                    /* npos */
    double nu[GQ_ERR_MAX_CLASS];                   /* class rates, rad per input rad */
    double complex Eend[GQ_ERR_MAX_CLASS];         /* E one step after the last position */
    long n_eval;
} ls_eval;

static void ls_eval_free(ls_eval *v) { if (v) { free(v->E); free(v->Ec); free(v->wk); free(v); } }

static ls_eval *ls_eval_alloc(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                              const gq_kinematics *k, const gq_ls_static_cfg *cfg, int j,
                              const gq_err_source *src, int nsrc, int ppr)
{
    int np = m->n_planets[j], nm = m->n_mesh, a0 = first_mesh(m, j);
    int ncls = GQ_ERR_NCLASS(m->n_stages);
    size_t blk = (size_t)nm * ncls;
    double revs = cfg->revs > 0 ? cfg->revs : gq_errors_hunting_revs(&cfg->errors, k, j);
    if (!(revs > 0)) revs = 1.0;
    long npos = (long)llround(revs * ppr);
    if (npos < 1) npos = 1;
    ls_eval *v = gq_calloc(1, sizeof *v);
    double complex *Df = gq_calloc(blk, sizeof *Df);
    double complex *Ds = gq_calloc(blk * (size_t)(nsrc > 0 ? nsrc : 1), sizeof *Ds);
    if (v) {
        v->E = gq_calloc((size_t)npos * ncls, sizeof *v->E);
        v->Ec = gq_calloc((size_t)2 * npos * ncls, sizeof *v->Ec);
        v->wk = gq_calloc((size_t)npos, sizeof *v->wk);
    }
    if (!v || !v->E || !v->Ec || !v->wk || !Df || !Ds) { ls_eval_free(v); free(Df); free(Ds); return NULL; }
    v->np = np; v->ncls = ncls; v->nsrc = nsrc; v->npos = npos;
    v->scale = np * c->stage[j].r_s_m / s->torque_sun_Nm[j];
    gq_errors_phasors_split(&cfg->errors, m, k, src, nsrc, Df, Ds);
    for (int i = 0; i < np; i++) {
        const double *row = s->S_N_per_m + (size_t)(a0 + i) * nm;
        v->W0[i] = s->W0_N[a0 + i];
        for (int cl = 0; cl < ncls; cl++) {
            double complex z = 0;
            for (int b = 0; b < nm; b++) z += row[b] * Df[(size_t)b * ncls + cl];
            v->Afix[i][cl] = z;
        }
        for (int a = 0; a < nsrc; a++) {
            int cl = src[a].cls;
            const double complex *D = Ds + (size_t)a * blk;
            double complex z = 0;
            for (int b = 0; b < nm; b++) z += row[b] * D[(size_t)b * ncls + cl];
            v->As[a][i] = z;
        }
    }
    for (int a = 0; a < nsrc; a++) v->cls[a] = src[a].cls;
    for (long p = 0; p < npos; p++) {
        double th_in = 2.0 * GQ_PI * (double)p / ppr / k->carrier[j];
        for (int cl = 0; cl < ncls; cl++) {
            double complex e = cexp(I * k->nu[cl] * th_in);
            v->E[(size_t)p * ncls + cl] = e;
            v->Ec[(size_t)2 * cl * npos + p] = creal(e);
            v->Ec[(size_t)(2 * cl + 1) * npos + p] = cimag(e);
        }
    }
    for (int cl = 0; cl < ncls; cl++) {
        v->nu[cl] = k->nu[cl];
        v->Eend[cl] = cexp(I * k->nu[cl] * 2.0 * GQ_PI * (double)npos / ppr / k->carrier[j]);
    }
    free(Df);
    free(Ds);
    return v;
}

/* max over positions and planets of Omega for phases phi[nsrc]. */
GQ_HOT_ST static double ls_eval_max(ls_eval *v, const double *phi)
{
    double complex B[GQ_MAX_PLANETS][GQ_ERR_MAX_CLASS];
    int np = v->np, ncls = v->ncls;
    memcpy(B, v->Afix, sizeof B);
    for (int a = 0; a < v->nsrc; a++) {
        double complex r = cexp(I * phi[a]);
        for (int i = 0; i < np; i++) B[i][v->cls[a]] += v->As[a][i] * r;
    }
    /* planet by planet, every position at once (v->Ec: E by class; each w
    ** summed over the classes in order, as position by position); a class
    ** whose B is 0 adds exactly 0 to every w (E is finite), so leaving it out
    ** changes no bit. The maximum does not depend on the order. */
    double best = -INFINITY;
    long npos = v->npos;
    for (int i = 0; i < np; i++) {
        double *w = v->wk;
        for (long p = 0; p < npos; p++) w[p] = v->W0[i];
        for (int cl = 0; cl < ncls; cl++) {
            double br = creal(B[i][cl]), bi = cimag(B[i][cl]);
            if (br == 0 && bi == 0) continue;
            const double *er = v->Ec + (size_t)2 * cl * npos, *ei = er + npos;
            for (long p = 0; p < npos; p++) w[p] += br * er[p] - bi * ei[p];
        }
        for (long p = 0; p < npos; p++)
            if (w[p] > best) best = w[p];
    }
    v->n_eval++;
    return best * v->scale;
}

double gq_ls_static_max_at(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                           const gq_kinematics *k, const gq_ls_static_cfg *cfg, int j,
                           const double *phase_rad, int positions_per_rev)
{
    gq_err_source src[GQ_ERR_MAX_SOURCES];
    int nsrc = gq_errors_sources(&cfg->errors, src);
    ls_eval *v = ls_eval_alloc(c, m, s, k, cfg, j, src, nsrc, positions_per_rev);
    if (!v) return NAN;
    double f = ls_eval_max(v, phase_rad);
    ls_eval_free(v);
    return f;
}

/* NLopt objective over the active sources (the others keep their phase). */
typedef struct ls_obj {
    ls_eval *v;
    int nact, act[GQ_ERR_MAX_SOURCES];
    double phi[GQ_ERR_MAX_SOURCES];
} ls_obj;

static double ls_objective(unsigned n, const double *x, double *grad, void *data)
{
    (void)grad;
    ls_obj *o = data;
    for (unsigned a = 0; a < n; a++) o->phi[o->act[a]] = x[a];
    return ls_eval_max(o->v, o->phi);
}

int gq_ls_static_phase_interval(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                                const gq_kinematics *k, const gq_ls_static_cfg *cfg, int j,
                                gq_ls_interval *out, gq_error *err)
{
    memset(out, 0, sizeof *out);
    out->nsrc = gq_errors_sources(&cfg->errors, out->src);
    int nsrc = out->nsrc, np = m->n_planets[j];
    double phi0[GQ_ERR_MAX_SOURCES];
    for (int a = 0; a < nsrc; a++)
        phi0[a] = gq_errors_source_ecc((gq_errors *)&cfg->errors, &out->src[a])->phase_rad;
    ls_eval *full = ls_eval_alloc(c, m, s, k, cfg, j, out->src, nsrc, cfg->positions_per_rev);
    ls_eval *coarse = ls_eval_alloc(c, m, s, k, cfg, j, out->src, nsrc,
                                    cfg->interval_positions_per_rev > 0
                                        ? cfg->interval_positions_per_rev : 90);
    if (!full || !coarse) {
        ls_eval_free(full);
        ls_eval_free(coarse);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare: out of memory");
    }
    out->chosen = ls_eval_max(full, phi0);

    /* hi, exact: align every source on the worst planet at t = 0 */
    out->hi = -INFINITY;
    for (int i = 0; i < np; i++) {
        double w = full->W0[i] + creal(full->Afix[i][0]);
        for (int cl = 1; cl < full->ncls; cl++) w += cabs(full->Afix[i][cl]);
        for (int a = 0; a < nsrc; a++) w += cabs(full->As[a][i]);
        w *= full->scale;
        if (w > out->hi) {
            out->hi = w;
            for (int a = 0; a < nsrc; a++)
                out->phase_hi_rad[a] = cabs(full->As[a][i]) > 0 ? -carg(full->As[a][i]) : phi0[a];
        }
    }

    /* lo: the sources that act on this stage */
    ls_obj o;
    memset(&o, 0, sizeof o);
    o.v = coarse;
    memcpy(o.phi, phi0, sizeof(double) * (size_t)nsrc);
    double amax = 0;
    for (int a = 0; a < nsrc; a++)
        for (int i = 0; i < np; i++) if (cabs(full->As[a][i]) > amax) amax = cabs(full->As[a][i]);
    for (int a = 0; a < nsrc; a++) {
        double ai = 0;
        for (int i = 0; i < np; i++) if (cabs(full->As[a][i]) > ai) ai = cabs(full->As[a][i]);
        if (ai > 1e-9 * amax) o.act[o.nact++] = a;
    }
    memcpy(out->phase_lo_rad, phi0, sizeof(double) * (size_t)nsrc);
    out->lo = out->chosen;
    if (o.nact > 0) {
        double x[GQ_ERR_MAX_SOURCES], lb[GQ_ERR_MAX_SOURCES], ub[GQ_ERR_MAX_SOURCES], fx = 0;
        unsigned n = (unsigned)o.nact;
        int budget = cfg->interval_max_eval > 0 ? cfg->interval_max_eval : 2000;
        for (unsigned a = 0; a < n; a++) { lb[a] = 0; ub[a] = 2.0 * GQ_PI; x[a] = GQ_PI; }
        nlopt_opt g = nlopt_create(NLOPT_GN_DIRECT_L, n);
        nlopt_opt l = nlopt_create(NLOPT_LN_SBPLX, n);
        if (!g || !l) {
            nlopt_destroy(g);
            nlopt_destroy(l);
            ls_eval_free(full);
            ls_eval_free(coarse);
            return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare: out of memory (NLopt)");
        }
        nlopt_set_min_objective(g, ls_objective, &o);
        nlopt_set_lower_bounds(g, lb);
        nlopt_set_upper_bounds(g, ub);
        nlopt_set_maxeval(g, budget * 7 / 10);
        nlopt_optimize(g, x, &fx);       /* a stop on maxeval is the normal end */
        /* local polish from the better of the global result and the case's phases */
        double x0[GQ_ERR_MAX_SOURCES];
        for (unsigned a = 0; a < n; a++) x0[a] = phi0[o.act[a]];
        double f0 = ls_objective(n, x0, NULL, &o);
        if (f0 < fx) { memcpy(x, x0, sizeof(double) * n); fx = f0; }
        for (unsigned a = 0; a < n; a++) { lb[a] = x[a] - GQ_PI; ub[a] = x[a] + GQ_PI; }
        nlopt_set_min_objective(l, ls_objective, &o);
        nlopt_set_lower_bounds(l, lb);
        nlopt_set_upper_bounds(l, ub);
        nlopt_set_maxeval(l, budget - budget * 7 / 10);
        nlopt_set_xtol_abs1(l, 1e-4);
        double fl = fx, xl[GQ_ERR_MAX_SOURCES];
        memcpy(xl, x, sizeof(double) * n);
        if (nlopt_optimize(l, xl, &fl) > 0 || fl < fx) {
            if (fl < fx) memcpy(x, xl, sizeof(double) * n);
        }
        nlopt_destroy(g);
        nlopt_destroy(l);
        double phi[GQ_ERR_MAX_SOURCES];
        memcpy(phi, phi0, sizeof(double) * (size_t)nsrc);
        for (unsigned a = 0; a < n; a++) phi[o.act[a]] = x[a];
        double f = ls_eval_max(full, phi);   /* at the analysis' resolution */
        if (f < out->lo) {
            out->lo = f;
            memcpy(out->phase_lo_rad, phi, sizeof(double) * (size_t)nsrc);
        }
    }
    out->n_eval = full->n_eval + coarse->n_eval;
    ls_eval_free(full);
    ls_eval_free(coarse);
    return GQ_OK;
}

/* ------------------------------- rigorous lower bound over the phases */

/* The sweep maximum per planet, in real arithmetic over the active classes:
** Omega_i(p) = scale (F_ip + sum_k Re(B_ik) Er_kp - Im(B_ik) Ei_kp), with F
** the part without a free phase and B_ik = sum_{a in class k} A_ai e^{i phi_a}. */
typedef struct ls_fast {
    int np, nk, nact;
    long npos;
    double scale;
    int act[GQ_ERR_MAX_SOURCES];                   /* source index of each active source */
    int kof[GQ_ERR_MAX_SOURCES];                   /* its active class */
    double complex A[GQ_ERR_MAX_SOURCES][GQ_MAX_PLANETS];
    double L[GQ_ERR_MAX_SOURCES][GQ_MAX_PLANETS];  /* scale |A_ai|: Lipschitz constants */
    double *F;                                     /* np x npos */
    double *Er, *Ei;                               /* nk x npos */
    double *work, *work2;                          /* np x npos: a box's term values, their rise */
    double drop;                                   /* bound on the sources left out */
    double gap[GQ_ERR_MAX_SOURCES];                /* largest gap of the source's class angles over
                                                   ** the positions; 2 pi when no shift symmetry */
} ls_fast;

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void ls_fast_free(ls_fast *f) { if (f) { free(f->F); free(f->Er); free(f->Ei); free(f->work); free(f->work2); free(f); } }

/* drop_max: sources whose class does not return over the positions (which
** would break the shift symmetry below) are left out of the search when
** together they move no Omega_i by more than drop_max; f->drop is that
** amount, to be subtracted from every bound. */
static ls_fast *ls_fast_alloc(const ls_eval *v, double drop_max)
{
    ls_fast *f = gq_calloc(1, sizeof *f);
    if (!f) return NULL;
    int np = v->np, ncls = v->ncls, kcl[GQ_ERR_MAX_CLASS];
    f->np = np;
    f->npos = v->npos;
    f->scale = v->scale;
    double dsum[GQ_MAX_PLANETS] = {0}, drop = 0;
    for (int a = 0; a < v->nsrc; a++)
        if (cabs(v->Eend[v->cls[a]] - 1.0) > 1e-9)
            for (int i = 0; i < np; i++) dsum[i] += v->scale * cabs(v->As[a][i]);
    for (int i = 0; i < np; i++) if (dsum[i] > drop) drop = dsum[i];
    int dropping = drop > 0 && drop <= drop_max;
    f->drop = dropping ? drop : 0;
    for (int cl = 0; cl < ncls; cl++) kcl[cl] = -1;
    for (int a = 0; a < v->nsrc; a++) {
        double amax = 0;
        for (int i = 0; i < np; i++) if (cabs(v->As[a][i]) > amax) amax = cabs(v->As[a][i]);
        if (!(amax > 0)) continue;              /* acts nowhere on this stage: exactly */
        if (dropping && cabs(v->Eend[v->cls[a]] - 1.0) > 1e-9) continue;
        int cl = v->cls[a];
        if (kcl[cl] < 0) kcl[cl] = f->nk++;
        int b = f->nact++;
        f->act[b] = a;
        f->kof[b] = kcl[cl];
        for (int i = 0; i < np; i++) {
            f->A[b][i] = v->As[a][i];
            f->L[b][i] = v->scale * cabs(v->As[a][i]);
        }
    }
    size_t npos = (size_t)v->npos;
    f->F = gq_calloc((size_t)np * npos, sizeof *f->F);
    f->Er = gq_calloc((size_t)(f->nk > 0 ? f->nk : 1) * npos, sizeof *f->Er);
    f->Ei = gq_calloc((size_t)(f->nk > 0 ? f->nk : 1) * npos, sizeof *f->Ei);
    f->work = gq_calloc((size_t)np * npos, sizeof *f->work);
    f->work2 = gq_calloc((size_t)np * npos, sizeof *f->work2);
    if (!f->F || !f->Er || !f->Ei || !f->work || !f->work2) { ls_fast_free(f); return NULL; }
    /* Shift symmetry: when the positions span a whole period of every class
    ** that acts (each E_cl returns to 1 after npos steps) and the part without
    ** a free phase does not turn, moving every position on by s steps is the
    ** same sweep as turning each source's phase by nu_cl theta_s. So the
    ** sweep maximum at phi equals that at phi + nu theta_s for every s, and a
    ** source's phase need only range over the largest gap of its class
    ** angles {nu_cl theta_s mod 2 pi}. */
    int shift_ok = npos > 1;
    for (int cl = 0; cl < ncls && shift_ok; cl++) {
        int used = kcl[cl] >= 0;
        for (int i = 0; i < np; i++) if (cabs(v->Afix[i][cl]) > 0 && v->nu[cl] != 0) shift_ok = 0;
        if (used && cabs(v->Eend[cl] - 1.0) > 1e-9) shift_ok = 0;
    }
    double *ang = shift_ok ? gq_calloc(npos, sizeof *ang) : NULL;
    for (int b = 0; b < f->nact; b++) {
        f->gap[b] = 2.0 * GQ_PI;
        if (!ang) continue;
        int cl = v->cls[f->act[b]];
        for (size_t p = 0; p < npos; p++) {
            double x = fmod(carg(v->E[p * ncls + cl]), 2.0 * GQ_PI);
            ang[p] = x < 0 ? x + 2.0 * GQ_PI : x;
        }
        qsort(ang, npos, sizeof *ang, cmp_double);
        double g = ang[0] + 2.0 * GQ_PI - ang[npos - 1];
        for (size_t p = 1; p < npos; p++) if (ang[p] - ang[p - 1] > g) g = ang[p] - ang[p - 1];
        f->gap[b] = g * (1 + 1e-12) + 1e-12;   /* round-off of the angles: a little wider */
    }
    free(ang);
    for (size_t p = 0; p < npos; p++) {
        const double complex *E = v->E + p * ncls;
        for (int i = 0; i < np; i++) {
            double w = v->W0[i];
            for (int cl = 0; cl < ncls; cl++) w += creal(v->Afix[i][cl] * E[cl]);
            f->F[(size_t)i * npos + p] = w;
        }
        for (int cl = 0; cl < ncls; cl++)
            if (kcl[cl] >= 0) {
                f->Er[(size_t)kcl[cl] * npos + p] = creal(E[cl]);
                f->Ei[(size_t)kcl[cl] * npos + p] = cimag(E[cl]);
            }
    }
    return f;
}

typedef struct ls_box {
    double lb;                              /* rigorous: no phase of the box goes below it */
    double c[GQ_ERR_MAX_SOURCES], h[GQ_ERR_MAX_SOURCES];
    int *cand, ncand;                       /* (planet, position) terms that can hold the
                                            ** maximum somewhere in the box: i npos + p */
} ls_box;

/* Evaluate box b: its centre's sweep maximum (returned) and its bound.
** Three rigorous bounds, the largest kept: the parent's (it holds on the
** child); per planet, the centre's maximum less sum_a L_ia h_a; and a dual
** bound on the K largest (planet, position) terms at the centre: for weights
** mu on them (mu >= 0, sum 1), max_ip g_ip >= sum mu g_ip, whose minimum over
** the box is exact term by term, sum mu F + sum_a min_{|d| <= h_a}
** Re(C_a(mu) e^{i(c_a + d)}) with C_a(mu) = sum mu c_aip; at a minimum of the
** maximum the active terms' gradients balance, so suitable weights make the
** loss second order in h. mu by a few Frank-Wolfe steps (any mu is valid). */
#define LS_BOX_K 16
#define LS_FW_STEPS 8

/* min over |d| <= h of Re(z e^{i d}), 0 <= h <= pi (ch, sh: cos h, sin h):
** r cos(min(|arg z| + h, pi)) in closed form */
static double arc_min(double complex z, double ch, double sh)
{
    double r = cabs(z), x = creal(z);
    return x > -r * ch ? x * ch - fabs(cimag(z)) * sh : -r;
}

typedef struct ls_dual {
    int n;                                            /* candidates */
    double F[LS_BOX_K];                               /* scaled fixed part */
    double complex cz[LS_BOX_K][GQ_ERR_MAX_SOURCES];  /* scale A_ai E(p) e^{i c_a} */
} ls_dual;

/* The dual bound of the weights (1 - g) mu + g e_q, from mu's sums Fm, zm. */
static double dual_mix(const ls_dual *d, int na, double Fm, const double complex *zm, int q, double g,
                       const double *ch, const double *sh)
{
    double v = (1 - g) * Fm + g * d->F[q];
    for (int a = 0; a < na; a++) v += arc_min((1 - g) * zm[a] + g * d->cz[q][a], ch[a], sh[a]);
    return v;
}

/* The terms of the parent's list pc (values at the box's centre in
** f->work) that can hold the maximum somewhere in box b: a term whose value
** plus its largest rise over the box (f->work2) stays below the
** box's bound never does. 0 on ENOMEM. */
static int keep_terms(const ls_fast *f, ls_box *b, const int *pc, int pn)
{
    int nc = 0;
    b->cand = malloc((size_t)(pn > 0 ? pn : 1) * sizeof *b->cand);
    if (!b->cand) return 0;
    for (int q = 0; q < pn; q++)
        if (f->work[q] + f->work2[q] >= b->lb) b->cand[nc++] = pc[q];
    b->ncand = nc;
    return 1;
}

GQ_HOT_ST void gq_ls_box_terms(int npos, int nk, int na, const int *kof, const double *F, const double *Er,
                               const double *Ei, double scale, const double (*br)[GQ_ERR_MAX_CLASS],
                               const double (*bi)[GQ_ERR_MAX_CLASS], const double complex (*u)[GQ_MAX_PLANETS],
                               const double *h, const double *d2, const double *dsum, const int *restrict pc,
                               int pn, double *restrict w, double *restrict rise)
{
    enum { CH = 128 };   /* terms per chunk: the class phasors at its positions gathered once */
    double gr[GQ_ERR_MAX_CLASS][CH], gi[GQ_ERR_MAX_CLASS][CH];
    for (int q0 = 0; q0 < pn;) {
        /* a chunk: terms of one planet (the list is ascending in i npos + p), at most CH */
        int i = pc[q0] / npos, q1 = q0, off = i * npos;
        while (q1 < pn && q1 - q0 < CH && pc[q1] < off + npos) q1++;
        int n = q1 - q0;
        const int *restrict pq = pc + q0;
        double *restrict wq = w + q0, *restrict rq = rise + q0;
        for (int k = 0; k < nk; k++) {
            const double *restrict er = Er + (size_t)k * npos - off, *restrict ei = Ei + (size_t)k * npos - off;
            for (int a = 0; a < n; a++) { gr[k][a] = er[pq[a]]; gi[k][a] = ei[pq[a]]; }
        }
        for (int a = 0; a < n; a++) wq[a] = F[pq[a]];
        for (int k = 0; k < nk; k++) {
            double cr = br[i][k], ci = bi[i][k];
            for (int a = 0; a < n; a++) wq[a] += cr * gr[k][a] - ci * gi[k][a];
        }
        for (int a = 0; a < n; a++) rq[a] = 0;
        for (int s = 0; s < na; s++) {
            const double *restrict er = gr[kof[s]], *restrict ei = gi[kof[s]];
            double ui = cimag(u[s][i]), ur = creal(u[s][i]), hs = h[s];
            for (int a = 0; a < n; a++) rq[a] += fabs(ui * er[a] + ur * ei[a]) * hs;
        }
        double dd = d2[i], ds = dsum[i];
        for (int a = 0; a < n; a++) {
            double r = rq[a] + dd;
            rq[a] = r > ds ? ds : r;   /* the Lipschitz bound, when it is the smaller */
            wq[a] = wq[a] * scale;
        }
        q0 = q1;
    }
}

static double ls_box_eval(const ls_fast *f, ls_box *b, double parent_lb, double skip_above, const int *pc,
                          int pn)
{
    int np = f->np, na = f->nact;
    long npos = f->npos;
    double br[GQ_MAX_PLANETS][GQ_ERR_MAX_CLASS], bi[GQ_MAX_PLANETS][GQ_ERR_MAX_CLASS];
    memset(br, 0, sizeof br);
    memset(bi, 0, sizeof bi);
    double complex rot[GQ_ERR_MAX_SOURCES];
    for (int a = 0; a < na; a++) {
        rot[a] = cexp(I * b->c[a]);
        for (int i = 0; i < np; i++) {
            double complex z = f->A[a][i] * rot[a];
            br[i][f->kof[a]] += creal(z);
            bi[i][f->kof[a]] += cimag(z);
        }
    }
    /* the centre: every planet and position; the K largest terms kept */
    double topv[LS_BOX_K];
    int topi[LS_BOX_K];
    long topp[LS_BOX_K];
    int nt = 0;
    double fmax = -INFINITY, lb = -INFINITY;
    /* the centre on the terms that can hold the maximum in the parent (every
    ** term at the root): the maximum there is exact, since the box lies in
    ** the parent; then the terms that can hold it in this box are kept */
    /* per term, the rise and fall over the box: Re(z e^{i d}) - Re z lies within
    ** |Im z| |d| + |z| d^2 / 2, with z = c_aip at the centre (|z| = L_ia) */
    double *w = f->work, *rise = f->work2, d2[GQ_MAX_PLANETS], dsum[GQ_MAX_PLANETS];
    double complex u[GQ_ERR_MAX_SOURCES][GQ_MAX_PLANETS];
    for (int i = 0; i < np; i++) {
        d2[i] = 0;
        dsum[i] = 0;
        for (int a = 0; a < na; a++) {
            d2[i] += 0.5 * f->L[a][i] * b->h[a] * b->h[a];
            dsum[i] += f->L[a][i] * b->h[a];
            u[a][i] = f->scale * f->A[a][i] * rot[a];
        }
    }
    /* the terms' values w and rises (ls_box_terms), then their maximum, the
    ** first-order bound and the top list in the list's order */
    gq_ls_box_terms((int)npos, f->nk, na, f->kof, f->F, f->Er, f->Ei, f->scale, (const double (*)[GQ_ERR_MAX_CLASS])br,
                    (const double (*)[GQ_ERR_MAX_CLASS])bi, (const double complex (*)[GQ_MAX_PLANETS])u, b->h, d2, dsum,
                    pc, pn, w, rise);
    for (int q = 0; q < pn; q++) {
        double wq = w[q], l = wq - rise[q];
        if (wq > fmax) fmax = wq;
        if (l > lb) lb = l;
        if (nt < LS_BOX_K || wq > topv[nt - 1]) {   /* insertion into the sorted top list */
            int i = pc[q] / (int)npos;   /* term i npos + p: planet i, position p */
            long p = pc[q] - i * (int)npos;
            int at = nt < LS_BOX_K ? nt++ : nt - 1;
            while (at > 0 && topv[at - 1] < w[q]) {
                topv[at] = topv[at - 1]; topi[at] = topi[at - 1]; topp[at] = topp[at - 1];
                at--;
            }
            topv[at] = w[q]; topi[at] = i; topp[at] = p;
        }
    }
    /* already decided by the first-order bound: the dual is not needed */
    if (lb >= skip_above || nt < 1) {
        b->lb = lb > parent_lb ? lb : parent_lb;
        return keep_terms(f, b, pc, pn) ? fmax : NAN;
    }
    /* the dual bound on the top terms */
    ls_dual du;
    du.n = nt;
    for (int q = 0; q < nt; q++) {
        int i = topi[q];
        long p = topp[q];
        du.F[q] = f->scale * f->F[(size_t)i * npos + p];  /* F is np x npos: i npos + p */
        for (int a = 0; a < na; a++) {
            double complex E = f->Er[(size_t)f->kof[a] * npos + p] + I * f->Ei[(size_t)f->kof[a] * npos + p];
            du.cz[q][a] = f->scale * f->A[a][i] * E * rot[a];
        }
    }
    double ch[GQ_ERR_MAX_SOURCES], sh[GQ_ERR_MAX_SOURCES];
    for (int a = 0; a < na; a++) { ch[a] = cos(b->h[a]); sh[a] = sin(b->h[a]); }
    double Fm = du.F[0];            /* mu = e_0: its sums */
    double complex zm[GQ_ERR_MAX_SOURCES];
    for (int a = 0; a < na; a++) zm[a] = du.cz[0][a];
    double v = dual_mix(&du, na, Fm, zm, 0, 0, ch, sh);
    for (int it = 0; it < LS_FW_STEPS && nt > 1; it++) {
        /* the box's worst point for mu: each phase at its term's minimum */
        double complex ed[GQ_ERR_MAX_SOURCES];
        for (int a = 0; a < na; a++) {
            double r = cabs(zm[a]);
            if (creal(zm[a]) > -r * ch[a]) ed[a] = ch[a] + I * (cimag(zm[a]) >= 0 ? sh[a] : -sh[a]);
            else ed[a] = r > 0 ? -conj(zm[a]) / r : 1;
        }
        int qb = 0;
        double sb = -INFINITY;
        for (int q = 0; q < nt; q++) {
            double x = du.F[q];
            for (int a = 0; a < na; a++) x += creal(du.cz[q][a] * ed[a]);
            if (x > sb) { sb = x; qb = q; }
        }
        if (sb <= v + 1e-15) break;   /* no term gains: mu is optimal among these */
        /* line search on the concave v((1 - g) mu + g e_qb) */
        double lo = 0, hi = 1, bestg = 0, bestv = v;
        for (int r = 0; r < 8; r++) {
            double g1 = lo + (hi - lo) / 3, g2 = hi - (hi - lo) / 3;
            double v1 = dual_mix(&du, na, Fm, zm, qb, g1, ch, sh), v2 = dual_mix(&du, na, Fm, zm, qb, g2, ch, sh);
            if (v1 > bestv) { bestv = v1; bestg = g1; }
            if (v2 > bestv) { bestv = v2; bestg = g2; }
            if (v1 < v2) lo = g1; else hi = g2;
        }
        if (!(bestg > 0)) break;
        Fm = (1 - bestg) * Fm + bestg * du.F[qb];
        for (int a = 0; a < na; a++) zm[a] = (1 - bestg) * zm[a] + bestg * du.cz[qb][a];
        v = bestv;
    }
    /* v is the value of the mu reached (each dual_value is exact for its mu) */
    if (v > lb) lb = v;
    b->lb = lb > parent_lb ? lb : parent_lb;
    return keep_terms(f, b, pc, pn) ? fmax : NAN;
}

/* binary min-heap of boxes by lb */
static void heap_push(ls_box *h, long *n, const ls_box *b)
{
    long i = (*n)++;
    h[i] = *b;
    while (i > 0) {
        long p = (i - 1) / 2;
        if (h[p].lb <= h[i].lb) break;
        ls_box t = h[p]; h[p] = h[i]; h[i] = t;
        i = p;
    }
}

static ls_box heap_pop(ls_box *h, long *n)
{
    ls_box top = h[0];
    h[0] = h[--(*n)];
    long i = 0;
    for (;;) {
        long l = 2 * i + 1, r = l + 1, s = i;
        if (l < *n && h[l].lb < h[s].lb) s = l;
        if (r < *n && h[r].lb < h[s].lb) s = r;
        if (s == i) break;
        ls_box t = h[s]; h[s] = h[i]; h[i] = t;
        i = s;
    }
    return top;
}

int gq_ls_static_phase_bound(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                             const gq_kinematics *k, const gq_ls_static_cfg *cfg, int j,
                             gq_ls_interval *iv, gq_error *err)
{
    long budget = cfg->bound_max_boxes > 0 ? cfg->bound_max_boxes : 5000;
    double rel = cfg->bound_rel > 0 ? cfg->bound_rel : 0.02;
    ls_eval *v = ls_eval_alloc(c, m, s, k, cfg, j, iv->src, iv->nsrc, cfg->positions_per_rev);
    ls_fast *f = v ? ls_fast_alloc(v, 0.1 * rel * (iv->lo > 1 ? iv->lo - 1 : 0)) : NULL;
    ls_box *heap = f ? gq_calloc((size_t)budget + 2, sizeof *heap) : NULL;
    if (!f || !heap) {
        ls_fast_free(f);
        ls_eval_free(v);
        free(heap);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare: out of memory (phase bound)");
    }
    int n = f->nact;
    double U = iv->lo, xbest[GQ_ERR_MAX_SOURCES];
    int improved = 0;
    ls_box b0;
    memset(&b0, 0, sizeof b0);
    int red = -1;   /* the source whose phase the shift symmetry confines to its gap */
    for (int a = 0; a < n; a++)
        if (f->gap[a] < 2.0 * GQ_PI && (red < 0 || f->gap[a] < f->gap[red])) red = a;
    for (int a = 0; a < n; a++) {
        b0.h[a] = a == red ? 0.5 * f->gap[a] : GQ_PI;
        b0.c[a] = b0.h[a];
    }
    int *all = gq_calloc((size_t)f->np * (size_t)f->npos, sizeof *all);
    if (!all) {
        ls_fast_free(f);
        ls_eval_free(v);
        free(heap);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare: out of memory (phase bound)");
    }
    for (long q = 0; q < (long)f->np * f->npos; q++) all[q] = (int)q;
    double f0 = ls_box_eval(f, &b0, -INFINITY, INFINITY, all, f->np * (int)f->npos);
    free(all);
    int oom = !b0.cand;
    long nbox = 1, nh = 0;
    if (f0 < U) { U = f0; memcpy(xbest, b0.c, sizeof xbest); improved = 1; }
    double pruned = INFINITY;   /* smallest bound of a box dropped as decided */
    heap_push(heap, &nh, &b0);
    double lb = b0.lb;
    while (nh > 0) {
        double eps = rel * (U > 1 ? U - 1 : 0);
        if (heap[0].lb >= U - eps || nbox + 2 > budget) break;
        if (oom) break;
        ls_box p = heap_pop(heap, &nh);
        /* split the coordinate with the largest bound loss */
        int d = 0;
        double dl = -1;
        for (int a = 0; a < n; a++) {
            double l = 0;
            for (int i = 0; i < f->np; i++) if (f->L[a][i] > l) l = f->L[a][i];
            if (l * p.h[a] > dl) { dl = l * p.h[a]; d = a; }
        }
        for (int side = -1; side <= 1; side += 2) {
            ls_box ch = p;
            ch.h[d] = 0.5 * p.h[d];
            ch.c[d] = p.c[d] + side * ch.h[d];
            double fc = ls_box_eval(f, &ch, p.lb, U - rel * (U > 1 ? U - 1 : 0), p.cand, p.ncand);
            nbox++;
            if (!ch.cand) { oom = 1; break; }
            if (fc < U) { U = fc; memcpy(xbest, ch.c, sizeof xbest); improved = 1; }
            if (ch.lb >= U - rel * (U > 1 ? U - 1 : 0)) {
                if (ch.lb < pruned) pruned = ch.lb;
                free(ch.cand);
            } else {
                heap_push(heap, &nh, &ch);
            }
        }
        free(p.cand);
    }
    lb = nh > 0 ? heap[0].lb : INFINITY;
    for (long q = 0; q < nh; q++) free(heap[q].cand);
    if (oom) {
        ls_fast_free(f);
        ls_eval_free(v);
        free(heap);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare: out of memory (phase bound)");
    }
    if (pruned < lb) lb = pruned;
    if (!(lb <= U)) lb = U;   /* every box decided at its first evaluation */
    /* the sources left out move the maximum by at most f->drop */
    iv->lo_outer = lb - f->drop;
    iv->bound_boxes = nbox;
    iv->bound_converged = iv->lo_outer >= U - rel * (U > 1 ? U - 1 : 0) - 1e-15;
    if (improved) {   /* the incumbent of the search, with every source: a value reached */
        double phi[GQ_ERR_MAX_SOURCES];
        memcpy(phi, iv->phase_lo_rad, sizeof phi);
        for (int a = 0; a < n; a++) phi[f->act[a]] = xbest[a];
        double fv = ls_eval_max(v, phi);
        if (fv < iv->lo) {
            iv->lo = fv;
            memcpy(iv->phase_lo_rad, phi, sizeof phi);
        }
    }
    ls_eval_free(v);
    ls_fast_free(f);
    free(heap);
    return GQ_OK;
}

/* -------------------------------------------------------------- analysis */

int gq_ls_static_cfg_parse(gq_ini *ini, const gq_case *c, gq_ls_static_cfg *cfg, gq_error *err)
{
    static const char *const noyes[] = {"no", "yes", NULL};
    memset(cfg, 0, sizeof *cfg);
    int rc, maxpos = 0;
    if ((rc = gq_errors_parse(ini, c, &cfg->errors, err)) ||
        (rc = gq_ini_get_int(ini, "loadshare", "positions_per_rev", 0, 1, 1000000, 360,
                             &cfg->positions_per_rev, err)) ||
        (rc = gq_ini_get_real(ini, "loadshare", "revs", GQ_DIM_NONE, GQ_NONNEG, 0, &cfg->revs, err)) ||
        (rc = gq_ini_get_real(ini, "loadshare", "curve_revs", GQ_DIM_NONE, GQ_POS, 1, &cfg->curve_revs, err)) ||
        (rc = gq_ini_get_int(ini, "loadshare", "max_positions", 0, 1, 2000000000, 2000000, &maxpos, err)) ||
        (rc = gq_ini_get_choice(ini, "loadshare", "static_centripetal", 0, noyes, 0,
                                &cfg->centripetal, err)) ||
        (rc = gq_ls_supports_parse(ini, c, "loadshare", "static_", &cfg->supports, err)))
        return rc;
    cfg->supports.centripetal = cfg->centripetal;
    cfg->max_positions = maxpos;
    /* run-time limit known from the case: an explicit revs sets the number of
    ** carrier positions of the static sweep */
    if (cfg->revs > 0 && cfg->revs * cfg->positions_per_rev > (double)cfg->max_positions) {
        const gq_ini_entry *e = gq_ini_find(ini, "loadshare", "revs");
        return gq_error_set(err, GQ_EINPUT, ini->path, e ? e->line : 0, "loadshare.revs",
                            "%g carrier revolutions x %d positions_per_rev = %.3g positions exceeds "
                            "max_positions %ld; lower revs or positions_per_rev, or raise max_positions",
                            cfg->revs, cfg->positions_per_rev, cfg->revs * cfg->positions_per_rev,
                            cfg->max_positions);
    }
    const char *tt = NULL;
    if ((rc = gq_ini_get_str(ini, "loadshare", "torque_target", 0, "", &tt, err))) return rc;
    if (strlen(tt) >= sizeof cfg->torque_target) {
        const gq_ini_entry *te = gq_ini_find(ini, "loadshare", "torque_target");
        return gq_error_set(err, GQ_EINPUT, ini->path, te ? te->line : 0, "loadshare.torque_target",
                            "check id longer than %d characters", (int)sizeof cfg->torque_target - 1);
    }
    snprintf(cfg->torque_target, sizeof cfg->torque_target, "%s", tt);
    /* the calibration's stage and the precision of its target: they condition
    ** the reachable sets on the calibration (inputs that do not reproduce the
    ** target are not the study's inputs) */
    int tstage = 0;
    if ((rc = gq_ini_get_int(ini, "loadshare", "torque_target_stage", 0, 1, c->n_stages, 0, &tstage,
                             err)) ||
        (rc = gq_ini_get_real(ini, "loadshare", "torque_target_precision", GQ_DIM_NONE, GQ_POS, 0,
                              &cfg->torque_target_precision, err)))
        return rc;
    cfg->torque_target_stage = tstage;
    {
        const gq_ini_entry *te = gq_ini_find(ini, "loadshare", "torque_target");
        const gq_ini_entry *se = gq_ini_find(ini, "loadshare", "torque_target_stage");
        const gq_ini_entry *pe = gq_ini_find(ini, "loadshare", "torque_target_precision");
        if (!cfg->torque_target[0] && (se || pe))
            return gq_error_set(err, GQ_EINPUT, ini->path, (se ? se : pe)->line,
                                se ? "loadshare.torque_target_stage" : "loadshare.torque_target_precision",
                                "given without torque_target: there is no calibration to condition on");
        if (cfg->torque_target[0] && (!se || !pe))
            return gq_error_set(err, GQ_EINPUT, ini->path, te ? te->line : 0,
                                !se ? "loadshare.torque_target_stage" : "loadshare.torque_target_precision",
                                "torque_target needs %s: %s", !se ? "torque_target_stage" : "torque_target_precision",
                                !se ? "the stage (1..N) whose static coefficient sJ_max is the target"
                                    : "the half-width of the target's excess over 1 that counts as reproducing "
                                      "it (e.g. half its last printed digit)");
    }
    if ((rc = gq_ini_get_real(ini, "loadshare", "interval_bound_rel", GQ_DIM_NONE, GQ_POS, 0.02,
                              &cfg->bound_rel, err)))
        return rc;
    {
        int nb = 0;
        if ((rc = gq_ini_get_int(ini, "loadshare", "interval_bound_max_boxes", 0, 1, 100000000, 5000, &nb,
                                 err)))
            return rc;
        cfg->bound_max_boxes = nb;
        const gq_ini_entry *be = gq_ini_find(ini, "loadshare", "interval_bound_rel");
        if (be && !(cfg->bound_rel < 1))
            return gq_error_set(err, GQ_EINPUT, ini->path, be->line, "loadshare.interval_bound_rel",
                                "%g: the stop is a fraction of the excess, below 1", cfg->bound_rel);
    }
    if ((rc = gq_ini_get_int(ini, "loadshare", "interval_positions_per_rev", 0, 4, 100000, 90,
                             &cfg->interval_positions_per_rev, err)) ||
        (rc = gq_ini_get_int(ini, "loadshare", "interval_max_eval", 0, 10, 10000000, 2000,
                             &cfg->interval_max_eval, err)))
        return rc;
    /* admissible torques of the model class (default: the case's torque) */
    double tr[3] = {0};
    int ntr = 0;
    if ((rc = gq_ini_get_reals(ini, "loadshare", "torque_range", GQ_DIM_TORQUE, GQ_POS, 3, tr,
                               &ntr, err)))
        return rc;
    const gq_ini_entry *en = gq_ini_find(ini, "loadshare", "torque_range_Nm");
    if (!en) en = gq_ini_find(ini, "loadshare", "torque_range");
    if (ntr != 0 && (ntr != 2 || !(tr[0] <= tr[1])))
        return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0, "loadshare.torque_range",
                            "give two torques lo, hi with lo <= hi (N m)");
    double t0 = fabs(c->input_torque_Nm);
    if (ntr == 2 && t0 > 0 && (t0 < tr[0] * (1 - 1e-12) || t0 > tr[1] * (1 + 1e-12)))
        return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0, "loadshare.torque_range",
                            "the case's input torque %g N m lies outside torque_range [%g, %g]",
                            t0, tr[0], tr[1]);
    cfg->torque_range_Nm[0] = ntr == 2 ? tr[0] : t0;
    cfg->torque_range_Nm[1] = ntr == 2 ? tr[1] : t0;
    /* support readings of the model class (default: the static reading alone) */
    const char *list = NULL;
    if ((rc = gq_ini_get_str(ini, "loadshare", "reachable_supports", 0, NULL, &list, err)))
        return rc;
    cfg->n_reach_supports = 0;
    if (!list) {
        cfg->reach_supports[cfg->n_reach_supports++] = cfg->supports;
        return GQ_OK;
    }
    en = gq_ini_find(ini, "loadshare", "reachable_supports");
    static const char *const words[] = {"model", "rigid", "floating"};
    for (const char *p = list; *p;) {
        while (*p == ' ' || *p == '\t' || *p == ',') p++;
        if (!*p) break;
        const char *q = p;
        while (*q && *q != ',' && *q != ' ' && *q != '\t') q++;
        int w = -1;
        for (int a = 0; a < 3; a++)
            if ((size_t)(q - p) == strlen(words[a]) && strncmp(p, words[a], (size_t)(q - p)) == 0) w = a;
        if (w < 0 || cfg->n_reach_supports >= 4)
            return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0,
                                "loadshare.reachable_supports",
                                w < 0 ? "bad reading '%.*s': expected model, rigid or floating "
                                        "(floating: every sun)"
                                      : "at most 4 readings (got '%.*s' too)",
                                (int)(q - p), p);
        gq_ls_supports r = {cfg->centripetal, 0, w, 0, 0.0, 0};
        if (w == GQ_LS_SUPPORTS_FLOATING)
            for (int j = 0; j < c->n_stages; j++) r.floating |= GQ_LS_FLOAT_BIT(j, GQ_MEMBER_SUN);
        if (w == cfg->supports.reading) r = cfg->supports;
        cfg->reach_supports[cfg->n_reach_supports++] = r;
        p = q;
    }
    int has = 0;   /* the static reading is always in the model class */
    for (int a = 0; a < cfg->n_reach_supports; a++)
        if (st_is_case_reading(cfg, &cfg->reach_supports[a])) has = 1;
    if (!has) {
        if (cfg->n_reach_supports >= 4)
            return gq_error_set(err, GQ_EINPUT, ini->path, en ? en->line : 0,
                                "loadshare.reachable_supports",
                                "at most 4 readings, the static reading included");
        cfg->reach_supports[cfg->n_reach_supports++] = cfg->supports;
    }
    return GQ_OK;
}

static int st_configure(gq_ini *ini, const gq_case *c, void **cfg, gq_error *err)
{
    gq_ls_static_cfg *x = gq_calloc(1, sizeof *x);
    if (!x) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare: out of memory");
    int rc = gq_ls_static_cfg_parse(ini, c, x, err);
    if (rc) { free(x); return rc; }
    *cfg = x;
    return GQ_OK;
}

static void st_cfg_free(void *cfg) { free(cfg); }

static int put(gq_results *res, int stage, const char *name, const char *unit, double v,
               gq_error *err)
{
    char key[GQ_KEY_LEN];
    snprintf(key, sizeof key, "loadshare_static.s%d_%s", stage + 1, name);
    return gq_results_put_scalar(res, key, unit, v, err);
}

/* Phases of stage j's sources only, as text. */
static void stage_phase_text(const gq_ls_interval *iv, const double *phi, int j, char *buf,
                             size_t n)
{
    gq_err_source src[GQ_ERR_MAX_SOURCES];
    double ph[GQ_ERR_MAX_SOURCES];
    int ns = 0;
    for (int a = 0; a < iv->nsrc; a++)
        if (iv->src[a].stage == j) { src[ns] = iv->src[a]; ph[ns] = phi[a]; ns++; }
    if (ns == 0) snprintf(buf, n, "no eccentricity");
    else gq_errors_phase_text(src, ns, ph, buf, n);
}

static int put_pair(gq_results *res, int stage, const char *name, double lo, double hi,
                    gq_error *err)
{
    char key[GQ_KEY_LEN];
    double v[2] = {lo, hi};
    snprintf(key, sizeof key, "loadshare_static.s%d_%s", stage + 1, name);
    return gq_results_put_vector(res, key, "-", 2, v, err);
}

static int put_text(gq_results *res, int stage, const char *name, const char *text,
                    gq_error *err)
{
    char key[GQ_KEY_LEN];
    snprintf(key, sizeof key, "loadshare_static.s%d_%s", stage + 1, name);
    return gq_results_put_text(res, key, text, err);
}

/* Phases of every source, as text. */
static void all_phase_text(const gq_ls_interval *iv, const double *phi, char *buf, size_t n)
{
    if (iv->nsrc == 0) snprintf(buf, n, "no eccentricity");
    else gq_errors_phase_text(iv->src, iv->nsrc, phi, buf, n);
}

/* The sets of every stage, accumulated over the support readings. */
typedef struct st_sets {
    double flo[GQ_MAX_STAGES], fhi[GQ_MAX_STAGES];     /* free: every torque of the range */
    double clo[GQ_MAX_STAGES], chi[GQ_MAX_STAGES];     /* conditioned, reached (inner) */
    double olo[GQ_MAX_STAGES], ohi[GQ_MAX_STAGES];     /* conditioned, rigorous (outer) */
    char falo[GQ_MAX_STAGES][800], fahi[GQ_MAX_STAGES][800];
    char calo[GQ_MAX_STAGES][900], cahi[GQ_MAX_STAGES][900];
    long nev[GQ_MAX_STAGES], nbox[GQ_MAX_STAGES];
    double e_c, e_lo, e_hi;                            /* the target's excess band */
    double tin[2], tout[2];                            /* admissible torques, inner and outer */
    char adm[1200];                                    /* the readings' admissibility */
} st_sets;

/* The torque range of the model class: torque_range, or the case's torque t0 when none is given. */
static void st_torque_range(const gq_ls_static_cfg *cfg, double t0, double *tmin, double *tmax)
{
    *tmin = cfg->torque_range_Nm[0];
    *tmax = cfg->torque_range_Nm[1];
    if (!(*tmin > 0) || !(*tmax >= *tmin)) *tmin = *tmax = t0;   /* no range given */
}

/* The support readings of the model class (reachable_supports; the case's
** static reading, *only, when none): their count, the array in *reads. */
static int st_readings(const gq_ls_static_cfg *cfg, const gq_ls_supports *only, const gq_ls_supports **reads)
{
    *reads = cfg->n_reach_supports > 0 ? cfg->reach_supports : only;
    return cfg->n_reach_supports > 0 ? cfg->n_reach_supports : 1;
}

/* The target band: stage t's coefficient at the case's inputs (the torque
** was fitted to the target) +- torque_target_precision, as an excess band
** z->e_lo .. z->e_hi. */
static int st_target_band(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                          const gq_kinematics *k, const gq_ls_static_cfg *cfg, int t, st_sets *z,
                          gq_error *err)
{
    gq_err_source src[GQ_ERR_MAX_SOURCES];
    double phi0[GQ_ERR_MAX_SOURCES];
    int nsrc = gq_errors_sources(&cfg->errors, src);
    for (int a = 0; a < nsrc; a++)
        phi0[a] = gq_errors_source_ecc((gq_errors *)&cfg->errors, &src[a])->phase_rad;
    z->e_c = gq_ls_static_max_at(c, m, s, k, cfg, t, phi0, cfg->positions_per_rev) - 1.0;
    z->e_lo = z->e_c - cfg->torque_target_precision;
    z->e_hi = z->e_c + cfg->torque_target_precision;
    if (!(z->e_lo > 0))
        return gq_error_set(err, GQ_EINPUT, c->model_path, 0, "loadshare.torque_target_precision",
                            "stage %d's coefficient at the case's inputs is %.6g: its excess is not "
                            "above the precision %g, so no band of torques reproduces it", t + 1,
                            1.0 + z->e_c, cfg->torque_target_precision);
    return GQ_OK;
}

/* The torques with which reading sr (called name) reproduces the calibration
** target (stage t, iv[t] its phase interval at the case's torque), into
** z->tin / z->tout and z->adm; *ta_lo_o, *ta_hi the reading's rigorous
** interval. 0 in *ok: the reading cannot reproduce the target. */
static int st_torque_band(const gq_case *c, const gq_model *m, const gq_ls_static *sr,
                          const gq_kinematics *k, const gq_ls_static_cfg *cfg, int t, const char *name,
                          double tmin, double tmax, gq_ls_interval *iv, st_sets *z, double *ta_lo_o,
                          double *ta_hi, int *ok, gq_error *err)
{
    double t0 = fabs(c->input_torque_Nm);
    size_t l = strlen(z->adm);
    *ok = 0;
    /* the torques that reproduce the target: hi_t is exact; lo_t' from the bound */
    *ta_hi = t0 * (iv[t].hi - 1.0) / z->e_lo;
    if (*ta_hi > tmax) *ta_hi = tmax;
    if (*ta_hi < tmin) {
        snprintf(z->adm + l, sizeof z->adm - l, "%s%s: not admissible (its largest stage %d coefficient "
                 "over every phase, %.6g at %.4g N m, reproduces the target's excess %.4g only at "
                 "%.3g N m or less, below torque_range %.4g N m)", l ? "; " : "", name, t + 1, iv[t].hi,
                 t0, z->e_lo, t0 * (iv[t].hi - 1.0) / z->e_lo, tmin);
        return GQ_OK;
    }
    int rc = gq_ls_static_phase_bound(c, m, sr, k, cfg, t, &iv[t], err);
    if (rc) return rc;
    z->nbox[t] += iv[t].bound_boxes;
    double ta_lo = t0 * (iv[t].lo - 1.0) / z->e_hi;
    *ta_lo_o = t0 * (iv[t].lo_outer - 1.0) / z->e_hi;
    if (*ta_lo_o < tmin) *ta_lo_o = tmin;
    if (ta_lo < tmin) ta_lo = tmin;
    if (*ta_lo_o < z->tout[0]) z->tout[0] = *ta_lo_o;
    if (*ta_hi > z->tout[1]) z->tout[1] = *ta_hi;
    if (ta_lo <= *ta_hi) {
        if (ta_lo < z->tin[0]) z->tin[0] = ta_lo;
        if (*ta_hi > z->tin[1]) z->tin[1] = *ta_hi;
    }
    snprintf(z->adm + l, sizeof z->adm - l, "%s%s: admissible, input torque %.4g .. %.4g N m reached "
             "(rigorous %.4g .. %.4g)", l ? "; " : "", name, ta_lo, *ta_hi, *ta_lo_o, *ta_hi);
    *ok = 1;
    return GQ_OK;
}

/* The conditioned sets under one support reading (sr, called name), stage
** t the calibration target, iv[] its phase intervals at the case's torque. */
static int st_condition(const gq_case *c, const gq_model *m, const gq_ls_static *sr,
                        const gq_kinematics *k, const gq_ls_static_cfg *cfg, int t, const char *name,
                        double tmin, double tmax, gq_ls_interval *iv, st_sets *z, gq_error *err)
{
    int ns = m->n_stages, ok = 0;
    double t0 = fabs(c->input_torque_Nm), ta_lo_o, ta_hi;
    int rc = st_torque_band(c, m, sr, k, cfg, t, name, tmin, tmax, iv, z, &ta_lo_o, &ta_hi, &ok, err);
    if (rc || !ok) return rc;
    char t2[512];
    for (int j = 0; j < ns; j++) {
        if (j == t) continue;
        if ((rc = gq_ls_static_phase_bound(c, m, sr, k, cfg, j, &iv[j], err))) return rc;
        z->nbox[j] += iv[j].bound_boxes;
        /* outer: every admissible input lies inside */
        double ends[2] = {ta_lo_o, ta_hi};
        for (int e = 0; e < 2; e++) {
            double lo = 1.0 + (iv[j].lo_outer - 1.0) * t0 / ends[e];
            double hi = 1.0 + (iv[j].hi - 1.0) * t0 / ends[e];
            if (lo < z->olo[j]) z->olo[j] = lo;
            if (hi > z->ohi[j]) z->ohi[j] = hi;
        }
        /* inner: evaluated admissible inputs, the extreme phase sets of t and j combined
        ** (stage j's sources from the second, every other source from the first) */
        double phi0[GQ_ERR_MAX_SOURCES];
        for (int a = 0; a < iv[j].nsrc; a++)
            phi0[a] = gq_errors_source_ecc((gq_errors *)&cfg->errors, &iv[j].src[a])->phase_rad;
        const double *cand[7][2] = {
            {iv[t].phase_hi_rad, iv[j].phase_lo_rad}, {iv[t].phase_lo_rad, iv[j].phase_hi_rad},
            {iv[j].phase_lo_rad, iv[j].phase_lo_rad}, {iv[j].phase_hi_rad, iv[j].phase_hi_rad},
            {iv[t].phase_hi_rad, iv[t].phase_hi_rad}, {iv[t].phase_lo_rad, iv[t].phase_lo_rad},
            {phi0, phi0}};
        for (int q = 0; q < 7; q++) {
            double ph[GQ_ERR_MAX_SOURCES];
            for (int a = 0; a < iv[j].nsrc; a++)
                ph[a] = iv[j].src[a].stage == j ? cand[q][1][a] : cand[q][0][a];
            double ft = gq_ls_static_max_at(c, m, sr, k, cfg, t, ph, cfg->positions_per_rev);
            double fj = gq_ls_static_max_at(c, m, sr, k, cfg, j, ph, cfg->positions_per_rev);
            if (!(ft - 1.0 > 0) || !isfinite(fj)) continue;
            double ta = t0 * (ft - 1.0) / z->e_hi, tb = t0 * (ft - 1.0) / z->e_lo;
            if (ta < tmin) ta = tmin;
            if (tb > tmax) tb = tmax;
            if (!(ta <= tb)) continue;   /* no torque of the range reproduces the target */
            double ts[2] = {ta, tb};
            for (int e = 0; e < 2; e++) {
                double v = 1.0 + (fj - 1.0) * t0 / ts[e], vt = 1.0 + (ft - 1.0) * t0 / ts[e];
                if (!(v < z->clo[j] || v > z->chi[j])) continue;
                all_phase_text(&iv[j], ph, t2, sizeof t2);
                char *dst = v < z->clo[j] ? z->calo[j] : z->cahi[j];
                if (v < z->clo[j]) z->clo[j] = v;
                if (v > z->chi[j]) z->chi[j] = v;
                snprintf(dst, 900, "supports %s, input torque %.4g N m (stage %d coefficient %.5g "
                         "there), phases %s", name, ts[e], t + 1, vt, t2);
            }
        }
    }
    return GQ_OK;
}

/* The intervals of every stage, over the phases at the case's supports and
** torque (sJ_max_phase_interval, with its rigorous outer bound
** sJ_max_phase_interval_outer) and over the model class: every support
** reading of reachable_supports, every torque of torque_range, every phase.
** Omega - 1 scales as 1/T exactly (W0 and T_s are proportional to T, the
** influence matrix S does not depend on it), so a torque is a scaling of the
** phase interval of each reading.
**   sJ_max_reachable_free: the model class as stated (every torque).
**   With a calibration target (torque_target, stage t, precision d): only
**   the inputs that reproduce it are the study's inputs. Stage t's
**   coefficient at the case's inputs, Omega_t0 (the torque was fitted to the
**   target), fixes the target excess e in [Omega_t0 - 1 - d, Omega_t0 - 1 + d];
**   phases phi and torque T reproduce it when (Omega_t(phi; T0) - 1) T0 / T
**   is in that band, so T in [T0 (lo_t - 1) / e_hi, T0 (hi_t - 1) / e_lo]
**   (intersected with torque_range; torque_admissible_Nm), and every other
**   stage j reaches sJ_max_reachable: the values of evaluated admissible
**   inputs (the extreme phase sets of t and j combined, each with its
**   admissible torques: an inner bound), and sJ_max_reachable_outer:
**   1 + (lo_j' - 1) T0 / T_max .. 1 + (hi_j - 1) T0 / T_min with hi exact,
**   lo' rigorous (gq_ls_static_phase_bound) and T_min from stage t's
**   rigorous lo' (every admissible input lies inside). A reading whose
**   rigorous torque interval is empty cannot reproduce the target and leaves
**   the admissible class (admissible_readings says so). Without a target,
**   sJ_max_reachable is the free set. */
static int st_intervals(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                        const gq_kinematics *k, const gq_ls_static_cfg *cfg, gq_results *res,
                        gq_error *err)
{
    int ns = m->n_stages, t = cfg->torque_target_stage - 1, rc = GQ_OK;
    if (t >= ns) t = -1;
    double t0 = fabs(c->input_torque_Nm), tmin, tmax;
    st_torque_range(cfg, t0, &tmin, &tmax);
    gq_ls_supports only = cfg->supports;
    const gq_ls_supports *reads;
    int nread = st_readings(cfg, &only, &reads);
    gq_ls_interval *iv = gq_calloc((size_t)ns, sizeof *iv);
    st_sets *z = gq_calloc(1, sizeof *z);
    if (!iv || !z) {
        free(iv);
        free(z);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare: out of memory");
    }
    char t1[512];
    for (int j = 0; j < ns; j++) {
        z->flo[j] = z->clo[j] = z->olo[j] = INFINITY;
        z->fhi[j] = z->chi[j] = z->ohi[j] = -INFINITY;
    }
    z->tin[0] = z->tout[0] = INFINITY;
    z->tin[1] = z->tout[1] = -INFINITY;
    if (t >= 0) rc = st_target_band(c, m, s, k, cfg, t, z, err);
    for (int r = 0; r < nread && !rc; r++) {
        const gq_ls_supports *sup = &reads[r];
        int is_static = st_is_case_reading(cfg, sup);
        const gq_ls_static *sr = s;
        gq_ls_static *own = NULL;
        if (!is_static) {
            if ((rc = gq_ls_static_alloc(c, m, sup, &own, err))) break;
            sr = own;
        }
        for (int j = 0; j < ns && !rc; j++) {
            rc = gq_ls_static_phase_interval(c, m, sr, k, cfg, j, &iv[j], err);
            iv[j].lo_outer = NAN;
            z->nev[j] += iv[j].n_eval;
        }
        char name[160];
        gq_ls_supports_name(sup, c->n_stages, name, sizeof name);
        for (int j = 0; j < ns && !rc; j++) {   /* the free set: every torque of the range */
            double lo = 1.0 + (iv[j].lo - 1.0) * t0 / tmax, hi = 1.0 + (iv[j].hi - 1.0) * t0 / tmin;
            if (lo < z->flo[j]) {
                z->flo[j] = lo;
                stage_phase_text(&iv[j], iv[j].phase_lo_rad, j, t1, sizeof t1);
                snprintf(z->falo[j], sizeof z->falo[j], "supports %s, input torque %.4g N m, phases %s",
                         name, tmax, t1);
            }
            if (hi > z->fhi[j]) {
                z->fhi[j] = hi;
                stage_phase_text(&iv[j], iv[j].phase_hi_rad, j, t1, sizeof t1);
                snprintf(z->fahi[j], sizeof z->fahi[j], "supports %s, input torque %.4g N m, phases %s",
                         name, tmin, t1);
            }
        }
        if (!rc && t >= 0) rc = st_condition(c, m, sr, k, cfg, t, name, tmin, tmax, iv, z, err);
        for (int j = 0; j < ns && !rc && is_static; j++) {   /* at the case's supports and torque */
            if ((rc = put_pair(res, j, "max_phase_interval", iv[j].lo, iv[j].hi, err))) break;
            stage_phase_text(&iv[j], iv[j].phase_lo_rad, j, t1, sizeof t1);
            if ((rc = put_text(res, j, "max_phase_interval_argmin", t1, err))) break;
            stage_phase_text(&iv[j], iv[j].phase_hi_rad, j, t1, sizeof t1);
            if ((rc = put_text(res, j, "max_phase_interval_argmax", t1, err))) break;
            if (isfinite(iv[j].lo_outer) &&
                ((rc = put_pair(res, j, "max_phase_interval_outer", iv[j].lo_outer, iv[j].hi, err)) ||
                 (rc = put(res, j, "bound_converged", "-", iv[j].bound_converged, err))))
                break;
        }
        gq_ls_static_free(own);
    }
    for (int j = 0; j < ns && !rc; j++) {
        if ((rc = put_pair(res, j, "max_reachable_free", z->flo[j], z->fhi[j], err)) ||
            (rc = put_text(res, j, "max_reachable_free_argmin", z->falo[j], err)) ||
            (rc = put_text(res, j, "max_reachable_free_argmax", z->fahi[j], err)) ||
            (rc = put(res, j, "interval_evaluations", "-", (double)z->nev[j], err)))
            break;
        if (t < 0) {   /* no calibration: the model class as stated */
            if ((rc = put_pair(res, j, "max_reachable", z->flo[j], z->fhi[j], err)) ||
                (rc = put_text(res, j, "max_reachable_argmin", z->falo[j], err)) ||
                (rc = put_text(res, j, "max_reachable_argmax", z->fahi[j], err)))
                break;
            continue;
        }
        if ((rc = put(res, j, "bound_boxes", "-", (double)z->nbox[j], err))) break;
        if (j == t || !(z->clo[j] <= z->chi[j])) continue;
        if ((rc = put_pair(res, j, "max_reachable", z->clo[j], z->chi[j], err)) ||
            (rc = put_pair(res, j, "max_reachable_outer", z->olo[j], z->ohi[j], err)) ||
            (rc = put_text(res, j, "max_reachable_argmin", z->calo[j], err)) ||
            (rc = put_text(res, j, "max_reachable_argmax", z->cahi[j], err)))
            break;
    }
    if (!rc && t >= 0) {
        char cond[700];
        snprintf(cond, sizeof cond, "admissible inputs reproduce the calibration target %s: stage %d's "
                 "coefficient at the case's inputs, %.6g (the input torque was fitted to the target), "
                 "+- %g (torque_target_precision), i.e. an excess over 1 in [%.6g, %.6g]; every other "
                 "stage's reachable set is conditioned on it", cfg->torque_target, t + 1, 1.0 + z->e_c,
                 cfg->torque_target_precision, z->e_lo, z->e_hi);
        rc = gq_results_put_text(res, "loadshare_static.reachable_condition", cond, err);
        if (!rc) rc = gq_results_put_text(res, "loadshare_static.admissible_readings", z->adm, err);
        if (!rc && z->tin[0] <= z->tin[1])
            rc = gq_results_put_vector(res, "loadshare_static.torque_admissible_Nm", "N m", 2, z->tin, err);
        if (!rc && z->tout[0] <= z->tout[1])
            rc = gq_results_put_vector(res, "loadshare_static.torque_admissible_outer_Nm", "N m", 2, z->tout,
                                       err);
    }
    free(iv);
    free(z);
    return rc;
}

/* The input torques of the admissible inputs (those that reproduce the
** calibration target, as st_intervals conditions the static sets) over the
** readings of reachable_supports: tin the torques evaluated admissible inputs
** reach, tout a rigorous superset (every admissible input's torque lies
** inside), both within torque_range; what each reading admits into adm.
** Without a target (torque_target_stage 0) or torque: tin = tout = NAN. */
int gq_ls_static_torque_window(const gq_case *c, const gq_model *m, const gq_ls_static_cfg *cfg,
                               double tin[2], double tout[2], char *adm, size_t nadm, gq_error *err)
{
    int t = cfg->torque_target_stage - 1, rc;
    tin[0] = tin[1] = tout[0] = tout[1] = NAN;
    if (adm && nadm) adm[0] = 0;
    if (t < 0 || t >= m->n_stages || !(fabs(c->input_torque_Nm) > 0)) return GQ_OK;
    double tmin, tmax;
    st_torque_range(cfg, fabs(c->input_torque_Nm), &tmin, &tmax);
    gq_kinematics k;
    if ((rc = gq_kinematics_from_case(c, m, &k, err))) return rc;
    gq_ls_supports only = cfg->supports;
    const gq_ls_supports *reads;
    int nread = st_readings(cfg, &only, &reads);
    gq_ls_interval *iv = gq_calloc((size_t)m->n_stages, sizeof *iv);
    st_sets *z = gq_calloc(1, sizeof *z);
    gq_ls_static *s = NULL;
    if (!iv || !z) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "loadshare: out of memory");
        goto out;
    }
    z->tin[0] = z->tout[0] = INFINITY;
    z->tin[1] = z->tout[1] = -INFINITY;
    if ((rc = gq_ls_static_alloc(c, m, &only, &s, err)) || (rc = st_target_band(c, m, s, &k, cfg, t, z, err)))
        goto out;
    for (int r = 0; r < nread && !rc; r++) {
        gq_ls_static *own = NULL;
        const gq_ls_static *sr = s;
        if (!st_is_case_reading(cfg, &reads[r])) {
            if ((rc = gq_ls_static_alloc(c, m, &reads[r], &own, err))) break;
            sr = own;
        }
        char name[160];
        gq_ls_supports_name(&reads[r], c->n_stages, name, sizeof name);
        double lo_o, hi;
        int ok;
        rc = gq_ls_static_phase_interval(c, m, sr, &k, cfg, t, &iv[t], err);
        if (!rc) rc = st_torque_band(c, m, sr, &k, cfg, t, name, tmin, tmax, iv, z, &lo_o, &hi, &ok, err);
        gq_ls_static_free(own);
    }
    if (!rc) {
        if (z->tin[0] <= z->tin[1]) { tin[0] = z->tin[0]; tin[1] = z->tin[1]; }
        if (z->tout[0] <= z->tout[1]) { tout[0] = z->tout[0]; tout[1] = z->tout[1]; }
        if (adm && nadm) snprintf(adm, nadm, "%s", z->adm);
    }
out:
    gq_ls_static_free(s);
    free(iv);
    free(z);
    return rc;
}

static int st_run(const gq_case *c, const gq_model *m, const void *cfgv, gq_results *res,
                  gq_error *err)
{
    const gq_ls_static_cfg *cfg = cfgv;
    if (!(fabs(c->input_torque_Nm) > 0))  /* e.g. a free-vibration benchmark */
        return gq_results_put_text(res, "loadshare_static.not_applicable",
                                   "the case has no input torque: no load to share", err);
    gq_kinematics k;
    int rc = gq_kinematics_from_case(c, m, &k, err);
    if (rc) return rc;
    gq_ls_supports sup = cfg->supports, fsup = {cfg->centripetal, 1, 0, 0, 0.0, 0};
    gq_ls_static *s = NULL, *fs = NULL;
    if ((rc = gq_ls_static_alloc(c, m, &sup, &s, err))) return rc;
    if ((rc = gq_ls_static_alloc(c, m, &fsup, &fs, err))) { gq_ls_static_free(s); return rc; }
    char text[1024];
    gq_ls_support_text(c, &sup, text, sizeof text);
    rc = gq_results_put_text(res, "loadshare_static.model_choice", text, err);
    if (!rc && cfg->torque_target[0]) {   /* the one load calibration (gearqual fit-torque) */
        char prov[400];
        snprintf(prov, sizeof prov, "input torque %.6g N m: the one load parameter fitted "
                 "(gearqual fit-torque) so that the check %s (role = calibration) is reproduced; "
                 "every other load-sharing coefficient is an independent prediction",
                 fabs(c->input_torque_Nm), cfg->torque_target);
        rc = gq_results_put_text(res, "loadshare_static.torque_calibration", prov, err);
    }
    for (int j = 0; j < m->n_stages && !rc; j++) {
        gq_ls_static_stage st, fst;
        if ((rc = gq_ls_static_sweep(c, m, s, &k, cfg, j, &st, err))) break;
        rc = gq_ls_static_sweep(c, m, fs, &k, cfg, j, &fst, err);
        free(fst.curve);
        if (rc) { free(st.curve); break; }
        int np = st.n_planets;
        char key[GQ_KEY_LEN], desc[160];
        const char *cols[1 + GQ_MAX_PLANETS];
        char names[1 + GQ_MAX_PLANETS][32];
        snprintf(names[0], sizeof names[0], "theta_c [deg]");
        for (int i = 0; i < np; i++) snprintf(names[1 + i], sizeof names[1 + i], "Omega_%d [-]", i + 1);
        for (int i = 0; i <= np; i++) cols[i] = names[i];
        snprintf(key, sizeof key, "loadshare_static.s%d_omega", j + 1);
        snprintf(desc, sizeof desc, "static load sharing coefficient per planet against the "
                 "carrier angle of stage %d (eq. 31)", j + 1);
        rc = gq_results_put(res, key, "-", desc, (int)st.ncurve, 1 + np, st.curve, cols, NULL, err);
        free(st.curve);
        if (rc) break;
        snprintf(key, sizeof key, "loadshare_static.s%d_planet_max", j + 1);
        if ((rc = gq_results_put_vector(res, key, "-", np, st.planet_max, err))) break;
        snprintf(key, sizeof key, "loadshare_static.s%d_planet_min", j + 1);
        if ((rc = gq_results_put_vector(res, key, "-", np, st.planet_min, err))) break;
        /* u_num of s_J_max: the sweep's discretisation by step halving (the maximum over every
        ** other position against all: the grid's error at h is about a third of that difference
        ** for a smooth peak, so the difference is conservative) and the solve's round-off (the
        ** torque balance, exact in exact arithmetic), in quadrature */
        double dh = st.omega_max - st.omega_max_half, rt = st.omega_max * st.torque_balance_rel;
        snprintf(key, sizeof key, "loadshare_static.u_num.s%d_max", j + 1);
        if ((rc = gq_results_put(res, key, "-",
                                 "numerical uncertainty of s_J_max: step halving of the carrier positions and the "
                                 "torque balance's round-off, in quadrature",
                                 1, 1, (double[]){ sqrt(dh * dh + rt * rt) }, NULL, NULL, err)))
            break;
        if ((rc = put(res, j, "max", "-", st.omega_max, err)) ||
            (rc = put(res, j, "min", "-", st.omega_min, err)) ||
            (rc = put(res, j, "bound", "-", st.bound, err)) ||
            (rc = put(res, j, "revs", "carrier rev", st.revs, err)) ||
            (rc = put(res, j, "positions", "-", (double)st.npos, err)) ||
            (rc = put(res, j, "torque_sun", "N m", s->torque_sun_Nm[j], err)) ||
            (rc = put(res, j, "torque_balance_rel", "-", st.torque_balance_rel, err)) ||
            (rc = put(res, j, "ring_sun_rel", "-", st.ring_sun_rel, err)) ||
            (rc = put(res, j, "max_floating_sun", "-", fst.omega_max, err)) ||
            /* a negative load: the linear model predicts loss of contact it does not represent */
            (rc = put(res, j, "contact_loss", "-", st.omega_min < 0, err)) ||
            (rc = put(res, j, "hunting_known", "-", gq_errors_hunting_revs(&cfg->errors, &k, j) > 0, err)))
            break;
    }
    if (!rc) rc = st_intervals(c, m, s, &k, cfg, res, err);
    gq_ls_static_free(s);
    gq_ls_static_free(fs);
    return rc;
}

const gq_analysis gq_analysis_loadshare_static = {
    "loadshare_static",
    "Static planet load sharing with manufacturing errors (A6)",
    st_configure,
    st_run,
    st_cfg_free,
};
