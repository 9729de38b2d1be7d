/*
** cmd_fit_supports.c -- `gearqual fit-supports CASE -o FILE`: the admissible
** support readings of the dynamic load-sharing model class, a calibration
** step against the case's frequency calibration. For each family of support
** readings (the x/y half-difference of every sun, ring and carrier scaled by
** A, and of each member alone) and each side (A < 1, A > 1) it finds, on the
** case's own check engine, the extreme A at which every check with
** role = calibration that the case passes with its own supports still passes
** (modal and calibration analyses; method: src/analyses/support_fit.c).
**
** Writes FILE: CASE/model.ini byte for byte but the [loadshare]
** dynamic_reachable_supports line, which becomes "model" plus the extremes
** that [loadshare] dynamic_reachable_supports_fit names (default
** anisotropy:min, anisotropy:max), with a comment giving every family's
** admissible interval, the targets lost just outside it and the command.
** FILE goes to a temporary name and is renamed when complete, then read back
** and parsed. Copy FILE over CASE/model.ini to adopt it (and rerun the
** posterior campaign: u_input.ini is stamped with model.ini's digest);
** `gearqual run` never fits. --declared searches only the families the line
** holds (faster; the comment then gives only those).
** Exit status: 0 done, 2 bad input or a file that cannot be read or written,
** 3 other failure.
*/
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_case.h"
#include "gq_check.h"
#include "gq_ini.h"
#include "gq_io.h"
#include "gq_loadshare.h"

int gq_cmd_fit_supports(int argc, char **argv);

static int usage(void)
{
    fprintf(stderr, "usage: gearqual fit-supports CASE -o FILE [--declared]\n"
                    "  finds, for each support family (anisotropy: every sun, ring and carrier; sun, ring,\n"
                    "  carrier alone), the extreme x/y anisotropy scale A at which every calibration check\n"
                    "  the case passes still passes; writes CASE/model.ini with [loadshare]\n"
                    "  dynamic_reachable_supports set to the extremes named by dynamic_reachable_supports_fit\n");
    return 2;
}

static int fail(const gq_error *e)
{
    char buf[2048];
    fprintf(stderr, "gearqual fit-supports: %s\n", gq_error_format(e, buf, sizeof buf));
    return (e->code == GQ_EINPUT || e->code == GQ_EIO) ? 2 : 3;
}

/* text with [loadshare] dynamic_reachable_supports replaced by "key = value   ; comment" */
static int rewrite_line(const char *text, const char *path, const char *value, const char *comment, char **out, gq_error *err)
{
    static const char *const keys[] = {"dynamic_reachable_supports", NULL};
    int found = 0, rc;
    if ((rc = gq_ini_text_set_line(text, "loadshare", keys, value, comment, out, &found, err))) return rc;
    if (!found)
        return gq_error_set(err, GQ_EINPUT, path, 0, "loadshare.dynamic_reachable_supports",
                            "no dynamic_reachable_supports key in [loadshare] to rewrite: add one");
    return GQ_OK;
}

