/*
** ode.c -- the ARKODE wrapper of gq_ode.h: explicit adaptive Runge-Kutta
** integration with SUNDIALS ARKODE ERKStep (SUNDIALS 6.4) and the
** Dormand-Prince 5(4) table ARKODE_DORMAND_PRINCE_7_4_5, MATLAB ode45's method.
**
** Plan once, execute many: gq_ode_alloc creates the SUNDIALS context, the
** serial vector and the ERKStep memory; gq_ode_reset restarts the integrator
** at a new time and state with ERKStepReset, which keeps the counters;
** gq_ode_advance integrates to an output time (ARK_NORMAL, interpolated output).
**
** Vector kernels: the serial N_Vector of the Debian SUNDIALS 6.4 package is
** built without optimisation, and for the small states of this program its
** loops cost more than the right-hand side (measured: 46 % of an integration
** in N_VLinearCombination_Serial alone). The object therefore installs, through
** SUNDIALS' own extension point (the N_Vector ops table, inherited by every
** clone ARKODE makes), compiled versions of the hot serial kernels with the
** same definitions (linear sum/combination, scale, const, abs, inv, add const,
** product, quotient, weighted RMS norm and square sum, max norm). The
** Runge-Kutta method, step control and dense output remain ARKODE's.
**
** ARKODE's own error messages are caught by an error handler and kept in the
** object (never printed); a failed advance copies the last one into the
** gq_error. The user's right-hand side follows SUNDIALS' contract (0 ok, > 0
** recoverable, < 0 fatal) and is called with plain double arrays.
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include "gq_hot.h"
#include "gq_ode.h"

struct gq_ode {
    int n;
    gq_ode_rhs f;
    void *user;
    SUNContext ctx;
    N_Vector y;          /* state handed to ARKODE */
    void *mem;           /* ERKStep memory */
    double t_s;          /* time of the last returned state */
    double rtol, atol;   /* the error weights' tolerances (ode_ewt) */
    int rhs_checks;      /* f reports non-finite derivatives itself (gq_ode_rhs_checks_finite) */
    char last_msg[512];  /* last message of ARKODE's error handler */
};

/* ---- serial vector kernels (same definitions as nvector_serial.c) ---- */

#define VD(v) NV_DATA_S(v)
#define VN(v) NV_LENGTH_S(v)
/* the package builds at -O2, where GCC vectorises no loop of unknown trip count */
#define SIMD _Pragma("omp simd")

