/*
** ini.c -- the in-memory INI store (gq_ini) and its typed, unit-aware getters.
**
** Pure: no I/O. The reader (src/io/ini_read.c) fills the store with
** gq_ini_add / gq_ini_add_section; modules take their keys with the getters,
** which convert to SI and mark what they read, and gq_ini_check_unused()
** reports whatever nobody read, so that a typo is an error.
**
** Lookups go through a private open-addressing hash (struct gq_ini_index), so
** a file of 100000 entries costs O(n), not O(n^2), to load and check.
**
** Unit spellings (the header gq_ini.h is the contract): a base key k of
** dimension d may be written as k (SI) or k_<suffix> with a suffix of d.
** Two spellings of one key are an error. A spelling k_<suffix> where the suffix
** is a unit of another dimension (m_s_mm for a mass) is reported by the getter
** of k as a wrong unit, which is more helpful than "unknown key" later.
*/
#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "gq_ini.h"

#define GQ_INI_MAX_ENTRIES 100000
#define GQ_INI_MAX_SECTIONS 100000

/* ---------------------------------------------------------------- units */

typedef struct unit_spelling {
    const char *suffix; /* "" for the bare (SI) key, else "_mm" etc. */
    double factor;      /* multiply the written value by this to get SI */
} unit_spelling;

typedef struct dim_info {
    const char *noun;   /* for messages: "mass must be > 0" */
    const char *si;     /* SI unit, for messages */
    unit_spelling u[6];
} dim_info;

static const dim_info DIMS[] = {
    [GQ_DIM_NONE]      = { "value", "-", { { "", 1.0 }, { NULL, 0 } } },
    [GQ_DIM_LENGTH]    = { "length", "m",
                           { { "", 1.0 }, { "_m", 1.0 }, { "_mm", 1e-3 }, { "_um", 1e-6 }, { NULL, 0 } } },
    [GQ_DIM_ANGLE]     = { "angle", "rad",
                           { { "", 1.0 }, { "_rad", 1.0 }, { "_deg", GQ_PI / 180.0 }, { NULL, 0 } } },
    [GQ_DIM_SPEED]     = { "speed", "rad/s",
                           { { "", 1.0 }, { "_rad_s", 1.0 }, { "_rpm", 2.0 * GQ_PI / 60.0 }, { NULL, 0 } } },
    [GQ_DIM_MASS]      = { "mass", "kg", { { "", 1.0 }, { "_kg", 1.0 }, { NULL, 0 } } },
    [GQ_DIM_STIFFNESS] = { "stiffness", "N/m", { { "", 1.0 }, { "_N_per_m", 1.0 }, { NULL, 0 } } },
    [GQ_DIM_FREQ]      = { "frequency", "Hz", { { "", 1.0 }, { "_hz", 1.0 }, { "_Hz", 1.0 }, { NULL, 0 } } },
    [GQ_DIM_TIME]      = { "time", "s", { { "", 1.0 }, { "_s", 1.0 }, { NULL, 0 } } },
    [GQ_DIM_TORQUE]    = { "torque", "N m", { { "", 1.0 }, { "_Nm", 1.0 }, { NULL, 0 } } },
    [GQ_DIM_PRESSURE]  = { "pressure", "Pa",
                           { { "", 1.0 }, { "_Pa", 1.0 }, { "_MPa", 1e6 }, { "_GPa", 1e9 }, { NULL, 0 } } },
    [GQ_DIM_ACCEL]     = { "acceleration", "m/s^2",
                           { { "", 1.0 }, { "_m_s2", 1.0 }, { "_g", GQ_G0 }, { NULL, 0 } } },
};
#define NDIMS ((int)(sizeof DIMS / sizeof DIMS[0]))

static const dim_info *dim_get(gq_dim d)
{
    int i = (int)d;
    return (i >= 0 && i < NDIMS) ? &DIMS[i] : &DIMS[0];
}

/* 1 when suffix is one of dimension d's spellings. */
static int dim_accepts(const dim_info *di, const char *suffix)
{
    for (int i = 0; di->u[i].suffix; i++)
        if (strcmp(di->u[i].suffix, suffix) == 0) return 1;
    return 0;
}

/* "m_s or m_s_kg" into buf. */
static const char *spellings(const dim_info *di, const char *key, char *buf, size_t n)
{
    size_t k = 0;
    buf[0] = 0;
    for (int i = 0; di->u[i].suffix && k < n; i++) {
        int w = snprintf(buf + k, n - k, "%s%s%s", i == 0 ? "" : (di->u[i + 1].suffix ? ", " : " or "),
                         key, di->u[i].suffix);
        if (w < 0) break;
        k += (size_t)w;
    }
    return buf;
}

