/*
** results_read.c -- read a results.json (schema gearqual-results/1, written
** by results_json.c, documented in docs/results-schema.md) back with jansson
** into a gq_result_set: the results store and the checks, for `gearqual diff`
** and `gearqual run --baseline`.
**
** The reader is strict about types and says where it stopped (the JSON path,
** e.g. analyses.modal.shapes_unit.data[3]), so a hand-edited or foreign file
** gives a clear input error rather than a half-read set.
*/
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <jansson.h>

#include "gq_diff.h"

#define GQ_RESULTS_MAX_BYTES (512L * 1024 * 1024) /* refuse absurd files before parsing */

void gq_result_set_free(gq_result_set *s)
{
    if (!s) return;
    gq_results_free(s->res);
    gq_checks_free(s->checks);
    free(s);
}

static void copy_str(char *dst, size_t n, json_t *j)
{
    const char *s = json_is_string(j) ? json_string_value(j) : "";
    snprintf(dst, n, "%s", s);
}

/* A number, or NaN for null; -1 on any other type. */
static int get_num(json_t *j, double *x)
{
    if (json_is_null(j)) { *x = NAN; return 0; }
    if (json_is_number(j)) { *x = json_number_value(j); return 0; }
    return -1;
}

/* Names array (or null) of length n into a freshly allocated char*[n]. */
static int get_names(json_t *j, int n, char ***out, const char *path, const char *where, gq_error *err)
{
    *out = NULL;
    if (!j || json_is_null(j)) return GQ_OK;
    if (!json_is_array(j) || (int)json_array_size(j) != n)
        return gq_error_set(err, GQ_EINPUT, path, 0, where, "expected an array of %d names", n);
    char **s = calloc((size_t)n, sizeof *s);
    if (!s) return gq_error_set(err, GQ_ENOMEM, path, 0, where, "out of memory");
    for (int i = 0; i < n; i++) {
        json_t *e = json_array_get(j, (size_t)i);
        if (!json_is_string(e)) {
            for (int k = 0; k < i; k++) free(s[k]);
            free(s);
            return gq_error_set(err, GQ_EINPUT, path, 0, where, "name %d is not a string", i + 1);
        }
        s[i] = strdup(json_string_value(e));
        if (!s[i]) {
            for (int k = 0; k < i; k++) free(s[k]);
            free(s);
            return gq_error_set(err, GQ_ENOMEM, path, 0, where, "out of memory");
        }
    }
    *out = s;
    return GQ_OK;
}

static void free_names(char **s, int n)
{
    if (!s) return;
    for (int i = 0; i < n; i++) free(s[i]);
    free(s);
}

/* A flat array of numbers (no nulls) into data[n]. */
static int get_flat(json_t *arr, double **data, int *n, const char *path, const char *where, gq_error *err)
{
    size_t m = json_array_size(arr);
    if (m == 0 || m > (size_t)1 << 26)
        return gq_error_set(err, GQ_EINPUT, path, 0, where, "array of %zu numbers (expected 1 .. 2^26)", m);
    double *x = malloc(m * sizeof *x);
    if (!x) return gq_error_set(err, GQ_ENOMEM, path, 0, where, "out of memory");
    for (size_t i = 0; i < m; i++) {
        json_t *e = json_array_get(arr, i);
        if (json_is_null(e)) {
            free(x);
            return gq_error_set(err, GQ_EINPUT, path, 0, where,
                                "element %zu is null (a non-finite number): results never hold one", i + 1);
        }
        if (get_num(e, &x[i])) {
            free(x);
            return gq_error_set(err, GQ_EINPUT, path, 0, where, "element %zu is not a number", i + 1);
        }
    }
    *data = x;
    *n = (int)m;
    return GQ_OK;
}

