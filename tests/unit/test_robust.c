/*
** test_robust.c -- failure classes of issue 8 (the table of malformed case
** files is tests/unit/test_case.c; the reader's own limits are in
** tests/unit/test_ini.c). Here:
**   - truncated files: every prefix of a shipped model.ini through the whole
**     read stage (reader, case, every analysis' configure hook, unused keys);
**   - binary files (seeded random bytes, UTF-16, gzip/PNG headers) and special
**     files (a 5 GiB sparse file, a FIFO, a device, a folder) through
**     gq_ini_read and through the pipeline: an input error naming the file and
**     line in one line, never a crash or a hang;
**   - an unwritable OUT and a failed run that must leave the previous package
**     in OUT untouched, file by file;
**   - numerical faults: an indefinite stiffness (negative spring), a singular
**     mass matrix, an asymmetric or non-finite matrix -> GQ_ENUMERIC with a
**     clear message; missing supports -> the rigid-body modes their count
**     predicts (not an error);
**   - NaN or inf never stored as a number (gq_results_put), never written as
**     one (results.json);
**   - an integrator that fails: fatal or persistently recoverable right-hand
**     side, NaN derivatives, finite-time blow-up, a step limit -> GQ_ESOLVER
**     with ARKODE's reason and the time reached, never a hang.
*/
#include <check.h>
#include <ctype.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <lapacke.h>

#include "fixtures.h"
#include "gq_analysis.h"
#include "gq_case.h"
#include "gq_check.h"
#include "gq_diff.h"
#include "gq_ini.h"
#include "gq_io.h"
#include "gq_modal.h"
#include "gq_model.h"
#include "gq_ode.h"
#include "gq_pipeline.h"
#include "gq_results.h"

#define LP3 "reference/lin_parker1999/n3"

