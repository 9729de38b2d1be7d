/*
** gq_check.h -- reference values (expected.ini) and the check engine.
**
** expected.ini: one section per check (a freqset section expands into one
** check per frequency plus one for the set). Keys common to all kinds:
**     kind     = scalar | freqset | multiplicity | mac | subspace
**     quantity = results key, e.g. modal.frequencies_hz  (optionally row = R,
**                col = C, 1-based, for one element of a matrix)
**     source   = where the reference comes from (paper table, equation, benchmark)
**     role     = prediction | calibration | crosscheck | benchmark
**                prediction: an independent prediction of the reference
**                study's result; calibration: the value was a target of
**                `gearqual calibrate` (the report says so); crosscheck: the
**                tool against itself or a standard (two solvers, ISO 6336,
**                the synthesised input); benchmark: a published result other
**                than the study's (a closed form, a benchmark paper)
**     analysis = the analysis the check belongs to (default: quantity's prefix)
**     unit     = optional; the computed value's unit must be this (else ERROR)
** scalar:       value, rel_tol and/or abs_tol (pass when |c-r| <= abs_tol or
**               |c-r| <= rel_tol*|r|); optional excess_over = b: rel_tol is
**               then relative to the excess r - b (pass when |c-r| <=
**               rel_tol*|r-b|), for quantities whose content is their excess
**               over a baseline (a load-sharing coefficient over 1)
** reachable set (any kind on a scalar quantity Q): when the results hold a
**               2-vector Q_reachable = [lo, hi] (the range any admissible input
**               of the model class reaches), the check carries it, and a FAIL
**               is annotated: reference outside [lo, hi] is a finding about
**               the reference; inside, the inputs differ from the reference's
**               (Q_reachable_argmin / _argmax text name the extreme inputs).
** freqset:      values (Hz, ascending), rel_tol, abs_tol (for ~0 Hz), optional
**               pairs = 5-6, 10-11 (1-based orders of repeated roots). Paired by
**               order, degenerate groups kept together.
** multiplicity: pairs = 5-6, 10-11, ...: computed repeated roots must be
**               exactly these.
** mac:          shape = n values (coordinate order), mode = order (1-based) or
**               near_hz = f, min_mac
** subspace:     shape_a, shape_b, near_hz, max_angle_deg
**
** The freqset set check (id = section) is ERROR if a member is, FAIL if a
** member fails or the pairing had to split a group or lacked a mode. A mac
** check whose selected mode is in a repeated-root group uses the MAC with the
** group's span. Full rules: docs/results-schema.md.
**
** The engine reads computed values only from gq_results and reference values
** only from gq_expected. Nothing else reads gq_expected except calibration.
*/
#ifndef GQ_CHECK_H
#define GQ_CHECK_H

#include "gq_core.h"
#include "gq_ini.h"
#include "gq_results.h"

enum { GQ_VERDICT_PASS = 0, GQ_VERDICT_FAIL = 1, GQ_VERDICT_SKIP = 2, GQ_VERDICT_ERROR = 3 };
enum { GQ_ROLE_PREDICTION = 0, GQ_ROLE_CALIBRATION = 1, GQ_ROLE_CROSSCHECK = 2, GQ_ROLE_BENCHMARK = 3,
       GQ_N_ROLES = 4 };

/* Computed modes kept per reference shape for the MAC matrix (gq_check.mac_row). */
#define GQ_CHECK_MAC_MODES 64

