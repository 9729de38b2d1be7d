/*
** uq.c -- the input uncertainty of checks from a posterior sampling campaign:
** the case file u_input.ini that `gearqual study merge` writes for a study
** with sampling = posterior (docs/study-format.md, docs/case-format.md).
**
** Method (ASME V&V 20-2009, sec. 4, the sampling propagation of input
** uncertainty): the calibrated parameters are drawn from their posterior (the
** Gauss-Newton Laplace approximation of ln p), every draw runs the analyses
** and the checks, and the sample standard deviation of a check's computed
** value over the draws is its u_input. For responses that are smooth in the
** parameters this converges to the first-order sqrt(g^T C g) (tested); for
** maxima over carrier positions and cycles, sweep peaks and shapes near
** crossings it is the estimate the first order cannot give.
**
** Guard: the campaign holds the SHA-256 of the model.ini its draws came from
** (model_sha256). It is fresh only while the case's model.ini is that file;
** otherwise every check that would use it reports its u_input stale (missing,
** never silently the old value). Pure: parses a gq_ini already read.
*/
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gq_check.h"

void gq_uq_campaign_free(gq_uq_campaign *c)
{
    if (!c) return;
    free(c->id);
    free(c->sd);
    free(c->draws);
    free(c);
}

static int is_hex64(const char *s)
{
    if (strlen(s) != 64) return 0;
    for (int i = 0; i < 64; i++)
        if (!isxdigit((unsigned char)s[i])) return 0;
    return 1;
}

int gq_uq_campaign_parse(gq_ini *ini, const char *current_sha256, gq_uq_campaign **out, gq_error *err)
{
    *out = NULL;
    const char *file = ini && ini->path ? ini->path : "u_input.ini";
    gq_uq_campaign *c = calloc(1, sizeof *c);
    if (!c) return gq_error_set(err, GQ_ENOMEM, file, 0, NULL, "out of memory");
    int rc = GQ_OK;
    const char *str = NULL;
    if (!gq_ini_has_section(ini, "campaign")) {
        rc = gq_error_set(err, GQ_EINPUT, file, 0, "campaign", "missing section [campaign]");
        goto fail;
    }
    if ((rc = gq_ini_get_str(ini, "campaign", "study", GQ_REQUIRED, NULL, &str, err))) goto fail;
    snprintf(c->study, sizeof c->study, "%s", str);
    if ((rc = gq_ini_get_str(ini, "campaign", "study_sha256", GQ_REQUIRED, NULL, &str, err))) goto fail;
    if ((rc = gq_ini_get_str(ini, "campaign", "model_sha256", GQ_REQUIRED, NULL, &str, err))) goto fail;
    if (!is_hex64(str)) {
        const gq_ini_entry *e = gq_ini_find(ini, "campaign", "model_sha256");
        rc = gq_error_set(err, GQ_EINPUT, file, e ? e->line : 0, "campaign.model_sha256",
                          "expected 64 hexadecimal digits (a SHA-256)");
        goto fail;
    }
    snprintf(c->model_sha256, sizeof c->model_sha256, "%s", str);
    if ((rc = gq_ini_get_str(ini, "campaign", "seed", GQ_REQUIRED, NULL, &str, err))) goto fail;
    int complete = 0;
    if ((rc = gq_ini_get_int(ini, "campaign", "planned", GQ_REQUIRED, 1, 100000000, 0, &c->planned, err)) ||
        (rc = gq_ini_get_int(ini, "campaign", "ok", GQ_REQUIRED, 0, c->planned, 0, &c->ok, err)) ||
        (rc = gq_ini_get_int(ini, "campaign", "complete", GQ_REQUIRED, 0, 1, 0, &complete, err)))
        goto fail;
    int cap = 0;
    for (int i = 0; i < ini->n; i++) cap += !strcmp(ini->e[i].section, "u_input");
    c->id = calloc((size_t)(cap ? cap : 1), sizeof *c->id);
    c->sd = calloc((size_t)(cap ? cap : 1), sizeof *c->sd);
    c->draws = calloc((size_t)(cap ? cap : 1), sizeof *c->draws);
    if (!c->id || !c->sd || !c->draws) {
        rc = gq_error_set(err, GQ_ENOMEM, file, 0, NULL, "out of memory");
        goto fail;
    }
    for (int i = 0; i < ini->n; i++) {
        gq_ini_entry *e = &ini->e[i];
        if (strcmp(e->section, "u_input")) continue;
        if (strlen(e->key) >= sizeof c->id[0]) {
            rc = gq_error_set(err, GQ_EINPUT, file, e->line, "u_input", "check id too long");
            goto fail;
        }
        int k = c->n;
        snprintf(c->id[k], sizeof c->id[k], "%s", e->key);
        char fk[GQ_KEY_LEN + 16];
        snprintf(fk, sizeof fk, "u_input.%s", e->key);
        double v = NAN;
        if ((rc = gq_ini_get_real(ini, "u_input", e->key, GQ_DIM_NONE, GQ_REQUIRED | GQ_NONNEG, 0, &v, err)))
            goto fail;
        if (!isfinite(v)) {
            rc = gq_error_set(err, GQ_EINPUT, file, e->line, fk, "not a finite standard deviation");
            goto fail;
        }
        c->sd[k] = v;
        if (!gq_ini_find(ini, "draws", e->key)) {
            rc = gq_error_set(err, GQ_EINPUT, file, e->line, fk, "no [draws] entry for this check");
            goto fail;
        }
        if ((rc = gq_ini_get_int(ini, "draws", e->key, GQ_REQUIRED, 2, c->planned, 0, &c->draws[k], err)))
            goto fail;
        c->n++;
    }
    for (int i = 0; i < ini->nsec; i++)
        if (!strcmp(ini->sec[i].name, "u_input") || !strcmp(ini->sec[i].name, "draws")) ini->sec[i].used = 1;
    if ((rc = gq_ini_check_unused(ini, err))) goto fail;
    snprintf(c->current_sha256, sizeof c->current_sha256, "%s", current_sha256 ? current_sha256 : "");
    c->fresh = current_sha256 && strcmp(c->model_sha256, current_sha256) == 0;
    (void)complete;
    *out = c;
    return GQ_OK;
fail:
    gq_uq_campaign_free(c);
    return rc;
}
