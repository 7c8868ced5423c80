/* filecommit.c — write-then-rename of quamo/filecommit.h. */
#include "quamo/filecommit.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

quamo_err quamo_filecommit_begin(quamo_filecommit *self, const char *path)
{
    memset(self, 0, sizeof *self);
    if (!path || !path[0]) return quamo_fail(QUAMO_ERR_INVALID, "file commit: no path");
    size_t n = strlen(path);
    if (n + sizeof ".tmp" > sizeof self->write_path)
        return quamo_fail(QUAMO_ERR_INVALID, "%.64s...: path longer than %d bytes", path,
                          QUAMO_FILECOMMIT_PATH_MAX - 5);
    memcpy(self->path, path, n + 1);
    self->in_place = quamo_path_write_in_place(path); /* e.g. /dev/stdout: no rename */
    snprintf(self->write_path, sizeof self->write_path, self->in_place ? "%s" : "%s.tmp", path);
    return QUAMO_OK;
}

FILE *quamo_filecommit_open(quamo_filecommit *self, const char *path, const char *mode)
{
    if (quamo_filecommit_begin(self, path) != QUAMO_OK) return NULL;
    self->file = fopen(self->write_path, mode);
    if (!self->file)
        quamo_fail(QUAMO_ERR_IO, "%s: cannot create: %s", self->write_path, strerror(errno));
    return self->file;
}

quamo_err quamo_filecommit_finish(quamo_filecommit *self)
{
    int ok = 1, e = 0;
    if (self->file) {
        ok = !ferror(self->file) && fflush(self->file) == 0 &&
             (self->in_place || fsync(fileno(self->file)) == 0);
        if (!ok) e = errno;
        if (fclose(self->file) != 0 && ok) {
            ok = 0;
            e = errno;
        }
        self->file = NULL;
    }
    if (ok && !self->in_place && rename(self->write_path, self->path) != 0) {
        ok = 0;
        e = errno;
    }
    if (ok) return QUAMO_OK;
    if (!self->in_place) remove(self->write_path);
    return quamo_fail(QUAMO_ERR_IO, "%s: write failed: %s", self->path,
                      e ? strerror(e) : "stream error");
}

void quamo_filecommit_abort(quamo_filecommit *self)
{
    if (self->file) fclose(self->file);
    self->file = NULL;
    if (!self->in_place && self->write_path[0]) remove(self->write_path);
}
