/*
** gq_loadshare.h -- manufacturing errors and planet load sharing: the error
** model (Xiao et al. 2018 eq. 24-26), static load sharing (eq. 27-31),
** dynamic load sharing (eq. 32-37) and a Monte Carlo of manufacturing errors.
**
** Error model (src/model/errors.c). Every error is the offset d of a member's
** geometric (gear or pin) centre from where the lumped model places it:
**   sun, ring     eccentricity E with phase beta, rotating with the member;
**                 in the carrier frame of the model (Lin & Parker coordinates)
**                 d = E (cos phi, sin phi), phi = beta + (omega_m - omega_c) t
**   planet i      eccentricity E_pi, phase beta_pi, rotating with the planet
**                 relative to the carrier: d in the planet's (xi, eta) frame
**   pin of i      pin-hole position error (radial e_r, tangential e_t), fixed
**                 in the carrier frame: d = (e_r, e_t) in (xi, eta)
**   carrier       eccentricity E_c, phase beta_c: the pin circle offset from
**                 the carrier axis; it turns with the carrier, so it is fixed
**                 in the carrier frame and moves every pin by the same vector
** An involute mesh feels a centre offset by its projection on the line of
** action, which is the translational part of the mesh-line vector b of the
** model (eq. 8, 9). The equivalent mesh-line displacement error of mesh n is
**     Delta_n(t) = - sum_members b_n[x,y of member] . d_member(t)   (eq. 24-25)
** and the loaded mesh deflection is delta_e = b_n . q - Delta_n (eq. 26).
** Each Delta_n is a sum of rotating phasors, one per "class" of error (the
** constant class: carrier and pins; per stage: sun, ring, planets), which the
** Monte Carlo uses to evaluate a sample in O(1).
**
** Load sharing model (a documented model choice, see docs/case-format.md):
** the input torque T acts on the sun of stage 1; torque leaks are removed from
** K_b (the torsional supports k_su of every sun, k_pu of every planet and k_cu
** of every carrier but the last), so the whole torque passes the meshes and
** sum_i W_spi r_bs = T_s holds exactly (eq. 29); the rings are held by k_ru,
** the output carrier by its k_cu (a hold of 1e3 x the largest mesh stiffness
** when the case gives 0); every lateral bearing of the case (sun, ring,
** carrier, planet pins) is kept, without which three planets share exactly
** equally whatever the errors (three loads, three equilibrium equations of a
** floating central member).
**
** Usage (the analyses do this; tests call it directly):
**     gq_kinematics kin;  gq_kinematics_from_case(c, m, &kin, &err);
**     gq_errors e;        gq_errors_parse(ini, c, &e, &err);
**     gq_ls_static *s = NULL;  gq_ls_static_alloc(c, m, &opt, &s, &err);
**     gq_errors_mesh(&e, m, &kin, theta_in_rad, delta_m, NULL);
**     gq_ls_static_loads(s, delta_m, W_N);
**     gq_ls_static_free(s);
*/
#ifndef GQ_LOADSHARE_H
#define GQ_LOADSHARE_H

#include <complex.h>

#include "gq_core.h"
#include "gq_ini.h"
#include "gq_case.h"
#include "gq_model.h"
#include "gq_results.h"
#include "gq_check.h"

/* ---------------------------------------------------------------- errors */

/* An eccentricity: amplitude (m) and phase at t = 0 (rad). */
typedef struct gq_ecc {
    double e_m;
    double phase_rad;
} gq_ecc;

typedef struct gq_stage_errors {
    gq_ecc sun, ring, carrier;
    gq_ecc planet[GQ_MAX_PLANETS];
    double pin_r_m[GQ_MAX_PLANETS];   /* radial pin-hole position error, m */
    double pin_t_m[GQ_MAX_PLANETS];   /* tangential pin-hole position error, m */
} gq_stage_errors;

typedef struct gq_errors {
    int n_stages;
    gq_stage_errors stage[GQ_MAX_STAGES];
} gq_errors;

/* Error classes: 0 = constant in the carrier frame (carrier, pins); then per
** stage j: 1 + 3j sun, 2 + 3j ring, 3 + 3j planets. */
#define GQ_ERR_NCLASS(ns) (1 + 3 * (ns))
#define GQ_ERR_MAX_CLASS GQ_ERR_NCLASS(GQ_MAX_STAGES)

/* Kinematics with the rings held: rates per radian of input (sun 1) rotation. */
typedef struct gq_kinematics {
    int n_stages;
    double input_rad_s;                      /* input speed, rad/s (may be 0) */
    double carrier[GQ_MAX_STAGES];           /* carrier rate, rad per input rad */
    double sun_rel[GQ_MAX_STAGES];           /* sun rate relative to the carrier */
    double ring_rel[GQ_MAX_STAGES];          /* ring rate relative to the carrier (= -carrier) */
    double planet_rel[GQ_MAX_STAGES];        /* planet spin relative to the carrier */
    double mesh_cycles[GQ_MAX_STAGES];       /* mesh cycles per input rad (0: unknown) */
    int z_s[GQ_MAX_STAGES], z_p[GQ_MAX_STAGES], z_r[GQ_MAX_STAGES]; /* 0 when unknown */
    double nu[GQ_ERR_MAX_CLASS];             /* rate of each error class, rad per input rad */
    int n_planets[GQ_MAX_STAGES];
    double psi_rad[GQ_MAX_STAGES][GQ_MAX_PLANETS]; /* planet angles (from the case) */
} gq_kinematics;