/* ------------------------------------------------------------ the index */

struct gq_ini_index {
    size_t ecap;  /* power of two */
    int *eslot;   /* entry index + 1, 0 = empty */
    size_t scap;
    int *sslot;   /* section index + 1 */
};

static uint64_t hash_str(uint64_t h, const char *s)
{
    for (; *s; s++) { h ^= (unsigned char)*s; h *= 1099511628211ULL; }
    return h;
}

static uint64_t hash_pair(const char *section, const char *key)
{
    uint64_t h = hash_str(14695981039346656037ULL, section);
    h ^= 0x1f; h *= 1099511628211ULL;
    return key ? hash_str(h, key) : h;
}

static int index_grow_entries(gq_ini *ini, size_t want)
{
    struct gq_ini_index *ix = ini->index;
    if (ix->ecap >= 2 * want + 2) return GQ_OK;
    size_t cap = ix->ecap ? ix->ecap : 64;
    while (cap < 2 * want + 2) cap *= 2;
    int *slot = calloc(cap, sizeof *slot);
    if (!slot) return GQ_ENOMEM;
    for (int i = 0; i < ini->n; i++) {
        size_t h = (size_t)hash_pair(ini->e[i].section, ini->e[i].key) & (cap - 1);
        while (slot[h]) h = (h + 1) & (cap - 1);
        slot[h] = i + 1;
    }
    free(ix->eslot);
    ix->eslot = slot;
    ix->ecap = cap;
    return GQ_OK;
}

static int index_grow_sections(gq_ini *ini, size_t want)
{
    struct gq_ini_index *ix = ini->index;
    if (ix->scap >= 2 * want + 2) return GQ_OK;
    size_t cap = ix->scap ? ix->scap : 16;
    while (cap < 2 * want + 2) cap *= 2;
    int *slot = calloc(cap, sizeof *slot);
    if (!slot) return GQ_ENOMEM;
    for (int i = 0; i < ini->nsec; i++) {
        size_t h = (size_t)hash_pair(ini->sec[i].name, NULL) & (cap - 1);
        while (slot[h]) h = (h + 1) & (cap - 1);
        slot[h] = i + 1;
    }
    free(ix->sslot);
    ix->sslot = slot;
    ix->scap = cap;
    return GQ_OK;
}

static int find_entry_index(const gq_ini *ini, const char *section, const char *key)
{
    const struct gq_ini_index *ix = ini->index;
    if (!ix || !ix->ecap) return -1;
    size_t h = (size_t)hash_pair(section, key) & (ix->ecap - 1);
    while (ix->eslot[h]) {
        int i = ix->eslot[h] - 1;
        if (strcmp(ini->e[i].key, key) == 0 && strcmp(ini->e[i].section, section) == 0) return i;
        h = (h + 1) & (ix->ecap - 1);
    }
    return -1;
}

static int find_section_index(const gq_ini *ini, const char *section)
{
    const struct gq_ini_index *ix = ini->index;
    if (!ix || !ix->scap) return -1;
    size_t h = (size_t)hash_pair(section, NULL) & (ix->scap - 1);
    while (ix->sslot[h]) {
        int i = ix->sslot[h] - 1;
        if (strcmp(ini->sec[i].name, section) == 0) return i;
        h = (h + 1) & (ix->scap - 1);
    }
    return -1;
}

/* --------------------------------------------------------- the store */

static const char *ini_path(const gq_ini *ini)
{
    return (ini && ini->path) ? ini->path : "";
}

static char *dup_str(const char *s)
{
    size_t n = strlen(s);
    char *d = malloc(n + 1);
    if (d) memcpy(d, s, n + 1);
    return d;
}

/* Copy of s[0..n) without leading/trailing white space. */
static char *dup_trim(const char *s, size_t n)
{
    while (n > 0 && isspace((unsigned char)*s)) { s++; n--; }
    while (n > 0 && isspace((unsigned char)s[n - 1])) n--;
    char *d = malloc(n + 1);
    if (!d) return NULL;
    memcpy(d, s, n);
    d[n] = 0;
    return d;
}

gq_ini *gq_ini_alloc(const char *path)
{
    gq_ini *ini = calloc(1, sizeof *ini);
    if (!ini) return NULL;
    ini->index = calloc(1, sizeof *ini->index);
    ini->path = dup_str(path ? path : "");
    if (!ini->index || !ini->path) { gq_ini_free(ini); return NULL; }
    return ini;
}