typedef struct gq_check {
    char id[GQ_KEY_LEN];        /* section name, or "section.fNN" for freqset members */
    char analysis[32];
    char kind[16];
    char quantity[GQ_KEY_LEN];
    char unit[32];
    double reference;           /* NaN where not a number (e.g. multiplicity pattern) */
    double computed;            /* NaN when not available */
    double deviation;           /* relative (c-r)/r for rel checks; abs for abs; MAC; angle deg */
    double tolerance;
    char tol_desc[64];          /* "rel 2 %", "abs 1e-3 Hz", "MAC >= 0.9", "angle <= 25 deg" */
    char source[256];
    int role;                   /* GQ_ROLE_* */
    int verdict;                /* GQ_VERDICT_* */
    char note[512];             /* pairing, reason of an error, ... */
    int has_reachable;          /* 1 when the quantity has a reachable set */
    double reachable[2];        /* [lo, hi] of Q_reachable (the hull of its rows) */
    int reachable_parts;        /* disjoint intervals of Q_reachable (a union over support readings); 0 read as 1 */
    int judge;                  /* GQ_JUDGE_REACHABLE: the verdict is on the reachable set (engine.c) */
    int line;                   /* line in expected.ini */
    char finding[32];           /* id of the open finding a failed check belongs to (gq_review.h), or "" */
    /* mac and subspace checks: MAC of each reference shape (row 0: shape or
    ** shape_a, row 1: shape_b) with every computed mode, ascending order, for
    ** the report's MAC matrix; n_mac_modes == 0 when not computed. */
    int n_mac_rows, n_mac_modes;
    double mac_row[2][GQ_CHECK_MAC_MODES];
    /* Validation uncertainty (ASME V&V 20-2009): E = S - D (computed minus
    ** reference, in the quantity's unit; for a MAC, MAC - 1), the standard
    ** uncertainties u_input (model inputs: the calibrated parameters'
    ** posterior, published by the analyses as "<quantity>.u_input"), u_num
    ** (numerical: "<quantity>.u_num"), u_D (the reference's own: u_ref of
    ** the entry, else its printed digits) and u_val = sqrt(u_num^2 + u_input^2
    ** + u_D^2) over the components known; u_missing says which are not
    ** (GQ_U_INPUT | GQ_U_NUM), so that u_val is then a lower bound. NaN where
    ** the check has no numeric comparison. */
    double E, u_input, u_num, u_D, u_val;
    int u_missing;
    /* Where u_input and u_num came from: the results key of a first-order or
    ** numerical estimate, "campaign: N posterior draws (u_input.ini)",
    ** "stale: ..." or "absent: ..." (then the component is missing). */
    char u_input_src[160], u_num_src[160];
    /* The campaign's sampled u_input of this check (NaN when none or stale)
    ** and its number of draws; the first-order u_input of the analyses (NaN
    ** when none). A fresh sampled value is the one used (it follows the
    ** response over the whole posterior, where the first order holds only for
    ** a response linear in the parameters); the first order is kept beside it. */
    double u_input_sampled, u_input_first;
    int u_input_draws;
} gq_check;

enum { GQ_U_INPUT = 1, GQ_U_NUM = 2 };

/* A posterior sampling campaign (CASE/u_input.ini, written by `gearqual
** study merge` of a sampling = posterior study): the sample standard
** deviation of each check's computed value over draws of the calibrated
** parameters. Used only while fresh: its model_sha256 is the SHA-256 of the
** case's current model.ini. */
typedef struct gq_uq_campaign {
    int fresh;
    char study[64];
    char model_sha256[65];     /* as recorded */
    char current_sha256[65];   /* of the case's model.ini now */
    int planned, ok;
    int n;
    char (*id)[GQ_KEY_LEN];
    double *sd;
    int *draws;
} gq_uq_campaign;

/* Parse u_input.ini (strict: unknown sections or keys, a missing or
** malformed value, an id without its [draws] entry are GQ_EINPUT naming file,
** line and key). current_sha256: of the case's model.ini. */
int gq_uq_campaign_parse(gq_ini *ini, const char *current_sha256, gq_uq_campaign **out, gq_error *err);
void gq_uq_campaign_free(gq_uq_campaign *c);

typedef struct gq_checks {
    int n, cap;
    gq_check *c;
    int n_pass, n_fail, n_skip, n_error;
    /* The findings and traceability applied to these checks (gq_review.h):
    ** not owned, NULL when the case has none. */
    const struct gq_review *review;
} gq_checks;

/* One parsed reference entry; kept opaque to everyone but check/ and calibration. */
enum { GQ_JUDGE_POINT = 0, GQ_JUDGE_REACHABLE = 1 };