/* Kinematics of a case (ratio 1 + z_r/z_s when the stage has geometry, else
** 1 + r_r/r_s). The mesh cycles come from the model's f_mesh_hz when it is set
** (and the input speed is not 0), else from z_s. m may be NULL. GQ_EINPUT when
** a stage has r_s <= 0 or r_p <= 0. */
int gq_kinematics_from_case(const gq_case *c, const gq_model *m, gq_kinematics *k,
                            gq_error *err);

/* Hunting period of stage j's errors in carrier revolutions: the least common
** multiple of the periods of the classes with a nonzero error (sun z_s/gcd(z_s,
** z_r), ring 1, planets z_p/gcd(z_p, z_r); constant errors: 1). 0 when a
** rotating error is present and the tooth numbers are unknown. */
double gq_errors_hunting_revs(const gq_errors *e, const gq_kinematics *k, int j);

/* Parse the [errors.J] sections (J = 1..n_stages; absent: no errors). Keys
** (lengths take _m/_mm/_um, angles _rad/_deg): e_s, phase_s, e_r, phase_r,
** e_c, phase_c, e_p, phase_p, pin_r, pin_t (the planet keys: one value for all
** planets or one per planet). Errors name file, line and key. */
int gq_errors_parse(gq_ini *ini, const gq_case *c, gq_errors *e, gq_error *err);

/* Phasors of the mesh-line errors: Delta_n(theta) = Re sum_c D[n*ncls + c]
** exp(i nu_c theta), theta the input rotation angle (rad), ncls =
** GQ_ERR_NCLASS(m->n_stages), D in m. */
void gq_errors_phasors(const gq_errors *e, const gq_model *m, const gq_kinematics *k,
                       double complex *D);

/* Evaluate phasors: delta_m[n] = Re sum_c D[n*ncls+c] e^{i nu_c theta} and its
** theta-derivative ddelta[n] (m/rad); either output may be NULL. */
void gq_errors_eval(const double complex *D, const double *nu, int ncls, int n_mesh,
                    double theta_in_rad, double *delta_m, double *ddelta_m_per_rad);

/* Mesh-line errors Delta_n (m) of every mesh at input angle theta_in (rad) and
** their derivative dDelta_n/dtheta_in (m/rad); either output may be NULL. */
void gq_errors_mesh(const gq_errors *e, const gq_model *m, const gq_kinematics *k,
                    double theta_in_rad, double *delta_m, double *ddelta_m_per_rad);

/* The unknown phases of an error set ("sources"): every eccentricity with a
** nonzero amplitude -- sun, ring and carrier of each stage and each planet
** individually. Pin-hole errors are given as radial and tangential
** components (pin_r, pin_t), so they have no free phase. */
enum { GQ_ERR_SRC_SUN = 0, GQ_ERR_SRC_RING, GQ_ERR_SRC_CARRIER, GQ_ERR_SRC_PLANET };
#define GQ_ERR_MAX_SOURCES (GQ_MAX_STAGES * (3 + GQ_MAX_PLANETS))
typedef struct gq_err_source {
    int stage;      /* 0-based */
    int member;     /* GQ_ERR_SRC_* */
    int planet;     /* 0-based for GQ_ERR_SRC_PLANET, else -1 */
    int cls;        /* error class of the source (GQ_ERR_NCLASS layout) */
} gq_err_source;

/* List the sources of e (at most GQ_ERR_MAX_SOURCES) into src; returns the count. */
int gq_errors_sources(const gq_errors *e, gq_err_source *src);

/* The eccentricity a source stands for (a pointer into e). */
gq_ecc *gq_errors_source_ecc(gq_errors *e, const gq_err_source *s);

/* Set the phases of n sources (phase_rad[n]). */
void gq_errors_set_phases(gq_errors *e, const gq_err_source *src, int n, const double *phase_rad);

/* Phasors split by source: for any phases phi of the n sources,
**     D(phi) = D_fixed + sum_s D_src[s] exp(i phi_s)
** (gq_errors_phasors layout, n_mesh x ncls each; D_src has n such blocks).
** D_fixed holds what has no free phase (pin-hole errors). */
void gq_errors_phasors_split(const gq_errors *e, const gq_model *m, const gq_kinematics *k,
                             const gq_err_source *src, int n, double complex *D_fixed,
                             double complex *D_src);

/* Short text of the phases of n sources in degrees, e.g.
** "s1 sun 0, ring 0, planets 0/120/240; s2 ...". */
void gq_errors_phase_text(const gq_err_source *src, int n, const double *phase_rad,
                          char *buf, size_t len);

/* ------------------------------------------------- load-sharing supports */

