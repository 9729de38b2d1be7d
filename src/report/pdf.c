/*
** pdf.c -- lays out a gq_doc (report_doc.h) as an A4 PDF with libharu: a
** title page, a table of contents with links, chapters starting on new
** pages, numbered headings that are outline bookmarks, justified serif body
** text with inline bold, italic and mono, booktabs-style tables that flow
** over pages with their header repeated and verdict cells coloured,
** numbered figures and tables with captions, shaded notes, a sign-off
** block, and on every page a running header and "Page i of N".
**
** Fonts: DejaVu (fonts-dejavu-core and fonts-dejavu-extra), embedded as TrueType subsets with
** UTF-8 text (CID fonts with a ToUnicode map, so pdftotext reads the text
** back).
** The entry points that join template, document and layout are in report.c.
*/
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <hpdf.h>

#include "report_doc.h"
#include "gq_core.h"

#define FONT_DIR "/usr/share/fonts/truetype/dejavu/"

#define PW 595.28
#define PH 841.89
#define ML 66.0
#define MR 60.0
#define MT 62.0
#define MB 58.0
#define TW (PW - ML - MR)
#define TOP (PH - MT)
#define MAX_PAGES 4000
#define MAX_HEADINGS 600


enum { F_SERIF, F_SERIF_B, F_SERIF_I, F_SANS, F_SANS_B, F_COND, F_COND_B, F_MONO, F_N };
static const char *const FONT_FILE[F_N] = {
    "DejaVuSerif.ttf", "DejaVuSerif-Bold.ttf", "DejaVuSerif-Italic.ttf", "DejaVuSans.ttf",
    "DejaVuSans-Bold.ttf", "DejaVuSansCondensed.ttf", "DejaVuSansCondensed-Bold.ttf", "DejaVuSansMono.ttf"};

typedef struct heading {
    int level;
    char num[16];
    char text[200];
    int page;           /* index into pages */
    double y;
} heading;

typedef struct lay {
    HPDF_Doc pdf;
    HPDF_Font f[F_N];
    HPDF_Encoder enc;
    HPDF_Page page;
    HPDF_Page *pages;
    char (*chapter)[160];  /* running header per page */
    int npages;
    int title_pages;       /* pages without header/footer */
    double y;              /* top of the free space, pt from the bottom */
    int at_top;            /* nothing drawn on this page yet */
    HPDF_STATUS err_no, err_detail;
    char cur_chapter[160];
    int ch, sec;           /* heading numbers */
    int nfig, ntab;
    heading *h;
    int nh;
    HPDF_Outline ol_root[MAX_HEADINGS];
    HPDF_Outline ol_last1;
    const gq_doc *d;
    int toc_first, toc_n;  /* reserved TOC pages */
} lay;

/* The ToUnicode CMap of an embedded TrueType font. libharu 2.4 gives a Type0
** font with Identity-H encoding, as /ToUnicode, its encoder's own CID CMap
** (CMapType 1 with notdefrange and one cidrange <0000> <FFFF>): not a
** ToUnicode CMap, which holds only bfchar/bfrange mappings, at most 100 per
** block (PDF 32000-1:2008, 9.10.3), so poppler warns "Invalid 'begincidrange'
** operator in ToUnicode CMap" at every use of the font. Replace it by a
** CMapType 2 built from the encoder's code -> Unicode map (the identity for
** the UTF-8 encoder gearqual uses): one bfrange per run
** of consecutive codes of one high byte with consecutive Unicode values
** (surrogates and code 0 left out), in blocks of at most 100. Returns 0, or -1
** when libharu could not allocate. */
static int fix_tounicode(HPDF_Font font)
{
    HPDF_FontAttr attr = (HPDF_FontAttr)font->attr;
    if (!attr || !attr->encoder || attr->encoder->type != HPDF_ENCODER_TYPE_DOUBLE_BYTE) return 0;
    HPDF_CMapEncoderAttr ea = (HPDF_CMapEncoderAttr)attr->encoder->attr;
    int cmap_enc = attr->encoder->to_unicode_fn == HPDF_CMapEncoder_ToUnicode;
    HPDF_Dict cm = HPDF_DictStream_New(font->mmgr, attr->xref);
    if (!cm) return -1;
    enum { MAXR = 65536 };
    unsigned *lo = malloc(MAXR * sizeof *lo), *hi = malloc(MAXR * sizeof *hi), *dst = malloc(MAXR * sizeof *dst);
    if (!lo || !hi || !dst) { free(lo); free(hi); free(dst); return -1; }
    int n = 0;
    for (unsigned h = 0; h < 256; h++) {
        for (unsigned l = 0; l < 256; l++) {
            /* libharu's UTF-8 encoder writes UCS-2 codes (code = Unicode, as its
            ** CIDFontType2 set-up assumes); a CMap encoder has its own map */
            unsigned code = h << 8 | l, u = cmap_enc ? ea->unicode_map[h][l] : code;
            if (code == 0 || u == 0 || (u >= 0xD800 && u <= 0xDFFF)) continue;
            if (n > 0 && hi[n - 1] + 1 == code && (hi[n - 1] >> 8) == h && dst[n - 1] + (code - lo[n - 1]) == u &&
                (dst[n - 1] & 0xFF) + (code - lo[n - 1]) <= 0xFF) {
                hi[n - 1] = code; /* extends the run: the destination's last byte stays within 00-FF */
                continue;
            }
            lo[n] = hi[n] = code;
            dst[n++] = u;
        }
    }
    HPDF_Stream st = cm->stream;
    HPDF_STATUS ok = HPDF_Stream_WriteStr(st,
        "/CIDInit /ProcSet findresource begin\n12 dict begin\nbegincmap\n"
        "/CIDSystemInfo << /Registry (Adobe) /Ordering (UCS) /Supplement 0 >> def\n"
        "/CMapName /Adobe-Identity-UCS def\n/CMapType 2 def\n"
        "1 begincodespacerange\n<0000> <FFFF>\nendcodespacerange\n");
    for (int b = 0; b < n && ok == HPDF_OK; b += 100) {
        int m = n - b < 100 ? n - b : 100;
        char line[64];
        snprintf(line, sizeof line, "%d beginbfrange\n", m);
        ok = HPDF_Stream_WriteStr(st, line);
        for (int k = b; k < b + m && ok == HPDF_OK; k++) {
            snprintf(line, sizeof line, "<%04X> <%04X> <%04X>\n", lo[k], hi[k], dst[k]);
            ok = HPDF_Stream_WriteStr(st, line);
        }
        if (ok == HPDF_OK) ok = HPDF_Stream_WriteStr(st, "endbfrange\n");
    }
    if (ok == HPDF_OK)
        ok = HPDF_Stream_WriteStr(st, "endcmap\nCMapName currentdict /CMap defineresource pop\nend\nend\n");
    free(lo);
    free(hi);
    free(dst);
    if (ok != HPDF_OK) return -1;
    cm->filter = HPDF_STREAM_FILTER_FLATE_DECODE;
    attr->cmap_stream = cm; /* libharu sets the font's filter on it before writing */
    return HPDF_Dict_Add(font, "ToUnicode", cm) == HPDF_OK ? 0 : -1;
}

static void on_error(HPDF_STATUS e, HPDF_STATUS detail, void *user)
{
    lay *L = user;
    if (!L->err_no) { L->err_no = e; L->err_detail = detail; }
}

/* ------------------------------------------------------------ text runs */

enum { ST_REG = 0, ST_BOLD = 1, ST_ITAL = 2, ST_MONO = 3 };

typedef struct font_set { int reg, bold, ital, mono; double size; double mono_scale; } font_set;

static const font_set FS_BODY = {F_SERIF, F_SERIF_B, F_SERIF_I, F_MONO, 9.6, 0.9};
static const font_set FS_SANS = {F_SANS, F_SANS_B, F_SANS, F_MONO, 8.6, 0.92};

