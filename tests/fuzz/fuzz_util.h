/* fuzz_util.h — what the libFuzzer targets of tests/fuzz/ share: the readers take file paths, so
 * an input is written to a per-process temporary file first (memfd paths are symlinks, which a
 * reader may refuse), and the two-file formats (ASF+AMC, DeepMimic character+motion, AMP
 * skeleton+CSV) take one input split at FUZZ_SEP. Built only with -DQUAMO_FUZZ=ON
 * (docs/fuzzing.md). */
#ifndef QUAMO_FUZZ_UTIL_H
#define QUAMO_FUZZ_UTIL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Separates the two files of a two-file input; an input without it is all second file (the
 * first is then empty). tools/fuzz.sh writes seeds as FIRST FUZZ_SEP SECOND. */
#define FUZZ_SEP "\n--quamo-fuzz-split--\n"

/* Whether s holds a control character or DEL: names and messages must be one printable line. */
static inline int fuzz_has_control(const char *s)
{
    for (; *s; s++)
        if ((unsigned char)*s < 0x20 || *s == 0x7F) return 1;
    return 0;
}

#define FUZZ_SLOTS 2
static char s_fuzz_paths[FUZZ_SLOTS][96];

static inline void s_fuzz_cleanup(void)
{
    for (int i = 0; i < FUZZ_SLOTS; i++)
        if (s_fuzz_paths[i][0]) unlink(s_fuzz_paths[i]);
}

/* Writes data[size] to this process's temporary file number slot (name ending in ext, e.g.
 * ".bvh") and returns its path; the files are removed at exit. Aborts when /tmp is unusable
 * (a harness fault, not a finding). */
static inline const char *fuzz_file(int slot, const char *ext, const uint8_t *data, size_t size)
{
    char *p = s_fuzz_paths[slot];
    if (!p[0]) {
        const char *dir = getenv("TMPDIR");
        snprintf(p, sizeof s_fuzz_paths[slot], "%s/quamo-fuzz-%ld-%d%s",
                 dir && dir[0] ? dir : "/tmp", (long)getpid(), slot, ext);
        static int registered;
        if (!registered) atexit(s_fuzz_cleanup);
        registered = 1;
    }
    FILE *f = fopen(p, "wb");
    if (!f || (size && fwrite(data, 1, size, f) != size) || fclose(f) != 0) {
        perror(p);
        abort();
    }
    return p;
}

/* Splits data at the first FUZZ_SEP into *a (before) and *b (after). */
static inline void fuzz_split(const uint8_t *data, size_t size, const uint8_t **a, size_t *na,
                       const uint8_t **b, size_t *nb)
{
    const size_t k = sizeof FUZZ_SEP - 1;
    for (size_t i = 0; i + k <= size; i++)
        if (data[i] == '\n' && memcmp(data + i, FUZZ_SEP, k) == 0) {
            *a = data;
            *na = i;
            *b = data + i + k;
            *nb = size - i - k;
            return;
        }
    *a = data;
    *na = 0;
    *b = data;
    *nb = size;
}

/* A heap copy of data[size] (size >= 4) whose last four bytes are the CRC32 (zlib, little-endian)
 * of the rest, so that a reader's checks behind its CRC see the mutations; NULL when size < 4
 * or memory ran out. The caller frees it. */
static inline uint8_t *fuzz_with_crc(const uint8_t *data, size_t size)
{
    uint8_t *fixed = size >= 4 ? malloc(size) : NULL;
    if (!fixed) return NULL;
    memcpy(fixed, data, size);
    uint32_t crc = (uint32_t)crc32(crc32(0L, Z_NULL, 0), fixed, (uInt)(size - 4));
    for (int i = 0; i < 4; i++) fixed[size - 4 + i] = (uint8_t)(crc >> (8 * i));
    return fixed;
}

#endif
