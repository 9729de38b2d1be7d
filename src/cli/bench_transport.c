/*
** bench_transport.c -- speed figures of the transport analyses for
** `gearqual bench`: the whole sine sweep (eq. 22, decoded table 7,
** 129.66 s) by the LTI fast path (both phases) and by ARKODE DP5(4) (the
** case's phase), with wall time, simulated seconds per wall second, steps
** and right-hand-side evaluations, the two solvers' agreement on the peaks,
** and the random analysis (eq. 23) with its RMS per coordinate and wall time.
** Runs on the flagship case reference/xiao2018 or, while it is absent, on the
** 36-DOF format example tests/data/good/two_stage.ini. BLAS is set to one
** thread: the targets are for one core. Prints; never part of a test.
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <cblas.h>

#include "gq_analysis.h"
#include "gq_case.h"
#include "gq_ini.h"
#include "gq_model.h"
#include "gq_results.h"
#include "gq_solvers.h"
#include "gq_sweep.h"
#include "gq_core.h"

int gq_bench_transport(FILE *out);
int gq_bench_transport_case(FILE *out, const char *model_ini, const char *casedir);
void gq_bench_target(const char *what, const char *value, const char *target, int met);

extern const gq_analysis gq_analysis_random;


static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static const char *phase_name(int ph) { return ph == GQ_SWEEP_PHASE_PAPER ? "paper" : "exponential"; }

int gq_bench_transport_case(FILE *out, const char *model_ini, const char *casedir)
{
    gq_error err;
    gq_error_clear(&err);
    gq_ini *ini = NULL;
    gq_case *c = NULL;
    gq_model *m = NULL;
    gq_sweep_settings st;
    gq_results *res = gq_results_alloc();
    double *K = NULL, *C = NULL, *r = NULL;
    gq_lti *lti = NULL;
    gq_sweep_grid *g = NULL;
    gq_sweep_out *ol = NULL, *oa = NULL;
    void *rcfg = NULL;
    int rc = res ? GQ_OK : GQ_ENOMEM;
    if (!rc) rc = gq_ini_read(model_ini, &ini, &err);
    /* the analyses run for cases with [sweep] / [random]; the bench measures them on any case */
    if (!rc && !gq_ini_has_section(ini, "sweep")) rc = gq_ini_add_section(ini, "sweep", 0, &err);
    if (!rc && !gq_ini_has_section(ini, "random")) rc = gq_ini_add_section(ini, "random", 0, &err);
    if (!rc) rc = gq_case_parse(ini, casedir, &c, &err);
    if (!rc) rc = gq_sweep_settings_read(ini, &st, &err);
    if (!rc) rc = gq_analysis_random.configure(ini, c, &rcfg, &err);
    if (!rc) rc = gq_model_build(c, &m, &err);
    if (rc) {
        char buf[1400];
        fprintf(out, "transport: %s: %s\n", model_ini, gq_error_format(&err, buf, sizeof buf));
        goto done;
    }
    int n = m->ndof;
    size_t nn = (size_t)n * (size_t)n;
    K = malloc(nn * sizeof *K);
    C = malloc(nn * sizeof *C);
    r = malloc((size_t)n * sizeof *r);
    if (!K || !C || !r) goto done;
    gq_model_stiffness(m, K);
    if ((rc = gq_damping_matrix(&c->damping, n, m->M, K, C, &err)) ||
        (rc = gq_base_influence(c, m, st.dir, r, &err)))
        goto fail;
    double fmax_hz = 0.0;
    lti = gq_lti_alloc(n, m->M, K, &c->damping, r, &err);
    if (!lti) goto fail;
    fmax_hz = lti->w_rad_s[n - 1] / (2.0 * GQ_PI);
    gq_lti_free(lti);
    lti = NULL;
    fprintf(out, "transport (%s, %d DOF, highest mode %.0f Hz, one BLAS thread; cpu = process CPU time, wall "
                 "includes waiting for a shared core):\n",
            model_ini, n, fmax_hz);

    /* fast path, both phases */
    int case_phase = st.prof.phase;
    double lti_wall = 0.0, lti_cpu = 0.0;
    for (int pass = 0; pass < 2; pass++) {
        gq_sweep_profile p = st.prof;
        p.phase = pass == 0 ? case_phase : 1 - case_phase;
        if ((rc = gq_sweep_profile_init(&p, &err))) goto fail;
        /* the fastest of 3 runs (grid, modes and the run, every coordinate): a
        ** shared core only ever adds time */
        double wall = HUGE_VAL, cpu = HUGE_VAL;
        for (int rep = 0; rep < 3; rep++) {
            gq_sweep_grid_free(g);
            gq_lti_free(lti);
            gq_sweep_out_free(ol);
            g = NULL;
            ol = NULL;
            double t0 = gq_wall_s(), c0 = cpu_s();
            if ((rc = gq_sweep_grid_build(&p, st.spc, &g, &err))) goto fail;
            lti = gq_lti_alloc(n, m->M, K, &c->damping, r, &err);
            ol = lti ? gq_sweep_out_alloc(n, st.bins, p.t_end_s, &err) : NULL;
            if (!ol || (pass == 0 && (rc = gq_sweep_out_keep_blocks(ol, g->nblocks, &err))) ||
                (rc = gq_sweep_run_lti(&p, g, lti, ol, &err)))
                goto fail;
            double w = gq_wall_s() - t0, cc = cpu_s() - c0;
            wall = w < wall ? w : wall;
            cpu = cc < cpu ? cc : cpu;
        }
        if (pass == 0) {
            lti_wall = wall;
            lti_cpu = cpu;
        }
        {
            char v[64], what[64];
            snprintf(v, sizeof v, "%.0fx real time by cpu", p.t_end_s / cpu);
            snprintf(what, sizeof what, "sweep, LTI, %s excitation", p.phase == GQ_SWEEP_PHASE_PAPER ? "eq. 22" : "exp.");
            gq_bench_target(what, v, ">= 1300x real time (one core)", p.t_end_s / cpu >= 1300.0);
        }
        fprintf(out, "  sweep lti    %-11s %7.2f s simulated  wall %8.4f s (cpu %8.4f s, fastest of 3)  %6.0fx real time by wall, "
                     "%6.0fx by cpu  [target >= 1300x]  %ld steps, %.3f us/step by cpu (%d modes, %.0f samples/cycle, f_inst to %.1f Hz)\n",
                phase_name(p.phase), p.t_end_s, wall, cpu, p.t_end_s / wall, p.t_end_s / cpu, ol->nsteps,
                1e6 * cpu / (double)(ol->nsteps > 0 ? ol->nsteps : 1), n, st.spc, gq_sweep_finst(&p, p.t_end_s));
        if (pass == 0) {
            /* ARKODE on the same grid and phase: the whole sweep (nightly) */
            gq_sweep_sys sys = { n, m->M, C, K, r, st.dir, 0, m, c, st.rtol, st.atol };
            oa = gq_sweep_out_alloc(n, st.bins, p.t_end_s, &err);
            if (!oa) goto fail;
            double t0 = gq_wall_s(), c0 = cpu_s();
            if ((rc = gq_sweep_run_arkode(&p, g, &sys, oa, &err))) goto fail;
            wall = gq_wall_s() - t0;
            cpu = cpu_s() - c0;
            const double ark_full_us = 1e6 * cpu / (double)(oa->nsteps > 0 ? oa->nsteps : 1);
            /* SciPy RK45 on the same matrices and tolerances: 340 s for the
            ** whole sweep on the reference 2-core machine (measured against
            ** ARKODE's 13-15 s there). That is another machine: for a
            ** like-for-like ratio run scripts/scipy_rk45_sweep.py on the
            ** matrices of --dump-sweep here and give its CPU seconds in
            ** GQ_BENCH_SCIPY_RK45_S (and, optionally, where and when in
            ** GQ_BENCH_SCIPY_RK45_FROM). */
            const double scipy_ref_s = 340.0;
            const char *sh = getenv("GQ_BENCH_SCIPY_RK45_S");
            const char *sfrom = getenv("GQ_BENCH_SCIPY_RK45_FROM");
            double scipy_here_s = sh && *sh ? atof(sh) : 0.0;
            long natt = oa->nsteps + oa->nfails;
            fprintf(out, "  sweep arkode %-11s %7.2f s simulated  wall %8.4f s (cpu %8.4f s)  %6.1fx real time  %ld steps "
                         "(+ %ld rejected by the error test), %ld RHS evaluations (%.2f per attempted step), %.2f us/step "
                         "by cpu (DP5(4), rtol %g, atol %g; full sweep, --nightly)\n",
                    phase_name(p.phase), p.t_end_s, wall, cpu, p.t_end_s / wall, oa->nsteps, oa->nfails, oa->nrhs,
                    (double)oa->nrhs / (double)(natt > 0 ? natt : 1),
                    1e6 * cpu / (double)(oa->nsteps > 0 ? oa->nsteps : 1), st.rtol, st.atol);
            fprintf(out, "  sweep arkode full / SciPy RK45 (%.0f s on the reference 2-core machine, not this one): %.2f %% "
                         "by cpu; ARKODE / LTI: %.0fx by cpu\n",
                    scipy_ref_s, 100.0 * cpu / scipy_ref_s, cpu / (lti_cpu > 0 ? lti_cpu : 1e-9));
            if (scipy_here_s > 0.0)
                fprintf(out, "  sweep arkode full / SciPy RK45 on this machine: %.2f %% by cpu  [target <= 2 %%]  (SciPy %.1f s "
                             "process CPU time from GQ_BENCH_SCIPY_RK45_S: scripts/scipy_rk45_sweep.py, solve_ivp RK45 "
                             "on the matrices of `gearqual bench --dump-sweep`, rtol %g, atol %g%s%s)\n",
                        100.0 * cpu / scipy_here_s, scipy_here_s, st.rtol, st.atol, sfrom && *sfrom ? "; " : "",
                        sfrom && *sfrom ? sfrom : "");
            else
                fprintf(out, "  sweep arkode full / SciPy RK45 on this machine: not measured (run "
                             "scripts/scipy_rk45_sweep.py on `gearqual bench --dump-sweep DIR`, set GQ_BENCH_SCIPY_RK45_S "
                             "to its CPU seconds and GQ_BENCH_SCIPY_RK45_FROM to where and when)\n");
            {
                char v[64];
                if (scipy_here_s > 0.0) {
                    snprintf(v, sizeof v, "%.2f %% (%.2f s / %.1f s cpu)", 100.0 * cpu / scipy_here_s, cpu, scipy_here_s);
                    gq_bench_target("sweep, full ARKODE / SciPy RK45", v, "<= 2 % (both on this machine)",
                                    100.0 * cpu / scipy_here_s <= 2.0);
                } else {
                    snprintf(v, sizeof v, "%.2f %% of the quoted 340 s", 100.0 * cpu / scipy_ref_s);
                    gq_bench_target("sweep, full ARKODE / SciPy RK45", v, "<= 2 % (SciPy not measured here)", -1);
                }
                snprintf(v, sizeof v, "%.0fx by cpu", cpu / (lti_cpu > 0 ? lti_cpu : 1e-9));
                gq_bench_target("sweep, ARKODE / LTI", v, "", -1);
            }
            double pmax = 0.0, dmax = 0.0;
            int qmax = 0;
            for (int q = 0; q < n; q++) pmax = ol->peak_m[q] > pmax ? ol->peak_m[q] : pmax;
            for (int q = 0; q < n; q++) {
                if (ol->peak_m[q] < st.sig_frac * pmax) continue;
                double d = fabs(oa->peak_m[q] / ol->peak_m[q] - 1.0);
                if (d > dmax) {
                    dmax = d;
                    qmax = q;
                }
            }
            fprintf(out, "  sweep arkode vs lti (full): max |rel dev| of peaks %.3e (at %s; coordinates with peak >= %g of "
                         "the largest)  [requirement 0.5 %%]\n",
                    dmax, m->coord[qmax], st.sig_frac);
            /* the default: windows (start + resonance passages) from the LTI state */
            gq_results *wr = gq_results_alloc();
            void *scfg = NULL;
            extern const gq_analysis gq_analysis_sweep;
            t0 = gq_wall_s();
            c0 = cpu_s();
            if (wr && gq_analysis_sweep.configure(ini, c, &scfg, &err) == GQ_OK &&
                gq_analysis_sweep.run(c, m, scfg, wr, &err) == GQ_OK) {
                wall = gq_wall_s() - t0;
                cpu = cpu_s() - c0;
                fprintf(out, "  sweep analysis (default: lti + arkode windows) wall %.4f s (cpu %.4f s); arkode %.0f steps "
                             "over %.3g s simulated in %.0f windows; max |rel dev| of peaks %.3e\n",
                        wall, cpu, gq_results_scalar(wr, "sweep.arkode.steps", NAN),
                        gq_results_scalar(wr, "sweep.crosscheck_simulated_s", NAN),
                        (double)(gq_results_get(wr, "sweep.crosscheck_windows")
                                     ? gq_results_get(wr, "sweep.crosscheck_windows")->nrow
                                     : 0),
                        gq_results_scalar(wr, "sweep.arkode_vs_lti_max_rel_dev", NAN));
            }
            /* the windows' ARKODE alone (with their LTI restarts and both reductions) on the
            ** analysis' own windows, per ARKODE step beside the full sweep's */
            const gq_value *wv = wr ? gq_results_get(wr, "sweep.crosscheck_windows") : NULL;
            if (wv && wv->nrow > 0 && wv->ncol >= 2) {
                int nw = wv->nrow;
                double *tw0 = malloc((size_t)nw * sizeof *tw0), *tw1 = malloc((size_t)nw * sizeof *tw1);
                gq_sweep_out *olw = gq_sweep_out_alloc(n, st.bins, p.t_end_s, &err);
                gq_sweep_out *oaw = gq_sweep_out_alloc(n, st.bins, p.t_end_s, &err);
                if (tw0 && tw1 && olw && oaw) {
                    for (int w = 0; w < nw; w++) {
                        tw0[w] = wv->data[(size_t)w * wv->ncol];
                        tw1[w] = wv->data[(size_t)w * wv->ncol + 1];
                    }
                    t0 = gq_wall_s();
                    c0 = cpu_s();
                    if (gq_sweep_run_windows(&p, g, lti, ol, &sys, nw, tw0, tw1, olw, oaw, &err) == GQ_OK) {
                        double ww = gq_wall_s() - t0, wc = cpu_s() - c0;
                        fprintf(out, "  sweep arkode windows alone: wall %.4f s (cpu %.4f s), %ld ARKODE steps, %.2f us/step by "
                                     "cpu (the LTI restarts and both reductions included; full sweep above: %.2f us/step); "
                                     "the rest of the analysis is LTI runs (case grid, eq. 22 beside it, step halving)\n",
                                ww, wc, oaw->nsteps, 1e6 * wc / (double)(oaw->nsteps > 0 ? oaw->nsteps : 1), ark_full_us);
                    }
                }
                free(tw0);
                free(tw1);
                gq_sweep_out_free(olw);
                gq_sweep_out_free(oaw);
            }
            if (scfg) gq_analysis_sweep.cfg_free(scfg);
            gq_results_free(wr);
            gq_sweep_out_free(oa);
            oa = NULL;
        }
        (void)lti_wall;
        gq_sweep_out_free(ol);
        ol = NULL;
        gq_lti_free(lti);
        lti = NULL;
        gq_sweep_grid_free(g);
        g = NULL;
    }

    /* random analysis, whole */
    double t0 = gq_wall_s(), c0 = cpu_s();
    if ((rc = gq_analysis_random.run(c, m, rcfg, res, &err))) goto fail;
    double wall = gq_wall_s() - t0, cpu = cpu_s() - c0;
    {
        char v[64];
        snprintf(v, sizeof v, "%.3f s cpu", cpu);
        gq_bench_target("random analysis", v, "< 0.5 s", cpu < 0.5);
    }
    fprintf(out, "  random       analysis wall %.4f s (cpu %.4f s) (FRF on %.0f frequencies, direct zgesv + modal; time-domain "
                 "%.0f s at %.0f Hz + Welch)  [target < 0.5 s]\n",
            wall, cpu, gq_results_scalar(res, "random.grid_points", NAN), gq_results_scalar(res, "random.welch_duration_s", NAN),
            gq_results_scalar(res, "random.welch_fs_hz", NAN));
    fprintf(out, "  random       input %.3f g rms (eq. 23), time-domain %.3f g rms; Welch worst |dev|/band %.3f\n",
            gq_results_scalar(res, "random.input_grms", NAN), gq_results_scalar(res, "random.welch_input_grms", NAN),
            gq_results_scalar(res, "random.welch_max_dev_over_band", NAN));
    const gq_value *v = gq_results_get(res, "random.rms");
    if (v && v->ncol >= 2) {
        fprintf(out, "  random       RMS per coordinate [m] (3 sigma in brackets):\n");
        for (int q = 0; q < v->nrow; q++)
            fprintf(out, "    %-10s %.4e (%.4e)%s", v->row_names ? v->row_names[q] : "?", v->data[q * v->ncol],
                    v->data[q * v->ncol + 1], (q % 3 == 2 || q == v->nrow - 1) ? "\n" : "  ");
    }
    goto done;