static HPDF_Font run_font(const lay *L, const font_set *fs, int st, double *size)
{
    *size = fs->size;
    switch (st) {
    case ST_BOLD: return L->f[fs->bold];
    case ST_ITAL: return L->f[fs->ital];
    case ST_MONO: *size = fs->size * fs->mono_scale; return L->f[fs->mono];
    default: return L->f[fs->reg];
    }
}

static double text_width(HPDF_Font f, double size, const char *s, size_t n)
{
    if (n == 0) return 0;
    HPDF_TextWidth tw = HPDF_Font_TextWidth(f, (const HPDF_BYTE *)s, (HPDF_UINT)n);
    return tw.width * size / 1000.0;
}

typedef struct seg { int st; char *s; double w; } seg;
typedef struct word { int s0, ns; double w, space_w; int brk; } word;
typedef struct rich { seg *sg; int nsg, capsg; word *wd; int nwd, capwd; } rich;

static void rich_free(rich *r)
{
    for (int i = 0; i < r->nsg; i++) free(r->sg[i].s);
    free(r->sg);
    free(r->wd);
    memset(r, 0, sizeof *r);
}

static int add_seg(rich *r, int st, const char *s, size_t n, double w)
{
    if (r->nsg == r->capsg) {
        int nc = r->capsg ? 2 * r->capsg : 64;
        seg *ns = realloc(r->sg, (size_t)nc * sizeof *ns);
        if (!ns) return -1;
        r->sg = ns;
        r->capsg = nc;
    }
    char *c = malloc(n + 1);
    if (!c) return -1;
    memcpy(c, s, n);
    c[n] = 0;
    r->sg[r->nsg].st = st;
    r->sg[r->nsg].s = c;
    r->sg[r->nsg].w = w;
    r->nsg++;
    return 0;
}

static int add_word(rich *r, int s0, double space_w)
{
    if (r->nwd == r->capwd) {
        int nc = r->capwd ? 2 * r->capwd : 64;
        word *nw = realloc(r->wd, (size_t)nc * sizeof *nw);
        if (!nw) return -1;
        r->wd = nw;
        r->capwd = nc;
    }
    word *w = &r->wd[r->nwd++];
    w->s0 = s0;
    w->ns = 0;
    w->w = 0;
    w->space_w = space_w;
    w->brk = 0;
    return 0;
}

static size_t utf8_len(unsigned char c)
{
    return c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 1;
}

/* Split text into words of styled segments. markup: parse **, *, `, \.
** maxw: words wider than this are cut into pieces (0: no limit). */
static int rich_build(const lay *L, const font_set *fs, const char *text, int markup, int base_st,
                      double maxw, rich *r)
{
    memset(r, 0, sizeof *r);
    int st = base_st, bold = base_st == ST_BOLD, ital = base_st == ST_ITAL, mono = 0;
    char buf[2048];
    size_t bn = 0;
    int in_word = 0;
    double sp_w = 0;
    const char *p = text ? text : "";
#define CUR_ST (mono ? ST_MONO : bold ? ST_BOLD : ital ? ST_ITAL : ST_REG)
#define FLUSH_SEG() do { if (bn) { double sz; HPDF_Font f = run_font(L, fs, st, &sz); \
        double w = text_width(f, sz, buf, bn); if (add_seg(r, st, buf, bn, w)) return -1; \
        r->wd[r->nwd - 1].ns++; r->wd[r->nwd - 1].w += w; bn = 0; } } while (0)
    while (*p) {
        if (markup && *p == '\\' && p[1]) {
            if (!in_word) { if (add_word(r, r->nsg, sp_w)) return -1; in_word = 1; }
            p++;
            size_t k = utf8_len((unsigned char)*p);
            if (bn + k < sizeof buf) { memcpy(buf + bn, p, k); bn += k; }
            p += k;
            continue;
        }
        if (markup && (*p == '*' || *p == '`')) {
            if (in_word) FLUSH_SEG();
            if (*p == '`') { mono = !mono; p++; }
            else if (p[1] == '*') { bold = !bold; p += 2; }
            else { ital = !ital; p++; }
            st = CUR_ST;
            continue;
        }
        if (*p == ' ' || *p == '\t' || *p == '\n') {
            if (in_word) { FLUSH_SEG(); in_word = 0; }
            double sz;
            HPDF_Font f = run_font(L, fs, st, &sz);
            sp_w = text_width(f, sz, " ", 1);
            p++;
            continue;
        }
        if (!in_word) {
            double sz;
            HPDF_Font f = run_font(L, fs, st, &sz);
            if (r->nwd == 0) sp_w = text_width(f, sz, " ", 1);
            if (add_word(r, r->nsg, sp_w)) return -1;
            in_word = 1;
        }
        size_t k = utf8_len((unsigned char)*p);
        if (bn + k + 1 >= sizeof buf) FLUSH_SEG();
        /* cut over-long words */
        if (maxw > 0 && bn > 0) {
            double sz;
            HPDF_Font f = run_font(L, fs, st, &sz);
            memcpy(buf + bn, p, k);   /* measured with the next character */
            double wnow = r->wd[r->nwd - 1].w + text_width(f, sz, buf, bn + k);
            if (wnow > maxw) {
                FLUSH_SEG();
                if (add_word(r, r->nsg, 0)) return -1;
                r->wd[r->nwd - 1].brk = 1;   /* glued to the previous piece: no space */
            }
        }
        memcpy(buf + bn, p, k);
        bn += k;
        p += k;
    }
    if (in_word) FLUSH_SEG();
#undef FLUSH_SEG
#undef CUR_ST
    return 0;
}

static void set_rgb(HPDF_Page pg, double r, double g, double b)
{
    HPDF_Page_SetRGBFill(pg, (HPDF_REAL)r, (HPDF_REAL)g, (HPDF_REAL)b);
}

static void draw_text(lay *L, HPDF_Font f, double size, double x, double y, const char *s)
{
    HPDF_Page_BeginText(L->page);
    HPDF_Page_SetFontAndSize(L->page, f, (HPDF_REAL)size);
    HPDF_Page_TextOut(L->page, (HPDF_REAL)x, (HPDF_REAL)y, s);
    HPDF_Page_EndText(L->page);
}

/* Break words [0, nwd) into lines of width w; line starts in starts[]. */
static int break_lines(const rich *r, double w, int *starts, int max)
{
    int n = 0, i = 0;
    while (i < r->nwd && n < max) {
        starts[n++] = i;
        double x = r->wd[i].w;
        int j = i + 1;
        while (j < r->nwd) {
            double gap = r->wd[j].brk ? 0 : r->wd[j].space_w;
            if (x + gap + r->wd[j].w > w) break;
            x += gap + r->wd[j].w;
            j++;
        }
        i = j;
    }
    return n;
}

/* Draw line [a, b) of words at (x, y); justify to width w when just. */
static void draw_line(lay *L, const font_set *fs, const rich *r, int a, int b, double x, double y,
                      double w, int just, int align)
{
    double nat = 0;
    int gaps = 0;
    for (int i = a; i < b; i++) {
        nat += r->wd[i].w;
        if (i > a && !r->wd[i].brk) { nat += r->wd[i].space_w; gaps++; }
    }
    double extra = just && gaps ? (w - nat) / gaps : 0;
    if (extra > 6) extra = 0;
    double cx = x;
    if (align == GQ_AL_RIGHT) cx = x + w - nat;
    else if (align == GQ_AL_CENTRE) cx = x + 0.5 * (w - nat);
    for (int i = a; i < b; i++) {
        if (i > a && !r->wd[i].brk) cx += r->wd[i].space_w + extra;
        for (int s = r->wd[i].s0; s < r->wd[i].s0 + r->wd[i].ns; s++) {
            double sz;
            HPDF_Font f = run_font(L, fs, r->sg[s].st, &sz);
            draw_text(L, f, sz, cx, y, r->sg[s].s);
            cx += r->sg[s].w;
        }
    }
}

