/*
** registry.c -- the one table of analyses, in run order, and the declared
** result keys of each. A new analysis is one file in src/analyses/ and one row
** in each of the two tables here (gq_analyses, DECLARED).
**
** Declared keys: before any analysis runs, the read stage must know which
** quantities each analysis can produce, so that an expected.ini entry naming a
** quantity no analysis writes (a typo such as modal.frequencies_hzz) is an
** input error at its line, not a check in ERROR after the run. Each analysis
** therefore declares the names it writes under "<analysis>." as fnmatch(3)
** patterns ("s[0-9]_max" for one key per stage, "*_reachable" for a family).
** "status" (written by the pipeline for every analysis) is implicit. A
** leading '?' marks a pattern written only in configurations the shipped
** cases do not use (the drift test does not require it to match). The
** test `declared_keys_match_written` (tests/unit/test_trust.c) runs the
** analyses on the flagship and on Lin & Parker and fails when an analysis
** writes a key its row does not declare, or declares a pattern that nothing
** writes -- so the declaration cannot drift from the code.
*/
#include <fnmatch.h>
#include <stdio.h>
#include <string.h>

#include "gq_analysis.h"
#include "gq_loadshare.h"

extern const gq_analysis gq_analysis_stiffness;
extern const gq_analysis gq_analysis_modal;
extern const gq_analysis gq_analysis_calibration;
extern const gq_analysis gq_analysis_sweep;
extern const gq_analysis gq_analysis_random;
extern const gq_analysis gq_analysis_loadshare_static;
extern const gq_analysis gq_analysis_loadshare_dynamic;
extern const gq_analysis gq_analysis_montecarlo;

const gq_analysis *const gq_analyses[] = {
    &gq_analysis_stiffness,
    &gq_analysis_modal,
    &gq_analysis_calibration,
    &gq_analysis_sweep,
    &gq_analysis_random,
    &gq_analysis_loadshare_static,
    &gq_analysis_loadshare_dynamic,
    &gq_analysis_montecarlo,
};

const int gq_n_analyses = (int)(sizeof gq_analyses / sizeof gq_analyses[0]);

/* ------------------------------------------------------ declared result keys */

