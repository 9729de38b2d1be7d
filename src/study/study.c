/*
** study.c -- the study file (study.ini) and its expansion into runs. Pure:
** reads a gq_ini already in memory, returns a gq_status with file, line and
** key in the gq_error; no I/O. Format: docs/study-format.md.
**
** Method:
**   grid    the cartesian product of every parameter's values (a list, or
**           `from`, `to`, `steps` equally spaced), the last parameter varying
**           fastest, as nested loops written in file order;
**   list    run i takes the i-th value of every parameter (all lists of one
**           length);
**   random  `samples` draws; parameter j of sample i is drawn from generator
**           stream i (gq_rng_seed(seed, i)), parameters in file order, so a
**           sample does not change when the study grows. Uniform on [lo, hi];
**           normal(mean, sd) and lognormal(median, sigma of ln) truncated to
**           [lo, hi] by rejection (the exact truncated law, no clipping mass
**           at the bounds).
**   posterior `samples` draws of the calibrated parameters' posterior, the
**           Gauss-Newton Laplace approximation that `gearqual calibrate`
**           writes into the base model.ini ([calibration_posterior]: the
**           covariance C of ln p at the calibrated point): ln p = ln p_cal +
**           L z, C = L L^T (Cholesky), z of sample i from stream i, so a
**           draw follows the joint law with every correlation the data
**           leave; not truncated to the physical bounds (the approximation
**           is the one the first-order propagation uses, so the two compare).
** Generator: xoshiro256** 1.0 (D. Blackman and S. Vigna, "Scrambled linear
** pseudorandom number generators", ACM TOMS 47(4), 2021), its state filled by
** splitmix64 (G. Steele, D. Lea, C. Flood, "Fast splittable pseudorandom
** number generators", OOPSLA 2014), the seeding the xoshiro authors
** recommend. Normal deviates: Marsaglia's polar method (G. Marsaglia and T. A.
** Bray, SIAM Review 6(3), 1964), which needs only sqrt and log.
*/
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include <lapacke.h>

#include "gq_analysis.h"
#include "gq_calibrate.h"
#include "gq_study.h"

/* ------------------------------------------------------------ generator */

