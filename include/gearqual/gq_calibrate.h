/*
** gq_calibrate.h -- model updating (calibration) of a case against measured
** or published natural frequencies: a bounded Levenberg-Marquardt loop on
** weighted frequency residuals, with eigenvalue sensitivities and a prior
** term that keeps every parameter near its physical estimate.
**
** This is the one place of gearqual, besides the check engine, that reads
** reference values (the expected.ini entries flagged `role = calibration`).
** It is run by hand (`gearqual calibrate CASE -o FILE`); `gearqual run`
** never recalibrates, it only reports the [calibration] section through the
** "calibration" analysis.
**
** The problem, in log-parameters theta_i = ln p_i (positivity):
**
**   minimise  sum_k ((f_k(p) - f*_k) / (f*_k s_k))^2
**           + w_prior sum_i ((ln p_i - ln p0_i) / sigma_i)^2
**   subject to ln lower_i <= theta_i <= ln upper_i
**
** f_k is the computed frequency paired with target k (by order, a computed
** repeated-root group contributing its mean, or by MAC where the target has a
** shape), s_k the target's relative tolerance (so a residual of 1 is one
** tolerance), p0 the prior and sigma_i the prior standard deviation of
** ln p_i. Sensitivities (Fox & Kapoor 1968; for a repeated root the trace
** over its group):
**
**   d lambda / d p = phi^T (dK/dp - lambda dM/dp) phi,   phi^T M phi = 1,
**
** with dK/dp, dM/dp from assembling the model at p and p + h (exact for
** parameters that enter K or M linearly; a forward difference otherwise).
**
** Case layout (model.ini):
**
**   [calibration]
**   targets      = table2            ; expected.ini ids with role = calibration
**   prior_weight = 1                 ; w_prior, - (default 1)
**   max_iter     = 200               ; LM iterations (default 200)
**   tol          = 1e-10             ; relative cost decrease to stop (default 1e-10)
**   fd_step      = 1e-6              ; relative step h/p for dK/dp (default 1e-6)
**   pair_by_mac  = no                ; pair targets that carry a shape by MAC
**   shape_weight = 0                 ; w_shape: adds w_shape (1 - MAC_k)^2 per target
**                                    ; with a shape (mac entries of the targets) to
**                                    ; the cost, d MAC by modal expansion (Fox &
**                                    ; Kapoor 1968 / Nelson); 0 = frequencies only
**   freq_scale   = 0                 ; s_k of every frequency residual when > 0 (a
**                                    ; weight of the fit); 0 = the entry's rel_tol
**   restarts     = 0                 ; extra runs from starts ln p0 + spread sigma N(0,1)
**   seed         = 1                 ; of those starts (xorshift; deterministic)
**   restart_spread = 1               ; in units of sigma_ln
**   restart_from = prior             ; prior | best (basin hopping: perturb the best so far)
**   start_design = prior             ; prior: starts ln p0 + spread sigma N(0,1);
**                                    ; box: a Latin hypercube over the log bounds
**   screen_iter  = 0                 ; LM iterations per start in the screening stage
**                                    ; (0: max_iter, every start run to the end)
**   screen_pairing = order           ; mac: screening and refinement pair each shape
**                                    ; target with the computed mode of highest MAC
**                                    ; (its family is pulled to its frequency), then
**                                    ; the refined points are refitted by order
**   refine       = 1                 ; best screened starts continued to max_iter
**   hops         = 0                 ; basin-hopping rounds after the refinement
**   hop_batch    = 4                 ; starts per round, around the best so far
**   hop_spread   = 0.3               ; their spread, in units of sigma_ln
**   hop_iter     = 100               ; LM iterations per hop
**   hop_blocks   = all               ; all: a hop perturbs every parameter; stage: each
**                                    ; hop perturbs the parameters of one stage (keys of
**                                    ; [stage.N]) and the shared ones (other sections),
**                                    ; the stages in turn (the stages are nearly
**                                    ; decoupled: a hop that improves one keeps the other)
**   hop_chains   = no                ; yes: hop_batch greedy chains, start s of every
**                                    ; round hopping from chain s's own best (chains
**                                    ; begin at the refined points, least cost first);
**                                    ; no: every start hops from the best so far
**   status       = ...               ; free text written by gearqual calibrate
**
**   [calibration_posterior]          ; written by gearqual calibrate (optional)
**   basis = ...                      ; how it was computed (free text)
**   cov_ln.NAME = c_1, ..., c_n      ; row NAME of the posterior covariance of ln p
**
**   [calibration.NAME]               ; one section per uncertain parameter
**   parameter = stage.1.k_sp         ; model.ini section.key; ".N" selects
**                                    ; element N (1-based) of a list key; a
**                                    ; comma list ties keys to one value
**                                    ; (stage.1.k_sx, stage.1.k_sy)
**   prior     = 1.2e8                ; physical estimate, SI
**   lower     = 4e7                  ; physical bounds, SI (0 < lower <= prior <= upper)
**   upper     = 4e8
**   sigma_ln  = 0.5                  ; prior standard deviation of ln p, -
**   unit      = N/m                  ; for the report
**   basis     = one line of provenance for prior and bounds
**
** The updated model key itself holds the current (calibrated) value and must
** be written in SI (no suffix, or one whose factor is 1: _kg, _N_per_m, _m,
** _rad, _hz, _Nm, _Pa).
**
** Usage:
**     gq_calib_spec spec;  gq_calib_spec_parse(ini, &spec, &err);
**     gq_calib_target *t; int nt;  gq_calib_targets_from_expected(x, &spec, &t, &nt, &err);
**     gq_calib_result *r = NULL;   gq_calibrate_case(ini, casedir, &spec, t, nt, &r, &err);
**     char *text;  gq_calib_rewrite_ini(model_ini_text, &spec, r, stamp, &text, &err);
**     gq_calib_result_free(r); free(t); free(text);
*/
#ifndef GQ_CALIBRATE_H
#define GQ_CALIBRATE_H