static const char *const K_STIFFNESS[] = {
    "iso_source", "method_note", "s[0-9]_iso_decomposition", "s[0-9]_iso_like_table",
    "s[0-9]_*_methods", "s[0-9]_*_pe_mean", "s[0-9]_*_pe_weber_mean", "s[0-9]_*_paper_weber_mean",
    "s[0-9]_*_pe_weber_pair_max", "s[0-9]_*_iso_cth_CB_N_per_m", "s[0-9]_*_line_load",
    "s[0-9]_*_iso_load_factor", "s[0-9]_centre_distance", "s[0-9]_gamma_rs", "s[0-9]_iso_table", "s[0-9]_phases",
    "s[0-9]_ring_alpha_w_deg", "s[0-9]_ring_base_pitch", "s[0-9]_ring_curve", "s[0-9]_ring_double_zone",
    "s[0-9]_ring_eps", "s[0-9]_ring_harmonic1_rel", "s[0-9]_ring_harmonics", "s[0-9]_ring_in_phase",
    "s[0-9]_ring_iso_cgamma", "s[0-9]_ring_iso_cgamma_N_per_m", "s[0-9]_ring_iso_cprime",
    "s[0-9]_ring_iso_cth", "s[0-9]_ring_iso_in_range", "s[0-9]_ring_iso_pair_ratio",
    "s[0-9]_ring_iso_ratio", "s[0-9]_ring_max", "s[0-9]_ring_mean", "s[0-9]_ring_min",
    "s[0-9]_ring_pair_max", "s[0-9]_ring_single_zone",
    "s[0-9]_sun_alpha_w_deg", "s[0-9]_sun_base_pitch", "s[0-9]_sun_curve", "s[0-9]_sun_double_zone",
    "s[0-9]_sun_eps", "s[0-9]_sun_harmonic1_rel", "s[0-9]_sun_harmonics", "s[0-9]_sun_in_phase",
    "s[0-9]_sun_iso_cgamma", "s[0-9]_sun_iso_cgamma_N_per_m", "s[0-9]_sun_iso_cprime",
    "s[0-9]_sun_iso_cth", "s[0-9]_sun_iso_in_range", "s[0-9]_sun_iso_pair_ratio",
    "s[0-9]_sun_iso_ratio", "s[0-9]_sun_max", "s[0-9]_sun_mean", "s[0-9]_sun_min",
    "s[0-9]_sun_pair_max", "s[0-9]_sun_single_zone", "?s[0-9]_*_iso_like*", NULL
};
static const char *const K_MODAL[] = {
    "frequencies_hz", "kinetic_share", "modes_table", "multiplicity",
    "s[0-9]_freq_variation_pct", "s[0-9]_freq_vs_mesh_position", "shapes_mass", "shapes_unit", "stage",
    "strain_share", "type", "type_legend", NULL
};
static const char *const K_CALIBRATION[] = {
    "basis", "calibrate_status", "keys", "max_abs_z", "n_at_bound", "n_parameters", "parameters",
    "targets", "units", "within_bounds", "?posterior", "?identifiability", "?identifiability_vectors",
    "?n_not_identified", "?u_input.*", "?u_num.*", NULL
};
static const char *const K_SWEEP[] = {
    "arkode.peaks", "arkode.rhs_evals", "arkode.samples", "arkode.steps", "arkode_vs_lti_max_rel_dev",
    "arkode_vs_lti_peak_rel_dev", "central_cross_ratio_max", "central_xy", "damping", "duration_s",
    "envelope_central", "envelope_s[0-9]", "f_inst_end_hz", "grid_steps", "history_s[0-9]",
    "input_envelope", "lti.peaks", "lti.rhs_evals", "lti.samples", "lti.steps", "peak_max_m", "phase",
    "planet_lateral_spread_max", "planet_spread", "planet_spread_max", "setup", "solver_envelope_dev",
    "?crosscheck_windows", "?crosscheck_simulated_s", "?sweeps_compared", "?sweeps_envelope", "?crosscheck",
    "?u_num.central_cross_ratio_max", "?u_num.planet_lateral_spread_max", NULL
};
static const char *const K_RANDOM[] = {
    "central_cross_ratio_max", "central_xy", "damping", "frf_direct_vs_modal_max_rel_dev", "grid_points",
    "input_grms", "input_grms_trapz", "input_ms_g2", "input_psd", "planet_lateral_spread_max",
    "planet_spread", "planet_spread_max", "psd_central", "psd_s[0-9]", "rms", "rms_m", "rms_max_m",
    "setup", "three_sigma_max_m", "welch", "welch_band_sigma", "welch_duration_s", "welch_fs_hz",
    "welch_input_grms", "welch_input_psd", "welch_max_dev_over_band", "welch_psd_s[0-9]",
    "welch_segments", "welch_setup", NULL
};
static const char *const K_LOADSHARE_STATIC[] = {
    "model_choice", "not_applicable", "s[0-9]_bound", "s[0-9]_contact_loss", "s[0-9]_hunting_known",
    "s[0-9]_max", "s[0-9]_max_floating_sun", "s[0-9]_min", "s[0-9]_omega", "s[0-9]_planet_max",
    "s[0-9]_planet_min", "s[0-9]_positions", "s[0-9]_revs", "s[0-9]_ring_sun_rel",
    "s[0-9]_torque_balance_rel", "s[0-9]_torque_sun",
    /* phase intervals and reachable sets of the coefficients (families) */
    "s[0-9]_*_phase_interval", "s[0-9]_*_phase_interval_argmin", "s[0-9]_*_phase_interval_argmax",
    "s[0-9]_*_reachable", "s[0-9]_*_reachable_argmin", "s[0-9]_*_reachable_argmax",
    "s[0-9]_interval_evaluations", "torque_calibration", "u_num.s[0-9]_max",
    /* the model class as stated (every torque), and the rigorous bounds */
    "s[0-9]_*_reachable_free", "s[0-9]_*_reachable_free_argmin", "s[0-9]_*_reachable_free_argmax",
    "s[0-9]_*_phase_interval_outer", "s[0-9]_bound_converged",
    /* conditioned on the one load calibration (torque_target) */
    "?s[0-9]_*_reachable_outer", "?s[0-9]_bound_boxes", "?reachable_condition", "?admissible_readings",
    "?torque_admissible_Nm", "?torque_admissible_outer_Nm", NULL
};
static const char *const K_LOADSHARE_DYNAMIC[] = {
    "model_choice", "not_applicable", "rhs_evaluations", "s[0-9]_cycles", "s[0-9]_max",
    "s[0-9]_mesh_period", "s[0-9]_min_force", "s[0-9]_ring_b", "s[0-9]_ring_force", "s[0-9]_ring_max",
    "s[0-9]_ring_pi_[0-9]*", "s[0-9]_sun_b", "s[0-9]_sun_force", "s[0-9]_sun_max",
    "s[0-9]_sun_pi_[0-9]*", "steps", "s[0-9]_window_s", "s[0-9]_hunting_period_s", "s[0-9]_pi_running_max",
    "s[0-9]_last_rise_fraction", "transient_s", "decay_time_s", "system_period_s", "window_exact",
    "shots", "?repeat_by_window", "?repeat_rel", "?interval_method", "?reachable_condition", "?torque_window_Nm", "?torque_window_outer_Nm", "?*_phase_interval", "?*_reachable", "?*_reachable_outer", "?*_reachable_argmax", "?*_reachable_argmin", "*_reachable_by_*", "*_reachable_outer_by_*", "*_reachable_argmin_by_*", "*_reachable_argmax_by_*", "?*.u_num", "?parametric_period_s", "?solver", NULL
};
static const char *const K_MONTECARLO[] = {
    "model_choice", "not_applicable", "s[0-9]_hist", "s[0-9]_max", "s[0-9]_mean", "s[0-9]_min",
    "s[0-9]_p95", "s[0-9]_std", "samples", "seed", NULL
};

