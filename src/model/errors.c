/*
** errors.c -- the manufacturing-error model of the load-sharing analyses
** (Xiao et al. 2018 eq. 24-26): eccentricities of sun, planets, ring and
** carrier and the planet pin-hole position errors, turned into the equivalent
** mesh-line displacement error Delta_n of every mesh as the members rotate;
** the kinematics with the rings held; the hunting period of the errors; the
** [errors.J] sections of model.ini. Pure: no I/O.
**
** Each error is a centre offset d of a member; its mesh-line equivalent is the
** projection on the translational part of the mesh's line vector b (eq. 8, 9):
** Delta_n = -b_n . d, so that delta_e = b_n . q - Delta_n = b_n . (q + d)
** (eq. 26). A rotating offset d = E (cos phi, sin phi), phi = beta + nu theta,
** projects to Re(-E e^{i beta} (b_x - i b_y) e^{i nu theta}): one phasor per
** error class (gq_loadshare.h).
*/
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "gq_loadshare.h"

/* ----------------------------------------------------------- kinematics */

static long gcd_l(long a, long b)
{
    if (a < 0) a = -a;
    if (b < 0) b = -b;
    while (b) { long t = a % b; a = b; b = t; }
    return a;
}

static long lcm_l(long a, long b)
{
    if (a == 0 || b == 0) return 0;
    return a / gcd_l(a, b) * b;
}

int gq_kinematics_from_case(const gq_case *c, const gq_model *m, gq_kinematics *k,
                            gq_error *err)
{
    memset(k, 0, sizeof *k);
    k->n_stages = c->n_stages;
    k->input_rad_s = c->input_speed_rad_s;
    double sun_abs = 1.0;   /* sun of stage 1: one rad per input rad */
    for (int j = 0; j < c->n_stages; j++) {
        const gq_stage_case *s = &c->stage[j];
        if (!(s->r_s_m > 0) || !(s->r_p_m > 0) || !(s->r_r_m > 0)) {
            char key[48];
            snprintf(key, sizeof key, "stage.%d.r_s", j + 1);
            return gq_error_set(err, GQ_EINPUT, c->model_path, 0, key,
                                "load sharing needs positive base radii r_s, r_p, r_r");
        }
        int geo = s->geom.present && s->geom.sun.z > 0 && s->geom.planet.z > 0 &&
                  s->geom.ring.z > 0;
        if (geo) {
            k->z_s[j] = s->geom.sun.z;
            k->z_p[j] = s->geom.planet.z;
            k->z_r[j] = s->geom.ring.z;
        }
        double zr_zs = geo ? (double)k->z_r[j] / k->z_s[j] : s->r_r_m / s->r_s_m;
        double zs_zp = geo ? (double)k->z_s[j] / k->z_p[j] : s->r_s_m / s->r_p_m;
        double ratio = 1.0 + zr_zs;               /* sun / carrier, ring held */
        k->carrier[j] = sun_abs / ratio;
        k->sun_rel[j] = sun_abs - k->carrier[j];  /* = carrier * z_r / z_s */
        k->ring_rel[j] = -k->carrier[j];
        k->planet_rel[j] = -k->sun_rel[j] * zs_zp; /* = -carrier * z_r / z_p */
        if (geo)
            k->mesh_cycles[j] = k->z_s[j] * k->sun_rel[j] / (2.0 * GQ_PI);
        else if (m && m->f_mesh_hz[j] > 0 && k->input_rad_s > 0)
            k->mesh_cycles[j] = m->f_mesh_hz[j] / k->input_rad_s;
        k->n_planets[j] = s->n_planets;
        for (int i = 0; i < s->n_planets && i < GQ_MAX_PLANETS; i++)
            k->psi_rad[j][i] = s->psi_rad[i];
        k->nu[1 + 3 * j] = k->sun_rel[j];
        k->nu[2 + 3 * j] = k->ring_rel[j];
        k->nu[3 + 3 * j] = k->planet_rel[j];
        sun_abs = k->carrier[j];                  /* drives the next sun (eq. 13) */
    }
    k->nu[0] = 0.0;
    return GQ_OK;
}

double gq_errors_hunting_revs(const gq_errors *e, const gq_kinematics *k, int j)
{
    const gq_stage_errors *s = &e->stage[j];
    int np = 0;
    for (int i = 0; i < GQ_MAX_PLANETS; i++)
        if (s->planet[i].e_m != 0) np = 1;
    int sun = s->sun.e_m != 0, ring = s->ring.e_m != 0;
    if (!sun && !np) return 1.0;  /* ring: one per carrier rev; constant errors: any */
    if (k->z_s[j] <= 0) return 0.0;
    long h = 1;
    if (sun) h = lcm_l(h, k->z_s[j] / gcd_l(k->z_s[j], k->z_r[j]));
    if (np) h = lcm_l(h, k->z_p[j] / gcd_l(k->z_p[j], k->z_r[j]));
    (void)ring;
    return (double)h;
}

