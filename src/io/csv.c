/*
** csv.c -- OUT/data/<key>.csv: every curve and table of the results store as
** a CSV file (RFC 4180), for plotting elsewhere and for the evidence package.
**
** Written: every numeric value with more than one column or with named
** columns. Header row: the column names ("t [s]", "xi_1 [m]"), or col_1..
** when the value has none; a first column "row" holds the row names when the
** value has them (e.g. coordinate names of mode shapes). Numbers as %.9g
** (nine significant digits: single-precision exact, far below any tolerance).
*/
#define __STDC_WANT_IEC_60559_BFP_EXT__ 1   /* strfromd (ISO/IEC TS 18661-1, glibc) */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "gq_io.h"

/* One field, quoted when it holds a comma, quote, CR or LF. */
static void field(FILE *f, const char *s)
{
    if (!strpbrk(s, ",\"\r\n")) { fputs(s, f); return; }
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"') fputc('"', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

static int write_one(const char *dir, const gq_value *v, gq_error *err)
{
    char name[GQ_KEY_LEN], path[4096], tmp[4200];
    snprintf(name, sizeof name, "%s", v->key);
    for (char *p = name; *p; p++)
        if (*p == '/' || *p == '\\' || *p == ' ') *p = '_';
    int w = snprintf(path, sizeof path, "%s/%s.csv", dir, name);
    if (w < 0 || (size_t)w >= sizeof path) return gq_error_set(err, GQ_EIO, dir, 0, v->key, "path too long");
    FILE *f = gq_io_open_tmp(path, tmp, sizeof tmp, err);
    if (!f) return err ? err->code : GQ_EIO;
    int has_rows = v->row_names != NULL;
    if (has_rows) fputs("row", f);
    for (int j = 0; j < v->ncol; j++) {
        if (has_rows || j) fputc(',', f);
        if (v->col_names) field(f, v->col_names[j]);
        else fprintf(f, "col_%d", j + 1);
    }
    fputc('\n', f);
    /* a row's numbers into one buffer, each by strfromd: the digits of
    ** printf's %.9g without a format parsed for every number */
    char *row = malloc((size_t)v->ncol * 40 + 2);
    if (!row) { gq_io_abort_tmp(f, tmp); return gq_error_set(err, GQ_ENOMEM, path, 0, NULL, "out of memory"); }
    for (int i = 0; i < v->nrow; i++) {
        if (has_rows) field(f, v->row_names[i]);
        size_t w = 0;
        for (int j = 0; j < v->ncol; j++) {
            if (has_rows || j) row[w++] = ',';
            w += (size_t)strfromd(row + w, 32, "%.9g", v->data[(size_t)i * (size_t)v->ncol + (size_t)j]);
        }
        row[w++] = '\n';
        fwrite(row, 1, w, f);
    }
    free(row);
    return gq_io_commit_tmp(f, tmp, path, err);
}

int gq_io_write_data_csv(const char *dir, const gq_results *r, gq_error *err)
{
    if (!dir) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_io_write_data_csv: no dir");
    if (!r) return GQ_OK;
    int made = 0;
    for (int i = 0; i < r->n; i++) {
        const gq_value *v = &r->v[i];
        if (!v->data || !(v->ncol > 1 || v->col_names)) continue;
        if (!made) {
            if (mkdir(dir, 0777) != 0 && errno != EEXIST)
                return gq_error_set(err, GQ_EIO, dir, 0, NULL, "cannot create folder: %s", strerror(errno));
            made = 1;
        }
        int rc = write_one(dir, v, err);
        if (rc) return rc;
    }
    return GQ_OK;
}
