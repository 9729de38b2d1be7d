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
        if (sup->anisotropy == 0) snprintf(buf, n, "isotropic");
        else snprintf(buf, n, "anisotropy %.3g %%", 100.0 * sup->anisotropy);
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
static double isotropic_k(const gq_model *m, const gq_spring *sp, double a)
{
    if (sp->family != GQ_SPRING_CENTRAL_BEARING || sp->nnz != 1) return sp->k_N_per_m;
    int q = sp->idx[0], dir = m->coord_dir[q];
    if (dir != 0 && dir != 1) return sp->k_N_per_m;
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
                   : sup && sup->reading == GQ_LS_SUPPORTS_ISOTROPIC ? isotropic_k(m, sp, sup->anisotropy)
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
    char name[160], lateral[200];
    gq_ls_supports_name(sup, c->n_stages, name, sizeof name);
    if (sup && sup->reading == GQ_LS_SUPPORTS_RIGID)
        snprintf(lateral, sizeof lateral, "every lateral bearing rigid (sun, ring, carrier, planet "
                 "pins at 1e6 x the largest mesh stiffness)");
    else if (sup && sup->reading == GQ_LS_SUPPORTS_ISOTROPIC)
        snprintf(lateral, sizeof lateral, "lateral bearings of the sun, ring and carrier at kbar +/- "
                 "%.3g x (k_x - k_y) / 2 (kbar = (k_x + k_y) / 2 of the model; 0: isotropic), dashpots "
                 "from those; planet pins as in the model", sup->anisotropy);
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
    long n_eval;
} ls_eval;

static void ls_eval_free(ls_eval *v) { if (v) { free(v->E); free(v); } }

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
    if (v) v->E = gq_calloc((size_t)npos * ncls, sizeof *v->E);
    if (!v || !v->E || !Df || !Ds) { ls_eval_free(v); free(Df); free(Ds); return NULL; }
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
        for (int cl = 0; cl < ncls; cl++) v->E[(size_t)p * ncls + cl] = cexp(I * k->nu[cl] * th_in);
    }
    free(Df);
    free(Ds);
    return v;
}