void gq_ini_free(gq_ini *ini)
{
    if (!ini) return;
    for (int i = 0; i < ini->n; i++) {
        free(ini->e[i].section);
        free(ini->e[i].key);
        free(ini->e[i].value);
    }
    free(ini->e);
    for (int i = 0; i < ini->nsec; i++) free(ini->sec[i].name);
    free(ini->sec);
    if (ini->index) {
        free(ini->index->eslot);
        free(ini->index->sslot);
        free(ini->index);
    }
    free(ini->path);
    free(ini);
}

/* Index of section, created (with line) when new; -1 on error (err filled). */
static int section_get_or_add(gq_ini *ini, const char *section, int line, gq_error *err)
{
    int i = find_section_index(ini, section);
    if (i >= 0) return i;
    if (ini->nsec >= GQ_INI_MAX_SECTIONS) {
        gq_error_set(err, GQ_EINPUT, ini_path(ini), line, NULL,
                     "more than %d sections", GQ_INI_MAX_SECTIONS);
        return -1;
    }
    if (ini->nsec == ini->capsec) {
        int cap = ini->capsec ? 2 * ini->capsec : 16;
        gq_ini_section *s = realloc(ini->sec, (size_t)cap * sizeof *s);
        if (!s) { gq_error_set(err, GQ_ENOMEM, ini_path(ini), line, NULL, "out of memory"); return -1; }
        ini->sec = s;
        ini->capsec = cap;
    }
    if (index_grow_sections(ini, (size_t)ini->nsec + 1) != GQ_OK) {
        gq_error_set(err, GQ_ENOMEM, ini_path(ini), line, NULL, "out of memory");
        return -1;
    }
    char *name = dup_str(section);
    if (!name) { gq_error_set(err, GQ_ENOMEM, ini_path(ini), line, NULL, "out of memory"); return -1; }
    i = ini->nsec++;
    ini->sec[i].name = name;
    ini->sec[i].line = line;
    ini->sec[i].used = 0;
    struct gq_ini_index *ix = ini->index;
    size_t h = (size_t)hash_pair(name, NULL) & (ix->scap - 1);
    while (ix->sslot[h]) h = (h + 1) & (ix->scap - 1);
    ix->sslot[h] = i + 1;
    return i;
}

int gq_ini_add_section(gq_ini *ini, const char *section, int line, gq_error *err)
{
    if (!ini || !section)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_ini_add_section: NULL argument");
    char *name = dup_trim(section, strlen(section));
    if (!name) return gq_error_set(err, GQ_ENOMEM, ini_path(ini), line, NULL, "out of memory");
    int i = section_get_or_add(ini, name, line, err);
    free(name);
    return i < 0 ? (err ? err->code : GQ_EINPUT) : GQ_OK;
}

/* Length of v up to an inline comment: ';' or '#' preceded by white space. */
static size_t value_len(const char *v)
{
    size_t n = 0;
    int was_space = 0;
    for (; v[n]; n++) {
        if (was_space && (v[n] == ';' || v[n] == '#')) break;
        was_space = isspace((unsigned char)v[n]);
    }
    return n;
}