#include "gq_core.h"
#include "gq_ini.h"
#include "gq_check.h"

#define GQ_CALIB_MAX_PARAMS 64
#define GQ_CALIB_MAX_KEYS 4   /* model keys tied to one parameter */

typedef struct gq_calib_param {
    char name[64];        /* NAME of [calibration.NAME] */
    char parameter[256];  /* as written: "stage.1.k_sx, stage.1.k_sy" or "stage.2.k_sp_planets.3" */
    int nkeys;            /* model keys updated together with this one value (1..GQ_CALIB_MAX_KEYS) */
    char section[GQ_CALIB_MAX_KEYS][64]; /* model.ini section of each key, "stage.1" */
    char key[GQ_CALIB_MAX_KEYS][64];     /* model.ini key as written, "k_sp" */
    int element[GQ_CALIB_MAX_KEYS];      /* 0-based element of a list key, -1 for a scalar key */
    double prior;         /* physical estimate, SI */
    double lower, upper;  /* physical bounds, SI */
    double sigma_ln;      /* prior standard deviation of ln p, - */
    double value;         /* value of the model key in model.ini, SI (the calibrated one once calibrated) */
    char unit[32];
    char basis[256];
    int line;             /* line of the [calibration.NAME] header */
} gq_calib_param;

typedef struct gq_calib_spec {
    int present;          /* 1 when the case has a [calibration] section */
    int n;
    gq_calib_param p[GQ_CALIB_MAX_PARAMS];
    char targets[512];    /* comma list of expected.ini ids */
    double prior_weight;  /* - */
    int max_iter;
    double tol;           /* relative cost decrease */
    double fd_step;       /* relative */
    int pair_by_mac;
    double shape_weight;  /* w_shape of the (1 - MAC) residuals, default 0 (none) */
    double freq_scale;    /* s_k of every frequency target when > 0 (a weight of the fit, not a
                          ** check tolerance); default 0: the entry's rel_tol */
    int restarts;         /* extra LM runs from perturbed starts (multi-start), default 0 */
    unsigned seed;        /* of the perturbations (deterministic), default 1 */
    double restart_spread;/* perturbation of ln p in units of sigma_ln, default 1 */
    int restart_from_best;/* 1: perturb the best point so far (basin hopping); 0: the priors */
    int start_design_box; /* 1: Latin hypercube over the log bounds; 0: around the priors */
    int screen_iter;      /* LM iterations per screened start (0: max_iter) */
    int screen_by_mac;    /* 1: screen and refine with the shape targets paired by MAC, then by order */
    int refine;           /* best screened starts continued to max_iter (default 1) */
    int hops;             /* basin-hopping rounds (default 0) */
    int hop_batch;        /* starts per round (default 4) */
    double hop_spread;    /* in sigma_ln (default 0.3) */
    int hop_iter;         /* LM iterations per hop (default 100) */
    int hop_blocks;       /* 0: hops perturb every parameter; 1: one stage (and the shared) per hop */
    int hop_chains;       /* 1: hop_batch independent greedy chains from the refined points */
    char status[512];     /* free text, as written by gearqual calibrate */
    /* [calibration_posterior], written by gearqual calibrate: the posterior
    ** covariance of ln p at the calibrated values (gq_calib_posterior with
    ** the physical prior), one row per parameter: cov_ln.NAME = n values */
    int has_cov;
    double cov_ln[GQ_CALIB_MAX_PARAMS * GQ_CALIB_MAX_PARAMS]; /* n x n row-major */
} gq_calib_spec;

