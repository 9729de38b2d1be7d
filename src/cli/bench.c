/*
** bench.c -- `gearqual bench` (make bench): speed and memory figures of each
** stage, printed. Never a test: figures are measurements, not verdicts.
*/
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include "gq_analysis.h"
#include "gq_modal.h"
#include "gq_pipeline.h"
#include "gq_core.h"

int gq_cmd_bench(int argc, char **argv);
/* each module's figures (src/cli/bench_*.c) */
int gq_bench_stiffness(FILE *out);
int gq_bench_transport(FILE *out);
int gq_bench_loadshare(FILE *out);
int gq_bench_report(FILE *out);
int gq_bench_dump_sweep(const char *dir);
void gq_bench_target(const char *what, const char *value, const char *target, int met);

/* The figures that have a target, collected as the modules print them and
** repeated at the end beside their targets (met: 1 yes, 0 no, -1 a ratio
** without a target, -2 met on this machine where the target is another's). */
enum { MAX_TARGETS = 24 };
static struct { char what[64], value[64], target[80]; int met; } g_targets[MAX_TARGETS];
static int g_ntargets;

void gq_bench_target(const char *what, const char *value, const char *target, int met)
{
    if (g_ntargets >= MAX_TARGETS) return;
    snprintf(g_targets[g_ntargets].what, sizeof g_targets[0].what, "%s", what);
    snprintf(g_targets[g_ntargets].value, sizeof g_targets[0].value, "%s", value);
    snprintf(g_targets[g_ntargets].target, sizeof g_targets[0].target, "%s", target ? target : "");
    g_targets[g_ntargets].met = met;
    g_ntargets++;
}


static long peak_rss_kib(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss;
}

/* Time gq_modal_solve on the model of a case. */
static int bench_modal(FILE *out, const char *casedir)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/model.ini", casedir);
    gq_error err;
    gq_error_clear(&err);
    gq_ini *ini = NULL;
    gq_case *c = NULL;
    gq_model *m = NULL;
    if (gq_ini_read(path, &ini, &err) || gq_case_parse(ini, casedir, &c, &err) ||
        gq_model_build(c, &m, &err)) {
        char eb[1400];
        fprintf(out, "modal      %-28s skipped: %s\n", casedir, gq_error_format(&err, eb, sizeof eb));
        gq_case_free(c);
        gq_ini_free(ini);
        return 0;
    }
    int n = m->ndof;
    double *K = malloc(sizeof(double) * (size_t)n * n);
    gq_modal *md = gq_modal_alloc(n);
    gq_model_stiffness(m, K);
    int reps = 200;
    double t0 = gq_wall_s();
    for (int r = 0; r < reps; r++) gq_modal_solve(m, K, md, &err);
    double dt = (gq_wall_s() - t0) / reps;
    fprintf(out, "modal      %-28s %3d DOF  eigen-solve + classification %8.3f ms\n", casedir, n, 1e3 * dt);
    free(K);
    gq_modal_free(md);
    gq_model_free(m);
    gq_case_free(c);
    gq_ini_free(ini);
    return 0;
}

static double stage_sum_s; /* the stages' times as reported, summed */

static void on_stage(const char *fmt, const char *a, double s, void *user)
{
    FILE *out = user;
    char buf[256];
    snprintf(buf, sizeof buf, fmt, a);
    fprintf(out, "pipeline   %-44s %8.3f s\n", buf, s);
    stage_sum_s += s;
}

/* The timeline of the first package run (gq_pipeline_opts.span): each
** stage, analysis and output file with its start and end. */
typedef struct span_rec { char what[64]; double t0, t1; } span_rec;
static span_rec g_spans[128];
static int g_nspans;
static pthread_mutex_t g_span_mu = PTHREAD_MUTEX_INITIALIZER;

