/*
** gq_study.h -- parameter studies and nightly suites: a study file
** (study.ini, docs/study-format.md) names a base case, the parameters to vary
** (a grid, a list, or seeded random sampling with a distribution and bounds),
** the analyses to run and the quantities to collect. The pure part
** (src/study/) parses the file, expands it into runs, writes each run's
** model.ini text, extracts collected quantities from a run's results and
** computes the statistics of the merged table. Planning, the executors (local
** process pool, Slurm job arrays) and the merge are I/O and live in
** src/cli/cmd_study.c; the study report PDF in src/report/study_pdf.c.
**
** Usage (what `gearqual study plan` does):
**     gq_ini *ini; gq_ini_read("study.ini", &ini, &err);
**     gq_study *s = NULL;
**     gq_study_parse(ini, &s, &err);                    // strict: file, line, key
**     gq_study_plan *p = NULL;
**     gq_study_expand(s, &p, &err);                     // p->n runs, p->value[run * s->np + j]
**     char *text = NULL;
**     gq_study_model_text(base_model_text, s, p, run, provenance, &text, &err);
**     ...
**     gq_study_plan_free(p); gq_study_free(s); gq_ini_free(ini);
**
** Random sampling is deterministic on every machine: xoshiro256** (Blackman
** and Vigna 2018) seeded through splitmix64 (Steele, Lea and Flood 2014) from
** (seed, sample index), so sample i does not depend on how many samples the
** study has; uniforms are exact 53-bit fractions; normal deviates by the polar
** method of Marsaglia (uses only sqrt and log); every sampled value is rounded
** to 10 significant digits, the value written into the case, so a last-bit
** difference of log() between C libraries cannot change a planned case.
*/
#ifndef GQ_STUDY_H
#define GQ_STUDY_H

#include <stdint.h>

#include "gq_core.h"
#include "gq_ini.h"
#include "gq_results.h"

#define GQ_STUDY_MAX_PARAMS 64
#define GQ_STUDY_MAX_VALUES 1024
#define GQ_STUDY_MAX_RUNS 100000
#define GQ_STUDY_MAX_COLLECT 64

enum { GQ_SAMPLING_GRID = 0, GQ_SAMPLING_LIST, GQ_SAMPLING_RANDOM, GQ_SAMPLING_POSTERIOR };
enum { GQ_DIST_UNIFORM = 0, GQ_DIST_NORMAL, GQ_DIST_LOGNORMAL };
enum { GQ_STUDY_CHECKS_BASE = 0, GQ_STUDY_CHECKS_NONE };

typedef struct gq_study_param {
    char name[64];         /* the [param.NAME] of the study file */
    char section[96];      /* model.ini section of the varied key ("stage.1") */
    char key[96];          /* model.ini key, as it is spelled there ("k_sp_N_per_m") */
    int line;              /* line of the [param.NAME] header */
    int nvalues;           /* grid / list: the values */
    double *values;
    int dist;              /* random: GQ_DIST_* */
    double lo, hi;         /* random: bounds (uniform: the range) */
    double mean, sd;       /* normal: mean, standard deviation; lognormal: median, sigma of ln */
} gq_study_param;

typedef struct gq_study_collect {
    char name[64];         /* column name in the merged table */
    char key[GQ_KEY_LEN];  /* results key */
    int row, col;          /* 0-based element */
    int check;             /* 1: "check:ID", the computed value of the run's check ID (key = ID) */
    int line;
} gq_study_collect;

typedef struct gq_study {
    char name[64];         /* [study] name: letters, digits, '_', '-' */
    char title[160];
    char base[512];        /* base case folder as written (relative to the study file) */
    char only[256];        /* comma list of analyses ("" = every analysis) */
    int sampling;          /* GQ_SAMPLING_* */
    int samples;           /* random: number of samples */
    uint64_t seed;         /* random: seed */
    int checks;            /* GQ_STUDY_CHECKS_*: each run carries the base's expected.ini or none */
    int runs_per_task;     /* runs per shard (one Slurm array task), >= 1 */
    int np;
    gq_study_param p[GQ_STUDY_MAX_PARAMS];
    int nc;
    gq_study_collect q[GQ_STUDY_MAX_COLLECT];
    /* sampling = posterior: bound by gq_study_bind_posterior from the base
    ** case's model.ini (p[] = its calibrated parameters, SI); NULL before */
    struct gq_calib_spec *post;   /* the base's calibration spec (values = the calibrated point) */
    double *post_mu;              /* np: ln p at the calibrated point */
    double *post_L;               /* np x np row-major: lower Cholesky factor of the posterior covariance of ln p */
} gq_study;

typedef struct gq_study_plan {
    int n;                 /* runs */
    int np;                /* parameters per run */
    double *value;         /* n * np, row-major: value[run * np + j] */
    char (*name)[32];      /* "r0001", ... (1-based, zero-padded to the width of n, at least 4) */
} gq_study_plan;

/* Parse and strictly validate a study file (every key checked, unknown ones
** are errors). Errors: GQ_EINPUT naming file, line and section.key;
** GQ_ENOMEM. analysis names in `only` are checked against the registry. */
int gq_study_parse(gq_ini *ini, gq_study **out, gq_error *err);
void gq_study_free(gq_study *s);