/* Readings of the lateral bearings (sun, ring, carrier k_x/k_y and the planet
** pins k_pr/k_pt) in the load-sharing model:
**   MODEL     the case's stiffnesses;
**   RIGID     every lateral bearing infinitely stiff (1e6 x the largest
**             mesh stiffness): the members sit at their nominal
**             centres and only the errors and the meshes decide the sharing;
**   FLOATING  the case's stiffnesses, less the lateral bearings of the members
**             in the floating mask (a floating sun, ring or carrier);
**   ISOTROPIC the case's stiffnesses, but every central member's lateral
**             bearing pair (k_x, k_y) replaced by kbar +/- a dk: the mean
**             kbar = (k_x + k_y) / 2 (the trace of the support matrix, the
**             support a turning frame sees on average) kept, the anisotropic
**             half-difference dk = (k_x - k_y) / 2 scaled by a = anisotropy
**             (0: isotropic, k_x = k_y = kbar; 1: the model; a > 1 more
**             anisotropic than the model); the dashpots follow from those
**             stiffnesses (2 zeta sqrt(k m_eff)). With a member mask only
**             the masked members (every stage's sun, ring or carrier) are
**             scaled, the others keep the model's pair. Planet pins and
**             torsional supports as in the model. */
enum { GQ_LS_SUPPORTS_MODEL = 0, GQ_LS_SUPPORTS_RIGID = 1, GQ_LS_SUPPORTS_FLOATING = 2,
       GQ_LS_SUPPORTS_ISOTROPIC = 3 };
/* Floating mask: bit GQ_LS_FLOAT_BIT(j, member) for member GQ_MEMBER_SUN,
** GQ_MEMBER_RING or GQ_MEMBER_CARRIER of stage j (0-based). */
#define GQ_LS_FLOAT_BIT(j, member) (1u << (4 * (j) + (member)))

typedef struct gq_ls_supports {
    int centripetal;    /* 1: add Kw (omega_c^2 K_Omega) to the static stiffness */
    int float_sun;      /* 1: drop every sun's lateral bearings (demonstration) */
    int reading;        /* GQ_LS_SUPPORTS_* (0: as in the model) */
    unsigned floating;  /* with FLOATING: the members whose lateral bearings are dropped */
    double anisotropy;  /* with ISOTROPIC: the fraction a of the x/y half-difference kept (0: isotropic) */
    unsigned aniso_members; /* with ISOTROPIC: GQ_LS_ANISO_BIT(member) of the members scaled; 0: every
                            ** central member (sun, ring, carrier) */
} gq_ls_supports;
#define GQ_LS_ANISO_BIT(member) (1u << (member))

/* Parse a support reading: "model", "rigid" or "floating" (key `supports`
** of the given section; default model) and, for floating, the members
** (key `floating`: a list of sJ_sun, sJ_ring, sJ_carrier; default every sun).
** keys are prefixed by prefix (e.g. "static_"). Errors name file, line, key. */
int gq_ls_supports_parse(gq_ini *ini, const gq_case *c, const char *section,
                         const char *prefix, gq_ls_supports *sup, gq_error *err);

/* Short name of a reading ("model", "rigid", "floating (s1_sun, s2_sun)"). */
void gq_ls_supports_name(const gq_ls_supports *sup, int n_stages, char *buf, size_t n);

/* K_b of the load-sharing model (see the top of this file) into Kb (ndof^2,
** column-major). hold_N_per_m: the hold used for a ring or output carrier
** whose case stiffness is 0. */
void gq_ls_support_matrix(const gq_case *c, const gq_model *m, const gq_ls_supports *sup,
                          double *Kb, double *hold_N_per_m);

/* The same, built from the model's spring list, and the support dashpots
** Cb (may be NULL): c = 2 zeta sqrt(k m_eff) b b^T for every kept spring, m_eff
** = 1 / sum b_a^2 / M_aa (M diagonal). */
void gq_ls_support_matrices(const gq_case *c, const gq_model *m, const gq_ls_supports *sup,
                            double zeta, double *Kb, double *Cb, double *hold_N_per_m);

/* Viscous damping of mesh n, N s/m: 2 zeta sqrt(k_mean m_eff) with m_eff from
** the mesh vector b as above. */
double gq_ls_mesh_damping(const gq_model *m, int n, double zeta);

/* One-line description of the support choice (for loadshare_*.model_choice). */
void gq_ls_support_text(const gq_case *c, const gq_ls_supports *sup, char *buf, size_t n);

/* ------------------------------------------------------ static (eq. 27-31) */

/* The factored static system K q = F + sum_n k_n b_n Delta_n with K = K_b(load
** sharing) + K_g(mean) [+ K_w], F the input torque T / r_s on u_s of stage 1.
** Mesh loads W = W0 + S Delta (S: n_mesh^2 influence matrix). */
typedef struct gq_ls_static {
    int ndof, n_mesh, n_stages;
    double *W0_N;          /* loads without errors, N, positive when transmitting */
    double *S_N_per_m;     /* n_mesh x n_mesh row-major: dW_n / dDelta_m */
    double *sign;          /* per mesh: +1/-1 to turn k (b.q - Delta) into the transmitted load */
    double *q0_m;          /* static displacement without errors */
    double *Z;             /* ndof x n_mesh column-major: dq / dDelta_m */
    double torque_sun_Nm[GQ_MAX_STAGES];  /* T_s of each stage: sum_i W0_spi r_s */
    double hold_N_per_m;
} gq_ls_static;

