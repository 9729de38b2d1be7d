/*
** manifest.c -- OUT/MANIFEST.sha256: the SHA-256 of every file of the
** evidence package, in the format of GNU sha256sum ("<hex>  <path>"), so that
** `cd OUT && sha256sum -c MANIFEST.sha256` verifies the package. Written last,
** after every other file of the package.
**
** Regular files only, found recursively; symbolic links are not followed (a
** link could point outside the package). Paths relative to dir, sorted
** bytewise (as `LC_ALL=C sort`). A name holding a backslash or a newline is
** escaped as sha256sum does (line starts with '\', "\\" and "\n").
*/
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "gq_io.h"

#define MANIFEST "MANIFEST.sha256"

typedef struct list {
    int n, cap;
    char **p;
} list;

static int list_add(list *l, const char *s)
{
    if (l->n == l->cap) {
        int nc = l->cap ? 2 * l->cap : 64;
        char **np = realloc(l->p, (size_t)nc * sizeof *np);
        if (!np) return -1;
        l->p = np;
        l->cap = nc;
    }
    if (!(l->p[l->n] = strdup(s))) return -1;
    l->n++;
    return 0;
}

static void list_free(list *l)
{
    for (int i = 0; i < l->n; i++) free(l->p[i]);
    free(l->p);
}

/* Walk root/rel recursively, adding regular files (relative paths). */
static int walk(const char *root, const char *rel, int depth, list *out, gq_error *err)
{
    char dpath[4096];
    snprintf(dpath, sizeof dpath, "%s%s%s", root, rel[0] ? "/" : "", rel);
    if (depth > 64) return gq_error_set(err, GQ_EIO, dpath, 0, NULL, "directories nested too deep");
    DIR *d = opendir(dpath);
    if (!d) return gq_error_set(err, GQ_EIO, dpath, 0, NULL, "cannot list: %s", strerror(errno));
    int rc = GQ_OK;
    struct dirent *de;
    while ((de = readdir(d))) {
        const char *name = de->d_name;
        if (strcmp(name, ".") == 0 || strcmp(name, "..") == 0) continue;
        char r2[4096], full[8192];
        int w = snprintf(r2, sizeof r2, "%s%s%s", rel, rel[0] ? "/" : "", name);
        if (w < 0 || (size_t)w >= sizeof r2) {
            rc = gq_error_set(err, GQ_EIO, dpath, 0, NULL, "path too long: %s", name);
            break;
        }
        snprintf(full, sizeof full, "%s/%s", root, r2);
        if (!rel[0] && (strcmp(name, MANIFEST) == 0 || strcmp(name, MANIFEST ".tmp") == 0)) continue;
        struct stat st;
        if (lstat(full, &st) != 0) {
            rc = gq_error_set(err, GQ_EIO, full, 0, NULL, "cannot stat: %s", strerror(errno));
            break;
        }
        if (S_ISDIR(st.st_mode)) {
            if ((rc = walk(root, r2, depth + 1, out, err)) != GQ_OK) break;
        } else if (S_ISREG(st.st_mode)) {
            if (list_add(out, r2)) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); break; }
        }
    }
    closedir(d);
    return rc;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The manifest's text ("<hex>  <path>\n" per file, sorted) into a new buffer;
** exclude: a top-level file name left out, or NULL. */
static int manifest_text(const char *dir, const char *exclude, char **out, size_t *len, gq_error *err)
{
    list l = { 0, 0, NULL };
    int rc = walk(dir, "", 0, &l, err);
    if (rc) { list_free(&l); return rc; }
    if (l.n > 1) qsort(l.p, (size_t)l.n, sizeof *l.p, cmp_str);
    char *buf = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&buf, &n);
    if (!f) { list_free(&l); return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); }
    /* the digests on every thread (each file by itself), written in order;
    ** the first failing file (in that order) is the one reported */
    char (*hx)[65] = calloc((size_t)(l.n > 0 ? l.n : 1), sizeof *hx);
    int *frc = calloc((size_t)(l.n > 0 ? l.n : 1), sizeof *frc);
    gq_error *ferr = calloc((size_t)(l.n > 0 ? l.n : 1), sizeof *ferr);
    if (!hx || !frc || !ferr) rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
#pragma omp parallel for schedule(dynamic, 4) if (!rc && l.n > 8)
    for (int i = 0; i < (rc ? 0 : l.n); i++) {
        if (exclude && strcmp(l.p[i], exclude) == 0) continue;
        char full[8192];
        snprintf(full, sizeof full, "%s/%s", dir, l.p[i]);
        gq_error_clear(&ferr[i]);
        frc[i] = gq_io_sha256_file(full, hx[i], &ferr[i]);
    }
    for (int i = 0; i < l.n && !rc; i++) {
        if (exclude && strcmp(l.p[i], exclude) == 0) continue;
        if ((rc = frc[i]) != GQ_OK) {
            if (err) *err = ferr[i];
            break;
        }
        const char *hex = hx[i];
        int esc = strpbrk(l.p[i], "\\\n") != NULL;
        fprintf(f, "%s%s  ", esc ? "\\" : "", hex);
        for (const char *c = l.p[i]; *c; c++) {
            if (esc && *c == '\\') fputs("\\\\", f);
            else if (esc && *c == '\n') fputs("\\n", f);
            else fputc(*c, f);
        }
        fputc('\n', f);
    }
    free(hx);
    free(frc);
    free(ferr);
    list_free(&l);
    if (fclose(f) != 0 && !rc) rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    if (rc) { free(buf); return rc; }
    *out = buf;
    *len = n;
    return GQ_OK;
}

int gq_io_write_manifest(const char *dir, gq_error *err)
{
    char *buf = NULL;
    size_t n = 0;
    int rc = manifest_text(dir, NULL, &buf, &n, err);
    if (rc) return rc;
    char path[4096], tmp[4200];
    snprintf(path, sizeof path, "%s/%s", dir, MANIFEST);
    FILE *f = gq_io_open_tmp(path, tmp, sizeof tmp, err);
    if (!f) { free(buf); return err ? err->code : GQ_EIO; }
    size_t w = fwrite(buf, 1, n, f);
    free(buf);
    if (w != n) { gq_io_abort_tmp(f, tmp); return gq_error_set(err, GQ_EIO, path, 0, NULL, "cannot write"); }
    return gq_io_commit_tmp(f, tmp, path, err);
}

int gq_io_manifest_digest(const char *dir, const char *exclude, char hex[65], gq_error *err)
{
    char *buf = NULL;
    size_t n = 0;
    int rc = manifest_text(dir, exclude, &buf, &n, err);
    if (rc) return rc;
    gq_io_sha256_hex(buf, n, hex);
    free(buf);
    return GQ_OK;
}