int gq_cmd_fit_supports(int argc, char **argv)
{
    const char *case_dir = NULL, *file = NULL;
    int declared = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-o") == 0 && i + 1 < argc) file = argv[++i];
        else if (strcmp(argv[i], "--declared") == 0) declared = 1;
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
    gq_expected *x = NULL;
    gq_ls_supfit *f = NULL;
    gq_ls_dynamic_cfg *cfg = calloc(1, sizeof *cfg), *cfgb = calloc(1, sizeof *cfgb);
    char *text = NULL, *newtext = NULL, *comment = calloc(1, 8192);
    int rc = cfg && cfgb && comment ? GQ_OK : gq_error_set(&err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");

    if (rc || (rc = gq_ini_read(mpath, &ini, &err)) || (rc = gq_case_parse(ini, case_dir, &c, &err)) ||
        (rc = gq_ls_dynamic_cfg_parse(ini, c, cfg, &err)))
        goto done;
    if ((rc = gq_ini_read(xpath, &xini, &err)) || (rc = gq_expected_parse(xini, &x, &err))) goto done;
    if ((rc = gq_ls_supfit_alloc(ini, case_dir, x, &f, &err))) goto done;

    static const unsigned fam[4] = {0, GQ_LS_ANISO_BIT(GQ_MEMBER_SUN), GQ_LS_ANISO_BIT(GQ_MEMBER_RING),
                                    GQ_LS_ANISO_BIT(GQ_MEMBER_CARRIER)};
    gq_ls_supfit_result r[4][2];
    int searched[4][2] = {{0}};
    printf("gearqual fit-supports %s\n  targets    %d calibration checks the case passes with its own supports\n",
           case_dir, gq_ls_supfit_n_targets(f));
    for (int a = 0; a < 4; a++)
        for (int s = 0; s < 2; s++) {
            int dir = s ? 1 : -1, want = !declared;
            for (int i = 0; i < cfg->n_fit; i++)
                if (cfg->fit_members[i] == fam[a] && cfg->fit_dir[i] == dir) want = 1;
            if (!want) continue;
            if ((rc = gq_ls_supfit_family(f, fam[a], dir, s ? GQ_LS_SUPFIT_MAX_PCT : 0, GQ_LS_SUPFIT_STEP_PCT,
                                          &r[a][s], &err)))
                goto done;
            searched[a][s] = 1;
            const gq_ls_supfit_result *q = &r[a][s];
            printf("  %-10s %s A %.2f admissible", gq_ls_supfit_member_word(fam[a]), s ? "max" : "min",
                   q->extreme_pct / 100.0);
            if (q->first_out_pct >= 0) printf("; %.2f loses %s", q->first_out_pct / 100.0, q->lost);
            else printf(" (the search's limit)");
            printf("  [%d evaluations]\n", q->n_eval);
            fflush(stdout);
        }

    /* the readings line and its provenance */
    char value[256] = "model";
    for (int i = 0; i < cfg->n_fit; i++) {
        int a = 0;
        while (fam[a] != cfg->fit_members[i]) a++;
        const gq_ls_supfit_result *q = &r[a][cfg->fit_dir[i] > 0];
        size_t l = strlen(value);
        if (q->extreme_pct == 100) continue;   /* the family admits no change: the model only */
        if (q->extreme_pct == 0 && fam[a] == 0) snprintf(value + l, sizeof value - l, ", isotropic");
        else snprintf(value + l, sizeof value - l, ", %s:%.2f", gq_ls_supfit_member_word(fam[a]), q->extreme_pct / 100.0);
    }
    {
        size_t l = (size_t)snprintf(comment, 8192,
                                    "[fitted by gearqual fit-supports%s] the support readings the frequency "
                                    "calibration admits: at each A every one of the %d role = calibration checks "
                                    "the case passes with its own supports still passes (modal + calibration); "
                                    "admissible A (x/y half-difference kept):",
                                    declared ? " --declared" : "", gq_ls_supfit_n_targets(f));
        for (int a = 0; a < 4; a++) {
            if (!searched[a][0] && !searched[a][1]) continue;
            l += (size_t)snprintf(comment + l, 8192 - l, " %s [", gq_ls_supfit_member_word(fam[a]));
            for (int s = 0; s < 2; s++) {
                if (!searched[a][s]) l += (size_t)snprintf(comment + l, 8192 - l, "%s?", s ? ", " : "");
                else l += (size_t)snprintf(comment + l, 8192 - l, "%s%.2f", s ? ", " : "", r[a][s].extreme_pct / 100.0);
            }
            l += (size_t)snprintf(comment + l, 8192 - l, "]");
            for (int s = 0; s < 2; s++)
                if (searched[a][s] && r[a][s].first_out_pct >= 0)
                    l += (size_t)snprintf(comment + l, 8192 - l, " (%.2f loses %s)", r[a][s].first_out_pct / 100.0,
                                          r[a][s].lost);
            l += (size_t)snprintf(comment + l, 8192 - l, ";");
        }
        snprintf(comment + l, 8192 - l, " readings: the model and the ends named by dynamic_reachable_supports_fit");
    }
    if ((text = gq_io_read_text(mpath, NULL, &err)) == NULL) { rc = err.code; goto done; }
    if ((rc = rewrite_line(text, mpath, value, comment, &newtext, &err))) goto done;
    {
        char tmp[1200];
        FILE *fo = gq_io_open_tmp(file, tmp, sizeof tmp, &err);
        if (!fo) { rc = err.code ? err.code : GQ_EIO; goto done; }
        if (fputs(newtext, fo) < 0) {
            gq_io_abort_tmp(fo, tmp);
            rc = gq_error_set(&err, GQ_EIO, file, 0, NULL, "write error");
            goto done;
        }
        if ((rc = gq_io_commit_tmp(fo, tmp, file, &err))) goto done;
    }
    /* read FILE back: a valid case with those readings */
    if ((rc = gq_ini_read(file, &back, &err)) || (rc = gq_case_parse(back, case_dir, &cb, &err)) ||
        (rc = gq_ls_dynamic_cfg_parse(back, cb, cfgb, &err)))
        goto done;
    printf("  readings   dynamic_reachable_supports = %s\n"
           "  evaluated  %d times (modal + calibration)\n"
           "  written    %s (copy it over %s to adopt it, then rerun the posterior campaign)\n",
           value, gq_ls_supfit_n_evals(f), file, mpath);
done:
    free(text);
    free(newtext);
    free(comment);
    gq_ls_supfit_free(f);
    gq_expected_free(x);
    gq_case_free(c);
    gq_case_free(cb);
    gq_ini_free(ini);
    gq_ini_free(xini);
    gq_ini_free(back);
    free(cfg);
    free(cfgb);
    return rc ? fail(&err) : 0;
}