/* Build and factor (LAPACK Cholesky). Errors: GQ_EINPUT (input torque 0),
** GQ_ENUMERIC (K not positive definite: a member has no support), GQ_ENOMEM. */
int gq_ls_static_alloc(const gq_case *c, const gq_model *m, const gq_ls_supports *sup,
                       gq_ls_static **out, gq_error *err);
void gq_ls_static_free(gq_ls_static *s);

/* Transmitted mesh loads W_N[n_mesh] (N) for mesh-line errors delta_m (eq. 27-28). */
void gq_ls_static_loads(const gq_ls_static *s, const double *delta_m, double *W_N);

/* Displacement q (ndof, m) for errors delta_m. */
void gq_ls_static_q(const gq_ls_static *s, const double *delta_m, double *q_m);

/* Omega_i of stage j from the loads (eq. 31, 3 -> N): N W_spi r_s / T_s^j with
** T_s^j = sum_i W_spi r_s (eq. 29). omega[N_j]. */
void gq_ls_static_omega(const gq_model *m, const gq_case *c, int j, const double *W_N,
                        double *omega);

/* Configuration of the static analysis ([loadshare] and [errors.J]). */
typedef struct gq_ls_static_cfg {
    gq_errors errors;
    int positions_per_rev;      /* carrier positions per carrier revolution */
    double revs;                /* carrier revolutions swept; 0 = the hunting period */
    double curve_revs;          /* revolutions published as the Omega curve */
    long max_positions;         /* guard on revs * positions_per_rev */
    int centripetal;            /* static_centripetal */
    gq_ls_supports supports;    /* static_supports, static_floating (centripetal copied in) */
    /* intervals and the reachable set */
    int interval_positions_per_rev; /* positions per carrier rev inside the phase search */
    int interval_max_eval;      /* objective evaluations of the phase search (global + local) */
    double torque_range_Nm[2];  /* admissible input torques (default: the case's torque) */
    int n_reach_supports;       /* support readings of the model class (default: the static one) */
    gq_ls_supports reach_supports[4];
    char torque_target[64];     /* torque_target: the expected.ini id the torque was fitted to ("" none) */
    int torque_target_stage;    /* torque_target_stage: 1-based stage of that coefficient (0: none) */
    double torque_target_precision; /* torque_target_precision: half-width of the target's excess */
    double bound_rel;           /* interval_bound_rel: the lower bound's stop, fraction of the excess */
    long bound_max_boxes;       /* interval_bound_max_boxes: box evaluations of the lower bound */
} gq_ls_static_cfg;

/* Parse [errors.J] and the static keys of [loadshare] (docs/case-format.md). */
int gq_ls_static_cfg_parse(gq_ini *ini, const gq_case *c, gq_ls_static_cfg *cfg, gq_error *err);

/* Per-stage static result (filled by gq_ls_static_sweep). */
typedef struct gq_ls_static_stage {
    int n_planets;
    long npos;                          /* positions swept */
    double revs;                        /* carrier revolutions swept */
    double omega_max;                   /* max over planets and positions */
    double omega_max_half;              /* the same over every other position (half the resolution):
                                        ** the step-halving estimate of the sweep's discretisation */
    double omega_min;
    double planet_max[GQ_MAX_PLANETS];  /* max over positions per planet */
    double planet_min[GQ_MAX_PLANETS];
    double bound;                       /* worst phase combination (see montecarlo) */
    double torque_balance_rel;          /* max |sum W r_s - T_s| / T_s over the sweep */
    double ring_sun_rel;                /* max |W_rp - W_sp| / mean W over the sweep (eq. 30) */
    long ncurve;                        /* rows of curve */
    double *curve;                      /* ncurve x (1 + N): theta_c deg, Omega_1..N */
} gq_ls_static_stage;

/* Sweep stage j over its positions with all errors at the physical instant of
** each position. curve (owned by st) is allocated; free with free(st->curve). */
int gq_ls_static_sweep(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                       const gq_kinematics *k, const gq_ls_static_cfg *cfg, int j,
                       gq_ls_static_stage *st, gq_error *err);

/* Worst phase combination of stage j: max_i N r_s (W0_i + sum over distinct
** class rates |sum S D|) / T_s -- the supremum of Omega over all phases of the
** rotating errors, reached in the long run when the classes' phases are
** independent. D: phasors (gq_errors_phasors). */
double gq_ls_static_bound(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                          const gq_kinematics *k, const double complex *D, int j);