/* ------------------------------------------------------------- phasors */

/* Coefficient of coordinate idx in mesh n's b (0 when absent). */
static double bcoef(const gq_mesh *ms, int idx)
{
    for (int a = 0; a < ms->nnz; a++)
        if (ms->idx[a] == idx) return ms->coef[a];
    return 0.0;
}

/* Phasors d[ncls] of mesh n. */
static void mesh_phasors(const gq_errors *e, const gq_model *m, const gq_kinematics *k,
                         int n, double complex *d)
{
    int ncls = GQ_ERR_NCLASS(m->n_stages);
    {
        const gq_mesh *ms = &m->mesh[n];
        for (int cl = 0; cl < ncls; cl++) d[cl] = 0;
        int j = ms->stage, i = ms->planet;
        if (j >= e->n_stages) return;
        const gq_stage_errors *s = &e->stage[j];

        /* the central member of this mesh: sun (eq. 8) or ring (eq. 9) */
        int ic = ms->kind == GQ_MESH_SUN ? gq_model_idx_sun(m, j) : gq_model_idx_ring(m, j);
        const gq_ecc *ec = ms->kind == GQ_MESH_SUN ? &s->sun : &s->ring;
        int cl = ms->kind == GQ_MESH_SUN ? 1 + 3 * j : 2 + 3 * j;
        double bx = bcoef(ms, ic), by = bcoef(ms, ic + 1);
        d[cl] += -ec->e_m * cexp(I * ec->phase_rad) * (bx - I * by);

        /* the planet: its eccentricity turns with it relative to the carrier */
        int ip = gq_model_idx_planet(m, j, i);
        double b_xi = bcoef(ms, ip), b_eta = bcoef(ms, ip + 1); /* xi, eta */
        const gq_ecc *ep = &s->planet[i];
        d[3 + 3 * j] += -ep->e_m * cexp(I * ep->phase_rad) * (b_xi - I * b_eta);

        /* pin-hole error and carrier eccentricity: fixed in the carrier frame.
        ** The carrier offset E_c (cos beta_c, sin beta_c) in x, y moves pin i
        ** by its radial and tangential components at psi_i (as x_c, y_c do
        ** in eq. 10). */
        double dr = s->pin_r_m[i], dt = s->pin_t_m[i];
        d[0] += -(b_xi * dr + b_eta * dt);
        /* the carrier's part as the phasor -E_c e^{i (beta_c - psi_i)} (b_xi - i b_eta):
        ** its real part is the same offset (class 0 does not turn, only Re counts),
        ** and it is linear in e^{i beta_c}, as gq_errors_phasors_split needs */
        if (s->carrier.e_m != 0)
            d[0] += -s->carrier.e_m * cexp(I * (s->carrier.phase_rad - k->psi_rad[j][i])) * (b_xi - I * b_eta);
    }
}

void gq_errors_phasors(const gq_errors *e, const gq_model *m, const gq_kinematics *k,
                       double complex *D)
{
    int ncls = GQ_ERR_NCLASS(m->n_stages);
    for (int n = 0; n < m->n_mesh; n++) mesh_phasors(e, m, k, n, D + (size_t)n * ncls);
}

void gq_errors_eval(const double complex *D, const double *nu, int ncls, int n_mesh,
                    double theta_in_rad, double *delta_m, double *ddelta_m_per_rad)
{
    /* real arithmetic: Re(D e^{i a}) = Dr cos a - Di sin a and
    ** Re(i nu D e^{i a}) = -nu (Dr sin a + Di cos a) */
    double cr[GQ_ERR_MAX_CLASS], sr[GQ_ERR_MAX_CLASS];
    for (int cl = 0; cl < ncls; cl++) {
        double a = nu[cl] * theta_in_rad;
        cr[cl] = cos(a);
        sr[cl] = sin(a);
    }
    for (int n = 0; n < n_mesh; n++) {
        const double complex *d = D + (size_t)n * ncls;
        double v = 0, dv = 0;
        for (int cl = 0; cl < ncls; cl++) {
            double dr = creal(d[cl]), di = cimag(d[cl]);
            v += dr * cr[cl] - di * sr[cl];
            dv -= nu[cl] * (dr * sr[cl] + di * cr[cl]);
        }
        if (delta_m) delta_m[n] = v;
        if (ddelta_m_per_rad) ddelta_m_per_rad[n] = dv;
    }
}