/* ------------------------------------------------------------ pages */

static void new_page(lay *L)
{
    if (L->npages >= MAX_PAGES) return;
    HPDF_Page pg = HPDF_AddPage(L->pdf);
    if (!pg) {
        /* libharu is in an error state (recorded in err_no): keep drawing on
        ** the last page so the error surfaces when the document is saved */
        if (!L->err_no) L->err_no = 0xFFFF;
        L->y = TOP;
        L->at_top = 1;
        return;
    }
    L->page = pg;
    HPDF_Page_SetWidth(L->page, (HPDF_REAL)PW);
    HPDF_Page_SetHeight(L->page, (HPDF_REAL)PH);
    L->pages[L->npages] = L->page;
    gq_sfmt(L->chapter[L->npages], sizeof L->chapter[0], "%s", L->cur_chapter);
    L->npages++;
    L->y = TOP;
    L->at_top = 1;
}

static void need(lay *L, double h)
{
    if (L->y - h < MB && !L->at_top) new_page(L);
}

/* Height of a paragraph of width w. */
static double para_height(const rich *r, double w, double lead)
{
    int starts[4096];
    int n = break_lines(r, w, starts, 4096);
    return n * lead;
}

/* Lay out a paragraph (splitting over pages); returns the line count. */
static int flow_para(lay *L, const font_set *fs, const char *text, int markup, double x, double w,
                     double lead, int just, int align, double r_, double g_, double b_)
{
    rich r;
    if (rich_build(L, fs, text, markup, ST_REG, w, &r)) { rich_free(&r); return 0; }
    int starts[4096];
    int n = break_lines(&r, w, starts, 4096);
    for (int i = 0; i < n; i++) {
        need(L, lead);
        set_rgb(L->page, r_, g_, b_);
        double base = L->y - fs->size * 0.95;
        int e = i + 1 < n ? starts[i + 1] : r.nwd;
        draw_line(L, fs, &r, starts[i], e, x, base, w, just && i + 1 < n, align);
        L->y -= lead;
        L->at_top = 0;
    }
    rich_free(&r);
    return n;
}

/* ------------------------------------------------------------ headings */

static void heading_block(lay *L, const gq_doc_block *b, int title_page)
{
    int lv = b->level < 1 ? 1 : b->level > 3 ? 3 : b->level;
    char num[16] = "";
    if (title_page) {
        font_set fs = FS_SANS;
        fs.reg = fs.bold = F_SANS_B;
        fs.size = lv == 1 ? 25.0 : lv == 2 ? 15.0 : 12.0;
        L->y -= lv == 1 ? 6 : 4;
        flow_para(L, &fs, b->text, 1, ML, TW, fs.size * 1.3, 0, GQ_AL_CENTRE,
                  0.08, 0.16, 0.32);
        L->y -= lv == 1 ? 10 : 8;
        return;
    }
    int appendix = b->text && strncmp(b->text, "Appendix", 8) == 0;
    if (lv == 1) {
        if (!L->at_top) new_page(L);
        if (!appendix) { L->ch++; gq_sfmt(num, sizeof num, "%d", L->ch); }
        L->sec = 0;
        gq_sfmt(L->cur_chapter, sizeof L->cur_chapter, "%s%s%s", num, num[0] ? "  " : "", b->text ? b->text : "");
        gq_sfmt(L->chapter[L->npages - 1], sizeof L->chapter[0], "%s", L->cur_chapter);
    } else if (lv == 2) {
        need(L, 70);
        L->y -= L->at_top ? 0 : 10;
        if (L->ch > 0 && !appendix) { L->sec++; gq_sfmt(num, sizeof num, "%d.%d", L->ch, L->sec); }
    } else {
        need(L, 50);
        L->y -= L->at_top ? 0 : 6;
    }
    font_set fs = FS_SANS;
    fs.reg = F_SANS_B;
    fs.bold = F_SANS_B;
    fs.size = lv == 1 ? 16.5 : lv == 2 ? 11.8 : 10.0;
    double top_y = L->y;
    char txt[400];
    gq_sfmt(txt, sizeof txt, "%s%s%s", num, num[0] ? "\u2002" : "", b->text ? b->text : "");
    flow_para(L, &fs, txt, 1, ML, TW, fs.size * 1.28, 0, GQ_AL_LEFT, 0.09, 0.18, 0.36);
    if (lv == 1) {
        HPDF_Page_SetRGBStroke(L->page, 0.09f, 0.18f, 0.36f);
        HPDF_Page_SetLineWidth(L->page, 0.8f);
        HPDF_Page_MoveTo(L->page, (HPDF_REAL)ML, (HPDF_REAL)(L->y - 2));
        HPDF_Page_LineTo(L->page, (HPDF_REAL)(ML + TW), (HPDF_REAL)(L->y - 2));
        HPDF_Page_Stroke(L->page);
        L->y -= 14;
    } else L->y -= lv == 2 ? 4 : 2;
    /* outline and TOC entry */
    if (L->nh < MAX_HEADINGS && lv <= 2) {
        heading *h = &L->h[L->nh];
        h->level = lv;
        gq_sfmt(h->num, sizeof h->num, "%s", num);
        gq_sfmt(h->text, sizeof h->text, "%s", b->text ? b->text : "");
        /* strip markup from the outline text */
        char *w = h->text;
        for (char *r = h->text; *r; r++) {
            if (*r == '\\' && r[1]) { *w++ = *++r; continue; }
            if (*r == '*' || *r == '`') continue;
            *w++ = *r;
        }
        *w = 0;
        h->page = L->npages - 1;
        h->y = top_y;
        char ot[240];
        gq_sfmt(ot, sizeof ot, "%s%s%s", num, num[0] ? " " : "", h->text);
        HPDF_Outline parent = lv == 1 || !L->ol_last1 ? NULL : L->ol_last1;
        HPDF_Outline ol = HPDF_CreateOutline(L->pdf, parent, ot, L->enc);
        if (ol) {
            HPDF_Destination dst = HPDF_Page_CreateDestination(L->page);
            HPDF_Destination_SetXYZ(dst, 0, (HPDF_REAL)(top_y + 4), 1);
            HPDF_Outline_SetDestination(ol, dst);
            HPDF_Outline_SetOpened(ol, HPDF_FALSE);
            if (lv == 1) L->ol_last1 = ol;
        }
        L->nh++;
    }
    L->at_top = 0;
}

/* ------------------------------------------------------------ tables */

typedef struct cellfmt { HPDF_Font f; double size; double rgb[3]; double fill[3]; int has_fill; } cellfmt;

static void cell_format(const lay *L, const gq_doc_table *t, int r, int c, cellfmt *cf)
{
    int st = t->style[r * t->ncol + c];
    double base = t->small ? 7.2 : 8.2;
    cf->size = base;
    cf->f = L->f[F_COND];
    cf->rgb[0] = cf->rgb[1] = cf->rgb[2] = 0.08;
    cf->has_fill = 0;
    if (r < t->nhead || st == GQ_CS_BOLD) cf->f = L->f[F_COND_B];
    if (st == GQ_CS_MONO) { cf->f = L->f[F_MONO]; cf->size = base * 0.9; }
    if (st == GQ_CS_DIM) cf->rgb[0] = cf->rgb[1] = cf->rgb[2] = 0.33;
    static const double fills[5][3] = {{0, 0, 0}, {0.84, 0.94, 0.87}, {0.99, 0.85, 0.82}, {0.92, 0.92, 0.92}, {1.0, 0.90, 0.76}};
    static const double inks[5][3] = {{0, 0, 0}, {0.0, 0.40, 0.18}, {0.68, 0.08, 0.04}, {0.35, 0.35, 0.35}, {0.60, 0.28, 0.0}};
    if (st >= GQ_CS_PASS && st <= GQ_CS_ERROR) {
        cf->f = L->f[F_COND_B];
        cf->has_fill = 1;
        for (int k = 0; k < 3; k++) { cf->fill[k] = fills[st][k]; cf->rgb[k] = inks[st][k]; }
    }
}