static void on_span(const char *what, double t0, double t1, void *user)
{
    (void)user;
    pthread_mutex_lock(&g_span_mu);
    if (g_nspans < (int)(sizeof g_spans / sizeof g_spans[0])) {
        snprintf(g_spans[g_nspans].what, sizeof g_spans[0].what, "%s", what);
        g_spans[g_nspans].t0 = t0;
        g_spans[g_nspans].t1 = t1;
        g_nspans++;
    }
    pthread_mutex_unlock(&g_span_mu);
}

static int by_start(const void *a, const void *b)
{
    const span_rec *p = a, *q = b;
    return p->t0 < q->t0 ? -1 : p->t0 > q->t0 ? 1 : 0;
}

/* The timeline in start order; then what follows the analyses (the
** stages after the last analysis ends, each on the critical path). */
static void print_timeline(FILE *out, double wall)
{
    qsort(g_spans, (size_t)g_nspans, sizeof g_spans[0], by_start);
    double checks = -1.0, an_end = 0.0;
    for (int i = 0; i < g_nspans; i++) {
        fprintf(out, "timeline   %-44s %8.3f .. %6.3f s  (%6.3f s)\n", g_spans[i].what, g_spans[i].t0, g_spans[i].t1,
                g_spans[i].t1 - g_spans[i].t0);
        if (!strcmp(g_spans[i].what, "checks")) checks = g_spans[i].t0;
    }
    for (int i = 0; i < g_nspans && checks >= 0.0; i++) {   /* the analyses: what ends before the checks */
        const char *w = g_spans[i].what;
        if (g_spans[i].t1 <= checks && strcmp(w, "read case") && strcmp(w, "build model") && strcmp(w, "figures ahead") &&
            g_spans[i].t1 > an_end)
            an_end = g_spans[i].t1;
    }
    if (an_end > 0.0)
        fprintf(out, "timeline   after the last analysis ends                 %8.3f s of %.3f s wall\n", wall - an_end, wall);
}

static double cpu_now_s(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_utime.tv_sec + 1e-6 * ru.ru_utime.tv_usec + ru.ru_stime.tv_sec + 1e-6 * ru.ru_stime.tv_usec;
}

