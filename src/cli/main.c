/*
** main.c -- the gearqual command line. The only place that prints to the
** user and decides the exit status:
**     0  every check passed
**     1  a check failed, or an analysis failed numerically
**     2  bad input (case files, command line) or an unusable output folder
*/
#include <libgen.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cairo.h>
#include <fontconfig/fontconfig.h>

#include "gq_core.h"
#include "gq_analysis.h"
#include "gq_pipeline.h"
#include "gq_publish.h"
#include "gq_io.h"

int gq_cmd_bench(int argc, char **argv);
int gq_cmd_calibrate(int argc, char **argv);
int gq_cmd_diff(int argc, char **argv);
int gq_cmd_study(int argc, char **argv);
int gq_cmd_fit_torque(int argc, char **argv);
int gq_cmd_fit_supports(int argc, char **argv);


static void usage(FILE *f)
{
    fprintf(f,
        "usage: gearqual run [CASE ...] [-o OUT] [--only A,B] [--baseline DIR] [--nightly] [--no-checks] [-q]\n"
        "       gearqual validate CASE ...\n"
        "       gearqual calibrate CASE -o FILE\n"
        "       gearqual fit-torque CASE -o FILE\n"
        "       gearqual fit-supports CASE -o FILE [--declared]\n"
        "       gearqual diff BASELINE NEW -o OUT\n"
        "       gearqual verify OUT\n"
        "       gearqual bench [--loadshare]\n"
        "       gearqual study plan|run|slurm|merge|status ...   (gearqual study --help)\n"
        "       gearqual --help | --version\n"
        "\n"
        "run        run every analysis of CASE (default reference/xiao2018), check the\n"
        "           results against CASE/expected.ini and write the evidence package to\n"
        "           OUT (default out): report.pdf, results.json, junit.xml, figures/,\n"
        "           data/, MANIFEST.sha256. With several cases, OUT/<case>/ each and\n"
        "           OUT/summary.txt, OUT/junit.xml across cases. --baseline DIR adds a\n"
        "           chapter comparing this run with the run in DIR (one case only).\n"
        "           --nightly runs the sweep's ARKODE cross-check over the whole sweep\n"
        "           ([sweep] crosscheck = full) instead of the windows that matter, and the\n"
        "           dynamic load sharing by ARKODE ([loadshare] dynamic_solver = arkode).\n"
        "           --no-checks computes and reports without reading expected.ini.\n"
        "validate   read and check the case files only; write nothing.\n"
        "calibrate  update the uncertain parameters of CASE ([calibration]) against the\n"
        "           reference values flagged role = calibration; write the model to FILE.\n"
        "fit-torque fit the input torque of CASE (the one load parameter) to the static\n"
        "           load-sharing reference named by [loadshare] torque_target.\n"
        "fit-supports the support readings of the dynamic reachable sets: the extreme x/y\n"
        "           anisotropy scales at which every calibration check the case passes\n"
        "           still passes; writes the model with dynamic_reachable_supports to FILE.\n"
        "diff       compare two runs (results.json or run folders) quantity by quantity.\n"
        "verify     check the package in OUT (and each case folder of a multi-case OUT)\n"
        "           against its MANIFEST.sha256; names the first file that differs.\n"
        "           Exit 0 verified, 1 a file differs, 2 no package.\n"
        "bench      print speed and memory figures of each stage.\n"
        "study      parameter studies and nightly suites: plan one case per run, run them\n"
        "           on a local pool or a Slurm job array, merge the results.\n"
        "\n"
        "exit status: 0 every check that ran passed (and at least one ran) and every\n"
        "requirement is met, 1 a check failed or is in ERROR, no check ran, or a requirement\n"
        "is not met (or could not be evaluated), 2 bad input.\n");
}

static void on_progress(const char *fmt, const char *a, double s, void *user)
{
    (void)user;
    fprintf(stderr, "gearqual: ");
    fprintf(stderr, fmt, a);
    fprintf(stderr, " (%.3f s)\n", s);
}

