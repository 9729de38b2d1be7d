/*
** gq_pipeline.h -- one run of one case: read -> model -> analyses -> checks
** -> render -> report (src/cli/pipeline.c). Called by main and by the whole-case
** regression tests.
**
**     gq_pipeline_opts o = { .case_dir = "reference/xiao2018", .out_dir = "out",
**                            .template_dir = "templates" };
**     gq_pipeline_summary s;
**     int rc = gq_pipeline_run(&o, &s, &err);   // rc: GQ_OK or a gq_status
**     // s.n_fail + s.n_error > 0: some check failed
**     // s.n_req_not_met + s.n_req_error > 0: a requirement is not met
*/
#ifndef GQ_PIPELINE_H
#define GQ_PIPELINE_H

#include "gq_core.h"

typedef struct gq_pipeline_opts {
    const char *case_dir;      /* folder with model.ini and expected.ini */
    const char *out_dir;       /* evidence package folder (created) */
    const char *template_dir;  /* report templates */
    const char *only;          /* NULL or comma list of analyses */
    const char *command_line;  /* for provenance */
    const char *baseline;      /* NULL, or a run folder / results.json to compare with (report chapter) */
    int no_output;             /* 1: compute and check only, write nothing */
    int no_checks;             /* 1: no expected.ini is read, the run has zero checks (verdict NO CHECKS) */
    int nightly;               /* 1: [sweep] crosscheck = full whatever the case says (the full-length ARKODE sweep) */
    /* progress report per stage (may be NULL): fmt has one %s for a */
    void (*progress)(const char *fmt, const char *a, double seconds, void *user);
    void *progress_user;
    /* the run's timeline (may be NULL): each stage, analysis and output file
    ** as it ends, with its start and end in seconds from the run's start;
    ** called from the analyses' threads too (the callee must be thread-safe) */
    void (*span)(const char *what, double t0_s, double t1_s, void *user);
    void *span_user;
} gq_pipeline_opts;

typedef struct gq_pipeline_summary {
    char case_name[128];
    int n_checks, n_pass, n_fail, n_skip, n_error;
    int n_analysis_failed;
    /* requirements (CASE/requirements.ini): 0 when the case has none */
    int n_requirements, n_req_met, n_req_not_met, n_req_error;
    int baseline_changed;      /* with a baseline: 1 when a verdict changed or a value moved beyond the threshold */
    double total_time_s;
} gq_pipeline_summary;

/* Run one case. Returns GQ_OK when the package was written (whatever the
** verdicts), or the status of the first fatal error (GQ_EINPUT for bad input,
** GQ_EIO for an unwritable OUT, ...) with err filled; then nothing in OUT was
** changed. An analysis that fails is recorded (its checks become ERROR and
** n_analysis_failed counts it; err holds its message) and the run goes on. */
int gq_pipeline_run(const gq_pipeline_opts *o, gq_pipeline_summary *sum, gq_error *err);

#endif
