/*
** bench_loadshare.c -- wall time of the load-sharing analyses for `gearqual
** bench`: the static sweep, the dynamic run (eq. 32-37) and 10 000 Monte
** Carlo samples (with every OpenMP thread and with one), on the flagship case
** reference/xiao2018 (or, when it is absent, the format example
** tests/data/good/two_stage.ini). Prints; never part of a test.
*/
#include <cblas.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "gq_analysis.h"
#include "gq_case.h"
#include "gq_ini.h"
#include "gq_loadshare.h"
#include "gq_model.h"
#include "gq_core.h"

int gq_bench_loadshare(FILE *out);
int gq_bench_loadshare_file(FILE *out, const char *model_ini, const char *casedir);
void gq_bench_target(const char *what, const char *value, const char *target, int met);   /* bench.c */


int gq_bench_loadshare_file(FILE *out, const char *model_ini, const char *casedir)
{
    gq_error err;
    gq_error_clear(&err);
    gq_ini *ini = NULL;
    gq_case *c = NULL;
    gq_model *m = NULL;
    gq_ls_static_cfg *scfg = calloc(1, sizeof *scfg);
    gq_ls_dynamic_cfg *dcfg = calloc(1, sizeof *dcfg);
    gq_mc_cfg *mcfg = calloc(1, sizeof *mcfg);
    double *coef = NULL;
    gq_results *res = gq_results_alloc();
    int rc = (!scfg || !dcfg || !mcfg || !res) ? GQ_ENOMEM : GQ_OK;
    if (!rc) rc = gq_ini_read(model_ini, &ini, &err);
    if (!rc) rc = gq_case_parse(ini, casedir, &c, &err);
    if (!rc) rc = gq_ls_static_cfg_parse(ini, c, scfg, &err);
    if (!rc) rc = gq_ls_dynamic_cfg_parse(ini, c, dcfg, &err);
    if (!rc) rc = gq_mc_cfg_parse(ini, c, mcfg, &err);
    if (!rc) rc = gq_model_build(c, &m, &err);
    if (rc) {
        char buf[1400];
        fprintf(out, "loadshare: %s: %s\n", model_ini, gq_error_format(&err, buf, sizeof buf));
        goto done;
    }
    fprintf(out, "loadshare (%s, %d stages, %.0f rpm):\n", model_ini, c->n_stages,
            c->input_speed_rad_s * 60.0 / (2.0 * GQ_PI));

    double t0 = gq_wall_s();
    clock_t k0 = clock();
    rc = gq_analysis_loadshare_static.run(c, m, scfg, res, &err);
    double t_static = gq_wall_s() - t0, cpu_static = (double)(clock() - k0) / CLOCKS_PER_SEC;
    if (!rc) {
        fprintf(out, "  static sweep + intervals %7.3f s  (%.3f s CPU; ", t_static, cpu_static);
        double nev = 0;
        for (int j = 0; j < c->n_stages; j++) {
            char key[64];
            snprintf(key, sizeof key, "loadshare_static.s%d_positions", j + 1);
            fprintf(out, "%s%.0f", j ? " + " : "", gq_results_scalar(res, key, 0));
            snprintf(key, sizeof key, "loadshare_static.s%d_interval_evaluations", j + 1);
            nev += gq_results_scalar(res, key, 0);
        }
        fprintf(out, " positions, floating-sun variant; phase intervals and reachable set: %.0f "
                "sweep evaluations over %d support reading(s))\n", nev,
                scfg->n_reach_supports > 0 ? scfg->n_reach_supports : 1);
    }

    /* the dynamic analysis as the run does it (Floquet basis at the step and at
    ** twice it, u_num, reachable sets), then the basis alone, then ARKODE's
    ** shooting on the same case (the cross-check, --nightly) and their agreement */
    gq_ls_dynamic_out o, oa;
    memset(&o, 0, sizeof o);
    memset(&oa, 0, sizeof oa);
    gq_results *rd = gq_results_alloc();
    t0 = gq_wall_s();
    clock_t kd = clock();
    if (!rc) rc = rd ? gq_analysis_loadshare_dynamic.run(c, m, dcfg, rd, &err) : GQ_ENOMEM;
    double t_an = gq_wall_s() - t0, cpu_an = (double)(clock() - kd) / CLOCKS_PER_SEC;
    gq_results_free(rd);
    t0 = gq_wall_s();
    kd = clock();
    if (!rc) rc = gq_ls_dynamic_run(c, m, dcfg, &o, &err);
    double t_dyn = gq_wall_s() - t0, cpu_dyn = (double)(clock() - kd) / CLOCKS_PER_SEC;
    /* the reachable sets from these bases, with and without the certified lower
    ** outer bound (one thread, the same work each time): fastest of 3 each */
    double cpu_reach[2] = {INFINITY, INFINITY};
    for (int k = 0; k < 6 && !rc; k++) {
        gq_ls_dynamic_cfg ncfg = *dcfg;
        ncfg.no_outer_lower = k & 1;
        gq_results *rr = gq_results_alloc();
        kd = clock();
        rc = rr ? gq_ls_dynamic_reach(c, m, &ncfg, &o, rr, &err) : GQ_ENOMEM;
        cpu_reach[k & 1] = fmin(cpu_reach[k & 1], (double)(clock() - kd) / CLOCKS_PER_SEC);
        gq_results_free(rr);
    }
    gq_ls_dynamic_cfg acfg = *dcfg;
    acfg.solver = GQ_LS_SOLVER_ARKODE;
    t0 = gq_wall_s();
    kd = clock();
    if (!rc) rc = gq_ls_dynamic_run(c, m, &acfg, &oa, &err);
    double t_ark = gq_wall_s() - t0, cpu_ark = (double)(clock() - kd) / CLOCKS_PER_SEC;
    if (!rc) {
        double dmax = 0;
        for (int j = 0; j < c->n_stages; j++)
            for (int kind = 0; kind < 2; kind++)
                for (int i = 0; i < c->stage[j].n_planets; i++)
                    if (fabs(o.pi[j][kind][i] - oa.pi[j][kind][i]) > dmax) dmax = fabs(o.pi[j][kind][i] - oa.pi[j][kind][i]);
        fprintf(out, "  dynamic analysis        %8.3f s  (%.3f s CPU: Floquet bases at h and 2h and one per further support reading, each on a thread, u_num, "
                "reachable sets of every coefficient)  [target < 0.5 s CPU]\n", t_an, cpu_an);
        char v[64];
        snprintf(v, sizeof v, "%.3f s CPU, %.3f s wall", cpu_an, t_an);
        gq_bench_target("dynamic load-sharing analysis", v, "< 0.5 s CPU", cpu_an < 0.5);
        fprintf(out, "  dynamic Floquet bases   %8.3f s  (%.3f s CPU; h and 2h, and h for %d further support reading(s); "
                "Tp %.4g s, window %.4g s, %ld RK4 steps "
                "(both bases, both passes), %ld column right-hand sides, |lambda|h %.2f, steady state repeats to "
                "%.1e; Pi", t_dyn, cpu_dyn, o.n_bases > 2 ? o.n_bases - 2 : 0, o.parametric_period_s, o.window_s,
                o.n_steps, o.n_rhs, o.lam_max_h, o.repeat_rel);
        for (int j = 0; j < c->n_stages; j++) fprintf(out, " %.6f", o.pi_max[j]);
        fprintf(out, ")\n");
        fprintf(out, "  dynamic reachable sets  %8.3f s CPU  (from the bases: every reading's searches and bounds; of it "
                "the certified lower outer bound %.3f s CPU, the same without it %.3f s; fastest of 3 each)  "
                "[target < 0.1 s for the bound]\n", cpu_reach[0], cpu_reach[0] - cpu_reach[1], cpu_reach[1]);
        fprintf(out, "  dynamic ARKODE shooting %8.3f s  (%.3f s CPU; rtol %.1g, %d window(s) of %.4g s, %ld steps, "
                "%ld rhs; Pi", t_ark, cpu_ark, acfg.rtol, oa.n_shots, oa.window_s, oa.n_steps, oa.n_rhs);
        for (int j = 0; j < c->n_stages; j++) fprintf(out, " %.6f", oa.pi_max[j]);
        fprintf(out, "; max |Pi_floquet - Pi_arkode| %.2e over the per-planet values; ARKODE / Floquet CPU %.1f)\n",
                dmax, cpu_ark / (cpu_dyn > 0 ? cpu_dyn : 1e-9));
    }
    gq_ls_dynamic_out_clear(&o);
    gq_ls_dynamic_out_clear(&oa);

    long nmc = 10000;
    mcfg->samples = nmc;
    coef = calloc((size_t)nmc * c->n_stages, sizeof(double));
    if (!coef) rc = GQ_ENOMEM;
    int nthr = omp_get_max_threads();
    for (int pass = 0; pass < 2 && !rc; pass++) {
        mcfg->threads = pass == 0 ? nthr : 1;
        t0 = gq_wall_s();
        rc = gq_mc_run(c, m, mcfg, coef, &err);
        double t_mc = gq_wall_s() - t0;
        if (!rc) {
            gq_mc_summary s;
            gq_mc_stats(coef, nmc, c->n_stages, 0, &s);
            fprintf(out, "  montecarlo %5ld samples %8.3f s  (%d thread%s; stage 1 mean %.4f P95 %.4f max %.4f)\n",
                    nmc, t_mc, mcfg->threads, mcfg->threads > 1 ? "s" : "", s.mean, s.p95, s.max);
        }
    }
    if (rc) {
        char buf[1400];
        fprintf(out, "loadshare: %s\n", gq_error_format(&err, buf, sizeof buf));
    }
done:
    free(coef);
    gq_results_free(res);
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(ini);
    free(scfg);
    free(dcfg);
    free(mcfg);
    return rc;
}

int gq_bench_loadshare(FILE *out)
{
    /* one BLAS thread, as the run has (pipeline.c): with more, `bench
    ** --loadshare` alone timed OpenBLAS's threads spinning in the bases' small
    ** zgesv (about a tenth of the CPU) */
    openblas_set_num_threads(1);
    if (access("reference/xiao2018/model.ini", R_OK) == 0)
        return gq_bench_loadshare_file(out, "reference/xiao2018/model.ini", "reference/xiao2018");
    fprintf(out, "loadshare: reference/xiao2018 not found; timing the format example instead\n");
    return gq_bench_loadshare_file(out, "tests/data/good/two_stage.ini", "tests/data/good");
}
