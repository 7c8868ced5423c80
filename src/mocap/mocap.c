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
    FILE *f = quamo_file_open_regular(path);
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
    if (quamo_file_check_regular(path) != QUAMO_OK) return NULL;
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
    return quamo_file_check_regular(asf) == QUAMO_OK;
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

typedef struct {
    char **v;
    int n, cap;
} s_list;

static quamo_err s_push(s_list *l, const char *s)
{
    if (l->n == l->cap) {
        int cap = l->cap ? 2 * l->cap : 16;
        char **v = realloc(l->v, (size_t)cap * sizeof *v);
        if (!v) return QUAMO_ERR_NOMEM;
        l->v = v;
        l->cap = cap;
    }
    if (!(l->v[l->n] = strdup(s))) return QUAMO_ERR_NOMEM;
    l->n++;
    return QUAMO_OK;
}

/* The loadable files under dir, sub-folders to depth 8; names starting with '.' skipped. */
static quamo_err s_walk(s_list *l, const char *dir, int depth)
{
    DIR *d = depth <= 8 ? opendir(dir) : NULL;
    if (!d) {
        if (depth > 0) return QUAMO_OK; /* an unreadable sub-folder holds no clips */
        return quamo_fail(QUAMO_ERR_IO, "%s: cannot list: %s", dir, strerror(errno));
    }
    struct dirent *e;
    quamo_err rc = QUAMO_OK;
    while (rc == QUAMO_OK && (e = readdir(d))) {
        if (e->d_name[0] == '.') continue;
        char full[4096];
        if ((size_t)snprintf(full, sizeof full, "%s/%s", dir, e->d_name) >= sizeof full) continue;
        struct stat fs;
        if (stat(full, &fs) != 0) continue;
        if (S_ISDIR(fs.st_mode))
            rc = s_walk(l, full, depth + 1);
        else if (S_ISREG(fs.st_mode) && s_loadable(full) && s_push(l, full) != 0) {
            rc = quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory listing", dir);
        }
    }
    closedir(d);
    return rc;
}

quamo_err quamo_mocap_list(const char *path, char ***paths, int *count)
{
    *paths = NULL;
    *count = 0;
    struct stat st;
    if (!path || stat(path, &st) != 0)
        return quamo_fail(QUAMO_ERR_IO, "%s: cannot open: %s", path ? path : "(null)",
                          strerror(errno));
    if (S_ISREG(st.st_mode) && s_format(path) == F_NONE)
        return quamo_fail(QUAMO_ERR_UNSUPPORTED,
                          "%s: not a motion file this library reads (expected .bvh, .amc, "
                          ".txt/.json or .csv)", path);
    s_list l = {0};
    quamo_err rc = S_ISREG(st.st_mode) ? s_push(&l, path) : s_walk(&l, path, 0);
    if (rc != QUAMO_OK) {
        if (S_ISREG(st.st_mode)) rc = quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", path);
        quamo_mocap_list_free(&l.v, l.n);
        return rc;
    }
    if (l.n > 1) qsort(l.v, (size_t)l.n, sizeof *l.v, s_cmp);
    *paths = l.v;
    *count = l.n;
    return QUAMO_OK;
}

size_t quamo_mocap_info_summary(const quamo_mocap_info *info, double residual_deg, char *buf,
                                size_t cap)
{
    char joints[96], pose[96];
    if (info->joints_matched + info->joints_skipped > 0)
        snprintf(joints, sizeof joints, "%d joints: %d matched, %d skipped", info->source_joints,
                 info->joints_matched, info->joints_skipped);
    else if (!strcmp(info->format, "posecsv"))
        snprintf(joints, sizeof joints, "SMPL-24 already");
    else
        snprintf(joints, sizeof joints, "%d joints: fixed %s correspondence", info->source_joints,
                 info->format);
    if (info->rest_pose[0] && info->rest_pose[0] != '?')
        snprintf(pose, sizeof pose, "rest pose %s (arms %.0f deg below horizontal)",
                 info->rest_pose, info->arm_drop_deg);
    else
        snprintf(pose, sizeof pose, "rest pose unknown");
    const char *unit_how = info->unit_given               ? "given"
                           : strcmp(info->format, "bvh") ? "from the format"
                                                         : "guessed from the rest-pose height";
    int n = snprintf(buf, cap, "%s, %s; %s; unit %.6g m %s (height %.2f m); residual %.2f deg, "
                               "worst frame %.2f",
                     info->format, joints, pose, info->unit_m, unit_how, info->source_height_m,
                     residual_deg, info->max_residual_deg);
    return n > 0 ? (size_t)n : 0;
}