void gq_errors_mesh(const gq_errors *e, const gq_model *m, const gq_kinematics *k,
                    double theta_in_rad, double *delta_m, double *ddelta_m_per_rad)
{
    int ncls = GQ_ERR_NCLASS(m->n_stages);
    double complex D[GQ_ERR_MAX_CLASS];
    double complex rot[GQ_ERR_MAX_CLASS];
    for (int cl = 0; cl < ncls; cl++) rot[cl] = cexp(I * k->nu[cl] * theta_in_rad);
    for (int n = 0; n < m->n_mesh; n++) {
        mesh_phasors(e, m, k, n, D);
        double v = 0, dv = 0;
        for (int cl = 0; cl < ncls; cl++) {
            double complex z = D[cl] * rot[cl];
            v += creal(z);
            dv += creal(I * k->nu[cl] * z);
        }
        if (delta_m) delta_m[n] = v;
        if (ddelta_m_per_rad) ddelta_m_per_rad[n] = dv;
    }
}

/* --------------------------------------------------------------- sources */

int gq_errors_sources(const gq_errors *e, gq_err_source *src)
{
    int n = 0;
    for (int j = 0; j < e->n_stages; j++) {
        const gq_stage_errors *s = &e->stage[j];
        if (s->sun.e_m != 0) src[n++] = (gq_err_source){j, GQ_ERR_SRC_SUN, -1, 1 + 3 * j};
        if (s->ring.e_m != 0) src[n++] = (gq_err_source){j, GQ_ERR_SRC_RING, -1, 2 + 3 * j};
        if (s->carrier.e_m != 0) src[n++] = (gq_err_source){j, GQ_ERR_SRC_CARRIER, -1, 0};
        for (int i = 0; i < GQ_MAX_PLANETS; i++)
            if (s->planet[i].e_m != 0) src[n++] = (gq_err_source){j, GQ_ERR_SRC_PLANET, i, 3 + 3 * j};
    }
    return n;
}

gq_ecc *gq_errors_source_ecc(gq_errors *e, const gq_err_source *s)
{
    gq_stage_errors *st = &e->stage[s->stage];
    switch (s->member) {
    case GQ_ERR_SRC_SUN: return &st->sun;
    case GQ_ERR_SRC_RING: return &st->ring;
    case GQ_ERR_SRC_CARRIER: return &st->carrier;
    default: return &st->planet[s->planet];
    }
}

void gq_errors_set_phases(gq_errors *e, const gq_err_source *src, int n, const double *phase_rad)
{
    for (int a = 0; a < n; a++) gq_errors_source_ecc(e, &src[a])->phase_rad = phase_rad[a];
}

void gq_errors_phasors_split(const gq_errors *e, const gq_model *m, const gq_kinematics *k,
                             const gq_err_source *src, int n, double complex *D_fixed,
                             double complex *D_src)
{
    size_t blk = (size_t)m->n_mesh * GQ_ERR_NCLASS(m->n_stages);
    /* the phasors are linear in E exp(i beta) of each source (eq. 24-25):
    ** D_src[s] is the phasor of source s alone at phase 0 */
    gq_errors fixed = *e;
    for (int a = 0; a < n; a++) gq_errors_source_ecc(&fixed, &src[a])->e_m = 0;
    gq_errors_phasors(&fixed, m, k, D_fixed);
    for (int a = 0; a < n; a++) {
        gq_errors one;
        memset(&one, 0, sizeof one);
        one.n_stages = e->n_stages;
        gq_ecc *x = gq_errors_source_ecc(&one, &src[a]);
        x->e_m = gq_errors_source_ecc((gq_errors *)e, &src[a])->e_m;
        x->phase_rad = 0;
        gq_errors_phasors(&one, m, k, D_src + (size_t)a * blk);
    }
}

