/* quamo/mcap_file.h — whole-file operations on MCAP logs over the reader and writer of
 * quamo/mcap.h: the summary quamo-log info prints, copying messages between files with their
 * schemas and channels, and cutting a time range / topics into a new file.
 *
 * MCAP only: nothing here knows the message types. Nothing here prints. */
#ifndef QUAMO_MCAP_FILE_H
#define QUAMO_MCAP_FILE_H

#include "quamo/common.h"
#include "quamo/mcap.h"

#include <stdint.h>

typedef struct {
    quamo_mcap_info info;            /* quamo_mcap_reader_info */
    double duration_s;               /* last message time - first, 0 when none */
    uint64_t chunk_compressed_bytes; /* sums over the chunks */
    uint64_t chunk_uncompressed_bytes;
    const char *compression; /* every chunk's, "mixed", or "none" (uncompressed / no
                                chunks); static or owned by the reader */
} quamo_mcap_summary;

/* Fills dest from r's summary (or scan) and chunk list; does not read message data. */
void quamo_mcap_summarize(const quamo_mcap_reader *r, quamo_mcap_summary *dest);

/* Rate of a channel of n messages in summary s: (n - 1) / duration, 0 for n < 2 or no duration. */
double quamo_mcap_summary_rate_hz(const quamo_mcap_summary *s, uint64_t n);

/* Restricts r (quamo_mcap_reader_set_filter) to the messages logged from start_s to end_s
 * seconds after the file's first message (end_s < 0: to the end) on topics[0..n_topics) (0:
 * every topic), and rewinds. Returns QUAMO_OK or the reader's error. */
quamo_err quamo_mcap_select(quamo_mcap_reader *r, double start_s, double end_s,
                            const char *const *topics, size_t n_topics);

/* Writes m (read from another file) to w with its record fields unchanged, adding m's schema
 * and channel to w the first time its topic is seen. Returns QUAMO_OK or the writer's error. */
quamo_err quamo_mcap_copy_message(quamo_mcap_writer *w, const quamo_mcap_message *m);

typedef struct {
    uint64_t messages;       /* written */
    uint64_t chunks_skipped; /* damaged chunks of the input, left out */
    char first_skip[256];    /* the reader's error for the first of them, "" when none */
} quamo_mcap_cut_result;

/* Copies every message r's filter selects (quamo_mcap_reader_set_filter), in log-time order, to
 * a new file out_path written with compression (chunks by size only, so the output does not
 * depend on timing). Refuses (QUAMO_ERR_INVALID) an out_path that is the same file as in_path,
 * the reader's input: the writer truncates its path first. Damaged input chunks are skipped
 * and counted in dest. Returns QUAMO_OK, or the writer's error (the file then is incomplete). */
quamo_err quamo_mcap_cut(quamo_mcap_reader *r, const char *in_path, const char *out_path,
                         quamo_mcap_compression compression, quamo_mcap_cut_result *dest);

#endif