fail: {
    char buf[1400];
    fprintf(out, "transport: %s: %s\n", model_ini, gq_error_format(&err, buf, sizeof buf));
}
done:
    if (rcfg) gq_analysis_random.cfg_free(rcfg);
    free(K);
    free(C);
    free(r);
    gq_lti_free(lti);
    gq_sweep_grid_free(g);
    gq_sweep_out_free(ol);
    gq_sweep_out_free(oa);
    gq_results_free(res);
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(ini);
    return rc;
}

int gq_bench_transport(FILE *out)
{
    openblas_set_num_threads(1);
    if (access("reference/xiao2018/model.ini", R_OK) == 0)
        return gq_bench_transport_case(out, "reference/xiao2018/model.ini", "reference/xiao2018");
    fprintf(out, "transport: reference/xiao2018 absent; using the 36-DOF format example\n");
    return gq_bench_transport_case(out, "tests/data/good/two_stage.ini", "tests/data/good");
}

/* `gearqual bench --dump-sweep DIR`: the flagship sweep's matrices (M, K, C
** as text rows, r) and profile (profile.txt: phase f_low n_oct nseg, then
** kind level t0 t1 per segment) for an external solver
** (scripts/scipy_rk45_sweep.py). */
static int dump_matrix(const char *dir, const char *name, int nr, int nc, const double *A)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    if (!f) return -1;
    for (int i = 0; i < nr; i++) {
        for (int j = 0; j < nc; j++) fprintf(f, "%.17g%s", A[i + (size_t)j * nr], j + 1 < nc ? " " : "\n");
    }
    return fclose(f) == 0 ? 0 : -1;
}