static char *make_tmpdir(void)
{
    static char buf[8][64];
    static int k = 0;
    char *b = buf[k++ % 8];
    snprintf(b, 64, "/tmp/gq-robust-XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(b));
    return b;
}

static void rm_rf(const char *dir)
{
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    ck_assert_int_eq(system(cmd), 0);
}

static void spit(const char *path, const void *data, size_t n)
{
    FILE *f = fopen(path, "wb");
    ck_assert_ptr_nonnull(f);
    ck_assert_int_eq((int)fwrite(data, 1, n, f), (int)n);
    fclose(f);
}

/* The read stage of the pipeline on an ini in memory: case, every analysis'
** configure, unused keys. Returns the first failure. */
static int read_stage(gq_ini *ini, gq_error *err)
{
    gq_case *c = NULL;
    int rc = gq_case_parse(ini, "case", &c, err);
    void *cfg[64] = { 0 };
    for (int a = 0; !rc && a < gq_n_analyses && a < 64; a++)
        if (gq_analyses[a]->configure) rc = gq_analyses[a]->configure(ini, c, &cfg[a], err);
    if (!rc) rc = gq_ini_check_unused(ini, err);
    for (int a = 0; a < gq_n_analyses && a < 64; a++)
        if (gq_analyses[a]->cfg_free) gq_analyses[a]->cfg_free(cfg[a]);
    gq_case_free(c);
    return rc;
}

/* A one-line message naming the file, and a line or a key. */
static void assert_clear_error(const gq_error *err, const char *file, const char *what)
{
    ck_assert_msg(err->msg[0] != 0, "%s: empty message", what);
    ck_assert_msg(strchr(err->msg, '\n') == NULL, "%s: message spans lines: %s", what, err->msg);
    ck_assert_msg(strcmp(err->file, file) == 0, "%s: error names '%s', not '%s' (%s)", what, err->file, file,
                  err->msg);
}

/* ---- truncated ---- */

START_TEST(t_every_prefix_of_a_case)
{
    size_t n;
    char *text = gqt_slurp_must(LP3 "/model.ini", &n);
    int n_fail = 0, n_ok = 0, n_line = 0;
    for (size_t cut = 0; cut < n; cut++) {
        gq_ini *ini = NULL;
        gq_error err;
        gq_error_clear(&err);
        int rc = gq_ini_parse_buffer("case/model.ini", text, cut, &ini, &err);
        if (!rc) rc = read_stage(ini, &err);
        gq_ini_free(ini);
        if (rc == GQ_OK) { n_ok++; continue; }
        ck_assert_msg(rc == GQ_EINPUT, "cut at %zu: status %d (%s)", cut, rc, err.msg);
        assert_clear_error(&err, "case/model.ini", "truncated");
        ck_assert_msg(err.line > 0 || err.key[0] || strstr(err.msg, "empty"),
                      "cut at %zu: no line, no key: %s", cut, err.msg);
        n_line += err.line > 0;
        n_fail++;
    }
    /* a cut inside the last value can leave a valid (but different) case:
    ** "k_rp_N_per_m = 5.0" for "5.0e8"; every earlier cut misses a key */
    ck_assert_int_ge(n_fail, (int)n - 8);
    ck_assert_int_le(n_ok, 8);
    ck_assert_int_ge(n_line, n_fail / 2);   /* mostly at the section header of the missing key */
    /* the whole file is valid */
    gq_ini *ini = NULL;
    ck_assert_int_eq(gq_ini_parse_buffer("model.ini", text, n, &ini, NULL), GQ_OK);
    ck_assert_int_eq(read_stage(ini, NULL), GQ_OK);
    gq_ini_free(ini);
    /* and a truncated file on disk says which file */
    char *dir = make_tmpdir();
    char p[200];
    snprintf(p, sizeof p, "%s/model.ini", dir);
    spit(p, text, n / 2);
    gq_error err;
    ck_assert_int_eq(gq_ini_read(p, &ini, &err) || read_stage(ini, &err), GQ_EINPUT);
    gq_ini_free(ini);
    ck_assert_str_eq(err.file, p);
    free(text);
    rm_rf(dir);
}
END_TEST

/* ---- binary and special files ---- */

static unsigned lcg(unsigned *s) { return *s = *s * 1664525u + 1013904223u; }

START_TEST(t_binary_files)
{
    char *dir = make_tmpdir();
    char p[200];
    snprintf(p, sizeof p, "%s/model.ini", dir);
    gq_ini *ini = NULL;
    gq_error err;
    /* seeded random bytes */
    unsigned seed = 12345;
    unsigned char buf[2048];
    for (int trial = 0; trial < 32; trial++) {
        size_t len = 1 + lcg(&seed) % sizeof buf;
        for (size_t i = 0; i < len; i++) buf[i] = (unsigned char)(lcg(&seed) >> 24);
        spit(p, buf, len);
        gq_error_clear(&err);
        int rc = gq_ini_read(p, &ini, &err);
        ck_assert_ptr_null(ini);
        ck_assert_msg(rc == GQ_EINPUT, "trial %d: %d %s", trial, rc, err.msg);
        assert_clear_error(&err, p, "random bytes");
        ck_assert_int_ge(err.line, 1);
    }
    /* the case written as UTF-16LE with a BOM (an editor's "Unicode") */
    size_t n;
    char *text = gqt_slurp_must(LP3 "/model.ini", &n);
    unsigned char *u16 = malloc(2 * n + 2);
    u16[0] = 0xFF;
    u16[1] = 0xFE;
    for (size_t i = 0; i < n; i++) { u16[2 + 2 * i] = (unsigned char)text[i]; u16[3 + 2 * i] = 0; }
    spit(p, u16, 2 * n + 2);
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "binary content"));
    ck_assert_int_eq(err.line, 1);
    free(u16);
    /* gzip and PNG headers, a text file with one stray control byte on line 20 */
    static const unsigned char gz[] = { 0x1f, 0x8b, 0x08, 0x00, 0, 0, 0, 0, 0, 3, 'x', 'y' };
    static const unsigned char png[] = { 0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13 };
    spit(p, gz, sizeof gz);
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_EINPUT);
    spit(p, png, sizeof png);
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "binary content"));
    size_t off = 0;
    for (int l = 1; l < 20; l++) off = (size_t)(strchr(text + off, '\n') - text) + 1;
    text[off + 1] = 0x1b; /* ESC */
    spit(p, text, n);
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_EINPUT);
    ck_assert_int_eq(err.line, 20);
    ck_assert_ptr_nonnull(strstr(err.msg, "0x1b"));
    free(text);
    rm_rf(dir);
}
END_TEST