uint64_t gq_rng_splitmix64(uint64_t *state)
{
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

void gq_rng_seed(gq_rng *r, uint64_t seed, uint64_t stream)
{
    /* one splitmix64 sequence per (seed, stream): the stream index is mixed
    ** in through splitmix64 itself so neighbouring streams are unrelated */
    uint64_t st = stream;
    uint64_t sm = seed ^ gq_rng_splitmix64(&st);
    for (int i = 0; i < 4; i++) r->s[i] = gq_rng_splitmix64(&sm);
    if (!(r->s[0] | r->s[1] | r->s[2] | r->s[3])) r->s[0] = 1; /* the all-zero state is fixed */
}

static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

uint64_t gq_rng_next(gq_rng *r)
{
    uint64_t *s = r->s;
    const uint64_t out = rotl(s[1] * 5, 7) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return out;
}

double gq_rng_uniform(gq_rng *r)
{
    return (double)(gq_rng_next(r) >> 11) * 0x1.0p-53; /* exact: k / 2^53 */
}

double gq_rng_normal(gq_rng *r)
{
    for (;;) {
        double u = 2.0 * gq_rng_uniform(r) - 1.0, v = 2.0 * gq_rng_uniform(r) - 1.0;
        double s = u * u + v * v;
        if (s > 0.0 && s < 1.0) return u * sqrt(-2.0 * log(s) / s); /* the second deviate is dropped */
    }
}

double gq_study_round(double x)
{
    char b[40];
    snprintf(b, sizeof b, "%.10g", x);
    return strtod(b, NULL);
}

double gq_study_draw(const gq_study_param *p, gq_rng *r)
{
    /* parse guarantees an acceptance rate of a few per cent at worst */
    for (int tries = 0; tries < 1000000; tries++) {
        double x;
        switch (p->dist) {
        case GQ_DIST_NORMAL: x = p->mean + p->sd * gq_rng_normal(r); break;
        case GQ_DIST_LOGNORMAL: x = p->mean * exp(p->sd * gq_rng_normal(r)); break;
        default: x = p->lo + (p->hi - p->lo) * gq_rng_uniform(r); break;
        }
        x = gq_study_round(x);
        if (x >= p->lo && x <= p->hi) return x;
    }
    return p->lo; /* not reached for a parsed study */
}

/* ---------------------------------------------------------------- parse */

static const char *path_of(const gq_ini *ini) { return ini->path ? ini->path : ""; }

static int line_of(const gq_ini *ini, const char *sec, const char *key)
{
    const gq_ini_entry *e = gq_ini_find(ini, sec, key);
    if (e) return e->line;
    for (int i = 0; i < ini->nsec; i++)
        if (!strcmp(ini->sec[i].name, sec)) return ini->sec[i].line;
    return 0;
}

/* Name of the study, of a parameter or of a column: letters, digits, '_', '-'. */
static int good_name(const char *s)
{
    if (!s[0]) return 0;
    for (; *s; s++)
        if (!isalnum((unsigned char)*s) && *s != '_' && *s != '-') return 0;
    return 1;
}

#define FAIL(sec, key, ...)                                                                        \
    do {                                                                                           \
        char fk_[200];                                                                             \
        snprintf(fk_, sizeof fk_, "%s%s%s", (sec), (key)[0] ? "." : "", (key));                    \
        rc = gq_error_set(err, GQ_EINPUT, path_of(ini), line_of(ini, (sec), (key)), fk_, __VA_ARGS__); \
        goto fail;                                                                                 \
    } while (0)

static int parse_only(gq_ini *ini, gq_study *s, gq_error *err)
{
    int rc = GQ_OK;
    const char *only = NULL;
    if ((rc = gq_ini_get_str(ini, "study", "analyses", 0, "", &only, err))) return rc;
    if (strlen(only) >= sizeof s->only) FAIL("study", "analyses", "list too long");
    char buf[sizeof s->only];
    snprintf(buf, sizeof buf, "%s", only);
    s->only[0] = 0;
    for (char *tok = strtok(buf, ", \t"); tok; tok = strtok(NULL, ", \t")) {
        if (!gq_analysis_find(tok)) FAIL("study", "analyses", "unknown analysis '%s'", tok);
        size_t l = strlen(s->only);
        snprintf(s->only + l, sizeof s->only - l, "%s%s", l ? "," : "", tok);
    }
    if (only[0] && !s->only[0]) FAIL("study", "analyses", "empty list of analyses");
fail:
    return rc;
}

static int parse_collect(gq_ini *ini, gq_study *s, gq_error *err)
{
    int rc = GQ_OK;
    if (!gq_ini_has_section(ini, "collect")) FAIL("collect", "", "missing section [collect]: the quantities to collect");
    for (int i = 0; i < ini->n; i++) {
        gq_ini_entry *e = &ini->e[i];
        if (strcmp(e->section, "collect")) continue;
        e->used = 1;
        if (s->nc >= GQ_STUDY_MAX_COLLECT) FAIL("collect", e->key, "more than %d quantities", GQ_STUDY_MAX_COLLECT);
        if (!good_name(e->key) || strlen(e->key) >= sizeof s->q[0].name)
            FAIL("collect", e->key, "column name must be letters, digits, '_' or '-' (at most 63)");
        gq_study_collect *q = &s->q[s->nc];
        gq_error e2;
        gq_error_clear(&e2);
        if (gq_study_parse_collect(e->value, q, &e2)) FAIL("collect", e->key, "%s", e2.msg);
        snprintf(q->name, sizeof q->name, "%s", e->key);
        q->line = e->line;
        for (int j = 0; j < s->np; j++)
            if (!strcmp(s->p[j].name, q->name)) FAIL("collect", e->key, "name already used by [param.%s]", q->name);
        s->nc++;
    }
    for (int i = 0; i < ini->nsec; i++)
        if (!strcmp(ini->sec[i].name, "collect")) ini->sec[i].used = 1;
    if (s->nc == 0) FAIL("collect", "", "no quantity to collect");
fail:
    return rc;
}

static int parse_param(gq_ini *ini, gq_study *s, const char *sec, int line, gq_error *err)
{
    int rc = GQ_OK;
    gq_study_param *p = &s->p[s->np];
    memset(p, 0, sizeof *p);
    p->line = line;
    const char *name = sec + strlen("param.");
    if (!good_name(name) || strlen(name) >= sizeof p->name)
        FAIL(sec, "", "parameter name must be letters, digits, '_' or '-' (at most 63)");
    snprintf(p->name, sizeof p->name, "%s", name);
    const char *key = NULL;
    if ((rc = gq_ini_get_str(ini, sec, "key", GQ_REQUIRED, NULL, &key, err))) goto fail;
    const char *dot = strrchr(key, '.');
    if (!dot || dot == key || !dot[1] || (size_t)(dot - key) >= sizeof p->section || strlen(dot + 1) >= sizeof p->key
        || strpbrk(key, " \t=[];#"))
        FAIL(sec, "key", "expected <model.ini section>.<key>, e.g. stage.1.k_sp_N_per_m");
    memcpy(p->section, key, (size_t)(dot - key));
    p->section[dot - key] = 0;
    snprintf(p->key, sizeof p->key, "%s", dot + 1);
    if (!strcmp(p->section, "system") && !strcmp(p->key, "name"))
        FAIL(sec, "key", "system.name is set by the study (<study>_<run>)");
    for (int j = 0; j < s->np; j++)
        if (!strcmp(s->p[j].section, p->section) && !strcmp(s->p[j].key, p->key))
            FAIL(sec, "key", "%s.%s is already varied by [param.%s]", p->section, p->key, s->p[j].name);

    static const char *const random_keys[] = { "distribution", "min", "max", "mean", "sd", "median", "sigma", NULL };
    static const char *const grid_keys[] = { "values", "from", "to", "steps", NULL };
    const char *const *foreign = s->sampling == GQ_SAMPLING_RANDOM ? grid_keys : random_keys;
    for (int k = 0; foreign[k]; k++)
        if (gq_ini_find(ini, sec, foreign[k]))
            FAIL(sec, foreign[k], "not a key of a parameter with sampling = %s",
                 s->sampling == GQ_SAMPLING_RANDOM ? "random" : s->sampling == GQ_SAMPLING_GRID ? "grid" : "list");

    if (s->sampling != GQ_SAMPLING_RANDOM) {
        double v[GQ_STUDY_MAX_VALUES];
        int n = 0;
        int has_values = gq_ini_find(ini, sec, "values") != NULL;
        int has_range = gq_ini_find(ini, sec, "from") || gq_ini_find(ini, sec, "to") || gq_ini_find(ini, sec, "steps");
        if (has_values && has_range) FAIL(sec, "values", "give either values or from/to/steps, not both");
        if (has_range && s->sampling == GQ_SAMPLING_LIST) FAIL(sec, "from", "from/to/steps need sampling = grid");
        if (has_values) {
            if ((rc = gq_ini_get_reals(ini, sec, "values", GQ_DIM_NONE, GQ_REQUIRED, GQ_STUDY_MAX_VALUES, v, &n, err)))
                goto fail;
            if (n < 1) FAIL(sec, "values", "empty list");
        } else if (has_range) {
            double a, b;
            int steps;
            if ((rc = gq_ini_get_real(ini, sec, "from", GQ_DIM_NONE, GQ_REQUIRED, 0, &a, err))) goto fail;
            if ((rc = gq_ini_get_real(ini, sec, "to", GQ_DIM_NONE, GQ_REQUIRED, 0, &b, err))) goto fail;
            if ((rc = gq_ini_get_int(ini, sec, "steps", GQ_REQUIRED, 2, GQ_STUDY_MAX_VALUES, 0, &steps, err))) goto fail;
            if (!(b > a)) FAIL(sec, "to", "must be greater than from");
            n = steps;
            for (int i = 0; i < n; i++) v[i] = gq_study_round(a + (b - a) * (double)i / (double)(n - 1));
        } else
            FAIL(sec, "values", "missing values (or from, to, steps) for sampling = %s",
                 s->sampling == GQ_SAMPLING_GRID ? "grid" : "list");
        p->values = malloc((size_t)n * sizeof *p->values);
        if (!p->values) return gq_error_set(err, GQ_ENOMEM, path_of(ini), line, sec, "out of memory");
        memcpy(p->values, v, (size_t)n * sizeof *v);
        p->nvalues = n;
        return GQ_OK;
    }
    static const char *const dists[] = { "uniform", "normal", "lognormal", NULL };
    if ((rc = gq_ini_get_choice(ini, sec, "distribution", GQ_REQUIRED, dists, 0, &p->dist, err))) goto fail;
    if ((rc = gq_ini_get_real(ini, sec, "min", GQ_DIM_NONE, GQ_REQUIRED, 0, &p->lo, err))) goto fail;
    if ((rc = gq_ini_get_real(ini, sec, "max", GQ_DIM_NONE, GQ_REQUIRED, 0, &p->hi, err))) goto fail;
    if (!(p->hi > p->lo)) FAIL(sec, "max", "must be greater than min");
    if (p->dist == GQ_DIST_UNIFORM) {
        if (gq_ini_find(ini, sec, "mean")) FAIL(sec, "mean", "not a key of a uniform distribution (min, max)");
        if (gq_ini_find(ini, sec, "sd")) FAIL(sec, "sd", "not a key of a uniform distribution (min, max)");
        if (gq_ini_find(ini, sec, "median")) FAIL(sec, "median", "not a key of a uniform distribution (min, max)");
        if (gq_ini_find(ini, sec, "sigma")) FAIL(sec, "sigma", "not a key of a uniform distribution (min, max)");
    } else if (p->dist == GQ_DIST_NORMAL) {
        if (gq_ini_find(ini, sec, "median")) FAIL(sec, "median", "not a key of a normal distribution (mean, sd)");
        if (gq_ini_find(ini, sec, "sigma")) FAIL(sec, "sigma", "not a key of a normal distribution (mean, sd)");
        if ((rc = gq_ini_get_real(ini, sec, "mean", GQ_DIM_NONE, GQ_REQUIRED, 0, &p->mean, err))) goto fail;
        if ((rc = gq_ini_get_real(ini, sec, "sd", GQ_DIM_NONE, GQ_REQUIRED | GQ_POS, 0, &p->sd, err))) goto fail;
        if (p->mean < p->lo || p->mean > p->hi) FAIL(sec, "mean", "must lie within [min, max]");
        /* with the mean inside, at least a few per cent of draws are accepted */
        if (p->hi - p->lo < 0.1 * p->sd) FAIL(sec, "max", "max - min must be at least 0.1 sd");
    } else {
        if (gq_ini_find(ini, sec, "mean")) FAIL(sec, "mean", "not a key of a lognormal distribution (median, sigma)");
        if (gq_ini_find(ini, sec, "sd")) FAIL(sec, "sd", "not a key of a lognormal distribution (median, sigma)");
        if ((rc = gq_ini_get_real(ini, sec, "median", GQ_DIM_NONE, GQ_REQUIRED | GQ_POS, 0, &p->mean, err))) goto fail;
        if ((rc = gq_ini_get_real(ini, sec, "sigma", GQ_DIM_NONE, GQ_REQUIRED | GQ_POS, 0, &p->sd, err))) goto fail;
        if (!(p->lo > 0)) FAIL(sec, "min", "must be > 0 for a lognormal distribution");
        if (p->mean < p->lo || p->mean > p->hi) FAIL(sec, "median", "must lie within [min, max]");
        if (log(p->hi / p->lo) < 0.1 * p->sd) FAIL(sec, "max", "ln(max / min) must be at least 0.1 sigma");
    }
    return GQ_OK;
fail:
    return rc;
}

int gq_study_parse(gq_ini *ini, gq_study **out, gq_error *err)
{
    if (!ini || !out) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_study_parse: NULL argument");
    *out = NULL;
    gq_study *s = gq_calloc(1, sizeof *s);
    if (!s) return gq_error_set(err, GQ_ENOMEM, path_of(ini), 0, NULL, "out of memory");
    int rc = GQ_OK;
    const char *str = NULL;
    if (!gq_ini_has_section(ini, "study")) FAIL("study", "", "missing section [study]");
    if ((rc = gq_ini_get_str(ini, "study", "name", GQ_REQUIRED, NULL, &str, err))) goto fail;
    if (!good_name(str) || strlen(str) >= sizeof s->name)
        FAIL("study", "name", "name must be letters, digits, '_' or '-' (at most 63)");
    snprintf(s->name, sizeof s->name, "%s", str);
    if ((rc = gq_ini_get_str(ini, "study", "title", 0, "", &str, err))) goto fail;
    if (strlen(str) >= sizeof s->title) FAIL("study", "title", "title longer than %zu characters", sizeof s->title - 1);
    snprintf(s->title, sizeof s->title, "%s", str);
    if ((rc = gq_ini_get_str(ini, "study", "base", GQ_REQUIRED, NULL, &str, err))) goto fail;
    if (strlen(str) >= sizeof s->base) FAIL("study", "base", "path too long");
    snprintf(s->base, sizeof s->base, "%s", str);
    if ((rc = parse_only(ini, s, err))) goto fail;
    static const char *const samplings[] = { "grid", "list", "random", "posterior", NULL };
    if ((rc = gq_ini_get_choice(ini, "study", "sampling", GQ_REQUIRED, samplings, 0, &s->sampling, err))) goto fail;
    static const char *const checks[] = { "base", "none", NULL };
    if ((rc = gq_ini_get_choice(ini, "study", "checks", 0, checks, GQ_STUDY_CHECKS_BASE, &s->checks, err))) goto fail;
    if ((rc = gq_ini_get_int(ini, "study", "runs_per_task", 0, 1, 10000, 1, &s->runs_per_task, err))) goto fail;
    if (s->sampling == GQ_SAMPLING_RANDOM || s->sampling == GQ_SAMPLING_POSTERIOR) {
        if ((rc = gq_ini_get_int(ini, "study", "samples", GQ_REQUIRED, 1, GQ_STUDY_MAX_RUNS, 0, &s->samples, err)))
            goto fail;
        if ((rc = gq_ini_get_str(ini, "study", "seed", GQ_REQUIRED, NULL, &str, err))) goto fail;
        char *end = NULL;
        errno = 0;
        unsigned long long sd = strtoull(str, &end, 10);
        if (!isdigit((unsigned char)str[0]) || *end || errno == ERANGE)
            FAIL("study", "seed", "expected an unsigned decimal integer below 2^64");
        s->seed = (uint64_t)sd;
    } else {
        if (gq_ini_find(ini, "study", "samples")) FAIL("study", "samples", "only with sampling = random or posterior");
        if (gq_ini_find(ini, "study", "seed")) FAIL("study", "seed", "only with sampling = random or posterior");
    }
    for (int i = 0; i < ini->nsec; i++) {
        const char *sec = ini->sec[i].name;
        if (strncmp(sec, "param.", 6)) continue;
        if (s->sampling == GQ_SAMPLING_POSTERIOR)
            FAIL(sec, "", "sampling = posterior draws the base case's calibrated parameters: no [param.*] section");
        if (s->np >= GQ_STUDY_MAX_PARAMS) FAIL(sec, "", "more than %d parameters", GQ_STUDY_MAX_PARAMS);
        if ((rc = parse_param(ini, s, sec, ini->sec[i].line, err))) goto fail;
        s->np++;
    }
    if (s->np == 0 && s->sampling != GQ_SAMPLING_POSTERIOR)
        FAIL("study", "", "no parameter to vary: add a [param.NAME] section");
    if (s->sampling == GQ_SAMPLING_LIST)
        for (int j = 1; j < s->np; j++)
            if (s->p[j].nvalues != s->p[0].nvalues) {
                char sec[80];
                snprintf(sec, sizeof sec, "param.%s", s->p[j].name);
                FAIL(sec, "values", "%d values, but [param.%s] has %d: with sampling = list every parameter "
                     "has one value per run", s->p[j].nvalues, s->p[0].name, s->p[0].nvalues);
            }
    if ((rc = parse_collect(ini, s, err))) goto fail;
    if ((rc = gq_ini_check_unused(ini, err))) goto fail;
    *out = s;
    return GQ_OK;
fail:
    gq_study_free(s);
    return rc;
}

void gq_study_free(gq_study *s)
{
    if (!s) return;
    for (int j = 0; j < GQ_STUDY_MAX_PARAMS; j++) free(s->p[j].values);
    free(s->post);
    free(s->post_mu);
    free(s->post_L);
    free(s);
}

int gq_study_bind_posterior(gq_study *s, gq_ini *base_ini, gq_error *err)
{
    if (!s || s->sampling != GQ_SAMPLING_POSTERIOR) return GQ_OK;
    const char *bp = base_ini && base_ini->path ? base_ini->path : "model.ini";
    gq_calib_spec *sp = gq_calloc(1, sizeof *sp);
    if (!sp) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    int rc = gq_calib_spec_parse(base_ini, sp, err);
    if (rc) { free(sp); return rc; }
    int n = sp->n;
    if (!sp->present || n == 0) rc = gq_error_set(err, GQ_EINPUT, bp, 0, "calibration",
                                                  "sampling = posterior needs a base case with [calibration.*] parameters");
    else if (!sp->has_cov) rc = gq_error_set(err, GQ_EINPUT, bp, 0, "calibration_posterior",
                                             "sampling = posterior needs the base's [calibration_posterior] "
                                             "(written by gearqual calibrate)");
    else if (n > GQ_STUDY_MAX_PARAMS) rc = gq_error_set(err, GQ_EINPUT, bp, 0, "calibration",
                                                        "%d calibrated parameters (a study varies at most %d)", n,
                                                        GQ_STUDY_MAX_PARAMS);
    if (rc) { free(sp); return rc; }
    double *mu = gq_calloc((size_t)n, sizeof *mu), *L = gq_calloc((size_t)n * (size_t)n, sizeof *L);
    if (!mu || !L) { free(sp); free(mu); free(L); return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
    for (int i = 0; i < n; i++) {
        mu[i] = log(sp->p[i].value);
        for (int j = 0; j <= i; j++) L[(size_t)i * n + j] = sp->cov_ln[(size_t)i * n + j];
    }
    if (LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'L', n, L, n) != 0) {
        free(sp); free(mu); free(L);
        return gq_error_set(err, GQ_EINPUT, bp, 0, "calibration_posterior",
                            "the posterior covariance is not positive definite");
    }
    for (int i = 0; i < n; i++) {
        gq_study_param *p = &s->p[i];
        free(p->values);
        memset(p, 0, sizeof *p);
        snprintf(p->name, sizeof p->name, "%s", sp->p[i].name);
        snprintf(p->section, sizeof p->section, "%s", sp->p[i].section[0]);
        snprintf(p->key, sizeof p->key, "%s", sp->p[i].key[0]);
        p->dist = GQ_DIST_LOGNORMAL;
        p->mean = sp->p[i].value;
        p->sd = sqrt(sp->cov_ln[(size_t)i * n + i]);
        p->lo = sp->p[i].lower;
        p->hi = sp->p[i].upper;
    }
    s->np = n;
    free(s->post); free(s->post_mu); free(s->post_L);
    s->post = sp;
    s->post_mu = mu;
    s->post_L = L;
    return GQ_OK;
}

/* --------------------------------------------------------------- expand */

int gq_study_expand(const gq_study *s, gq_study_plan **out, gq_error *err)
{
    if (!s || !out) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_study_expand: NULL argument");
    *out = NULL;
    double n = 1;
    if (s->sampling == GQ_SAMPLING_GRID)
        for (int j = 0; j < s->np; j++) n *= s->p[j].nvalues;
    else if (s->sampling == GQ_SAMPLING_LIST) n = s->p[0].nvalues;
    else n = s->samples;
    if (s->sampling == GQ_SAMPLING_POSTERIOR && !s->post)
        return gq_error_set(err, GQ_EINPUT, NULL, 0, "study.sampling",
                            "sampling = posterior: the study is not bound to its base case's posterior");
    if (n > GQ_STUDY_MAX_RUNS)
        return gq_error_set(err, GQ_EINPUT, NULL, 0, "study", "the study expands into %.0f runs (at most %d)", n,
                            GQ_STUDY_MAX_RUNS);
    gq_study_plan *p = gq_calloc(1, sizeof *p);
    int nr = (int)n;
    if (p) {
        p->n = nr;
        p->np = s->np;
        p->value = gq_calloc((size_t)nr * (size_t)s->np, sizeof *p->value);
        p->name = gq_calloc((size_t)nr, sizeof *p->name);
    }
    if (!p || !p->value || !p->name) {
        gq_study_plan_free(p);
        return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    }
    int width = 4;
    for (int m = nr; m >= 10000; m /= 10) width++;
    for (int i = 0; i < nr; i++) {
        gq_sfmt(p->name[i], sizeof p->name[i], "r%0*d", width & 15, i + 1);
        double *row = &p->value[(size_t)i * (size_t)s->np];
        if (s->sampling == GQ_SAMPLING_GRID) {
            int rest = i;
            for (int j = s->np - 1; j >= 0; j--) {
                row[j] = s->p[j].values[rest % s->p[j].nvalues];
                rest /= s->p[j].nvalues;
            }
        } else if (s->sampling == GQ_SAMPLING_LIST) {
            for (int j = 0; j < s->np; j++) row[j] = s->p[j].values[i];
        } else if (s->sampling == GQ_SAMPLING_POSTERIOR) {
            gq_rng r;
            gq_rng_seed(&r, s->seed, (uint64_t)i);
            double z[GQ_STUDY_MAX_PARAMS];
            for (int j = 0; j < s->np; j++) z[j] = gq_rng_normal(&r);
            for (int j = 0; j < s->np; j++) {
                double l = s->post_mu[j];
                for (int q = 0; q <= j; q++) l += s->post_L[(size_t)j * s->np + q] * z[q];
                row[j] = gq_study_round(exp(l));
            }
        } else {
            gq_rng r;
            gq_rng_seed(&r, s->seed, (uint64_t)i);
            for (int j = 0; j < s->np; j++) row[j] = gq_study_draw(&s->p[j], &r);
        }
    }
    *out = p;
    return GQ_OK;
}

void gq_study_plan_free(gq_study_plan *p)
{
    if (!p) return;
    free(p->value);
    free(p->name);
    free(p);
}

int gq_study_nshards(const gq_study *s, const gq_study_plan *p)
{
    return (p->n + s->runs_per_task - 1) / s->runs_per_task;
}

void gq_study_shard_range(const gq_study *s, const gq_study_plan *p, int k, int *first, int *count)
{
    int a = k * s->runs_per_task, b = a + s->runs_per_task;
    if (a > p->n) a = p->n;
    if (b > p->n) b = p->n;
    *first = a;
    *count = b - a;
}