/* templates/ beside the executable, one level up, or in the working folder. */
static void find_templates(char *out, size_t n)
{
    const char *env = getenv("GQ_TEMPLATE_DIR");
    if (env && env[0]) { snprintf(out, n, "%s", env); return; }
    char exe[PATH_MAX];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len > 0) {
        exe[len] = 0;
        char *d = dirname(exe);
        const char *cand[2] = { "%s/templates", "%s/../templates" };
        for (int i = 0; i < 2; i++) {
            char p[PATH_MAX + 32];
            snprintf(p, sizeof p, cand[i], d);
            struct stat st;
            if (stat(p, &st) == 0 && S_ISDIR(st.st_mode)) { snprintf(out, n, "%s", p); return; }
        }
    }
    snprintf(out, n, "templates");
}

static const char *base_name(const char *path, char *buf, size_t n)
{
    snprintf(buf, n, "%s", path);
    size_t l = strlen(buf);
    while (l > 1 && buf[l - 1] == '/') buf[--l] = 0;
    char *s = strrchr(buf, '/');
    return s ? s + 1 : buf;
}

/* Read a whole small file; NULL on failure. */
/* Text as an XML attribute value: markup and quotes escaped, control bytes dropped. */
static void xml_attr(FILE *f, const char *s)
{
    for (const char *c = s; *c; c++) {
        switch (*c) {
        case '<': fputs("&lt;", f); break;
        case '>': fputs("&gt;", f); break;
        case '&': fputs("&amp;", f); break;
        case '"': fputs("&quot;", f); break;
        default: if ((unsigned char)*c >= 0x20) fputc(*c, f);
        }
    }
}

/* Nightly use of several cases: OUT/junit.xml holding every case's
** <testsuite> and OUT/summary.txt with one line per case, each written to a
** temporary name and renamed. Returns 0, or -1 when a file could not be
** written (reported on stderr). */
static int write_summary(const char *out, int nc, const char *const *odirs, const char *const *lines,
                         const char *const *names, const int *ran)
{
    char tmp[PATH_MAX + 32], dst[PATH_MAX + 32];
    snprintf(tmp, sizeof tmp, "%s/junit.xml.tmp", out);
    snprintf(dst, sizeof dst, "%s/junit.xml", out);
    FILE *f = fopen(tmp, "w");
    if (!f) { fprintf(stderr, "gearqual: cannot write %s\n", tmp); return -1; }
    fprintf(f, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"gearqual\">\n");
    for (int i = 0; i < nc; i++) {
        char p[PATH_MAX + 32];
        snprintf(p, sizeof p, "%s/junit.xml", odirs[i]);
        char *x = ran[i] ? gq_io_read_text(p, NULL, NULL) : NULL; /* never a package an earlier run left */
        const char *a = x ? strstr(x, "<testsuite ") : NULL;
        const char *b = NULL;   /* the last suite's end: a case may have two (checks, requirements) */
        for (const char *q = a ? strstr(a, "</testsuite>") : NULL; q; q = strstr(q + 1, "</testsuite>")) b = q;
        if (a && b) {
            fprintf(f, "  %.*s</testsuite>\n", (int)(b - a), a);
        } else { /* the case did not run: one erroring test case, the message escaped */
            fputs("  <testsuite name=\"", f);
            xml_attr(f, names[i]);
            fputs("\" tests=\"1\" failures=\"0\" errors=\"1\" skipped=\"0\">\n    <testcase classname=\"", f);
            xml_attr(f, names[i]);
            fputs("\" name=\"run\"><error message=\"", f);
            xml_attr(f, lines[i]);
            fprintf(f, "\"/></testcase>\n  </testsuite>\n");
        }
        free(x);
    }
    fprintf(f, "</testsuites>\n");
    if (fclose(f) != 0 || rename(tmp, dst) != 0) { fprintf(stderr, "gearqual: cannot write %s\n", dst); return -1; }
    snprintf(tmp, sizeof tmp, "%s/summary.txt.tmp", out);
    snprintf(dst, sizeof dst, "%s/summary.txt", out);
    f = fopen(tmp, "w");
    if (!f) { fprintf(stderr, "gearqual: cannot write %s\n", tmp); return -1; }
    for (int i = 0; i < nc; i++) fprintf(f, "%s\n", lines[i]);
    if (fclose(f) != 0 || rename(tmp, dst) != 0) { fprintf(stderr, "gearqual: cannot write %s\n", dst); return -1; }
    return 0;
}

