/*
** report.c -- the entry points of src/report, the only file that joins its
** stages: template (template.c, tables.c, diff_pdf.c, study_pdf.c) -> document (doc.c) ->
** layout (pdf.c). Dependencies run one way: report.c -> template.c ->
** {tables.c, diff_pdf.c} -> doc.c, and report.c -> pdf.c -> doc.c; nothing
** below calls back up. Each PDF is written to path.tmp and renamed into
** place when complete.
*/
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gq_diff.h"
#include "gq_study.h"
#include "report_doc.h"
#include "gq_core.h"

/* Render doc to path via path.tmp; the rename makes it appear whole or not at all. */
static int render_into_place(const gq_doc *doc, const char *path, const gq_report_ctx *x,
                             gq_report_times *tm, gq_pdf_pre *pre, gq_error *err)
{
    char tmp[2100];
    gq_sfmt(tmp, sizeof tmp, "%s.tmp", path);
    int rc = gq_pdf_render(doc, tmp, x, tm, pre, err);
    if (rc) { unlink(tmp); return rc; }
    if (rename(tmp, path) != 0) {
        unlink(tmp);
        return gq_error_set(err, GQ_EIO, path, 0, NULL, "cannot rename %s into place", tmp);
    }
    return GQ_OK;
}

/* ------------------------------------------------------------ public entry */

static gq_report_times g_last;

void gq_report_last_times(gq_report_times *t)
{
    if (t) *t = g_last;
}

int gq_report_write(const char *pdf_path, const char *template_dir, const gq_case *c,
                    const gq_model *m, const gq_results *r, const gq_checks *k,
                    const gq_run_info *info, const gq_figures *figs, gq_error *err)
{
    return gq_report_write_baseline(pdf_path, template_dir, c, m, r, k, info, figs, NULL, NULL, err);
}

int gq_report_write_baseline(const char *pdf_path, const char *template_dir, const gq_case *c,
                             const gq_model *m, const gq_results *r, const gq_checks *k,
                             const gq_run_info *info, const gq_figures *figs,
                             const struct gq_diff *diff, const struct gq_result_meta *base_meta,
                             gq_error *err)
{
    return gq_report_write_req(pdf_path, template_dir, c, m, r, k, NULL, info, figs, diff, base_meta, err);
}

int gq_report_write_req(const char *pdf_path, const char *template_dir, const gq_case *c,
                        const gq_model *m, const gq_results *r, const gq_checks *k,
                        const struct gq_req_results *rr, const gq_run_info *info,
                        const gq_figures *figs, const struct gq_diff *diff,
                        const struct gq_result_meta *base_meta, gq_error *err)
{
    return gq_report_write_pre(pdf_path, template_dir, c, m, r, k, rr, info, figs, diff, base_meta, NULL, err);
}

struct gq_report_pre {
    gq_pdf_pre *pdf;
};

gq_report_pre *gq_report_pre_alloc(void)
{
    gq_report_pre *p = calloc(1, sizeof *p);
    if (p && !(p->pdf = gq_pdf_pre_make())) {
        free(p);
        p = NULL;
    }
    return p;
}

void gq_report_pre_free(gq_report_pre *p)
{
    if (!p) return;
    gq_pdf_pre_free(p->pdf);
    free(p);
}

int gq_report_write_pre(const char *pdf_path, const char *template_dir, const gq_case *c,
                        const gq_model *m, const gq_results *r, const gq_checks *k,
                        const struct gq_req_results *rr, const gq_run_info *info,
                        const gq_figures *figs, const struct gq_diff *diff,
                        const struct gq_result_meta *base_meta, gq_report_pre *pre, gq_error *err)
{
    if (!pdf_path || !r) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_report_write: NULL argument");
    memset(&g_last, 0, sizeof g_last);
    double t0 = gq_wall_s();
    gq_report_ctx x = {c, m, r, k, info, figs, template_dir ? template_dir : "templates", diff, base_meta, rr};
    gq_doc *d = NULL;
    int rc = gq_template_build(&x, &d, err);
    g_last.template_s = gq_wall_s() - t0;
    if (rc) return rc;
    rc = render_into_place(d, pdf_path, &x, &g_last, pre ? pre->pdf : NULL, err);
    gq_doc_free(d);
    return rc;
}

int gq_report_diff_pdf(const char *path, const gq_diff *d, const gq_result_meta *base,
                       const gq_result_meta *next, gq_error *err)
{
    if (!path || !d) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_report_diff_pdf: NULL argument");
    gq_doc *doc = NULL;
    int rc = gq_doc_diff_build(d, base, next, &doc, err);
    gq_report_ctx x;
    memset(&x, 0, sizeof x);
    if (!rc) rc = render_into_place(doc, path, &x, NULL, NULL, err);
    gq_doc_free(doc);
    return rc;
}

int gq_report_study_pdf(const char *path, const gq_study_report *r, gq_error *err)
{
    if (!path || !r) return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_report_study_pdf: NULL argument");
    gq_doc *doc = NULL;
    int rc = gq_doc_study_build(r, &doc, err);
    gq_report_ctx x;
    memset(&x, 0, sizeof x);
    if (!rc) rc = render_into_place(doc, path, &x, NULL, NULL, err);
    gq_doc_free(doc);
    return rc;
}
