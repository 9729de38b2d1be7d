/*
** calibrate_case.c -- calibration of a case: connects the LM core
** (calibrate.c) to the case reader and the model.
**
** The model is evaluated exactly as `gearqual run` evaluates it: a private
** copy of the case's model.ini receives each trial value in the text of the
** calibrated keys, then gq_case_parse -> gq_model_build -> K = Kb + Kg
** (gq_model_stiffness, the stiffness the modal analysis solves with, eq. 16)
** and M. Working on the ini level means any model key can be calibrated,
** including keys that enter the model through derived quantities. Pure: no
** I/O.
*/
#include <ctype.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_calibrate.h"
#include "gq_case.h"
#include "gq_model.h"

#include <lapacke.h>
#include <omp.h>

#include "gq_modal.h"

typedef struct case_ctx {
    gq_ini *ini;              /* private copy */
    const char *casedir;
    const gq_calib_spec *spec;
    int entry[GQ_CALIB_MAX_PARAMS][GQ_CALIB_MAX_KEYS]; /* index of each key's entry in ini */
    int ndof;
} case_ctx;

static gq_ini *ini_copy(const gq_ini *src, gq_error *err)
{
    gq_ini *d = gq_ini_alloc(src->path ? src->path : "");
    if (!d) {
        gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        return NULL;
    }
    for (int i = 0; i < src->nsec; i++)
        if (gq_ini_add_section(d, src->sec[i].name, src->sec[i].line, err)) {
            gq_ini_free(d);
            return NULL;
        }
    for (int i = 0; i < src->n; i++)
        if (gq_ini_add(d, src->e[i].section, src->e[i].key, src->e[i].value, src->e[i].line, err)) {
            gq_ini_free(d);
            return NULL;
        }
    return d;
}

/* Replace element el (or the whole value when el < 0) of orig by v. */
static char *format_value(const char *orig, int el, double v)
{
    char num[40];
    snprintf(num, sizeof num, "%.17g", v);
    if (el < 0) {
        char *s = malloc(strlen(num) + 1);
        if (s) strcpy(s, num);
        return s;
    }
    size_t cap = strlen(orig) + 64;
    char *s = malloc(cap);
    if (!s) return NULL;
    size_t o = 0;
    const char *p = orig;
    for (int idx = 0;; idx++) {
        while (*p && (isspace((unsigned char)*p) || *p == ',')) p++;
        if (!*p) break;
        const char *b = p;
        while (*p && !isspace((unsigned char)*p) && *p != ',') p++;
        const char *tok = idx == el ? num : b;
        size_t len = idx == el ? strlen(num) : (size_t)(p - b);
        if (o + len + 3 >= cap) {
            free(s);
            return NULL;
        }
        if (idx) {
            s[o++] = ',';
            s[o++] = ' ';
        }
        memcpy(s + o, tok, len);
        o += len;
    }
    s[o] = 0;
    return s;
}

/* Standard normal deviate (xorshift64* + Box-Muller); deterministic. */
static double uniform01(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    uint64_t v = *s * 0x2545F4914F6CDD1Dull;
    return ((double)(v >> 11) + 0.5) / 9007199254740992.0;
}

static double gauss(uint64_t *s)
{
    double u = uniform01(s), v = uniform01(s);
    return sqrt(-2.0 * log(u)) * cos(2.0 * GQ_PI * v);
}

static int apply(case_ctx *cx, const double *p, gq_error *err)
{
    for (int i = 0; i < cx->spec->n; i++) {
        const gq_calib_param *q = &cx->spec->p[i];
        for (int k = 0; k < q->nkeys; k++) {
            gq_ini_entry *e = &cx->ini->e[cx->entry[i][k]];
            /* lists: other elements may be calibrated by other parameters;
            ** start from the current text of the entry */
            char *v = format_value(q->element[k] < 0 ? "" : e->value, q->element[k], p[i]);
            if (!v) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
            free(e->value);
            e->value = v;
        }
    }
    return GQ_OK;
}

static int build(case_ctx *cx, const double *p, gq_model **out, gq_error *err)
{
    int rc = apply(cx, p, err);
    if (rc) return rc;
    gq_case *c = NULL;
    if ((rc = gq_case_parse(cx->ini, cx->casedir, &c, err))) return rc;
    rc = gq_model_build(c, out, err);
    gq_case_free(c);
    return rc;
}