/* One target frequency. */
typedef struct gq_calib_target {
    char id[GQ_KEY_LEN];  /* expected.ini id, "table2.f05" style for set members */
    int order;            /* 0-based order in the ascending spectrum */
    double f_hz;          /* target frequency, Hz */
    double rel_scale;     /* s_k: relative tolerance of the entry, - */
    int group;            /* order of the first member of its target repeated-root group */
    int group_size;       /* 1, or 2 for a listed pair */
    const double *shape;  /* shape for MAC pairing, or NULL (points into gq_expected) */
    int shape_n;          /* its length; must equal the model's ndof */
} gq_calib_target;

/* Builds M and K (column-major ndof^2, overwritten) at parameter values p
** (SI, n_par). 0 ok; a gq_status with err filled otherwise. */
typedef int (*gq_calib_eval_fn)(void *ctx, const double *p, double *M, double *K, gq_error *err);

typedef struct gq_calib_problem {
    int n_par;
    const gq_calib_param *par;   /* prior, lower, upper, sigma_ln of each */
    const double *p_start;       /* start values (NULL: the priors) */
    int ndof;
    int n_tgt;
    const gq_calib_target *tgt;
    double prior_weight;
    int max_iter;
    double tol;
    double fd_step;
    int pair_by_mac;
    double shape_weight;         /* w_shape: residual sqrt(w_shape) (1 - MAC_k) per target with a shape; 0 none */
    gq_calib_eval_fn eval;
    void *ctx;
} gq_calib_problem;