/* Interval of stage j's static coefficient max_{t,i} Omega_i over the phases
** of every error source (gq_errors_sources), at fixed supports and torque:
**   hi  exact: max_i (W0_i + fixed part + sum_s |A_is|) N r_s / T_s, with A_is
**       the influence of source s on planet i's sun-mesh load (every source
**       has its own free phase, so all can be aligned at one instant);
**   lo  min over phases of the sweep maximum: global search NLOPT_GN_DIRECT_L
**       then local NLOPT_LN_SBPLX (NLopt), at interval_positions_per_rev,
**       the minimiser re-evaluated at positions_per_rev; never above the
**       value at the case's phases (an admissible input too).
** phase_lo_rad/phase_hi_rad: the minimising/maximising phases of the sources. */
typedef struct gq_ls_interval {
    double lo, hi;
    double chosen;                       /* the case's phases, same sweep as the analysis */
    int nsrc;
    gq_err_source src[GQ_ERR_MAX_SOURCES];
    double phase_lo_rad[GQ_ERR_MAX_SOURCES], phase_hi_rad[GQ_ERR_MAX_SOURCES];
    long n_eval;
    /* filled by gq_ls_static_phase_bound: lo_outer <= every phase's sweep maximum */
    double lo_outer;
    long bound_boxes;                    /* boxes evaluated */
    int bound_converged;                 /* 1: lo_outer >= lo - bound_rel (lo - 1) */
} gq_ls_interval;

int gq_ls_static_phase_interval(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                                const gq_kinematics *k, const gq_ls_static_cfg *cfg, int j,
                                gq_ls_interval *out, gq_error *err);

/* Rigorous lower bound of min over phases of stage j's sweep maximum (the
** same positions as the analysis), into iv->lo_outer (iv from
** gq_ls_static_phase_interval; its lo is the first incumbent and is lowered,
** with phase_lo_rad, when the search finds a lower value). Lipschitz branch
** and bound over the torus of the active sources' phases: Omega_i(t; phi) is
** affine in each e^{i phi_a} with modulus |A_ia| N r_s / T_s, so on a box of
** half-widths h about phi_c, max_t Omega_i >= max_t Omega_i(t; phi_c) -
** sum_a L_ia h_a, and the sweep maximum >= the largest of these over i.
** Best-first; stops when the smallest open bound is within bound_rel (lo - 1)
** of the incumbent, or after bound_max_boxes evaluations (lo_outer is then
** the smallest open bound: still rigorous, looser). Errors: GQ_ENOMEM. */
int gq_ls_static_phase_bound(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                             const gq_kinematics *k, const gq_ls_static_cfg *cfg, int j,
                             gq_ls_interval *iv, gq_error *err);

/* The input torques of the admissible inputs: those with which some phase
** set reproduces the calibration target (torque_target_stage within
** torque_target_precision), over the readings of reachable_supports and
** within torque_range. tin: torques evaluated admissible inputs reach; tout:
** a rigorous superset (every admissible input's torque lies inside; stage
** t's upper phase bound exact, its lower one from gq_ls_static_phase_bound).
** adm (nadm bytes) says what each reading admits. No target or no torque:
** tin = tout = NAN. Errors: GQ_EINPUT (precision above the excess), GQ_ENOMEM. */
int gq_ls_static_torque_window(const gq_case *c, const gq_model *m, const gq_ls_static_cfg *cfg,
                               double tin[2], double tout[2], char *adm, size_t nadm, gq_error *err);

/* Sweep maximum max_{t,i} Omega_i of stage j for the case's errors with the
** source phases replaced by phase_rad (nsrc = gq_errors_sources of cfg->errors),
** at positions_per_rev positions per carrier revolution over the stage's sweep. */
double gq_ls_static_max_at(const gq_case *c, const gq_model *m, const gq_ls_static *s,
                           const gq_kinematics *k, const gq_ls_static_cfg *cfg, int j,
                           const double *phase_rad, int positions_per_rev);

/* ------------------------------------------- the one load calibration */

/* The input torque (the paper gives none) fitted so that one static
** coefficient equals its reference (src/analyses/torque_fit.c). quantity:
** "loadshare_static.sJ_max"; target > 1. Omega - 1 scales exactly as 1/T, so
** T = T0 (Omega(T0) - 1) / (target - 1); the result is verified by a second
** solve at T. Errors: GQ_EINPUT (not a static coefficient, target <= 1, no
** excess at T0), and those of the static analysis. */
typedef struct gq_ls_torque_fit {
    int stage;                  /* 0-based */
    double torque0_Nm, omega0;  /* the case's torque and its coefficient */
    double torque_Nm, omega;    /* the fitted torque and the coefficient there */
} gq_ls_torque_fit;

int gq_ls_torque_fit_run(const gq_case *c, const gq_model *m, const gq_ls_static_cfg *cfg,
                         const char *quantity, double target, gq_ls_torque_fit *out,
                         gq_error *err);

/* model.ini text with the [system] input torque set to torque_Nm and the
** comment replaced by comment (one line); everything else byte for byte.
** *out is malloc'd. GQ_EINPUT when [system] has no input_torque key. */
int gq_ls_torque_rewrite_ini(const char *text, double torque_Nm, const char *comment,
                             char **out, gq_error *err);

/* ------------------------------ the admissible support readings (calibration) */

/* Which support anisotropies the frequency calibration admits
** (src/analyses/support_fit.c, `gearqual fit-supports`): a reading that
** scales the x/y half-difference of the central members' lateral bearings by
** A (members: GQ_LS_ANISO_BIT mask, 0 = every sun, ring and carrier) is
** admissible when every check with role = calibration that the case passes
** with its own supports still passes (modal and calibration analyses, the
** case's own check engine). */