static int cell_lines(const lay *L, const gq_doc_table *t, int r, int c, double w, rich *rr, int *starts, int max)
{
    cellfmt cf;
    cell_format(L, t, r, c, &cf);
    font_set fs = {0, 0, 0, 0, cf.size, 1.0};
    /* all styles of a cell use its one font: pass it through a tiny set */
    lay *LL = (lay *)L;
    HPDF_Font keep = LL->f[F_COND];
    LL->f[F_COND] = cf.f;
    fs.reg = fs.bold = fs.ital = fs.mono = F_COND;
    int rc = rich_build(L, &fs, t->cell[r * t->ncol + c], 0, ST_REG, w, rr);
    int n = rc ? 0 : break_lines(rr, w, starts, max);
    LL->f[F_COND] = keep;
    if (n == 0) n = 1;
    return n;
}

static void table_widths(const lay *L, const gq_doc_table *t, double *wcol, double W)
{
    double pad = 6.0;
    double *nat = calloc((size_t)t->ncol, sizeof *nat), *mn = calloc((size_t)t->ncol, sizeof *mn);
    if (!nat || !mn) { for (int c = 0; c < t->ncol; c++) wcol[c] = W / t->ncol; free(nat); free(mn); return; }
    for (int c = 0; c < t->ncol; c++) {
        nat[c] = mn[c] = pad + 8;
        for (int r = 0; r < t->nrow; r++) {
            cellfmt cf;
            cell_format(L, t, r, c, &cf);
            const char *s = t->cell[r * t->ncol + c];
            double w = text_width(cf.f, cf.size, s, strlen(s)) + pad + 1.0;
            if (w > nat[c]) nat[c] = w;
            /* longest word */
            for (const char *p = s; *p;) {
                const char *e = p;
                while (*e && *e != ' ') e++;
                double ww = text_width(cf.f, cf.size, p, (size_t)(e - p)) + pad + 1.0;
                if (r < t->nhead) ww = ww < 60 ? ww : 60;  /* header words may wrap */
                if (ww > mn[c]) mn[c] = ww;
                p = *e ? e + 1 : e;
            }
        }
        if (mn[c] > 0.34 * W) mn[c] = 0.34 * W;
        if (mn[c] > nat[c]) mn[c] = nat[c];
    }
    double snat = 0, smin = 0, swt = 0;
    for (int c = 0; c < t->ncol; c++) { snat += nat[c]; smin += mn[c]; swt += t->weight[c]; }
    if (snat <= W) {
        for (int c = 0; c < t->ncol; c++) wcol[c] = nat[c];
        double spare = W - snat;
        if (swt > 0 && (snat > 0.6 * W || t->ncol > 3))
            for (int c = 0; c < t->ncol; c++) wcol[c] += spare * t->weight[c] / swt;
    } else if (smin <= W) {
        double R = W - smin, sd = snat - smin;
        for (int c = 0; c < t->ncol; c++) wcol[c] = mn[c] + (sd > 0 ? R * (nat[c] - mn[c]) / sd : 0);
    } else {
        for (int c = 0; c < t->ncol; c++) wcol[c] = mn[c] * W / smin;
    }
    free(nat);
    free(mn);
}

/* Height of row r. */
static double row_height(const lay *L, const gq_doc_table *t, int r, const double *wcol, double lh)
{
    int maxl = 1;
    for (int c = 0; c < t->ncol; c++) {
        rich rr;
        int starts[256];
        int n = cell_lines(L, t, r, c, wcol[c] - 6.0, &rr, starts, 256);
        rich_free(&rr);
        if (n > maxl) maxl = n;
    }
    return maxl * lh + 4.0;
}

static void draw_row(lay *L, const gq_doc_table *t, int r, const double *wcol, double x0, double h,
                     double lh, int shade)
{
    double y_top = L->y, x = x0, W = 0;
    for (int c = 0; c < t->ncol; c++) W += wcol[c];
    if (r < t->nhead) {
        set_rgb(L->page, 0.89, 0.91, 0.95);
        HPDF_Page_Rectangle(L->page, (HPDF_REAL)x0, (HPDF_REAL)(y_top - h), (HPDF_REAL)W, (HPDF_REAL)h);
        HPDF_Page_Fill(L->page);
    } else if (shade) {
        set_rgb(L->page, 0.965, 0.968, 0.975);
        HPDF_Page_Rectangle(L->page, (HPDF_REAL)x0, (HPDF_REAL)(y_top - h), (HPDF_REAL)W, (HPDF_REAL)h);
        HPDF_Page_Fill(L->page);
    }
    for (int c = 0; c < t->ncol; c++) {
        cellfmt cf;
        cell_format(L, t, r, c, &cf);
        if (cf.has_fill) {
            set_rgb(L->page, cf.fill[0], cf.fill[1], cf.fill[2]);
            HPDF_Page_Rectangle(L->page, (HPDF_REAL)(x + 1), (HPDF_REAL)(y_top - h + 1), (HPDF_REAL)(wcol[c] - 2),
                                (HPDF_REAL)(h - 2));
            HPDF_Page_Fill(L->page);
        }
        rich rr;
        int starts[256];
        int n = cell_lines(L, t, r, c, wcol[c] - 6.0, &rr, starts, 256);
        lay *LL = L;
        HPDF_Font keep = LL->f[F_COND];
        LL->f[F_COND] = cf.f;
        font_set fs = {F_COND, F_COND, F_COND, F_COND, cf.size, 1.0};
        set_rgb(L->page, cf.rgb[0], cf.rgb[1], cf.rgb[2]);
        int al = r < t->nhead ? (t->align[c] == GQ_AL_RIGHT ? GQ_AL_RIGHT : t->align[c]) : t->align[c];
        for (int i = 0; i < n && rr.nwd; i++) {
            int e = i + 1 < n ? starts[i + 1] : rr.nwd;
            draw_line(L, &fs, &rr, starts[i], e, x + 3.0, y_top - 2.0 - cf.size * 0.92 - i * lh, wcol[c] - 6.0, 0, al);
        }
        LL->f[F_COND] = keep;
        rich_free(&rr);
        x += wcol[c];
    }
    L->y -= h;
}

static void rule(lay *L, double x0, double W, double y, double lw)
{
    HPDF_Page_SetRGBStroke(L->page, 0.25f, 0.27f, 0.32f);
    HPDF_Page_SetLineWidth(L->page, (HPDF_REAL)lw);
    HPDF_Page_MoveTo(L->page, (HPDF_REAL)x0, (HPDF_REAL)y);
    HPDF_Page_LineTo(L->page, (HPDF_REAL)(x0 + W), (HPDF_REAL)y);
    HPDF_Page_Stroke(L->page);
}

static void caption_line(lay *L, const char *label, const char *caption, double x, double w, int italic)
{
    size_t n = strlen(label) + (caption ? strlen(caption) : 0) + 16;
    char *esc = gq_doc_escape(caption ? caption : "");
    char *s = malloc(n + (esc ? strlen(esc) : 0));
    if (!s || !esc) { free(s); free(esc); return; }
    gq_sfmt(s, n + strlen(esc), "**%s** %s%s%s", label, italic ? "*" : "", esc, italic ? "*" : "");
    font_set fs = FS_SANS;
    fs.size = 8.2;
    flow_para(L, &fs, s, 1, x, w, 10.6, 0, GQ_AL_LEFT, 0.12, 0.12, 0.16);
    free(s);
    free(esc);
}