static int cmd_run(int argc, char **argv, int validate_only)
{
    const char *out = "out", *only = NULL, *baseline = NULL;
    int quiet = validate_only, no_checks = 0, nightly = 0;
    const char *cases[256];
    int nc = 0;
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "-o") && i + 1 < argc) out = argv[++i];
        else if (!strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
        else if (!strcmp(argv[i], "--baseline") && i + 1 < argc) baseline = argv[++i];
        else if (!strcmp(argv[i], "--no-checks")) no_checks = 1;
        else if (!strcmp(argv[i], "-q") || !strcmp(argv[i], "--quiet")) quiet = 1;
        else if (!strcmp(argv[i], "--nightly")) nightly = 1;
        else if (argv[i][0] == '-') {
            fprintf(stderr, "gearqual: unknown option %s\n", argv[i]);
            usage(stderr);
            return 2;
        } else if (nc < 256) cases[nc++] = argv[i];
    }
    if (nc == 0) cases[nc++] = "reference/xiao2018";
    /* the command line is validated before any case is read */
    if (only) {
        gq_error e;
        gq_error_clear(&e);
        if (!only[0]) gq_error_set(&e, GQ_EINPUT, NULL, 0, "--only", "empty list of analyses");
        else gq_analysis_check_only(only, &e);
        if (e.code != GQ_OK) {
            char eb[1400];
            fprintf(stderr, "gearqual: %s\n", gq_error_format(&e, eb, sizeof eb));
            return 2;
        }
    }
    if (nc > 1) { /* OUT/<folder name> per case: two cases of one name would overwrite each other */
        for (int i = 0; i < nc; i++)
            for (int j = 0; j < i; j++) {
                char b1[PATH_MAX], b2[PATH_MAX];
                const char *n1 = base_name(cases[i], b1, sizeof b1), *n2 = base_name(cases[j], b2, sizeof b2);
                if (strcmp(n1, n2) == 0) {
                    fprintf(stderr, "gearqual: cases %s and %s have the same folder name '%s': each case is "
                                    "written to OUT/<folder name>; run them into separate OUT folders\n",
                            cases[j], cases[i], n1);
                    return 2;
                }
            }
    }

    /* several cases: OUT's own package (summary.txt, junit.xml) is published
    ** like a case's, and its lock keeps a second multi-case run out */
    gq_pub *sumpub = NULL;
    if (nc > 1 && !validate_only) {
        gq_error e;
        gq_error_clear(&e);
        if (gq_pub_begin(out, &sumpub, &e) != GQ_OK) {
            char eb[1400];
            fprintf(stderr, "gearqual: %s\n", gq_error_format(&e, eb, sizeof eb));
            return 2;
        }
    }

    char cmdline[2048] = "";
    for (int i = 0; i < argc; i++) {
        size_t l = strlen(cmdline);
        snprintf(cmdline + l, sizeof cmdline - l, "%s%s", i ? " " : "", argv[i]);
    }
    char tdir[PATH_MAX + 64];
    find_templates(tdir, sizeof tdir);

    int worst = 0, tot_pass = 0, tot_checks = 0;
    static char odirs[256][PATH_MAX], lines[256][512], bases[256][PATH_MAX], names[256][PATH_MAX];
    const char *odir_p[256], *line_p[256], *name_p[256];
    int ran[256] = { 0 };
    for (int ci = 0; ci < nc; ci++) {
        char *odir = odirs[ci], bn[PATH_MAX];
        odir_p[ci] = odir;
        line_p[ci] = lines[ci];
        name_p[ci] = base_name(cases[ci], names[ci], sizeof names[ci]);
        if (nc > 1) snprintf(odir, PATH_MAX, "%.2000s/%.1000s", out, base_name(cases[ci], bn, sizeof bn));
        else snprintf(odir, PATH_MAX, "%s", out);
        if (baseline && nc > 1) snprintf(bases[ci], PATH_MAX, "%.2000s/%.1000s", baseline, bn);
        else if (baseline) snprintf(bases[ci], PATH_MAX, "%s", baseline);
        gq_pipeline_opts o = { 0 };
        o.case_dir = cases[ci];
        o.out_dir = odir;
        o.template_dir = tdir;
        o.only = only;
        o.nightly = nightly;
        o.baseline = baseline ? bases[ci] : NULL;
        o.command_line = cmdline;
        o.no_output = validate_only;
        o.no_checks = no_checks;
        o.progress = quiet ? NULL : on_progress;
        gq_pipeline_summary s;
        gq_error err;
        gq_error_clear(&err);
        int rc = gq_pipeline_run(&o, &s, &err);
        char eb[2048];
        if (rc != GQ_OK) {
            fprintf(stderr, "gearqual: %s: %s\n", cases[ci], gq_error_format(&err, eb, sizeof eb));
            snprintf(lines[ci], sizeof lines[ci], "%s: ERROR %.400s", cases[ci], eb);
            int code = (rc == GQ_EINPUT || rc == GQ_EIO) ? 2 : 1;
            if (code > worst) worst = code;
            if (nc > 1 && !validate_only) { /* its older package must not look current */
                gq_error e2;
                gq_error_clear(&e2);
                if (gq_pub_retire(odir, lines[ci], &e2) != GQ_OK)
                    fprintf(stderr, "gearqual: %s: %s\n", odir, gq_error_format(&e2, eb, sizeof eb));
            }
            continue;
        }
        if (s.n_analysis_failed)
            fprintf(stderr, "gearqual: %s: %d analysis failed; first: %s\n", cases[ci], s.n_analysis_failed,
                    gq_error_format(&err, eb, sizeof eb));
        ran[ci] = 1;
        int failed = s.n_fail + s.n_error + s.n_analysis_failed;
        /* a verdict counts only checks that ran: none ran is not a pass */
        const char *verdict = failed ? "FAIL" : s.n_pass == 0 ? "NO CHECKS" : "PASS";
        /* a requirement not met (or not evaluable) fails the run like a failed check */
        int qfailed = s.n_req_not_met + s.n_req_error;
        char qline[160] = "";
        if (s.n_requirements)
            snprintf(qline, sizeof qline, "  [requirements: %d met, %d not met, %d not evaluable: %s]",
                     s.n_req_met, s.n_req_not_met, s.n_req_error, qfailed ? "NOT MET" : "ALL MET");
        if (validate_only)
            printf("%s: valid (%d checks defined)\n", cases[ci], s.n_checks);
        else {
            snprintf(lines[ci], sizeof lines[ci],
                     "%s: %s  %d checks: %d pass, %d fail, %d error, %d skipped  (%.2f s)  -> %.200s%s%s",
                     s.case_name, verdict, s.n_checks, s.n_pass, s.n_fail, s.n_error,
                     s.n_skip, s.total_time_s, odir,
                     baseline ? (s.baseline_changed ? "  [changed against the baseline]"
                                                    : "  [unchanged against the baseline]") : "", qline);
            printf("%s\n", lines[ci]);
        }
        tot_pass += s.n_pass;
        tot_checks += s.n_checks;
        if (!validate_only && (strcmp(verdict, "PASS") != 0 || qfailed) && worst < 1) worst = 1;
    }
    if (nc > 1 && !validate_only) {
        gq_error e;
        gq_error_clear(&e);
        char eb[1400];
        int bad = write_summary(gq_pub_dir(sumpub), nc, odir_p, line_p, name_p, ran) != 0;
        if (!bad && gq_io_write_manifest(gq_pub_dir(sumpub), &e) != GQ_OK) {
            fprintf(stderr, "gearqual: %s\n", gq_error_format(&e, eb, sizeof eb));
            bad = 1;
        }
        if (bad) gq_pub_abort(sumpub);
        else if (gq_pub_commit(sumpub, &e) != GQ_OK) {
            fprintf(stderr, "gearqual: %s\n", gq_error_format(&e, eb, sizeof eb));
            bad = 1;
        }
        sumpub = NULL;
        if (bad && worst < 2) worst = 2;
        printf("all cases: %d of %d checks pass; exit %d (summary: %s/summary.txt, %s/junit.xml)\n",
               tot_pass, tot_checks, worst, out, out);
    }
    return worst;
}

