/*
** expected.c -- parse expected.ini (already read into a gq_ini) into the
** reference entries of the check engine (gq_expected).
**
** One section per check. Every key is taken with the gq_ini getters (which
** convert unit spellings and mark the key used); any key left unmarked in a
** section is an input error naming file, line and key, as is a missing or
** empty value, a tolerance <= 0, an unknown kind or role, and values that
** cannot be compared (see the rules below). The format is documented in
** gq_check.h and docs/results-schema.md.
**
** Keys by kind (SI or the key's unit suffix; [..] optional):
**   common:       kind, source, [quantity], [analysis], [role], [unit]
**   scalar:       quantity, value, rel_tol and/or abs_tol, [row], [col],
**                 [excess_over] (rel_tol then relative to value - excess_over),
**                 [judge] point (default: the value at the case's inputs) or
**                 reachable (the reachable set over the model class's unknown
**                 inputs, Q_reachable and Q_reachable_outer; engine.c)
**   freqset:      values (Hz, ascending, >= 0), rel_tol, [abs_tol] (required
**                 when a value is 0), [pairs]; quantity default
**                 modal.frequencies_hz
**   multiplicity: pairs (or "none"); quantity default modal.multiplicity
**   mac:          shape, min_mac (0 < m <= 1), mode or near_hz (one of them);
**                 quantity default modal.shapes_unit
**   subspace:     shape_a, shape_b, near_hz, max_angle_deg (0 < a <= 90);
**                 quantity default modal.shapes_unit
** Pure: no I/O (the file was read by gq_ini_read).
*/
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "gq_check.h"
#include "check_internal.h"

#define GQ_MAX_VALUES 4096

static const char *const KINDS[] = { "scalar", "freqset", "multiplicity", "mac", "subspace", NULL };
/* Accepted spellings of each kind's keys (the getters below take exactly
** these; the scan before them makes a typo the first error reported). */
static const char *const COMMON_KEYS[] = { "kind", "source", "quantity", "analysis", "role",
                                           "unit", "u_ref", NULL };
static const char *const KIND_KEYS[][16] = {
    { "value", "rel_tol", "abs_tol", "row", "col", "excess_over", "judge", NULL },
    { "values", "values_hz", "values_Hz", "rel_tol", "abs_tol", "abs_tol_hz", "abs_tol_Hz",
      "pairs", NULL },
    { "pairs", NULL },
    { "shape", "min_mac", "mode", "near", "near_hz", "near_Hz", NULL },
    { "shape_a", "shape_b", "near", "near_hz", "near_Hz", "max_angle", "max_angle_rad",
      "max_angle_deg", NULL },
};

static int in_list(const char *const *list, const char *key)
{
    for (int i = 0; list[i]; i++)
        if (strcmp(list[i], key) == 0) return 1;
    return 0;
}

static const char *const JUDGES[] = { "point", "reachable", NULL };   /* GQ_JUDGE_* order */
static const char *const ROLES[] = { "prediction", "calibration", "crosscheck", "benchmark", NULL };  /* GQ_ROLE_* order */
static const char *const DEFAULT_QUANTITY[] = {
    NULL, "modal.frequencies_hz", "modal.multiplicity", "modal.shapes_unit", "modal.shapes_unit"
};

void gq_expected_free(gq_expected *x)
{
    if (!x) return;
    for (int i = 0; i < x->n; i++) {
        free(x->e[i].values);
        free(x->e[i].values_b);
        free(x->e[i].u_ref);
    }
    free(x->e);
    free(x);
}

static const char *ini_file(const gq_ini *ini)
{
    return ini->path ? ini->path : "expected.ini";
}

static int section_line(const gq_ini *ini, const char *sec)
{
    for (int s = 0; s < ini->nsec; s++)
        if (strcmp(ini->sec[s].name, sec) == 0) return ini->sec[s].line;
    return 0;
}

