/*
** atomic.c -- write-then-rename for the files of the evidence package: a file
** is written to "<path>.tmp" and renamed over <path> only when complete, so
** no reader (or a later `gearqual` run) ever sees a partial file.
*/
#include <errno.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "gq_io.h"

FILE *gq_io_open_tmp(const char *path, char *tmp, size_t ntmp, gq_error *err)
{
    if (!path || !tmp || ntmp == 0) {
        gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_io_open_tmp: NULL argument");
        return NULL;
    }
    int w = snprintf(tmp, ntmp, "%s.tmp", path);
    if (w < 0 || (size_t)w >= ntmp) {
        gq_error_set(err, GQ_EIO, path, 0, NULL, "path too long");
        return NULL;
    }
    FILE *f = fopen(tmp, "wb");
    if (!f) gq_error_set(err, GQ_EIO, tmp, 0, NULL, "cannot create: %s", strerror(errno));
    return f;
}

void gq_io_abort_tmp(FILE *f, const char *tmp)
{
    if (f) fclose(f);
    if (tmp) unlink(tmp);
}

int gq_io_commit_tmp(FILE *f, const char *tmp, const char *path, gq_error *err)
{
    if (!f) return gq_error_set(err, GQ_EINTERNAL, tmp, 0, NULL, "gq_io_commit_tmp: no file");
    int bad = fflush(f) != 0 || ferror(f);
    int e1 = errno;
    if (fclose(f) != 0 && !bad) { bad = 1; e1 = errno; }
    if (bad) {
        unlink(tmp);
        return gq_error_set(err, GQ_EIO, tmp, 0, NULL, "write failed: %s", strerror(e1));
    }
    if (rename(tmp, path) != 0) {
        int e2 = errno;
        unlink(tmp);
        return gq_error_set(err, GQ_EIO, path, 0, NULL, "cannot rename %s: %s", tmp, strerror(e2));
    }
    return GQ_OK;
}

int gq_io_write_text(const char *path, const char *text, const char *tail, gq_error *err)
{
    char tmp[1200];
    FILE *f = gq_io_open_tmp(path, tmp, sizeof tmp, err);
    if (!f) return err && err->code ? err->code : GQ_EIO;
    if ((text && fputs(text, f) < 0) || (tail && fputs(tail, f) < 0)) {
        gq_io_abort_tmp(f, tmp);
        return gq_error_set(err, GQ_EIO, path, 0, NULL, "write error");
    }
    return gq_io_commit_tmp(f, tmp, path, err);
}

char *gq_io_read_text(const char *path, size_t *len, gq_error *err)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        gq_error_set(err, GQ_EIO, path, 0, NULL, "cannot open for reading: %s", strerror(errno));
        return NULL;
    }
    size_t cap = 65536, n = 0;
    char *s = malloc(cap);
    while (s) {
        n += fread(s + n, 1, cap - n - 1, f);
        if (n + 1 < cap || cap >= GQ_IO_TEXT_MAX) break;
        char *q = realloc(s, 2 * cap);
        if (!q) { free(s); s = NULL; } else { s = q; cap *= 2; }
    }
    int bad = ferror(f), big = s && n + 1 >= cap && !feof(f);
    fclose(f);
    if (!s || bad || big) {
        free(s);
        if (!s) gq_error_set(err, GQ_ENOMEM, path, 0, NULL, "out of memory");
        else if (bad) gq_error_set(err, GQ_EIO, path, 0, NULL, "read error");
        else gq_error_set(err, GQ_EIO, path, 0, NULL, "larger than the %d MiB a text file may hold", GQ_IO_TEXT_MAX >> 20);
        return NULL;
    }
    s[n] = 0;
    if (len) *len = n;
    return s;
}
