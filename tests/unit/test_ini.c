/*
** test_ini.c -- unit tests of gq_ini: the store, every getter, every unit
** suffix and its conversion factor, the range flags, duplicates, two
** spellings, lists, the unused-key check, and gq_ini_read on files written to
** a temporary folder (syntax errors with their line, binary, empty, missing,
** huge lines and files, too many entries).
**
** Expected conversion factors are the definitions of the units (1 mm = 1e-3 m,
** 1 deg = pi/180 rad, 1 rpm = 2 pi/60 rad/s, 1 g = 9.80665 m/s^2, ...).
*/
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gq_ini.h"

#define REL 1e-15 /* conversion factors are single products: exact to rounding */

static gq_ini *mk(void)
{
    gq_ini *ini = gq_ini_alloc("mem.ini");
    ck_assert_ptr_nonnull(ini);
    return ini;
}

static void add(gq_ini *ini, const char *sec, const char *key, const char *val, int line)
{
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_ini_add(ini, sec, key, val, line, &err), GQ_OK);
}

/* ----------------------------------------------------------- the store */

START_TEST(t_add_find)
{
    gq_ini *ini = mk();
    gq_error err;
    ck_assert_int_eq(gq_ini_add_section(ini, "a", 1, &err), GQ_OK);
    add(ini, "a", "k", "  12 ; comment", 2);
    add(ini, "a", "s", "x # y", 3);
    add(ini, "a", "t", "a;b", 4);     /* ';' not after white space: kept */
    const gq_ini_entry *e = gq_ini_find(ini, "a", "k");
    ck_assert_ptr_nonnull(e);
    ck_assert_str_eq(e->value, "12");
    ck_assert_int_eq(e->line, 2);
    ck_assert_int_eq(e->used, 0);
    ck_assert_str_eq(gq_ini_find(ini, "a", "s")->value, "x");
    ck_assert_str_eq(gq_ini_find(ini, "a", "t")->value, "a;b");
    ck_assert_ptr_null(gq_ini_find(ini, "a", "K"));   /* case-sensitive */
    ck_assert_ptr_null(gq_ini_find(ini, "b", "k"));
    ck_assert_int_eq(gq_ini_has_section(ini, "a"), 1);
    ck_assert_int_eq(gq_ini_has_section(ini, "A"), 0);
    ck_assert_int_eq(ini->nsec, 1);
    ck_assert_int_eq(ini->sec[0].line, 1);
    gq_ini_free(ini);
    gq_ini_free(NULL);
}
END_TEST

START_TEST(t_duplicate)
{
    gq_ini *ini = mk();
    gq_error err;
    add(ini, "stage.1", "m_s", "1", 7);
    ck_assert_int_eq(gq_ini_add(ini, "stage.1", "m_s", "2", 19, &err), GQ_EINPUT);
    ck_assert_int_eq(err.line, 19);
    ck_assert_str_eq(err.key, "stage.1.m_s");
    ck_assert_ptr_nonnull(strstr(err.msg, "lines 7 and 19"));
    ck_assert_str_eq(err.file, "mem.ini");
    /* same key in another section is fine */
    add(ini, "stage.2", "m_s", "2", 30);
    gq_ini_free(ini);
}
END_TEST

START_TEST(t_many_entries_fast)
{
    /* 100000 entries load in O(n) and the 100001st is refused */
    gq_ini *ini = mk();
    gq_error err;
    char key[32];
    for (int i = 0; i < 100000; i++) {
        snprintf(key, sizeof key, "k%d", i);
        ck_assert_int_eq(gq_ini_add(ini, "s", key, "1", i + 2, &err), GQ_OK);
    }
    ck_assert_int_eq(gq_ini_add(ini, "s", "one_more", "1", 100002, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "more than 100000 entries"));
    ck_assert_ptr_nonnull(gq_ini_find(ini, "s", "k99999"));
    gq_ini_free(ini);
}
END_TEST

/* ------------------------------------------------------------- units */