/* sampling = posterior: bind the study to the base case's model.ini (held
** in base_ini, read by the caller): its [calibration.*] parameters become the
** study's parameters and its [calibration_posterior] covariance C of ln p the
** law of the draws, ln p = ln p_cal + L z (C = L L^T, z standard normal from
** xoshiro stream i), values rounded to 10 digits. Errors: GQ_EINPUT (no
** [calibration], no posterior, C not positive definite, more than
** GQ_STUDY_MAX_PARAMS parameters), GQ_ENOMEM. No-op for other samplings. */
int gq_study_bind_posterior(gq_study *s, gq_ini *base_ini, gq_error *err);

/* Expand into runs: grid (cartesian product, the last parameter varying
** fastest), list (the i-th value of every parameter), random (samples draws),
** posterior (samples draws of the bound posterior; GQ_EINPUT when unbound).
** Errors: GQ_EINPUT (more than GQ_STUDY_MAX_RUNS runs), GQ_ENOMEM. */
int gq_study_expand(const gq_study *s, gq_study_plan **out, gq_error *err);
void gq_study_plan_free(gq_study_plan *p);

/* Shards: runs [first, first + count) of shard k; the number of shards. */
int gq_study_nshards(const gq_study *s, const gq_study_plan *p);
void gq_study_shard_range(const gq_study *s, const gq_study_plan *p, int k, int *first, int *count);

/* The model.ini text of run `run`: the base text with each varied key's
** value replaced (a key absent from its section is added after the header, a
** missing section appended), [system] name set to "<study>_<run name>", and
** `provenance` (lines, may be NULL) prepended as comments. *out is malloc'd.
** Errors: GQ_EINPUT (the base has no [system] name), GQ_ENOMEM. */
int gq_study_model_text(const char *base_text, const gq_study *s, const gq_study_plan *p, int run,
                        const char *provenance, char **out, gq_error *err);

/* The collected quantity q of a run's results: element (row, col) of key
** (for a "check:ID" collect, gq_study_extract_check).
** GQ_EINPUT (with the key) when the key is absent, text, or the element out
** of range. */
int gq_study_extract(const gq_results *r, const gq_study_collect *q, double *out, gq_error *err);
/* "check:ID": the computed value of the run's check ID and its unit (unit_out
** may be NULL). GQ_EINPUT when the run has no such check or it has no finite
** computed value. */
struct gq_checks;
int gq_study_extract_check(const struct gq_checks *k, const gq_study_collect *q, double *out, char *unit_out,
                           size_t unit_n, gq_error *err);

/* Parse a collect expression "key", "key[i]", "key[i,j]" (1-based) or "check:ID" into q
** (name untouched). GQ_EINPUT on a malformed expression (message only). */
int gq_study_parse_collect(const char *expr, gq_study_collect *q, gq_error *err);

/* Statistics of one collected quantity over the runs that produced it.
** Percentiles interpolate linearly between order statistics (Hyndman and Fan
** 1996, definition 7: position (n - 1) p). argmin/argmax: the index (into x)
** of the first run reaching the extreme. */
typedef struct gq_study_stats {
    int n;
    double mean, sd;       /* sd: sample standard deviation (n - 1), 0 when n < 2 */
    double min, p5, p25, p50, p75, p95, max;
    int argmin, argmax;
} gq_study_stats;
int gq_study_stats_compute(const double *x, int n, gq_study_stats *out);

/* The random generator (exposed for tests and documentation). */
typedef struct gq_rng { uint64_t s[4]; } gq_rng;
uint64_t gq_rng_splitmix64(uint64_t *state);
void gq_rng_seed(gq_rng *r, uint64_t seed, uint64_t stream);
uint64_t gq_rng_next(gq_rng *r);
double gq_rng_uniform(gq_rng *r);      /* [0, 1), 53 bits */
double gq_rng_normal(gq_rng *r);       /* standard normal, polar method */
/* One draw of parameter p (rejection inside [lo, hi]). */
double gq_study_draw(const gq_study_param *p, gq_rng *r);
/* x rounded to 10 significant digits (the planned value). */
double gq_study_round(double x);

/* Study report (src/report/study_pdf.c builds it, report.c renders it): the merged table's figures and
** tables as a PDF made with the report's machinery. */
struct gq_figures;
typedef struct gq_study_report {
    const gq_study *s;
    const gq_study_plan *p;
    const char *study_sha256;
    const int *status;         /* per run: 0 ok, 1 failed, 2 missing, 3 a quantity absent */
    const char *const *status_msg; /* per run: "" or the reason */
    const char *const *verdict; /* per run: "PASS", "FAIL", "NO CHECKS", "" */
    const double *q;           /* n * nc, NaN when absent */
    const gq_study_stats *stats; /* nc */
    const char (*units)[32];   /* nc units of the quantities ("-" when none) */
    const struct gq_figures *figs; /* one per quantity (may be NULL) */
    const char *version_line;
} gq_study_report;
int gq_report_study_pdf(const char *path, const gq_study_report *r, gq_error *err);

#endif