/* Line of sec.key, or the section's line when absent. */
static int key_line(const gq_ini *ini, const char *sec, const char *key)
{
    const gq_ini_entry *e = gq_ini_find(ini, sec, key);
    return e ? e->line : section_line(ini, sec);
}

static int in_err(gq_error *err, const gq_ini *ini, const char *sec, const char *key,
                  const char *fmt, const char *a)
{
    char fk[160];
    snprintf(fk, sizeof fk, "%s.%s", sec, key);
    char msg[512];
    snprintf(msg, sizeof msg, fmt, a ? a : "");
    return gq_error_set(err, GQ_EINPUT, ini_file(ini), key_line(ini, sec, key), fk, "%s", msg);
}

/* A list of reals into a fresh array. */
static int get_list(gq_ini *ini, const char *sec, const char *key, gq_dim dim, int flags,
                    double **out, int *n, gq_error *err)
{
    double *buf = malloc(GQ_MAX_VALUES * sizeof *buf);
    if (!buf) return gq_error_set(err, GQ_ENOMEM, ini_file(ini), 0, NULL, "out of memory");
    int rc = gq_ini_get_reals(ini, sec, key, dim, flags, GQ_MAX_VALUES, buf, n, err);
    if (rc) { free(buf); return rc; }
    if (*n == 0) { free(buf); *out = NULL; return GQ_OK; }
    double *v = realloc(buf, (size_t)*n * sizeof *v);
    *out = v ? v : buf;
    return GQ_OK;
}

/* Standard uncertainty of a printed number from its digits: half a unit
** of its last digit, uniform, so (0.5 10^-d) / sqrt(3) with d the decimals
** (minus the exponent); 0 for an exact 0. "91.04" -> 0.0029, "1150" -> 0.29,
** "1.5e3" -> 29. */
static double digits_u(const char *tok, size_t len)
{
    int dec = 0, in_frac = 0, expo = 0, nonzero = 0;
    for (size_t i = 0; i < len; i++) {
        char ch = tok[i];
        if (ch == '.') in_frac = 1;
        else if (ch >= '0' && ch <= '9') {
            if (ch != '0') nonzero = 1;
            if (in_frac) dec++;
        } else if (ch == 'e' || ch == 'E') {
            expo = atoi(tok + i + 1);
            break;
        }
    }
    if (!nonzero) return 0.0;
    return 0.5 * pow(10.0, (double)(expo - dec)) / sqrt(3.0);
}

/* u_ref of every value of x: the `u_ref` key, else digits_u of each printed
** number of key (its text in the ini; scaled by the key's unit factor). */
static int set_u_ref(gq_ini *ini, const char *sec, const char *key, gq_expected_entry *x, gq_error *err)
{
    if (x->nval <= 0) return GQ_OK;
    x->u_ref = calloc((size_t)x->nval, sizeof *x->u_ref);
    if (!x->u_ref) return gq_error_set(err, GQ_ENOMEM, ini_file(ini), 0, NULL, "out of memory");
    double u = NAN;
    int rc = gq_ini_get_real(ini, sec, "u_ref", GQ_DIM_NONE, GQ_NONNEG, NAN, &u, err);
    if (rc) return rc;
    if (!isnan(u)) {
        for (int i = 0; i < x->nval; i++) x->u_ref[i] = u;
        return GQ_OK;
    }
    const gq_ini_entry *e = key ? gq_ini_find(ini, sec, key) : NULL;
    const char *t = e ? e->value : "";
    for (int i = 0; i < x->nval; i++) {
        while (*t && (*t == ',' || *t == ' ' || *t == '\t')) t++;
        const char *b = t;
        while (*t && *t != ',' && *t != ' ' && *t != '\t') t++;
        double printed = strtod(b, NULL);
        double scale = printed != 0 ? fabs(x->values[i] / printed) : 1.0;
        x->u_ref[i] = t > b ? digits_u(b, (size_t)(t - b)) * scale : 0.0;
    }
    return GQ_OK;
}

