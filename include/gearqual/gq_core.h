/*
** gq_core.h -- status codes, the error record and small helpers shared by
** every module of gearqual.
**
** Usage:
**     gq_error err; gq_error_clear(&err);
**     if (gq_model_build(c, &m, &err) != GQ_OK) { ... err.msg, err.file, err.line, err.key ... }
**
** Rules: the numerical core never prints or exits. A function that fails
** returns a nonzero gq_status and fills the caller's gq_error (which may be
** NULL: then the detail is dropped but the status still returned). Only
** src/cli decides what the user sees.
*/
#ifndef GQ_CORE_H
#define GQ_CORE_H

#include <stddef.h>

#define GQ_VERSION "0.1.0"

/* Status codes. The CLI maps GQ_EINPUT to exit 2. */
typedef enum gq_status {
    GQ_OK = 0,
    GQ_EINPUT = 1,    /* bad input: malformed file, missing key, unphysical value */
    GQ_ENOMEM = 2,    /* allocation failed */
    GQ_ENUMERIC = 3,  /* singular / indefinite system, NaN in a result */
    GQ_ESOLVER = 4,   /* an integrator or iterative solver did not converge */
    GQ_EIO = 5,       /* a file could not be read or written */
    GQ_EINTERNAL = 6  /* a broken invariant: a bug */
} gq_status;

/* The error record. file/line/key name the input that caused the error when
** there is one (line 0 and empty key otherwise). */
typedef struct gq_error {
    int code;          /* a gq_status */
    char file[512];    /* input file, "" if none */
    int line;          /* 1-based line in file, 0 if none */
    char key[128];     /* "section.key", "" if none */
    char msg[1024];    /* one line, no trailing newline */
} gq_error;

/* Reset an error record to GQ_OK. Accepts NULL. */
void gq_error_clear(gq_error *err);

/* Fill err (if not NULL) and return code. file and key may be NULL.
** printf-style message. */
int gq_error_set(gq_error *err, int code, const char *file, int line,
                 const char *key, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 6, 7)))
#endif
    ;

/* Name of a status code ("input error", ...). Never NULL. */
const char *gq_status_name(int code);

/* Format err as "file:line: key: message" (parts omitted when empty) into
** buf of size n. Returns buf. */
char *gq_error_format(const gq_error *err, char *buf, size_t n);

/* Allocation helpers: zero-initialised, NULL on failure or n == 0. */
void *gq_calloc(size_t n, size_t size);

/* snprintf into buf[n] that truncates silently (labels, captions, paths
** that may be cut); buf is always terminated when n > 0. */
void gq_sfmt(char *buf, size_t n, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Monotonic wall clock, seconds (for stage timings and the bench). */
double gq_wall_s(void);

/* 1 when x is finite (not NaN, not inf). */
int gq_isfinite(double x);

#define GQ_PI 3.14159265358979323846
#define GQ_G0 9.80665 /* standard gravity, m/s^2 */

#endif