int gq_ini_add(gq_ini *ini, const char *section, const char *key,
               const char *value, int line, gq_error *err)
{
    if (!ini || !key)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_ini_add: NULL argument");
    if (!section) section = "";
    if (!value) value = "";
    const char *path = ini_path(ini);
    char *sec = dup_trim(section, strlen(section));
    char *k = dup_trim(key, strlen(key));
    char *v = dup_trim(value, value_len(value));
    if (!sec || !k || !v) {
        free(sec); free(k); free(v);
        return gq_error_set(err, GQ_ENOMEM, path, line, NULL, "out of memory");
    }
    int rc = GQ_OK;
    char full[128];
    snprintf(full, sizeof full, "%s%s%s", sec, sec[0] ? "." : "", k);
    if (!k[0]) {
        rc = gq_error_set(err, GQ_EINPUT, path, line, NULL, "empty key name");
        goto fail;
    }
    int prev = find_entry_index(ini, sec, k);
    if (prev >= 0) {
        rc = gq_error_set(err, GQ_EINPUT, path, line, full,
                          "duplicate key: given at lines %d and %d", ini->e[prev].line, line);
        goto fail;
    }
    if (ini->n >= GQ_INI_MAX_ENTRIES) {
        rc = gq_error_set(err, GQ_EINPUT, path, line, NULL, "more than %d entries", GQ_INI_MAX_ENTRIES);
        goto fail;
    }
    if (section_get_or_add(ini, sec, line, err) < 0) {
        rc = err ? err->code : GQ_EINPUT;
        goto fail;
    }
    if (ini->n == ini->cap) {
        int cap = ini->cap ? 2 * ini->cap : 64;
        gq_ini_entry *e = realloc(ini->e, (size_t)cap * sizeof *e);
        if (!e) { rc = gq_error_set(err, GQ_ENOMEM, path, line, NULL, "out of memory"); goto fail; }
        ini->e = e;
        ini->cap = cap;
    }
    if (index_grow_entries(ini, (size_t)ini->n + 1) != GQ_OK) {
        rc = gq_error_set(err, GQ_ENOMEM, path, line, NULL, "out of memory");
        goto fail;
    }
    int i = ini->n++;
    ini->e[i] = (gq_ini_entry){ .section = sec, .key = k, .value = v, .line = line, .used = 0 };
    struct gq_ini_index *ix = ini->index;
    size_t h = (size_t)hash_pair(sec, k) & (ix->ecap - 1);
    while (ix->eslot[h]) h = (h + 1) & (ix->ecap - 1);
    ix->eslot[h] = i + 1;
    return GQ_OK;
fail:
    free(sec); free(k); free(v);
    return rc;
}

int gq_ini_has_section(const gq_ini *ini, const char *section)
{
    if (!ini || !section) return 0;
    return find_section_index(ini, section) >= 0;
}

/* Set section.key to value: replace the value of an existing entry (its line
** is kept, for errors) or add one at line 0. For command-line overrides of a
** case key. GQ_ENOMEM, or gq_ini_add's errors. */
int gq_ini_set(gq_ini *ini, const char *section, const char *key, const char *value, gq_error *err)
{
    if (!ini || !section || !key || !value)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_ini_set: NULL argument");
    int prev = find_entry_index(ini, section, key);
    if (prev < 0) return gq_ini_add(ini, section, key, value, 0, err);
    char *v = dup_trim(value, strlen(value));
    if (!v) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    free(ini->e[prev].value);
    ini->e[prev].value = v;
    return GQ_OK;
}

const gq_ini_entry *gq_ini_find(const gq_ini *ini, const char *section, const char *key)
{
    if (!ini || !section || !key) return NULL;
    int i = find_entry_index(ini, section, key);
    return i >= 0 ? &ini->e[i] : NULL;
}

void gq_ini_mark_section(gq_ini *ini, const char *section)
{
    if (!ini || !section) return;
    int s = find_section_index(ini, section);
    if (s >= 0) ini->sec[s].used = 1;
    for (int i = 0; i < ini->n; i++)
        if (strcmp(ini->e[i].section, section) == 0) ini->e[i].used = 1;
}

/* ------------------------------------------------------ key resolution */

static void full_key(char *buf, size_t n, const char *section, const char *key)
{
    /* "section.key", cut at n - 1 bytes (gq_error.key holds 128 anyway) */
    const char *parts[3] = { section, section[0] ? "." : "", key };
    size_t k = 0;
    for (int p = 0; p < 3; p++)
        for (const char *c = parts[p]; *c && k + 1 < n; c++) buf[k++] = *c;
    if (n) buf[k] = 0;
}