GQ_HOT static void k_linearsum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z)
{
    const realtype *xd = VD(x), *yd = VD(y);
    realtype *zd = VD(z);
    sunindextype n = VN(x);
    SIMD
    for (sunindextype i = 0; i < n; i++) zd[i] = a * xd[i] + b * yd[i];
}
static void k_const(realtype c, N_Vector z)
{
    realtype *zd = VD(z);
    sunindextype n = VN(z);
    SIMD
    for (sunindextype i = 0; i < n; i++) zd[i] = c;
}
static void k_prod(N_Vector x, N_Vector y, N_Vector z)
{
    const realtype *xd = VD(x), *yd = VD(y);
    realtype *zd = VD(z);
    sunindextype n = VN(x);
    SIMD
    for (sunindextype i = 0; i < n; i++) zd[i] = xd[i] * yd[i];
}
static void k_div(N_Vector x, N_Vector y, N_Vector z)
{
    const realtype *xd = VD(x), *yd = VD(y);
    realtype *zd = VD(z);
    sunindextype n = VN(x);
    SIMD
    for (sunindextype i = 0; i < n; i++) zd[i] = xd[i] / yd[i];
}
GQ_HOT static void k_scale(realtype c, N_Vector x, N_Vector z)
{
    const realtype *xd = VD(x);
    realtype *zd = VD(z);
    sunindextype n = VN(x);
    SIMD
    for (sunindextype i = 0; i < n; i++) zd[i] = c * xd[i];
}
static void k_abs(N_Vector x, N_Vector z)
{
    const realtype *xd = VD(x);
    realtype *zd = VD(z);
    sunindextype n = VN(x);
    SIMD
    for (sunindextype i = 0; i < n; i++) zd[i] = fabs(xd[i]);
}
static void k_inv(N_Vector x, N_Vector z)
{
    const realtype *xd = VD(x);
    realtype *zd = VD(z);
    sunindextype n = VN(x);
    SIMD
    for (sunindextype i = 0; i < n; i++) zd[i] = 1.0 / xd[i];
}
static void k_addconst(N_Vector x, realtype b, N_Vector z)
{
    const realtype *xd = VD(x);
    realtype *zd = VD(z);
    sunindextype n = VN(x);
    SIMD
    for (sunindextype i = 0; i < n; i++) zd[i] = xd[i] + b;
}
static realtype k_wsqrsumlocal(N_Vector x, N_Vector w)
{
    const realtype *xd = VD(x), *wd = VD(w);
    sunindextype n = VN(x);
    realtype s = 0.0;
    _Pragma("omp simd reduction(+ : s)")
    for (sunindextype i = 0; i < n; i++) {
        realtype p = xd[i] * wd[i];
        s += p * p;
    }
    return s;
}
static realtype k_wrmsnorm(N_Vector x, N_Vector w)
{
    return sqrt(k_wsqrsumlocal(x, w) / (realtype)VN(x));
}
static realtype k_maxnorm(N_Vector x)
{
    const realtype *xd = VD(x);
    sunindextype n = VN(x);
    realtype m = 0.0;
    for (sunindextype i = 0; i < n; i++) m = fabs(xd[i]) > m ? fabs(xd[i]) : m;
    return m;
}
/* z = sum_j c_j X_j, the terms in order as SUNDIALS' own (z = c_0 X_0, then
** z += c_j X_j), in one pass over z: a panel of KP vectors of 8 doubles of z
** is held in registers while every term is added. Terms with c_j == 0 are
** skipped (the Dormand-Prince table has four; adding +-0 c_j X_j would
** change nothing). z may be any X_j: a panel reads every term before it is
** stored. */
typedef double kv8 __attribute__((vector_size(64)));
#define KP 4
#define KV_TERMS(NV)                                                                                     \
    for (int j = 1; j < nv; j++) {                                                                       \
        if (c[j] == 0.0) continue;                                                                       \
        const realtype *xj = VD(X[j]) + i0;                                                              \
        const realtype cj = c[j];                                                                        \
        _Pragma("GCC unroll 8") for (int q = 0; q < NV; q++)                                             \
        {                                                                                                \
            kv8 t;                                                                                       \
            memcpy(&t, xj + 8 * q, sizeof t);                                                            \
            s[q] += cj * t;                                                                              \
        }                                                                                                \
    }
GQ_HOT static int k_linearcombination(int nv, realtype *c, N_Vector *X, N_Vector z)
{
    realtype *zd = VD(z);
    const sunindextype n = VN(z);
    if (nv < 1) return -1;
    const realtype c0 = c[0];
    sunindextype i0 = 0;
    for (; i0 + 8 * KP <= n; i0 += 8 * KP) {
        kv8 s[KP];
        const realtype *x0 = VD(X[0]) + i0;
        _Pragma("GCC unroll 8") for (int q = 0; q < KP; q++)
        {
            memcpy(&s[q], x0 + 8 * q, sizeof s[q]);
            s[q] *= c0;
        }
        KV_TERMS(KP)
        memcpy(zd + i0, s, sizeof s);
    }
    for (; i0 + 8 <= n; i0 += 8) {
        kv8 s[1];
        memcpy(&s[0], VD(X[0]) + i0, sizeof s[0]);
        s[0] *= c0;
        KV_TERMS(1)
        memcpy(zd + i0, s, sizeof s);
    }
    for (; i0 < n; i0++) {
        realtype t = c0 * VD(X[0])[i0];
        for (int j = 1; j < nv; j++)
            if (c[j] != 0.0) t += c[j] * VD(X[j])[i0];
        zd[i0] = t;
    }
    return 0;
}
GQ_HOT static int k_scaleaddmulti(int nv, realtype *a, N_Vector x, N_Vector *Y, N_Vector *Z)
{
    const realtype *xd = VD(x);
    sunindextype n = VN(x);
    for (int j = 0; j < nv; j++) {
        const realtype *yd = VD(Y[j]);
        realtype *zd = VD(Z[j]);
        const realtype aj = a[j];
        SIMD
        for (sunindextype i = 0; i < n; i++) zd[i] = aj * xd[i] + yd[i];
    }
    return 0;
}