/* [loadshare] torque_target names the expected.ini entry the input torque was
** fitted to (the report says so): it must exist; torque_target_stage must be
** the stage of its quantity (loadshare_static.sJ_max), and
** torque_target_precision must leave the target an excess over 1 (the
** reachable sets are conditioned on target +- precision). */
static int ls_static_validate(const gq_ini *ini, const void *cfgv, const gq_expected *x, gq_error *err)
{
    const gq_ls_static_cfg *cfg = cfgv;
    if (!cfg || !cfg->torque_target[0] || !x) return GQ_OK;
    const char *path = ini && ini->path ? ini->path : "model.ini";
    for (int i = 0; i < x->n; i++) {
        const gq_expected_entry *t = &x->e[i];
        if (strcmp(t->id, cfg->torque_target) != 0) continue;
        char want[GQ_KEY_LEN];
        snprintf(want, sizeof want, "loadshare_static.s%d_max", cfg->torque_target_stage);
        if (cfg->torque_target_stage > 0 && strcmp(t->quantity, want) != 0) {
            const gq_ini_entry *e = gq_ini_find(ini, "loadshare", "torque_target_stage");
            return gq_error_set(err, GQ_EINPUT, path, e ? e->line : 0, "loadshare.torque_target_stage",
                                "stage %d, but the target %s is %s (expected %s)", cfg->torque_target_stage,
                                t->id, t->quantity, want);
        }
        if (cfg->torque_target_precision > 0 && t->nval > 0 &&
            !(t->values[0] - 1 > cfg->torque_target_precision)) {
            const gq_ini_entry *e = gq_ini_find(ini, "loadshare", "torque_target_precision");
            return gq_error_set(err, GQ_EINPUT, path, e ? e->line : 0, "loadshare.torque_target_precision",
                                "%g is not below the target's excess over 1 (%s = %g): no band of "
                                "torques reproduces it", cfg->torque_target_precision, t->id, t->values[0]);
        }
        return GQ_OK;
    }
    const gq_ini_entry *e = gq_ini_find(ini, "loadshare", "torque_target");
    return gq_error_set(err, GQ_EINPUT, path, e ? e->line : 0,
                        "loadshare.torque_target", "'%s' is not an entry of %s", cfg->torque_target,
                        x->path[0] ? x->path : "expected.ini");
}

