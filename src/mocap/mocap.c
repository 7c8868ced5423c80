/* Format dispatch and folder listing for the mocap readers. */
#include "mocap/text.h"
#include "quamo/mocap.h"
#include "quamo/posecsv.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

typedef enum { F_NONE, F_BVH, F_AMC, F_DEEPMIMIC, F_AMPCSV, F_POSECSV } fmt;

/* Reads up to n-1 bytes of the file's start. Returns the count or -1. */
static int s_peek(const char *path, char *buf, size_t n)
{
    FILE *f = fopen(path, "rb");
    if (!f) return -1;
    size_t got = fread(buf, 1, n - 1, f);
    fclose(f);
    buf[got] = '\0';
    return (int)got;
}

static fmt s_format(const char *path)
{
    char ext[16];
    quamo_text_ext(path, ext, sizeof ext);
    if (!strcmp(ext, "bvh")) return F_BVH;
    if (!strcmp(ext, "amc")) return F_AMC;
    char head[4096];
    if (!strcmp(ext, "txt") || !strcmp(ext, "json")) {
        if (s_peek(path, head, sizeof head) < 0) return F_NONE;
        /* DeepMimic motions are objects with a "Frames" array; skeleton files are not clips */
        const char *s = head;
        while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\n') s++;
        return *s == '{' && strstr(head, "\"Frames\"") ? F_DEEPMIMIC : F_NONE;
    }
    if (!strcmp(ext, "csv")) {
        if (s_peek(path, head, sizeof head) < 0) return F_NONE;
        if (!strncmp(head, "time_s,", 7)) return F_POSECSV;
        if (strstr(head, "pelvis_qx") || strstr(head, "quaternion order xyzw")) return F_AMPCSV;
        return F_POSECSV;
    }
    return F_NONE;
}

quamo_clip *quamo_mocap_load_with(const char *path, const quamo_mocap_options *opt,
                                  quamo_mocap_info *info)
{
    if (!path) {
        quamo_fail(QUAMO_ERR_INVALID, "mocap: no path");
        return NULL;
    }
    if (info) memset(info, 0, sizeof *info);
    struct stat st;
    if (stat(path, &st) != 0) {
        quamo_fail(QUAMO_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    if (!S_ISREG(st.st_mode)) {
        quamo_fail(QUAMO_ERR_INVALID, "%s: not a regular file", path);
        return NULL;
    }
    switch (s_format(path)) {
    case F_BVH: return quamo_bvh_load(path, opt, info);
    case F_AMC: return quamo_amc_load(path, NULL, opt, info);
    case F_DEEPMIMIC: return quamo_deepmimic_load(path, NULL, opt, info);
    case F_AMPCSV: return quamo_ampcsv_load(path, NULL, opt, info);
    case F_POSECSV: {
        quamo_clip *c = quamo_posecsv_read(path);
        if (c && info) {
            snprintf(info->format, sizeof info->format, "posecsv");
            info->source_frames = c->frames;
            info->unit_m = 1.0;
            info->up_axis = 1;
        }
        return c;
    }
    case F_NONE: break;
    }
    quamo_fail(QUAMO_ERR_UNSUPPORTED,
               "%s: unknown motion format: expected .bvh, .amc, a DeepMimic .txt/.json (an object "
               "with \"Frames\"), an AMP .csv or a pose .csv",
               path);
    return NULL;
}

quamo_clip *quamo_mocap_load(const char *path)
{
    return quamo_mocap_load_with(path, NULL, NULL);
}

/* An AMC is only loadable with its ASF beside it (02_09.amc -> 02.asf). */
static int s_loadable(const char *path)
{
    fmt f = s_format(path);
    if (f == F_NONE) return 0;
    if (f != F_AMC) return 1;
    char dir[2048], stem[256], asf[2400];
    quamo_text_dirname(path, dir, sizeof dir);
    quamo_text_stem(path, stem, sizeof stem);
    char *us = strchr(stem, '_');
    if (us) *us = '\0';
    snprintf(asf, sizeof asf, "%s/%s.asf", dir, stem);
    struct stat st;
    return stat(asf, &st) == 0 && S_ISREG(st.st_mode);
}

static int s_cmp(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

void quamo_mocap_list_free(char ***paths, int count)
{
    if (!paths || !*paths) return;
    for (int i = 0; i < count; i++) free((*paths)[i]);
    free(*paths);
    *paths = NULL;
}

quamo_err quamo_mocap_list(const char *path, char ***paths, int *count)
{
    *paths = NULL;
    *count = 0;
    struct stat st;
    if (!path || stat(path, &st) != 0)
        return quamo_fail(QUAMO_ERR_IO, "%s: cannot open: %s", path ? path : "(null)",
                          strerror(errno));
    if (S_ISREG(st.st_mode)) {
        if (s_format(path) == F_NONE)
            return quamo_fail(QUAMO_ERR_UNSUPPORTED,
                              "%s: not a motion file this library reads (expected .bvh, .amc, "
                              ".txt/.json or .csv)", path);
        char **v = malloc(sizeof *v);
        if (!v || !(v[0] = strdup(path))) {
            free(v);
            return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", path);
        }
        *paths = v;
        *count = 1;
        return QUAMO_OK;
    }
    DIR *d = opendir(path);
    if (!d) return quamo_fail(QUAMO_ERR_IO, "%s: cannot list: %s", path, strerror(errno));
    char **v = NULL;
    int n = 0, cap = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.') continue;
        size_t len = strlen(path) + strlen(e->d_name) + 2;
        char *full = malloc(len);
        if (!full) goto nomem;
        snprintf(full, len, "%s/%s", path, e->d_name);
        struct stat fs;
        if (stat(full, &fs) != 0 || !S_ISREG(fs.st_mode) || !s_loadable(full)) {
            free(full);
            continue;
        }
        if (n == cap) {
            int nc = cap ? cap * 2 : 16;
            char **nv = realloc(v, (size_t)nc * sizeof *nv);
            if (!nv) {
                free(full);
                goto nomem;
            }
            v = nv;
            cap = nc;
        }
        v[n++] = full;
    }
    closedir(d);
    if (n) qsort(v, (size_t)n, sizeof *v, s_cmp);
    *paths = v;
    *count = n;
    return QUAMO_OK;
nomem:
    closedir(d);
    quamo_mocap_list_free(&v, n);
    return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory listing", path);
}
