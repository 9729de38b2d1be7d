/*
** calibrate_spec.c -- the [calibration] section of a model.ini (uncertain
** parameters with prior, bounds and prior spread) and the calibration
** targets taken from expected.ini (entries with role = calibration).
**
** This is the named exception of the house rule "no computed result reads a
** reference value": gq_calib_targets_from_expected reads expected.ini
** entries, and only those the case lists in [calibration] targets, each of
** which must say role = calibration so that the report flags it.
** Pure: no I/O.
*/
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_calibrate.h"

static const char *ini_path(const gq_ini *ini) { return ini && ini->path ? ini->path : ""; }

static int sec_line(const gq_ini *ini, const char *sec)
{
    for (int i = 0; i < ini->nsec; i++)
        if (strcmp(ini->sec[i].name, sec) == 0) return ini->sec[i].line;
    return 0;
}

static int entry_line(const gq_ini *ini, const char *sec, const char *key)
{
    const gq_ini_entry *e = gq_ini_find(ini, sec, key);
    return e ? e->line : sec_line(ini, sec);
}

/* Suffixes whose factor to SI is not 1: a calibrated key may not carry them. */
static int bad_suffix(const char *key)
{
    static const char *const suf[] = { "_mm", "_um", "_deg", "_rpm", "_MPa", "_GPa", "_g", NULL };
    size_t n = strlen(key);
    for (int i = 0; suf[i]; i++) {
        size_t m = strlen(suf[i]);
        if (n > m && strcmp(key + n - m, suf[i]) == 0) return 1;
    }
    return 0;
}

static void trim(char *s)
{
    size_t n = strlen(s);
    while (n && isspace((unsigned char)s[n - 1])) s[--n] = 0;
    size_t a = 0;
    while (s[a] && isspace((unsigned char)s[a])) a++;
    if (a) memmove(s, s + a, n - a + 1);
}

/* Split "stage.2.k_sp_planets.3" into section, key, element using the
** sections of ini (longest prefix that is a section). */
static int split_ref(const gq_ini *ini, const char *ref, char *sec, size_t ns, char *key, size_t nk,
                     int *element)
{
    size_t n = strlen(ref);
    *element = -1;
    /* try every '.' from the right as the section/key boundary */
    for (long dot = (long)n - 1; dot > 0; dot--) {
        if (ref[dot] != '.') continue;
        char s[128];
        if ((size_t)dot >= sizeof s) continue;
        memcpy(s, ref, (size_t)dot);
        s[dot] = 0;
        if (!gq_ini_has_section(ini, s)) continue;
        const char *rest = ref + dot + 1;
        char k[128];
        snprintf(k, sizeof k, "%s", rest);
        /* trailing ".N" selects a list element */
        char *last = strrchr(k, '.');
        if (last && last[1]) {
            int digits = 1;
            for (char *q = last + 1; *q; q++)
                if (!isdigit((unsigned char)*q)) digits = 0;
            if (digits) {
                *element = atoi(last + 1) - 1;
                *last = 0;
            }
        }
        size_t ls = strlen(s), lk = strlen(k);
        if (!k[0] || ls >= ns || lk >= nk) return 1;
        memcpy(sec, s, ls + 1);
        memcpy(key, k, lk + 1);
        return 0;
    }
    return 1;
}