/* One analyses.<a>.<name> entry into res under key "<a>.<name>". */
static int read_value(gq_results *res, const char *key, json_t *v, const char *path, gq_error *err)
{
    char where[2 * GQ_KEY_LEN + 16];
    snprintf(where, sizeof where, "analyses.%s", key);
    if (strlen(key) >= GQ_KEY_LEN)
        return gq_error_set(err, GQ_EINPUT, path, 0, where, "key longer than %d characters", GQ_KEY_LEN - 1);
    if (json_is_array(v)) { /* a plain view, e.g. analyses.modal.frequencies_hz */
        double *x = NULL;
        int n = 0;
        int rc = get_flat(v, &x, &n, path, where, err);
        if (rc) return rc;
        const char *unit = strstr(key, "_hz") ? "Hz" : "";
        rc = gq_results_put(res, key, unit, NULL, n, 1, x, NULL, NULL, err);
        free(x);
        return rc;
    }
    if (!json_is_object(v))
        return gq_error_set(err, GQ_EINPUT, path, 0, where, "expected an object with unit and value or data");
    const char *unit = json_string_value(json_object_get(v, "unit"));
    const char *desc = json_string_value(json_object_get(v, "desc"));
    json_t *val = json_object_get(v, "value");
    json_t *data = json_object_get(v, "data");
    int rc;
    if (val) {
        if (json_is_string(val)) return gq_results_put_text(res, key, json_string_value(val), err);
        if (json_is_number(val)) {
            double x = json_number_value(val);
            rc = gq_results_put(res, key, unit, desc, 1, 1, &x, NULL, NULL, err);
            return rc;
        }
        if (json_is_null(val))
            return gq_error_set(err, GQ_EINPUT, path, 0, where, "value is null (a non-finite number): results never hold one");
        if (!json_is_array(val))
            return gq_error_set(err, GQ_EINPUT, path, 0, where, "value must be a number, an array or a string");
        double *x = NULL;
        int n = 0;
        rc = get_flat(val, &x, &n, path, where, err);
        if (rc) return rc;
        rc = gq_results_put(res, key, unit, desc, n, 1, x, NULL, NULL, err);
        free(x);
        return rc;
    }
    if (!json_is_array(data) || json_array_size(data) == 0)
        return gq_error_set(err, GQ_EINPUT, path, 0, where, "neither value nor a non-empty data array");
    size_t nrow = json_array_size(data);
    json_t *r0 = json_array_get(data, 0);
    if (!json_is_array(r0) || json_array_size(r0) == 0)
        return gq_error_set(err, GQ_EINPUT, path, 0, where, "data[0] is not a non-empty array");
    size_t ncol = json_array_size(r0);
    if (nrow > (size_t)1 << 24 || ncol > (size_t)1 << 24 || nrow * ncol > (size_t)1 << 26)
        return gq_error_set(err, GQ_EINPUT, path, 0, where, "table of %zu x %zu is too large", nrow, ncol);
    double *x = malloc(nrow * ncol * sizeof *x);
    if (!x) return gq_error_set(err, GQ_ENOMEM, path, 0, where, "out of memory");
    for (size_t r = 0; r < nrow; r++) {
        json_t *row = json_array_get(data, r);
        if (!json_is_array(row) || json_array_size(row) != ncol) {
            free(x);
            return gq_error_set(err, GQ_EINPUT, path, 0, where, "data[%zu] is not an array of %zu numbers", r, ncol);
        }
        for (size_t c = 0; c < ncol; c++) {
            json_t *e = json_array_get(row, c);
            if (json_is_null(e)) {
                free(x);
                return gq_error_set(err, GQ_EINPUT, path, 0, where,
                                    "data[%zu][%zu] is null (a non-finite number): results never hold one", r, c);
            }
            if (get_num(e, &x[r * ncol + c])) {
                free(x);
                return gq_error_set(err, GQ_EINPUT, path, 0, where, "data[%zu][%zu] is not a number", r, c);
            }
        }
    }
    char **cols = NULL, **rows = NULL;
    rc = get_names(json_object_get(v, "columns"), (int)ncol, &cols, path, where, err);
    if (!rc) rc = get_names(json_object_get(v, "rows"), (int)nrow, &rows, path, where, err);
    if (!rc)
        rc = gq_results_put(res, key, unit, desc, (int)nrow, (int)ncol, x, (const char *const *)cols,
                            (const char *const *)rows, err);
    free(x);
    free_names(cols, (int)ncol);
    free_names(rows, (int)nrow);
    return rc;
}

static int verdict_code(const char *s)
{
    if (!s) return -1;
    if (strcmp(s, "PASS") == 0) return GQ_VERDICT_PASS;
    if (strcmp(s, "FAIL") == 0) return GQ_VERDICT_FAIL;
    if (strcmp(s, "SKIP") == 0) return GQ_VERDICT_SKIP;
    if (strcmp(s, "ERROR") == 0) return GQ_VERDICT_ERROR;
    return -1;
}