typedef struct gq_expected_entry {
    char id[GQ_KEY_LEN];
    int kind;                   /* internal */
    char kind_name[16];
    char quantity[GQ_KEY_LEN];
    char analysis[32];
    int row, col;               /* 0-based, -1 when not given */
    int nval;
    double *values;             /* value(s) or shape */
    double *values_b;           /* shape_b for subspace */
    int npairs;
    int pairs[32][2];           /* 0-based orders */
    double rel_tol, abs_tol, min_mac, max_angle_deg, near_hz;
    double excess_over;         /* scalar: baseline of a tolerance on the excess; NaN when not given */
    int judge;                  /* scalar: GQ_JUDGE_POINT (the value at the case's inputs) or
                                ** GQ_JUDGE_REACHABLE (the quantity's reachable set over the model
                                ** class: pass when an admissible input reproduces the reference
                                ** within the tolerance; engine.c, judge_reachable) */
    int mode;                   /* 0-based, -1 when not given */
    char source[256];
    int role;
    int line;
    char unit[32];              /* optional `unit` key: the computed value's unit must match; "" = not checked */
    double *u_ref;              /* nval: standard uncertainty of each reference value (its unit):
                                ** the `u_ref` key, else half a unit of the last printed digit
                                ** / sqrt(3) (a rounding error, uniform); 0 for an exact 0 */
} gq_expected_entry;

typedef struct gq_expected {
    char path[1100];
    int n;
    gq_expected_entry *e;
} gq_expected;

/* Parse an expected.ini held in ini. Every key is validated (unknown keys,
** missing value, tolerance <= 0, bad kind are GQ_EINPUT naming file, line, key). */
int gq_expected_parse(gq_ini *ini, gq_expected **out, gq_error *err);
void gq_expected_free(gq_expected *x);

/* Evaluate every entry against res. only: NULL, or a comma list of analysis
** names; checks of other analyses are GQ_VERDICT_SKIP. Missing quantity of an
** analysis that ran: GQ_VERDICT_ERROR with a note. */
int gq_check_run(const gq_expected *x, const gq_results *res, const char *only,
                 gq_checks **out, gq_error *err);
void gq_checks_free(gq_checks *c);

/* The campaign's input uncertainty into the checks (camp may be NULL: no
** u_input.ini): a check the fresh campaign holds takes its sampled u_input
** (a first-order one is kept in u_input_first); a stale campaign is never
** used and a check without a first-order u_input then says so in u_input_src;
** every check with E and no u_input says where it is absent. u_val and
** u_missing are recomputed. */
void gq_check_apply_campaign(gq_checks *k, const gq_uq_campaign *camp);

const char *gq_verdict_name(int v);

/* "prediction", "calibration", "crosscheck", "benchmark" (gq_check.role). */
const char *gq_check_role_name(int role);
/* The role of a name, -1 when unknown. */
int gq_check_role_of(const char *name);

/* The overall verdict of a set of checks; it counts only checks that ran:
**   "FAIL"       a check failed, or is in ERROR (it could not be evaluated,
**                e.g. its quantity is missing or has the wrong unit);
**   "PASS"       at least one check passed and none failed or is in ERROR;
**   "NO CHECKS"  no check ran (none defined, or every one SKIP): never PASS.
** The CLI exits 0 only on PASS. */
const char *gq_check_overall_verdict(const gq_checks *k);

/* When c is one frequency of a freqset (id "<set>.fNN", as gq_check_run names
** them), copy "<set>" into set[n] and return NN (1-based order); 0 otherwise. */
int gq_check_freqset_member(const gq_check *c, char *set, size_t n);  /* "PASS", "FAIL", "SKIP", "ERROR" */

/* Modal assurance criterion of two real vectors of length n, in [0, 1]
** (0 when either is zero). */
double gq_check_mac(const double *a, const double *b, int n);

/* Largest principal angle (degrees) between span(A) and span(B), each n x k
** column-major, k <= 4 (k = 2 for a degenerate pair); LAPACK SVD of the
** product of orthonormal bases. 90 on failure. */
double gq_check_subspace_angle_deg(const double *A, const double *B, int n, int k);

#endif
