/* quamo/filecommit.h — write a whole file or nothing (ground floor).
 *
 * A writer never leaves a half-written file at its final path: it writes "path.tmp", then
 * flushes, fsyncs and renames it over path, so a reader sees the old file or the new one.
 * A path that exists and is not a regular file (a device such as /dev/stdout, a FIFO, a
 * symlink: quamo_path_write_in_place) is written in place instead, never renamed over.
 *
 *     quamo_filecommit fc;
 *     FILE *f = quamo_filecommit_open(&fc, path, "w");
 *     if (!f) return quamo_last_error() ...;
 *     ... fprintf(f, ...) ...
 *     if (failed) quamo_filecommit_abort(&fc); else err = quamo_filecommit_finish(&fc);
 *
 * A writer that opens the file itself (e.g. the MCAP writer) calls quamo_filecommit_begin,
 * writes fc.write_path, closes it, then calls finish or abort.
 */
#ifndef QUAMO_FILECOMMIT_H
#define QUAMO_FILECOMMIT_H

#include <stdio.h>

#include "quamo/common.h"

#define QUAMO_FILECOMMIT_PATH_MAX 4096 /* bytes with the NUL, for path and write_path */

typedef struct {
    char path[QUAMO_FILECOMMIT_PATH_MAX];       /* the final path */
    char write_path[QUAMO_FILECOMMIT_PATH_MAX]; /* "path.tmp", or path itself when in_place */
    int in_place;                               /* path is a device/FIFO/link: no rename */
    FILE *file;                                 /* from quamo_filecommit_open, else NULL */
} quamo_filecommit;

/* Prepares self for writing path: fills path, write_path and in_place, opens nothing.
 * Returns QUAMO_OK, or QUAMO_ERR_INVALID when path is NULL, empty or too long. */
quamo_err quamo_filecommit_begin(quamo_filecommit *self, const char *path);

/* quamo_filecommit_begin, then fopen(write_path, mode) ("w" or "wb"). Returns the stream,
 * owned by self (do not fclose it: finish or abort does), or NULL with the error detail set
 * ("path.tmp: cannot create: <errno text>"); nothing is left to abort on NULL. */
FILE *quamo_filecommit_open(quamo_filecommit *self, const char *path, const char *mode);

/* Completes the write: for a stream from quamo_filecommit_open checks ferror, flushes, fsyncs
 * (unless in place) and closes it; then renames write_path over path (unless in place).
 * Returns QUAMO_OK, or QUAMO_ERR_IO ("path: write failed: <errno text>") after removing
 * write_path. Call once per begin/open. */
quamo_err quamo_filecommit_finish(quamo_filecommit *self);

/* Gives up: closes the stream if any and removes write_path (unless in place), so path keeps
 * its old content. Safe after a failed quamo_filecommit_open and on a zeroed self. */
void quamo_filecommit_abort(quamo_filecommit *self);

#endif
