/*
** test_io.c -- unit tests of the evidence-package writers (src/io/):
** SHA-256 on the NIST FIPS 180-4 example vectors, MANIFEST.sha256 (checked
** with coreutils' sha256sum -c as an independent verifier), the CSV data
** files, junit.xml (well-formed XML, one testcase per check, escaping), and
** results.json written and read back with jansson.
*/
#define _XOPEN_SOURCE 700
#include <check.h>
#include <ctype.h>
#include <fcntl.h>
#include <ftw.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fixtures.h"
#include "gq_io.h"
#include "gq_modal.h"
#include "../../src/io/io_internal.h"

/* ---- helpers ------------------------------------------------------------ */

static int rm_one(const char *p, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb; (void)flag; (void)ftw;
    return remove(p);
}

static void rm_tree(const char *dir)
{
    nftw(dir, rm_one, 16, FTW_DEPTH | FTW_PHYS);
}

static char *make_tmpdir(void)
{
    static char buf[64];
    snprintf(buf, sizeof buf, "/tmp/gq_test_io_XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(buf));
    return buf;
}

static void put_file(const char *path, const char *text, size_t n)
{
    FILE *f = fopen(path, "wb");
    ck_assert_ptr_nonnull(f);
    ck_assert_uint_eq(fwrite(text, 1, n, f), n);
    fclose(f);
}

/* ---- SHA-256 ------------------------------------------------------------ */

START_TEST(test_sha256_nist)
{
    /* FIPS 180-4 examples (NIST CSRC "SHA256.pdf", "SHA2_Additional.pdf"). */
    char hex[65];
    gq_io_sha256_hex("abc", 3, hex);
    ck_assert_str_eq(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    gq_io_sha256_hex("", 0, hex);
    ck_assert_str_eq(hex, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    const char *m448 = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"; /* 448 bits */
    gq_io_sha256_hex(m448, strlen(m448), hex);
    ck_assert_str_eq(hex, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    const char *m896 = "abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmno"
                       "ijklmnopjklmnopqklmnopqrlmnopqrsmnopqrstnopqrstu";
    gq_io_sha256_hex(m896, strlen(m896), hex);
    ck_assert_str_eq(hex, "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
    /* One million 'a', streamed in chunks of 7 bytes (crosses every block
    ** boundary offset). */
    gq_sha256 s;
    gq_io_sha256_init(&s);
    char chunk[7];
    memset(chunk, 'a', sizeof chunk);
    size_t left = 1000000;
    while (left) {
        size_t n = left < sizeof chunk ? left : sizeof chunk;
        gq_io_sha256_update(&s, chunk, n);
        left -= n;
    }
    unsigned char d[32];
    gq_io_sha256_final(&s, d);
    static const unsigned char want[32] = {
        0xcd, 0xc7, 0x6e, 0x5c, 0x99, 0x14, 0xfb, 0x92, 0x81, 0xa1, 0xc7, 0xe2, 0x84, 0xd7, 0x3e, 0x67,
        0xf1, 0x80, 0x9a, 0x48, 0xa4, 0x97, 0x20, 0x0e, 0x04, 0x6d, 0x39, 0xcc, 0xc7, 0x11, 0x2c, 0xd0 };
    ck_assert_mem_eq(d, want, 32);
    /* 55, 56 and 64 bytes: the padding edge cases give the one-shot result
    ** whether fed at once or byte by byte. */
    const size_t lens[3] = { 55, 56, 64 };
    for (int t = 0; t < 3; t++) {
        char msg[64], h1[65], h2[65];
        for (size_t i = 0; i < lens[t]; i++) msg[i] = (char)('A' + (int)(i % 26));
        gq_io_sha256_hex(msg, lens[t], h1);
        gq_io_sha256_init(&s);
        for (size_t i = 0; i < lens[t]; i++) gq_io_sha256_update(&s, msg + i, 1);
        gq_io_sha256_final(&s, d);
        for (int i = 0; i < 32; i++) snprintf(h2 + 2 * i, 3, "%02x", d[i]);
        ck_assert_str_eq(h1, h2);
    }
}
END_TEST

START_TEST(test_sha256_file_and_manifest)
{
    char *dir = make_tmpdir();
    char p[256], q[256], hex[65], want[65];
    snprintf(p, sizeof p, "%s/abc.txt", dir);
    put_file(p, "abc", 3);
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_io_sha256_file(p, hex, &err), GQ_OK);
    ck_assert_str_eq(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    snprintf(q, sizeof q, "%s/none", dir);
    ck_assert_int_eq(gq_io_sha256_file(q, hex, &err), GQ_EIO);
    ck_assert_str_eq(err.file, q);

    /* A small tree: files in sub folders, an empty file, a symlink (skipped). */
    snprintf(q, sizeof q, "%s/sub", dir);
    ck_assert_int_eq(mkdir(q, 0777), 0);
    snprintf(q, sizeof q, "%s/sub/deeper", dir);
    ck_assert_int_eq(mkdir(q, 0777), 0);
    snprintf(q, sizeof q, "%s/sub/deeper/z.bin", dir);
    put_file(q, "\0\1\2", 3);
    snprintf(q, sizeof q, "%s/sub/empty", dir);
    put_file(q, "", 0);
    snprintf(q, sizeof q, "%s/B.csv", dir);
    put_file(q, "x\n", 2);
    snprintf(q, sizeof q, "%s/link", dir);
    ck_assert_int_eq(symlink("abc.txt", q), 0);
    ck_assert_int_eq(gq_io_write_manifest(dir, &err), GQ_OK);
    /* Rewriting does not list the manifest itself. */
    ck_assert_int_eq(gq_io_write_manifest(dir, &err), GQ_OK);
    snprintf(q, sizeof q, "%s/MANIFEST.sha256", dir);
    char *m = gqt_slurp_must(q, NULL);
    char expect[2048];
    char h_b[65], h_z[65], h_e[65];
    gq_io_sha256_hex("x\n", 2, h_b);
    gq_io_sha256_hex("\0\1\2", 3, h_z);
    gq_io_sha256_hex("", 0, h_e);
    gq_io_sha256_hex("abc", 3, want);
    /* bytewise order: 'B' (0x42) < 'a' < 's' */
    snprintf(expect, sizeof expect, "%s  B.csv\n%s  abc.txt\n%s  sub/deeper/z.bin\n%s  sub/empty\n",
             h_b, want, h_z, h_e);
    ck_assert_str_eq(m, expect);
    free(m);
    snprintf(q, sizeof q, "%s/MANIFEST.sha256.tmp", dir);
    ck_assert_int_ne(access(q, F_OK), 0);
    /* Independent verifier: GNU coreutils. */
    char cmd[512];
    snprintf(cmd, sizeof cmd, "cd '%s' && sha256sum --quiet -c MANIFEST.sha256 >/dev/null 2>&1", dir);
    ck_assert_int_eq(system(cmd), 0);
    ck_assert_int_eq(gq_io_write_manifest("/nonexistent/gq", &err), GQ_EIO);
    rm_tree(dir);
}
END_TEST

/* ---- CSV ---------------------------------------------------------------- */

START_TEST(test_csv)
{
    char *dir = make_tmpdir();
    char data[300];
    snprintf(data, sizeof data, "%s/data", dir);
    gq_results *r = gq_results_alloc();
    double curve[6] = { 0, 1.5, 0.001, 2.25, 0.002, -1e-12 };
    const char *cols[2] = { "t [s]", "x, y [m]" };
    ck_assert_int_eq(gq_results_put(r, "sweep.curve", "-", NULL, 3, 2, curve, cols, NULL, NULL), GQ_OK);
    double sh[4] = { 0.6, -0.8, 0.8, 0.6 };
    const char *rows[2] = { "s1.x_s", "s1.\"q\"" };
    ck_assert_int_eq(gq_results_put(r, "modal.shapes_unit", "-", NULL, 2, 2, sh, NULL, rows, NULL), GQ_OK);
    double one_col[2] = { 3.14159265358979, 2 };
    const char *c1[1] = { "f [Hz]" };
    ck_assert_int_eq(gq_results_put(r, "a.named", "Hz", NULL, 2, 1, one_col, c1, NULL, NULL), GQ_OK);
    ck_assert_int_eq(gq_results_put_vector(r, "a.vec", "Hz", 2, one_col, NULL), GQ_OK);
    ck_assert_int_eq(gq_results_put_text(r, "a.text", "x", NULL), GQ_OK);
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_io_write_data_csv(data, r, &err), GQ_OK);
    char p[400];
    snprintf(p, sizeof p, "%s/sweep.curve.csv", data);
    char *t = gqt_slurp_must(p, NULL);
    ck_assert_str_eq(t, "t [s],\"x, y [m]\"\n0,1.5\n0.001,2.25\n0.002,-1e-12\n");
    free(t);
    snprintf(p, sizeof p, "%s/modal.shapes_unit.csv", data);
    t = gqt_slurp_must(p, NULL);
    ck_assert_str_eq(t, "row,col_1,col_2\ns1.x_s,0.6,-0.8\n\"s1.\"\"q\"\"\",0.8,0.6\n");
    free(t);
    snprintf(p, sizeof p, "%s/a.named.csv", data);
    t = gqt_slurp_must(p, NULL);
    ck_assert_str_eq(t, "f [Hz]\n3.14159265\n2\n");   /* %.9g */
    free(t);
    snprintf(p, sizeof p, "%s/a.vec.csv", data);
    ck_assert_int_ne(access(p, F_OK), 0);   /* plain vectors are not curves */
    snprintf(p, sizeof p, "%s/a.text.csv", data);
    ck_assert_int_ne(access(p, F_OK), 0);
    gq_results_free(r);
    rm_tree(dir);
}
END_TEST

/* ---- junit.xml ---------------------------------------------------------- */

/* A minimal well-formedness checker: balanced, properly nested elements,
** quoted attributes without raw '<', known entities only. Returns the number
** of <name> elements seen, or -1 when the text is not well formed. */
static int xml_count(const char *s, const char *name)
{
    char stack[32][64];
    int depth = 0, count = 0, roots = 0;
    const char *p = s;
    if (strncmp(p, "<?xml", 5) == 0) {
        p = strstr(p, "?>");
        if (!p) return -1;
        p += 2;
    }
    while (*p) {
        if (*p == '&') {
            const char *ents[] = { "&amp;", "&lt;", "&gt;", "&quot;", "&apos;", "&#10;", "&#9;", "&#13;" };
            int ok = 0;
            for (int i = 0; i < 8; i++)
                if (strncmp(p, ents[i], strlen(ents[i])) == 0) { p += strlen(ents[i]); ok = 1; break; }
            if (!ok) return -1;
            continue;
        }
        if (*p == '>') return -1;
        if ((unsigned char)*p < 0x20 && *p != '\n' && *p != '\t' && *p != '\r') return -1;
        if (*p != '<') { p++; continue; }
        p++;
        int closing = 0;
        if (*p == '/') { closing = 1; p++; }
        char tag[64];
        int n = 0;
        while (*p && (isalnum((unsigned char)*p) || *p == '-' || *p == '_') && n < 63) tag[n++] = *p++;
        tag[n] = 0;
        if (!n) return -1;
        if (closing) {
            if (*p != '>' || depth == 0 || strcmp(stack[depth - 1], tag) != 0) return -1;
            depth--;
            p++;
            continue;
        }
        /* attributes */
        for (;;) {
            while (*p == ' ' || *p == '\n') p++;
            if (*p == '>' || (*p == '/' && p[1] == '>')) break;
            while (*p && *p != '=' && *p != ' ' && *p != '>') p++;
            if (*p != '=' || p[1] != '"') return -1;
            p += 2;
            while (*p && *p != '"') {
                if (*p == '<') return -1;
                if (*p == '&') {
                    const char *q = strchr(p, ';');
                    if (!q || q - p > 6) return -1;
                }
                p++;
            }
            if (*p != '"') return -1;
            p++;
        }
        if (strcmp(tag, name) == 0) count++;
        if (depth == 0) roots++;
        if (*p == '/') { p += 2; continue; }
        p++;
        if (depth >= 32) return -1;
        snprintf(stack[depth++], 64, "%s", tag);
    }
    return (depth == 0 && roots == 1) ? count : -1;
}

static gq_checks *sample_checks(void)
{
    gq_checks *k = calloc(1, sizeof *k);
    k->n = k->cap = 4;
    k->c = calloc(4, sizeof *k->c);
    const int verdicts[4] = { GQ_VERDICT_PASS, GQ_VERDICT_FAIL, GQ_VERDICT_SKIP, GQ_VERDICT_ERROR };
    for (int i = 0; i < 4; i++) {
        gq_check *c = &k->c[i];
        snprintf(c->id, sizeof c->id, "table2.f%02d", i + 1);
        snprintf(c->analysis, sizeof c->analysis, "modal");
        snprintf(c->kind, sizeof c->kind, "freqset");
        snprintf(c->quantity, sizeof c->quantity, "modal.frequencies_hz");
        snprintf(c->unit, sizeof c->unit, "Hz");
        snprintf(c->tol_desc, sizeof c->tol_desc, "rel 2 %%");
        snprintf(c->source, sizeof c->source, "Xiao <2018> & \"table 2\" caf\xe9 \x01");
        c->reference = 94.0 + i;
        c->computed = 95.0 + i;
        c->deviation = (c->computed - c->reference) / c->reference;
        c->tolerance = 0.02;
        c->verdict = verdicts[i];
        c->role = i == 1 ? GQ_ROLE_CALIBRATION : GQ_ROLE_PREDICTION;
        c->line = 10 + i;
        snprintf(c->note, sizeof c->note, "ref order %d <- computed mode %d", i + 1, i + 1);
    }
    k->c[3].computed = NAN;
    k->c[3].deviation = NAN;
    snprintf(k->c[3].note, sizeof k->c[3].note, "modal.frequencies_hz not in the results");
    k->n_pass = k->n_fail = k->n_skip = k->n_error = 1;
    return k;
}

START_TEST(test_junit)
{
    char *dir = make_tmpdir();
    char p[300];
    snprintf(p, sizeof p, "%s/junit.xml", dir);
    gq_case *cs = calloc(1, sizeof *cs);
    snprintf(cs->name, sizeof cs->name, "xiao2018");
    gq_checks *k = sample_checks();
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_io_write_junit(p, cs, k, &err), GQ_OK);
    char *x = gqt_slurp_must(p, NULL);
    ck_assert_int_eq(xml_count(x, "testcase"), 4);
    ck_assert_int_eq(xml_count(x, "failure"), 2);
    ck_assert_int_eq(xml_count(x, "skipped"), 1);
    ck_assert_ptr_nonnull(strstr(x, "<testsuite name=\"xiao2018\" tests=\"4\" failures=\"2\" errors=\"0\" skipped=\"1\""));
    ck_assert_ptr_nonnull(strstr(x, "classname=\"xiao2018.modal\" name=\"table2.f02\""));
    ck_assert_ptr_nonnull(strstr(x, "<failure type=\"FAIL\""));
    ck_assert_ptr_nonnull(strstr(x, "<failure type=\"ERROR\""));
    ck_assert_ptr_nonnull(strstr(x, "Xiao &lt;2018&gt; &amp; &quot;table 2&quot; caf? ?"));
    ck_assert_ptr_nonnull(strstr(x, "computed 96 vs reference 95 Hz"));
    ck_assert_ptr_nonnull(strstr(x, "computed: n/a Hz"));
    free(x);
    /* A shape check has no reference number: the message gives value and tolerance. */
    k->c[1].reference = NAN;
    k->c[1].computed = 0.5;
    snprintf(k->c[1].unit, sizeof k->c[1].unit, "-");
    snprintf(k->c[1].tol_desc, sizeof k->c[1].tol_desc, "MAC >= 0.9");
    ck_assert_int_eq(gq_io_write_junit(p, cs, k, &err), GQ_OK);
    x = gqt_slurp_must(p, NULL);
    ck_assert_ptr_nonnull(strstr(x, "message=\"FAIL: computed 0.5 - outside MAC &gt;= 0.9 (ref order 2"));
    free(x);
    /* The checker itself rejects broken XML. */
    ck_assert_int_eq(xml_count("<a><b></a></b>", "a"), -1);
    ck_assert_int_eq(xml_count("<a x=\"1 & 2\"/>", "a"), -1);
    ck_assert_int_eq(xml_count("<a>x</a>", "a"), 1);
    /* No checks: still a valid document, and never green: one failing test case */
    gq_checks empty = { 0 };
    ck_assert_int_eq(gq_io_write_junit(p, NULL, &empty, &err), GQ_OK);
    x = gqt_slurp_must(p, NULL);
    ck_assert_int_eq(xml_count(x, "testcase"), 1);
    ck_assert_ptr_nonnull(strstr(x, "<failure type=\"NO CHECKS\""));
    ck_assert_int_eq(xml_count(x, "testsuite"), 1);
    free(x);
    snprintf(p, sizeof p, "%s/no/such/dir/junit.xml", dir);
    ck_assert_int_eq(gq_io_write_junit(p, cs, k, &err), GQ_EIO);
    free(cs);
    gq_checks_free(k);
    rm_tree(dir);
}
END_TEST

/* The digest memo: the manifest and the package digest with a memo are
** those without, and a file changed after it was hashed is hashed again,
** even with its size and modification time put back (its status-change
** time moved); a file added later is listed. */
START_TEST(test_manifest_memo)
{
    char *dir = make_tmpdir();
    char p[256], q[256], h0[65], h1[65];
    snprintf(p, sizeof p, "%s/a.txt", dir);
    put_file(p, "first", 5);
    snprintf(q, sizeof q, "%s/sub", dir);
    ck_assert_int_eq(mkdir(q, 0777), 0);
    for (int i = 0; i < 12; i++) {   /* more than the serial cut-off of the hashing loop */
        char f[300], t[16];
        snprintf(f, sizeof f, "%s/sub/f%02d", dir, i);
        int n = snprintf(t, sizeof t, "file %d", i);
        put_file(f, t, (size_t)n);
    }
    gq_error err;
    gq_error_clear(&err);
    gq_manifest_memo *memo = gq_manifest_memo_alloc();
    ck_assert_ptr_nonnull(memo);
    ck_assert_int_eq(gq_io_manifest_digest(dir, "r.pdf", h0, &err), GQ_OK);
    ck_assert_int_eq(gq_io_manifest_digest_memo(dir, "r.pdf", memo, h1, &err), GQ_OK);
    ck_assert_str_eq(h0, h1);
    /* a.txt rewritten in place, same size, its modification time put back */
    struct stat st;
    ck_assert_int_eq(stat(p, &st), 0);
    FILE *f = fopen(p, "r+");
    ck_assert_ptr_nonnull(f);
    fputs("FIRST", f);
    fclose(f);
    struct timespec tt[2] = { st.st_atim, st.st_mtim };
    ck_assert_int_eq(utimensat(AT_FDCWD, p, tt, 0), 0);
    snprintf(q, sizeof q, "%s/r.pdf", dir);   /* the file the digest left out, added */
    put_file(q, "%PDF", 4);
    ck_assert_int_eq(gq_io_manifest_digest_memo(dir, "r.pdf", memo, h1, &err), GQ_OK);
    ck_assert_int_eq(gq_io_manifest_digest(dir, "r.pdf", h0, &err), GQ_OK);
    ck_assert_str_eq(h0, h1);
    ck_assert_int_eq(gq_io_write_manifest_memo(dir, memo, &err), GQ_OK);
    snprintf(q, sizeof q, "%s/MANIFEST.sha256", dir);
    char *m1 = gqt_slurp_must(q, NULL);
    ck_assert_int_eq(gq_io_write_manifest(dir, &err), GQ_OK);
    char *m0 = gqt_slurp_must(q, NULL);
    ck_assert_str_eq(m0, m1);
    char hx[65];
    gq_io_sha256_hex("FIRST", 5, hx);
    ck_assert_ptr_nonnull(strstr(m1, hx));
    ck_assert_ptr_nonnull(strstr(m1, "  r.pdf\n"));
    free(m0);
    free(m1);
    gq_manifest_memo_free(memo);
    gq_manifest_memo_free(NULL);
    rm_tree(dir);
}
END_TEST

/* The data files' numbers are printf's %.9g, character for character, at
** the edges of the format too (signed zero, subnormal, huge, rounding up to
** a new power of ten, exponent switch points, a NaN). */
START_TEST(test_csv_numbers_as_printf)
{
    char *dir = make_tmpdir(), data[300], p[400];
    snprintf(data, sizeof data, "%s/data", dir);
    static const double v[] = { -0.0, 4.9e-324, 2.2250738585072014e-308, 1.7976931348623157e308, 9.9999999951,
                                0.000099999999951, 1e-5, 123456789.5, 1234567890123.0, -1.0 / 3.0, 0.1 + 0.2,
                                -2.5e-300, 1e16, NAN, INFINITY, -INFINITY };
    enum { N = sizeof v / sizeof v[0] };
    gq_results *r = gq_results_alloc();
    /* the store refuses non-finite values, so the table is put finite and then edited */
    double fin[2 * N];
    for (int i = 0; i < 2 * N; i++) fin[i] = 1.0;
    ck_assert_int_eq(gq_results_put(r, "x.edge", "-", NULL, N, 2, fin, NULL, NULL, NULL), GQ_OK);
    gq_value *e = &r->v[r->n - 1];
    for (int i = 0; i < N; i++) {
        e->data[2 * i] = v[i];
        e->data[2 * i + 1] = -v[N - 1 - i];
    }
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_io_write_data_csv(data, r, &err), GQ_OK);
    char want[4096] = "col_1,col_2\n";
    for (int i = 0; i < N; i++) {
        size_t l = strlen(want);
        snprintf(want + l, sizeof want - l, "%.9g,%.9g\n", v[i], -v[N - 1 - i]);
    }
    snprintf(p, sizeof p, "%s/x.edge.csv", data);
    char *t = gqt_slurp_must(p, NULL);
    ck_assert_str_eq(t, want);
    free(t);
    gq_results_free(r);
    rm_tree(dir);
}
END_TEST

/* ---- results.json ------------------------------------------------------- */

START_TEST(test_results_json_roundtrip)
{
    char *dir = make_tmpdir();
    char p[300];
    snprintf(p, sizeof p, "%s/results.json", dir);
    gq_case *cs = calloc(1, sizeof *cs);
    snprintf(cs->name, sizeof cs->name, "lin_parker1999/n3");
    snprintf(cs->title, sizeof cs->title, "Lin & Parker N = 3");
    snprintf(cs->dir, sizeof cs->dir, "reference/lin_parker1999/n3");
    gq_results *r = gq_results_alloc();
    /* 3 coordinates, 3 modes; frequency 1/3 exactly to test the digits */
    double f[3] = { 0.0, 1.0 / 3.0, 1.0 / 3.0 }, mult[3] = { 1, 2, 2 };
    double type[3] = { GQ_MODE_RIGID, GQ_MODE_TRANSLATIONAL, GQ_MODE_TRANSLATIONAL }, st[3] = { 1, 1, 1 };
    double phi[9] = { 1, 0, 0, 0, 0.6, -0.8, 0, 0.8, 0.6 };   /* row-major: coordinate x mode */
    const char *coord[3] = { "s1.x_s", "s1.y_s", "s1.u_s" };
    ck_assert_int_eq(gq_results_put(r, "modal.frequencies_hz", "Hz", "natural frequencies", 3, 1, f,
                                    NULL, NULL, NULL), GQ_OK);
    gq_results_put_vector(r, "modal.multiplicity", "-", 3, mult, NULL);
    gq_results_put_vector(r, "modal.type", "-", 3, type, NULL);
    gq_results_put_vector(r, "modal.stage", "-", 3, st, NULL);
    gq_results_put(r, "modal.shapes_unit", "-", "unit shapes", 3, 3, phi, NULL, coord, NULL);
    gq_results_put_scalar(r, "ls.pi_1", "-", 1.0305, NULL);
    gq_results_put_text(r, "modal.type_legend", "0 rotational ...", NULL);
    double tab[4] = { 0, 1, 0.5, 2 };
    const char *cols[2] = { "t [s]", "F [N]" };
    gq_results_put(r, "sweep.force", "N", "force", 2, 2, tab, cols, NULL, NULL);
    gq_checks *k = sample_checks();
    gq_run_info *info = calloc(1, sizeof *info);
    snprintf(info->version, sizeof info->version, "0.1.0");
    snprintf(info->git_commit, sizeof info->git_commit, "abc123");
    snprintf(info->command_line, sizeof info->command_line, "gearqual run x -o out");
    info->n_inputs = 1;
    snprintf(info->input_path[0], sizeof info->input_path[0], "reference/x/model.ini");
    snprintf(info->input_sha256[0], sizeof info->input_sha256[0], "%064d", 0);
    info->n_times = 2;
    snprintf(info->time_name[0], sizeof info->time_name[0], "read");
    info->time_s[0] = 0.001;
    snprintf(info->time_name[1], sizeof info->time_name[1], "modal");
    info->time_s[1] = 0.01;
    info->total_time_s = 0.02;

    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_io_write_results_json(p, cs, r, k, info, &err), GQ_OK);
    char tmp[320];
    snprintf(tmp, sizeof tmp, "%s.tmp", p);
    ck_assert_int_ne(access(tmp, F_OK), 0);

    json_error_t je;
    json_t *root = json_load_file(p, 0, &je);
    ck_assert_msg(root != NULL, "results.json does not parse: %s line %d", je.text, je.line);
    ck_assert_str_eq(json_string_value(json_object_get(root, "schema")), "gearqual-results/1");
    ck_assert_str_eq(json_string_value(json_object_get(json_object_get(root, "tool"), "git_commit")), "abc123");
    json_t *run = json_object_get(root, "run");
    ck_assert_str_eq(json_string_value(json_object_get(run, "command_line")), "gearqual run x -o out");
    json_t *in0 = json_array_get(json_object_get(run, "inputs"), 0);
    ck_assert_str_eq(json_string_value(json_object_get(in0, "path")), "reference/x/model.ini");
    ck_assert_int_eq((int)json_array_size(json_object_get(run, "stage_times")), 2);
    json_t *c = json_object_get(root, "case");
    ck_assert_str_eq(json_string_value(json_object_get(c, "name")), "lin_parker1999/n3");
    ck_assert_str_eq(json_string_value(json_object_get(c, "title")), "Lin & Parker N = 3");

    json_t *modal = json_object_get(json_object_get(root, "analyses"), "modal");
    json_t *fr = json_object_get(modal, "frequencies_hz");
    ck_assert(json_is_array(fr));
    ck_assert_int_eq((int)json_array_size(fr), 3);
    ck_assert(json_real_value(json_array_get(fr, 1)) == 1.0 / 3.0);   /* bit for bit */
    json_t *co = json_object_get(modal, "coordinates");
    ck_assert_str_eq(json_string_value(json_array_get(co, 2)), "s1.u_s");
    json_t *modes = json_object_get(modal, "modes");
    ck_assert_int_eq((int)json_array_size(modes), 3);
    json_t *m1 = json_array_get(modes, 1);
    ck_assert_int_eq((int)json_integer_value(json_object_get(m1, "index")), 2);
    ck_assert_int_eq((int)json_integer_value(json_object_get(m1, "multiplicity")), 2);
    ck_assert_str_eq(json_string_value(json_object_get(m1, "type")), "translational");
    ck_assert_str_eq(json_string_value(json_object_get(json_array_get(modes, 0), "type")), "rigid");
    ck_assert_int_eq((int)json_integer_value(json_object_get(m1, "stage")), 1);
    json_t *shape = json_object_get(m1, "shape");
    ck_assert_int_eq((int)json_array_size(shape), 3);
    ck_assert(json_real_value(json_array_get(shape, 1)) == 0.6);
    ck_assert(json_real_value(json_array_get(shape, 2)) == 0.8);
    /* generic values: unit + value / columns, rows, data */
    json_t *mu = json_object_get(modal, "multiplicity");
    ck_assert_str_eq(json_string_value(json_object_get(mu, "unit")), "-");
    ck_assert_int_eq((int)json_array_size(json_object_get(mu, "value")), 3);
    json_t *su = json_object_get(modal, "shapes_unit");
    ck_assert_str_eq(json_string_value(json_array_get(json_object_get(su, "rows"), 0)), "s1.x_s");
    ck_assert(json_is_null(json_object_get(su, "columns")));
    ck_assert(json_real_value(json_array_get(json_array_get(json_object_get(su, "data"), 1), 2)) == -0.8);
    ck_assert_str_eq(json_string_value(json_object_get(json_object_get(modal, "type_legend"), "value")),
                     "0 rotational ...");
    json_t *pi = json_object_get(json_object_get(json_object_get(root, "analyses"), "ls"), "pi_1");
    ck_assert(json_real_value(json_object_get(pi, "value")) == 1.0305);
    ck_assert_str_eq(json_string_value(json_object_get(pi, "unit")), "-");
    json_t *force = json_object_get(json_object_get(json_object_get(root, "analyses"), "sweep"), "force");
    ck_assert_str_eq(json_string_value(json_array_get(json_object_get(force, "columns"), 1)), "F [N]");
    ck_assert_str_eq(json_string_value(json_object_get(force, "unit")), "N");

    json_t *checks = json_object_get(root, "checks");
    ck_assert_int_eq((int)json_array_size(checks), 4);
    json_t *c1 = json_array_get(checks, 1);
    ck_assert_str_eq(json_string_value(json_object_get(c1, "id")), "table2.f02");
    ck_assert_str_eq(json_string_value(json_object_get(c1, "verdict")), "FAIL");
    ck_assert_str_eq(json_string_value(json_object_get(c1, "role")), "calibration");
    ck_assert(json_real_value(json_object_get(c1, "reference")) == 95.0);
    ck_assert(json_real_value(json_object_get(c1, "computed")) == 96.0);
    ck_assert_str_eq(json_string_value(json_object_get(c1, "source")), "Xiao <2018> & \"table 2\" caf? \x01");
    json_t *c3 = json_array_get(checks, 3);
    ck_assert(json_is_null(json_object_get(c3, "computed")));    /* NaN is null, never a number */
    ck_assert_str_eq(json_string_value(json_object_get(c3, "verdict")), "ERROR");
    json_t *sum = json_object_get(root, "summary");
    ck_assert_int_eq((int)json_integer_value(json_object_get(sum, "n_checks")), 4);
    ck_assert_int_eq((int)json_integer_value(json_object_get(sum, "n_error")), 1);
    ck_assert_str_eq(json_string_value(json_object_get(root, "verdict")), "FAIL");
    json_decref(root);

    /* Only passes and skips: PASS. NULL case/info are null. */
    k->c[1].verdict = GQ_VERDICT_PASS;
    k->c[3].verdict = GQ_VERDICT_SKIP;
    ck_assert_int_eq(gq_io_write_results_json(p, NULL, r, k, NULL, &err), GQ_OK);
    root = json_load_file(p, 0, &je);
    ck_assert_ptr_nonnull(root);
    ck_assert_str_eq(json_string_value(json_object_get(root, "verdict")), "PASS");
    ck_assert(json_is_null(json_object_get(root, "case")));
    ck_assert(json_is_null(json_object_get(root, "run")));
    json_decref(root);

    free(info);
    free(cs);
    gq_checks_free(k);
    gq_results_free(r);
    rm_tree(dir);
}
END_TEST

/* Whole-text read and write-then-rename: round trip (with a tail, past the
** first buffer), a missing file names itself, no .tmp is left behind. */
START_TEST(test_read_write_text)
{
    char *dir = make_tmpdir();
    char p[256], q[300];
    snprintf(p, sizeof p, "%s/t.txt", dir);
    gq_error err;
    gq_error_clear(&err);
    size_t big = 200000, n = 0;
    char *s = malloc(big + 1);
    ck_assert_ptr_nonnull(s);
    for (size_t i = 0; i < big; i++) s[i] = (char)('a' + i % 26);
    s[big] = 0;
    ck_assert_int_eq(gq_io_write_text(p, s, "\n", &err), GQ_OK);
    char *r = gq_io_read_text(p, &n, &err);
    ck_assert_ptr_nonnull(r);
    ck_assert_uint_eq(n, big + 1);
    ck_assert_int_eq(memcmp(r, s, big), 0);
    ck_assert_int_eq(r[big], '\n');
    ck_assert_int_eq(r[big + 1], 0);
    free(r);
    snprintf(q, sizeof q, "%s.tmp", p);
    ck_assert_int_ne(access(q, F_OK), 0);
    ck_assert_int_eq(gq_io_write_text(p, NULL, NULL, &err), GQ_OK);
    r = gq_io_read_text(p, &n, &err);
    ck_assert_ptr_nonnull(r);
    ck_assert_uint_eq(n, 0);
    free(r);
    snprintf(q, sizeof q, "%s/none", dir);
    ck_assert_ptr_null(gq_io_read_text(q, NULL, &err));
    ck_assert_int_eq(err.code, GQ_EIO);
    ck_assert_str_eq(err.file, q);
    snprintf(q, sizeof q, "%s/no/such/dir/x", dir);
    ck_assert_int_eq(gq_io_write_text(q, "x", NULL, &err), GQ_EIO);
    free(s);
    rm_tree(dir);
}
END_TEST

/* A document of the results.json shape: analyses of large and small values
** (tables with nulls, vectors, text with characters JSON escapes). */
static json_t *split_doc(void)
{
    json_t *root = json_object(), *an = json_object();
    json_object_set_new(root, "schema", json_string("x/1"));
    json_object_set_new(root, "run", json_pack("{s:f,s:[i,i]}", "total_time_s", 1.25, "t", 1, 2));
    for (int a = 0; a < 3; a++) {
        json_t *o = json_object();
        for (int k = 0; k < 5; k++) {
            json_t *v = json_object(), *d = json_array();
            int nrow = k * 97 + a, ncol = 1 + k % 3;
            json_object_set_new(v, "unit", json_string("m\t\"q\"\n"));
            for (int i = 0; i < nrow; i++) {
                json_t *row = json_array();
                for (int j = 0; j < ncol; j++)
                    json_array_append_new(row, (i + j) % 17 == 3 ? json_null() : json_real(sin(i * 0.37 + j) * 1e-7));
                json_array_append_new(d, row);
            }
            json_object_set_new(v, k == 4 ? "value" : "data", d);
            char key[16];
            snprintf(key, sizeof key, "v%d", k);
            json_object_set_new(o, key, v);
        }
        json_object_set_new(o, "text", json_pack("{s:s}", "value", "a\001b"));
        char name[16];
        snprintf(name, sizeof name, "an%d", a);
        json_object_set_new(an, name, o);
    }
    json_object_set_new(root, "analyses", an);
    json_object_set_new(root, "checks", json_pack("[{s:s},{s:n}]", "id", "c1", "v"));
    return root;
}

/* The document dumped on the threads in pieces is the plain dump byte for
** byte, whatever is split (nothing, the large values, every value). */
START_TEST(test_dump_json_split_same_bytes)
{
    char *dir = make_tmpdir(), p0[256], p1[256];
    gq_error err;
    gq_error_clear(&err);
    snprintf(p0, sizeof p0, "%s/plain.json", dir);
    ck_assert_int_eq(gq_io_dump_json(split_doc(), p0, &err), GQ_OK);
    size_t n0 = 0, n1 = 0;
    char *t0 = gqt_slurp_must(p0, &n0);
    ck_assert(n0 > 10000);
    const int mins[] = {1, 200, 1000000};
    for (int i = 0; i < 3; i++) {
        snprintf(p1, sizeof p1, "%s/split%d.json", dir, i);
        ck_assert_int_eq(gq_io_dump_json_split(split_doc(), p1, mins[i], &err), GQ_OK);
        char *t1 = gqt_slurp_must(p1, &n1);
        ck_assert_uint_eq(n0, n1);
        ck_assert_msg(memcmp(t0, t1, n0) == 0, "split at %d differs from the plain dump", mins[i]);
        free(t1);
    }
    free(t0);
    rm_tree(dir);
}
END_TEST

/* results.json in two steps (the analyses formatted ahead, the document
** after) is the one-step document byte for byte, with values large enough
** to be split and small ones; one pre serves two writes alike. */
START_TEST(test_results_json_pre_same_bytes)
{
    char *dir = make_tmpdir(), p0[300], p1[300], p2[300];
    snprintf(p0, sizeof p0, "%s/one.json", dir);
    snprintf(p1, sizeof p1, "%s/two.json", dir);
    snprintf(p2, sizeof p2, "%s/again.json", dir);
    gq_results *r = gq_results_alloc();
    enum { NR = 400 };
    double *tab = malloc(2 * NR * sizeof *tab);
    for (int i = 0; i < NR; i++) {
        tab[2 * i] = i * 1e-3;
        tab[2 * i + 1] = sin(i * 0.1) / 3.0;
    }
    const char *cols[2] = { "t [s]", "x [m]" };
    double f[3] = { 0.0, 1.0 / 3.0, 7.25 };
    ck_assert_int_eq(gq_results_put(r, "sweep.history", "m", "history", NR, 2, tab, cols, NULL, NULL), GQ_OK);
    ck_assert_int_eq(gq_results_put(r, "modal.frequencies_hz", "Hz", "f", 3, 1, f, NULL, NULL, NULL), GQ_OK);
    gq_results_put_scalar(r, "ls.pi_1", "-", 1.0305, NULL);
    gq_results_put_vector(r, "ls.big", "-", NR, tab, NULL);
    gq_results_put_text(r, "ls.note", "a \"quoted\" note", NULL);
    gq_checks *k = sample_checks();
    gq_run_info *info = calloc(1, sizeof *info);
    snprintf(info->version, sizeof info->version, "0.1.0");
    info->total_time_s = 0.5;
    gq_error err;
    gq_error_clear(&err);
    ck_assert_int_eq(gq_io_write_results_json_req(p0, NULL, r, k, NULL, info, &err), GQ_OK);
    gq_json_pre *pre = NULL;
    ck_assert_int_eq(gq_io_results_json_pre(r, &pre, &err), GQ_OK);
    ck_assert_int_eq(gq_io_write_results_json_pre(p1, NULL, r, k, NULL, info, pre, &err), GQ_OK);
    ck_assert_int_eq(gq_io_write_results_json_pre(p2, NULL, r, k, NULL, info, pre, &err), GQ_OK);
    gq_io_results_json_pre_free(pre);
    gq_io_results_json_pre_free(NULL);
    size_t n0 = 0, n1 = 0, n2 = 0;
    char *t0 = gqt_slurp_must(p0, &n0), *t1 = gqt_slurp_must(p1, &n1), *t2 = gqt_slurp_must(p2, &n2);
    ck_assert(n0 > 10000);
    ck_assert_uint_eq(n0, n1);
    ck_assert_uint_eq(n0, n2);
    ck_assert_msg(memcmp(t0, t1, n0) == 0, "two-step results.json differs from the one-step one");
    ck_assert_msg(memcmp(t0, t2, n0) == 0, "a second write from the same pre differs");
    ck_assert_ptr_null(strstr(t1, "gq-split"));
    free(t0);
    free(t1);
    free(t2);
    free(info);
    free(tab);
    gq_checks_free(k);
    gq_results_free(r);
    rm_tree(dir);
}
END_TEST

Suite *suite_io(void)
{
    Suite *s = suite_create("io");
    TCase *tc = tcase_create("writers");
    tcase_add_test(tc, test_sha256_nist);
    tcase_add_test(tc, test_sha256_file_and_manifest);
    tcase_add_test(tc, test_manifest_memo);
    tcase_add_test(tc, test_csv);
    tcase_add_test(tc, test_csv_numbers_as_printf);
    tcase_add_test(tc, test_junit);
    tcase_add_test(tc, test_results_json_roundtrip);
    tcase_add_test(tc, test_dump_json_split_same_bytes);
    tcase_add_test(tc, test_results_json_pre_same_bytes);
    tcase_add_test(tc, test_read_write_text);
    suite_add_tcase(s, tc);
    return s;
}
