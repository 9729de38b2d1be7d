/*
** torque_fit.c -- the one load calibration of the load-sharing analyses:
** the input torque, which Xiao et al. (2018) do not give, fitted so that one
** static load-sharing coefficient (eq. 31) equals its reference, and the
** rewrite of model.ini's [system] input_torque line. Driven by
** `gearqual fit-torque` (src/cli/cmd_fit_torque.c), the only place besides
** `gearqual calibrate` that reads a reference value; every other
** coefficient stays an independent prediction.
**
** Method. In the static model K q = F + sum_n k_n b_n Delta_n (eq. 26-28)
** the loads without errors W0 and the sun torque T_s are proportional to the
** input torque T, while the load changes caused by the errors (S Delta) do
** not depend on it. Hence Omega_i - 1 = N r_s (S Delta)_i / T_s scales as
** 1/T exactly, at every position and for every phase, and so does its
** maximum over the sweep: T = T0 (Omega(T0) - 1) / (Omega* - 1). The fitted
** torque is verified by a second factorisation and sweep at T.
** Pure: no I/O.
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_ini.h"
#include "gq_loadshare.h"

/* Stage coefficient at the case's torque (or at torque_Nm when > 0). */
static int coefficient(const gq_case *c0, const gq_model *m, const gq_ls_static_cfg *cfg, int j,
                       double torque_Nm, double *omega, gq_error *err)
{
    gq_case *c = malloc(sizeof *c);
    if (!c) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "torque fit: out of memory");
    *c = *c0;
    if (torque_Nm > 0) c->input_torque_Nm = c0->input_torque_Nm < 0 ? -torque_Nm : torque_Nm;
    gq_kinematics k;
    gq_ls_static *s = NULL;
    gq_ls_static_stage st;
    memset(&st, 0, sizeof st);
    int rc = gq_kinematics_from_case(c, m, &k, err);
    if (!rc) rc = gq_ls_static_alloc(c, m, &cfg->supports, &s, err);
    if (!rc) rc = gq_ls_static_sweep(c, m, s, &k, cfg, j, &st, err);
    if (!rc) *omega = st.omega_max;
    free(st.curve);
    gq_ls_static_free(s);
    free(c);
    return rc;
}

int gq_ls_torque_fit_run(const gq_case *c, const gq_model *m, const gq_ls_static_cfg *cfg,
                         const char *quantity, double target, gq_ls_torque_fit *out,
                         gq_error *err)
{
    memset(out, 0, sizeof *out);
    int j = 0;
    char tail[16] = "";
    if (sscanf(quantity, "loadshare_static.s%d_%15s", &j, tail) != 2 || strcmp(tail, "max") != 0 ||
        j < 1 || j > c->n_stages)
        return gq_error_set(err, GQ_EINPUT, NULL, 0, quantity,
                            "the torque is fitted to a static coefficient "
                            "loadshare_static.sJ_max (J = 1..%d), not to %s", c->n_stages, quantity);
    if (!(target > 1))
        return gq_error_set(err, GQ_EINPUT, NULL, 0, quantity,
                            "target %g has no excess over 1: no torque reaches it", target);
    out->stage = j - 1;
    out->torque0_Nm = fabs(c->input_torque_Nm);
    int rc = coefficient(c, m, cfg, j - 1, 0, &out->omega0, err);
    if (rc) return rc;
    if (!(out->omega0 - 1 > 1e-12))
        return gq_error_set(err, GQ_EINPUT, c->model_path, 0, quantity,
                            "the coefficient is %.12g at %g N m: the errors cause no excess, so "
                            "no torque reaches %g", out->omega0, out->torque0_Nm, target);
    out->torque_Nm = out->torque0_Nm * (out->omega0 - 1) / (target - 1);
    if ((rc = coefficient(c, m, cfg, j - 1, out->torque_Nm, &out->omega, err))) return rc;
    if (fabs(out->omega - target) > 1e-9 * (target - 1) + 1e-14)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, quantity,
                            "the coefficient at the fitted %g N m is %.12g, not %.12g: the excess "
                            "did not scale as 1/T", out->torque_Nm, out->omega, target);
    return GQ_OK;
}

/* ------------------------------------------------------------- ini text */

int gq_ls_torque_rewrite_ini(const char *text, double torque_Nm, const char *comment,
                             char **out, gq_error *err)
{
    static const char *const keys[] = {"input_torque", "input_torque_Nm", NULL};
    char v[32];
    int found = 0, rc;
    snprintf(v, sizeof v, "%.6g", torque_Nm);
    if ((rc = gq_ini_text_set_line(text, "system", keys, v, comment, out, &found, err))) return rc;
    if (!found)
        return gq_error_set(err, GQ_EINPUT, NULL, 0, "system.input_torque",
                            "no input_torque key in [system] to rewrite");
    return GQ_OK;
}