/* gearqual verify OUT: OUT's package against its MANIFEST.sha256 and, for a
** multi-case OUT, every case folder's. Exit 0 verified, 1 a file differs,
** is missing or unlisted (or a case holds no current package), 2 no package. */
static int cmd_verify(int argc, char **argv)
{
    if (argc != 3 || argv[2][0] == '-') {
        fprintf(stderr, "usage: gearqual verify OUT\n");
        return 2;
    }
    const char *out = argv[2];
    int worst = 0, n = 0, nsub = 0;
    gq_error e;
    gq_error_clear(&e);
    char eb[1400];
    int top = gq_pub_verify(out, &n, &e);
    DIR *d = opendir(out);
    struct dirent *de;
    while (d && (de = readdir(d))) {
        if (de->d_name[0] == '.') continue;
        char sub[PATH_MAX + 300], probe[PATH_MAX + 400];
        snprintf(sub, sizeof sub, "%s/%s", out, de->d_name);
        struct stat st;
        if (lstat(sub, &st) != 0 || !S_ISDIR(st.st_mode)) continue;
        snprintf(probe, sizeof probe, "%s/.lock", sub);
        if (lstat(probe, &st) != 0) continue; /* not an output folder of gearqual */
        nsub++;
        int m = 0;
        gq_error se;
        gq_error_clear(&se);
        int r = gq_pub_verify(sub, &m, &se);
        if (r == GQ_VERIFY_OK) printf("%s: verified, %d files match MANIFEST.sha256\n", sub, m);
        else fprintf(stderr, "gearqual: verify %s: %s\n", sub, gq_error_format(&se, eb, sizeof eb));
        if (r != GQ_VERIFY_OK && worst < 1) worst = 1;
    }
    if (d) closedir(d);
    if (top == GQ_VERIFY_OK) printf("%s: verified, %d files match MANIFEST.sha256\n", out, n);
    else fprintf(stderr, "gearqual: verify %s: %s\n", out, gq_error_format(&e, eb, sizeof eb));
    if (top == GQ_VERIFY_DIFFERS) worst = worst > 1 ? worst : 1;
    if (top == GQ_VERIFY_UNREADABLE) worst = nsub ? (worst > 1 ? worst : 1) : 2;
    return worst;
}