START_TEST(t_special_files)
{
    char *dir = make_tmpdir();
    char p[200];
    gq_ini *ini = NULL;
    gq_error err;
    /* 5 GiB, sparse: refused from its size, never read into memory */
    snprintf(p, sizeof p, "%s/huge.ini", dir);
    int fd = open(p, O_CREAT | O_WRONLY | O_TRUNC, 0644);
    ck_assert_int_ge(fd, 0);
    ck_assert_int_eq(ftruncate(fd, 5LL * 1024 * 1024 * 1024), 0);
    close(fd);
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_EINPUT);
    ck_assert_ptr_nonnull(strstr(err.msg, "too large"));
    assert_clear_error(&err, p, "huge");
    /* a FIFO nobody writes to: refused at once (opening it must not block) */
    snprintf(p, sizeof p, "%s/fifo.ini", dir);
    ck_assert_int_eq(mkfifo(p, 0644), 0);
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_EIO);
    ck_assert_ptr_nonnull(strstr(err.msg, "not a regular file"));
    /* a device and a folder */
    ck_assert_int_eq(gq_ini_read("/dev/zero", &ini, &err), GQ_EIO);
    ck_assert_int_eq(gq_ini_read(dir, &ini, &err), GQ_EIO);
    ck_assert_ptr_null(ini);
    /* legal but large: 3.5 MiB of comments around the case reads fine */
    size_t n;
    char *text = gqt_slurp_must(LP3 "/model.ini", &n);
    size_t big = 3500u * 1024;
    char *t = malloc(big + n + 1);
    for (size_t i = 0; i < big; i++) t[i] = (i % 80 == 79) ? '\n' : ';';
    memcpy(t + big, text, n);
    snprintf(p, sizeof p, "%s/big.ini", dir);
    spit(p, t, big + n);
    ck_assert_int_eq(gq_ini_read(p, &ini, &err), GQ_OK);
    ck_assert_int_eq(read_stage(ini, &err), GQ_OK);
    const gq_ini_entry *e = gq_ini_find(ini, "stage.1", "m_s_kg");
    ck_assert_int_gt(e->line, (int)(big / 80));
    gq_ini_free(ini);
    free(t);
    free(text);
    rm_rf(dir);
}
END_TEST

/* ---- the pipeline: bad input, unwritable OUT, previous package kept ---- */

static int run_pipeline_t(const char *case_dir, const char *out, const char *templates, gq_error *err)
{
    gq_pipeline_opts o = { 0 };
    o.case_dir = case_dir;
    o.out_dir = out;
    o.template_dir = templates;
    o.command_line = "test_robust";
    o.only = "modal";
    gq_pipeline_summary s;
    gq_error_clear(err);
    return gq_pipeline_run(&o, &s, err);
}

static int run_pipeline(const char *case_dir, const char *out, gq_error *err)
{
    return run_pipeline_t(case_dir, out, "templates", err);
}

static void make_case(const char *dir, const void *model, size_t n)
{
    char p[300];
    mkdir(dir, 0777);
    snprintf(p, sizeof p, "%s/model.ini", dir);
    spit(p, model, n);
    size_t m;
    char *x = gqt_slurp_must(LP3 "/expected.ini", &m);
    snprintf(p, sizeof p, "%s/expected.ini", dir);
    spit(p, x, m);
    free(x);
}

/* "name sha256" of every file under dir (recursive), sorted, into a string. */
static char *tree_digest(const char *dir)
{
    char cmd[400];
    snprintf(cmd, sizeof cmd, "cd '%s' && find . -type f -print0 | sort -z | xargs -0 sha256sum", dir);
    FILE *f = popen(cmd, "r");
    ck_assert_ptr_nonnull(f);
    size_t cap = 1 << 16, len = 0;
    char *s = malloc(cap);
    size_t r;
    while ((r = fread(s + len, 1, cap - len - 1, f)) > 0) {
        len += r;
        if (cap - len < 1024) s = realloc(s, cap *= 2);
    }
    s[len] = 0;
    pclose(f);
    return s;
}