static const struct {
    gq_dim dim;
    const char *key;   /* as written */
    const char *val;
    double si;         /* expected SI value */
} UNITS[] = {
    { GQ_DIM_NONE, "q", "0.25", 0.25 },
    { GQ_DIM_LENGTH, "q", "2", 2.0 },
    { GQ_DIM_LENGTH, "q_m", "2", 2.0 },
    { GQ_DIM_LENGTH, "q_mm", "77.4", 77.4e-3 },
    { GQ_DIM_LENGTH, "q_um", "10", 10e-6 },
    { GQ_DIM_ANGLE, "q", "0.5", 0.5 },
    { GQ_DIM_ANGLE, "q_rad", "0.5", 0.5 },
    { GQ_DIM_ANGLE, "q_deg", "24.6", 24.6 * 3.14159265358979323846 / 180.0 },
    { GQ_DIM_SPEED, "q", "3", 3.0 },
    { GQ_DIM_SPEED, "q_rad_s", "3", 3.0 },
    { GQ_DIM_SPEED, "q_rpm", "7680", 7680.0 * 2.0 * 3.14159265358979323846 / 60.0 },
    { GQ_DIM_MASS, "q", "0.4", 0.4 },
    { GQ_DIM_MASS, "q_kg", "0.4", 0.4 },
    { GQ_DIM_STIFFNESS, "q", "5e8", 5e8 },
    { GQ_DIM_STIFFNESS, "q_N_per_m", "5e8", 5e8 },
    { GQ_DIM_FREQ, "q", "50", 50.0 },
    { GQ_DIM_FREQ, "q_hz", "50", 50.0 },
    { GQ_DIM_FREQ, "q_Hz", "50", 50.0 },
    { GQ_DIM_TIME, "q", "1.5", 1.5 },
    { GQ_DIM_TIME, "q_s", "1.5", 1.5 },
    { GQ_DIM_TORQUE, "q", "-20", -20.0 },
    { GQ_DIM_TORQUE, "q_Nm", "20", 20.0 },
    { GQ_DIM_PRESSURE, "q", "2.06e11", 2.06e11 },
    { GQ_DIM_PRESSURE, "q_Pa", "1", 1.0 },
    { GQ_DIM_PRESSURE, "q_MPa", "250", 250e6 },
    { GQ_DIM_PRESSURE, "q_GPa", "206", 206e9 },
    { GQ_DIM_ACCEL, "q", "9", 9.0 },
    { GQ_DIM_ACCEL, "q_m_s2", "9", 9.0 },
    { GQ_DIM_ACCEL, "q_g", "21", 21.0 * 9.80665 },
};

START_TEST(t_unit_each)
{
    gq_ini *ini = mk();
    gq_error err;
    add(ini, "u", UNITS[_i].key, UNITS[_i].val, 3);
    double x = -1;
    ck_assert_int_eq(gq_ini_get_real(ini, "u", "q", UNITS[_i].dim, GQ_REQUIRED, 0, &x, &err), GQ_OK);
    ck_assert_double_eq_tol(x, UNITS[_i].si, REL * fabs(UNITS[_i].si) + 1e-300);
    ck_assert_int_eq(gq_ini_find(ini, "u", UNITS[_i].key)->used, 1);
    ck_assert_int_eq(gq_ini_check_unused(ini, &err), GQ_OK);
    gq_ini_free(ini);
}
END_TEST

START_TEST(t_two_spellings)
{
    gq_ini *ini = mk();
    gq_error err;
    add(ini, "stage.1", "r_bs", "0.0387", 4);
    add(ini, "stage.1", "r_bs_mm", "38.7", 9);
    double x;
    ck_assert_int_eq(gq_ini_get_real(ini, "stage.1", "r_bs", GQ_DIM_LENGTH, GQ_REQUIRED, 0, &x, &err),
                     GQ_EINPUT);
    ck_assert_int_eq(err.line, 9);
    ck_assert_str_eq(err.key, "stage.1.r_bs_mm");
    ck_assert_ptr_nonnull(strstr(err.msg, "two spellings"));
    ck_assert_ptr_nonnull(strstr(err.msg, "line 4"));
    gq_ini_free(ini);
}
END_TEST

