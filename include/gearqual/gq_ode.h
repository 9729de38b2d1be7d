/*
** gq_ode.h -- explicit adaptive Runge-Kutta integration with SUNDIALS ARKODE
** ERKStep and the Dormand-Prince 5(4) table (MATLAB ode45's method).
** Plan once (gq_ode_alloc), execute many (gq_ode_reset + gq_ode_advance).
**
** CONTRACT shared by the sweep (transport) and dynamic load-sharing analyses;
** implemented in src/solvers/ode.c.
**
**     gq_ode *o = gq_ode_alloc(n, rhs, user, 1e-6, 1e-12, &err);
**     gq_ode_reset(o, 0.0, y0, &err);
**     for (k...) gq_ode_advance(o, t_k, y, &err);
**     gq_ode_free(o);
*/
#ifndef GQ_ODE_H
#define GQ_ODE_H

#include "gq_core.h"

/* Right-hand side y' = f(t, y). Returns 0 ok, > 0 recoverable (the step is
** retried smaller), < 0 fatal (SUNDIALS' contract). */
typedef int (*gq_ode_rhs)(double t, const double *y, double *ydot, void *user);

typedef struct gq_ode gq_ode;

/* n states, relative and absolute tolerance. NULL with err filled on failure. */
gq_ode *gq_ode_alloc(int n, gq_ode_rhs f, void *user, double rtol, double atol,
                     gq_error *err);
void gq_ode_free(gq_ode *o);
/* Optional limits; 0 means none. */
int gq_ode_set_max_step(gq_ode *o, double hmax_s, gq_error *err);
int gq_ode_set_max_num_steps(gq_ode *o, long n, gq_error *err);
/* Never step past tstop_s (the right-hand side is not evaluated beyond it);
** ARKODE forgets the stop time once it is reached. For inputs that end or
** jump at a known time. */
int gq_ode_set_stop_time(gq_ode *o, double tstop_s, gq_error *err);
/* (Re)start at t0 with state y0 (copied). */
int gq_ode_reset(gq_ode *o, double t0_s, const double *y0, gq_error *err);
/* Integrate to tout (interpolated output); y receives the state at tout.
** GQ_ESOLVER when ARKODE fails (message names ARKODE's flag and the time). */
int gq_ode_advance(gq_ode *o, double tout_s, double *y, gq_error *err);
/* The right-hand side itself returns 1 (recoverable) when a derivative is
** not finite, so the object does not scan ydot after every call (it does by
** default: a NaN would otherwise pass ARKODE's error test). */
void gq_ode_rhs_checks_finite(gq_ode *o);
/* For a right-hand side that evaluates its inputs ahead for the stages of a
** step: the step ARKODE is taking (valid inside the right-hand side), and
** the stage abscissae c_i of the method (stage i at t_n + c_i h, computed by
** ARKODE as t_n + c_i * h): up to max of them into c, the number of stages
** returned (0 on failure). */
double gq_ode_current_step(const gq_ode *o);
int gq_ode_stage_times(const gq_ode *o, double *c, int max);
/* Counters since alloc. */
long gq_ode_num_rhs(const gq_ode *o);
long gq_ode_num_steps(const gq_ode *o);
/* Steps rejected by the error test (each cost its stages' RHS evaluations). */
long gq_ode_num_err_fails(const gq_ode *o);

#endif