/* "5-6, 10-11" (1-based, ranges of two or more orders) or "none". Ranges must
** be ascending and disjoint. */
static int parse_pairs(gq_ini *ini, const char *sec, gq_expected_entry *x, int required,
                       gq_error *err)
{
    const char *s = NULL;
    int rc = gq_ini_get_str(ini, sec, "pairs", required ? GQ_REQUIRED : 0, NULL, &s, err);
    if (rc) return rc;
    x->npairs = 0;
    if (!s) return GQ_OK;
    const char *fmt_bad = "bad pairs list '%s': expected ranges such as '5-6, 10-11' (1-based orders) or 'none'";
    while (isspace((unsigned char)*s)) s++;
    if (!*s) return in_err(err, ini, sec, "pairs", "empty value%s: write 'none' for no repeated roots", "");
    const char *all = s;
    if (strcasecmp(s, "none") == 0) return GQ_OK;
    const char *p = s;
    int last = -1;
    while (*p) {
        while (isspace((unsigned char)*p) || *p == ',') p++;
        if (!*p) break;
        char *end;
        long a = strtol(p, &end, 10);
        if (end == p) return in_err(err, ini, sec, "pairs", fmt_bad, all);
        p = end;
        while (isspace((unsigned char)*p)) p++;
        if (*p != '-') return in_err(err, ini, sec, "pairs", fmt_bad, all);
        p++;
        long b = strtol(p, &end, 10);
        if (end == p) return in_err(err, ini, sec, "pairs", fmt_bad, all);
        p = end;
        while (isspace((unsigned char)*p)) p++;
        if (*p && *p != ',') return in_err(err, ini, sec, "pairs", fmt_bad, all);
        if (a < 1 || b <= a || b - a >= 8)
            return in_err(err, ini, sec, "pairs",
                          "bad range in '%s': each range a-b needs 1 <= a < b <= a + 7", all);
        if (a - 1 <= last)
            return in_err(err, ini, sec, "pairs", "ranges in '%s' must be ascending and disjoint", all);
        if (x->npairs >= (int)(sizeof x->pairs / sizeof x->pairs[0]))
            return in_err(err, ini, sec, "pairs", "too many ranges in '%s' (at most 32)", all);
        x->pairs[x->npairs][0] = (int)a - 1;
        x->pairs[x->npairs][1] = (int)b - 1;
        x->npairs++;
        last = (int)b - 1;
    }
    return GQ_OK;
}