typedef struct gq_calib_result {
    int n_par, n_tgt, ndof;
    double *p0;           /* prior, SI */
    double *p;            /* calibrated, SI */
    double *f_prior_hz;   /* computed frequency paired with each target, at the prior */
    double *f_hz;         /* ... at the calibrated values */
    int *mode_prior;      /* 0-based computed mode paired with each target, at the prior */
    int *mode;            /* ... calibrated */
    double *mac;          /* MAC of the pairing (NaN where the target has no shape) */
    double *sens;         /* n_tgt x n_par row-major: d ln f_k / d ln p_i at the calibrated values */
    double *freq_all_hz;  /* all ndof frequencies at the calibrated values */
    int *mult_all;        /* multiplicity of each (GQ_REPEAT_RTOL) */
    int *at_bound;        /* per parameter: -1 at lower, +1 at upper, 0 inside */
    double cost_prior;    /* objective at the prior */
    double cost;          /* objective at the result */
    double cost_freq;     /* frequency part of cost at the result */
    double max_rel_err;   /* max_k |f_k - f*_k| / f*_k at the result */
    int iterations;
    int converged;        /* 1: stopped on tol; 0: max_iter reached */
    int best_start;       /* which start gave the result: 0 the given start, k the k-th restart */
    int n_starts;         /* runs made */
    int stopped;          /* 1: the progress callback asked to stop (time budget) */
    double *jac;          /* n_res x n_par column-major: the weighted residuals' Jacobian in ln p at
                          ** the result (data rows: frequency, shape, order; then the prior rows) */
    int n_res;            /* rows of jac */
    int n_res_data;       /* the first n_res_data rows are the data rows */
} gq_calib_result;

/* Progress of the global search, for a callback that may print it (the core
** does not) and may ask to stop (a time budget): stage "screen", "refine",
** "hop" or "polish", start i (1-based) of n in that stage, the cost of that
** start and the best cost so far. A nonzero return stops the search after
** the starts in progress; the best so far is the result (res->stopped = 1). */
typedef struct gq_calib_progress {
    const char *stage;
    int i, n;
    double cost, best_cost;
} gq_calib_progress;
typedef int (*gq_calib_progress_fn)(void *ctx, const gq_calib_progress *pr);

gq_calib_result *gq_calib_result_alloc(int n_par, int n_tgt, int ndof);
void gq_calib_result_free(gq_calib_result *r);

/* Read [calibration] and [calibration.*] of a model.ini (marks them used).
** No [calibration]: spec->present = 0, spec->n = 0, GQ_OK. Errors
** (GQ_EINPUT, naming file, line, key): missing parameter/prior/lower/upper,
** lower <= 0, prior outside [lower, upper], sigma_ln <= 0, more than
** GQ_CALIB_MAX_PARAMS parameters, a parameter naming an absent model key or a
** key with a unit suffix, two sections updating the same key. Fills each
** param's value from the model key. */
int gq_calib_spec_parse(gq_ini *ini, gq_calib_spec *spec, gq_error *err);

/* The value of model key k (0 <= k < p->nkeys; element >= 0: of a
** comma/blank list), SI, as written in ini; does not mark the entry used.
** GQ_EINPUT when absent or not a number. */
int gq_calib_model_value(const gq_ini *ini, const gq_calib_param *p, int k, double *out,
                         gq_error *err);

/* Targets from the expected.ini entries listed in spec->targets: each must
** exist and have role = calibration; kind freqset gives one target per
** value (pairs kept as groups), kind scalar on modal.frequencies_hz with row R
** gives order R. mac entries with role = calibration attach their shape to
** the target of the same order (mode) for MAC pairing. *out is malloc'ed
** (caller frees). */
int gq_calib_targets_from_expected(const gq_expected *x, const gq_calib_spec *spec,
                                   gq_calib_target **out, int *n_out, gq_error *err);

/* Pair computed modes with targets (pure helper, exposed for tests):
** freq_hz, mult, group: ascending spectrum of ndof modes with repeated-root
** groups (first member index); phi_unit ndof x ndof (column-major, may be
** NULL when no target has a shape). mode_out[k] = paired computed mode. */
void gq_calib_pair(const gq_calib_target *tgt, int n_tgt, int ndof, const double *freq_hz,
                   const double *phi_unit, int pair_by_mac, int *mode_out, double *mac_out);

/* Solve the calibration problem (see top). res must come from
** gq_calib_result_alloc(pb->n_par, pb->n_tgt, pb->ndof). Errors: GQ_EINPUT
** (bad problem), GQ_ENUMERIC (eigen solver failure, singular M), errors of
** pb->eval. */
int gq_calibrate_solve(const gq_calib_problem *pb, gq_calib_result *res, gq_error *err);

