/* filecommit.c — write-then-rename of quamo/filecommit.h. */
#include "quamo/filecommit.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define S_TEMP_TRIES 100 /* unique names tried before giving up */

/* Creates a new temporary beside self->path: "path.tmp.<pid>.<n>", O_EXCL (never an existing
 * file, a stale one from a crash included) and O_NOFOLLOW (never through a planted link). */
static quamo_err s_create_temp(quamo_filecommit *self, unsigned mode)
{
    int e = 0;
    for (int n = 0; n < S_TEMP_TRIES; n++) {
        snprintf(self->write_path, sizeof self->write_path, "%s.tmp.%ld.%d", self->path,
                 (long)getpid(), n);
        self->fd = open(self->write_path, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC,
                        (mode_t)mode);
        if (self->fd >= 0) return QUAMO_OK;
        e = errno;
        if (e != EEXIST) break;
    }
    quamo_err err = quamo_fail(QUAMO_ERR_IO, "%s: cannot create: %s", self->write_path,
                               strerror(e));
    self->write_path[0] = '\0'; /* nothing of ours to remove */
    return err;
}

quamo_err quamo_filecommit_begin(quamo_filecommit *self, const char *path, unsigned mode)
{
    memset(self, 0, sizeof *self);
    self->fd = -1;
    if (!path || !path[0]) return quamo_fail(QUAMO_ERR_INVALID, "file commit: no path");
    size_t n = strlen(path);
    if (n + QUAMO_FILECOMMIT_SUFFIX_MAX >= sizeof self->write_path)
        return quamo_fail(QUAMO_ERR_INVALID, "%.64s...: path longer than %d bytes", path,
                          QUAMO_FILECOMMIT_PATH_MAX - QUAMO_FILECOMMIT_SUFFIX_MAX - 1);
    memcpy(self->path, path, n + 1);
    self->in_place = quamo_path_write_in_place(path); /* e.g. /dev/stdout: no rename */
    if (self->in_place) {
        memcpy(self->write_path, path, n + 1);
        return QUAMO_OK;
    }
    struct stat st;
    if (lstat(path, &st) == 0 && S_ISDIR(st.st_mode))
        return quamo_fail(QUAMO_ERR_IO, "%s: cannot create: is a folder", path);
    if (lstat(path, &st) == 0 && S_ISLNK(st.st_mode))
        return quamo_fail(QUAMO_ERR_INVALID, "%s: is a symbolic link; expected a regular file "
                                             "or a device (give the link's target)",
                          path);
    return s_create_temp(self, mode ? mode : 0666);
}

FILE *quamo_filecommit_open(quamo_filecommit *self, const char *path, const char *mode)
{
    if (quamo_filecommit_begin(self, path, 0666) != QUAMO_OK) return NULL;
    self->file = self->in_place ? fopen(self->write_path, mode) : fdopen(self->fd, mode);
    if (!self->file) {
        quamo_fail(QUAMO_ERR_IO, "%s: cannot create: %s", self->write_path, strerror(errno));
        quamo_filecommit_abort(self);
        return NULL;
    }
    self->fd = -1; /* the stream owns it */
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
    if (self->fd >= 0) { /* written by the caller through its own descriptor */
        if (fsync(self->fd) != 0 && ok) {
            ok = 0;
            e = errno;
        }
        close(self->fd);
        self->fd = -1;
    }
    if (ok && !self->in_place && rename(self->write_path, self->path) != 0) {
        ok = 0;
        e = errno;
    }
    if (ok) return QUAMO_OK;
    if (!self->in_place && self->write_path[0]) remove(self->write_path);
    return quamo_fail(QUAMO_ERR_IO, "%s: write failed: %s", self->path,
                      e ? strerror(e) : "stream error");
}

void quamo_filecommit_abort(quamo_filecommit *self)
{
    if (self->file) fclose(self->file);
    self->file = NULL;
    if (self->fd > 0) close(self->fd);
    self->fd = -1;
    if (!self->in_place && self->write_path[0]) remove(self->write_path);
    self->write_path[0] = '\0';
}