/* Fill x from section sec. */
static int parse_entry(gq_ini *ini, const char *sec, gq_expected_entry *x, gq_error *err)
{
    int rc;
    memset(x, 0, sizeof *x);
    x->row = x->col = x->mode = -1;
    x->excess_over = NAN;
    x->line = section_line(ini, sec);
    if (strlen(sec) > GQ_KEY_LEN - 12)   /* room for ".fNNNN" of freqset members */
        return gq_error_set(err, GQ_EINPUT, ini_file(ini), x->line, sec,
                            "section name longer than %d characters", GQ_KEY_LEN - 12);
    snprintf(x->id, sizeof x->id, "%s", sec);

    int kind = 0;
    if ((rc = gq_ini_get_choice(ini, sec, "kind", GQ_REQUIRED, KINDS, 0, &kind, err))) return rc;
    x->kind = kind;
    snprintf(x->kind_name, sizeof x->kind_name, "%s", KINDS[kind]);
    for (int i = 0; i < ini->n; i++) {
        const gq_ini_entry *e = &ini->e[i];
        if (strcmp(e->section, sec) != 0) continue;
        if (in_list(COMMON_KEYS, e->key) || in_list(KIND_KEYS[kind], e->key)) continue;
        char fk[160], keys[256] = "";
        snprintf(fk, sizeof fk, "%s.%s", sec, e->key);
        for (int j = 0; KIND_KEYS[kind][j]; j++) {
            size_t l = strlen(keys);
            snprintf(keys + l, sizeof keys - l, "%s%s", j ? ", " : "", KIND_KEYS[kind][j]);
        }
        return gq_error_set(err, GQ_EINPUT, ini_file(ini), e->line, fk,
                            "unknown key '%s' for a check of kind %s (keys of %s: %s; and "
                            "kind, source, quantity, analysis, role, unit)",
                            e->key, KINDS[kind], KINDS[kind], keys);
    }

    const char *s = NULL;
    if ((rc = gq_ini_get_str(ini, sec, "source", GQ_REQUIRED, NULL, &s, err))) return rc;
    snprintf(x->source, sizeof x->source, "%s", s);
    if ((rc = gq_ini_get_choice(ini, sec, "role", 0, ROLES, GQ_ROLE_PREDICTION, &x->role, err)))
        return rc;

    s = NULL;
    if ((rc = gq_ini_get_str(ini, sec, "quantity", kind == GQ_XK_SCALAR ? GQ_REQUIRED : 0,
                             DEFAULT_QUANTITY[kind], &s, err)))
        return rc;
    if (!strchr(s, '.') || s[0] == '.' || strlen(s) >= GQ_KEY_LEN || strchr(s, ' '))
        return in_err(err, ini, sec, "quantity",
                      "quantity '%s' is not a results key '<analysis>.<name>'", s);
    snprintf(x->quantity, sizeof x->quantity, "%s", s);

    char pre[64];
    snprintf(pre, sizeof pre, "%.*s", (int)(strchr(x->quantity, '.') - x->quantity), x->quantity);
    if ((rc = gq_ini_get_str(ini, sec, "analysis", 0, pre, &s, err))) return rc;
    if (!s[0] || strlen(s) >= sizeof x->analysis || strpbrk(s, " \t,"))
        return in_err(err, ini, sec, "analysis", "bad analysis name '%s'", s);
    snprintf(x->analysis, sizeof x->analysis, "%s", s);

    if ((rc = gq_ini_get_str(ini, sec, "unit", 0, "", &s, err))) return rc;
    if (strlen(s) >= sizeof x->unit) return in_err(err, ini, sec, "unit", "unit '%s' too long", s);
    snprintf(x->unit, sizeof x->unit, "%s", s);

    switch (kind) {
    case GQ_XK_SCALAR: {
        double v = 0;
        if ((rc = gq_ini_get_real(ini, sec, "value", GQ_DIM_NONE, GQ_REQUIRED, 0, &v, err)))
            return rc;
        x->values = malloc(sizeof *x->values);
        if (!x->values) return gq_error_set(err, GQ_ENOMEM, ini_file(ini), 0, NULL, "out of memory");
        x->values[0] = v;
        x->nval = 1;
        if ((rc = gq_ini_get_real(ini, sec, "rel_tol", GQ_DIM_NONE, GQ_POS, 0, &x->rel_tol, err)))
            return rc;
        if ((rc = gq_ini_get_real(ini, sec, "abs_tol", GQ_DIM_NONE, GQ_POS, 0, &x->abs_tol, err)))
            return rc;
        if (x->rel_tol <= 0 && x->abs_tol <= 0)
            return in_err(err, ini, sec, "rel_tol", "no tolerance%s: give rel_tol and/or abs_tol", "");
        if (x->abs_tol <= 0 && v == 0)
            return in_err(err, ini, sec, "value",
                          "reference value 0%s cannot take a relative tolerance: give abs_tol", "");
        x->excess_over = NAN;
        if ((rc = gq_ini_get_real(ini, sec, "excess_over", GQ_DIM_NONE, 0, NAN, &x->excess_over,
                                  err)))
            return rc;
        if (!isnan(x->excess_over)) {
            if (!(x->rel_tol > 0))
                return in_err(err, ini, sec, "excess_over",
                              "excess_over%s needs rel_tol (the tolerance relative to the excess)", "");
            if (v == x->excess_over)
                return in_err(err, ini, sec, "excess_over",
                              "the reference has no excess over the baseline%s: use abs_tol", "");
        }
        int r = 0;
        if ((rc = gq_ini_get_int(ini, sec, "row", 0, 1, 100000000, 0, &r, err))) return rc;
        x->row = r - 1;
        if ((rc = gq_ini_get_int(ini, sec, "col", 0, 1, 100000000, 0, &r, err))) return rc;
        x->col = r - 1;
        if ((rc = gq_ini_get_choice(ini, sec, "judge", 0, JUDGES, GQ_JUDGE_POINT, &x->judge, err))) return rc;
        if (x->judge == GQ_JUDGE_REACHABLE && (x->row >= 0 || x->col >= 0))
            return in_err(err, ini, sec, "judge",
                          "judge = reachable%s takes a whole scalar quantity (its Q_reachable), not an element", "");
        break;
    }
    case GQ_XK_FREQSET: {
        if ((rc = get_list(ini, sec, "values", GQ_DIM_FREQ, GQ_REQUIRED | GQ_NONNEG, &x->values,
                           &x->nval, err)))
            return rc;
        if ((rc = gq_ini_get_real(ini, sec, "rel_tol", GQ_DIM_NONE, GQ_REQUIRED | GQ_POS, 0,
                                  &x->rel_tol, err)))
            return rc;
        if ((rc = gq_ini_get_real(ini, sec, "abs_tol", GQ_DIM_FREQ, GQ_POS, 0, &x->abs_tol, err)))
            return rc;
        const char *vk = gq_ini_find(ini, sec, "values") ? "values" : "values_hz";
        for (int i = 1; i < x->nval; i++)
            if (x->values[i] < x->values[i - 1]) {
                char b[32];
                snprintf(b, sizeof b, "%d", i + 1);
                return in_err(err, ini, sec, vk, "values must be ascending (element %s is smaller "
                              "than the one before)", b);
            }
        if (x->nval > 0 && x->values[0] == 0 && x->abs_tol <= 0)
            return in_err(err, ini, sec, vk,
                          "a 0 Hz reference%s needs abs_tol (a relative tolerance of 0 is meaningless)", "");
        if ((rc = parse_pairs(ini, sec, x, 0, err))) return rc;
        if (x->npairs > 0 && x->pairs[x->npairs - 1][1] >= x->nval) {
            char b[32];
            snprintf(b, sizeof b, "%d", x->nval);
            return in_err(err, ini, sec, "pairs", "a range goes beyond the %s values given", b);
        }
        break;
    }
    case GQ_XK_MULTIPLICITY:
        if ((rc = parse_pairs(ini, sec, x, 1, err))) return rc;
        break;
    case GQ_XK_MAC: {
        if ((rc = get_list(ini, sec, "shape", GQ_DIM_NONE, GQ_REQUIRED, &x->values, &x->nval, err)))
            return rc;
        if ((rc = gq_ini_get_real(ini, sec, "min_mac", GQ_DIM_NONE, GQ_REQUIRED | GQ_POS, 0,
                                  &x->min_mac, err)))
            return rc;
        if (x->min_mac > 1)
            return in_err(err, ini, sec, "min_mac", "min_mac must be in (0, 1]%s", "");
        int m = 0;
        if ((rc = gq_ini_get_int(ini, sec, "mode", 0, 1, 100000000, 0, &m, err))) return rc;
        x->mode = m - 1;
        x->near_hz = NAN;
        if ((rc = gq_ini_get_real(ini, sec, "near", GQ_DIM_FREQ, GQ_NONNEG, NAN, &x->near_hz, err)))
            return rc;
        int has_near = !isnan(x->near_hz);
        if (has_near == (x->mode >= 0))
            return in_err(err, ini, sec, has_near ? "mode" : "near_hz",
                          "give exactly one of mode (1-based order) and near_hz%s", "");
        break;
    }
    case GQ_XK_SUBSPACE: {
        int nb = 0;
        if ((rc = get_list(ini, sec, "shape_a", GQ_DIM_NONE, GQ_REQUIRED, &x->values, &x->nval, err)))
            return rc;
        if ((rc = get_list(ini, sec, "shape_b", GQ_DIM_NONE, GQ_REQUIRED, &x->values_b, &nb, err)))
            return rc;
        if (nb != x->nval) {
            char b[64];
            snprintf(b, sizeof b, "%d values, shape_a has %d", nb, x->nval);
            return in_err(err, ini, sec, "shape_b", "shape_b has %s", b);
        }
        if ((rc = gq_ini_get_real(ini, sec, "near", GQ_DIM_FREQ, GQ_REQUIRED | GQ_NONNEG, 0,
                                  &x->near_hz, err)))
            return rc;
        double a_rad = 0;
        if ((rc = gq_ini_get_real(ini, sec, "max_angle", GQ_DIM_ANGLE, GQ_REQUIRED | GQ_POS, 0,
                                  &a_rad, err)))
            return rc;
        x->max_angle_deg = a_rad * 180.0 / GQ_PI;
        if (x->max_angle_deg > 90.0 + 1e-9)
            return in_err(err, ini, sec, "max_angle_deg", "max_angle must be in (0, 90] deg%s", "");
        break;
    }
    default:
        break;
    }
    {   /* the reference's own uncertainty */
        const char *vk = NULL;
        if (kind == GQ_XK_SCALAR) vk = "value";
        else if (kind == GQ_XK_FREQSET) vk = gq_ini_find(ini, sec, "values") ? "values"
                                          : gq_ini_find(ini, sec, "values_hz") ? "values_hz" : "values_Hz";
        else if (kind == GQ_XK_MAC) vk = "shape";
        if (vk && (rc = set_u_ref(ini, sec, vk, x, err))) return rc;
        double unused = 0;
        if (!vk && (rc = gq_ini_get_real(ini, sec, "u_ref", GQ_DIM_NONE, GQ_NONNEG, NAN, &unused, err)))
            return rc;
    }

    /* Every key of the section must have been taken by now. */
    for (int i = 0; i < ini->n; i++) {
        gq_ini_entry *e = &ini->e[i];
        if (e->used || strcmp(e->section, sec) != 0) continue;
        char fk[160];
        snprintf(fk, sizeof fk, "%s.%s", sec, e->key);
        return gq_error_set(err, GQ_EINPUT, ini_file(ini), e->line, fk,
                            "unknown key '%s' for a check of kind %s", e->key, KINDS[kind]);
    }
    return GQ_OK;
}

