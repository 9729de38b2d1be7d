/*
** support_fit.c -- the admissible support readings of the load-sharing model
** class: how far the x/y anisotropy of the central members' lateral bearings
** may be scaled before the case stops reproducing its frequency calibration.
** Driven by `gearqual fit-supports` (src/cli/cmd_fit_supports.c); like the
** torque fit (torque_fit.c) it is a calibration step and reads reference
** values, those of the checks with role = calibration, and nothing else.
**
** Why. The dynamic reachable sets are unions over support readings
** (dynamic_reachable_supports; a reading keeps each member's mean lateral
** stiffness kbar = (k_x + k_y) / 2 and scales its half-difference
** dk = (k_x - k_y) / 2 by A). The torque is admitted only where it
** reproduces its calibration target; by the same rule a support reading is
** admitted only where it reproduces the frequency calibration: every check
** with role = calibration that the case passes with its own supports must
** still pass (the case's own check engine, gq_check_run, on the modal and
** calibration analyses: the frequencies, mode shapes, multiplicities, and
** the calibrated parameters inside their bounds).
**
** Method. A family is a member mask (every sun, ring and carrier, or one of
** them in every stage) and a direction (A < 1 toward isotropic, A > 1 more
** anisotropic). A is searched in hundredths, outward from the model (A = 1,
** admissible by definition of the baseline): steps of `step` hundredths
** until the first inadmissible A or the limit, then bisection between the
** last admissible and the first inadmissible hundredth to one hundredth.
** The result is the end of the connected admissible interval that contains
** the model, as sampled: a gap of inadmissible A narrower than the step
** between admissible samples is not seen (the bisection assumes one change
** of verdict inside the last step). An A that makes a scaled stiffness
** kbar - A |dk| <= 0 is inadmissible (no bearing is negative).
**
** Each evaluation is the case's model.ini (held in memory) with the scaled
** stage.J k_?x / k_?y values (%.17g, exact round trip), parsed as a case,
** built, and the modal and calibration analyses and their checks run:
** exactly what `gearqual run COPY --only modal,calibration` on a copy with
** those values does, without writing a package. The posterior campaign
** (u_input.ini) is not applied: it belongs to the case's own model.ini.
** Pure: no I/O.
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_analysis.h"
#include "gq_check.h"
#include "gq_loadshare.h"

static const char *const SF_MEMBER[4] = {"sun", "planet", "ring", "carrier"};
static const char *const SF_KEYS[4][2] = {{"k_sx", "k_sy"}, {NULL, NULL}, {"k_rx", "k_ry"}, {"k_cx", "k_cy"}};

static void pair_of(const gq_case *c, int j, int mem, double *kx, double *ky)
{
    const gq_stage_case *s = &c->stage[j];
    *kx = mem == GQ_MEMBER_SUN ? s->k_sx : mem == GQ_MEMBER_RING ? s->k_rx : s->k_cx;
    *ky = mem == GQ_MEMBER_SUN ? s->k_sy : mem == GQ_MEMBER_RING ? s->k_ry : s->k_cy;
}

int gq_ls_supports_apply_ini(gq_ini *ini, const gq_case *c0, unsigned members, double a, int *positive,
                             gq_error *err)
{
    *positive = 1;
    for (int j = 0; j < c0->n_stages; j++) {
        char sec[32];
        snprintf(sec, sizeof sec, "stage.%d", j + 1);
        for (int mem = 0; mem < 4; mem++) {
            if (mem == GQ_MEMBER_PLANET) continue;
            double kx, ky, s = (!members || (members & GQ_LS_ANISO_BIT(mem))) ? a : 1.0;
            pair_of(c0, j, mem, &kx, &ky);
            double kbar = 0.5 * (kx + ky), dk = 0.5 * (kx - ky);
            double nx = s == 1.0 ? kx : kbar + s * dk, ny = s == 1.0 ? ky : kbar - s * dk;
            if (dk != 0 && !(nx > 0 && ny > 0)) *positive = 0;
            char v[40];
            int rc;
            snprintf(v, sizeof v, "%.17g", nx);
            if ((rc = gq_ini_set(ini, sec, SF_KEYS[mem][0], v, err))) return rc;
            snprintf(v, sizeof v, "%.17g", ny);
            if ((rc = gq_ini_set(ini, sec, SF_KEYS[mem][1], v, err))) return rc;
        }
    }
    return GQ_OK;
}

struct gq_ls_supfit {
    gq_ini *ini;                /* the case's model.ini (not owned); rewritten by each evaluation */
    char case_dir[1100];
    const gq_expected *x;
    gq_case *c0;                /* the case as read */
    int n_target;               /* calibration checks passed by the case's own supports */
    char (*target)[GQ_KEY_LEN];
    int n_eval;
};