START_TEST(t_wrong_dim_suffix)
{
    gq_ini *ini = mk();
    gq_error err;
    gq_ini_add_section(ini, "stage.1", 1, &err);
    add(ini, "stage.1", "m_s_mm", "0.4", 5);
    double x;
    ck_assert_int_eq(gq_ini_get_real(ini, "stage.1", "m_s", GQ_DIM_MASS, GQ_REQUIRED, 0, &x, &err),
                     GQ_EINPUT);
    ck_assert_int_eq(err.line, 5);
    ck_assert_str_eq(err.key, "stage.1.m_s_mm");
    ck_assert_ptr_nonnull(strstr(err.msg, "not a unit of mass"));
    ck_assert_ptr_nonnull(strstr(err.msg, "m_s_kg"));
    /* a suffix on a dimensionless key */
    add(ini, "stage.1", "nu_deg", "0.3", 6);
    ck_assert_int_eq(gq_ini_get_real(ini, "stage.1", "nu", GQ_DIM_NONE, 0, 0.3, &x, &err), GQ_EINPUT);
    ck_assert_int_eq(err.line, 6);
    gq_ini_free(ini);
}
END_TEST

START_TEST(t_missing_required)
{
    gq_ini *ini = mk();
    gq_error err;
    gq_ini_add_section(ini, "stage.1", 11, &err);
    double x = 7;
    ck_assert_int_eq(gq_ini_get_real(ini, "stage.1", "m_s", GQ_DIM_MASS, GQ_REQUIRED, 0, &x, &err),
                     GQ_EINPUT);
    ck_assert_int_eq(err.line, 11); /* the section header */
    ck_assert_str_eq(err.key, "stage.1.m_s");
    ck_assert_ptr_nonnull(strstr(err.msg, "missing required key"));
    /* absent and optional: the default */
    ck_assert_int_eq(gq_ini_get_real(ini, "stage.1", "m_s", GQ_DIM_MASS, 0, 2.5, &x, &err), GQ_OK);
    ck_assert_double_eq(x, 2.5);
    /* absent section */
    ck_assert_int_eq(gq_ini_get_real(ini, "nosuch", "m", GQ_DIM_MASS, GQ_REQUIRED, 0, &x, &err), GQ_EINPUT);
    ck_assert_int_eq(err.line, 0);
    ck_assert_ptr_nonnull(strstr(err.msg, "[nosuch] is absent"));
    gq_ini_free(ini);
}
END_TEST

static const struct {
    const char *val;
    int flags;
    int ok;
    const char *frag;
} NUMS[] = {
    { "1", GQ_POS, 1, NULL },
    { "0", GQ_POS, 0, "must be > 0 (got 0)" },
    { "-1", GQ_POS, 0, "mass must be > 0 (got -1)" },
    { "0", GQ_NONNEG, 1, NULL },
    { "-1e-9", GQ_NONNEG, 0, "must be >= 0" },
    { "1", GQ_FRACTION, 1, NULL },
    { "0", GQ_FRACTION, 1, NULL },
    { "1.2", GQ_FRACTION, 0, "must be in [0, 1] (got 1.2)" },
    { "nan", 0, 0, "not a finite number" },
    { "NaN", 0, 0, "not a finite number" },
    { "-inf", 0, 0, "not a finite number" },
    { "Infinity", 0, 0, "not a finite number" },
    { "1e999", 0, 0, "out of range" },
    { "", 0, 0, "empty value" },
    { "abc", 0, 0, "not a number" },
    { "1.5kg", 0, 0, "not a number" },
    { "1.5 2", 0, 0, "not a number" },
    { "0x10", 0, 0, "not a number" },
    { "1e", 0, 0, "not a number" },
    { ".", 0, 0, "not a number" },
    { "+.5", 0, 1, NULL },
    { "-2.5E-3", 0, 1, NULL },
};

START_TEST(t_numbers)
{
    gq_ini *ini = mk();
    gq_error err;
    gq_error_clear(&err);
    add(ini, "stage.1", "m_s", NUMS[_i].val, 12);
    double x = 0;
    int rc = gq_ini_get_real(ini, "stage.1", "m_s", GQ_DIM_MASS, GQ_REQUIRED | NUMS[_i].flags, 0, &x, &err);
    if (NUMS[_i].ok) {
        ck_assert_int_eq(rc, GQ_OK);
        ck_assert_double_eq_tol(x, strtod(NUMS[_i].val, NULL), 1e-300);
    } else {
        ck_assert_int_eq(rc, GQ_EINPUT);
        ck_assert_int_eq(err.line, 12);
        ck_assert_str_eq(err.key, "stage.1.m_s");
        ck_assert_msg(strstr(err.msg, NUMS[_i].frag), "'%s': got '%s'", NUMS[_i].val, err.msg);
    }
    gq_ini_free(ini);
}
END_TEST

