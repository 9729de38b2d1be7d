/*
** io_internal.h -- helpers shared by the writers of src/io/ only.
*/
#ifndef GQ_IO_INTERNAL_H
#define GQ_IO_INTERNAL_H

#include <stddef.h>

#include <jansson.h>

#include "gq_core.h"

/* Length (1-4) of the valid UTF-8 sequence starting at s, or 0 when the bytes
** at s are not valid UTF-8 (bad lead byte, missing continuation, overlong
** form, surrogate, above U+10FFFF). *s must not be NUL. */
int gq_io_utf8_seq(const unsigned char *s);

/* Copy s into out (size n) with every invalid UTF-8 byte replaced by '?'.
** Returns out. */
char *gq_io_utf8_clean(const char *s, char *out, size_t n);

/* Write the JSON document root (the reference is consumed) to path through
** a temporary name and a rename: indented, reals with 17 digits, a final
** newline. GQ_EIO naming path when it cannot be written. */
int gq_io_dump_json(json_t *root, const char *path, gq_error *err);

/* The same bytes as gq_io_dump_json, the values of root.analyses.<analysis>
** with at least min_numbers numbers formatted on every thread (OpenMP) and
** spliced in. */
int gq_io_dump_json_split(json_t *root, const char *path, int min_numbers, gq_error *err);

#endif