int gq_cmd_bench(int argc, char **argv)
{
    for (int i = 1; i + 1 < argc; i++)
        if (strcmp(argv[i], "--dump-sweep") == 0) return gq_bench_dump_sweep(argv[i + 1]);
    FILE *out = stdout;
    for (int i = 1; i < argc; i++)   /* the load-sharing figures alone (a quick comparison) */
        if (strcmp(argv[i], "--loadshare") == 0) return gq_bench_loadshare(out) ? 1 : 0;
    fprintf(out, "gearqual %s bench  (one process, wall-clock; peak RSS at the end)\n", GQ_VERSION);
    bench_modal(out, "reference/lin_parker1999/n3");
    bench_modal(out, "reference/xiao2018");
    fflush(out);
    gq_bench_stiffness(out);
    fflush(out);
    gq_bench_transport(out);
    fflush(out);
    gq_bench_loadshare(out);
    fflush(out);
    gq_bench_report(out);
    fflush(out);

    /* The machine's speed against the 2-core reference machine, where a
    ** reference timing measured here is given: SciPy RK45 on the full sweep
    ** (scripts/scipy_rk45_sweep.py) took 340 s of CPU there. */
    const double scipy_ref_s = 340.0;
    const char *sh = getenv("GQ_BENCH_SCIPY_RK45_S");
    double speed = sh && *sh && atof(sh) > 0.0 ? scipy_ref_s / atof(sh) : 0.0; /* reference time / time here */
    double best_wall = HUGE_VAL, best_cpu = 0.0, wall1 = 0.0;
    int runs_ok = 0;
    for (int run = 0; run < 3; run++) { /* the fastest of 3: a shared core only ever adds time */
        char tmpl[] = "/tmp/gearqual-bench-XXXXXX";
        char *dir = mkdtemp(tmpl);
        if (!dir) break;
        gq_pipeline_opts o = { 0 };
        o.case_dir = "reference/xiao2018";
        o.out_dir = dir;
        o.template_dir = "templates";
        o.command_line = "gearqual bench";
        o.progress = run == 0 ? on_stage : NULL;
        o.progress_user = out;
        o.span = run == 0 ? on_span : NULL;
        gq_pipeline_summary s;
        gq_error err;
        gq_error_clear(&err);
        stage_sum_s = run == 0 ? 0.0 : stage_sum_s;
        double t0 = gq_wall_s(), c0 = cpu_now_s();
        int rc = gq_pipeline_run(&o, &s, &err);
        char eb[1400];
        if (rc) fprintf(out, "pipeline   failed: %s\n", gq_error_format(&err, eb, sizeof eb));
        double wall = gq_wall_s() - t0, cpu = cpu_now_s() - c0;
        fprintf(out, "pipeline   whole flagship evidence package, run %d         %8.3f s wall (user+sys cpu %.3f s)  "
                     "[target < 3 s on a 2-core reference machine]\n", run + 1, wall, cpu);
        if (run == 0) {
            wall1 = wall;
            print_timeline(out, wall);
        }
        if (!rc) {
            runs_ok++;
            if (wall < best_wall) { best_wall = wall; best_cpu = cpu; }
        }
        char cmd[256];
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
        if (system(cmd) != 0) fprintf(out, "bench: could not remove %s\n", dir);
    }
    if (runs_ok > 0) {
        char v[64], t[80];
        fprintf(out, "pipeline   package / sum of stages (run 1): %.3f s / %.3f s = %.2f (< 1: stages overlap on the cores)\n",
                wall1, stage_sum_s, wall1 / (stage_sum_s > 0 ? stage_sum_s : 1e-9));
        snprintf(v, sizeof v, "%.2f s wall (%.2f s cpu), fastest of 3", best_wall, best_cpu);
        /* the target is on the reference machine: without this machine's speed against it
        ** (GQ_BENCH_SCIPY_RK45_S) a wall time here says neither met nor not met */
        gq_bench_target("whole flagship evidence package", v, "< 3 s on a 2-core reference machine",
                        speed > 0.0 ? -1 : best_wall >= 3.0 ? 0 : -2);
        if (speed > 0.0) {
            /* assumes the package scales with the machine as SciPy RK45's CPU time does */
            snprintf(v, sizeof v, "%.2f s (%.2f s x %.2f)", best_wall * speed, best_wall, speed);
            snprintf(t, sizeof t, "< 3 s (speed: SciPy RK45 %.0f s there / %.1f s here)", scipy_ref_s, atof(sh));
            gq_bench_target("  the same on the reference machine", v, t, best_wall * speed < 3.0);
        }
        snprintf(v, sizeof v, "%.2f (run 1)", wall1 / (stage_sum_s > 0 ? stage_sum_s : 1e-9));
        gq_bench_target("package / sum of stages", v, "< 1: stages overlap", -1);
    }
    fprintf(out, "memory     peak resident set size                       %8ld KiB\n", peak_rss_kib());
    if (speed > 0.0)
        fprintf(out, "\ntargets (measured here; this machine is %.2fx the 2-core reference machine by SciPy RK45's time on "
                     "the full sweep, GQ_BENCH_SCIPY_RK45_S = %s s here against %.0f s there)\n", speed, sh, scipy_ref_s);
    else
        fprintf(out, "\ntargets (measured here; this machine's speed against the 2-core reference machine is not "
                     "measured (set GQ_BENCH_SCIPY_RK45_S to SciPy RK45's seconds here): read the ratios)\n");
    for (int i = 0; i < g_ntargets; i++)
        fprintf(out, "  %-34s %-30s %-40s %s\n", g_targets[i].what, g_targets[i].value, g_targets[i].target,
                g_targets[i].met == -2 ? "met here; unknown there (machine speed not measured)"
                : g_targets[i].met < 0 ? "" : g_targets[i].met ? "met" : "NOT met");
    return 0;
}