/* Calibrate a case: works on a private copy of ini, writing each trial value
** into the model keys, then gq_case_parse + gq_model_build + K = Kb + Kg
** (gq_model_stiffness, as the modal analysis uses). ini is not modified.
** p_start (may be NULL: priors) are the start values. *out receives a new
** result. */
int gq_calibrate_case(const gq_ini *ini, const char *casedir, const gq_calib_spec *spec,
                      const gq_calib_target *tgt, int n_tgt, const double *p_start,
                      gq_calib_result **out, gq_error *err);

/* The global search of gq_calibrate_case, stage by stage (deterministic for
** a given spec and seed, whatever the OpenMP thread count; the starts of a
** stage run in parallel):
**   screen  start 0 = p_start (NULL: the priors), starts 1..restarts from the
**           design (start_design), each screen_iter LM iterations;
**   refine  the `refine` best screened points continued to max_iter;
**   hop     `hops` rounds of hop_batch starts drawn around the best so far
**           (hop_spread sigma), hop_iter iterations each, the best kept;
**           with hop_chains, start s of every round hops from chain s's own
**           best instead (chains begin at the refined points); with
**           hop_blocks = stage, a start perturbs one stage's parameters and
**           the shared ones, the stages in turn;
**   polish  the best continued to max_iter (when hops > 0).
** progress (may be NULL) is called after each start, from one thread at a
** time. */
int gq_calibrate_case_search(const gq_ini *ini, const char *casedir, const gq_calib_spec *spec,
                             const gq_calib_target *tgt, int n_tgt, const double *p_start,
                             gq_calib_progress_fn progress, void *pctx, gq_calib_result **out,
                             gq_error *err);

/* Posterior of the calibrated parameters in ln p from the Jacobian at the
** result (Gauss-Newton): C = (J_data^T J_data + prior_w diag(1/sigma_ln^2))^-1,
** each data residual in units of its stated weight (freq_scale,
** 1/sqrt(shape_weight)); prior_w = 1 is the physical prior as stated in
** [calibration.NAME] sigma_ln, prior_w = prior_weight the fit's own
** regularisation. Into cov (n x n, row-major); and the identifiability of
** the data alone: the singular values sv (n, descending) of J_data
** diag(sigma_ln) and their right singular vectors (V[i*n + k]: parameter i
** of vector k). A singular value below 1 is a parameter combination that the
** data determine less well than the prior does. GQ_ENUMERIC when the
** information matrix is singular. */
int gq_calib_posterior(const gq_calib_result *r, const gq_calib_param *par, double prior_w,
                       double *cov, double *sv, double *V, gq_error *err);

/* Frequencies (Hz, ascending, ndof), their sensitivities d ln f_j / d ln p_i
** (ndof x n row-major, the mean over a repeated-root group) and numerical
** uncertainties (Hz, from each eigenpair's residual) of the case at its
** model values (spec->p[i].value), by central differences of K and M built
** as gearqual run builds them. *f, *dlnf, *unum are malloc'ed. */
int gq_calib_case_freq_sens(const gq_ini *ini, const char *casedir, const gq_calib_spec *spec,
                            int *ndof, double **f, double **dlnf, double **unum, gq_error *err);

/* Rewrite the text of a model.ini with calibrated values: each updated key
** (or list element) gets the value p[i] ("%.6g") and a comment tag
** "[calibrated: prior P]" before its original comment (an older tag is
** replaced); the [calibration] status key is set to status (added when
** absent). Everything else is kept byte for byte. *out is malloc'ed. Errors:
** GQ_EINPUT when a key is not found, GQ_ENOMEM. */
int gq_calib_rewrite_ini(const char *text, const gq_calib_spec *spec, const double *p,
                         const char *status, char **out, gq_error *err);

#endif
