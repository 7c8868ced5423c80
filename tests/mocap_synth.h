/* tests/mocap_synth.h — small synthetic mocap files for the reader tests (written to a temp
 * dir), so each pitfall can be produced on purpose and compared against a reference. */
#ifndef QUAMO_TESTS_MOCAP_SYNTH_H
#define QUAMO_TESTS_MOCAP_SYNTH_H

#include "check.h"
#include "quote_check.h"
#include "quamo/clip.h"
#include "quamo/quat.h"
#include "quamo/smpl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char synth_dir_[256];

/* Creates (once) and returns a fresh temp directory. */
static inline const char *synth_dir(void)
{
    if (!synth_dir_[0]) {
        check_temp_dir("mocap", synth_dir_, sizeof synth_dir_);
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

/* Copies the JSON text in to out (cap bytes) with every integer written as a real ("-1" as
 * "-1.0"; strings untouched), for a reader that must take both alike. Returns out, or NULL when
 * it does not fit. */
static inline char *synth_reals(const char *in, char *out, size_t cap)
{
    size_t k = 0;
    for (const char *p = in; *p;) {
        size_t n = 1;
        int integer = 0;
        if (*p == '"') { /* a string, escapes included, as it is */
            while (p[n] && p[n] != '"')
                n += p[n] == '\\' && p[n + 1] ? 2 : 1;
            n += p[n] == '"';
        } else if (*p == '-' || (*p >= '0' && *p <= '9')) {
            n = strspn(p, "0123456789+-.eE");
            integer = 1;
            for (size_t i = 0; i < n; i++)
                integer &= !strchr(".eE", p[i]);
        }
        if (k + n + 3 > cap) return NULL;
        memcpy(out + k, p, n);
        k += n;
        p += n;
        if (integer) {
            out[k++] = '.';
            out[k++] = '0';
        }
    }
    out[k] = '\0';
    return out;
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

/* A file's token that a message quotes, holding a terminal escape or 1000 bytes long (tmpl:
 * '@' stands for it), loaded by load: refused as before, the message names the file and shows
 * the token as one printable line, cut (synth_check_quoted). */
static inline void synth_hostile(const char *file, const char *tmpl, const char *expect,
                                 quamo_clip *(*load)(const char *path))
{
    const char *tok[2] = {SYNTH_ESC_TOKEN, synth_long_token()};
    for (int k = 0; k < 2; k++) {
        char *text = synth_subst(tmpl, tok[k]);
        quamo_clip *c = load(synth_write(file, text));
        CHECK(c == NULL, "%s accepted", file);
        const char *e = quamo_last_error();
        CHECK(strstr(e, file) != NULL, "%s: the message does not name the file", file);
        synth_check_quoted(file, e, expect, tok[k]);
        quamo_clip_destroy(&c);
        free(text);
    }
}

/* Removes the temp directory's files (best effort). */
static inline void synth_cleanup(void)
{
    if (!synth_dir_[0]) return;
    check_remove_tree(synth_dir_);
    synth_dir_[0] = '\0'; /* a later synth_dir() makes a fresh one */
}

/* Largest joint-rotation angle (rad) and, in *root (may be NULL), largest root-coordinate
 * difference between the first n frames of a and b. */
static inline double synth_clip_max_diff(const quamo_clip *a, const quamo_clip *b, int n,
                                         double *root)
{
    double m = 0, r = 0;
    for (int f = 0; f < n; f++) {
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double d = quamo_quat_angle_between(a->poses[f].rot[j], b->poses[f].rot[j]);
            if (d > m) m = d;
        }
        for (int k = 0; k < 3; k++) {
            double d = fabs(a->poses[f].root[k] - b->poses[f].root[k]);
            if (d > r) r = d;
        }
    }
    if (root) *root = r;
    return m;
}

/* Lowest height (y, metres) of the SMPL ankle and foot joints over the clip, and in *root_y
 * the mean root height: "is the converted clip standing on a floor at y = 0". */
static inline double synth_clip_min_foot(const quamo_clip *c, double *root_y)
{
    double minfoot = 1e9, rooty = 0;
    for (int f = 0; f < c->frames; f++) {
        double x[QUAMO_SMPL_JOINTS][3];
        quamo_smpl_fk(NULL, &c->poses[f], x, NULL);
        for (int j = QUAMO_LEFT_ANKLE; j <= QUAMO_RIGHT_FOOT; j++)
            if (j != QUAMO_SPINE3 && x[j][1] < minfoot) minfoot = x[j][1];
        rooty += c->poses[f].root[1] / c->frames;
    }
    if (root_y) *root_y = rooty;
    return minfoot;
}

#endif