static void table_block(lay *L, const gq_doc_table *t, int title_page)
{
    double lh = (t->small ? 7.2 : 8.2) * 1.22;
    double *wcol = calloc((size_t)t->ncol, sizeof *wcol);
    double *rh = calloc((size_t)t->nrow, sizeof *rh);
    if (!wcol || !rh) { free(wcol); free(rh); return; }
    table_widths(L, t, wcol, TW);
    double W = 0;
    for (int c = 0; c < t->ncol; c++) W += wcol[c];
    double x0 = title_page ? ML + 0.5 * (TW - W) : ML;
    for (int r = 0; r < t->nrow; r++) rh[r] = row_height(L, t, r, wcol, lh);
    double head_h = 0;
    for (int r = 0; r < t->nhead; r++) head_h += rh[r];
    int num = 0;
    char label[32] = "";
    if (t->caption[0]) {
        num = ++L->ntab;
        gq_sfmt(label, sizeof label, "Table %d.", num);
        double first = t->nrow > t->nhead ? rh[t->nhead] : 0;
        need(L, 26 + head_h + first + (t->nrow > t->nhead + 1 ? rh[t->nhead + 1] : 0));
        L->y -= L->at_top ? 0 : 4;
        caption_line(L, label, t->caption, x0, W > 200 ? W : TW, 0);
        L->y -= 2;
    } else {
        need(L, head_h + (t->nrow > t->nhead ? rh[t->nhead] : 0) + 8);
        L->y -= L->at_top ? 0 : 3;
    }
    L->at_top = 0;
    rule(L, x0, W, L->y, 0.9);
    for (int r = 0; r < t->nhead; r++) draw_row(L, t, r, wcol, x0, rh[r], lh, 0);
    if (t->nhead) rule(L, x0, W, L->y, 0.5);
    for (int r = t->nhead; r < t->nrow; r++) {
        if (L->y - rh[r] < MB) {
            rule(L, x0, W, L->y, 0.9);
            new_page(L);
            L->at_top = 0;
            if (num) {
                char cont[64];
                gq_sfmt(cont, sizeof cont, "Table %d (continued)", num);
                font_set fs = FS_SANS;
                fs.size = 7.6;
                fs.reg = F_SANS;
                flow_para(L, &fs, cont, 0, x0, W, 10, 0, GQ_AL_LEFT, 0.35, 0.35, 0.4);
            }
            rule(L, x0, W, L->y, 0.9);
            for (int h = 0; h < t->nhead; h++) draw_row(L, t, h, wcol, x0, rh[h], lh, 0);
            if (t->nhead) rule(L, x0, W, L->y, 0.5);
        }
        draw_row(L, t, r, wcol, x0, rh[r], lh, t->row_shade && ((r - t->nhead) % 2 == 1));
    }
    rule(L, x0, W, L->y, 0.9);
    L->y -= 9;
    free(wcol);
    free(rh);
}

/* ------------------------------------------------------------ figures */

/* PNG figures go into the PDF without being decoded: an 8-bit RGB or grey,
** non-interlaced PNG without palette or transparency is a zlib stream of
** rows, each preceded by its PNG filter byte -- exactly what a FlateDecode
** image stream with /DecodeParms << /Predictor 15 >> holds (PDF 32000-1:2008,
** 7.4.4.4, table 8). So the IDAT chunks are copied as they are, where
** HPDF_LoadPngImageFromFile would inflate them, undo the filters and deflate
** the pixels again (on the flagship that was most of the report's time).
** Any other PNG is left to libharu. */
static HPDF_STATUS write_png_decode_parms(HPDF_Dict img, HPDF_Stream out)
{
    HPDF_Number w = HPDF_Dict_GetItem(img, "Width", HPDF_OCLASS_NUMBER);
    HPDF_Number bpc = HPDF_Dict_GetItem(img, "BitsPerComponent", HPDF_OCLASS_NUMBER);
    HPDF_Name cs = HPDF_Dict_GetItem(img, "ColorSpace", HPDF_OCLASS_NAME);
    if (!w || !bpc || !cs) return HPDF_INVALID_OBJECT;
    char buf[160];
    gq_sfmt(buf, sizeof buf, "/Filter /FlateDecode\012/DecodeParms << /Predictor 15 /Colors %d "
            "/BitsPerComponent %d /Columns %d >>\012", strcmp(cs->value, "DeviceGray") == 0 ? 1 : 3,
            (int)bpc->value, (int)w->value);
    return HPDF_Stream_WriteStr(out, buf);
}

static unsigned be32(const unsigned char *p)
{
    return (unsigned)p[0] << 24 | (unsigned)p[1] << 16 | (unsigned)p[2] << 8 | p[3];
}

/* The image of a PNG file by passing its IDAT stream through; NULL when the
** file is not of the kind described above (the caller falls back). */
static HPDF_Image png_passthrough(lay *L, const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    unsigned char *buf = NULL, *idat = NULL;
    HPDF_Image img = NULL;
    long n = -1;
    if (fseek(f, 0, SEEK_END) == 0) n = ftell(f);
    if (n < 8 + 25 || n > (1L << 30) || fseek(f, 0, SEEK_SET) != 0) goto out;
    if (!(buf = malloc((size_t)n)) || fread(buf, 1, (size_t)n, f) != (size_t)n) goto out;
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a};
    if (memcmp(buf, sig, 8) != 0) goto out;
    size_t pos = 8, ni = 0;
    unsigned w = 0, h = 0, colors = 0;
    int seen_ihdr = 0, seen_end = 0;
    if (!(idat = malloc((size_t)n))) goto out;
    while (pos + 12 <= (size_t)n && !seen_end) {
        unsigned len = be32(buf + pos);
        const unsigned char *type = buf + pos + 4, *d = buf + pos + 8;
        if (len > (size_t)n - pos - 12) goto out;                 /* truncated */
        if (!seen_ihdr) {
            /* IHDR first: width, height, depth 8, colour type 2 (RGB) or 0
            ** (grey), deflate, filter method 0, no interlace */
            if (memcmp(type, "IHDR", 4) != 0 || len != 13) goto out;
            w = be32(d);
            h = be32(d + 4);
            if (w < 1 || h < 1 || w > 100000 || h > 100000 || d[8] != 8 || (d[9] != 2 && d[9] != 0) ||
                d[10] != 0 || d[11] != 0 || d[12] != 0)
                goto out;
            colors = d[9] == 2 ? 3 : 1;
            seen_ihdr = 1;
        } else if (memcmp(type, "IDAT", 4) == 0) {
            memcpy(idat + ni, d, len);
            ni += len;
        } else if (memcmp(type, "IEND", 4) == 0) {
            seen_end = 1;
        } else if (memcmp(type, "tRNS", 4) == 0 || memcmp(type, "PLTE", 4) == 0 || !(type[0] & 0x20)) {
            goto out;   /* transparency, a palette or an unknown critical chunk */
        }
        pos += 12 + (size_t)len;
    }
    if (!seen_ihdr || !seen_end || ni == 0) goto out;
    HPDF_Dict im = HPDF_DictStream_New(L->pdf->mmgr, L->pdf->xref);
    if (!im) goto out;
    im->header.obj_class |= HPDF_OSUBCLASS_XOBJECT;
    im->filter = HPDF_STREAM_FILTER_NONE;        /* the stream is already deflated ... */
    im->write_fn = write_png_decode_parms;       /* ... as the dictionary says */
    if (HPDF_Dict_AddName(im, "Type", "XObject") != HPDF_OK ||
        HPDF_Dict_AddName(im, "Subtype", "Image") != HPDF_OK ||
        HPDF_Dict_AddNumber(im, "Width", (HPDF_INT32)w) != HPDF_OK ||
        HPDF_Dict_AddNumber(im, "Height", (HPDF_INT32)h) != HPDF_OK ||
        HPDF_Dict_AddName(im, "ColorSpace", colors == 3 ? "DeviceRGB" : "DeviceGray") != HPDF_OK ||
        HPDF_Dict_AddNumber(im, "BitsPerComponent", 8) != HPDF_OK ||
        HPDF_Stream_Write(im->stream, idat, (HPDF_UINT)ni) != HPDF_OK)
        goto out;   /* the dictionary belongs to the document now: freed with it */
    img = im;
