/*
** fixtures.h -- what several test suites build the same way: a consistent
** planetary stage (module 2 mm, z = 18 / 27 / 72, 20 deg, Lin & Parker
** order of masses and stiffnesses), a whole file read into memory, an INI file read, and a
** package run of a case that must succeed. tests/unit/fixtures.c; linked
** into the test runner beside the suites (it is not a suite itself).
*/
#ifndef GQ_TEST_FIXTURES_H
#define GQ_TEST_FIXTURES_H

#include <stddef.h>

#include "gq_case.h"
#include "gq_ini.h"
#include "gq_pipeline.h"

/* The stage: r_c cos(alpha) = r_bs + r_bp = r_br - r_bp; isotropic
** supports (1e8 N/m), k_ru = k_cu = 1e9, k_su = 2e8 (removed by the
** load-sharing model), constant mesh stiffness (sun 5e8, ring 6e8 N/m).
** Hunting period: sun 1, planets 3 carrier revolutions. */
void gqt_stage_18_27_72(gq_stage_case *s);

/* The whole file, NUL-terminated (*n its length when n is not NULL); NULL
** when it cannot be read. Free with free(). */
char *gqt_slurp(const char *path, long *n);
/* As gqt_slurp, but the test fails when the file cannot be read. */
char *gqt_slurp_must(const char *path, size_t *n);

/* gq_ini_read of path; the test fails with the error when it does not return GQ_OK. */
gq_ini *gqt_read_ini(const char *path);

/* gq_pipeline_run of case_dir into out_dir (templates/, --only only when
** not NULL); fails the test with the error when the run does not return
** GQ_OK (a FAIL verdict is GQ_OK). */
void gqt_run_package(const char *case_dir, const char *out_dir, const char *only,
                     const char *command_line, gq_pipeline_summary *s);

#endif