START_TEST(t_error_format)
{
    gq_ini *ini = gq_ini_alloc("reference/x/model.ini");
    gq_error err;
    add(ini, "stage.1", "m_s", "-1", 12);
    double x;
    gq_ini_get_real(ini, "stage.1", "m_s", GQ_DIM_MASS, GQ_REQUIRED | GQ_POS, 0, &x, &err);
    char buf[2048];
    ck_assert_str_eq(gq_error_format(&err, buf, sizeof buf),
                     "reference/x/model.ini:12: stage.1.m_s: mass must be > 0 (got -1)");
    gq_ini_free(ini);
}
END_TEST

/* -------------------------------------------------------------- lists */

START_TEST(t_reals)
{
    gq_ini *ini = mk();
    gq_error err;
    add(ini, "s", "a_deg", "0, 120,240", 2);
    add(ini, "s", "b", "1 2\t3", 3);
    add(ini, "s", "c", "1,,2", 4);
    add(ini, "s", "d", "1, 2, 3, 4", 5);
    add(ini, "s", "e", "1, -2", 6);
    add(ini, "s", "f", "1, x", 7);
    add(ini, "s", "g", "1, 2,", 8);
    add(ini, "s", "h", "", 9);
    double v[4];
    int n = -1;
    ck_assert_int_eq(gq_ini_get_reals(ini, "s", "a", GQ_DIM_ANGLE, GQ_REQUIRED, 4, v, &n, &err), GQ_OK);
    ck_assert_int_eq(n, 3);
    ck_assert_double_eq_tol(v[1], 120.0 * GQ_PI / 180.0, 1e-15);
    ck_assert_double_eq_tol(v[2], 240.0 * GQ_PI / 180.0, 1e-15);
    ck_assert_int_eq(gq_ini_get_reals(ini, "s", "b", GQ_DIM_NONE, 0, 4, v, &n, &err), GQ_OK);
    ck_assert_int_eq(n, 3);
    ck_assert_double_eq(v[2], 3.0);
    ck_assert_int_eq(gq_ini_get_reals(ini, "s", "c", GQ_DIM_NONE, 0, 4, v, &n, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "empty element 2"));
    ck_assert_int_eq(err.line, 4);
    ck_assert_int_eq(gq_ini_get_reals(ini, "s", "d", GQ_DIM_NONE, 0, 3, v, &n, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "at most 3"));
    ck_assert_int_eq(gq_ini_get_reals(ini, "s", "e", GQ_DIM_STIFFNESS, GQ_POS, 4, v, &n, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "stiffness must be > 0 (got -2)"));
    ck_assert_int_eq(gq_ini_get_reals(ini, "s", "f", GQ_DIM_NONE, 0, 4, v, &n, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "element 2"));
    ck_assert_int_eq(gq_ini_get_reals(ini, "s", "g", GQ_DIM_NONE, 0, 4, v, &n, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "ends with a comma"));
    ck_assert_int_eq(gq_ini_get_reals(ini, "s", "h", GQ_DIM_NONE, 0, 4, v, &n, &err), GQ_EINPUT);
    /* absent, optional */
    n = 9;
    ck_assert_int_eq(gq_ini_get_reals(ini, "s", "zz", GQ_DIM_NONE, 0, 4, v, &n, &err), GQ_OK);
    ck_assert_int_eq(n, 0);
    ck_assert_int_eq(gq_ini_get_reals(ini, "s", "zz", GQ_DIM_NONE, GQ_REQUIRED, 4, v, &n, &err), GQ_EINPUT);
    gq_ini_free(ini);
}
END_TEST

/* ------------------------------------------------- int, str, choice */