static const struct {
    const char *analysis;
    const char *const *keys;
    int (*validate)(const gq_ini *ini, const void *cfg, const gq_expected *x, gq_error *err);
} DECLARED[] = {
    { "stiffness", K_STIFFNESS, NULL },
    { "modal", K_MODAL, NULL },
    { "calibration", K_CALIBRATION, gq_calibration_validate },
    { "sweep", K_SWEEP, NULL },
    { "random", K_RANDOM, NULL },
    { "loadshare_static", K_LOADSHARE_STATIC, ls_static_validate },
    { "loadshare_dynamic", K_LOADSHARE_DYNAMIC, NULL },
    { "montecarlo", K_MONTECARLO, NULL },
};

/* The analyses the pipeline starts first, in this order: longest processing
** time first, by their wall time on the flagship (dynamic load sharing
** ~1.2 s, sweep ~0.9 s, static load sharing ~0.4 s, random ~0.2 s,
** calibration ~0.1 s; the rest take milliseconds). Before the static one was
** in the list it started after the short ones, at ~1.26 s, and ended the
** analyses at ~1.68 s; listed, they end at ~1.37-1.47 s (timeline of two
** runs each, 2-core machine). */
static const char *const START_FIRST[] = {"loadshare_dynamic", "sweep", "loadshare_static", "random", "calibration"};

void gq_analysis_start_order(int *ord)
{
    int k = 0, nf = (int)(sizeof START_FIRST / sizeof START_FIRST[0]);
    for (int f = 0; f < nf; f++)
        for (int a = 0; a < gq_n_analyses; a++)
            if (strcmp(gq_analyses[a]->name, START_FIRST[f]) == 0) ord[k++] = a;
    for (int a = 0; a < gq_n_analyses; a++) {
        int first = 0;
        for (int f = 0; f < nf; f++) first |= strcmp(gq_analyses[a]->name, START_FIRST[f]) == 0;
        if (!first) ord[k++] = a;
    }
}

const gq_analysis *gq_analysis_find(const char *name)
{
    for (int i = 0; i < gq_n_analyses; i++)
        if (strcmp(gq_analyses[i]->name, name) == 0) return gq_analyses[i];
    return NULL;
}

const char *const *gq_analysis_keys(const gq_analysis *a)
{
    if (!a) return NULL;
    for (size_t i = 0; i < sizeof DECLARED / sizeof DECLARED[0]; i++)
        if (strcmp(DECLARED[i].analysis, a->name) == 0) return DECLARED[i].keys;
    return NULL;
}

int gq_analysis_validate(const gq_analysis *a, const gq_ini *ini, const void *cfg, const gq_expected *x,
                         gq_error *err)
{
    for (size_t i = 0; a && i < sizeof DECLARED / sizeof DECLARED[0]; i++)
        if (strcmp(DECLARED[i].analysis, a->name) == 0 && DECLARED[i].validate)
            return DECLARED[i].validate(ini, cfg, x, err);
    return GQ_OK;
}

int gq_analysis_declares(const gq_analysis *a, const char *name)
{
    if (!a || !name) return 0;
    if (strcmp(name, "status") == 0) return 1;
    const char *const *k = gq_analysis_keys(a);
    for (int i = 0; k && k[i]; i++)
        if (fnmatch(k[i] + (k[i][0] == '?'), name, 0) == 0) return 1;
    return 0;
}