/* Rewrite ini's [stage.J] k_?x / k_?y of the masked members of every stage to
** kbar +/- a dk (kbar, dk of c0, the case as read; the other members get
** c0's own values back, so ini is fully determined by (members, a)).
** *positive = 0 when a scaled stiffness is <= 0. */
int gq_ls_supports_apply_ini(gq_ini *ini, const gq_case *c0, unsigned members, double a, int *positive,
                             gq_error *err);

typedef struct gq_ls_supfit gq_ls_supfit;
/* Parse the case from ini (held, not owned, rewritten by each evaluation and
** restored after it) and evaluate it as it is: the calibration checks it
** passes are the targets. GQ_EINPUT when it passes none. */
int gq_ls_supfit_alloc(gq_ini *ini, const char *case_dir, const gq_expected *x, gq_ls_supfit **out,
                       gq_error *err);
void gq_ls_supfit_free(gq_ls_supfit *f);
int gq_ls_supfit_n_targets(const gq_ls_supfit *f);
const char *gq_ls_supfit_target(const gq_ls_supfit *f, int i);
int gq_ls_supfit_n_evals(const gq_ls_supfit *f);
const gq_case *gq_ls_supfit_case(const gq_ls_supfit *f);
/* One evaluation at (members, a): *admissible, and the targets lost (ids,
** comma separated) into lost (may be NULL). */
int gq_ls_supfit_eval(gq_ls_supfit *f, unsigned members, double a, int *admissible, char *lost, size_t nlost,
                      gq_error *err);

typedef struct gq_ls_supfit_result {
    int extreme_pct;            /* the last admissible A (hundredths) before the first inadmissible one */
    int first_out_pct;          /* the first inadmissible A (hundredths); -1: the limit is admissible */
    char lost[512];             /* the targets lost at first_out_pct */
    int n_eval;
} gq_ls_supfit_result;

/* Admissibility of A = a_pct / 100 (the search's predicate). */
typedef int (*gq_ls_supfit_pred)(void *user, int a_pct, int *admissible, char *lost, size_t nlost, gq_error *err);
/* The end of the admissible interval that contains A = 1 in direction dir
** (-1: toward 0, +1: beyond 1), limit_pct the last A tried (< 100 or > 100):
** steps of step_pct outward until the first inadmissible A, then bisection
** to one hundredth. A gap of inadmissible A inside one step between two
** admissible samples is not seen. */
int gq_ls_supfit_extreme(gq_ls_supfit_pred pred, void *user, int dir, int limit_pct, int step_pct,
                         gq_ls_supfit_result *out, gq_error *err);
/* The same for a family of the case (members, dir) by gq_ls_supfit_eval. */
int gq_ls_supfit_family(gq_ls_supfit *f, unsigned members, int dir, int limit_pct, int step_pct,
                        gq_ls_supfit_result *out, gq_error *err);
/* "sun", "ring", "carrier" for a one-member mask, else "anisotropy": the
** word of the reading (dynamic_reachable_supports) of that family. */
const char *gq_ls_supfit_member_word(unsigned members);

/* ----------------------------------------------------- dynamic (eq. 32-37) */

#define GQ_LS_DYN_MAX_READINGS 4