START_TEST(t_int)
{
    gq_ini *ini = mk();
    gq_error err;
    add(ini, "s", "a", "3", 2);
    add(ini, "s", "b", "13", 3);
    add(ini, "s", "c", "3.0", 4);
    add(ini, "s", "d", "99999999999999999999", 5);
    add(ini, "s", "e", "-0", 6);
    int v = -1;
    ck_assert_int_eq(gq_ini_get_int(ini, "s", "a", GQ_REQUIRED, 1, 12, 0, &v, &err), GQ_OK);
    ck_assert_int_eq(v, 3);
    ck_assert_int_eq(gq_ini_get_int(ini, "s", "b", GQ_REQUIRED, 1, 12, 0, &v, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "[1, 12] (got 13)"));
    ck_assert_int_eq(err.line, 3);
    ck_assert_int_eq(gq_ini_get_int(ini, "s", "c", GQ_REQUIRED, 1, 12, 0, &v, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "not an integer"));
    ck_assert_int_eq(gq_ini_get_int(ini, "s", "d", GQ_REQUIRED, 1, 12, 0, &v, &err), GQ_EINPUT);
    /* docs/case-format.md: digits only -- no sign, no leading zero */
    ck_assert_int_eq(gq_ini_get_int(ini, "s", "e", GQ_REQUIRED, -5, 5, 0, &v, &err), GQ_EINPUT);
    ck_assert_int_eq(err.line, 6);
    add(ini, "s", "f", "+1", 7);
    add(ini, "s", "g", "01", 8);
    add(ini, "s", "h", "0", 9);
    ck_assert_int_eq(gq_ini_get_int(ini, "s", "f", GQ_REQUIRED, -5, 5, 0, &v, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "not an integer"));
    ck_assert_int_eq(gq_ini_get_int(ini, "s", "g", GQ_REQUIRED, -5, 5, 0, &v, &err), GQ_EINPUT);
    ck_assert_int_eq(err.line, 8);
    ck_assert_int_eq(gq_ini_get_int(ini, "s", "h", GQ_REQUIRED, -5, 5, 0, &v, &err), GQ_OK);
    ck_assert_int_eq(v, 0);
    ck_assert_int_eq(gq_ini_get_int(ini, "s", "zz", 0, 1, 12, 4, &v, &err), GQ_OK);
    ck_assert_int_eq(v, 4);
    gq_ini_free(ini);
}
END_TEST

START_TEST(t_str_choice)
{
    gq_ini *ini = mk();
    gq_error err;
    add(ini, "s", "name", "lin parker", 2);
    add(ini, "s", "empty", "", 3);
    add(ini, "s", "mesh", "Ishikawa-Mean", 4);
    add(ini, "s", "bad", "ishikawa_mean", 5);
    const char *str = NULL;
    ck_assert_int_eq(gq_ini_get_str(ini, "s", "name", GQ_REQUIRED, NULL, &str, &err), GQ_OK);
    ck_assert_str_eq(str, "lin parker");
    ck_assert_int_eq(gq_ini_get_str(ini, "s", "empty", GQ_REQUIRED, NULL, &str, &err), GQ_EINPUT);
    ck_assert_int_eq(gq_ini_get_str(ini, "s", "title", 0, "dflt", &str, &err), GQ_OK);
    ck_assert_str_eq(str, "dflt");
    static const char *const ch[] = { "constant", "ishikawa-mean", "ishikawa", NULL };
    int k = -1;
    ck_assert_int_eq(gq_ini_get_choice(ini, "s", "mesh", 0, ch, 0, &k, &err), GQ_OK);
    ck_assert_int_eq(k, 1);
    ck_assert_int_eq(gq_ini_get_choice(ini, "s", "bad", 0, ch, 0, &k, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "constant | ishikawa-mean | ishikawa"));
    ck_assert_int_eq(err.line, 5);
    ck_assert_int_eq(gq_ini_get_choice(ini, "s", "none", 0, ch, 2, &k, &err), GQ_OK);
    ck_assert_int_eq(k, 2);
    gq_ini_free(ini);
}
END_TEST

/* ------------------------------------------------------ unused check */