static void install_kernels(N_Vector v)
{
    v->ops->nvlinearsum = k_linearsum;
    v->ops->nvconst = k_const;
    v->ops->nvprod = k_prod;
    v->ops->nvdiv = k_div;
    v->ops->nvscale = k_scale;
    v->ops->nvabs = k_abs;
    v->ops->nvinv = k_inv;
    v->ops->nvaddconst = k_addconst;
    v->ops->nvwrmsnorm = k_wrmsnorm;
    v->ops->nvwsqrsumlocal = k_wsqrsumlocal;
    v->ops->nvmaxnorm = k_maxnorm;
    v->ops->nvmaxnormlocal = k_maxnorm;
    v->ops->nvlinearcombination = k_linearcombination;
    v->ops->nvscaleaddmulti = k_scaleaddmulti;
}

/* ARKODE's right-hand side: unwrap the serial vectors. A non-finite
** derivative is reported to ARKODE as a recoverable failure (1): it retries
** with smaller steps and, when the NaN or inf persists, fails with
** ARK_REPTD_RHSFUNC_ERR / ARK_UNREC_RHSFUNC_ERR (GQ_ESOLVER). Without this a
** NaN passes the error test unnoticed and ERKStepEvolve never returns.
** */
/* 1 when every x[i] is finite: x * 0 is NaN exactly when x is NaN or inf.
** Eight independent sums, so the loop is not one chain of dependent adds. */
GQ_HOT static int all_finite(const double *restrict x, int n)
{
    double z[8] = { 0 };
    int i = 0;
    for (; i + 7 < n; i += 8)
#pragma omp simd
        for (int k = 0; k < 8; k++) z[k] += x[i + k] * 0.0;
    for (; i < n; i++) z[0] += x[i] * 0.0;
    return ((z[0] + z[1]) + (z[2] + z[3])) + ((z[4] + z[5]) + (z[6] + z[7])) == 0.0;
}

static int ode_rhs(realtype t, N_Vector y, N_Vector ydot, void *user_data)
{
    gq_ode *o = (gq_ode *)user_data;
    double *yd = N_VGetArrayPointer(ydot);
    int rc = o->f((double)t, N_VGetArrayPointer(y), yd, o->user);
    if (rc != 0 || o->rhs_checks) return rc;
    return all_finite(yd, o->n) ? 0 : 1;
}

/* ARKODE's error weights for scalar tolerances in one pass: w = 1 / (rtol |y| + atol),
** the same operations in the same order as ARKODE's own (arkEwtSetSS: abs,
** scale, add constant, inverse), so the same bits. ARKODE's test that the
** denominator is positive always holds here (atol > 0; a NaN passes it as
** it passes ARKODE's, and ode_rhs reports it). */
GQ_HOT static int ode_ewt(N_Vector y, N_Vector w, void *user_data)
{
    const gq_ode *o = (const gq_ode *)user_data;
    const realtype *restrict yd = VD(y);
    realtype *restrict wd = VD(w);
    const sunindextype n = VN(y);
    const realtype rtol = o->rtol, atol = o->atol;
    SIMD
    for (sunindextype i = 0; i < n; i++) wd[i] = 1.0 / (rtol * fabs(yd[i]) + atol);
    return 0;
}

