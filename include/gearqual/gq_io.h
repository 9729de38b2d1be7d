/*
** gq_io.h -- the writers of the evidence package (src/io/): results.json
** (jansson), junit.xml, the CSV data files, MANIFEST.sha256, and SHA-256 of
** files for provenance.
**
** Usage (the CLI's report stage; every writer returns a gq_status):
**     gq_io_write_results_json("out/results.json", c, res, checks, &info, &err);
**     gq_io_write_junit("out/junit.xml", c, checks, &err);
**     gq_io_write_data_csv("out/data", res, &err);
**     ...                                          // figures, report.pdf
**     gq_io_write_manifest("out", &err);           // last: lists every file
**
** Every file is written to "<path>.tmp" and renamed when complete, so a
** reader never sees a partial file; on failure the .tmp is removed. Errors:
** GQ_EIO naming the file and the system's reason, GQ_ENOMEM.
** The schema of results.json is docs/results-schema.md.
*/
#ifndef GQ_IO_H
#define GQ_IO_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <nettle/sha2.h>

#include "gq_core.h"
#include "gq_case.h"
#include "gq_check.h"
#include "gq_results.h"
#include "gq_run.h"

#define GQ_RESULTS_SCHEMA "gearqual-results/1"

/* results.json (schema gearqual-results/1). c, k and info may be NULL (the
** fields are then null or empty); r may be NULL (no analyses). Non-finite
** numbers are written as null. */
int gq_io_write_results_json(const char *path, const gq_case *c, const gq_results *r,
                             const gq_checks *k, const gq_run_info *info, gq_error *err);
/* As gq_io_write_results_json, with the requirements (gq_requirements.h):
** "requirements" (one object per requirement: id, text, source, analysis,
** quantity, element, kind, unit, computed, limit, limit_desc, fos,
** fos_source, margin, verdict, figure, note) and "qualification" (its verdict
** and counts, beside the verification "verdict"). rr may be NULL. */
struct gq_req_results;
int gq_io_write_results_json_req(const char *path, const gq_case *c, const gq_results *r,
                                 const gq_checks *k, const struct gq_req_results *rr,
                                 const gq_run_info *info, gq_error *err);

/* results.json in two steps, for a caller that has the analyses' results
** before the checks and the run's record are complete (the pipeline: during
** the render stage). gq_io_results_json_pre builds analyses.* (the bulk of
** the document) and formats its large values; it reads r only and may run
** on any thread. gq_io_write_results_json_pre then writes the same bytes as
** gq_io_write_results_json_req from that r; pre NULL: it builds them there.
** pre is not consumed (free it with gq_io_results_json_pre_free, which
** accepts NULL). */
typedef struct gq_json_pre gq_json_pre;
int gq_io_results_json_pre(const gq_results *r, gq_json_pre **out, gq_error *err);
void gq_io_results_json_pre_free(gq_json_pre *pre);
int gq_io_write_results_json_pre(const char *path, const gq_case *c, const gq_results *r,
                                 const gq_checks *k, const struct gq_req_results *rr,
                                 const gq_run_info *info, const gq_json_pre *pre, gq_error *err);

/* junit.xml: one <testsuite> named after the case, one <testcase
** classname="<case>.<analysis>" name="<check id>"> per check; FAIL and ERROR
** carry <failure type="FAIL|ERROR" message=...> with reference, computed,
** deviation, tolerance and source; SKIP carries <skipped/>. c may be NULL. */
int gq_io_write_junit(const char *path, const gq_case *c, const gq_checks *k, gq_error *err);
/* As gq_io_write_junit, plus a second <testsuite name="<case>.requirements">
** with one test case per requirement (NOT MET and ERROR carry <failure>);
** rr may be NULL (no second suite). */
int gq_io_write_junit_req(const char *path, const gq_case *c, const gq_checks *k,
                          const struct gq_req_results *rr, gq_error *err);

