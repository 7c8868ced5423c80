/* src/log/mcap_internal.h — MCAP record constants and little-endian byte helpers shared by the
 * writer and the reader. Not installed. */
#ifndef QUAMO_LOG_MCAP_INTERNAL_H
#define QUAMO_LOG_MCAP_INTERNAL_H

#include "quamo/mcap.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum {
    MCAP_OP_HEADER = 0x01,
    MCAP_OP_FOOTER = 0x02,
    MCAP_OP_SCHEMA = 0x03,
    MCAP_OP_CHANNEL = 0x04,
    MCAP_OP_MESSAGE = 0x05,
    MCAP_OP_CHUNK = 0x06,
    MCAP_OP_MESSAGE_INDEX = 0x07,
    MCAP_OP_CHUNK_INDEX = 0x08,
    MCAP_OP_ATTACHMENT = 0x09,
    MCAP_OP_ATTACHMENT_INDEX = 0x0A,
    MCAP_OP_STATISTICS = 0x0B,
    MCAP_OP_METADATA = 0x0C,
    MCAP_OP_METADATA_INDEX = 0x0D,
    MCAP_OP_SUMMARY_OFFSET = 0x0E,
    MCAP_OP_DATA_END = 0x0F,
};

#define MCAP_MAGIC_SIZE 8
static const uint8_t mcap_magic[MCAP_MAGIC_SIZE] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

/* opcode (1) + content length (8) */
#define MCAP_RECORD_HEADER_SIZE 9
/* Footer content: summary_start, summary_offset_start, summary_crc */
#define MCAP_FOOTER_CONTENT_SIZE 20
/* Message content before the payload: channel_id, sequence, log_time, publish_time */
#define MCAP_MESSAGE_PREFIX_SIZE 22
/* Chunk content before the compression string: 3 x u64 times/size + u32 crc */
#define MCAP_CHUNK_FIXED_SIZE 28

static inline void mcap_put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

static inline void mcap_put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static inline void mcap_put_u64(uint8_t *p, uint64_t v)
{
    for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static inline uint16_t mcap_get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (p[1] << 8));
}

static inline uint32_t mcap_get_u32(const uint8_t *p)
{
    uint32_t v = 0;
    for (int i = 3; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

static inline uint64_t mcap_get_u64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

/* Name of an opcode for error messages ("Chunk", "opcode 0x42"). Returns a static string or
 * writes into buf. */
const char *quamo_mcap_opcode_name(unsigned opcode, char buf[16]);

#endif
