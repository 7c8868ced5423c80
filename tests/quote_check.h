/* tests/quote_check.h — what a reader test puts where a refusal's message quotes the file (an
 * escape, a long token) and the check of that message. Shared by the mocap, robot and MCAP
 * reader tests; the names keep the synth_ prefix of mocap_synth.h, where they began. */
#ifndef QUAMO_TESTS_QUOTE_CHECK_H
#define QUAMO_TESTS_QUOTE_CHECK_H

#include "check.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- a file's bytes in a refusal's message: one printable line, cut when long ---- */

/* The two tokens the reader tests put where a message quotes the file: a terminal escape
 * (ESC [2J clears the screen), which must reach the message as SYNTH_ESC_QUOTED, and
 * synth_long_token()'s 1000 bytes, more than a whole message (511), which must be cut. */
#define SYNTH_ESC_TOKEN "x\x1b[2Jy"
#define SYNTH_ESC_QUOTED "x?[2Jy"

static inline const char *synth_long_token(void)
{
    static char t[1001];
    if (!t[0]) memset(t, 'A', sizeof t - 1);
    return t;
}

/* tmpl with every '@' replaced by tok, in a heap string the caller frees. */
static inline char *synth_subst(const char *tmpl, const char *tok)
{
    size_t n = 1, lt = strlen(tok);
    for (const char *p = tmpl; *p; p++) n += *p == '@' ? lt : 1;
    char *out = malloc(n), *w = out;
    if (!out) exit(1);
    for (const char *p = tmpl; *p; p++)
        if (*p == '@') w = (char *)memcpy(w, tok, lt) + lt;
        else *w++ = *p;
    *w = '\0';
    return out;
}

/* Checks the message e of a refusal of a file that held tok where '@' stands in expect: e holds
 * expect (with SYNTH_ESC_QUOTED for '@' when tok is SYNTH_ESC_TOKEN, else the text either side
 * of '@'), no control character or DEL, and no run of 64 'A's (a long token is cut). */
static inline void synth_check_quoted(const char *what, const char *e, const char *expect,
                                      const char *tok)
{
    char shown[512]; /* e as the failure report prints it, without its escapes */
    size_t k = 0;
    int control = 0;
    for (; e[k] && k + 1 < sizeof shown; k++) {
        unsigned char ch = (unsigned char)e[k];
        control |= ch < 0x20 || ch == 0x7F;
        shown[k] = ch < 0x20 || ch == 0x7F ? '^' : (char)ch;
    }
    shown[k] = '\0';
    for (; e[k]; k++) control |= (unsigned char)e[k] < 0x20 || e[k] == 0x7F;
    int found;
    if (!strcmp(tok, SYNTH_ESC_TOKEN)) {
        char *full = synth_subst(expect, SYNTH_ESC_QUOTED);
        found = strstr(e, full) != NULL;
        free(full);
    } else {
        const char *at = strchr(expect, '@');
        size_t nh = at ? (size_t)(at - expect) : strlen(expect);
        char head[256];
        snprintf(head, sizeof head, "%.*s", (int)nh, expect);
        found = strstr(e, head) && (!at || strstr(e, at + 1));
    }
    char run[65];
    memset(run, 'A', 64);
    run[64] = '\0';
    CHECK(found, "%s: message '%s' lacks '%s'", what, shown, expect);
    CHECK(!control, "%s: a control character in the message '%s'", what, shown);
    CHECK(!strstr(e, run), "%s: the long token is not cut (%zu bytes): '%s'", what, strlen(e),
          shown);
}

#endif