/* ARKODE's error handler: keep the message, print nothing. */
static void ode_errh(int error_code, const char *module, const char *function,
                     char *msg, void *eh_data)
{
    gq_ode *o = (gq_ode *)eh_data;
    snprintf(o->last_msg, sizeof o->last_msg, "%s %s (flag %d): %s",
             module ? module : "ARKODE", function ? function : "", error_code,
             msg ? msg : "");
}

/* Name of an ARKODE return flag (ERKStepGetReturnFlagName mallocs; this does not). */
static const char *ode_flag_name(int flag)
{
    switch (flag) {
    case ARK_SUCCESS: return "ARK_SUCCESS";
    case ARK_TSTOP_RETURN: return "ARK_TSTOP_RETURN";
    case ARK_TOO_MUCH_WORK: return "ARK_TOO_MUCH_WORK";
    case ARK_TOO_MUCH_ACC: return "ARK_TOO_MUCH_ACC";
    case ARK_ERR_FAILURE: return "ARK_ERR_FAILURE";
    case ARK_RHSFUNC_FAIL: return "ARK_RHSFUNC_FAIL";
    case ARK_FIRST_RHSFUNC_ERR: return "ARK_FIRST_RHSFUNC_ERR";
    case ARK_REPTD_RHSFUNC_ERR: return "ARK_REPTD_RHSFUNC_ERR";
    case ARK_UNREC_RHSFUNC_ERR: return "ARK_UNREC_RHSFUNC_ERR";
    case ARK_MEM_FAIL: return "ARK_MEM_FAIL";
    case ARK_MEM_NULL: return "ARK_MEM_NULL";
    case ARK_ILL_INPUT: return "ARK_ILL_INPUT";
    case ARK_BAD_T: return "ARK_BAD_T";
    case ARK_TOO_CLOSE: return "ARK_TOO_CLOSE";
    case ARK_VECTOROP_ERR: return "ARK_VECTOROP_ERR";
    case ARK_INTERP_FAIL: return "ARK_INTERP_FAIL";
    default: return "ARKODE flag";
    }
}

static int ode_fail(gq_ode *o, gq_error *err, int code, const char *what, int flag)
{
    return gq_error_set(err, code, NULL, 0, NULL, "ARKODE %s failed: %s (%d)%s%s", what,
                        ode_flag_name(flag), flag,
                        o && o->last_msg[0] ? "; " : "", o ? o->last_msg : "");
}