int gq_calib_model_value(const gq_ini *ini, const gq_calib_param *p, int k, double *out,
                         gq_error *err)
{
    if (k < 0 || k >= p->nkeys)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "calibration: key index out of range");
    const gq_ini_entry *e = gq_ini_find(ini, p->section[k], p->key[k]);
    char fk[160];
    snprintf(fk, sizeof fk, "%s.%s", p->section[k], p->key[k]);
    if (!e)
        return gq_error_set(err, GQ_EINPUT, ini_path(ini), p->line, fk,
                            "calibration parameter %s: the model has no key %s", p->name, fk);
    const char *s = e->value;
    int want = p->element[k] < 0 ? 0 : p->element[k];
    for (int idx = 0;; idx++) {
        while (*s && (isspace((unsigned char)*s) || *s == ',')) s++;
        if (!*s) break;
        char *end = NULL;
        double v = strtod(s, &end);
        if (end == s || !gq_isfinite(v))
            return gq_error_set(err, GQ_EINPUT, ini_path(ini), e->line, fk,
                                "calibration parameter %s: %s is not a number list", p->name, fk);
        if (idx == want) {
            if (p->element[k] < 0) {
                const char *t = end;
                while (*t && isspace((unsigned char)*t)) t++;
                if (*t)
                    return gq_error_set(err, GQ_EINPUT, ini_path(ini), e->line, fk,
                                        "calibration parameter %s: %s is a list; name one element "
                                        "(%s.N)", p->name, fk, fk);
            }
            *out = v;
            return GQ_OK;
        }
        s = end;
    }
    return gq_error_set(err, GQ_EINPUT, ini_path(ini), e->line, fk,
                        "calibration parameter %s: %s has no element %d", p->name, fk, want + 1);
}

static int parse_param(gq_ini *ini, const char *sec, gq_calib_param *p, gq_error *err)
{
    int rc;
    const char *s = NULL;
    memset(p, 0, sizeof *p);
    snprintf(p->name, sizeof p->name, "%s", sec + strlen("calibration."));
    p->line = sec_line(ini, sec);
    if ((rc = gq_ini_get_str(ini, sec, "parameter", GQ_REQUIRED, NULL, &s, err))) return rc;
    if (strlen(s) >= sizeof p->parameter)
        return gq_error_set(err, GQ_EINPUT, ini_path(ini), entry_line(ini, sec, "parameter"),
                            sec, "parameter list too long");
    snprintf(p->parameter, sizeof p->parameter, "%s", s);
    char buf[256];
    snprintf(buf, sizeof buf, "%s", s);
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        trim(tok);
        if (!tok[0]) continue;
        if (p->nkeys >= GQ_CALIB_MAX_KEYS)
            return gq_error_set(err, GQ_EINPUT, ini_path(ini), entry_line(ini, sec, "parameter"),
                                "parameter", "[%s]: at most %d model keys per parameter", sec,
                                GQ_CALIB_MAX_KEYS);
        int k = p->nkeys;
        if (split_ref(ini, tok, p->section[k], sizeof p->section[k], p->key[k], sizeof p->key[k],
                      &p->element[k]))
            return gq_error_set(err, GQ_EINPUT, ini_path(ini), entry_line(ini, sec, "parameter"),
                                "parameter", "[%s]: '%s' names no section.key of the model", sec, tok);
        if (strncmp(p->section[k], "calibration", 11) == 0)
            return gq_error_set(err, GQ_EINPUT, ini_path(ini), entry_line(ini, sec, "parameter"),
                                "parameter", "[%s]: '%s' is not a model key", sec, tok);
        if (bad_suffix(p->key[k]))
            return gq_error_set(err, GQ_EINPUT, ini_path(ini), entry_line(ini, sec, "parameter"),
                                "parameter", "[%s]: the calibrated key %s.%s must be written in SI "
                                "(no _mm, _um, _deg, _rpm, _MPa, _GPa or _g suffix)", sec,
                                p->section[k], p->key[k]);
        p->nkeys++;
    }
    if (p->nkeys == 0)
        return gq_error_set(err, GQ_EINPUT, ini_path(ini), entry_line(ini, sec, "parameter"),
                            "parameter", "[%s]: empty parameter", sec);
    if ((rc = gq_ini_get_real(ini, sec, "prior", GQ_DIM_NONE, GQ_REQUIRED | GQ_POS, 0, &p->prior, err)))
        return rc;
    if ((rc = gq_ini_get_real(ini, sec, "lower", GQ_DIM_NONE, GQ_REQUIRED | GQ_POS, 0, &p->lower, err)))
        return rc;
    if ((rc = gq_ini_get_real(ini, sec, "upper", GQ_DIM_NONE, GQ_REQUIRED | GQ_POS, 0, &p->upper, err)))
        return rc;
    if ((rc = gq_ini_get_real(ini, sec, "sigma_ln", GQ_DIM_NONE, GQ_REQUIRED | GQ_POS, 0,
                              &p->sigma_ln, err)))
        return rc;
    if (!(p->lower <= p->prior && p->prior <= p->upper))
        return gq_error_set(err, GQ_EINPUT, ini_path(ini), entry_line(ini, sec, "prior"), "prior",
                            "[%s]: need lower <= prior <= upper (got %g, %g, %g)", sec, p->lower,
                            p->prior, p->upper);
    if ((rc = gq_ini_get_str(ini, sec, "unit", 0, "", &s, err))) return rc;
    snprintf(p->unit, sizeof p->unit, "%s", s);
    if ((rc = gq_ini_get_str(ini, sec, "basis", 0, "", &s, err))) return rc;
    snprintf(p->basis, sizeof p->basis, "%s", s);

    for (int k = 0; k < p->nkeys; k++) {
        double v = 0;
        if ((rc = gq_calib_model_value(ini, p, k, &v, err))) return rc;
        if (k == 0) p->value = v;
        else if (fabs(v - p->value) > 1e-9 * fabs(p->value))
            return gq_error_set(err, GQ_EINPUT, ini_path(ini), entry_line(ini, p->section[k], p->key[k]),
                                p->key[k], "calibration parameter %s ties keys of different values "
                                "(%g and %g)", p->name, p->value, v);
    }
    return GQ_OK;
}

