/*
** fixtures.c -- the shared test fixtures of fixtures.h.
*/
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fixtures.h"

void gqt_stage_18_27_72(gq_stage_case *s)
{
    memset(s, 0, sizeof *s);
    double a = 20.0 * GQ_PI / 180.0, mod = 2e-3;
    s->n_planets = 3;
    for (int i = 0; i < 3; i++) {
        s->psi_rad[i] = 2.0 * GQ_PI * i / 3;
        s->k_sp_N_per_m[i] = 5e8;
        s->k_rp_N_per_m[i] = 6e8;
    }
    s->alpha_s_rad = s->alpha_r_rad = a;
    s->geom.present = 1;
    s->geom.module_m = mod;
    s->geom.alpha0_rad = a;
    s->geom.sun.z = 18;
    s->geom.planet.z = 27;
    s->geom.ring.z = 72;
    s->r_s_m = 18 * mod / 2 * cos(a);
    s->r_p_m = 27 * mod / 2 * cos(a);
    s->r_r_m = 72 * mod / 2 * cos(a);
    s->r_c_m = (18 + 27) * mod / 2;
    s->m_s_kg = 0.40; s->j_s_kg = 0.39;
    s->m_p_kg = 0.66; s->j_p_kg = 0.61;
    s->m_r_kg = 2.35; s->j_r_kg = 3.00;
    s->m_c_kg = 5.43; s->j_c_kg = 6.29;
    s->k_sx = s->k_sy = 1e8;
    s->k_rx = s->k_ry = s->k_cx = s->k_cy = 1e8;
    s->k_pr = s->k_pt = 1e8;
    s->k_ru = 1e9;
    s->k_cu = 1e9;
    s->k_su = 2e8;
    s->mesh_method = GQ_MESH_CONSTANT;
}

char *gqt_slurp(const char *path, long *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    long len = -1;
    if (fseek(f, 0, SEEK_END) == 0) len = ftell(f);
    char *b = len >= 0 && fseek(f, 0, SEEK_SET) == 0 ? malloc((size_t)len + 1) : NULL;
    if (b && fread(b, 1, (size_t)len, f) != (size_t)len) { free(b); b = NULL; }
    if (b) {
        b[len] = 0;
        if (n) *n = len;
    }
    fclose(f);
    return b;
}

char *gqt_slurp_must(const char *path, size_t *n)
{
    long len = 0;
    char *b = gqt_slurp(path, &len);
    ck_assert_msg(b != NULL, "cannot read %s", path);
    if (n) *n = (size_t)len;
    return b;
}

gq_ini *gqt_read_ini(const char *path)
{
    gq_ini *ini = NULL;
    gq_error err;
    gq_error_clear(&err);
    int rc = gq_ini_read(path, &ini, &err);
    ck_assert_msg(rc == GQ_OK, "%s: %s", path, err.msg);
    return ini;
}

void gqt_run_package(const char *case_dir, const char *out_dir, const char *only,
                     const char *command_line, gq_pipeline_summary *s)
{
    gq_pipeline_opts o = { 0 };
    o.case_dir = case_dir;
    o.out_dir = out_dir;
    o.template_dir = "templates";
    o.only = only;
    o.command_line = command_line;
    gq_error err;
    gq_error_clear(&err);
    char eb[1400];
    int rc = gq_pipeline_run(&o, s, &err);
    ck_assert_msg(rc == GQ_OK, "%s: %s", case_dir, gq_error_format(&err, eb, sizeof eb));
}