/* Allocate and plan. n >= 1 states, rtol > 0, atol > 0. The initial state
** is zero at t = 0 until gq_ode_reset. NULL with err filled on bad arguments
** (GQ_EINPUT), ENOMEM or an ARKODE setup failure (GQ_ESOLVER). */
gq_ode *gq_ode_alloc(int n, gq_ode_rhs f, void *user, double rtol, double atol,
                     gq_error *err)
{
    if (n < 1 || !f || !(rtol > 0.0) || !(atol > 0.0)) {
        gq_error_set(err, GQ_EINPUT, NULL, 0, NULL,
                     "gq_ode_alloc: need n >= 1, a right-hand side, rtol > 0, atol > 0 "
                     "(n = %d, rtol = %g, atol = %g)", n, rtol, atol);
        return NULL;
    }
    gq_ode *o = gq_calloc(1, sizeof *o);
    if (!o) {
        gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "gq_ode_alloc: out of memory");
        return NULL;
    }
    o->n = n;
    o->f = f;
    o->user = user;
    o->rtol = rtol;
    o->atol = atol;
    if (SUNContext_Create(NULL, &o->ctx) != 0) {
        gq_error_set(err, GQ_ESOLVER, NULL, 0, NULL, "SUNContext_Create failed");
        gq_ode_free(o);
        return NULL;
    }
    o->y = N_VNew_Serial((sunindextype)n, o->ctx);
    if (!o->y) {
        gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "N_VNew_Serial(%d) failed", n);
        gq_ode_free(o);
        return NULL;
    }
    N_VConst(0.0, o->y);
    /* fused vector kernels (one loop per stage combination instead of a chain
    ** of axpys); ARKODE's internal vectors are clones of y and inherit them */
    N_VEnableFusedOps_Serial(o->y, SUNTRUE);
    install_kernels(o->y);
    o->mem = ERKStepCreate(ode_rhs, 0.0, o->y, o->ctx);
    if (!o->mem) {
        gq_error_set(err, GQ_ESOLVER, NULL, 0, NULL, "ERKStepCreate failed");
        gq_ode_free(o);
        return NULL;
    }
    int flag;
    if ((flag = ERKStepSetErrHandlerFn(o->mem, ode_errh, o)) != ARK_SUCCESS ||
        (flag = ERKStepSetUserData(o->mem, o)) != ARK_SUCCESS ||
        (flag = ERKStepSetTableNum(o->mem, ARKODE_DORMAND_PRINCE_7_4_5)) != ARK_SUCCESS ||
        (flag = ERKStepSStolerances(o->mem, rtol, atol)) != ARK_SUCCESS ||
        (flag = ERKStepWFtolerances(o->mem, ode_ewt)) != ARK_SUCCESS ||
        (flag = ERKStepSetMaxNumSteps(o->mem, -1)) != ARK_SUCCESS) {
        ode_fail(o, err, GQ_ESOLVER, "setup", flag);
        gq_ode_free(o);
        return NULL;
    }
    return o;
}

/* Free; accepts NULL. */
void gq_ode_free(gq_ode *o)
{
    if (!o) return;
    if (o->mem) ERKStepFree(&o->mem);
    if (o->y) N_VDestroy(o->y);
    if (o->ctx) SUNContext_Free(&o->ctx);
    free(o);
}

/* Largest step, s; 0 removes the limit. */
int gq_ode_set_max_step(gq_ode *o, double hmax_s, gq_error *err)
{
    if (!o || hmax_s < 0.0)
        return gq_error_set(err, GQ_EINPUT, NULL, 0, NULL, "gq_ode_set_max_step: bad argument");
    int flag = ERKStepSetMaxStep(o->mem, hmax_s);
    return flag == ARK_SUCCESS ? GQ_OK : ode_fail(o, err, GQ_ESOLVER, "SetMaxStep", flag);
}

/* Largest number of internal steps per advance; 0 (the default set by
** gq_ode_alloc) means no limit. */
int gq_ode_set_max_num_steps(gq_ode *o, long n, gq_error *err)
{
    if (!o || n < 0)
        return gq_error_set(err, GQ_EINPUT, NULL, 0, NULL, "gq_ode_set_max_num_steps: bad argument");
    int flag = ERKStepSetMaxNumSteps(o->mem, n > 0 ? n : -1);
    return flag == ARK_SUCCESS ? GQ_OK : ode_fail(o, err, GQ_ESOLVER, "SetMaxNumSteps", flag);
}

/* Do not step past tstop_s (the right-hand side is never evaluated beyond
** it) until the next reset; for inputs that end or jump there. */
int gq_ode_set_stop_time(gq_ode *o, double tstop_s, gq_error *err)
{
    if (!o) return gq_error_set(err, GQ_EINPUT, NULL, 0, NULL, "gq_ode_set_stop_time: NULL");
    int flag = ERKStepSetStopTime(o->mem, tstop_s);
    return flag == ARK_SUCCESS ? GQ_OK : ode_fail(o, err, GQ_ESOLVER, "SetStopTime", flag);
}