START_TEST(t_unused)
{
    gq_ini *ini = mk();
    gq_error err;
    gq_ini_add_section(ini, "system", 1, &err);
    add(ini, "system", "name", "x", 2);
    add(ini, "system", "stagse", "1", 3);
    gq_ini_add_section(ini, "damping", 5, &err);   /* empty but looked at */
    gq_ini_add_section(ini, "sweeep", 7, &err);
    add(ini, "sweeep", "f", "1", 8);
    const char *s;
    double x;
    gq_ini_get_str(ini, "system", "name", 0, NULL, &s, &err);
    gq_ini_get_real(ini, "damping", "modal_zeta", GQ_DIM_NONE, 0, 0.02, &x, &err);
    ck_assert_int_eq(gq_ini_check_unused(ini, &err), GQ_EINPUT);
    ck_assert_int_eq(err.line, 3);
    ck_assert_str_eq(err.key, "system.stagse");
    ck_assert_ptr_nonnull(strstr(err.msg, "unknown key"));
    gq_ini_find(ini, "system", "stagse");
    ((gq_ini_entry *)gq_ini_find(ini, "system", "stagse"))->used = 1;
    ck_assert_int_eq(gq_ini_check_unused(ini, &err), GQ_EINPUT);
    ck_assert_int_eq(err.line, 7);
    ck_assert_ptr_nonnull(strstr(err.msg, "unknown section [sweeep]"));
    gq_ini_mark_section(ini, "sweeep");
    ck_assert_int_eq(gq_ini_find(ini, "sweeep", "f")->used, 1);
    ck_assert_int_eq(gq_ini_check_unused(ini, &err), GQ_OK);
    /* a key before any section */
    add(ini, "", "stray", "1", 0);
    ck_assert_int_eq(gq_ini_check_unused(ini, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "outside any section"));
    gq_ini_free(ini);
}
END_TEST

/* --------------------------------------------------------- gq_ini_read */

static char g_path[64];

/* Write n bytes to a new temporary file; its name in g_path. */
static const char *tmpfile_with(const char *data, size_t n)
{
    snprintf(g_path, sizeof g_path, "/tmp/gq_test_ini_XXXXXX");
    int fd = mkstemp(g_path);
    ck_assert_int_ge(fd, 0);
    size_t off = 0;
    while (off < n) {
        ssize_t w = write(fd, data + off, n - off);
        ck_assert_int_gt(w, 0);
        off += (size_t)w;
    }
    close(fd);
    return g_path;
}

static const char *tmptext(const char *text) { return tmpfile_with(text, strlen(text)); }

START_TEST(t_read_ok)
{
    const char *p = tmptext("; header comment\n"
                            "# another\n"
                            "[system]\n"
                            "name = lp ; inline\n"
                            "stages=1\n"
                            "\n"
                            "[ stage.1 ]   ; comment after header\n"
                            "  m_s_kg = 0.40   # Lin & Parker table 1\n"
                            "planet_angles_deg = 0, 120, 240\r\n"
                            "[empty]\n");
    gq_ini *ini = NULL;
    gq_error err;
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_OK);
    unlink(p);
    ck_assert_int_eq(ini->n, 4);
    ck_assert_int_eq(ini->nsec, 3);
    ck_assert_str_eq(ini->sec[1].name, "stage.1");
    ck_assert_int_eq(ini->sec[1].line, 7);
    ck_assert_int_eq(ini->sec[2].line, 10);
    const gq_ini_entry *e = gq_ini_find(ini, "stage.1", "m_s_kg");
    ck_assert_ptr_nonnull(e);
    ck_assert_str_eq(e->value, "0.40");
    ck_assert_int_eq(e->line, 8);
    ck_assert_str_eq(gq_ini_find(ini, "system", "name")->value, "lp");
    ck_assert_int_eq(gq_ini_find(ini, "system", "stages")->line, 5);
    e = gq_ini_find(ini, "stage.1", "planet_angles_deg");
    ck_assert_str_eq(e->value, "0, 120, 240");
    ck_assert_int_eq(e->line, 9);
    ck_assert_str_eq(ini->path, p);
    gq_ini_free(ini);
}
END_TEST