/* dir/<key>.csv for every numeric value with ncol > 1 or with col_names:
** header row from col_names ("col_1".. when none), row names as a first
** column "row" when present, numbers as %.9g, RFC 4180 quoting. dir is
** created when absent (one level). Returns GQ_OK also when nothing is written. */
int gq_io_write_data_csv(const char *dir, const gq_results *r, gq_error *err);

/* dir/MANIFEST.sha256: "<64 hex>  <relative path>" for every regular file
** under dir (recursive, symbolic links not followed, sorted bytewise),
** excluding MANIFEST.sha256 itself; `sha256sum -c` verifies it from dir. */
int gq_io_write_manifest(const char *dir, gq_error *err);

/* SHA-256 (hex) of the manifest text that gq_io_write_manifest would write
** for dir without the top-level file `exclude` (NULL: none). The package
** digest printed in the report is this with exclude = "report.pdf"; verify
** with `grep -v '  report.pdf$' MANIFEST.sha256 | sha256sum`. */
int gq_io_manifest_digest(const char *dir, const char *exclude, char hex[65], gq_error *err);

/* The same two with a memo of the files' digests: a file hashed by an
** earlier call with the same memo is not read again when its device, inode,
** size, modification and status-change times are those it had then (the
** pipeline: the package digest hashes every file but report.pdf, the
** manifest after the report then hashes report.pdf alone). memo NULL: as
** without. gq_manifest_memo_free accepts NULL. */
typedef struct gq_manifest_memo gq_manifest_memo;
gq_manifest_memo *gq_manifest_memo_alloc(void);
void gq_manifest_memo_free(gq_manifest_memo *memo);
int gq_io_write_manifest_memo(const char *dir, gq_manifest_memo *memo, gq_error *err);
int gq_io_manifest_digest_memo(const char *dir, const char *exclude, gq_manifest_memo *memo, char hex[65],
                               gq_error *err);

/* SHA-256 of a file as 64 lower-case hex digits (NUL-terminated). GQ_EIO when
** the file cannot be read. */
int gq_io_sha256_file(const char *path, char hex[65], gq_error *err);

/* Write-then-rename (src/io/atomic.c), for any writer of the package:
**     char tmp[1100]; FILE *f = gq_io_open_tmp(path, tmp, sizeof tmp, &err);
**     ... fprintf(f, ...) ...
**     if (gq_io_commit_tmp(f, tmp, path, &err)) ...   // closes f, renames, or removes tmp
** gq_io_abort_tmp(f, tmp) closes and removes without renaming. */
FILE *gq_io_open_tmp(const char *path, char *tmp, size_t ntmp, gq_error *err);
int gq_io_commit_tmp(FILE *f, const char *tmp, const char *path, gq_error *err);
void gq_io_abort_tmp(FILE *f, const char *tmp);
/* The whole of text, then tail (either may be NULL), written to path by
** write-then-rename. */
int gq_io_write_text(const char *path, const char *text, const char *tail, gq_error *err);
/* The whole file as a NUL-terminated string (malloc'd; *len its length when
** len is not NULL), or NULL with err set: GQ_EIO when it cannot be opened or
** read or holds more than GQ_IO_TEXT_MAX bytes, GQ_ENOMEM. */
#define GQ_IO_TEXT_MAX (64 << 20)
char *gq_io_read_text(const char *path, size_t *len, gq_error *err);

/* SHA-256 (FIPS 180-4), streaming: nettle's sha256 (src/io/digest.c). */
typedef struct gq_sha256 {
    struct sha256_ctx ctx;
} gq_sha256;

void gq_io_sha256_init(gq_sha256 *s);
void gq_io_sha256_update(gq_sha256 *s, const void *data, size_t n);
void gq_io_sha256_final(gq_sha256 *s, unsigned char digest[32]);
/* One-shot: digest of data[n] as 64 hex digits. */
void gq_io_sha256_hex(const void *data, size_t n, char hex[65]);

#endif