static int read_checks(json_t *arr, gq_checks *k, const char *path, gq_error *err)
{
    if (!arr || json_is_null(arr)) return GQ_OK;
    if (!json_is_array(arr)) return gq_error_set(err, GQ_EINPUT, path, 0, "checks", "expected an array");
    size_t n = json_array_size(arr);
    if (n == 0) return GQ_OK;
    if (n > 1000000) return gq_error_set(err, GQ_EINPUT, path, 0, "checks", "more than 10^6 checks");
    k->c = calloc(n, sizeof *k->c);
    if (!k->c) return gq_error_set(err, GQ_ENOMEM, path, 0, "checks", "out of memory");
    k->cap = (int)n;
    for (size_t i = 0; i < n; i++) {
        json_t *o = json_array_get(arr, i);
        char where[48];
        snprintf(where, sizeof where, "checks[%zu]", i);
        if (!json_is_object(o)) return gq_error_set(err, GQ_EINPUT, path, 0, where, "expected an object");
        gq_check *c = &k->c[k->n];
        json_t *id = json_object_get(o, "id");
        if (!json_is_string(id) || !json_string_value(id)[0])
            return gq_error_set(err, GQ_EINPUT, path, 0, where, "a check without an id");
        copy_str(c->id, sizeof c->id, id);
        copy_str(c->analysis, sizeof c->analysis, json_object_get(o, "analysis"));
        copy_str(c->kind, sizeof c->kind, json_object_get(o, "kind"));
        copy_str(c->quantity, sizeof c->quantity, json_object_get(o, "quantity"));
        copy_str(c->unit, sizeof c->unit, json_object_get(o, "unit"));
        copy_str(c->tol_desc, sizeof c->tol_desc, json_object_get(o, "tol_desc"));
        copy_str(c->source, sizeof c->source, json_object_get(o, "source"));
        copy_str(c->note, sizeof c->note, json_object_get(o, "note"));
        static const char *const numk[4] = { "reference", "computed", "deviation", "tolerance" };
        double *numv[4] = { &c->reference, &c->computed, &c->deviation, &c->tolerance };
        for (int q = 0; q < 4; q++) {
            json_t *e = json_object_get(o, numk[q]);
            if (!e) { *numv[q] = NAN; continue; }
            if (get_num(e, numv[q]))
                return gq_error_set(err, GQ_EINPUT, path, 0, where, "%s is not a number or null", numk[q]);
        }
        json_t *ra = json_object_get(o, "reachable");
        if (json_is_array(ra) && json_array_size(ra) == 2 &&
            get_num(json_array_get(ra, 0), &c->reachable[0]) == 0 &&
            get_num(json_array_get(ra, 1), &c->reachable[1]) == 0)
            c->has_reachable = 1;
        json_t *rp = json_object_get(o, "reachable_parts");
        if (c->has_reachable && json_is_integer(rp)) c->reachable_parts = (int)json_integer_value(rp);
        const char *jd = json_string_value(json_object_get(o, "judge"));
        c->judge = jd && strcmp(jd, "reachable") == 0 ? GQ_JUDGE_REACHABLE : GQ_JUDGE_POINT;
        const char *role = json_string_value(json_object_get(o, "role"));
        c->role = gq_check_role_of(role);
        if (c->role < 0) c->role = GQ_ROLE_PREDICTION;
        c->verdict = verdict_code(json_string_value(json_object_get(o, "verdict")));
        if (c->verdict < 0)
            return gq_error_set(err, GQ_EINPUT, path, 0, where,
                                "check '%s': verdict must be PASS, FAIL, SKIP or ERROR", c->id);
        json_t *line = json_object_get(o, "line");
        c->line = json_is_integer(line) ? (int)json_integer_value(line) : 0;
        for (int q = 0; q < k->n; q++)
            if (strcmp(k->c[q].id, c->id) == 0)
                return gq_error_set(err, GQ_EINPUT, path, 0, where, "check id '%s' appears twice", c->id);
        switch (c->verdict) {
        case GQ_VERDICT_PASS: k->n_pass++; break;
        case GQ_VERDICT_FAIL: k->n_fail++; break;
        case GQ_VERDICT_SKIP: k->n_skip++; break;
        default: k->n_error++; break;
        }
        k->n++;
    }
    return GQ_OK;
}

static int read_analyses(json_t *an, gq_results *res, const char *path, gq_error *err)
{
    if (!an || json_is_null(an)) return GQ_OK;
    if (!json_is_object(an)) return gq_error_set(err, GQ_EINPUT, path, 0, "analyses", "expected an object");
    const char *aname;
    json_t *a;
    json_object_foreach(an, aname, a) {
        char where[160];
        snprintf(where, sizeof where, "analyses.%.100s", aname);
        if (!json_is_object(a)) return gq_error_set(err, GQ_EINPUT, path, 0, where, "expected an object");
        const char *vname;
        json_t *v;
        json_object_foreach(a, vname, v) {
            /* derived views of modal.* written by results_json.c */
            if (strcmp(aname, "modal") == 0 && (strcmp(vname, "coordinates") == 0 || strcmp(vname, "modes") == 0))
                continue;
            char key[2 * GQ_KEY_LEN];
            snprintf(key, sizeof key, "%s.%s", aname, vname);
            int rc = read_value(res, key, v, path, err);
            if (rc) {
                if (err && rc != GQ_ENOMEM && !err->key[0]) snprintf(err->key, sizeof err->key, "analyses.%.100s", key);
                if (err && !err->file[0]) snprintf(err->file, sizeof err->file, "%.500s", path);
                return rc == GQ_EINTERNAL || rc == GQ_ENUMERIC ? GQ_EINPUT : rc;
            }
        }
    }
    return GQ_OK;
}