START_TEST(t_bad_case_through_pipeline)
{
    char *dir = make_tmpdir();
    char cdir[200], out[200], p[300];
    snprintf(cdir, sizeof cdir, "%s/case", dir);
    snprintf(out, sizeof out, "%s/out", dir);
    unsigned char junk[256];
    unsigned seed = 7;
    for (size_t i = 0; i < sizeof junk; i++) junk[i] = (unsigned char)(lcg(&seed) >> 24);
    make_case(cdir, junk, sizeof junk);
    gq_error err;
    ck_assert_int_eq(run_pipeline(cdir, out, &err), GQ_EINPUT);
    snprintf(p, sizeof p, "%s/model.ini", cdir);
    assert_clear_error(&err, p, "binary model.ini");
    ck_assert_int_ge(err.line, 1);
    /* no partial package: nothing was created */
    struct stat st;
    ck_assert_int_ne(stat(out, &st), 0);
    rm_rf(dir);
}
END_TEST

START_TEST(t_unwritable_out)
{
    char *dir = make_tmpdir();
    char file[200], out[300];
    snprintf(file, sizeof file, "%s/a-file", dir);
    spit(file, "x", 1);
    gq_error err;
    /* below a regular file (refused even for root) */
    snprintf(out, sizeof out, "%s/out", file);
    int rc = run_pipeline(LP3, out, &err);
    ck_assert_int_eq(rc, GQ_EIO);
    ck_assert_msg(strstr(err.file, "a-file") != NULL, "error names '%s': %s", err.file, err.msg);
    ck_assert_ptr_null(strchr(err.msg, '\n'));
    /* OUT is a regular file */
    rc = run_pipeline(LP3, file, &err);
    ck_assert_int_eq(rc, GQ_EIO);
    ck_assert_ptr_null(strchr(err.msg, '\n'));
    /* a read-only folder (only meaningful when not root: root writes anyway) */
    if (geteuid() != 0) {
        snprintf(out, sizeof out, "%s/ro", dir);
        ck_assert_int_eq(mkdir(out, 0555), 0);
        ck_assert_int_eq(run_pipeline(LP3, out, &err), GQ_EIO);
        chmod(out, 0755);
    }
    rm_rf(dir);
}
END_TEST

START_TEST(t_failed_run_keeps_previous_package)
{
    char *dir = make_tmpdir();
    char out[200], cdir[200], p[300];
    snprintf(out, sizeof out, "%s/out", dir);
    snprintf(cdir, sizeof cdir, "%s/case", dir);
    gq_error err;
    ck_assert_msg(run_pipeline(LP3, out, &err) == GQ_OK, "%s", err.msg);
    char *before = tree_digest(out);
    ck_assert_ptr_nonnull(strstr(before, "results.json"));
    /* truncated, binary, and a case with an unknown key, into the same OUT */
    size_t n;
    char *text = gqt_slurp_must(LP3 "/model.ini", &n);
    const char *bad_variants[3];
    char unknown[8192];
    snprintf(unknown, sizeof unknown, "%s\n[stage.1.extra]\nfoo = 1\n", text);
    bad_variants[0] = "[system]\nname = x\nstages = 1\n[stage.1]\nplanets = 3\nm_s_kg = 0.";
    bad_variants[1] = "\x01\x02\x03\x04 binary";
    bad_variants[2] = unknown;
    for (int v = 0; v < 3; v++) {
        rm_rf(cdir);
        make_case(cdir, bad_variants[v], strlen(bad_variants[v]));
        int rc = run_pipeline(cdir, out, &err);
        ck_assert_msg(rc == GQ_EINPUT, "variant %d: %d %s", v, rc, err.msg);
        snprintf(p, sizeof p, "%s/model.ini", cdir);
        assert_clear_error(&err, p, "bad variant");
        char *after = tree_digest(out);
        ck_assert_msg(strcmp(before, after) == 0, "variant %d changed OUT:\n%s\nvs\n%s", v, before, after);
        free(after);
    }
    /* a failure late in the run, after the staging folder was filled (the
    ** report cannot find its templates): OUT is still the earlier package */
    int rc = run_pipeline_t(LP3, out, "/nonexistent-templates", &err);
    ck_assert_msg(rc != GQ_OK, "a run without templates succeeded");
    ck_assert_ptr_null(strchr(err.msg, '\n'));
    char *after = tree_digest(out);
    ck_assert_msg(strcmp(before, after) == 0, "late failure changed OUT");
    free(after);
    /* no staging folder is left behind */
    char cmd[300];
    snprintf(cmd, sizeof cmd, "ls -a '%s' | grep -q staging", out);
    ck_assert_int_ne(system(cmd), 0);
    free(before);
    free(text);
    rm_rf(dir);
}
END_TEST