/* max over positions and planets of Omega for phases phi[nsrc]. */
static double ls_eval_max(ls_eval *v, const double *phi)
{
    double complex B[GQ_MAX_PLANETS][GQ_ERR_MAX_CLASS];
    int np = v->np, ncls = v->ncls;
    memcpy(B, v->Afix, sizeof B);
    for (int a = 0; a < v->nsrc; a++) {
        double complex r = cexp(I * phi[a]);
        for (int i = 0; i < np; i++) B[i][v->cls[a]] += v->As[a][i] * r;
    }
    double best = -INFINITY;
    for (long p = 0; p < v->npos; p++) {
        const double complex *E = v->E + (size_t)p * ncls;
        for (int i = 0; i < np; i++) {
            double w = v->W0[i];
            for (int cl = 0; cl < ncls; cl++)
                w += creal(B[i][cl]) * creal(E[cl]) - cimag(B[i][cl]) * cimag(E[cl]);
            if (w > best) best = w;
        }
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
        gq_ls_supports r = {cfg->centripetal, 0, w, 0, 0.0};
        if (w == GQ_LS_SUPPORTS_FLOATING)
            for (int j = 0; j < c->n_stages; j++) r.floating |= GQ_LS_FLOAT_BIT(j, GQ_MEMBER_SUN);
        if (w == cfg->supports.reading) r = cfg->supports;
        cfg->reach_supports[cfg->n_reach_supports++] = r;
        p = q;
    }
    int has = 0;   /* the static reading is always in the model class */
    for (int a = 0; a < cfg->n_reach_supports; a++)
        if (cfg->reach_supports[a].reading == cfg->supports.reading &&
            cfg->reach_supports[a].floating == cfg->supports.floating)
            has = 1;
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

/* The intervals of stage j: over the phases at the case's supports and torque
** (sJ_max_phase_interval) and over the model class -- every support reading
** of reachable_supports, every torque of torque_range, every phase
** (sJ_max_reachable). Omega - 1 scales as 1/T exactly (W0 and T_s are
** proportional to T, the influence matrix S does not depend on it), so the
** torque range is two scalings of the phase interval of each reading. */
static int st_intervals(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                        const gq_kinematics *k, const gq_ls_static_cfg *cfg, int j,
                        gq_results *res, gq_error *err)
{
    gq_ls_interval iv;
    int rc = gq_ls_static_phase_interval(c, m, s, k, cfg, j, &iv, err);
    if (rc) return rc;
    char t1[512];
    if ((rc = put_pair(res, j, "max_phase_interval", iv.lo, iv.hi, err))) return rc;
    stage_phase_text(&iv, iv.phase_lo_rad, j, t1, sizeof t1);
    if ((rc = put_text(res, j, "max_phase_interval_argmin", t1, err))) return rc;
    stage_phase_text(&iv, iv.phase_hi_rad, j, t1, sizeof t1);
    if ((rc = put_text(res, j, "max_phase_interval_argmax", t1, err))) return rc;

    double t0 = fabs(c->input_torque_Nm), tmin = cfg->torque_range_Nm[0],
           tmax = cfg->torque_range_Nm[1];
    if (!(tmin > 0) || !(tmax >= tmin)) tmin = tmax = t0;   /* no range given */
    gq_ls_supports only = cfg->supports;
    int nread = cfg->n_reach_supports;
    const gq_ls_supports *reads = nread > 0 ? cfg->reach_supports : &only;
    if (nread <= 0) nread = 1;
    double rlo = INFINITY, rhi = -INFINITY;
    char alo[800] = "", ahi[800] = "";
    long nev = iv.n_eval;
    for (int r = 0; r < nread; r++) {
        const gq_ls_supports *sup = &reads[r];
        gq_ls_interval ir;
        const gq_ls_static *sr = s;
        gq_ls_static *own = NULL;
        if (sup->reading != cfg->supports.reading || sup->floating != cfg->supports.floating) {
            if ((rc = gq_ls_static_alloc(c, m, sup, &own, err))) return rc;
            sr = own;
            rc = gq_ls_static_phase_interval(c, m, sr, k, cfg, j, &ir, err);
            gq_ls_static_free(own);
            if (rc) return rc;
        } else {
            ir = iv;
        }
        nev += sr == s ? 0 : ir.n_eval;
        char name[160];
        gq_ls_supports_name(sup, c->n_stages, name, sizeof name);
        double lo = 1.0 + (ir.lo - 1.0) * t0 / tmax, hi = 1.0 + (ir.hi - 1.0) * t0 / tmin;
        if (lo < rlo) {
            rlo = lo;
            stage_phase_text(&ir, ir.phase_lo_rad, j, t1, sizeof t1);
            snprintf(alo, sizeof alo, "supports %s, input torque %.4g N m, phases %s", name, tmax, t1);
        }
        if (hi > rhi) {
            rhi = hi;
            stage_phase_text(&ir, ir.phase_hi_rad, j, t1, sizeof t1);
            snprintf(ahi, sizeof ahi, "supports %s, input torque %.4g N m, phases %s", name, tmin, t1);
        }
    }
    if ((rc = put_pair(res, j, "max_reachable", rlo, rhi, err)) ||
        (rc = put_text(res, j, "max_reachable_argmin", alo, err)) ||
        (rc = put_text(res, j, "max_reachable_argmax", ahi, err)) ||
        (rc = put(res, j, "interval_evaluations", "-", (double)nev, err)))
        return rc;
    return GQ_OK;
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
    gq_ls_supports sup = cfg->supports, fsup = {cfg->centripetal, 1, 0, 0, 0.0};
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
            (rc = put(res, j, "hunting_known", "-", gq_errors_hunting_revs(&cfg->errors, &k, j) > 0, err)) ||
            (rc = st_intervals(c, m, s, &k, cfg, j, res, err)))
            break;
    }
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