static int eval_case(void *ctx, const double *p, double *M, double *K, gq_error *err)
{
    case_ctx *cx = ctx;
    gq_model *m = NULL;
    int rc = build(cx, p, &m, err);
    if (rc) return rc;
    if (m->ndof != cx->ndof) {
        gq_model_free(m);
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL,
                            "calibration: the model changed size during calibration");
    }
    memcpy(M, m->M, (size_t)m->ndof * (size_t)m->ndof * sizeof(double));
    gq_model_stiffness(m, K);
    gq_model_free(m);
    return GQ_OK;
}

static int ctx_init(case_ctx *cx, const gq_ini *ini, const char *casedir, const gq_calib_spec *spec,
                    gq_error *err)
{
    memset(cx, 0, sizeof *cx);
    cx->casedir = casedir;
    cx->spec = spec;
    cx->ini = ini_copy(ini, err);
    if (!cx->ini) return err && err->code ? err->code : GQ_ENOMEM;
    for (int i = 0; i < spec->n; i++) {
        const gq_calib_param *q = &spec->p[i];
        for (int k = 0; k < q->nkeys; k++) {
            const gq_ini_entry *e = gq_ini_find(cx->ini, q->section[k], q->key[k]);
            if (!e)
                return gq_error_set(err, GQ_EINPUT, ini->path, q->line, q->name,
                                    "calibration parameter %s: the model has no key %s.%s", q->name,
                                    q->section[k], q->key[k]);
            cx->entry[i][k] = (int)(e - cx->ini->e);
        }
    }
    return GQ_OK;
}

/* One search: a private problem (its own model copy) per thread. */
typedef struct search {
    const gq_calib_spec *spec;
    const gq_calib_target *tgt;
    int n_tgt, ndof, nthr;
    case_ctx *cx;            /* nthr */
    gq_calib_progress_fn progress;
    void *pctx;
    int stop;                /* set when the callback asked to stop */
    double best_cost;
    int done_in_stage;
} search;

static void problem_of(const search *se, int thr, const double *p_start, int max_iter, int by_mac,
                       gq_calib_problem *pb)
{
    const gq_calib_spec *spec = se->spec;
    memset(pb, 0, sizeof *pb);
    pb->n_par = spec->n;
    pb->par = spec->p;
    pb->p_start = p_start;
    pb->ndof = se->ndof;
    pb->n_tgt = se->n_tgt;
    pb->tgt = se->tgt;
    pb->prior_weight = spec->prior_weight;
    pb->max_iter = max_iter;
    pb->tol = spec->tol;
    pb->fd_step = spec->fd_step;
    pb->pair_by_mac = by_mac;
    pb->shape_weight = spec->shape_weight;
    pb->eval = eval_case;
    pb->ctx = &se->cx[thr];
}