out:
    free(idat);
    free(buf);
    fclose(f);
    return img;
}

static int figure_block(lay *L, const gq_figure *f, gq_error *err)
{
    HPDF_Image img = png_passthrough(L, f->png_path);
    if (!img && !L->err_no) img = HPDF_LoadPngImageFromFile(L->pdf, f->png_path);
    if (!img) {
        L->err_no = 0;
        return gq_error_set(err, GQ_EIO, f->png_path, 0, NULL, "cannot embed figure (libharu error)");
    }
    double iw = HPDF_Image_GetWidth(img), ih = HPDF_Image_GetHeight(img);
    double w = iw * 0.6 < TW ? iw * 0.6 : TW, h = w * ih / iw;   /* at most 120 px per inch */
    double hmax = 0.60 * (TOP - MB);
    if (h > hmax) { h = hmax; w = h * iw / ih; }
    /* caption height */
    int num = ++L->nfig;
    char label[32];
    gq_sfmt(label, sizeof label, "Figure %d.", num);
    char *esc = gq_doc_escape(f->caption);
    rich r;
    font_set fs = FS_SANS;
    fs.size = 8.2;
    char *cap = NULL;
    double caph = 12;
    if (esc) {
        size_t n = strlen(esc) + 48;
        cap = malloc(n);
        if (cap) {
            gq_sfmt(cap, n, "**%s** %s", label, esc);
            if (!rich_build(L, &fs, cap, 1, ST_REG, TW, &r)) caph = para_height(&r, TW, 10.6);
            rich_free(&r);
        }
    }
    need(L, h + caph + 14);
    L->y -= L->at_top ? 0 : 6;
    double x = ML + 0.5 * (TW - w);
    HPDF_Page_DrawImage(L->page, img, (HPDF_REAL)x, (HPDF_REAL)(L->y - h), (HPDF_REAL)w, (HPDF_REAL)h);
    L->y -= h + 5;
    L->at_top = 0;
    if (cap) flow_para(L, &fs, cap, 1, ML, TW, 10.6, 0, GQ_AL_LEFT, 0.12, 0.12, 0.16);
    free(cap);
    free(esc);
    L->y -= 10;
    return GQ_OK;
}

/* ------------------------------------------------------------ other blocks */

static void note_block(lay *L, const char *text)
{
    font_set fs = FS_SANS;
    fs.size = 8.6;
    rich r;
    double w = TW - 18;
    if (rich_build(L, &fs, text, 1, ST_REG, w, &r)) { rich_free(&r); return; }
    double h = para_height(&r, w, 11.6) + 10;
    rich_free(&r);
    need(L, h > 120 ? 60 : h + 4);
    L->y -= L->at_top ? 0 : 3;
    if (L->y - h >= MB) {
        set_rgb(L->page, 0.945, 0.955, 0.975);
        HPDF_Page_Rectangle(L->page, (HPDF_REAL)ML, (HPDF_REAL)(L->y - h), (HPDF_REAL)TW, (HPDF_REAL)h);
        HPDF_Page_Fill(L->page);
        set_rgb(L->page, 0.30, 0.42, 0.66);
        HPDF_Page_Rectangle(L->page, (HPDF_REAL)ML, (HPDF_REAL)(L->y - h), 2.6f, (HPDF_REAL)h);
        HPDF_Page_Fill(L->page);
    }
    L->y -= 5;
    flow_para(L, &fs, text, 1, ML + 11, w, 11.6, 0, GQ_AL_LEFT, 0.10, 0.14, 0.24);
    L->y -= 12;
    L->at_top = 0;
}

static void verdict_block(lay *L, const char *verdict, const char *counts, int qualification)
{
    double w = 250, h = 62, x = ML + 0.5 * (TW - w);
    need(L, h + 30);
    L->y -= 8;
    int pass = verdict && (!strcmp(verdict, "PASS") || (qualification && !strcmp(verdict, "MET")));
    int fail = verdict && (!strcmp(verdict, "FAIL") || (qualification && !strcmp(verdict, "NOT MET")));
    if (pass) set_rgb(L->page, 0.0, 0.50, 0.30);
    else if (fail) set_rgb(L->page, 0.72, 0.12, 0.08);
    else set_rgb(L->page, 0.45, 0.45, 0.48);
    HPDF_Page_Rectangle(L->page, (HPDF_REAL)x, (HPDF_REAL)(L->y - h), (HPDF_REAL)w, (HPDF_REAL)h);
    HPDF_Page_Fill(L->page);
    set_rgb(L->page, 1, 1, 1);
    char big[64];
    gq_sfmt(big, sizeof big, "%s", verdict ? verdict : "");
    double tw = text_width(L->f[F_SANS_B], 30, big, strlen(big));
    draw_text(L, L->f[F_SANS], 8, x + 10, L->y - 13,
              qualification ? "QUALIFICATION VERDICT (REQUIREMENTS)" : "VERIFICATION VERDICT (REFERENCE CHECKS)");
    draw_text(L, L->f[F_SANS_B], 30, x + 0.5 * (w - tw), L->y - h + 14, big);
    L->y -= h + 6;
    font_set fs = FS_SANS;
    fs.size = 9.5;
    flow_para(L, &fs, counts ? counts : "", 0, ML, TW, 13, 0, GQ_AL_CENTRE, 0.15, 0.15, 0.2);
    L->y -= 6;
    L->at_top = 0;
}

static void signoff_block(lay *L, const char *roles)
{
    char list[8][64];
    int n = 0;
    for (const char *p = roles; p && *p && n < 8;) {
        const char *e = strchr(p, ',');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        while (len && *p == ' ') { p++; len--; }
        gq_sfmt(list[n++], 64, "%.*s", (int)len, p);
        p = e ? e + 1 : NULL;
    }
    double rh = 34, hh = 16, W = TW;
    double cw[4] = {0.22 * W, 0.30 * W, 0.30 * W, 0.18 * W};
    static const char *const H[4] = {"", "Name", "Signature", "Date"};
    need(L, hh + n * rh + 10);
    L->y -= 6;
    double y = L->y, x;
    HPDF_Page_SetRGBStroke(L->page, 0.3f, 0.3f, 0.35f);
    HPDF_Page_SetLineWidth(L->page, 0.6f);
    set_rgb(L->page, 0.89, 0.91, 0.95);
    HPDF_Page_Rectangle(L->page, (HPDF_REAL)ML, (HPDF_REAL)(y - hh), (HPDF_REAL)W, (HPDF_REAL)hh);
    HPDF_Page_Fill(L->page);
    set_rgb(L->page, 0.1, 0.1, 0.15);
    x = ML;
    for (int c = 0; c < 4; c++) { draw_text(L, L->f[F_COND_B], 8.2, x + 4, y - 11, H[c]); x += cw[c]; }
    for (int r = 0; r < n; r++) {
        double yr = y - hh - r * rh;
        draw_text(L, L->f[F_COND_B], 8.6, ML + 4, yr - 14, list[r]);
    }
    /* grid */
    double ytot = hh + n * rh;
    HPDF_Page_Rectangle(L->page, (HPDF_REAL)ML, (HPDF_REAL)(y - ytot), (HPDF_REAL)W, (HPDF_REAL)ytot);
    HPDF_Page_Stroke(L->page);
    for (int r = 0; r <= n; r++) {
        double yr = y - hh - r * rh;
        HPDF_Page_MoveTo(L->page, (HPDF_REAL)ML, (HPDF_REAL)yr);
        HPDF_Page_LineTo(L->page, (HPDF_REAL)(ML + W), (HPDF_REAL)yr);
    }
    x = ML;
    for (int c = 0; c < 3; c++) {
        x += cw[c];
        HPDF_Page_MoveTo(L->page, (HPDF_REAL)x, (HPDF_REAL)y);
        HPDF_Page_LineTo(L->page, (HPDF_REAL)x, (HPDF_REAL)(y - ytot));
    }
    HPDF_Page_Stroke(L->page);
    L->y = y - ytot - 10;
    L->at_top = 0;
}

