/*
** report_doc.h -- the report as a list of blocks (internal to src/report):
** template.c reads templates/report.tmpl and fills it into a gq_doc;
** tables.c builds the data tables; pdf.c lays the blocks out with libharu.
**
** Text of headings, paragraphs, bullets and notes is UTF-8 with inline
** markup: **bold**, *italic*, `mono`; a backslash escapes the next character
** (values filled in from data are escaped). Table cells are plain text.
*/
#ifndef GQ_REPORT_DOC_H
#define GQ_REPORT_DOC_H

#include "gq_report.h"

enum {
    GQ_B_HEADING = 0,  /* level 1..3; level 1 starts a page and is a chapter */
    GQ_B_PARA,
    GQ_B_BULLET,       /* level: nesting 0..2 */
    GQ_B_NUMBERED,     /* number in .number */
    GQ_B_NOTE,         /* shaded remark box */
    GQ_B_TABLE,
    GQ_B_FIGURE,
    GQ_B_PAGEBREAK,
    GQ_B_TOC,
    GQ_B_TITLE_BEGIN,  /* blocks up to GQ_B_TITLE_END form the title page */
    GQ_B_TITLE_END,
    GQ_B_VERDICT,      /* a verdict box: text = "PASS" | "FAIL" | ..., aux = counts line; level 0: the
                       ** verification (checks), 1: the qualification (requirements: MET | NOT MET | NONE) */
    GQ_B_SIGNOFF,      /* text = comma list of roles */
    GQ_B_SPACER        /* vertical space, number = points */
};

/* Cell styles. */
enum { GQ_CS_NORMAL = 0, GQ_CS_PASS, GQ_CS_FAIL, GQ_CS_SKIP, GQ_CS_ERROR, GQ_CS_BOLD, GQ_CS_MONO,
       GQ_CS_DIM };
/* Column alignment. */
enum { GQ_AL_LEFT = 0, GQ_AL_RIGHT, GQ_AL_CENTRE };

typedef struct gq_doc_table {
    int nrow, ncol;        /* including header rows */
    int nhead;             /* header rows (repeated on every page) */
    char **cell;           /* nrow * ncol, row-major, UTF-8 plain text, never NULL */
    unsigned char *style;  /* nrow * ncol, GQ_CS_* */
    unsigned char *align;  /* ncol, GQ_AL_* */
    double *weight;        /* ncol: share of the spare width a wrapping column takes (0: natural) */
    char caption[512];     /* "" for none; numbered "Table N." */
    int small;             /* 1: 7 pt condensed, 0: 8 pt */
    int row_shade;         /* alternate row shading */
} gq_doc_table;

typedef struct gq_doc_block {
    int kind;
    int level;
    int number;
    char *text;            /* owned, may be NULL */
    char *aux;             /* owned, may be NULL */
    char anchor[64];
    gq_doc_table *tab;     /* owned, GQ_B_TABLE */
    const gq_figure *fig;  /* not owned, GQ_B_FIGURE */
    int src_line;          /* template line */
} gq_doc_block;

typedef struct gq_doc {
    int n, cap;
    gq_doc_block *b;
    char title[256];       /* document title for the PDF info and the page header */
    char case_name[128];
    char footer_left[256];
    char footer_right[128];
} gq_doc;

/* Everything the report is made of. */
struct gq_diff;
struct gq_result_meta;

typedef struct gq_report_ctx {
    const gq_case *c;
    const gq_model *m;
    const gq_results *r;
    const gq_checks *k;
    const gq_run_info *info;
    const gq_figures *figs;
    const char *template_dir;
    const struct gq_diff *baseline;            /* run --baseline: comparison, or NULL */
    const struct gq_result_meta *baseline_meta;
    const struct gq_req_results *req;          /* requirements (qualification), or NULL */
} gq_report_ctx;

/* Layers (one direction): report.c -> template.c -> {tables.c, diff_pdf.c}
** -> doc.c; report.c -> pdf.c -> doc.c. */

/* template.c */
int gq_template_build(const gq_report_ctx *x, gq_doc **out, gq_error *err);
/* Build from template text held in memory (path used in messages). */
int gq_template_build_text(const gq_report_ctx *x, const char *text, const char *path,
                           gq_doc **out, gq_error *err);
/* doc.c */
void gq_doc_free(gq_doc *d);
gq_doc_block *gq_doc_add(gq_doc *d, int kind, const char *text);
/* Escape inline markup characters of s into a new string (NULL on ENOMEM). */
char *gq_doc_escape(const char *s);