typedef struct gq_ls_dynamic_cfg {
    gq_errors errors;
    double revs;                /* stage-1 carrier revolutions recorded after the transient */
    double transient_s;         /* simulated time discarded, s */
    double rtol, atol;          /* ARKODE tolerances (atol in m and m/s) */
    int samples_per_cycle;      /* output samples per mesh cycle of the fastest stage */
    double support_zeta;        /* damping ratio of the support dashpots, - */
    int force_cycles;           /* mesh cycles of each stage published as force curves */
    double speed_scale;         /* tests: input speed factor (1 = the case's speed) */
    /* Frame of each central member's lateral support (sun, ring, carrier of
    ** stage j; [supports.J]): GQ_FRAME_OWN_CARRIER (0, the model's frame: the
    ** support turns with the stage's carrier), GQ_FRAME_HOUSING, or
    ** GQ_FRAME_CARRIER_OF(K) (rides on the carrier of stage K, 0-based). An
    ** anisotropic support (k_x != k_y) in a frame turning at rate r relative
    ** to the carrier frame is K(t) = R(r t) diag(k_x, k_y) R(-r t): it varies
    ** at 2 r in the model's coordinates. */
    int support_frame[GQ_MAX_STAGES][3];
    int transient_auto;         /* 1: transient = transient_decays x the slowest decay time */
    double transient_decays;    /* default 5 */
    int window_auto;            /* 1: record the common period of every error, mesh and support
                                ** (revs is then ignored) */
    double max_window_s;        /* guard on the automatic window, s */
    int repeat_check;           /* 1: integrate a span past the window and compare F(t + T) with F(t) */
    int shooting;               /* 1: periodic steady state by shooting (needs an exact window) */
    int max_shots;              /* shooting: windows integrated at most (default 3) */
    double repeat_tol;          /* shooting: stop when repeat_rel <= this (1e-4) */
    int phase_samples;          /* dynamic_phase_samples: phase sets of the sampled intervals (0: none) */
    double torque_range_Nm[2];  /* torque_range: admissible input torques (0, 0: the case's) */
    int solver;                 /* dynamic_solver: GQ_LS_SOLVER_FLOQUET (default) or _ARKODE */
    int substeps;               /* floquet_substeps: fixed steps per output sample (default 1) */
    int samples_per_step;       /* floquet_samples_per_step: output samples per step (default 1; > 1 with
                                ** substeps <= 1 only: a longer step, the records between by Hermite) */
    int estimate_unum;          /* 1: also the basis at twice the step (u_num by step halving) */
    int serial_bases;           /* tests: 1 = the bases one after the other (default: each on a thread) */
    int own_step_tables;        /* tests: 1 = each basis its own step table (default: shared at the step) */
    int whole_block_march;      /* tests: 1 = each basis' first pass as one block of columns (default: in slices) */
    int intervals;              /* dynamic_intervals: reachable sets from the Floquet basis (default yes) */
    int interval_max_eval;      /* dynamic_interval_evals: evaluations per stage search (default 32) */
    int no_outer_lower;         /* bench: 1 = skip the certified lower outer bound (its cost measured) */
    /* the static keys (torque_target_stage, _precision, reachable_supports,
    ** torque_range): the reachable sets' torques are those of the inputs
    ** that reproduce the calibration target (gq_ls_static_torque_window) */
    gq_ls_static_cfg st;
    /* dynamic_reachable_supports: the support readings of the reachable set's
    ** model class, the model's (always first: the analysis' own) then
    ** ISOTROPIC ones with their anisotropy fraction; default the model alone */
    int n_reach_supports;
    gq_ls_supports reach_supports[GQ_LS_DYN_MAX_READINGS];
    /* dynamic_reachable_supports_fit: which ends of the admissible support
    ** families `gearqual fit-supports` writes as the further readings, in
    ** order: member mask (GQ_LS_ANISO_BIT; 0 = every member) and side (-1:
    ** min, toward isotropic; +1: max); default anisotropy:min, anisotropy:max */
    int n_fit;
    unsigned fit_members[GQ_LS_DYN_MAX_READINGS - 1];
    int fit_dir[GQ_LS_DYN_MAX_READINGS - 1];
} gq_ls_dynamic_cfg;
/* The search of `gearqual fit-supports`: A in hundredths from 1 outward in
** steps of 0.10 to 0 or to 2 (twice the model's anisotropy), then bisection. */
#define GQ_LS_SUPFIT_STEP_PCT 10
#define GQ_LS_SUPFIT_MAX_PCT 200

enum { GQ_LS_SOLVER_FLOQUET = 0, GQ_LS_SOLVER_ARKODE = 1 };

enum { GQ_FRAME_OWN_CARRIER = 0, GQ_FRAME_HOUSING = 1 };
#define GQ_FRAME_CARRIER_OF(k) (2 + (k))

/* Rates as exact fractions of the input rotation (cycles per input revolution)
** and the periods they imply (src/analyses/loadshare_dynamic.c). */
typedef struct gq_frac { long long num, den; } gq_frac;

/* Stage j's lateral-support matrix in the carrier frame at frame angle phi
** (rad) for a support diag(kx, ky) in its own axes: out = {k_xx, k_xy, k_yy},
** K = kbar I + dk [cos 2phi, sin 2phi; sin 2phi, -cos 2phi]. */
void gq_ls_support_rotated(double kx, double ky, double phi_rad, double out[3]);

/* Force (carrier-frame components, N) of a support diag(kx, ky), dashpots
** diag(cx, cy), in a frame turning at rate_rad_s relative to the carrier
** frame (frame angle rate t), on a member at q (m) moving at v (m/s):
** f = -K(t) q - C(t) (v - rate J q). The dynamic analysis' right-hand side. */
void gq_ls_support_force(double kx, double ky, double cx, double cy, double rate_rad_s, double t_s,
                         const double q_m[2], const double v_m_per_s[2], double f_N[2]);

/* Key suffix of a reading of dynamic_reachable_supports in the per-reading
** result keys (<q>_reachable_by_<suffix>): "model", "isotropic", "anisoNN"
** (NN the percent of the x/y half-difference kept). */
void gq_ls_dyn_reading_key(const gq_ls_supports *sup, char *buf, size_t n);