int gq_io_read_results(const char *path_in, gq_result_set **out, gq_error *err)
{
    if (!path_in || !out) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_io_read_results: NULL argument");
    *out = NULL;
    char path[1100];
    struct stat st;
    if (stat(path_in, &st) != 0)
        return gq_error_set(err, GQ_EIO, path_in, 0, NULL, "cannot open: %s", strerror(errno));
    if (S_ISDIR(st.st_mode)) {
        int w = snprintf(path, sizeof path, "%s/results.json", path_in);
        if (w < 0 || (size_t)w >= sizeof path) return gq_error_set(err, GQ_EINPUT, path_in, 0, NULL, "path too long");
        if (stat(path, &st) != 0)
            return gq_error_set(err, GQ_EIO, path, 0, NULL, "no results.json in the run folder: %s", strerror(errno));
    } else {
        snprintf(path, sizeof path, "%s", path_in);
    }
    if (!S_ISREG(st.st_mode)) return gq_error_set(err, GQ_EIO, path, 0, NULL, "not a regular file");
    if (st.st_size > GQ_RESULTS_MAX_BYTES)
        return gq_error_set(err, GQ_EINPUT, path, 0, NULL, "file too large (%lld bytes)", (long long)st.st_size);

    FILE *f = fopen(path, "rb");
    if (!f) return gq_error_set(err, GQ_EIO, path, 0, NULL, "cannot open: %s", strerror(errno));
    json_error_t je;
    json_t *root = json_loadf(f, JSON_REJECT_DUPLICATES, &je);
    fclose(f);
    if (!root) return gq_error_set(err, GQ_EINPUT, path, je.line > 0 ? je.line : 0, NULL,
                                   "not valid JSON (column %d): %s", je.column, je.text);
    int rc = GQ_OK;
    gq_result_set *s = calloc(1, sizeof *s);
    if (s) { s->res = gq_results_alloc(); s->checks = calloc(1, sizeof *s->checks); }
    if (!s || !s->res || !s->checks) { rc = gq_error_set(err, GQ_ENOMEM, path, 0, NULL, "out of memory"); goto done; }
    snprintf(s->meta.path, sizeof s->meta.path, "%s", path);
    if (!json_is_object(root)) { rc = gq_error_set(err, GQ_EINPUT, path, 0, NULL, "top level is not an object"); goto done; }
    const char *schema = json_string_value(json_object_get(root, "schema"));
    if (!schema || strncmp(schema, "gearqual-results/", 17) != 0) {
        rc = gq_error_set(err, GQ_EINPUT, path, 0, "schema", "not a gearqual results file (schema '%s', expected gearqual-results/1)",
                          schema ? schema : "(none)");
        goto done;
    }
    if (strcmp(schema, "gearqual-results/1") != 0) {
        rc = gq_error_set(err, GQ_EINPUT, path, 0, "schema", "unsupported schema version '%s' (this build reads gearqual-results/1)", schema);
        goto done;
    }
    snprintf(s->meta.schema, sizeof s->meta.schema, "%s", schema);
    json_t *tool = json_object_get(root, "tool");
    copy_str(s->meta.version, sizeof s->meta.version, json_object_get(tool, "version"));
    copy_str(s->meta.git_commit, sizeof s->meta.git_commit, json_object_get(tool, "git_commit"));
    json_t *cs = json_object_get(root, "case");
    copy_str(s->meta.case_name, sizeof s->meta.case_name, json_object_get(cs, "name"));
    copy_str(s->meta.case_title, sizeof s->meta.case_title, json_object_get(cs, "title"));
    copy_str(s->meta.date_utc, sizeof s->meta.date_utc, json_object_get(json_object_get(root, "run"), "date_utc"));
    copy_str(s->meta.verdict, sizeof s->meta.verdict, json_object_get(root, "verdict"));
    rc = read_analyses(json_object_get(root, "analyses"), s->res, path, err);
    if (!rc) rc = read_checks(json_object_get(root, "checks"), s->checks, path, err);
done:
    json_decref(root);
    if (rc) { gq_result_set_free(s); return rc; }
    *out = s;
    return GQ_OK;
}