/* tables.c: each returns a new table or NULL (nothing to show or ENOMEM;
** *enomem says which). */
gq_doc_table *gq_doc_table_alloc(int nrow, int ncol, int nhead);
void gq_doc_table_free(gq_doc_table *t);
int gq_doc_table_set(gq_doc_table *t, int r, int c, const char *text, int style);
gq_doc_table *gq_table_checks(const gq_report_ctx *x, const char *analysis, int *enomem);
gq_doc_table *gq_table_frequencies(const gq_report_ctx *x, int *enomem);
gq_doc_table *gq_table_uncertainty(const gq_report_ctx *x, int *enomem);
gq_doc_table *gq_table_results(const gq_report_ctx *x, const char *analysis, int *enomem);
gq_doc_table *gq_table_value(const gq_report_ctx *x, const char *key, int *enomem);
gq_doc_table *gq_table_targets(const gq_report_ctx *x, int *enomem);
gq_doc_table *gq_table_calibration(const gq_report_ctx *x, int *enomem);
gq_doc_table *gq_table_analyses(const gq_report_ctx *x, int *enomem);
gq_doc_table *gq_table_provenance(const gq_report_ctx *x, int *enomem);
gq_doc_table *gq_table_inputs(const gq_report_ctx *x, int *enomem);
gq_doc_table *gq_table_times(const gq_report_ctx *x, int *enomem);
gq_doc_table *gq_table_figures(const gq_report_ctx *x, int *enomem);
/* requirements.c of report/: the compliance matrix (requirement, source,
** analysis, computed, limit, FoS, MoS, verdict, figure), NULL when none. */
gq_doc_table *gq_table_compliance(const gq_report_ctx *x, int *enomem);
gq_doc_table *gq_table_compliance_details(const gq_report_ctx *x, int *enomem);
/* Small matrices of an analysis worth a table (row/column names, not curves). */
int gq_table_value_is_small(const gq_value *v);

/* Formatting shared by tables and placeholders. */
void gq_fmt_number(double v, const char *unit, char *out, size_t n);
void gq_fmt_deviation(const gq_check *c, char *out, size_t n);
/* A check's reference ("pattern", "shape" where it has no number) and its
** computed value (MAC, angle, multiplicity outcome or number; with_reachable:
** the model class's reachable set beside it) as the check tables print them. */
void gq_fmt_check_reference(const gq_check *c, char *out, size_t n);
void gq_fmt_check_computed(const gq_check *c, int with_reachable, char *out, size_t n);
int gq_verdict_style(int verdict);

/* diff_pdf.c: the baseline comparison (gq_diff.h) as report
** blocks. gq_table_diff: the check items (checks = 1) or the value items
** (checks = 0) as a table, NULL when none (*enomem says whether that was
** ENOMEM). gq_doc_add_diff: the whole section (heading at level, provenance of
** both sets, threshold, CHANGED/UNCHANGED box, the two tables); base or next
** may be NULL ("this run"). For `gearqual run --baseline DIR`. */
struct gq_diff;
struct gq_result_meta;
gq_doc_table *gq_table_diff(const struct gq_diff *d, int checks, int *enomem);
int gq_doc_add_diff(gq_doc *doc, const struct gq_diff *d, const struct gq_result_meta *base,
                    const struct gq_result_meta *next, int level, gq_error *err);
/* The whole diff document (title, footers, the section at level 1) for
** OUT/diff.pdf; *out is the caller's (gq_doc_free). */
int gq_doc_diff_build(const struct gq_diff *d, const struct gq_result_meta *base,
                      const struct gq_result_meta *next, gq_doc **out, gq_error *err);

/* study_pdf.c: the study report (gq_study.h) as a document; *out is the
** caller's (gq_doc_free). */
struct gq_study_report;
int gq_doc_study_build(const struct gq_study_report *r, gq_doc **out, gq_error *err);
/* review_doc.c: the open findings (one section per open finding at level,
** then the failures no finding explains), the traceability matrix, and the
** sign-off page's disposition table (gq_review.h via gq_checks.review). */
int gq_doc_add_findings(gq_doc *d, const gq_checks *k, int level, gq_error *err);
gq_doc_table *gq_table_traceability(const gq_report_ctx *x, int *enomem);
gq_doc_table *gq_table_dispositions(const gq_report_ctx *x, int *enomem);

/* pdf.c. gq_pdf_pre_make: a libharu document with the fonts loaded (all
** that needs no document; any thread); its failure is kept and returned by
** the gq_pdf_render that takes it. gq_pdf_render lays out and saves d,
** with pre's document when pre is not NULL (taken: pre is left empty). */
typedef struct gq_pdf_pre gq_pdf_pre;
gq_pdf_pre *gq_pdf_pre_make(void);
void gq_pdf_pre_free(gq_pdf_pre *p);
int gq_pdf_render(const gq_doc *d, const char *path, const gq_report_ctx *x, gq_report_times *t,
                  gq_pdf_pre *pre, gq_error *err);

#endif
