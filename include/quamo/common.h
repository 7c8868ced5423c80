/* quamo/common.h — the one error type and small shared helpers.
 *
 * Conventions used across libquamo:
 *   - Functions that can fail return quamo_err (QUAMO_OK = 0) or NULL from constructors.
 *   - T *quamo_x_new(...) returns a caller-owned object; quamo_x_destroy(T **self_p) frees it,
 *     is safe on NULL and on *self_p == NULL, and sets *self_p = NULL.
 *   - Anything from a file, the wire or the user gets an error code, never an abort; assert()
 *     is only for programmer errors.
 */
#ifndef QUAMO_COMMON_H
#define QUAMO_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    QUAMO_OK = 0,
    QUAMO_ERR_INVALID = -1,   /* bad argument or value (NaN, out of range, wrong count) */
    QUAMO_ERR_NOMEM = -2,     /* allocation failed or a size would overflow */
    QUAMO_ERR_IO = -3,        /* open/read/write failed (errno tells more) */
    QUAMO_ERR_PARSE = -4,     /* malformed file or message */
    QUAMO_ERR_TRUNCATED = -5, /* input ended early */
    QUAMO_ERR_CRC = -6,       /* checksum mismatch */
    QUAMO_ERR_VERSION = -7,   /* unsupported format version */
    QUAMO_ERR_UNSUPPORTED = -8, /* valid but not handled here */
    QUAMO_ERR_AGAIN = -9,     /* nothing available now; try later */
    QUAMO_ERR_TOO_BIG = -10,  /* a length exceeds a stated bound */
    QUAMO_ERR_NOT_FOUND = -11,
} quamo_err;

/* Returns a static English description of err. Never NULL. */
const char *quamo_strerror(quamo_err err);

/* Thread-local detail for the last error set by libquamo in this thread, e.g.
 * "02_01.amc:17: expected 'root' followed by 6 numbers". Empty string when none. */
const char *quamo_last_error(void);

/* Sets the thread-local detail (printf format) and returns err, so that
 * `return quamo_fail(QUAMO_ERR_PARSE, "%s:%d: ...", file, line);` reads naturally. An argument
 * may be quamo_last_error() itself, to prefix an inner error with its context:
 * `quamo_fail(err, "%s:%d: %s", file, line, quamo_last_error())`. Messages are cut at 511 bytes. */
quamo_err quamo_fail(quamo_err err, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Where the library's human-readable lines go (it never prints): one line, no newline. The
 * caller supplies the function and its user pointer, and decides where the line is shown. */
typedef void (*quamo_line_fn)(void *user, const char *line);

/* Formats one line (printf format, cut at 1023 bytes) and hands it to fn(user, line); does
 * nothing when fn is NULL. */
void quamo_report(quamo_line_fn fn, void *user, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Clears the thread-local detail. */
void quamo_clear_error(void);

/* src[len] into dst[cap] (cap > 0) as one line for a message, NUL-terminated: control
 * characters and DEL become '?', a cut falls between UTF-8 characters. For text a peer or a
 * file wrote (a name, a parser's quote of the input), so it cannot break or colour a log line.
 * Returns dst. */
char *quamo_text_one_line(char *dst, size_t cap, const char *src, size_t len);

/* The size of a buffer for quamo_text_quote in the readers' messages: a joint or
 * link name of 63 bytes fits whole. */
#define QUAMO_TEXT_QUOTE_CAP 64

/* The file's token tok (NUL-terminated) as one printable line for a message, in buf[cap]
 * (cap >= 4, usually QUAMO_TEXT_QUOTE_CAP): control characters and DEL become '?'
 * (quamo_text_one_line), so a file cannot put a terminal escape into a message, and a token of
 * cap bytes or more is cut between UTF-8 characters and ends in "...", so the message stays
 * short. Reads at most cap bytes of tok. Returns buf. */
const char *quamo_text_quote(char *buf, size_t cap, const char *tok);

/* Returns the library version string, e.g. "0.1.0". */
const char *quamo_version(void);

/* Directory of the shared real data: $QUAMO_DATA when set, else share/quamo/data beside the
 * executable's bin/ (the build tree links it to ../shared/data beside the checkout), else
 * "../shared/data". The path may not exist: check before use. */
const char *quamo_default_data_dir(void);

/* 1 when path is a device or FIFO (such as /dev/null), or a symbolic link to one or under
 * /dev/ (/dev/stdout, /dev/fd/N, also when it leads to a redirected file), else 0 (a regular
 * file, a folder, another link, a missing path). Writers that go through a temporary +
 * rename() must write such a path in place instead: renaming over it would replace the
 * device itself. Other links are not in place: final outputs are never written through them. */
int quamo_path_write_in_place(const char *path);

/* Refuses (QUAMO_ERR_INVALID, "OUT: is the input file; expected a new file") an out_path that
 * names the same existing file as in_path (same device and inode: also through a symbolic or
 * hard link), so no tool overwrites its own input. QUAMO_OK otherwise, or when either is NULL
 * or does not exist. */
quamo_err quamo_path_check_new_output(const char *in_path, const char *out_path);

/* QUAMO_OK when path names a regular file (after symlinks); else QUAMO_ERR_NOT_FOUND when it
 * does not exist ("path: cannot open: <errno text>") or QUAMO_ERR_INVALID for a FIFO, device,
 * socket or directory ("path: a FIFO, not a regular file: expected a file"), with the detail
 * set. Never opens path, so never blocks: for probes ("is there a skeleton beside it?"). */
quamo_err quamo_file_check_regular(const char *path);

/* Opens path for reading ("rb") only when it is a regular file: opened with O_NONBLOCK (a FIFO
 * without a writer would block a plain open forever), checked with fstat, then switched back to
 * blocking. Every file input of the library goes through here. Returns the stream (caller
 * fcloses it), or NULL with the detail set as quamo_file_check_regular's (QUAMO_ERR_IO for other
 * open failures). */
FILE *quamo_file_open_regular(const char *path);

/* Reads the whole regular file path (quamo_file_open_regular) into a new buffer of its size
 * plus a NUL byte (caller frees *data; *size excludes the NUL). Refused before any allocation
 * when the file holds more than max_bytes (QUAMO_ERR_TOO_BIG, "path: N bytes: expected at most
 * M"); a file that grows while it is read is refused, not cut (QUAMO_ERR_IO). An open failure
 * returns quamo_file_check_regular's code (QUAMO_ERR_NOT_FOUND, QUAMO_ERR_INVALID) or
 * QUAMO_ERR_IO, the detail naming the path. */
quamo_err quamo_file_read_all(const char *path, size_t max_bytes, char **data, size_t *size);

#define QUAMO_ARRAY_LEN(a) (sizeof(a) / sizeof((a)[0]))

#ifdef __cplusplus
}
#endif

#endif