/* Run LM from each of the ns starts (ns x n_par, row-major) with max_iter
** iterations, in parallel; out[s] receives each result (NULL where the model
** was singular or the stage was stopped). Deterministic: start s depends on
** its start point only. */
static int run_stage(search *se, const char *stage, const double *starts, int ns, int max_iter,
                     int by_mac, gq_calib_result **out, gq_error *err)
{
    int rc = GQ_OK;
    se->done_in_stage = 0;
    for (int s = 0; s < ns; s++) out[s] = NULL;
#pragma omp parallel for schedule(dynamic, 1) num_threads(se->nthr)
    for (int s = 0; s < ns; s++) {
        int stop, bad;
#pragma omp atomic read
        stop = se->stop;
#pragma omp atomic read
        bad = rc;
        if (stop || bad) continue;
        int thr = omp_get_thread_num();
        gq_calib_problem pb;
        problem_of(se, thr, starts + (size_t)s * se->spec->n, max_iter, by_mac, &pb);
        gq_calib_result *r = gq_calib_result_alloc(se->spec->n, se->n_tgt, se->ndof);
        gq_error e2;
        gq_error_clear(&e2);
        int rc2 = r ? gq_calibrate_solve(&pb, r, &e2)
                    : gq_error_set(&e2, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        if (rc2 == GQ_ENUMERIC) { /* a start where the model is singular: skipped */
            gq_calib_result_free(r);
            r = NULL;
        } else if (rc2) {
            gq_calib_result_free(r);
            r = NULL;
#pragma omp critical(gq_calib_err)
            {
                if (!rc) {
                    rc = rc2;
                    if (err) *err = e2;
                }
            }
        }
        out[s] = r;
#pragma omp critical(gq_calib_progress)
        {
            se->done_in_stage++;
            if (r && r->cost < se->best_cost) se->best_cost = r->cost;
            if (se->progress) {
                gq_calib_progress pr = { stage, se->done_in_stage, ns, r ? r->cost : NAN, se->best_cost };
                if (se->progress(se->pctx, &pr)) se->stop = 1;
            }
        }
    }
    return rc;
}

/* Index of the least cost (lowest index among equals), -1 when none. */
static int best_of(gq_calib_result *const *r, int n)
{
    int b = -1;
    for (int s = 0; s < n; s++)
        if (r[s] && (b < 0 || r[s]->cost < r[b]->cost)) b = s;
    return b;
}

static void free_all(gq_calib_result **r, int n)
{
    for (int s = 0; s < n; s++) {
        gq_calib_result_free(r[s]);
        r[s] = NULL;
    }
}

/* The stage N of a parameter whose keys are all in [stage.N], else 0 (shared). */
static int param_stage(const gq_calib_param *q)
{
    int st = -1;
    for (int k = 0; k < q->nkeys; k++) {
        int n = 0;
        if (strncmp(q->section[k], "stage.", 6) != 0 || sscanf(q->section[k] + 6, "%d", &n) != 1 || n < 1)
            return 0;
        if (st >= 0 && n != st) return 0;
        st = n;
    }
    return st > 0 ? st : 0;
}

/* Starts of the screening stage (row 0: the given start). */
static void design(const gq_calib_spec *spec, const double *p_first, int ns, uint64_t *state,
                   double *starts)
{
    int np = spec->n;
    for (int i = 0; i < np; i++) starts[i] = p_first ? p_first[i] : spec->p[i].prior;
    int nd = ns - 1;
    if (nd <= 0) return;
    int *perm = malloc((size_t)nd * sizeof(int));
    for (int i = 0; i < np; i++) {
        const gq_calib_param *q = &spec->p[i];
        if (spec->start_design_box && perm) {
            /* Latin hypercube: one start in each of nd strata of ln p per parameter */
            for (int s = 0; s < nd; s++) perm[s] = s;
            for (int s = nd - 1; s > 0; s--) {
                int j = (int)(uniform01(state) * (s + 1));
                if (j > s) j = s;
                int t = perm[s];
                perm[s] = perm[j];
                perm[j] = t;
            }
            double lo = log(q->lower), hi = log(q->upper);
            for (int s = 0; s < nd; s++)
                starts[(size_t)(s + 1) * np + i] = exp(lo + (hi - lo) * (perm[s] + uniform01(state)) / nd);
        } else {
            for (int s = 0; s < nd; s++) {
                double v = exp(log(q->prior) + spec->restart_spread * q->sigma_ln * gauss(state));
                starts[(size_t)(s + 1) * np + i] = fmin(fmax(v, q->lower), q->upper);
            }
        }
    }
    free(perm);
}

int gq_calibrate_case_search(const gq_ini *ini, const char *casedir, const gq_calib_spec *spec,
                             const gq_calib_target *tgt, int n_tgt, const double *p_start,
                             gq_calib_progress_fn progress, void *pctx, gq_calib_result **out,
                             gq_error *err)
{
    *out = NULL;
    if (!spec->present || spec->n == 0)
        return gq_error_set(err, GQ_EINPUT, ini->path, 0, "calibration",
                            "the case has no calibration parameters ([calibration.NAME] sections)");
    int np = spec->n, rc = GQ_OK;
    search se;
    memset(&se, 0, sizeof se);
    se.spec = spec;
    se.tgt = tgt;
    se.n_tgt = n_tgt;
    se.progress = progress;
    se.pctx = pctx;
    se.best_cost = INFINITY;
    se.nthr = omp_get_max_threads();
    if (se.nthr < 1) se.nthr = 1;
    int n_screen = 1 + spec->restarts;
    int n_refine = spec->refine > 0 ? spec->refine : 1;
    int hop_batch = spec->hop_batch > 0 ? spec->hop_batch : 4;
    int nslot = n_screen > hop_batch ? n_screen : hop_batch;
    uint64_t state = 0x9E3779B97F4A7C15ull ^ (uint64_t)spec->seed;
    gq_calib_result *best = NULL;
    gq_calib_result **rs = gq_calloc((size_t)nslot, sizeof *rs);
    double *starts = gq_calloc((size_t)nslot * (size_t)np, sizeof(double));
    int *order = gq_calloc((size_t)nslot, sizeof(int));
    double *head = gq_calloc((size_t)hop_batch * (size_t)np, sizeof(double));
    double *head_cost = gq_calloc((size_t)hop_batch, sizeof(double));
    int *head_from = gq_calloc((size_t)hop_batch, sizeof(int));
    int nhead = 0;
    se.cx = gq_calloc((size_t)se.nthr, sizeof *se.cx);
    if (!rs || !starts || !order || !se.cx || !head || !head_cost || !head_from) {
        rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        goto done;
    }
    for (int t = 0; t < se.nthr && !rc; t++) rc = ctx_init(&se.cx[t], ini, casedir, spec, err);
    if (rc) goto done;
    {   /* size of the model, at the priors */
        for (int i = 0; i < np; i++) starts[i] = spec->p[i].prior;
        gq_model *m = NULL;
        if ((rc = build(&se.cx[0], starts, &m, err))) goto done;
        se.ndof = m->ndof;
        for (int t = 0; t < se.nthr; t++) se.cx[t].ndof = m->ndof;
        gq_model_free(m);
    }
    int total = 0;

    /* screen */
    design(spec, p_start, n_screen, &state, starts);
    int it_screen = spec->screen_iter > 0 ? spec->screen_iter : spec->max_iter;
    int mac0 = spec->screen_by_mac ? 1 : spec->pair_by_mac;
    if ((rc = run_stage(&se, "screen", starts, n_screen, it_screen, mac0, rs, err))) goto done;
    total += n_screen;
    if (best_of(rs, n_screen) < 0) {
        rc = gq_error_set(err, GQ_ENUMERIC, NULL, 0, NULL,
                          "calibration: the model is singular at every start");
        goto done;
    }
    /* refine: the n_refine best, continued (when screening was short) */
    int first_best = best_of(rs, n_screen);
    if (spec->screen_iter > 0 && spec->screen_iter < spec->max_iter && !se.stop) {
        int nr = 0;
        for (int s = 0; s < n_screen; s++) if (rs[s]) order[nr++] = s;
        /* stable selection of the n_refine least costs */
        for (int a = 0; a < nr; a++)
            for (int b = a + 1; b < nr; b++)
                if (rs[order[b]]->cost < rs[order[a]]->cost) {
                    int t = order[a];
                    order[a] = order[b];
                    order[b] = t;
                }
        if (nr > n_refine) nr = n_refine;
        double *st2 = gq_calloc((size_t)nr * (size_t)np, sizeof(double));
        gq_calib_result **r2 = gq_calloc((size_t)nr, sizeof *r2);
        if (!st2 || !r2) {
            free(st2);
            free(r2);
            rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
            goto done;
        }
        for (int a = 0; a < nr; a++) memcpy(st2 + (size_t)a * np, rs[order[a]]->p, (size_t)np * sizeof(double));
        rc = run_stage(&se, "refine", st2, nr, spec->max_iter, mac0, r2, err);
        total += nr;
        if (!rc && mac0 != spec->pair_by_mac && !se.stop) {
            /* the screening paired the shape targets by MAC (each pulls the
            ** computed mode of its family to its frequency); the same points
            ** are now fitted with the check's pairing (by order) */
            int nk = 0;
            for (int a = 0; a < nr; a++)
                if (r2[a]) memcpy(st2 + (size_t)nk++ * np, r2[a]->p, (size_t)np * sizeof(double));
            free_all(r2, nr);
            rc = run_stage(&se, "by order", st2, nk, spec->max_iter, spec->pair_by_mac, r2, err);
            total += nk;
            nr = nk;
            for (int a = 0; a < nr; a++) order[a] = a; /* start numbers below refer to these */
            first_best = -1;
        }
        /* chain heads for hop_chains: the refined points, least cost first */
        for (int a = 0; a < nr && nhead < hop_batch && !rc; a++) {
            int bb = -1;
            for (int c = 0; c < nr; c++) {
                int taken = 0;
                for (int u = 0; u < nhead; u++) taken |= head_from[u] == c;
                if (r2[c] && !taken && (bb < 0 || r2[c]->cost < r2[bb]->cost)) bb = c;
            }
            if (bb < 0) break;
            memcpy(head + (size_t)nhead * np, r2[bb]->p, (size_t)np * sizeof(double));
            head_from[nhead] = bb;
            head_cost[nhead++] = r2[bb]->cost;
        }
        int b2 = best_of(r2, nr);
        if (!rc && b2 >= 0 && (first_best < 0 || r2[b2]->cost < rs[first_best]->cost)) {
            best = r2[b2];
            r2[b2] = NULL;
            best->best_start = order[b2];
        }
        free_all(r2, nr);
        free(r2);
        free(st2);
        if (rc) goto done;
    }
    if (!best && first_best < 0) {
        rc = gq_error_set(err, GQ_ENUMERIC, NULL, 0, NULL,
                          "calibration: the model is singular at every refined point");
        goto done;
    }
    if (!best) {
        best = rs[first_best];
        rs[first_best] = NULL;
        best->best_start = first_best;
    }
    free_all(rs, n_screen);

    /* hop: rounds of hop_batch perturbations of the best so far */
    int improved = 0;
    int block[GQ_CALIB_MAX_PARAMS], nblk = 0;
    for (int i = 0; i < np; i++) {
        block[i] = param_stage(&spec->p[i]);
        if (block[i] > nblk) nblk = block[i];
    }
    if (!spec->hop_blocks) nblk = 0;
    /* hop_chains: hop_batch greedy chains, each from its own refined point
    ** (heads); otherwise every start of a round hops from the best so far */
    if (!spec->hop_chains || nhead == 0) {
        nhead = 1;
        memcpy(head, best->p, (size_t)np * sizeof(double));
        head_cost[0] = best->cost;
    }
    for (int c = nhead; c < hop_batch; c++) { /* fewer refined points than chains: the best */
        memcpy(head + (size_t)c * np, head, (size_t)np * sizeof(double));
        head_cost[c] = head_cost[0];
    }
    for (int h = 0; h < spec->hops && !se.stop; h++) {
        for (int s = 0; s < hop_batch; s++) {
            /* hop_blocks = stage: the stages in turn, each hop one stage and the shared parameters */
            int blk = nblk > 0 ? 1 + (h * hop_batch + s) % nblk : 0;
            const double *from = spec->hop_chains ? head + (size_t)s * np : best->p;
            for (int i = 0; i < np; i++) {
                const gq_calib_param *q = &spec->p[i];
                double z = gauss(&state); /* drawn for every parameter: the sequence does not depend on blocks */
                double v = from[i];
                if (!blk || block[i] == 0 || block[i] == blk)
                    v = exp(log(from[i]) + spec->hop_spread * q->sigma_ln * z);
                starts[(size_t)s * np + i] = fmin(fmax(v, q->lower), q->upper);
            }
        }
        char stage[32];
        snprintf(stage, sizeof stage, "hop %d/%d", h + 1, spec->hops);
        if ((rc = run_stage(&se, stage, starts, hop_batch, spec->hop_iter > 0 ? spec->hop_iter : 100,
                            spec->pair_by_mac, rs, err)))
            goto done;
        if (spec->hop_chains)
            for (int c = 0; c < hop_batch; c++)
                if (rs[c] && rs[c]->cost < head_cost[c]) {
                    memcpy(head + (size_t)c * np, rs[c]->p, (size_t)np * sizeof(double));
                    head_cost[c] = rs[c]->cost;
                }
        int b = best_of(rs, hop_batch);
        if (b >= 0 && rs[b]->cost < best->cost) {
            int bs = n_screen + h * hop_batch + b;
            gq_calib_result_free(best);
            best = rs[b];
            rs[b] = NULL;
            best->best_start = bs;
            improved = 1;
        }
        total += hop_batch;
        free_all(rs, hop_batch);
    }
    /* polish: the best point continued to max_iter */
    if (improved && !se.stop) {
        memcpy(starts, best->p, (size_t)np * sizeof(double));
        if ((rc = run_stage(&se, "polish", starts, 1, spec->max_iter, spec->pair_by_mac, rs, err))) goto done;
        total += 1;
        if (rs[0] && rs[0]->cost <= best->cost) {
            rs[0]->best_start = best->best_start;
            gq_calib_result_free(best);
            best = rs[0];
            rs[0] = NULL;
        }
        free_all(rs, 1);
    }
    /* the prior-point summary of the result is that of the first run */
    best->n_starts = total;
    best->stopped = se.stop;
    *out = best;
    best = NULL;
done:
    if (rs) free_all(rs, nslot);
    free(rs);
    gq_calib_result_free(best);
    free(starts);
    free(order);
    free(head);
    free(head_cost);
    free(head_from);
    if (se.cx)
        for (int t = 0; t < se.nthr; t++) gq_ini_free(se.cx[t].ini);
    free(se.cx);
    return rc;
}

int gq_calibrate_case(const gq_ini *ini, const char *casedir, const gq_calib_spec *spec,
                      const gq_calib_target *tgt, int n_tgt, const double *p_start,
                      gq_calib_result **out, gq_error *err)
{
    if (spec->restart_from_best && spec->restarts > 0 && spec->hops == 0) {
        /* restart_from = best: the restarts are basin-hopping rounds of one
        ** start each around the best so far, at restart_spread */
        gq_calib_spec *s2 = malloc(sizeof *s2);
        if (!s2) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
        *s2 = *spec;
        s2->hops = spec->restarts;
        s2->hop_batch = 1;
        s2->hop_spread = spec->restart_spread;
        s2->hop_iter = spec->max_iter;
        s2->restarts = 0;
        int rc = gq_calibrate_case_search(ini, casedir, s2, tgt, n_tgt, p_start, NULL, NULL, out, err);
        free(s2);
        return rc;
    }
    return gq_calibrate_case_search(ini, casedir, spec, tgt, n_tgt, p_start, NULL, NULL, out, err);
}

/* ------------------------------------------------------------------ */
/* Frequency sensitivities at the model's values, for the input
** uncertainty of frequency predictions (first order; the response is smooth
** away from crossings). Central differences of K and M (relative step
** 1e-5) in each parameter, d lambda_j = phi_j^T (dK - lambda_j dM) phi_j
** (Fox & Kapoor 1968; the mean over a repeated-root group), and the
** numerical uncertainty of each eigenvalue from its residual: with M
** diagonal (lumped) and phi mass-normalised, |d lambda| <= ||K phi - lambda
** M phi||_(M^-1) (Parlett 1998, thm. 15.9.1 for the pencil). */
int gq_calib_case_freq_sens(const gq_ini *ini, const char *casedir, const gq_calib_spec *spec,
                            int *ndof_out, double **f_out, double **dlnf_out, double **unum_out,
                            gq_error *err)
{
    *f_out = *dlnf_out = *unum_out = NULL;
    *ndof_out = 0;
    int np = spec->n, rc = GQ_OK;
    if (np <= 0) return gq_error_set(err, GQ_EINPUT, NULL, 0, NULL, "no calibration parameters");
    case_ctx cx;
    if ((rc = ctx_init(&cx, ini, casedir, spec, err))) {
        gq_ini_free(cx.ini);
        return rc;
    }
    double *p = gq_calloc((size_t)np, sizeof(double));
    gq_model *m = NULL;
    double *M = NULL, *K = NULL, *Mw = NULL, *Kw = NULL, *lam = NULL, *Kp = NULL, *Mp = NULL,
           *Km = NULL, *Mm = NULL, *f = NULL, *dl = NULL, *un = NULL, *tmp = NULL;
    int n = 0;
    if (!p) goto nomem;
    for (int i = 0; i < np; i++) p[i] = spec->p[i].value;
    if ((rc = build(&cx, p, &m, err))) goto done;
    n = m->ndof;
    cx.ndof = n;
    size_t nn = (size_t)n * (size_t)n;
    M = gq_calloc(nn, sizeof(double));
    K = gq_calloc(nn, sizeof(double));
    Mw = gq_calloc(nn, sizeof(double));
    Kw = gq_calloc(nn, sizeof(double));
    Kp = gq_calloc(nn, sizeof(double));
    Mp = gq_calloc(nn, sizeof(double));
    Km = gq_calloc(nn, sizeof(double));
    Mm = gq_calloc(nn, sizeof(double));
    lam = gq_calloc((size_t)n, sizeof(double));
    f = gq_calloc((size_t)n, sizeof(double));
    un = gq_calloc((size_t)n, sizeof(double));
    tmp = gq_calloc((size_t)n, sizeof(double));
    dl = gq_calloc((size_t)n * (size_t)np, sizeof(double));
    if (!M || !K || !Mw || !Kw || !Kp || !Mp || !Km || !Mm || !lam || !f || !un || !tmp || !dl) goto nomem;
    memcpy(M, m->M, nn * sizeof(double));
    gq_model_stiffness(m, K);
    gq_model_free(m);
    m = NULL;
    memcpy(Mw, M, nn * sizeof(double));
    memcpy(Kw, K, nn * sizeof(double));
    if (LAPACKE_dsygvd(LAPACK_COL_MAJOR, 1, 'V', 'U', n, Kw, n, Mw, n, lam) != 0) {
        rc = gq_error_set(err, GQ_ENUMERIC, NULL, 0, NULL, "frequency sensitivities: dsygvd failed");
        goto done;
    }
    for (int j = 0; j < n; j++) {
        f[j] = sqrt(fmax(lam[j], 0.0)) / (2.0 * GQ_PI);
        const double *ph = Kw + (size_t)j * n;
        double r2 = 0.0;
        for (int a = 0; a < n; a++) {
            double ra = 0.0;
            for (int b = 0; b < n; b++) ra += (K[a + (size_t)b * n] - lam[j] * M[a + (size_t)b * n]) * ph[b];
            double mii = M[a + (size_t)a * n];
            r2 += mii > 0 ? ra * ra / mii : 0.0;
        }
        double dlam = sqrt(r2);
        un[j] = lam[j] > 0 ? f[j] * dlam / (2.0 * lam[j]) : NAN;
    }
    const double h = 1e-5;
    for (int i = 0; i < np; i++) {
        double p0 = p[i];
        p[i] = p0 * (1.0 + h);
        if ((rc = build(&cx, p, &m, err))) goto done;
        memcpy(Mp, m->M, nn * sizeof(double));
        gq_model_stiffness(m, Kp);
        gq_model_free(m);
        m = NULL;
        p[i] = p0 * (1.0 - h);
        if ((rc = build(&cx, p, &m, err))) goto done;
        memcpy(Mm, m->M, nn * sizeof(double));
        gq_model_stiffness(m, Km);
        gq_model_free(m);
        m = NULL;
        p[i] = p0;
        for (size_t e = 0; e < nn; e++) { /* d/d ln p */
            Kp[e] = (Kp[e] - Km[e]) / (2.0 * h);
            Mp[e] = (Mp[e] - Mm[e]) / (2.0 * h);
        }
        for (int j = 0; j < n; j++) {
            const double *ph = Kw + (size_t)j * n;
            double dk = 0.0, dm = 0.0;
            for (int a = 0; a < n; a++) {
                double ka = 0.0, ma = 0.0;
                for (int b = 0; b < n; b++) {
                    ka += Kp[a + (size_t)b * n] * ph[b];
                    ma += Mp[a + (size_t)b * n] * ph[b];
                }
                dk += ph[a] * ka;
                dm += ph[a] * ma;
            }
            tmp[j] = dk - lam[j] * dm;
        }
        /* repeated roots: the mean over the group (GQ_REPEAT_RTOL, chained) */
        for (int j = 0; j < n;) {
            int g = j + 1;
            while (g < n && fabs(f[g] - f[g - 1]) <= GQ_REPEAT_RTOL * fmax(fmax(f[g], f[g - 1]), 1.0)) g++;
            double s = 0.0, l = 0.0;
            for (int q = j; q < g; q++) {
                s += tmp[q];
                l += lam[q];
            }
            for (int q = j; q < g; q++) dl[(size_t)q * np + i] = l > 0 ? 0.5 * s / l : 0.0;
            j = g;
        }
    }
    *ndof_out = n;
    *f_out = f;
    *dlnf_out = dl;
    *unum_out = un;
    f = dl = un = NULL;
    goto done;
nomem:
    rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
done:
    gq_model_free(m);
    free(p);
    free(M); free(K); free(Mw); free(Kw); free(Kp); free(Mp); free(Km); free(Mm);
    free(lam); free(f); free(dl); free(un); free(tmp);
    gq_ini_free(cx.ini);
    return rc;
}