/* ---- numerical faults ---- */

static gq_model *lp3_model(double support_scale)
{
    gq_ini *ini = NULL;
    gq_error err;
    ck_assert_int_eq(gq_ini_read(LP3 "/model.ini", &ini, &err), GQ_OK);
    gq_case *c = NULL;
    ck_assert_int_eq(gq_case_parse(ini, LP3, &c, &err), GQ_OK);
    gq_stage_case *s = &c->stage[0];
    double *k[] = { &s->k_sx, &s->k_sy, &s->k_su, &s->k_rx, &s->k_ry, &s->k_ru,
                    &s->k_cx, &s->k_cy, &s->k_cu };
    for (size_t i = 0; i < sizeof k / sizeof k[0]; i++) *k[i] *= support_scale;
    gq_model *m = NULL;
    ck_assert_msg(gq_model_build(c, &m, &err) == GQ_OK, "%s", err.msg);
    gq_case_free(c);
    gq_ini_free(ini);
    return m;
}

static int n_rigid(const gq_modal *md)
{
    int k = 0;
    for (int i = 0; i < md->n; i++) k += md->type[i] == GQ_MODE_RIGID;
    return k;
}

START_TEST(t_modal_faults)
{
    gq_model *m = lp3_model(1.0);
    int n = m->ndof;
    size_t nn = (size_t)n * n;
    double *K = malloc(nn * sizeof *K);
    gq_modal *md = gq_modal_alloc(n);
    gq_error err;
    /* as shipped: sun and carrier free, ring held -> one mechanism, one rigid mode */
    gq_model_stiffness(m, K);
    ck_assert_int_eq(gq_modal_solve(m, K, md, &err), GQ_OK);
    ck_assert_int_eq(n_rigid(md), 1);
    /* a negative spring (calibration gone wrong): k_ru = 1e9 - 2e9 on u_r */
    int ur = gq_model_idx_ring(m, 0) + 2;
    K[ur + (size_t)ur * n] -= 2.0e9;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_modal_solve(m, K, md, &err), GQ_ENUMERIC);
    ck_assert_ptr_nonnull(strstr(err.msg, "indefinite"));
    /* asymmetric */
    gq_model_stiffness(m, K);
    K[1] += 1.0;
    ck_assert_int_eq(gq_modal_solve(m, K, md, &err), GQ_ENUMERIC);
    ck_assert_ptr_nonnull(strstr(err.msg, "not symmetric"));
    /* NaN in K */
    gq_model_stiffness(m, K);
    K[5 + 5 * (size_t)n] = NAN;
    ck_assert_int_eq(gq_modal_solve(m, K, md, &err), GQ_ENUMERIC);
    ck_assert_ptr_nonnull(strstr(err.msg, "NaN"));
    /* a zero mass: M singular */
    gq_model_stiffness(m, K);
    int xs = gq_model_idx_sun(m, 0);
    m->M[xs + (size_t)xs * n] = 0.0;
    ck_assert_int_eq(gq_modal_solve(m, K, md, &err), GQ_ENUMERIC);
    ck_assert_ptr_nonnull(strstr(err.msg, "not positive definite"));
    gq_model_free(m);
    /* every central support removed (sun, ring, carrier free): a mechanism.
    ** K = B^T diag(k) B with B the incidence vectors of the springs and
    ** meshes (k > 0), so the zero modes are the null space of B: their count,
    ** ndof - rank(B), comes independently from an SVD of B */
    m = lp3_model(0.0);
    gq_model_stiffness(m, K);
    ck_assert_msg(gq_modal_solve(m, K, md, &err) == GQ_OK, "%s", err.msg);
    int nb = 0;
    double *B = calloc((size_t)(m->n_spring + m->n_mesh) * n, sizeof *B);   /* column-major rows x n */
    int ldb = m->n_spring + m->n_mesh;
    for (int sp = 0; sp < m->n_spring; sp++) {
        if (!(m->spring[sp].k_N_per_m > 0)) continue;
        for (int a = 0; a < m->spring[sp].nnz; a++)
            B[nb + (size_t)m->spring[sp].idx[a] * ldb] += m->spring[sp].coef[a];
        nb++;
    }
    for (int e = 0; e < m->n_mesh; e++) {
        for (int a = 0; a < m->mesh[e].nnz; a++) B[nb + (size_t)m->mesh[e].idx[a] * ldb] += m->mesh[e].coef[a];
        nb++;
    }
    double sv[64], superb[64];
    ck_assert_int_eq((int)LAPACKE_dgesvd(LAPACK_COL_MAJOR, 'N', 'N', nb, n, B, ldb, sv, NULL, 1, NULL, 1, superb), 0);
    int rank = 0;
    int nsv = nb < n ? nb : n;
    for (int i = 0; i < nsv; i++) rank += sv[i] > 1e-10 * sv[0];
    free(B);
    /* 6 meshes + 6 planet bearings (k_pr, k_pt), independent, on 18 coordinates */
    ck_assert_int_eq(nb, 12);
    ck_assert_int_eq(rank, 12);
    ck_assert_int_eq(n_rigid(md), n - rank);
    for (int i = 0; i < n - rank; i++) ck_assert(md->freq_hz[i] < 1e-3);
    ck_assert(md->freq_hz[n - rank] > 1.0);
    /* ... and the frequencies are numbers that the store accepts */
    gq_results *r = gq_results_alloc();
    ck_assert_int_eq(gq_results_put_vector(r, "modal.frequencies_hz", "Hz", n, md->freq_hz, &err), GQ_OK);
    gq_results_free(r);
    gq_model_free(m);
    gq_modal_free(md);
    free(K);
}
END_TEST

