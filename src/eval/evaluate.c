/* evaluate.c — clip loading, listing and input alignment shared by quamo-eval and quamo-tune. */
#include "quamo/evaluate.h"

#include "quamo/mocap.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

quamo_clip *quamo_eval_load_clip(const char *path, double rate_hz)
{
    quamo_clip *raw = quamo_mocap_load(path); /* dispatches pose CSV too */
    if (!raw)
        return NULL;
    quamo_clip *c = quamo_clip_resample(raw, rate_hz);
    if (c) {
        memcpy(c->name, raw->name, sizeof c->name);
        memcpy(c->source, raw->source, sizeof c->source);
        c->residual_deg = raw->residual_deg;
    }
    quamo_clip_destroy(&raw);
    return c;
}

typedef struct {
    char **v;
    int n, cap;
} list;

static int push(list *l, const char *s)
{
    if (l->n == l->cap) {
        int cap = l->cap ? 2 * l->cap : 16;
        char **v = realloc(l->v, (size_t)cap * sizeof *v);
        if (!v)
            return -1;
        l->v = v;
        l->cap = cap;
    }
    char *d = strdup(s);
    if (!d)
        return -1;
    l->v[l->n++] = d;
    return 0;
}

static int ends_with(const char *s, const char *suf)
{
    size_t n = strlen(s), m = strlen(suf);
    return n >= m && strcmp(s + n - m, suf) == 0;
}

static int wanted(const char *dir, const char *name)
{
    if (ends_with(name, ".amc") || ends_with(name, ".bvh"))
        return 1;
    if (ends_with(name, ".csv"))
        return strstr(name, "skeleton") == NULL;
    if (ends_with(name, ".txt"))
        return strstr(dir, "characters") == NULL && strstr(name, "LICENSE") == NULL &&
               strstr(name, "acknowledgement") == NULL && strstr(name, "README") == NULL;
    return 0;
}

static int walk(list *l, const char *dir, int depth)
{
    if (depth > 8)
        return 0;
    DIR *d = opendir(dir);
    if (!d)
        return quamo_fail(QUAMO_ERR_IO, "%s: cannot open folder", dir);
    struct dirent *e;
    int rc = 0;
    while ((e = readdir(d)) && rc == 0) {
        if (e->d_name[0] == '.')
            continue;
        char path[4096];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        struct stat st;
        if (stat(path, &st) != 0)
            continue;
        if (S_ISDIR(st.st_mode))
            rc = walk(l, path, depth + 1);
        else if (S_ISREG(st.st_mode) && wanted(dir, e->d_name))
            rc = push(l, path) ? QUAMO_ERR_NOMEM : 0;
    }
    closedir(d);
    return rc;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

int quamo_eval_list_clips(const char *path, char ***paths, int *count)
{
    struct stat st;
    list l = {0};
    if (stat(path, &st) != 0)
        return quamo_fail(QUAMO_ERR_NOT_FOUND, "%s: no such file or folder", path);
    int rc = 0;
    if (S_ISDIR(st.st_mode)) {
        rc = walk(&l, path, 0);
        if (rc == 0 && l.n > 0)
            qsort(l.v, (size_t)l.n, sizeof *l.v, cmp_str);
        if (rc == 0 && l.n == 0)
            rc = quamo_fail(QUAMO_ERR_NOT_FOUND, "%s: no clip files (.amc .bvh .csv .txt) in folder", path);
    } else {
        rc = push(&l, path) ? QUAMO_ERR_NOMEM : 0;
    }
    if (rc != 0) {
        quamo_eval_free_list(&l.v, l.n);
        return rc;
    }
    *paths = l.v;
    *count = l.n;
    return 0;
}

void quamo_eval_free_list(char ***paths, int count)
{
    if (!paths || !*paths)
        return;
    for (int i = 0; i < count; i++)
        free((*paths)[i]);
    free(*paths);
    *paths = NULL;
}

quamo_clip *quamo_eval_align_input(const quamo_clip *gt, const quamo_clip *in, int shift_to_gt)
{
    quamo_clip *c = quamo_clip_copy(gt);
    if (!c)
        return NULL;
    snprintf(c->source, sizeof c->source, "%s", in->source);
    double half = 0.5 / (gt->rate_hz > 0 ? gt->rate_hz : 25.0);
    double shift = 0.0;
    if (shift_to_gt && in->frames > 0 && gt->frames > 0)
        shift = gt->time_s[0] - in->time_s[0];
    int k = 0;
    for (int t = 0; t < c->frames; t++) {
        double tg = gt->time_s[t];
        /* advance to the input row nearest tg (input times are non-decreasing) */
        while (k + 1 < in->frames && fabs(in->time_s[k + 1] + shift - tg) <= fabs(in->time_s[k] + shift - tg))
            k++;
        int ok = in->frames > 0 && in->present[k] && fabs(in->time_s[k] + shift - tg) <= half + 1e-9;
        c->present[t] = (uint8_t)ok;
        if (ok) {
            c->poses[t] = in->poses[k];
            c->time_s[t] = in->time_s[k] + shift;
        }
    }
    return c;
}

void quamo_eval_progress(const char *label, long done, long total)
{
    if (!isatty(2) || total <= 0)
        return;
    int width = 30, fill = (int)((double)width * (double)done / (double)total);
    if (fill > width)
        fill = width;
    char bar[64];
    for (int i = 0; i < width; i++)
        bar[i] = i < fill ? '#' : '.';
    bar[width] = 0;
    fprintf(stderr, "\r%-28.28s [%s] %3d%%", label, bar, (int)(100.0 * (double)done / (double)total));
    if (done >= total)
        fprintf(stderr, "\r%*s\r", 28 + width + 9, "");
    fflush(stderr);
}
