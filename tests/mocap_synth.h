/* tests/mocap_synth.h — small synthetic mocap files for the reader tests (written to a temp
 * dir), so each pitfall can be produced on purpose and compared against a reference. */
#ifndef QUAMO_TESTS_MOCAP_SYNTH_H
#define QUAMO_TESTS_MOCAP_SYNTH_H

#include "quamo/quat.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char synth_dir_[256];

/* Creates (once) and returns a fresh temp directory. */
static inline const char *synth_dir(void)
{
    if (!synth_dir_[0]) {
        snprintf(synth_dir_, sizeof synth_dir_, "/tmp/quamo_mocap_XXXXXX");
        if (!mkdtemp(synth_dir_)) {
            perror("mkdtemp");
            exit(1);
        }
    }
    return synth_dir_;
}

/* Returns dir/name in a static rotating buffer. */
static inline const char *synth_path(const char *name)
{
    static char buf[8][512];
    static int k;
    k = (k + 1) % 8;
    snprintf(buf[k], sizeof buf[k], "%s/%s", synth_dir(), name);
    return buf[k];
}

/* Writes text to dir/name and returns the path. */
static inline const char *synth_write(const char *name, const char *text)
{
    const char *p = synth_path(name);
    FILE *f = fopen(p, "wb");
    if (!f) {
        perror(p);
        exit(1);
    }
    fputs(text, f);
    fclose(f);
    return p;
}

/* Writes iterations mutated copies of base (random bytes replaced, cut at a random point)
 * to dir/name and calls load on each; a loader must never crash (the sanitizer build checks
 * memory) and must set a message when it refuses. Returns the number of refusals without a
 * message. */
static inline int synth_fuzz(const char *name, const char *base, int iterations, unsigned seed,
                      int (*load)(const char *path))
{
    size_t n = strlen(base);
    char *t = malloc(n + 1);
    int silent = 0;
    for (int k = 0; k < iterations && n > 0; k++) {
        memcpy(t, base, n + 1);
        int edits = 1 + rand_r(&seed) % 20;
        for (int m = 0; m < edits; m++) {
            static const char alphabet[] = "0123456789.-e \n\r{}[],:\"abcxyzQ#";
            t[rand_r(&seed) % (int)n] = alphabet[rand_r(&seed) % (int)(sizeof alphabet - 1)];
        }
        if (rand_r(&seed) % 2) t[rand_r(&seed) % (int)n] = '\0';
        silent += load(synth_write(name, t));
    }
    free(t);
    return silent;
}

/* Removes the temp directory's files (best effort). */
static inline void synth_cleanup(void)
{
    if (!synth_dir_[0]) return;
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", synth_dir_);
    if (system(cmd) != 0) fprintf(stderr, "cleanup of %s failed\n", synth_dir_);
    synth_dir_[0] = '\0'; /* a later synth_dir() makes a fresh one */
}

#endif