int gq_expected_parse(gq_ini *ini, gq_expected **out, gq_error *err)
{
    *out = NULL;
    if (!ini) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_expected_parse: no ini");
    for (int i = 0; i < ini->n; i++)
        if (!ini->e[i].section[0])
            return gq_error_set(err, GQ_EINPUT, ini_file(ini), ini->e[i].line, ini->e[i].key,
                                "key outside any section (each check is a [section])");
    gq_expected *x = calloc(1, sizeof *x);
    int nsec = 0;
    for (int s = 0; s < ini->nsec; s++) if (ini->sec[s].name[0]) nsec++;
    if (!x || (nsec > 0 && !(x->e = calloc((size_t)nsec, sizeof *x->e)))) {
        free(x);
        return gq_error_set(err, GQ_ENOMEM, ini_file(ini), 0, NULL, "out of memory");
    }
    snprintf(x->path, sizeof x->path, "%s", ini_file(ini));
    for (int s = 0; s < ini->nsec; s++) {
        const char *name = ini->sec[s].name;
        if (!name[0]) continue;
        int rc = parse_entry(ini, name, &x->e[x->n], err);
        x->n++;   /* the entry owns whatever it allocated, even on error */
        if (rc) { gq_expected_free(x); return rc; }
    }
    int rc = gq_ini_check_unused(ini, err);
    if (rc) { gq_expected_free(x); return rc; }
    *out = x;
    return GQ_OK;
}