START_TEST(t_nan_never_stored)
{
    gq_results *r = gq_results_alloc();
    gq_error err;
    double good[3] = { 1, 2, 3 };
    ck_assert_int_eq(gq_results_put_vector(r, "a.v", "m", 3, good, &err), GQ_OK);
    const double bad[3][3] = { { 1, NAN, 3 }, { INFINITY, 2, 3 }, { 1, 2, -INFINITY } };
    const int where[3] = { 1, 0, 2 };
    for (int b = 0; b < 3; b++) {
        gq_error_clear(&err);
        ck_assert_int_eq(gq_results_put_vector(r, "a.v", "m", 3, bad[b], &err), GQ_ENUMERIC);
        ck_assert_str_eq(err.key, "a.v");
        char frag[32];
        snprintf(frag, sizeof frag, "element %d", where[b]);
        ck_assert_msg(strstr(err.msg, frag) != NULL, "%s", err.msg);
        /* the earlier value is kept as it was */
        const gq_value *v = gq_results_get(r, "a.v");
        ck_assert(v && v->data[0] == 1 && v->data[1] == 2 && v->data[2] == 3);
        ck_assert_int_eq(r->n, 1);
    }
    ck_assert_int_eq(gq_results_put_scalar(r, "a.s", "-", NAN, &err), GQ_ENUMERIC);
    ck_assert_ptr_null(gq_results_get(r, "a.s"));
    double tab[4] = { 0, 1, 2, NAN };
    ck_assert_int_eq(gq_results_put(r, "a.t", "-", NULL, 2, 2, tab, NULL, NULL, &err), GQ_ENUMERIC);
    ck_assert_ptr_null(gq_results_get(r, "a.t"));

    /* a check whose computed value is NaN is written as null, never as a
    ** number, and reads back as NaN */
    gq_checks *k = calloc(1, sizeof *k);
    k->c = calloc(1, sizeof *k->c);
    k->n = k->cap = 1;
    snprintf(k->c[0].id, sizeof k->c[0].id, "x.bad");   /* (no "nan" in any string of the file) */
    k->c[0].reference = 1.0;
    k->c[0].computed = NAN;
    k->c[0].deviation = INFINITY;
    k->c[0].verdict = GQ_VERDICT_ERROR;
    char *dir = make_tmpdir();
    char p[200];
    snprintf(p, sizeof p, "%s/results.json", dir);
    ck_assert_int_eq(gq_io_write_results_json(p, NULL, r, k, NULL, &err), GQ_OK);
    size_t n;
    char *text = gqt_slurp_must(p, &n);
    for (size_t i = 0; i < n; i++) text[i] = (char)tolower((unsigned char)text[i]);
    ck_assert_ptr_null(strstr(text, "nan"));
    ck_assert_ptr_null(strstr(text, "inf"));
    free(text);
    gq_result_set *s = NULL;
    ck_assert_int_eq(gq_io_read_results(p, &s, &err), GQ_OK);
    ck_assert(isnan(s->checks->c[0].computed));
    ck_assert(isnan(s->checks->c[0].deviation));
    ck_assert(s->checks->c[0].reference == 1.0);
    gq_result_set_free(s);
    gq_checks_free(k);
    gq_results_free(r);
    rm_rf(dir);
}
END_TEST