/* Find the one spelling of base key `key` of dimension dim in section.
** *found = entry index or -1, *factor = its SI factor. Marks the section
** looked-at and the entry used. Errors: two spellings, a suffix of another
** dimension, a missing required key. */
static int resolve(gq_ini *ini, const char *section, const char *key, gq_dim dim,
                   int flags, int *found, double *factor, gq_error *err)
{
    const dim_info *di = dim_get(dim);
    const char *path = ini_path(ini);
    char name[160], fk[160], sp[400];
    *found = -1;
    *factor = 1.0;
    int s = find_section_index(ini, section);
    if (s >= 0) ini->sec[s].used = 1;

    for (int i = 0; di->u[i].suffix; i++) {
        snprintf(name, sizeof name, "%s%s", key, di->u[i].suffix);
        int j = find_entry_index(ini, section, name);
        if (j < 0) continue;
        if (*found >= 0) {
            const gq_ini_entry *a = &ini->e[*found], *b = &ini->e[j];
            const gq_ini_entry *first = a->line <= b->line ? a : b, *second = a->line <= b->line ? b : a;
            full_key(fk, sizeof fk, section, second->key);
            return gq_error_set(err, GQ_EINPUT, path, second->line, fk,
                                "two spellings of one key: %s (line %d) and %s (line %d); give one",
                                first->key, first->line, second->key, second->line);
        }
        *found = j;
        *factor = di->u[i].factor;
    }
    /* A unit suffix of another dimension (m_s_mm for a mass). */
    for (int d = 0; d < NDIMS; d++) {
        for (int i = 0; DIMS[d].u[i].suffix; i++) {
            const char *suf = DIMS[d].u[i].suffix;
            if (!suf[0] || dim_accepts(di, suf)) continue;
            snprintf(name, sizeof name, "%s%s", key, suf);
            int j = find_entry_index(ini, section, name);
            if (j < 0 || ini->e[j].used) continue;
            full_key(fk, sizeof fk, section, name);
            if (dim == GQ_DIM_NONE)
                return gq_error_set(err, GQ_EINPUT, path, ini->e[j].line, fk,
                                    "unit suffix '%s' not accepted: %s takes no unit suffix (write %s)",
                                    suf, key, key);
            return gq_error_set(err, GQ_EINPUT, path, ini->e[j].line, fk,
                                "unit suffix '%s' is not a unit of %s; write %s",
                                suf, di->noun, spellings(di, key, sp, sizeof sp));
        }
    }
    if (*found >= 0) {
        ini->e[*found].used = 1;
        return GQ_OK;
    }
    if (flags & GQ_REQUIRED) {
        full_key(fk, sizeof fk, section, key);
        if (s < 0)
            return gq_error_set(err, GQ_EINPUT, path, 0, fk,
                                "missing required key (section [%s] is absent)", section);
        if (dim == GQ_DIM_NONE)
            return gq_error_set(err, GQ_EINPUT, path, ini->sec[s].line, fk,
                                "missing required key in section [%s]", section);
        return gq_error_set(err, GQ_EINPUT, path, ini->sec[s].line, fk,
                            "missing required key in section [%s] (%s in %s; write %s)",
                            section, di->noun, di->si, spellings(di, key, sp, sizeof sp));
    }
    return GQ_OK;
}

/* ------------------------------------------------------------ numbers */

/* 0 ok; 1 empty; 2 not a number / trailing junk; 3 NaN or infinity; 4 overflow.
** Strict decimal grammar: [+-] digits [. digits] [e [+-] digits]. */
static int parse_real(const char *s, size_t n, double *out)
{
    char buf[128];
    while (n > 0 && isspace((unsigned char)*s)) { s++; n--; }
    while (n > 0 && isspace((unsigned char)s[n - 1])) n--;
    if (n == 0) return 1;
    if (n >= sizeof buf) return 2;
    memcpy(buf, s, n);
    buf[n] = 0;
    const char *p = buf;
    if (*p == '+' || *p == '-') p++;
    if (strncasecmp(p, "nan", 3) == 0 || strncasecmp(p, "inf", 3) == 0) return 3;
    int digits = 0;
    while (isdigit((unsigned char)*p)) { p++; digits++; }
    if (*p == '.') { p++; while (isdigit((unsigned char)*p)) { p++; digits++; } }
    if (!digits) return 2;
    if (*p == 'e' || *p == 'E') {
        p++;
        if (*p == '+' || *p == '-') p++;
        if (!isdigit((unsigned char)*p)) return 2;
        while (isdigit((unsigned char)*p)) p++;
    }
    if (*p) return 2;
    errno = 0;
    char *end = NULL;
    double x = strtod(buf, &end);
    if (!end || *end) return 2;
    if (!isfinite(x)) return 4;
    *out = x;
    return 0;
}

static int number_error(gq_error *err, const char *path, int line, const char *fk,
                        int why, const char *text, const char *what)
{
    switch (why) {
    case 1: return gq_error_set(err, GQ_EINPUT, path, line, fk, "empty value, expected %s", what);
    case 3: return gq_error_set(err, GQ_EINPUT, path, line, fk, "not a finite number (got %s)", text);
    case 4: return gq_error_set(err, GQ_EINPUT, path, line, fk, "number out of range (got %s)", text);
    default: return gq_error_set(err, GQ_EINPUT, path, line, fk, "not %s (got '%s')", what, text);
    }
}