static const struct {
    const char *text;
    int line;
    const char *frag;
} READ_BAD[] = {
    { "[system]\nname = x\nthis line has no equals sign\n", 3, "syntax error" },
    { "[system]\nname = x\n[stage.1\nm = 1\n", 3, "syntax error" },
    { "[a]\nk = 1\n[b]\nk = 2\nk = 3\n", 5, "duplicate key: given at lines 4 and 5" },
    { "[a]\nk = 1\n[a]\nj = 2\n", 3, "appears twice (lines 1 and 3)" },
    { "[a] junk\nk = 1\n", 1, "text after the section header" },
    { "[]\nk = 1\n", 1, "empty section name" },
    { "[a]\n= 1\n", 2, "empty key name" },
    { "[a]\nk = 1\n\x01\x02\x03\n", 3, "binary content" },
    { "[a]\nk = \x7f\n", 2, "binary content" },
    { "", 0, "file is empty" },
    { "; only a comment\n\n", 0, "file is empty" },
};

START_TEST(t_read_bad)
{
    const char *p = tmptext(READ_BAD[_i].text);
    gq_ini *ini = (gq_ini *)1;
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_EINPUT);
    unlink(p);
    ck_assert_ptr_null(ini);
    ck_assert_int_eq(err.line, READ_BAD[_i].line);
    ck_assert_str_eq(err.file, p);
    ck_assert_msg(strstr(err.msg, READ_BAD[_i].frag), "case %d: '%s'", _i, err.msg);
    ck_assert_ptr_null(strchr(err.msg, '\n'));
}
END_TEST

START_TEST(t_read_nul)
{
    const char data[] = "[a]\nk = 1\nj = 2\0\0\0 binary\n";
    const char *p = tmpfile_with(data, sizeof data - 1);
    gq_ini *ini = NULL;
    gq_error err;
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_EINPUT);
    unlink(p);
    ck_assert_int_eq(err.line, 3);
    ck_assert_ptr_nonnull(strstr(err.msg, "byte 0x00"));
}
END_TEST

START_TEST(t_read_missing)
{
    gq_ini *ini = NULL;
    gq_error err;
    ck_assert_int_eq(gq_ini_read("/nonexistent/dir/model.ini", &ini, &err), GQ_EIO);
    ck_assert_ptr_null(ini);
    ck_assert_str_eq(err.file, "/nonexistent/dir/model.ini");
    ck_assert_ptr_nonnull(strstr(err.msg, "cannot open"));
    ck_assert_int_eq(gq_ini_read("/tmp", &ini, &err), GQ_EIO);
    ck_assert_ptr_nonnull(strstr(err.msg, "not a regular file"));
}
END_TEST

START_TEST(t_read_long_line)
{
    size_t n = 5000;
    char *t = malloc(n + 64);
    strcpy(t, "[a]\nok = 1\nk = ");
    size_t l = strlen(t);
    memset(t + l, '1', n);
    strcpy(t + l + n, "\nz = 2\n");
    const char *p = tmptext(t);
    gq_ini *ini = NULL;
    gq_error err;
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_EINPUT);
    ck_assert_int_eq(err.line, 3);
    ck_assert_ptr_nonnull(strstr(err.msg, "longer than 4096"));
    unlink(p);
    /* a line of exactly 4096 characters is accepted, its value intact */
    l = strlen("[a]\nok = 1\nk = ");
    memset(t + l, '1', 4096 - 4);
    strcpy(t + l + 4096 - 4, "\nz = 2\n");
    p = tmptext(t);
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_OK);
    unlink(p);
    ck_assert_int_eq((int)strlen(gq_ini_find(ini, "a", "k")->value), 4092);
    ck_assert_int_eq(gq_ini_find(ini, "a", "z")->line, 4);
    gq_ini_free(ini);
    free(t);
}
END_TEST

START_TEST(t_read_huge_file)
{
    size_t n = 4u * 1024 * 1024 + 10;
    char *t = malloc(n);
    for (size_t i = 0; i < n; i++) t[i] = (i % 64 == 63) ? '\n' : ';';
    const char *p = tmpfile_with(t, n);
    gq_ini *ini = NULL;
    gq_error err;
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_EINPUT);
    unlink(p);
    ck_assert_ptr_nonnull(strstr(err.msg, "too large"));
    free(t);
}
END_TEST

