/* fuzz_http_path.c — libFuzzer target: the request-path check quamo-bridge runs on every HTTP GET
 * (quamo_bridge_http_resolve), on the input up to its first NUL as the path. The folders are a
 * fixture made once under $TMPDIR: web/ (index.html, a file, a sub-folder, a hidden file, a file
 * over the size cap, a symbolic link out of web/), vendor/ (one file) and outside/ (the link's
 * target). A resolved path must lie inside web/ or vendor/, never be the outside file, be no
 * larger than the cap and come with a Content-Type; every refusal must come with a message. */
#include "quamo/bridge.h"

#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define MAX_BYTES 64

static char s_web[PATH_MAX], s_vendor[PATH_MAX], s_outside[PATH_MAX];

static void s_file(const char *dir, const char *name, size_t bytes)
{
    char p[PATH_MAX * 2];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *f = fopen(p, "w");
    if (!f) abort();
    for (size_t i = 0; i < bytes; i++) fputc('x', f);
    fclose(f);
}

static void s_fixture(void)
{
    const char *tmp = getenv("TMPDIR");
    char base[PATH_MAX], p[PATH_MAX * 2];
    snprintf(base, sizeof base, "%s/quamo-fuzz-http.XXXXXX", tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(base)) abort();
    const char *sub[] = {"web", "web/sub", "vendor", "outside"};
    for (int i = 0; i < 4; i++) {
        snprintf(p, sizeof p, "%s/%s", base, sub[i]);
        if (mkdir(p, 0700) != 0) abort();
    }
    snprintf(p, sizeof p, "%s/web", base);
    if (!realpath(p, s_web)) abort();
    snprintf(p, sizeof p, "%s/vendor", base);
    if (!realpath(p, s_vendor)) abort();
    snprintf(p, sizeof p, "%s/outside", base);
    if (!realpath(p, s_outside)) abort();
    s_file(s_web, "index.html", 10);
    s_file(s_web, "app.js", 10);
    s_file(s_web, "sub/style.css", 10);
    s_file(s_web, ".hidden", 10);
    s_file(s_web, "big.bin", MAX_BYTES + 1);
    s_file(s_vendor, "three.module.js", 10);
    s_file(s_outside, "secret", 10);
    snprintf(p, sizeof p, "%s/link", s_web);
    char target[PATH_MAX * 2];
    snprintf(target, sizeof target, "%s/secret", s_outside);
    if (symlink(target, p) != 0) abort();
}

static int s_inside(const char *path, const char *dir)
{
    size_t n = strlen(dir);
    return strncmp(path, dir, n) == 0 && path[n] == '/';
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int ready;
    if (!ready) {
        s_fixture();
        ready = 1;
    }
    char uri[4096];
    size_t n = size < sizeof uri - 1 ? size : sizeof uri - 1;
    memcpy(uri, data, n);
    uri[n] = '\0';
    char out[QUAMO_BRIDGE_PATH_MAX];
    const char *mime = NULL;
    size_t bytes = 0;
    quamo_err e = quamo_bridge_http_resolve(s_web, s_vendor, uri, MAX_BYTES, out, &mime, &bytes);
    if (e == QUAMO_OK) {
        if (!(s_inside(out, s_web) || s_inside(out, s_vendor))) abort();
        if (s_inside(out, s_outside) || strstr(out, "/.")) abort();
        if (bytes > MAX_BYTES || !mime || !*mime) abort();
        struct stat st;
        if (stat(out, &st) != 0 || !S_ISREG(st.st_mode) || (size_t)st.st_size != bytes) abort();
    } else if (quamo_last_error()[0] == '\0') {
        abort();
    }
    return 0;
}