static void bullet_block(lay *L, const gq_doc_block *b)
{
    double ind = 15.0 + 14.0 * (b->level > 0 ? b->level : 0);
    font_set fs = FS_BODY;
    rich r;
    if (rich_build(L, &fs, b->text, 1, ST_REG, TW - ind, &r)) { rich_free(&r); return; }
    double lead = 13.0;
    need(L, lead);
    rich_free(&r);
    set_rgb(L->page, 0.09, 0.18, 0.36);
    char mark[16];
    if (b->kind == GQ_B_NUMBERED) gq_sfmt(mark, sizeof mark, "%d.", b->number);
    else gq_sfmt(mark, sizeof mark, "%s", b->level ? "\u2013" : "\u2022");
    double mw = text_width(L->f[F_SERIF], fs.size, mark, strlen(mark));
    draw_text(L, L->f[F_SERIF], fs.size, ML + ind - 5 - mw, L->y - fs.size * 0.95, mark);
    flow_para(L, &fs, b->text, 1, ML + ind, TW - ind, lead, 1, GQ_AL_LEFT, 0.06, 0.06, 0.08);
    L->y -= 2.5;
}

/* ------------------------------------------------------------ header, footer, TOC */

static void page_furniture(lay *L, const gq_doc *d)
{
    for (int i = 0; i < L->npages; i++) {
        HPDF_Page pg = L->pages[i];
        L->page = pg;
        char buf[200];
        if (i >= L->title_pages) {
            HPDF_Page_SetRGBStroke(pg, 0.55f, 0.58f, 0.65f);
            HPDF_Page_SetLineWidth(pg, 0.4f);
            HPDF_Page_MoveTo(pg, (HPDF_REAL)ML, (HPDF_REAL)(PH - MT + 14));
            HPDF_Page_LineTo(pg, (HPDF_REAL)(ML + TW), (HPDF_REAL)(PH - MT + 14));
            HPDF_Page_Stroke(pg);
            set_rgb(pg, 0.35, 0.37, 0.43);
            gq_sfmt(buf, sizeof buf, "gearqual verification report \u00b7 %s", d->case_name);
            draw_text(L, L->f[F_SANS], 7.4, ML, PH - MT + 18, buf);
            const char *ch = L->chapter[i];
            double w = text_width(L->f[F_SANS], 7.4, ch, strlen(ch));
            draw_text(L, L->f[F_SANS], 7.4, ML + TW - w, PH - MT + 18, ch);
        }
        HPDF_Page_SetRGBStroke(pg, 0.55f, 0.58f, 0.65f);
        HPDF_Page_SetLineWidth(pg, 0.4f);
        HPDF_Page_MoveTo(pg, (HPDF_REAL)ML, (HPDF_REAL)(MB - 16));
        HPDF_Page_LineTo(pg, (HPDF_REAL)(ML + TW), (HPDF_REAL)(MB - 16));
        HPDF_Page_Stroke(pg);
        set_rgb(pg, 0.35, 0.37, 0.43);
        gq_sfmt(buf, sizeof buf, "Page %d of %d", i + 1, L->npages);
        double w = text_width(L->f[F_SANS], 7.6, buf, strlen(buf));
        draw_text(L, L->f[F_SANS_B], 7.6, ML + 0.5 * (TW - w), MB - 27, buf);
        draw_text(L, L->f[F_SANS], 7.2, ML, MB - 27, d->footer_left);
        w = text_width(L->f[F_SANS], 7.2, d->footer_right, strlen(d->footer_right));
        draw_text(L, L->f[F_SANS], 7.2, ML + TW - w, MB - 27, d->footer_right);
    }
}

static int toc_entries(const gq_doc *d)
{
    int n = 0, title = 0;
    for (int i = 0; i < d->n; i++) {
        if (d->b[i].kind == GQ_B_TITLE_BEGIN) title = 1;
        if (d->b[i].kind == GQ_B_TITLE_END) title = 0;
        if (!title && d->b[i].kind == GQ_B_HEADING && d->b[i].level <= 2) n++;
    }
    return n;
}

#define TOC_LEAD 14.5
#define TOC_PER_PAGE ((int)((TOP - MB - 60) / TOC_LEAD))

/* Cut line (in place) at a word boundary so that it and a trailing "..." fit
** in maxw at font f, size sz; a line that fits is left as it is. */
static void fit_line(HPDF_Font f, double sz, char *line, double maxw)
{
    size_t n = strlen(line);
    if (text_width(f, sz, line, n) <= maxw) return;
    double ew = text_width(f, sz, "...", 3);
    while (n > 0) {
        while (n > 0 && line[n - 1] != ' ') n--;   /* back to the previous space */
        while (n > 0 && line[n - 1] == ' ') n--;
        if (n == 0 || text_width(f, sz, line, n) + ew <= maxw) break;
    }
    memcpy(line + n, "...", 4);
}

static void draw_toc(lay *L)
{
    if (L->toc_n <= 0) return;
    int e = 0;
    for (int pg = 0; pg < L->toc_n; pg++) {
        L->page = L->pages[L->toc_first + pg];
        double y = TOP;
        if (pg == 0) {
            set_rgb(L->page, 0.09, 0.18, 0.36);
            draw_text(L, L->f[F_SANS_B], 16.5, ML, y - 16, "Contents");
            HPDF_Page_SetRGBStroke(L->page, 0.09f, 0.18f, 0.36f);
            HPDF_Page_SetLineWidth(L->page, 0.8f);
            HPDF_Page_MoveTo(L->page, (HPDF_REAL)ML, (HPDF_REAL)(y - 24));
            HPDF_Page_LineTo(L->page, (HPDF_REAL)(ML + TW), (HPDF_REAL)(y - 24));
            HPDF_Page_Stroke(L->page);
            y -= 44;
        }
        for (int k = 0; k < TOC_PER_PAGE && e < L->nh; k++, e++) {
            const heading *h = &L->h[e];
            int l1 = h->level == 1;
            double x = ML + (l1 ? 0 : 22);
            HPDF_Font f = l1 ? L->f[F_SANS_B] : L->f[F_SERIF];
            double sz = l1 ? 9.6 : 9.3;
            if (l1 && k > 0) y -= 4;
            set_rgb(L->page, 0.08, 0.1, 0.16);
            char line[260], pno[16];
            gq_sfmt(line, sizeof line, "%s%s%s", h->num, h->num[0] ? "  " : "", h->text);
            gq_sfmt(pno, sizeof pno, "%d", h->page + 1);
            double pw = text_width(f, sz, pno, strlen(pno));
            fit_line(f, sz, line, ML + TW - pw - 12 - x);   /* a long title must not run over its page number */
            draw_text(L, f, sz, x, y - sz, line);
            draw_text(L, f, sz, ML + TW - pw, y - sz, pno);
            /* dotted leader */
            double lw = text_width(f, sz, line, strlen(line));
            set_rgb(L->page, 0.6, 0.6, 0.65);
            for (double dx = x + lw + 6; dx < ML + TW - pw - 6; dx += 4.0)
                draw_text(L, L->f[F_SERIF], 8, dx, y - sz, ".");
            /* link */
            HPDF_Rect rc = {(HPDF_REAL)x, (HPDF_REAL)(y - sz - 3), (HPDF_REAL)(ML + TW), (HPDF_REAL)(y + 2)};
            HPDF_Destination dst = HPDF_Page_CreateDestination(L->pages[h->page]);
            HPDF_Destination_SetXYZ(dst, 0, (HPDF_REAL)(h->y + 4), 1);
            HPDF_Annotation an = HPDF_Page_CreateLinkAnnot(L->page, rc, dst);
            if (an) HPDF_LinkAnnot_SetBorderStyle(an, 0, 0, 0);
            y -= TOC_LEAD;
        }
    }
}