const gq_analysis *gq_analysis_of_quantity(const char *quantity, const char **name)
{
    if (name) *name = NULL;
    if (!quantity) return NULL;
    const char *dot = strchr(quantity, '.');
    if (!dot) return NULL;
    char an[64];
    size_t l = (size_t)(dot - quantity);
    if (l >= sizeof an) return NULL;
    memcpy(an, quantity, l);
    an[l] = 0;
    const gq_analysis *a = gq_analysis_find(an);
    if (a && name) *name = dot + 1;
    return a;
}

void gq_analysis_names(char *buf, size_t n)
{
    if (!buf || n == 0) return;
    buf[0] = 0;
    for (int i = 0; i < gq_n_analyses; i++) {
        size_t l = strlen(buf);
        snprintf(buf + l, n - l, "%s%s", i ? ", " : "", gq_analyses[i]->name);
    }
}

int gq_analysis_check_only(const char *only, gq_error *err)
{
    if (!only) return GQ_OK;
    char names[512];
    gq_analysis_names(names, sizeof names);
    const char *p = only;
    int n = 0;
    for (;;) {
        const char *q = strchr(p, ',');
        size_t l = q ? (size_t)(q - p) : strlen(p);
        char tok[64];
        if (l == 0 || l >= sizeof tok)
            return gq_error_set(err, GQ_EINPUT, NULL, 0, "--only",
                                "'%s' is not a comma list of analyses (known: %s)", only, names);
        memcpy(tok, p, l);
        tok[l] = 0;
        if (!gq_analysis_find(tok))
            return gq_error_set(err, GQ_EINPUT, NULL, 0, "--only", "unknown analysis '%s' (known: %s)", tok,
                                names);
        n++;
        if (!q) break;
        p = q + 1;
    }
    return n ? GQ_OK : gq_error_set(err, GQ_EINPUT, NULL, 0, "--only", "empty list of analyses");
}

/* Line of sec.key in ini, else the section's line, else 0. */
static int line_of(const gq_ini *ini, const char *sec, const char *key)
{
    const gq_ini_entry *e = ini ? gq_ini_find(ini, sec, key) : NULL;
    if (e) return e->line;
    for (int s = 0; ini && s < ini->nsec; s++)
        if (strcmp(ini->sec[s].name, sec) == 0) return ini->sec[s].line;
    return 0;
}

int gq_analysis_validate_expected(const gq_expected *x, const gq_ini *xini, gq_error *err)
{
    if (!x) return GQ_OK;
    const char *file = x->path[0] ? x->path : "expected.ini";
    char names[512];
    gq_analysis_names(names, sizeof names);
    for (int i = 0; i < x->n; i++) {
        const gq_expected_entry *e = &x->e[i];
        char fk[GQ_KEY_LEN + 16];
        if (!gq_analysis_find(e->analysis) && (gq_ini_find(xini, e->id, "analysis") || !e->quantity[0])) {
            snprintf(fk, sizeof fk, "%s.analysis", e->id);
            return gq_error_set(err, GQ_EINPUT, file, line_of(xini, e->id, "analysis"), fk,
                                "no analysis is named '%s' (known: %s)", e->analysis, names);
        }
        const char *name = NULL;
        const gq_analysis *a = gq_analysis_of_quantity(e->quantity, &name);
        snprintf(fk, sizeof fk, "%s.quantity", e->id);
        if (!a)
            return gq_error_set(err, GQ_EINPUT, file, line_of(xini, e->id, "quantity"), fk,
                                "'%s' is not a quantity of any analysis (its prefix must be one of: %s)",
                                e->quantity, names);
        if (!gq_analysis_declares(a, name))
            return gq_error_set(err, GQ_EINPUT, file, line_of(xini, e->id, "quantity"), fk,
                                "analysis %s produces no quantity '%s' (its declared result keys are "
                                "listed in src/analyses/registry.c)", a->name, e->quantity);
        if (!gq_analysis_find(e->analysis))
            return gq_error_set(err, GQ_EINPUT, file, line_of(xini, e->id, "quantity"), fk,
                                "no analysis is named '%s' (known: %s)", e->analysis, names);
    }
    return GQ_OK;
}
