/*
** gq_report.h -- the PDF verification report (libharu), its structure and
** prose read from templates/ (see templates/README.md for the placeholders).
**
** Usage (the pipeline, after gq_render_figures):
**     if (gq_report_write("OUT/report.pdf", "templates", c, m, r, k, &info, &figs, &err)) ...
**
** The PDF is written to pdf_path + ".tmp" and renamed to pdf_path when
** complete; a failed call leaves an earlier report untouched. Fonts (DejaVu,
** fonts-dejavu-core) are embedded; headings are outline bookmarks; every page
** carries its number.
*/
#ifndef GQ_REPORT_H
#define GQ_REPORT_H

#include <stdio.h>

#include "gq_core.h"
#include "gq_case.h"
#include "gq_model.h"
#include "gq_results.h"
#include "gq_check.h"
#include "gq_run.h"
#include "gq_render.h"

/* Write the report. template_dir holds report.tmpl (and gaps.md, the
** fallback of the case's own gaps.md). m, k, info, figs may be NULL (their
** parts are then left out or say "not available"). Errors: GQ_EINPUT (a
** template error, naming template file, line and placeholder), GQ_EIO (a
** font, image or the PDF could not be read or written), GQ_ENOMEM. */
int gq_report_write(const char *pdf_path, const char *template_dir, const gq_case *c,
                    const gq_model *m, const gq_results *r, const gq_checks *k,
                    const gq_run_info *info, const gq_figures *figs, gq_error *err);

/* As gq_report_write, with the comparison against a baseline run (`gearqual
** run --baseline DIR`) placed where the template says {{baseline}}; diff and
** base_meta may be NULL (no comparison chapter). */
struct gq_diff;
struct gq_result_meta;
int gq_report_write_baseline(const char *pdf_path, const char *template_dir, const gq_case *c,
                             const gq_model *m, const gq_results *r, const gq_checks *k,
                             const gq_run_info *info, const gq_figures *figs,
                             const struct gq_diff *diff, const struct gq_result_meta *base_meta,
                             gq_error *err);

/* As gq_report_write_baseline, with the requirements: the compliance matrix
** where the template says {{compliance}}, the qualification verdict where it
** says {{qualification}}. rr may be NULL (no requirements). */
struct gq_req_results;
int gq_report_write_req(const char *pdf_path, const char *template_dir, const gq_case *c,
                        const gq_model *m, const gq_results *r, const gq_checks *k,
                        const struct gq_req_results *rr, const gq_run_info *info,
                        const gq_figures *figs, const struct gq_diff *diff,
                        const struct gq_result_meta *base_meta, gq_error *err);

/* The part of writing a report that needs nothing of the run (its PDF
** document with the fonts loaded: about a quarter of the report's time),
** made ahead on any thread, e.g. while the figures are drawn, and used by
** one gq_report_write_pre (then spent; a second write makes its own). NULL
** when out of memory; a failure to load the fonts is kept and returned by
** the write. gq_report_pre_free accepts NULL. gq_report_write_pre is
** gq_report_write_req with pre (NULL: as gq_report_write_req). */
typedef struct gq_report_pre gq_report_pre;
gq_report_pre *gq_report_pre_alloc(void);
void gq_report_pre_free(gq_report_pre *p);
int gq_report_write_pre(const char *pdf_path, const char *template_dir, const gq_case *c,
                        const gq_model *m, const gq_results *r, const gq_checks *k,
                        const struct gq_req_results *rr, const gq_run_info *info,
                        const gq_figures *figs, const struct gq_diff *diff,
                        const struct gq_result_meta *base_meta, gq_report_pre *pre, gq_error *err);

/* Timing of the last gq_report_write in this process (wall seconds):
** template reading and filling, layout and drawing, saving. */
typedef struct gq_report_times {
    double template_s, layout_s, save_s;
    int n_pages;
} gq_report_times;
void gq_report_last_times(gq_report_times *t);

/* Benchmark of figures and report on a synthetic flagship-sized case (36
** coordinates, 36 modes, every figure kind): prints the time per stage of
** rendering to out. Returns 0 or a gq_status. (src/cli/bench_report.c) */
int gq_bench_report(FILE *out);

#endif
