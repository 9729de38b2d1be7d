/*
** gq_ini.h -- an INI file held in memory, with typed, unit-aware getters.
**
** Reading the file is I/O (src/io/ini_read.c, libinih); the getters are pure
** (src/core/ini.c). Every getter marks the entry it reads as used; after all
** modules have taken their keys, gq_ini_check_unused() reports the first key
** nobody asked for, so a typo is an error and never silently ignored.
**
** Usage:
**     gq_ini *ini = NULL;
**     if (gq_ini_read("reference/x/model.ini", &ini, &err)) return err.code;
**     double m_kg;
**     gq_ini_get_real(ini, "stage.1", "m_s", GQ_DIM_MASS, GQ_REQUIRED | GQ_POS, 0, &m_kg, &err);
**     ...
**     gq_ini_check_unused(ini, &err);
**     gq_ini_free(ini);
**
** Units: values are SI unless the key carries a unit suffix. For a base key
** "module" of dimension GQ_DIM_LENGTH the file may say module (m), module_m,
** module_mm or module_um; for GQ_DIM_ANGLE: x (rad), x_rad, x_deg; for
** GQ_DIM_SPEED: x (rad/s), x_rad_s, x_rpm. Two spellings of one key are an
** error. Any other suffix is an unknown key, except that a unit suffix of
** another dimension (m_s_mm for a mass), not yet read by anyone, is reported
** by the getter of the base key as a wrong unit. Full table of suffixes:
** docs/case-format.md.
*/
#ifndef GQ_INI_H
#define GQ_INI_H

#include "gq_core.h"

typedef struct gq_ini_entry {
    char *section; /* as written (case-sensitive), trimmed; "" before the first section */
    char *key;
    char *value;   /* trimmed, inline comments (" ;" or " #") removed */
    int line;      /* 1-based */
    int used;      /* set by the getters */
} gq_ini_entry;

typedef struct gq_ini_section {
    char *name;
    int line;      /* line of the [header] */
    int used;      /* set when a getter looked into the section (even for an absent key) */
} gq_ini_section;

struct gq_ini_index;         /* private hash index (src/core/ini.c) */

typedef struct gq_ini {
    char *path;              /* as given to gq_ini_read */
    int n, cap;
    gq_ini_entry *e;
    int nsec, capsec;
    gq_ini_section *sec;
    struct gq_ini_index *index; /* private: section/key lookup in O(1) */
} gq_ini;

/* Dimensions for unit suffix handling. */
typedef enum gq_dim {
    GQ_DIM_NONE = 0,   /* dimensionless or SI only, no suffix accepted */
    GQ_DIM_LENGTH,     /* m; _m _mm _um */
    GQ_DIM_ANGLE,      /* rad; _rad _deg */
    GQ_DIM_SPEED,      /* rad/s; _rad_s _rpm */
    GQ_DIM_MASS,       /* kg; _kg */
    GQ_DIM_STIFFNESS,  /* N/m; _N_per_m */
    GQ_DIM_FREQ,       /* Hz; _hz */
    GQ_DIM_TIME,       /* s; _s */
    GQ_DIM_TORQUE,     /* N m; _Nm */
    GQ_DIM_PRESSURE,   /* Pa; _Pa _GPa _MPa */
    GQ_DIM_ACCEL       /* m/s^2; _g (times 9.80665) */
} gq_dim;

/* Flags for the getters. */
enum {
    GQ_REQUIRED = 1 << 0, /* absent key is an error */
    GQ_POS      = 1 << 1, /* value > 0 */
    GQ_NONNEG   = 1 << 2, /* value >= 0 */
    GQ_FRACTION = 1 << 3  /* 0 <= value <= 1 */
};

/* Build an empty ini (for tests and programmatic cases). NULL on ENOMEM. */
gq_ini *gq_ini_alloc(const char *path);
/* Free; accepts NULL. */
void gq_ini_free(gq_ini *ini);
/* Append an entry (used by the reader and by tests). Creates the section
** record when the section is new. Returns GQ_OK, GQ_ENOMEM, or GQ_EINPUT for
** a duplicate key (error names both lines). */
int gq_ini_add(gq_ini *ini, const char *section, const char *key,
               const char *value, int line, gq_error *err);
