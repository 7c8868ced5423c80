/* Error strings and the thread-local error detail. */
#include "quamo/common.h"
#include "quamo/version.h"
#include "quamo/process.h"

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <errno.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>


static _Thread_local char s_detail[512];

const char *quamo_strerror(quamo_err err)
{
    switch (err) {
    case QUAMO_OK: return "ok";
    case QUAMO_ERR_INVALID: return "invalid argument or value";
    case QUAMO_ERR_NOMEM: return "out of memory or size overflow";
    case QUAMO_ERR_IO: return "input/output error";
    case QUAMO_ERR_PARSE: return "malformed input";
    case QUAMO_ERR_TRUNCATED: return "input truncated";
    case QUAMO_ERR_CRC: return "checksum mismatch";
    case QUAMO_ERR_VERSION: return "unsupported version";
    case QUAMO_ERR_UNSUPPORTED: return "unsupported";
    case QUAMO_ERR_AGAIN: return "try again";
    case QUAMO_ERR_TOO_BIG: return "length exceeds limit";
    case QUAMO_ERR_NOT_FOUND: return "not found";
    }
    return "unknown error";
}

const char *quamo_last_error(void)
{
    return s_detail;
}

/* Formats into a temporary first: a caller may pass quamo_last_error() itself as an argument
 * ("%s:%d: %s", file, line, quamo_last_error()) to prefix the inner error with its context,
 * and vsnprintf into the buffer it reads from is undefined. */
quamo_err quamo_fail(quamo_err err, const char *fmt, ...)
{
    char tmp[sizeof s_detail];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    if (n < 0) tmp[0] = '\0';
    memcpy(s_detail, tmp, sizeof s_detail);
    return err;
}

void quamo_clear_error(void)
{
    s_detail[0] = '\0';
}

const char *quamo_version(void)
{
    return QUAMO_VERSION_STRING;
}

const char *quamo_default_data_dir(void)
{
    const char *env = getenv("QUAMO_DATA");
    if (env && env[0]) return env;
    /* PREFIX/share/quamo/data: in the build tree a link to ../shared/data beside the source */
    static _Thread_local char dir[4096];
    if (quamo_process_share_path("data", dir, sizeof dir) != QUAMO_OK)
        snprintf(dir, sizeof dir, "../shared/data");
    return dir;
}

int quamo_path_write_in_place(const char *path)
{
    struct stat st;
    if (!path || lstat(path, &st) != 0 || S_ISREG(st.st_mode) || S_ISDIR(st.st_mode)) return 0;
    if (!S_ISLNK(st.st_mode)) return 1; /* a device, FIFO or socket itself */
    /* a link: only to a device or FIFO, or one of /dev's (/dev/stdout to a redirected file) */
    return !strncmp(path, "/dev/", 5) || (stat(path, &st) == 0 && !S_ISREG(st.st_mode) &&
                                          !S_ISDIR(st.st_mode));
}