/* ------------------------------------------------------------ driver */


static void lay_free(lay *L)
{
    if (!L) return;
    if (L->pdf) HPDF_Free(L->pdf);
    free(L->pages);
    free(L->chapter);
    free(L->h);
    free(L);
}

/* A layout state with its libharu document and the fonts loaded: all of a
** report's work that needs no document, so it can be done ahead. */
static int lay_open(lay **out, gq_error *err)
{
    *out = NULL;
    lay *L = calloc(1, sizeof *L);
    if (!L) return gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory");
    L->pages = calloc(MAX_PAGES, sizeof *L->pages);
    L->chapter = calloc(MAX_PAGES, sizeof *L->chapter);
    L->h = calloc(MAX_HEADINGS, sizeof *L->h);
    int rc = GQ_OK;
    if (!L->pages || !L->chapter || !L->h) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "out of memory"); goto out; }
    L->pdf = HPDF_New(on_error, L);
    if (!L->pdf) { rc = gq_error_set(err, GQ_ENOMEM, NULL, 0, NULL, "libharu: cannot create a document"); goto out; }
    HPDF_UseUTFEncodings(L->pdf);
    HPDF_SetCompressionMode(L->pdf, HPDF_COMP_ALL);
    L->enc = HPDF_GetEncoder(L->pdf, "UTF-8");
    for (int i = 0; i < F_N; i++) {
        char fp[512];
        gq_sfmt(fp, sizeof fp, "%s%s", FONT_DIR, FONT_FILE[i]);
        if (access(fp, R_OK) != 0) { rc = gq_error_set(err, GQ_EIO, fp, 0, NULL, "font missing (Debian packages fonts-dejavu-core, fonts-dejavu-extra)"); goto out; }
        const char *name = HPDF_LoadTTFontFromFile(L->pdf, fp, HPDF_TRUE);
        L->f[i] = name ? HPDF_GetFont(L->pdf, name, "UTF-8") : NULL;
        if (!L->f[i]) { rc = gq_error_set(err, GQ_EIO, fp, 0, NULL, "libharu cannot load the font (error 0x%04X)", (unsigned)L->err_no); goto out; }
        if (fix_tounicode(L->f[i]) != 0) { rc = gq_error_set(err, GQ_ENOMEM, fp, 0, NULL, "libharu: cannot write the font's ToUnicode CMap"); goto out; }
    }
out:
    if (rc) lay_free(L);
    else *out = L;
    return rc;
}

struct gq_pdf_pre {
    lay *L;          /* NULL once taken by gq_pdf_render */
    int rc;
    gq_error err;
};

gq_pdf_pre *gq_pdf_pre_make(void)
{
    gq_pdf_pre *p = calloc(1, sizeof *p);
    if (p) p->rc = lay_open(&p->L, &p->err);
    return p;
}

void gq_pdf_pre_free(gq_pdf_pre *p)
{
    if (!p) return;
    lay_free(p->L);
    free(p);
}

int gq_pdf_render(const gq_doc *d, const char *path, const gq_report_ctx *x, gq_report_times *tm,
                  gq_pdf_pre *pre, gq_error *err)
{
    (void)x;
    double t0 = gq_wall_s();
    lay *L = NULL;
    int rc = GQ_OK;
    if (pre && pre->rc) {             /* made ahead and failed: its error, as if made here */
        if (err) *err = pre->err;
        return pre->rc;
    }
    if (pre && pre->L) {
        L = pre->L;
        pre->L = NULL;
    } else if ((rc = lay_open(&L, err))) {
        return rc;
    }
    L->d = d;
    HPDF_SetInfoAttr(L->pdf, HPDF_INFO_CREATOR, "gearqual " GQ_VERSION);
    HPDF_SetInfoAttr(L->pdf, HPDF_INFO_PRODUCER, "libharu " HPDF_VERSION_TEXT);
    HPDF_SetInfoAttr(L->pdf, HPDF_INFO_AUTHOR, "gearqual");
    {
        /* document title: ASCII only (the info dictionary is not UTF-8 here) */
        char t[256];
        size_t k = 0;
        for (const char *p = d->title; *p && k + 1 < sizeof t; p++)
            if ((unsigned char)*p < 0x80) t[k++] = *p;
        t[k] = 0;
        HPDF_SetInfoAttr(L->pdf, HPDF_INFO_TITLE, t);
        HPDF_SetPageMode(L->pdf, HPDF_PAGE_MODE_USE_OUTLINE);
    }

    new_page(L);
    int in_title = 0;
    for (int i = 0; i < d->n && !rc; i++) {
        const gq_doc_block *b = &d->b[i];
        switch (b->kind) {
        case GQ_B_TITLE_BEGIN:
            in_title = 1;
            L->y = TOP - 90;
            break;
        case GQ_B_TITLE_END:
            in_title = 0;
            L->title_pages = L->npages;
            new_page(L);
            break;
        case GQ_B_TOC: {
            int n = toc_entries(d);
            int np = (n + 3 + TOC_PER_PAGE - 1) / TOC_PER_PAGE;
            if (np < 1) np = 1;
            if (!L->at_top) new_page(L);
            L->toc_first = L->npages - 1;
            L->toc_n = np;
            gq_sfmt(L->chapter[L->npages - 1], sizeof L->chapter[0], "Contents");
            for (int q = 1; q < np; q++) { new_page(L); gq_sfmt(L->chapter[L->npages - 1], sizeof L->chapter[0], "Contents"); }
            new_page(L);
            break;
        }
        case GQ_B_HEADING: heading_block(L, b, in_title); break;
        case GQ_B_PARA: {
            font_set fs = FS_BODY;
            if (in_title) { fs = FS_SANS; fs.size = 10.5; }
            need(L, 2 * 13.2);
            flow_para(L, &fs, b->text, 1, ML, TW, in_title ? 15.0 : 13.2, !in_title,
                      in_title ? GQ_AL_CENTRE : GQ_AL_LEFT, 0.06, 0.06, 0.08);
            L->y -= in_title ? 4 : 5.5;
            break;
        }
        case GQ_B_BULLET: case GQ_B_NUMBERED: bullet_block(L, b); break;
        case GQ_B_NOTE: note_block(L, b->text); break;
        case GQ_B_TABLE: if (b->tab) table_block(L, b->tab, in_title); break;
        case GQ_B_FIGURE: if (b->fig) rc = figure_block(L, b->fig, err); break;
        case GQ_B_PAGEBREAK: if (!L->at_top) new_page(L); break;
        case GQ_B_VERDICT: verdict_block(L, b->text, b->aux, b->level == 1); break;
        case GQ_B_SIGNOFF: signoff_block(L, b->text); break;
        case GQ_B_SPACER: L->y -= b->number > 0 ? b->number : 10; break;
        default: break;
        }
        if (L->npages >= MAX_PAGES) { rc = gq_error_set(err, GQ_EINTERNAL, path, 0, NULL, "report longer than %d pages", MAX_PAGES); break; }
    }
    /* an empty last page (after a title page or a page break) is dropped by
    ** not drawing anything on it: libharu cannot remove pages, so avoid it */
    if (!rc) {
        draw_toc(L);
        page_furniture(L, d);
    }
    double t1 = gq_wall_s();
    if (!rc && L->err_no)
        rc = gq_error_set(err, GQ_EIO, path, 0, NULL, "libharu error 0x%04X (detail %u) while laying out",
                          (unsigned)L->err_no, (unsigned)L->err_detail);
    if (!rc && HPDF_SaveToFile(L->pdf, path) != HPDF_OK)
        rc = gq_error_set(err, GQ_EIO, path, 0, NULL, "cannot write the PDF (libharu error 0x%04X)", (unsigned)L->err_no);
    if (tm) {
        tm->layout_s = t1 - t0;
        tm->save_s = gq_wall_s() - t1;
        tm->n_pages = L->npages;
    }
    lay_free(L);
    return rc;
}