int gq_calib_spec_parse(gq_ini *ini, gq_calib_spec *spec, gq_error *err)
{
    memset(spec, 0, sizeof *spec);
    spec->prior_weight = 1.0;
    spec->max_iter = 200;
    spec->tol = 1e-10;
    spec->fd_step = 1e-6;
    spec->seed = 1;
    spec->restart_spread = 1.0;
    spec->refine = 1;
    spec->hop_batch = 4;
    spec->hop_spread = 0.3;
    spec->hop_iter = 100;
    if (!gq_ini_has_section(ini, "calibration")) {
        for (int i = 0; i < ini->nsec; i++)
            if (strncmp(ini->sec[i].name, "calibration.", 12) == 0)
                return gq_error_set(err, GQ_EINPUT, ini_path(ini), ini->sec[i].line, ini->sec[i].name,
                                    "[%s] without a [calibration] section", ini->sec[i].name);
        return GQ_OK;
    }
    spec->present = 1;
    int rc;
    const char *s = NULL;
    const char *sec = "calibration";
    if ((rc = gq_ini_get_str(ini, sec, "targets", GQ_REQUIRED, NULL, &s, err))) return rc;
    snprintf(spec->targets, sizeof spec->targets, "%s", s);
    if ((rc = gq_ini_get_real(ini, sec, "prior_weight", GQ_DIM_NONE, GQ_NONNEG, 1.0,
                              &spec->prior_weight, err)))
        return rc;
    if ((rc = gq_ini_get_int(ini, sec, "max_iter", 0, 0, 100000, 200, &spec->max_iter, err))) return rc;
    if ((rc = gq_ini_get_real(ini, sec, "tol", GQ_DIM_NONE, GQ_POS, 1e-10, &spec->tol, err))) return rc;
    if ((rc = gq_ini_get_real(ini, sec, "fd_step", GQ_DIM_NONE, GQ_POS, 1e-6, &spec->fd_step, err)))
        return rc;
    if (spec->fd_step > 1e-2)
        return gq_error_set(err, GQ_EINPUT, ini_path(ini), entry_line(ini, sec, "fd_step"), "fd_step",
                            "fd_step must be <= 1e-2 (got %g)", spec->fd_step);
    static const char *const yn[] = { "no", "yes", NULL };
    if ((rc = gq_ini_get_choice(ini, sec, "pair_by_mac", 0, yn, 0, &spec->pair_by_mac, err))) return rc;
    if ((rc = gq_ini_get_real(ini, sec, "shape_weight", GQ_DIM_NONE, GQ_NONNEG, 0.0,
                              &spec->shape_weight, err)))
        return rc;
    if ((rc = gq_ini_get_real(ini, sec, "freq_scale", GQ_DIM_NONE, GQ_NONNEG, 0.0,
                              &spec->freq_scale, err)))
        return rc;
    if ((rc = gq_ini_get_int(ini, sec, "restarts", 0, 0, 10000, 0, &spec->restarts, err))) return rc;
    int seed = 1;
    if ((rc = gq_ini_get_int(ini, sec, "seed", 0, 1, 2147483647, 1, &seed, err))) return rc;
    spec->seed = (unsigned)seed;
    if ((rc = gq_ini_get_real(ini, sec, "restart_spread", GQ_DIM_NONE, GQ_POS, 1.0,
                              &spec->restart_spread, err)))
        return rc;
    static const char *const rf[] = { "prior", "best", NULL };
    if ((rc = gq_ini_get_choice(ini, sec, "restart_from", 0, rf, 0, &spec->restart_from_best, err)))
        return rc;
    static const char *const sd[] = { "prior", "box", NULL };
    if ((rc = gq_ini_get_choice(ini, sec, "start_design", 0, sd, 0, &spec->start_design_box, err)))
        return rc;
    if ((rc = gq_ini_get_int(ini, sec, "screen_iter", 0, 0, 100000, 0, &spec->screen_iter, err))) return rc;
    if ((rc = gq_ini_get_int(ini, sec, "refine", 0, 1, 10000, 1, &spec->refine, err))) return rc;
    static const char *const spn[] = { "order", "mac", NULL };
    if ((rc = gq_ini_get_choice(ini, sec, "screen_pairing", 0, spn, 0, &spec->screen_by_mac, err)))
        return rc;
    if ((rc = gq_ini_get_int(ini, sec, "hops", 0, 0, 100000, 0, &spec->hops, err))) return rc;
    if ((rc = gq_ini_get_int(ini, sec, "hop_batch", 0, 1, 10000, 4, &spec->hop_batch, err))) return rc;
    if ((rc = gq_ini_get_real(ini, sec, "hop_spread", GQ_DIM_NONE, GQ_POS, 0.3, &spec->hop_spread, err)))
        return rc;
    if ((rc = gq_ini_get_int(ini, sec, "hop_iter", 0, 1, 100000, 100, &spec->hop_iter, err))) return rc;
    static const char *const hb[] = { "all", "stage", NULL };
    if ((rc = gq_ini_get_choice(ini, sec, "hop_blocks", 0, hb, 0, &spec->hop_blocks, err))) return rc;
    static const char *const hc[] = { "no", "yes", NULL };
    if ((rc = gq_ini_get_choice(ini, sec, "hop_chains", 0, hc, 0, &spec->hop_chains, err))) return rc;
    if ((rc = gq_ini_get_str(ini, sec, "status", 0, "", &s, err))) return rc;
    snprintf(spec->status, sizeof spec->status, "%s", s);

    for (int i = 0; i < ini->nsec; i++) {
        const char *name = ini->sec[i].name;
        if (strncmp(name, "calibration.", 12) != 0) continue;
        if (spec->n >= GQ_CALIB_MAX_PARAMS)
            return gq_error_set(err, GQ_EINPUT, ini_path(ini), ini->sec[i].line, name,
                                "more than %d calibration parameters", GQ_CALIB_MAX_PARAMS);
        if (!name[12])
            return gq_error_set(err, GQ_EINPUT, ini_path(ini), ini->sec[i].line, name,
                                "[calibration.] needs a parameter name");
        if ((rc = parse_param(ini, name, &spec->p[spec->n], err))) return rc;
        /* one model key, one parameter */
        const gq_calib_param *a = &spec->p[spec->n];
        for (int j = 0; j < spec->n; j++)
            for (int ka = 0; ka < a->nkeys; ka++)
                for (int kb = 0; kb < spec->p[j].nkeys; kb++)
                    if (strcmp(a->section[ka], spec->p[j].section[kb]) == 0 &&
                        strcmp(a->key[ka], spec->p[j].key[kb]) == 0 &&
                        (a->element[ka] == spec->p[j].element[kb] || a->element[ka] < 0 ||
                         spec->p[j].element[kb] < 0))
                        return gq_error_set(err, GQ_EINPUT, ini_path(ini), a->line, name,
                                            "[%s] and [calibration.%s] update the same key %s.%s",
                                            name, spec->p[j].name, a->section[ka], a->key[ka]);
        spec->n++;
    }
    /* the posterior written by gearqual calibrate */
    const char *ps = "calibration_posterior";
    if (gq_ini_has_section(ini, ps)) {
        if ((rc = gq_ini_get_str(ini, ps, "basis", 0, "", &s, err))) return rc;
        int n = spec->n;
        for (int i = 0; i < n; i++) {
            char key[96];
            snprintf(key, sizeof key, "cov_ln.%s", spec->p[i].name);
            int got = 0;
            if ((rc = gq_ini_get_reals(ini, ps, key, GQ_DIM_NONE, GQ_REQUIRED, n,
                                       spec->cov_ln + (size_t)i * n, &got, err)))
                return rc;
            if (got != n)
                return gq_error_set(err, GQ_EINPUT, ini_path(ini), entry_line(ini, ps, key), key,
                                    "[%s] %s needs %d values (one per parameter), got %d", ps, key, n, got);
            if (!(spec->cov_ln[(size_t)i * n + i] > 0))
                return gq_error_set(err, GQ_EINPUT, ini_path(ini), entry_line(ini, ps, key), key,
                                    "[%s] %s: the variance (element %d) must be > 0", ps, key, i + 1);
        }
        spec->has_cov = 1;
    }
    return GQ_OK;
}