void gq_errors_phase_text(const gq_err_source *src, int n, const double *phase_rad,
                          char *buf, size_t len)
{
    static const char *const word[] = {"sun", "ring", "carrier", "planets"};
    size_t l = 0;
    buf[0] = 0;
    int last_stage = -1, last_member = -1;
    for (int a = 0; a < n && l + 1 < len; a++) {
        double deg = fmod(phase_rad[a] * 180.0 / GQ_PI, 360.0);
        if (deg < 0) deg += 360.0;
        if (deg >= 359.5) deg = 0;
        const char *sep = "";
        char head[32] = "";
        if (src[a].stage != last_stage) {
            snprintf(head, sizeof head, "%ss%d %s ", a ? "; " : "", src[a].stage + 1,
                     word[src[a].member]);
        } else if (src[a].member != last_member) {
            snprintf(head, sizeof head, ", %s ", word[src[a].member]);
        } else {
            sep = "/";
        }
        int w = snprintf(buf + l, len - l, "%s%s%.0f", head, sep, deg);
        if (w < 0) break;
        l += (size_t)w < len - l ? (size_t)w : len - l - 1;
        last_stage = src[a].stage;
        last_member = src[a].member;
    }
    if (l + 5 < len) snprintf(buf + l, len - l, " deg");
}

/* --------------------------------------------------------------- parsing */

/* Line of the first spelling of base key in section (for list-length errors). */
static int key_line(const gq_ini *ini, const char *sec, const char *base)
{
    static const char *const suf[] = {"", "_m", "_mm", "_um", "_rad", "_deg", NULL};
    char key[96];
    for (int a = 0; suf[a]; a++) {
        snprintf(key, sizeof key, "%s%s", base, suf[a]);
        const gq_ini_entry *en = gq_ini_find(ini, sec, key);
        if (en) return en->line;
    }
    return 0;
}

/* One value for every planet, or one per planet. */
static int get_planet_list(gq_ini *ini, const char *sec, const char *base, gq_dim dim,
                           int flags, int np, double *out, gq_error *err)
{
    double v[GQ_MAX_PLANETS + 1];
    int n = 0;
    int rc = gq_ini_get_reals(ini, sec, base, dim, flags, GQ_MAX_PLANETS + 1, v, &n, err);
    if (rc) return rc;
    if (n == 0) return GQ_OK;
    if (n != 1 && n != np) {
        char key[96];
        snprintf(key, sizeof key, "%s.%s", sec, base);
        return gq_error_set(err, GQ_EINPUT, ini->path, key_line(ini, sec, base), key,
                            "give one value for all planets or one per planet (%d), not %d",
                            np, n);
    }
    for (int i = 0; i < np; i++) out[i] = v[n == 1 ? 0 : i];
    return GQ_OK;
}

int gq_errors_parse(gq_ini *ini, const gq_case *c, gq_errors *e, gq_error *err)
{
    memset(e, 0, sizeof *e);
    e->n_stages = c->n_stages;
    for (int j = 0; j < c->n_stages; j++) {
        char sec[32];
        snprintf(sec, sizeof sec, "errors.%d", j + 1);
        gq_stage_errors *s = &e->stage[j];
        int np = c->stage[j].n_planets;
        int rc;
        if ((rc = gq_ini_get_real(ini, sec, "e_s", GQ_DIM_LENGTH, GQ_NONNEG, 0, &s->sun.e_m, err)) ||
            (rc = gq_ini_get_real(ini, sec, "phase_s", GQ_DIM_ANGLE, 0, 0, &s->sun.phase_rad, err)) ||
            (rc = gq_ini_get_real(ini, sec, "e_r", GQ_DIM_LENGTH, GQ_NONNEG, 0, &s->ring.e_m, err)) ||
            (rc = gq_ini_get_real(ini, sec, "phase_r", GQ_DIM_ANGLE, 0, 0, &s->ring.phase_rad, err)) ||
            (rc = gq_ini_get_real(ini, sec, "e_c", GQ_DIM_LENGTH, GQ_NONNEG, 0, &s->carrier.e_m, err)) ||
            (rc = gq_ini_get_real(ini, sec, "phase_c", GQ_DIM_ANGLE, 0, 0, &s->carrier.phase_rad, err)))
            return rc;
        double ep[GQ_MAX_PLANETS] = {0}, php[GQ_MAX_PLANETS] = {0};
        if ((rc = get_planet_list(ini, sec, "e_p", GQ_DIM_LENGTH, GQ_NONNEG, np, ep, err)) ||
            (rc = get_planet_list(ini, sec, "phase_p", GQ_DIM_ANGLE, 0, np, php, err)) ||
            (rc = get_planet_list(ini, sec, "pin_r", GQ_DIM_LENGTH, 0, np, s->pin_r_m, err)) ||
            (rc = get_planet_list(ini, sec, "pin_t", GQ_DIM_LENGTH, 0, np, s->pin_t_m, err)))
            return rc;
        for (int i = 0; i < np; i++) {
            s->planet[i].e_m = ep[i];
            s->planet[i].phase_rad = php[i];
        }
    }
    return GQ_OK;
}