/* Release the font caches cairo and fontconfig keep for the life of the
** process, so that a leak checker sees only what gearqual itself holds. */
static void release_caches(void)
{
    cairo_debug_reset_static_data();
    FcFini();
}

int main(int argc, char **argv)
{
#ifdef __GLIBC__
    /* Large blocks (image buffers of the figures, the OSMesa renderer's and the
    ** solvers' work arrays) are allocated and freed again and again in one run:
    ** from the heap, kept after free, rather than a fresh zeroed mapping each
    ** time (a page fault per 4 KiB; measured on the flagship: system time
    ** 0.31 s against 0.40 s, the 3-D mode shapes a tenth less CPU, the same
    ** peak resident set). */
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
    atexit(release_caches);
    if (argc < 2) { usage(stderr); return 2; }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "--help") || !strcmp(cmd, "-h") || !strcmp(cmd, "help")) { usage(stdout); return 0; }
    if (!strcmp(cmd, "--version")) {
#ifdef GQ_GIT_COMMIT
        printf("gearqual %s (commit %s)\n", GQ_VERSION, GQ_GIT_COMMIT);
#else
        printf("gearqual %s\n", GQ_VERSION);
#endif
        return 0;
    }
    if (!strcmp(cmd, "run")) return cmd_run(argc, argv, 0);
    if (!strcmp(cmd, "validate")) return cmd_run(argc, argv, 1);
    if (!strcmp(cmd, "bench")) return gq_cmd_bench(argc, argv);
    if (!strcmp(cmd, "verify")) return cmd_verify(argc, argv);
    if (!strcmp(cmd, "calibrate")) return gq_cmd_calibrate(argc - 1, argv + 1); /* argv[0] = "calibrate" */
    if (!strcmp(cmd, "fit-torque")) return gq_cmd_fit_torque(argc - 1, argv + 1);
    if (!strcmp(cmd, "fit-supports")) return gq_cmd_fit_supports(argc - 1, argv + 1);
    if (!strcmp(cmd, "diff")) return gq_cmd_diff(argc, argv);                  /* argv[1] = "diff" */
    if (!strcmp(cmd, "study")) return gq_cmd_study(argc - 1, argv + 1);        /* argv[0] = "study" */
    fprintf(stderr, "gearqual: unknown command '%s'\n", cmd);
    usage(stderr);
    return 2;
}