/* Set section.key to value (replace the value, or add the entry at line 0):
** command-line overrides of case keys. */
int gq_ini_set(gq_ini *ini, const char *section, const char *key, const char *value, gq_error *err);
/* The text of an ini file with the first line "key = ..." of [section]
** (key any of the NULL-terminated spellings in keys, matched whole) replaced
** by "key = value   ; comment", the line's indentation and key spelling kept,
** into *out (malloc'd; NULL when no such line: *found = 0). What the fit
** commands use to write one fitted value back into a case's model.ini with
** every other byte of the file unchanged. GQ_OK or GQ_ENOMEM. */
int gq_ini_text_set_line(const char *text, const char *section, const char *const *keys, const char *value,
                         const char *comment, char **out, int *found, gq_error *err);
/* Add a section header record (so an empty or unknown section is seen). */
int gq_ini_add_section(gq_ini *ini, const char *section, int line, gq_error *err);

/* Read and parse a file with libinih (src/io/ini_read.c). Errors name the file
** and line: unreadable file (GQ_EIO), syntax error, binary content, duplicate
** key, line too long, more than 100000 entries (GQ_EINPUT). */
int gq_ini_read(const char *path, gq_ini **out, gq_error *err);

/* Parse len bytes of INI text in memory (need not be NUL-terminated) with the
** same checks and errors as gq_ini_read; name stands for the file in messages
** and in ini->path. For the fuzz target and tests. */
int gq_ini_parse_buffer(const char *name, const char *buf, size_t len, gq_ini **out,
                        gq_error *err);

/* 1 when the section exists (and mark nothing). */
int gq_ini_has_section(const gq_ini *ini, const char *section);
/* Find an entry, NULL if absent; does not mark it used. */
const gq_ini_entry *gq_ini_find(const gq_ini *ini, const char *section, const char *key);

/* Real number with unit conversion to SI. When the key is absent and not
** GQ_REQUIRED, *out = def and GQ_OK is returned. Errors (GQ_EINPUT, naming
** file, line, section.key): not a number, trailing junk, NaN/inf, range flag
** violated, two unit spellings, missing required key. */
int gq_ini_get_real(gq_ini *ini, const char *section, const char *key, gq_dim dim,
                    int flags, double def, double *out, gq_error *err);

/* Comma- or blank-separated list of reals. *n receives the count; more than
** maxn values is an error. Absent and not required: *n = 0. */
int gq_ini_get_reals(gq_ini *ini, const char *section, const char *key, gq_dim dim,
                     int flags, int maxn, double *out, int *n, gq_error *err);

/* Integer (decimal). Range [lo, hi] inclusive checked. */
int gq_ini_get_int(gq_ini *ini, const char *section, const char *key, int flags,
                   int lo, int hi, int def, int *out, gq_error *err);

/* String; *out points into the ini (valid until gq_ini_free). */
int gq_ini_get_str(gq_ini *ini, const char *section, const char *key, int flags,
                   const char *def, const char **out, gq_error *err);

/* One of a NULL-terminated list of words (case-insensitive); *out = index. */
int gq_ini_get_choice(gq_ini *ini, const char *section, const char *key, int flags,
                      const char *const *choices, int def, int *out, gq_error *err);

/* Mark every key of a section used (for sections a module reads itself). */
void gq_ini_mark_section(gq_ini *ini, const char *section);

/* GQ_EINPUT naming the first entry never read ("unknown key") or the first
** section none of whose keys was read ("unknown section"); GQ_OK otherwise. */
int gq_ini_check_unused(const gq_ini *ini, gq_error *err);

/* An input error found after reading (err->line == 0, err->key = "section.key"):
** fill in the file and the line of that key in ini -- the entry written with or
** without a unit suffix ("td_fs" for "random.td_fs_hz"), and name the key as
** written; else the section's line. Leaves err alone when it already has a
** line, names another file, or names no section of ini. */
void gq_ini_locate_error(const gq_ini *ini, gq_error *err);

#endif