START_TEST(t_read_too_many)
{
    size_t cap = 100001 * 16 + 16;
    char *t = malloc(cap);
    size_t k = (size_t)snprintf(t, cap, "[s]\n");
    for (int i = 0; i < 100001; i++) k += (size_t)snprintf(t + k, cap - k, "k%d=1\n", i);
    const char *p = tmpfile_with(t, k);
    gq_ini *ini = NULL;
    gq_error err;
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_EINPUT);
    unlink(p);
    ck_assert_int_eq(err.line, 100002);
    ck_assert_ptr_nonnull(strstr(err.msg, "more than 100000 entries"));
    free(t);
}
END_TEST

/* One fitted value written back into a model.ini text: only that line changes
** (indentation, key spelling, every other byte kept); the first match of the
** named section only; a key that merely starts like it, the same key in
** another section and a missing key are not matched. */
START_TEST(t_text_set_line)
{
    gq_error err;
    gq_error_clear(&err);
    static const char *const keys[] = {"input_torque", "input_torque_Nm", NULL};
    const char *text = "; head\n[stage.1]\ninput_torque = 9\n[system]\ninput_torque_extra = 1\n"
                       "  input_torque_Nm  = 0.5 ; old\nspeed = 2\ninput_torque = 7\n[x]\ninput_torque = 3";
    char *out = NULL;
    int found = -1;
    ck_assert_int_eq(gq_ini_text_set_line(text, "system", keys, "1.41", "fitted", &out, &found, &err), GQ_OK);
    ck_assert_int_eq(found, 1);
    ck_assert_str_eq(out, "; head\n[stage.1]\ninput_torque = 9\n[system]\ninput_torque_extra = 1\n"
                          "  input_torque_Nm = 1.41   ; fitted\nspeed = 2\ninput_torque = 7\n[x]\ninput_torque = 3");
    free(out);
    /* a last line without its newline is matched too */
    ck_assert_int_eq(gq_ini_text_set_line("[x]\ninput_torque = 3", "x", keys, "4", "c", &out, &found, &err), GQ_OK);
    ck_assert_int_eq(found, 1);
    ck_assert_str_eq(out, "[x]\ninput_torque = 4   ; c\n");
    free(out);
    /* absent: found 0, no text */
    ck_assert_int_eq(gq_ini_text_set_line(text, "systems", keys, "1", "c", &out, &found, &err), GQ_OK);
    ck_assert_int_eq(found, 0);
    ck_assert_ptr_null(out);
    static const char *const none[] = {"input_torq", NULL};
    ck_assert_int_eq(gq_ini_text_set_line(text, "system", none, "1", "c", &out, &found, &err), GQ_OK);
    ck_assert_int_eq(found, 0);
}
END_TEST

Suite *suite_ini(void)
{
    Suite *s = suite_create("ini");
    TCase *tc = tcase_create("store");
    tcase_add_test(tc, t_add_find);
    tcase_add_test(tc, t_duplicate);
    tcase_add_test(tc, t_many_entries_fast);
    suite_add_tcase(s, tc);
    tc = tcase_create("getters");
    tcase_add_loop_test(tc, t_unit_each, 0, (int)(sizeof UNITS / sizeof UNITS[0]));
    tcase_add_test(tc, t_two_spellings);
    tcase_add_test(tc, t_wrong_dim_suffix);
    tcase_add_test(tc, t_missing_required);
    tcase_add_loop_test(tc, t_numbers, 0, (int)(sizeof NUMS / sizeof NUMS[0]));
    tcase_add_test(tc, t_error_format);
    tcase_add_test(tc, t_reals);
    tcase_add_test(tc, t_int);
    tcase_add_test(tc, t_str_choice);
    tcase_add_test(tc, t_unused);
    suite_add_tcase(s, tc);
    tc = tcase_create("read");
    tcase_set_timeout(tc, 20);
    tcase_add_test(tc, t_read_ok);
    tcase_add_loop_test(tc, t_read_bad, 0, (int)(sizeof READ_BAD / sizeof READ_BAD[0]));
    tcase_add_test(tc, t_read_nul);
    tcase_add_test(tc, t_read_missing);
    tcase_add_test(tc, t_read_long_line);
    tcase_add_test(tc, t_read_huge_file);
    tcase_add_test(tc, t_read_too_many);
    tcase_add_test(tc, t_text_set_line);
    suite_add_tcase(s, tc);
    return s;
}