static int check_range(gq_error *err, const char *path, int line, const char *fk,
                       const dim_info *di, int flags, double si, const char *text)
{
    if ((flags & GQ_POS) && !(si > 0))
        return gq_error_set(err, GQ_EINPUT, path, line, fk, "%s must be > 0 (got %s)", di->noun, text);
    if ((flags & GQ_NONNEG) && !(si >= 0))
        return gq_error_set(err, GQ_EINPUT, path, line, fk, "%s must be >= 0 (got %s)", di->noun, text);
    if ((flags & GQ_FRACTION) && !(si >= 0 && si <= 1))
        return gq_error_set(err, GQ_EINPUT, path, line, fk, "%s must be in [0, 1] (got %s)", di->noun, text);
    return GQ_OK;
}

int gq_ini_get_real(gq_ini *ini, const char *section, const char *key, gq_dim dim,
                    int flags, double def, double *out, gq_error *err)
{
    if (!ini || !section || !key || !out)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_ini_get_real: NULL argument");
    int j;
    double f;
    int rc = resolve(ini, section, key, dim, flags, &j, &f, err);
    if (rc) return rc;
    if (j < 0) { *out = def; return GQ_OK; }
    const gq_ini_entry *e = &ini->e[j];
    char fk[160];
    full_key(fk, sizeof fk, section, e->key);
    double x = 0;
    int why = parse_real(e->value, strlen(e->value), &x);
    if (why) return number_error(err, ini_path(ini), e->line, fk, why, e->value, "a number");
    double si = x * f;
    if (!isfinite(si)) return number_error(err, ini_path(ini), e->line, fk, 4, e->value, "a number");
    rc = check_range(err, ini_path(ini), e->line, fk, dim_get(dim), flags, si, e->value);
    if (rc) return rc;
    *out = si;
    return GQ_OK;
}

int gq_ini_get_reals(gq_ini *ini, const char *section, const char *key, gq_dim dim,
                     int flags, int maxn, double *out, int *n, gq_error *err)
{
    if (!ini || !section || !key || !n || (maxn > 0 && !out))
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_ini_get_reals: NULL argument");
    *n = 0;
    int j;
    double f;
    int rc = resolve(ini, section, key, dim, flags, &j, &f, err);
    if (rc) return rc;
    if (j < 0) return GQ_OK;
    const gq_ini_entry *e = &ini->e[j];
    const char *path = ini_path(ini);
    char fk[160];
    full_key(fk, sizeof fk, section, e->key);
    const char *p = e->value;
    int count = 0;
    while (isspace((unsigned char)*p)) p++;
    if (!*p) return gq_error_set(err, GQ_EINPUT, path, e->line, fk, "empty value, expected a list of numbers");
    while (*p) {
        const char *q = p;
        while (*q && *q != ',' && !isspace((unsigned char)*q)) q++;
        size_t len = (size_t)(q - p);
        char tok[128];
        snprintf(tok, sizeof tok, "%.*s", (int)(len < 100 ? len : 100), p);
        if (len == 0)
            return gq_error_set(err, GQ_EINPUT, path, e->line, fk,
                                "empty element %d in list '%s'", count + 1, e->value);
        double x = 0;
        int why = parse_real(p, len, &x);
        if (why) {
            char what[64];
            snprintf(what, sizeof what, "a number in element %d", count + 1);
            return number_error(err, path, e->line, fk, why, tok, what);
        }
        double si = x * f;
        if (!isfinite(si)) return number_error(err, path, e->line, fk, 4, tok, "a number");
        rc = check_range(err, path, e->line, fk, dim_get(dim), flags, si, tok);
        if (rc) return rc;
        if (count >= maxn)
            return gq_error_set(err, GQ_EINPUT, path, e->line, fk,
                                "too many values: at most %d allowed", maxn);
        out[count++] = si;
        /* separator: white space, then at most one comma, then white space */
        while (isspace((unsigned char)*q)) q++;
        if (*q == ',') {
            q++;
            while (isspace((unsigned char)*q)) q++;
            if (!*q)
                return gq_error_set(err, GQ_EINPUT, path, e->line, fk,
                                    "list ends with a comma ('%s')", e->value);
        }
        p = q;
    }
    *n = count;
    return GQ_OK;
}

