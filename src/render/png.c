/*
** png.c -- the one PNG writer of the figures (plots and 3-D mode shapes),
** with libpng, from a cairo RGB24 image (32 bit per pixel, 0x00RRGGBB
** native-endian) to an 8-bit RGB, non-interlaced PNG.
**
** Why not cairo_surface_write_to_png: that uses libpng's defaults, zlib
** level 6 with the adaptive choice among all five row filters, which on our
** figures (large flat areas, thin lines) costs three times the CPU of level 2
** without row filters for the same total size (measured on the flagship's
** 54 figures: 1.25 s against 0.39 s, 4.10 MB against 4.12 MB). The pixels are
** the same; only the compressed bytes differ. The same IDAT stream goes into
** the report unchanged (src/report/pdf.c embeds it with the PNG predictor),
** so the PDF is not slower to decode for the cheaper filter choice.
**
** Deterministic: no time stamp, no text chunk, fixed settings.
*/
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <png.h>

#include "gq_render.h"

#define GQ_PNG_ZLIB_LEVEL 2

typedef struct png_ctx {
    FILE *f;
    int failed;
} png_ctx;

static void on_png_error(png_structp png, png_const_charp msg)
{
    (void)msg;
    png_ctx *x = png_get_error_ptr(png);
    if (x) x->failed = 1;
    png_longjmp(png, 1);
}

static void on_png_warning(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg;
}

int gq_png_write_rgb24(const unsigned char *data, int width, int height, int stride,
                       const char *path, gq_error *err)
{
    if (!data || width < 1 || height < 1 || stride < 4 * width || !path)
        return gq_error_set(err, GQ_EINTERNAL, NULL, 0, NULL, "gq_png_write_rgb24: bad arguments");
    png_ctx x = { NULL, 0 };
    unsigned char *row = malloc((size_t)width * 3);
    if (!row) return gq_error_set(err, GQ_ENOMEM, path, 0, NULL, "out of memory");
    x.f = fopen(path, "wb");
    if (!x.f) {
        int e = errno;
        free(row);
        return gq_error_set(err, GQ_EIO, path, 0, NULL, "cannot write PNG: %s", strerror(e));
    }
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &x, on_png_error, on_png_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    int ok = png && info;
    /* volatile: read after a longjmp out of libpng */
    unsigned char *volatile rowv = row;
    if (ok && setjmp(png_jmpbuf(png)) == 0) {
        png_init_io(png, x.f);
        png_set_compression_level(png, GQ_PNG_ZLIB_LEVEL);
        png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
        png_set_IHDR(png, info, (png_uint_32)width, (png_uint_32)height, 8, PNG_COLOR_TYPE_RGB,
                     PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_BASE, PNG_FILTER_TYPE_BASE);
        png_write_info(png, info);
        for (int y = 0; y < height; y++) {
            const uint32_t *src = (const uint32_t *)(const void *)(data + (size_t)y * stride);
            unsigned char *o = rowv;
            for (int i = 0; i < width; i++) {
                uint32_t p = src[i];
                o[3 * i] = (unsigned char)(p >> 16);
                o[3 * i + 1] = (unsigned char)(p >> 8);
                o[3 * i + 2] = (unsigned char)p;
            }
            png_write_row(png, rowv);
        }
        png_write_end(png, info);
    } else {
        ok = 0;
    }
    if (png) png_destroy_write_struct(&png, info ? &info : NULL);
    free(rowv);
    int bad = ferror(x.f);
    if (fclose(x.f) != 0) bad = 1;
    if (!ok || x.failed || bad) {
        remove(path);
        return gq_error_set(err, GQ_EIO, path, 0, NULL, "cannot write PNG (libpng or write error)");
    }
    return GQ_OK;
}