/* ---- integrator failures ---- */

typedef struct ode_case {
    int mode;
    long max_steps;
    const char *frag;      /* expected in the message */
    double t_fail_lo, t_fail_hi;
} ode_case;

static int fault_rhs(double t, const double *y, double *yd, void *user)
{
    const ode_case *oc = user;
    yd[0] = y[1];
    yd[1] = -100.0 * y[0];                     /* w = 10 rad/s */
    switch (oc->mode) {
    case 1: if (t > 0.5) return -1; break;      /* fatal */
    case 2: if (t > 0.5) return 1; break;       /* recoverable, forever */
    case 3: if (t > 0.5) yd[1] = NAN; break;    /* a NaN from the model */
    case 4: yd[1] = 1e3 * y[0] * y[0]; break;   /* y'' = 1e3 y^2: blows up near t = 0.09 s */
    default: break;
    }
    return 0;
}

static const ode_case ODE_CASES[] = {
    { 1, 0, "ARK_RHSFUNC_FAIL", 0.5, 0.51 },
    { 2, 0, "ARK_UNREC_RHSFUNC_ERR", 0.5, 0.51 },
    { 3, 0, "RHSFUNC_ERR", 0.5, 0.51 },
    { 4, 0, "RHSFUNC_ERR", 0.05, 0.2 },
    { 0, 10, "ARK_TOO_MUCH_WORK", 0.0, 0.1 },
};

START_TEST(t_integrator_failures)
{
    const ode_case *oc = &ODE_CASES[_i];
    gq_error err;
    gq_error_clear(&err);
    gq_ode *o = gq_ode_alloc(2, fault_rhs, (void *)oc, 1e-8, 1e-12, &err);
    ck_assert_ptr_nonnull(o);
    double y0[2] = { 1, 0 }, y[2] = { 42, 42 };
    ck_assert_int_eq(gq_ode_reset(o, 0.0, y0, &err), GQ_OK);
    if (oc->max_steps) ck_assert_int_eq(gq_ode_set_max_num_steps(o, oc->max_steps, &err), GQ_OK);
    int rc = gq_ode_advance(o, 3.0, y, &err);
    ck_assert_int_eq(rc, GQ_ESOLVER);
    ck_assert_msg(strstr(err.msg, oc->frag) != NULL, "case %d: %s", _i, err.msg);
    ck_assert_ptr_null(strchr(err.msg, '\n'));
    /* the message names the time reached */
    const char *t = strstr(err.msg, "at t = ");
    ck_assert_ptr_nonnull(t);
    double tf = atof(t + 7);
    ck_assert_msg(tf >= oc->t_fail_lo && tf <= oc->t_fail_hi, "case %d: failed at %g s", _i, tf);
    /* the output is not overwritten with a failed state */
    ck_assert(y[0] == 42 && y[1] == 42);
    gq_ode_free(o);
}
END_TEST

Suite *suite_robust(void)
{
    Suite *s = suite_create("robust");
    TCase *tc = tcase_create("input");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, t_every_prefix_of_a_case);
    tcase_add_test(tc, t_binary_files);
    tcase_add_test(tc, t_special_files);
    suite_add_tcase(s, tc);
    tc = tcase_create("output");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, t_bad_case_through_pipeline);
    tcase_add_test(tc, t_unwritable_out);
    tcase_add_test(tc, t_failed_run_keeps_previous_package);
    suite_add_tcase(s, tc);
    tc = tcase_create("numeric");
    tcase_set_timeout(tc, 30);
    tcase_add_test(tc, t_modal_faults);
    tcase_add_test(tc, t_nan_never_stored);
    tcase_add_loop_test(tc, t_integrator_failures, 0, (int)(sizeof ODE_CASES / sizeof ODE_CASES[0]));
    suite_add_tcase(s, tc);
    return s;
}