/* Restart at t0 with y0 (copied). Counters are kept (ERKStepReset). */
int gq_ode_reset(gq_ode *o, double t0_s, const double *y0, gq_error *err)
{
    if (!o || !y0) return gq_error_set(err, GQ_EINPUT, NULL, 0, NULL, "gq_ode_reset: NULL");
    memcpy(N_VGetArrayPointer(o->y), y0, (size_t)o->n * sizeof(double));
    o->last_msg[0] = '\0';
    int flag = ERKStepReset(o->mem, t0_s, o->y);
    if (flag != ARK_SUCCESS) return ode_fail(o, err, GQ_ESOLVER, "Reset", flag);
    o->t_s = t0_s;
    return GQ_OK;
}

/* Integrate to tout_s and copy the state there into y. ARK_TSTOP_RETURN
** (tout at the stop time) counts as success. GQ_ESOLVER on any failure, with
** ARKODE's flag name, the time reached and its message. */
int gq_ode_advance(gq_ode *o, double tout_s, double *y, gq_error *err)
{
    if (!o || !y) return gq_error_set(err, GQ_EINPUT, NULL, 0, NULL, "gq_ode_advance: NULL");
    if (tout_s == o->t_s) {
        memcpy(y, N_VGetArrayPointer(o->y), (size_t)o->n * sizeof(double));
        return GQ_OK;
    }
    realtype tret = o->t_s;
    int flag = ERKStepEvolve(o->mem, tout_s, o->y, &tret, ARK_NORMAL);
    /* SUNDIALS 6.4 keeps a stop time that an earlier advance reached exactly
    ** and returns ARK_TSTOP_RETURN there on the next call, then clears it:
    ** carry on to tout. */
    for (int again = 0; flag == ARK_TSTOP_RETURN && (double)tret != tout_s && again < 2; again++)
        flag = ERKStepEvolve(o->mem, tout_s, o->y, &tret, ARK_NORMAL);
    if (flag >= 0 && (double)tret != tout_s)
        return gq_error_set(err, GQ_ESOLVER, NULL, 0, NULL,
                            "ARKODE ERKStepEvolve stopped at t = %.9g s before the target %.9g s (%s)",
                            (double)tret, tout_s, ode_flag_name(flag));
    if (flag < 0)
        return gq_error_set(err, GQ_ESOLVER, NULL, 0, NULL,
                            "ARKODE ERKStepEvolve failed at t = %.9g s (target %.9g s): %s (%d)%s%s",
                            (double)tret, tout_s, ode_flag_name(flag), flag,
                            o->last_msg[0] ? "; " : "", o->last_msg);
    o->t_s = (double)tret;
    memcpy(y, N_VGetArrayPointer(o->y), (size_t)o->n * sizeof(double));
    return GQ_OK;
}

void gq_ode_rhs_checks_finite(gq_ode *o)
{
    if (o) o->rhs_checks = 1;
}

double gq_ode_current_step(const gq_ode *o)
{
    realtype h = 0.0;
    if (o && o->mem) ERKStepGetCurrentStep(o->mem, &h);
    return (double)h;
}

int gq_ode_stage_times(const gq_ode *o, double *c, int max)
{
    ARKodeButcherTable B = NULL;
    if (!o || !o->mem || ERKStepGetCurrentButcherTable(o->mem, &B) != ARK_SUCCESS || !B) return 0;
    for (int i = 0; i < B->stages && i < max; i++) c[i] = (double)B->c[i];
    return B->stages;
}

long gq_ode_num_rhs(const gq_ode *o)
{
    long nfe = 0;
    if (o && o->mem) ERKStepGetNumRhsEvals(o->mem, &nfe);
    return nfe;
}

long gq_ode_num_steps(const gq_ode *o)
{
    long nst = 0;
    if (o && o->mem) ERKStepGetNumSteps(o->mem, &nst);
    return nst;
}

long gq_ode_num_err_fails(const gq_ode *o)
{
    long nef = 0;
    if (o && o->mem) ERKStepGetNumErrTestFails(o->mem, &nef);
    return nef;
}