int gq_bench_dump_sweep(const char *dir);
int gq_bench_dump_sweep(const char *dir)
{
    gq_error err;
    gq_error_clear(&err);
    gq_ini *ini = NULL;
    gq_case *c = NULL;
    gq_model *m = NULL;
    gq_sweep_settings st;
    double *K = NULL, *C = NULL, *r = NULL;
    int rc = gq_ini_read("reference/xiao2018/model.ini", &ini, &err);
    if (!rc) rc = gq_case_parse(ini, "reference/xiao2018", &c, &err);
    if (!rc) rc = gq_sweep_settings_read(ini, &st, &err);
    if (!rc) rc = gq_model_build(c, &m, &err);
    if (!rc) {
        int n = m->ndof;
        K = malloc(sizeof *K * (size_t)n * n);
        C = malloc(sizeof *C * (size_t)n * n);
        r = malloc(sizeof *r * (size_t)n);
        if (!K || !C || !r) rc = GQ_ENOMEM;
        if (!rc) {
            gq_model_stiffness(m, K);
            rc = gq_damping_matrix(&c->damping, n, m->M, K, C, &err);
        }
        if (!rc) rc = gq_base_influence(c, m, st.dir, r, &err);
        if (!rc && (dump_matrix(dir, "M.txt", n, n, m->M) || dump_matrix(dir, "K.txt", n, n, K) ||
                    dump_matrix(dir, "C.txt", n, n, C) || dump_matrix(dir, "r.txt", n, 1, r)))
            rc = GQ_EIO;
        char path[1200];
        snprintf(path, sizeof path, "%s/profile.txt", dir);
        FILE *f = rc ? NULL : fopen(path, "w");
        if (!rc && !f) rc = GQ_EIO;
        if (f) {
            fprintf(f, "%d %.17g %.17g %d\n", st.prof.phase, st.prof.f_low_hz, st.prof.n_oct_per_min, st.prof.nseg);
            for (int s = 0; s < st.prof.nseg; s++)
                fprintf(f, "%d %.17g %.17g %.17g\n", st.prof.seg_kind[s], st.prof.seg_level[s], st.prof.seg_t_s[s],
                        st.prof.seg_t_s[s + 1]);
            if (fclose(f) != 0) rc = GQ_EIO;
        }
    }
    if (rc) {
        char buf[1400];
        fprintf(stderr, "gearqual bench --dump-sweep %s: %s\n", dir,
                err.msg[0] ? gq_error_format(&err, buf, sizeof buf) : "cannot write");
    } else
        printf("sweep matrices and profile written to %s (rtol %g, atol %g)\n", dir, st.rtol, st.atol);
    free(K);
    free(C);
    free(r);
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(ini);
    return rc ? 1 : 0;
}