/* Run modal + calibration on the ini as it stands; *pass[i] for every
** calibration check (ids into ids[], count *n); the caller frees ids. */
static int sf_run(gq_ls_supfit *f, gq_checks **out, gq_error *err)
{
    static const char *const names[2] = {"modal", "calibration"};
    const gq_analysis *an[2];
    void *cfg[2] = {NULL, NULL};
    gq_case *c = NULL;
    gq_model *m = NULL;
    gq_results *res = gq_results_alloc();
    int rc = res ? GQ_OK : gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "support fit: out of memory");
    *out = NULL;
    for (int i = 0; i < 2 && !rc; i++)
        if (!(an[i] = gq_analysis_find(names[i])))
            rc = gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "support fit: no %s analysis", names[i]);
    if (!rc) rc = gq_case_parse(f->ini, f->case_dir, &c, err);
    for (int i = 0; i < 2 && !rc; i++)
        if (an[i]->configure) rc = an[i]->configure(f->ini, c, &cfg[i], err);
    if (!rc) rc = gq_model_build(c, &m, err);
    for (int i = 0; i < 2 && !rc; i++) {
        gq_results *priv = gq_results_alloc();
        if (!priv) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "support fit: out of memory"); break; }
        int arc = an[i]->run(c, m, cfg[i], priv, err);
        if (!arc) rc = gq_results_merge(res, priv, err);
        else rc = arc;
        gq_results_free(priv);
    }
    if (!rc) rc = gq_check_run(f->x, res, "modal,calibration", out, err);
    f->n_eval++;
    for (int i = 0; i < 2; i++)
        if (an[i] && an[i]->cfg_free) an[i]->cfg_free(cfg[i]);
    gq_results_free(res);
    gq_model_free(m);
    gq_case_free(c);
    return rc;
}

int gq_ls_supfit_alloc(gq_ini *ini, const char *case_dir, const gq_expected *x, gq_ls_supfit **out,
                       gq_error *err)
{
    *out = NULL;
    gq_ls_supfit *f = calloc(1, sizeof *f);
    if (!f) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "support fit: out of memory");
    f->ini = ini;
    f->x = x;
    snprintf(f->case_dir, sizeof f->case_dir, "%s", case_dir);
    gq_checks *k = NULL;
    int rc = gq_case_parse(ini, case_dir, &f->c0, err);
    if (!rc) rc = sf_run(f, &k, err);
    if (!rc && !(f->target = calloc((size_t)(k->n ? k->n : 1), sizeof *f->target)))
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "support fit: out of memory");
    for (int i = 0; !rc && i < k->n; i++)
        if (k->c[i].role == GQ_ROLE_CALIBRATION && k->c[i].verdict == GQ_VERDICT_PASS)
            snprintf(f->target[f->n_target++], GQ_KEY_LEN, "%s", k->c[i].id);
    if (!rc && f->n_target == 0)
        rc = gq_error_set(err, GQ_EINPUT, x->path, 0, NULL,
                          "the case passes no check with role = calibration of the modal or calibration "
                          "analyses: nothing defines an admissible support");
    gq_checks_free(k);
    if (rc) { gq_ls_supfit_free(f); return rc; }
    *out = f;
    return GQ_OK;
}

void gq_ls_supfit_free(gq_ls_supfit *f)
{
    if (!f) return;
    gq_case_free(f->c0);
    free(f->target);
    free(f);
}