void quamo_report(quamo_line_fn fn, void *user, const char *fmt, ...)
{
    if (!fn) return;
    char line[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    fn(user, line);
}

/* What st is when it is not a regular file, for the message. */
static const char *s_kind(const struct stat *st)
{
    if (S_ISFIFO(st->st_mode)) return "a FIFO";
    if (S_ISDIR(st->st_mode)) return "a directory";
    if (S_ISCHR(st->st_mode)) return "a character device";
    if (S_ISBLK(st->st_mode)) return "a block device";
    if (S_ISSOCK(st->st_mode)) return "a socket";
    return "a special file";
}

static quamo_err s_not_regular(const char *path, const struct stat *st)
{
    return quamo_fail(QUAMO_ERR_INVALID, "%s: %s, not a regular file: expected a file", path,
                      s_kind(st));
}

quamo_err quamo_file_check_regular(const char *path)
{
    struct stat st;
    if (!path || !path[0]) return quamo_fail(QUAMO_ERR_INVALID, "no file name");
    if (stat(path, &st) != 0)
        return quamo_fail(errno == ENOENT ? QUAMO_ERR_NOT_FOUND : QUAMO_ERR_IO,
                          "%s: cannot open: %s", path, strerror(errno));
    return S_ISREG(st.st_mode) ? QUAMO_OK : s_not_regular(path, &st);
}

FILE *quamo_file_open_regular(const char *path)
{
    if (!path || !path[0]) {
        quamo_fail(QUAMO_ERR_INVALID, "no file name");
        return NULL;
    }
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        quamo_fail(errno == ENOENT ? QUAMO_ERR_NOT_FOUND : QUAMO_ERR_IO, "%s: cannot open: %s",
                   path, strerror(errno));
        return NULL;
    }
    struct stat st;
    if (fstat(fd, &st) != 0) {
        quamo_fail(QUAMO_ERR_IO, "%s: cannot stat: %s", path, strerror(errno));
        close(fd);
        return NULL;
    }
    if (!S_ISREG(st.st_mode)) {
        s_not_regular(path, &st);
        close(fd);
        return NULL;
    }
    int fl = fcntl(fd, F_GETFL);
    FILE *f = fl < 0 || fcntl(fd, F_SETFL, fl & ~O_NONBLOCK) != 0 ? NULL : fdopen(fd, "rb");
    if (!f) {
        quamo_fail(QUAMO_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
        close(fd);
    }
    return f;
}

quamo_err quamo_file_read_all(const char *path, size_t max_bytes, char **data, size_t *size)
{
    *data = NULL;
    *size = 0;
    FILE *f = quamo_file_open_regular(path);
    if (!f) {
        quamo_err why = quamo_file_check_regular(path);
        return why != QUAMO_OK ? why : QUAMO_ERR_IO; /* the detail names the path */
    }
    struct stat st;
    quamo_err err = QUAMO_OK;
    char *buf = NULL;
    size_t n = 0;
    if (fstat(fileno(f), &st) != 0 || st.st_size < 0)
        err = quamo_fail(QUAMO_ERR_IO, "%s: cannot stat: %s", path, strerror(errno));
    else if ((uintmax_t)st.st_size > max_bytes)
        err = quamo_fail(QUAMO_ERR_TOO_BIG, "%s: %jd bytes: expected at most %zu", path,
                         (intmax_t)st.st_size, max_bytes);
    else if (!(buf = malloc((size_t)st.st_size + 1)))
        err = quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory for %jd bytes", path,
                         (intmax_t)st.st_size);
    else {
        /* one byte more than fstat said: a file that grew meanwhile is refused, not cut */
        n = fread(buf, 1, (size_t)st.st_size + 1, f);
        if (ferror(f))
            err = quamo_fail(QUAMO_ERR_IO, "%s: read error: %s", path, strerror(errno));
        else if (n != (size_t)st.st_size)
            err = quamo_fail(QUAMO_ERR_IO, "%s: %s while being read", path,
                             n > (size_t)st.st_size ? "the file grew" : "the file shrank");
    }
    fclose(f);
    if (err != QUAMO_OK) {
        free(buf);
        return err;
    }
    buf[n] = '\0';
    *data = buf;
    *size = n;
    return QUAMO_OK;
}

quamo_err quamo_path_check_new_output(const char *in_path, const char *out_path)
{
    struct stat sa, sb;
    if (in_path && out_path && stat(in_path, &sa) == 0 && stat(out_path, &sb) == 0 &&
        sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino)
        return quamo_fail(QUAMO_ERR_INVALID, "%s: is the input file; expected a new file",
                          out_path);
    return QUAMO_OK;
}

char *quamo_text_one_line(char *dst, size_t cap, const char *src, size_t len)
{
    size_t k = 0;
    for (; k + 1 < cap && k < len; k++) {
        unsigned char ch = (unsigned char)src[k];
        dst[k] = ch < 0x20 || ch == 0x7F ? '?' : (char)ch;
    }
    if (k < len)
        while (k > 0 && ((unsigned char)src[k] & 0xC0) == 0x80)
            k--;
    dst[k] = '\0';
    return dst;
}

const char *quamo_text_quote(char *buf, size_t cap, const char *tok)
{
    size_t len = strnlen(tok, cap);
    if (len < cap) return quamo_text_one_line(buf, cap, tok, len);
    quamo_text_one_line(buf, cap - 3, tok, len);
    return strcat(buf, "...");
}
