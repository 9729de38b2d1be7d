/*
** cmd_fit_torque.c -- `gearqual fit-torque CASE -o FILE`: the one declared
** load calibration of the load-sharing analyses. The paper gives no input
** torque; this step fits it, and nothing else, against ONE reference value:
** the expected.ini entry named by CASE/model.ini [loadshare] torque_target,
** which must be a scalar check on loadshare_static.sJ_max with role =
** calibration (so the report lists it as a calibration target). Method:
** src/analyses/torque_fit.c (the excess scales exactly as 1/T).
**
** Writes FILE: CASE/model.ini byte for byte but the [system] input torque
** line, whose comment says how the value was obtained (target id and value,
** the coefficient at the previous torque, the command). FILE goes to a
** temporary name and is renamed when complete, then read back and parsed.
** Copy FILE over CASE/model.ini to adopt it; `gearqual run` never fits.
** Exit status: 0 done, 2 bad input or a file that cannot be read or written,
** 3 other failure.
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_case.h"
#include "gq_check.h"
#include "gq_ini.h"
#include "gq_io.h"
#include "gq_loadshare.h"
#include "gq_model.h"

int gq_cmd_fit_torque(int argc, char **argv);

static int usage(void)
{
    fprintf(stderr, "usage: gearqual fit-torque CASE -o FILE\n"
                    "  fits the input torque of CASE/model.ini (and nothing else) so that the static\n"
                    "  load-sharing coefficient named by [loadshare] torque_target (an expected.ini\n"
                    "  entry with role = calibration) is reproduced; writes the model to FILE\n");
    return 2;
}

static int fail(const gq_error *e)
{
    char buf[2048];
    fprintf(stderr, "gearqual fit-torque: %s\n", gq_error_format(e, buf, sizeof buf));
    return (e->code == GQ_EINPUT || e->code == GQ_EIO) ? 2 : 3;
}

int gq_cmd_fit_torque(int argc, char **argv)
{
    const char *case_dir = NULL, *file = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-o") == 0 && i + 1 < argc) file = argv[++i];
        else if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) { usage(); return 0; }
        else if (argv[i][0] == '-') return usage();
        else if (!case_dir) case_dir = argv[i];
        else return usage();
    }
    if (!case_dir || !file) return usage();

    gq_error err;
    gq_error_clear(&err);
    char mpath[1100], xpath[1100];
    snprintf(mpath, sizeof mpath, "%s/model.ini", case_dir);
    snprintf(xpath, sizeof xpath, "%s/expected.ini", case_dir);
    gq_ini *ini = NULL, *xini = NULL, *back = NULL;
    gq_case *c = NULL, *cb = NULL;
    gq_model *m = NULL;
    gq_expected *x = NULL;
    gq_ls_static_cfg *cfg = calloc(1, sizeof *cfg);
    char *text = NULL, *newtext = NULL;
    int rc = cfg ? GQ_OK : gq_error_set(&err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    const gq_expected_entry *t = NULL;
    gq_ls_torque_fit fit;

    if (rc || (rc = gq_ini_read(mpath, &ini, &err)) || (rc = gq_case_parse(ini, case_dir, &c, &err)) ||
        (rc = gq_ls_static_cfg_parse(ini, c, cfg, &err)) || (rc = gq_model_build(c, &m, &err)))
        goto done;
    if (!cfg->torque_target[0]) {
        rc = gq_error_set(&err, GQ_EINPUT, mpath, 0, "loadshare.torque_target",
                          "no torque_target: name the expected.ini entry the torque is fitted to");
        goto done;
    }
    if ((rc = gq_ini_read(xpath, &xini, &err)) || (rc = gq_expected_parse(xini, &x, &err))) goto done;
    for (int i = 0; i < x->n; i++)
        if (strcmp(x->e[i].id, cfg->torque_target) == 0) t = &x->e[i];
    if (!t || strcmp(t->kind_name, "scalar") != 0 || t->nval != 1) {
        rc = gq_error_set(&err, GQ_EINPUT, xpath, t ? t->line : 0, cfg->torque_target,
                          "torque_target '%s' is not a scalar entry of expected.ini", cfg->torque_target);
        goto done;
    }
    if (t->role != GQ_ROLE_CALIBRATION) {
        rc = gq_error_set(&err, GQ_EINPUT, xpath, t->line, cfg->torque_target,
                          "[%s] is the torque's calibration target but says role = prediction; say "
                          "role = calibration so the report flags it", t->id);
        goto done;
    }
    if ((rc = gq_ls_torque_fit_run(c, m, cfg, t->quantity, t->values[0], &fit, &err))) goto done;
    if ((text = gq_io_read_text(mpath, NULL, &err)) == NULL) { rc = err.code; goto done; }
    /* the prior is the estimate before the first fit: kept across re-fits */
    double prior = fit.torque0_Nm;
    const char *pp = strstr(text, "[calibrated by gearqual fit-torque; prior ");
    if (pp) prior = atof(pp + strlen("[calibrated by gearqual fit-torque; prior "));
    if (!(prior > 0)) prior = fit.torque0_Nm;
    char comment[512];
    snprintf(comment, sizeof comment,
             "[calibrated by gearqual fit-torque; prior %.6g] the one load parameter fitted: %s = "
             "%.6g (%s, role = calibration) reproduced; it was %.6g at %.6g N m (Omega - 1 ~ 1/T); "
             "the paper gives no torque",
             prior, t->quantity, t->values[0], t->id, fit.omega0, fit.torque0_Nm);
    if ((rc = gq_ls_torque_rewrite_ini(text, fit.torque_Nm, comment, &newtext, &err))) goto done;
    {
        char tmp[1200];
        FILE *f = gq_io_open_tmp(file, tmp, sizeof tmp, &err);
        if (!f) { rc = err.code ? err.code : GQ_EIO; goto done; }
        if (fputs(newtext, f) < 0) {
            gq_io_abort_tmp(f, tmp);
            rc = gq_error_set(&err, GQ_EIO, file, 0, NULL, "write error");
            goto done;
        }
        if ((rc = gq_io_commit_tmp(f, tmp, file, &err))) goto done;
    }
    /* read FILE back: a valid case with the fitted torque */
    if ((rc = gq_ini_read(file, &back, &err)) || (rc = gq_case_parse(back, case_dir, &cb, &err)))
        goto done;
    if (fabs(fabs(cb->input_torque_Nm) - fit.torque_Nm) > 1e-5 * fit.torque_Nm) {
        rc = gq_error_set(&err, GQ_EINTERNAL, file, 0, "system.input_torque",
                          "written torque %g differs from the fitted %g", cb->input_torque_Nm,
                          fit.torque_Nm);
        goto done;
    }
    printf("gearqual fit-torque %s\n"
           "  target     %s: %s = %.6g (role = calibration)\n"
           "  before     input torque %.6g N m -> %.8g\n"
           "  fitted     input torque %.6g N m -> %.8g\n"
           "  written    %s (copy it over %s to adopt it)\n",
           case_dir, t->id, t->quantity, t->values[0], fit.torque0_Nm, fit.omega0, fit.torque_Nm,
           fit.omega, file, mpath);
done:
    free(text);
    free(newtext);
    gq_expected_free(x);
    gq_model_free(m);
    gq_case_free(c);
    gq_case_free(cb);
    gq_ini_free(ini);
    gq_ini_free(xini);
    gq_ini_free(back);
    free(cfg);
    return rc ? fail(&err) : 0;
}