/* 1 when id is in the comma/blank list. */
static int listed(const char *list, const char *id)
{
    size_t n = strlen(id);
    const char *s = list;
    while (*s) {
        while (*s && (*s == ',' || isspace((unsigned char)*s))) s++;
        const char *b = s;
        while (*s && *s != ',' && !isspace((unsigned char)*s)) s++;
        if ((size_t)(s - b) == n && strncmp(b, id, n) == 0) return 1;
    }
    return 0;
}

static int grow(gq_calib_target **t, int *cap, int n)
{
    if (n < *cap) return 0;
    int nc = *cap ? 2 * *cap : 64;
    gq_calib_target *q = realloc(*t, (size_t)nc * sizeof *q);
    if (!q) return 1;
    *t = q;
    *cap = nc;
    return 0;
}

int gq_calib_targets_from_expected(const gq_expected *x, const gq_calib_spec *spec,
                                   gq_calib_target **out, int *n_out, gq_error *err)
{
    *out = NULL;
    *n_out = 0;
    const char *file = x && x->path[0] ? x->path : "expected.ini";
    if (!x || !spec->present)
        return gq_error_set(err, GQ_EINPUT, file, 0, "calibration.targets",
                            "the case has no [calibration] section");
    gq_calib_target *t = NULL;
    int n = 0, cap = 0;
    /* every listed id must exist */
    {
        char buf[512];
        snprintf(buf, sizeof buf, "%s", spec->targets);
        char *save = NULL;
        for (char *tok = strtok_r(buf, ", \t", &save); tok; tok = strtok_r(NULL, ", \t", &save)) {
            int found = 0;
            for (int i = 0; i < x->n; i++)
                if (strcmp(x->e[i].id, tok) == 0) found = 1;
            if (!found)
                return gq_error_set(err, GQ_EINPUT, file, 0, "calibration.targets",
                                    "calibration target '%s' is not an entry of %s", tok, file);
        }
    }
    for (int i = 0; i < x->n; i++) {
        const gq_expected_entry *e = &x->e[i];
        if (!listed(spec->targets, e->id)) continue;
        if (e->role != GQ_ROLE_CALIBRATION) {
            free(t);
            return gq_error_set(err, GQ_EINPUT, file, e->line, e->id,
                                "[%s] is a calibration target but says role = prediction; say "
                                "role = calibration so the report flags it", e->id);
        }
        if (strcmp(e->kind_name, "freqset") == 0) {
            for (int k = 0; k < e->nval; k++) {
                if (grow(&t, &cap, n)) goto nomem;
                gq_calib_target *q = &t[n++];
                memset(q, 0, sizeof *q);
                snprintf(q->id, sizeof q->id, "%.80s.f%02d", e->id, (k + 1) % 1000);
                q->order = k;
                q->f_hz = e->values[k];
                q->rel_scale = spec->freq_scale > 0 ? spec->freq_scale : (e->rel_tol > 0 ? e->rel_tol : 0.01);
                q->group = k;
                q->group_size = 1;
                for (int a = 0; a < e->npairs; a++)
                    if (k >= e->pairs[a][0] && k <= e->pairs[a][1]) {
                        q->group = e->pairs[a][0];
                        q->group_size = e->pairs[a][1] - e->pairs[a][0] + 1;
                    }
                if (!(q->f_hz > 0)) {
                    free(t);
                    return gq_error_set(err, GQ_EINPUT, file, e->line, e->id,
                                        "[%s]: a 0 Hz value cannot be a calibration target", e->id);
                }
            }
        } else if (strcmp(e->kind_name, "scalar") == 0 &&
                   strcmp(e->quantity, "modal.frequencies_hz") == 0 && e->row >= 0) {
            if (grow(&t, &cap, n)) goto nomem;
            gq_calib_target *q = &t[n++];
            memset(q, 0, sizeof *q);
            snprintf(q->id, sizeof q->id, "%s", e->id);
            q->order = e->row;
            q->f_hz = e->values[0];
            q->rel_scale = spec->freq_scale > 0 ? spec->freq_scale : (e->rel_tol > 0 ? e->rel_tol : 0.01);
            q->group = e->row;
            q->group_size = 1;
        } else if (strcmp(e->kind_name, "mac") == 0 || strcmp(e->kind_name, "subspace") == 0) {
            continue; /* shapes are attached below */
        } else {
            free(t);
            return gq_error_set(err, GQ_EINPUT, file, e->line, e->id,
                                "[%s] (kind %s, quantity %s) cannot be a calibration target: use a "
                                "freqset, a scalar on modal.frequencies_hz with row, or a mac entry",
                                e->id, e->kind_name, e->quantity);
        }
    }
    /* shapes of listed mac entries */
    for (int i = 0; i < x->n; i++) {
        const gq_expected_entry *e = &x->e[i];
        if (!listed(spec->targets, e->id) || strcmp(e->kind_name, "mac") != 0) continue;
        int best = -1;
        for (int k = 0; k < n; k++) {
            if (e->mode >= 0) {
                if (t[k].order == e->mode) best = k;
            } else if (best < 0 || fabs(t[k].f_hz - e->near_hz) < fabs(t[best].f_hz - e->near_hz)) {
                best = k;
            }
        }
        if (best < 0) {
            free(t);
            return gq_error_set(err, GQ_EINPUT, file, e->line, e->id,
                                "[%s]: no calibration frequency target to attach this shape to", e->id);
        }
        t[best].shape = e->values;
        t[best].shape_n = e->nval;
    }
    /* shape_a and shape_b of listed subspace entries: on the two members of
    ** the target pair nearest near_hz (compared with the computed pair's plane) */
    for (int i = 0; i < x->n; i++) {
        const gq_expected_entry *e = &x->e[i];
        if (!listed(spec->targets, e->id) || strcmp(e->kind_name, "subspace") != 0) continue;
        int best = -1;
        for (int k = 0; k + 1 < n; k++)
            if (t[k].group_size == 2 && t[k].group == t[k].order && t[k + 1].group == t[k].group &&
                (best < 0 || fabs(t[k].f_hz - e->near_hz) < fabs(t[best].f_hz - e->near_hz)))
                best = k;
        if (best < 0 || !e->values_b) {
            free(t);
            return gq_error_set(err, GQ_EINPUT, file, e->line, e->id,
                                "[%s]: no calibration target pair to attach these shapes to", e->id);
        }
        t[best].shape = e->values;
        t[best].shape_n = e->nval;
        t[best + 1].shape = e->values_b;
        t[best + 1].shape_n = e->nval;
    }
    if (n == 0) {
        free(t);
        return gq_error_set(err, GQ_EINPUT, file, 0, "calibration.targets",
                            "no calibration target frequencies in '%s'", spec->targets);
    }
    *out = t;
    *n_out = n;
    return GQ_OK;
nomem:
    free(t);
    return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
}
