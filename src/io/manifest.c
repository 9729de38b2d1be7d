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
**
** A digest memo (gq_manifest_memo) keeps each file's digest with what the
** file was (device, inode, size, modification and status-change times), so
** that the package digest and the manifest written after the report hash
** every file once.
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

/* A file's digest from an earlier walk, and what the file was then. */
typedef struct memo_entry {
    char *rel;
    char hex[65];
    dev_t dev;
    ino_t ino;
    off_t size;
    struct timespec mtime, ctime;
} memo_entry;

struct gq_manifest_memo {
    int n, cap;
    memo_entry *e;
};

gq_manifest_memo *gq_manifest_memo_alloc(void)
{
    return calloc(1, sizeof(gq_manifest_memo));
}

void gq_manifest_memo_free(gq_manifest_memo *m)
{
    if (!m) return;
    for (int i = 0; i < m->n; i++) free(m->e[i].rel);
    free(m->e);
    free(m);
}

static int same_time(struct timespec a, struct timespec b)
{
    return a.tv_sec == b.tv_sec && a.tv_nsec == b.tv_nsec;
}

/* The memo's entry of rel, or NULL. */
static memo_entry *memo_entry_of(const gq_manifest_memo *m, const char *rel)
{
    for (int i = 0; m && i < m->n; i++)
        if (strcmp(m->e[i].rel, rel) == 0) return &m->e[i];
    return NULL;
}

/* The memo's digest of rel when the file is still what it was then, or NULL. */
static const memo_entry *memo_find(const gq_manifest_memo *m, const char *rel, const struct stat *st)
{
    const memo_entry *e = memo_entry_of(m, rel);
    return e && e->dev == st->st_dev && e->ino == st->st_ino && e->size == st->st_size &&
                   same_time(e->mtime, st->st_mtim) && same_time(e->ctime, st->st_ctim)
               ? e
               : NULL;
}

/* Remember (or update) the digest of rel; a failed allocation only loses it. */
static void memo_put(gq_manifest_memo *m, const char *rel, const struct stat *st, const char *hex)
{
    memo_entry *e = memo_entry_of(m, rel);
    if (!e) {
        if (m->n == m->cap) {
            int nc = m->cap ? 2 * m->cap : 64;
            memo_entry *ne = realloc(m->e, (size_t)nc * sizeof *ne);
            if (!ne) return;
            m->e = ne;
            m->cap = nc;
        }
        char *r = strdup(rel);
        if (!r) return;
        e = &m->e[m->n++];
        e->rel = r;
    }
    memcpy(e->hex, hex, 65);
    e->dev = st->st_dev;
    e->ino = st->st_ino;
    e->size = st->st_size;
    e->mtime = st->st_mtim;
    e->ctime = st->st_ctim;
}

/* The manifest's text ("<hex>  <path>\n" per file, sorted) into a new buffer;
** exclude: a top-level file name left out, or NULL; memo (or NULL): the
** digests of an earlier walk, reused for files unchanged since, and updated. */
static int manifest_text(const char *dir, const char *exclude, gq_manifest_memo *memo, char **out, size_t *len,
                         gq_error *err)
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
    struct stat *fst = calloc((size_t)(l.n > 0 ? l.n : 1), sizeof *fst);
    char *hashed = calloc((size_t)(l.n > 0 ? l.n : 1), 1);
    if (!hx || !frc || !ferr || !fst || !hashed) rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
#pragma omp parallel for schedule(dynamic, 4) if (!rc && l.n > 8)
    for (int i = 0; i < (rc ? 0 : l.n); i++) {
        if (exclude && strcmp(l.p[i], exclude) == 0) continue;
        char full[8192];
        snprintf(full, sizeof full, "%s/%s", dir, l.p[i]);
        gq_error_clear(&ferr[i]);
        int have_st = memo && stat(full, &fst[i]) == 0;
        const memo_entry *me = have_st ? memo_find(memo, l.p[i], &fst[i]) : NULL;
        if (me) {
            memcpy(hx[i], me->hex, 65);   /* unchanged since it was hashed */
            continue;
        }
        frc[i] = gq_io_sha256_file(full, hx[i], &ferr[i]);
        /* remembered as the file was before it was read: a change while
        ** hashing shows as a change at the next walk */
        hashed[i] = have_st && frc[i] == GQ_OK;
    }
    for (int i = 0; memo && !rc && i < l.n; i++)
        if (hashed[i]) memo_put(memo, l.p[i], &fst[i], hx[i]);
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
    free(fst);
    free(hashed);
    list_free(&l);
    if (fclose(f) != 0 && !rc) rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    if (rc) { free(buf); return rc; }
    *out = buf;
    *len = n;
    return GQ_OK;
}

int gq_io_write_manifest(const char *dir, gq_error *err)
{
    return gq_io_write_manifest_memo(dir, NULL, err);
}

int gq_io_write_manifest_memo(const char *dir, gq_manifest_memo *memo, gq_error *err)
{
    char *buf = NULL;
    size_t n = 0;
    int rc = manifest_text(dir, NULL, memo, &buf, &n, err);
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
    return gq_io_manifest_digest_memo(dir, exclude, NULL, hex, err);
}

int gq_io_manifest_digest_memo(const char *dir, const char *exclude, gq_manifest_memo *memo, char hex[65],
                               gq_error *err)
{
    char *buf = NULL;
    size_t n = 0;
    int rc = manifest_text(dir, exclude, memo, &buf, &n, err);
    if (rc) return rc;
    gq_io_sha256_hex(buf, n, hex);
    free(buf);
    return GQ_OK;
}
