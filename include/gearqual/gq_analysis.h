/*
** gq_analysis.h -- the analysis registry: one row per analysis.
**
** An analysis is one file in src/analyses/ and one row in
** src/analyses/registry.c. Its hooks:
**
**   configure  parse the analysis' own model.ini sections (e.g. [sweep]) into a
**              private config; called in the read stage, before the unused-key
**              check, for every analysis (selected or not) so that every key of
**              a case is validated. May set *cfg = NULL when it has none.
**   run        compute; reads the case, the model and results of analyses that
**              ran before it (registry order), writes its own values into res
**              under "<name>.". Never reads expected.ini (the calibration
**              analysis is the one named exception and says so).
**   cfg_free   free the config; accepts NULL.
**
** Declared result keys and validation (src/analyses/registry.c, the DECLARED
** table): every analysis lists the names it writes (fnmatch(3) patterns), so
** that the read stage rejects an expected.ini quantity no analysis produces;
** a new result key needs its pattern there (tests/unit/test_trust.c fails
** when the two drift apart). A row may also name a validate function: checks
** of the analysis' config against the case's reference values that the read
** stage makes before any analysis runs (calibration targets that name no
** expected.ini entry), GQ_EINPUT naming file, line and key.
**
** Return codes follow the house rule: GQ_OK, or a gq_status with err filled.
*/
#ifndef GQ_ANALYSIS_H
#define GQ_ANALYSIS_H

#include "gq_core.h"
#include "gq_ini.h"
#include "gq_case.h"
#include "gq_model.h"
#include "gq_results.h"
#include "gq_check.h"

typedef struct gq_analysis {
    const char *name;   /* "modal", "stiffness", "sweep", ... ; also the key prefix */
    const char *title;  /* "Natural frequencies and mode shapes (A2)" */
    int (*configure)(gq_ini *ini, const gq_case *c, void **cfg, gq_error *err);
    int (*run)(const gq_case *c, const gq_model *m, const void *cfg,
               gq_results *res, gq_error *err);
    void (*cfg_free)(void *cfg);
} gq_analysis;


/* The registry, in run order (src/analyses/registry.c). Each analysis file
** defines `const gq_analysis gq_analysis_<name>` and registry.c lists its
** address. */
extern const gq_analysis *const gq_analyses[];
extern const int gq_n_analyses;

/* The order in which the pipeline starts the analyses (ord: gq_n_analyses
** registry indices, each once): the longest first. They run concurrently and
** their results are merged in registry order, so the order changes no result. */
void gq_analysis_start_order(int *ord);

/* Find by name; NULL if none. */
const gq_analysis *gq_analysis_find(const char *name);

/* The declared result names of a (fnmatch patterns, NULL-terminated, without
** the "<analysis>." prefix); NULL when a declares none. */
const char *const *gq_analysis_keys(const gq_analysis *a);
/* 1 when a declares name (without the prefix; "status" always). */
int gq_analysis_declares(const gq_analysis *a, const char *name);
/* The analysis of a quantity "<analysis>.<name>" (and *name), or NULL. */
const gq_analysis *gq_analysis_of_quantity(const char *quantity, const char **name);
/* "stiffness, modal, ..." into buf. */
void gq_analysis_names(char *buf, size_t n);
/* --only: a comma list of registry names; GQ_EINPUT (key "--only") naming the
** first unknown one. NULL is OK (every analysis). */
int gq_analysis_check_only(const char *only, gq_error *err);
/* The validate function of a's row (see above) on its config; GQ_OK when
** the row has none. */
int gq_analysis_validate(const gq_analysis *a, const gq_ini *ini, const void *cfg, const gq_expected *x,
                         gq_error *err);
/* calibration's validate function (src/analyses/calibration.c). */
int gq_calibration_validate(const gq_ini *ini, const void *cfg, const gq_expected *x, gq_error *err);
/* Every entry of expected.ini names a known analysis and a quantity its
** analysis declares; GQ_EINPUT at the entry's quantity (or analysis) line. */
int gq_analysis_validate_expected(const gq_expected *x, const gq_ini *xini, gq_error *err);

#endif