/* Time series and coefficients of one dynamic run. */
typedef struct gq_ls_dynamic_out {
    int n_mesh, n_stages;
    long nt;                    /* output samples */
    double *t_s;                /* nt */
    double *F_N;                /* nt x n_mesh row-major: dynamic mesh force (eq. 32-33) */
    double t0_s, dt_s;          /* first recorded time, output step */
    double mesh_period_s[GQ_MAX_STAGES];
    int ncycle[GQ_MAX_STAGES];  /* full mesh cycles recorded per stage */
    double *b[GQ_MAX_STAGES][2];  /* [stage][sun/ring]: ncycle x N, b_i per cycle (eq. 34-35) */
    double pi[GQ_MAX_STAGES][2][GQ_MAX_PLANETS]; /* Pi per planet (eq. 36-37) */
    double pi_max[GQ_MAX_STAGES];
    long n_rhs, n_steps;
    double decay_time_s;        /* slowest decay time 1 / min(-Re lambda) of the mean system */
    double window_s;            /* recorded window, s */
    double system_period_s;     /* common period of errors, meshes and rotating supports (0: none found) */
    int window_exact;           /* 1: the window is that common period */
    double hunting_period_s[GQ_MAX_STAGES]; /* error repeat period of each stage, s */
    double repeat_rel;          /* max |b_i(c + T) - b_i(c)| over the cycles of a span past the window
                                ** (the load-sharing envelope, eq. 34-35; NAN: not run) */
    int n_shots;                /* windows integrated (shooting), 1 otherwise */
    double repeat_shot[8];      /* repeat_rel after each window (shooting) */
    int nconv[GQ_MAX_STAGES];   /* rows of conv */
    double *conv[GQ_MAX_STAGES];/* running maximum of Pi: nconv x (1 + 2N): t - t0, sun 1..N, ring 1..N */
    int floquet;                /* 1: the Floquet solver ran (t0 = 0: no transient) */
    double lam_max_h;           /* Floquet: |lambda|_max of the mean system times the step */
    double parametric_period_s; /* period of the coefficients (meshes, anisotropic turning supports) */
    void *basis;                /* Floquet: the superposition basis at the step, at twice it, then
                                ** one at the step per further reading of reach_supports (private) */
    int n_bases;                /* entries of basis */
} gq_ls_dynamic_out;

/* Integrate M q'' + (C + G) q' + (K_b(load sharing) + K_g(t) + K_w) q = F +
** sum_n b_n (k_n(t) Delta_n + c_n Delta_n') from the static equilibrium at t = 0
** (Dormand-Prince 5(4), gq_ode) and evaluate eq. 32-37. Errors: GQ_EINPUT (mesh
** frequency unknown, zero torque or speed), GQ_ESOLVER, GQ_ENOMEM. */
int gq_ls_dynamic_run(const gq_case *c, const gq_model *m, const gq_ls_dynamic_cfg *cfg,
                      gq_ls_dynamic_out *out, gq_error *err);
/* The reachable sets of every dynamic coefficient from a Floquet run's bases
** (o from gq_ls_dynamic_run with cfg), into res: what the analysis publishes
** as Q_reachable*, for timing it apart from the bases (bench). */
struct gq_results;
int gq_ls_dynamic_reach(const gq_case *c, const gq_model *m, const gq_ls_dynamic_cfg *cfg,
                        const gq_ls_dynamic_out *o, struct gq_results *res, gq_error *err);
void gq_ls_dynamic_out_clear(gq_ls_dynamic_out *o);  /* frees the arrays */

/* Parse [errors.J] and the dynamic keys of [loadshare] (docs/case-format.md). */
int gq_ls_dynamic_cfg_parse(gq_ini *ini, const gq_case *c, gq_ls_dynamic_cfg *cfg, gq_error *err);

/* ------------------------------------------------------------ Monte Carlo */

typedef struct gq_mc_cfg {
    gq_ls_static_cfg st;        /* supports and sweep settings of the static analysis */
    long samples;
    unsigned long long seed;
    int distribution;           /* 0 uniform within the tolerance, 1 normal (tolerance = 3 sigma) */
    double tol_e_s_m[GQ_MAX_STAGES], tol_e_p_m[GQ_MAX_STAGES], tol_e_r_m[GQ_MAX_STAGES];
    double tol_e_c_m[GQ_MAX_STAGES], tol_pin_m[GQ_MAX_STAGES];
    int bins;
    int threads;                /* 0: OpenMP default */
} gq_mc_cfg;

/* Draw sample `index` of the error set from the tolerances (per-sample
** splitmix64 stream: the draw depends on seed and index only). */
void gq_mc_draw(const gq_mc_cfg *cfg, const gq_case *c, unsigned long long index,
                gq_errors *e);

/* Run the samples (OpenMP): coef[sample * n_stages + j] = worst-phase static
** coefficient of stage j (gq_ls_static_bound). coef has samples * n_stages
** entries. Deterministic for a seed whatever the thread count. */
int gq_mc_run(const gq_case *c, const gq_model *m, const gq_mc_cfg *cfg, double *coef,
              gq_error *err);

/* Parse [montecarlo] (and the static keys it shares, gq_ls_static_cfg_parse). */
int gq_mc_cfg_parse(gq_ini *ini, const gq_case *c, gq_mc_cfg *cfg, gq_error *err);

/* Statistics of stage j over n samples of coef (layout of gq_mc_run). The
** 95th percentile is the nearest-rank one. GQ_ENOMEM on failure. */
typedef struct gq_mc_summary {
    double mean, std, min, max, p95;
} gq_mc_summary;
int gq_mc_stats(const double *coef, long n, int ns, int j, gq_mc_summary *out);

/* The three analyses (src/analyses/loadshare_static.c, loadshare_dynamic.c,
** montecarlo.c). */
struct gq_analysis;
extern const struct gq_analysis gq_analysis_loadshare_static;
extern const struct gq_analysis gq_analysis_loadshare_dynamic;
extern const struct gq_analysis gq_analysis_montecarlo;

#endif