int gq_ini_get_int(gq_ini *ini, const char *section, const char *key, int flags,
                   int lo, int hi, int def, int *out, gq_error *err)
{
    if (!ini || !section || !key || !out)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_ini_get_int: NULL argument");
    int j;
    double f;
    int rc = resolve(ini, section, key, GQ_DIM_NONE, flags, &j, &f, err);
    if (rc) return rc;
    if (j < 0) { *out = def; return GQ_OK; }
    const gq_ini_entry *e = &ini->e[j];
    const char *path = ini_path(ini);
    char fk[160];
    full_key(fk, sizeof fk, section, e->key);
    const char *p = e->value;
    if (!*p) return gq_error_set(err, GQ_EINPUT, path, e->line, fk, "empty value, expected an integer");
    /* docs/case-format.md: an integer is decimal digits only -- no sign, no
    ** leading zero ("+1", "01" and "3.0" are not integers). */
    const char *q = p;
    if (!isdigit((unsigned char)*q))
        return gq_error_set(err, GQ_EINPUT, path, e->line, fk,
                            "not an integer (got '%s'; decimal digits only, no sign)", e->value);
    if (q[0] == '0' && q[1])
        return gq_error_set(err, GQ_EINPUT, path, e->line, fk,
                            "not an integer (got '%s'; no leading zero)", e->value);
    while (isdigit((unsigned char)*q)) q++;
    if (*q) return gq_error_set(err, GQ_EINPUT, path, e->line, fk, "not an integer (got '%s')", e->value);
    errno = 0;
    long v = strtol(p, NULL, 10);
    if (errno == ERANGE || v < lo || v > hi)
        return gq_error_set(err, GQ_EINPUT, path, e->line, fk,
                            "must be an integer in [%d, %d] (got %s)", lo, hi, e->value);
    rc = check_range(err, path, e->line, fk, dim_get(GQ_DIM_NONE), flags, (double)v, e->value);
    if (rc) return rc;
    *out = (int)v;
    return GQ_OK;
}

int gq_ini_get_str(gq_ini *ini, const char *section, const char *key, int flags,
                   const char *def, const char **out, gq_error *err)
{
    if (!ini || !section || !key || !out)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_ini_get_str: NULL argument");
    int j;
    double f;
    int rc = resolve(ini, section, key, GQ_DIM_NONE, flags, &j, &f, err);
    if (rc) return rc;
    if (j < 0) { *out = def; return GQ_OK; }
    const gq_ini_entry *e = &ini->e[j];
    if ((flags & GQ_REQUIRED) && !e->value[0]) {
        char fk[160];
        full_key(fk, sizeof fk, section, e->key);
        return gq_error_set(err, GQ_EINPUT, ini_path(ini), e->line, fk, "empty value for a required key");
    }
    *out = e->value;
    return GQ_OK;
}

int gq_ini_get_choice(gq_ini *ini, const char *section, const char *key, int flags,
                      const char *const *choices, int def, int *out, gq_error *err)
{
    if (!ini || !section || !key || !choices || !out)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_ini_get_choice: NULL argument");
    int j;
    double f;
    int rc = resolve(ini, section, key, GQ_DIM_NONE, flags, &j, &f, err);
    if (rc) return rc;
    if (j < 0) { *out = def; return GQ_OK; }
    const gq_ini_entry *e = &ini->e[j];
    for (int i = 0; choices[i]; i++)
        if (strcasecmp(choices[i], e->value) == 0) { *out = i; return GQ_OK; }
    char list[512];
    size_t k = 0;
    list[0] = 0;
    for (int i = 0; choices[i] && k < sizeof list; i++) {
        int w = snprintf(list + k, sizeof list - k, "%s%s", i ? " | " : "", choices[i]);
        if (w < 0) break;
        k += (size_t)w;
    }
    char fk[160];
    full_key(fk, sizeof fk, section, e->key);
    return gq_error_set(err, GQ_EINPUT, ini_path(ini), e->line, fk,
                        "unknown value '%s' (expected one of: %s)", e->value, list);
}

/* ------------------------------------------------------- unused check */

int gq_ini_check_unused(const gq_ini *ini, gq_error *err)
{
    if (!ini) return GQ_OK;
    /* the earliest problem by line: an unread section header, or an unread
    ** key of a section that was read */
    int best_line = INT_MAX, best_sec = -1, best_ent = -1;
    for (int s = 0; s < ini->nsec; s++) {
        if (ini->sec[s].used || !ini->sec[s].name[0]) continue;
        if (ini->sec[s].line < best_line) { best_sec = s; best_line = ini->sec[s].line; }
    }
    for (int i = 0; i < ini->n; i++) {
        const gq_ini_entry *e = &ini->e[i];
        if (e->used) continue;
        int s = find_section_index(ini, e->section);
        if (e->section[0] && s >= 0 && !ini->sec[s].used) continue; /* reported as a section */
        if (e->line < best_line) { best_ent = i; best_sec = -1; best_line = e->line; }
    }
    if (best_sec >= 0)
        return gq_error_set(err, GQ_EINPUT, ini_path(ini), ini->sec[best_sec].line, ini->sec[best_sec].name,
                            "unknown section [%s]", ini->sec[best_sec].name);
    if (best_ent >= 0) {
        const gq_ini_entry *e = &ini->e[best_ent];
        char fk[160];
        full_key(fk, sizeof fk, e->section, e->key);
        if (!e->section[0])
            return gq_error_set(err, GQ_EINPUT, ini_path(ini), e->line, fk,
                                "key outside any section (put it under a [section] header)");
        return gq_error_set(err, GQ_EINPUT, ini_path(ini), e->line, fk,
                            "unknown key '%s' in section [%s] (a typo, or a unit suffix not accepted here)",
                            e->key, e->section);
    }
    return GQ_OK;
}