int gq_ls_supfit_n_targets(const gq_ls_supfit *f) { return f->n_target; }
const char *gq_ls_supfit_target(const gq_ls_supfit *f, int i) { return f->target[i]; }
int gq_ls_supfit_n_evals(const gq_ls_supfit *f) { return f->n_eval; }
const gq_case *gq_ls_supfit_case(const gq_ls_supfit *f) { return f->c0; }

int gq_ls_supfit_eval(gq_ls_supfit *f, unsigned members, double a, int *admissible, char *lost, size_t nlost,
                      gq_error *err)
{
    *admissible = 0;
    if (lost && nlost) lost[0] = 0;
    int positive = 1, rc = gq_ls_supports_apply_ini(f->ini, f->c0, members, a, &positive, err);
    gq_checks *k = NULL;
    if (!rc && !positive) {
        if (lost && nlost) snprintf(lost, nlost, "a bearing stiffness <= 0");
    } else if (!rc && !(rc = sf_run(f, &k, err))) {
        int bad = 0;
        for (int t = 0; t < f->n_target; t++) {
            int ok = 0;
            for (int i = 0; i < k->n; i++)
                if (strcmp(k->c[i].id, f->target[t]) == 0) ok = k->c[i].verdict == GQ_VERDICT_PASS;
            if (ok) continue;
            if (lost && nlost) {
                size_t l = strlen(lost);
                snprintf(lost + l, nlost - l, "%s%s", bad ? ", " : "", f->target[t]);
            }
            bad++;
        }
        *admissible = bad == 0;
    }
    gq_checks_free(k);
    int rc2 = gq_ls_supports_apply_ini(f->ini, f->c0, 0, 1.0, &positive, err);   /* the case's values back */
    return rc ? rc : rc2;
}

int gq_ls_supfit_extreme(gq_ls_supfit_pred pred, void *user, int dir, int limit_pct, int step_pct,
                         gq_ls_supfit_result *out, gq_error *err)
{
    memset(out, 0, sizeof *out);
    out->first_out_pct = -1;
    if ((dir != 1 && dir != -1) || step_pct < 1 || (dir < 0 ? limit_pct >= 100 || limit_pct < 0 : limit_pct <= 100))
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL,
                            "support fit: direction %d, limit %d, step %d: the limit must lie beyond 100 "
                            "hundredths in the direction, the step >= 1", dir, limit_pct, step_pct);
    int in = 100, rc, adm;
    char lost[sizeof out->lost];
    for (int a = 100 + dir * step_pct;; a += dir * step_pct) {
        if (dir * (a - limit_pct) > 0) a = limit_pct;
        if ((rc = pred(user, a, &adm, lost, sizeof lost, err))) return rc;
        out->n_eval++;
        if (!adm) {
            out->first_out_pct = a;
            snprintf(out->lost, sizeof out->lost, "%s", lost);
            break;
        }
        in = a;
        if (a == limit_pct) break;
    }
    while (out->first_out_pct >= 0 && abs(out->first_out_pct - in) > 1) {
        int mid = (in + out->first_out_pct) / 2;
        if ((rc = pred(user, mid, &adm, lost, sizeof lost, err))) return rc;
        out->n_eval++;
        if (adm) in = mid;
        else {
            out->first_out_pct = mid;
            snprintf(out->lost, sizeof out->lost, "%s", lost);
        }
    }
    out->extreme_pct = in;
    return GQ_OK;
}

typedef struct { gq_ls_supfit *f; unsigned members; } sf_user;

static int sf_pred(void *user, int a_pct, int *admissible, char *lost, size_t nlost, gq_error *err)
{
    sf_user *u = user;
    return gq_ls_supfit_eval(u->f, u->members, a_pct / 100.0, admissible, lost, nlost, err);
}

int gq_ls_supfit_family(gq_ls_supfit *f, unsigned members, int dir, int limit_pct, int step_pct,
                        gq_ls_supfit_result *out, gq_error *err)
{
    sf_user u = {f, members};
    return gq_ls_supfit_extreme(sf_pred, &u, dir, limit_pct, step_pct, out, err);
}

const char *gq_ls_supfit_member_word(unsigned members)
{
    for (int a = 0; a < 4; a++)
        if (members == GQ_LS_ANISO_BIT(a) && a != GQ_MEMBER_PLANET) return SF_MEMBER[a];
    return "anisotropy";
}