/* Does the file's key k stand for the key name r of a message? Equal, or one
** is the other plus a unit suffix ("td_fs" for "td_fs_hz"). */
static int same_key(const char *k, const char *r)
{
    size_t lk = strlen(k), lr = strlen(r);
    if (lk == lr) return strcmp(k, r) == 0;
    const char *s = lk < lr ? k : r, *l = lk < lr ? r : k;
    size_t ls = lk < lr ? lk : lr;
    return strncmp(s, l, ls) == 0 && l[ls] == '_';
}

void gq_ini_locate_error(const gq_ini *ini, gq_error *err)
{
    if (!ini || !err || err->code == GQ_OK || err->line > 0 || !err->key[0]) return;
    if (err->file[0] && ini->path && strcmp(err->file, ini->path) != 0) return;
    int best = -1;
    size_t bl = 0;
    for (int s = 0; s < ini->nsec; s++) { /* the longest section name that prefixes the key */
        size_t l = strlen(ini->sec[s].name);
        if (l > bl && strncmp(err->key, ini->sec[s].name, l) == 0 && err->key[l] == '.') {
            best = s;
            bl = l;
        }
    }
    if (best < 0) return;
    const char *sec = ini->sec[best].name, *r = err->key + bl + 1;
    snprintf(err->file, sizeof err->file, "%s", ini_path(ini));
    for (int i = 0; i < ini->n; i++) {
        const gq_ini_entry *e = &ini->e[i];
        if (strcmp(e->section, sec) == 0 && same_key(e->key, r)) {
            err->line = e->line;
            snprintf(err->key, sizeof err->key, "%.60s.%.60s", sec, e->key);
            return;
        }
    }
    err->line = ini->sec[best].line;
}

/* ------------------------------------------------------------- ini text */

static int key_is_one_of(const char *k, size_t n, const char *const *keys)
{
    for (int i = 0; keys[i]; i++)
        if (strlen(keys[i]) == n && strncmp(k, keys[i], n) == 0) return 1;
    return 0;
}

int gq_ini_text_set_line(const char *text, const char *section, const char *const *keys, const char *value,
                         const char *comment, char **out, int *found, gq_error *err)
{
    *out = NULL;
    *found = 0;
    size_t len = strlen(text), sl = strlen(section);
    char *o = malloc(len + strlen(value) + strlen(comment) + 16);
    if (!o) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    size_t w = 0;
    int in_sec = 0;
    for (const char *p = text; *p;) {
        const char *e = strchr(p, '\n');
        size_t n = e ? (size_t)(e - p) + 1 : strlen(p);
        const char *s = p, *end = p + n;
        while (s < end && (*s == ' ' || *s == '\t')) s++;
        if (s < end && *s == '[') {
            const char *r = memchr(s, ']', (size_t)(end - s));
            in_sec = r && (size_t)(r - s - 1) == sl && strncmp(s + 1, section, sl) == 0;
        } else if (in_sec && !*found) {
            const char *k = s;
            while (k < end && (isalnum((unsigned char)*k) || *k == '_')) k++;
            const char *q = k;
            while (q < end && (*q == ' ' || *q == '\t')) q++;
            if (q < end && *q == '=' && key_is_one_of(s, (size_t)(k - s), keys)) {
                w += (size_t)sprintf(o + w, "%.*s = %s   ; %s\n", (int)(k - p), p, value, comment);
                *found = 1;
                p += n;
                continue;
            }
        }
        memcpy(o + w, p, n);
        w += n;
        p += n;
    }
    o[w] = 0;
    if (!*found) {
        free(o);
        return GQ_OK;
    }
    *out = o;
    return GQ_OK;
}
