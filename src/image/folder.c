/* A folder of JPEG/PNG images: names sorted (strcmp), each header read at open so the largest
 * size is known before any frame; an image unreadable at open or later is skipped and counted.
 */
#include "image_internal.h"
#include "quamo/image_codec.h"

#include <dirent.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

typedef struct {
    char *path;
    uint32_t w, h;
    int bad; /* unreadable: skipped from then on */
} s_entry;

struct quamo_folder {
    s_entry *e;
    int64_t n, next;
};

static int s_is_image_name(const char *name)
{
    const char *dot = strrchr(name, '.');
    return dot && name[0] != '.' &&
           (!strcasecmp(dot, ".jpg") || !strcasecmp(dot, ".jpeg") || !strcasecmp(dot, ".png"));
}

static int s_cmp(const void *a, const void *b)
{
    return strcmp(((const s_entry *)a)->path, ((const s_entry *)b)->path);
}

/* The image names of path, sorted; NULL with the reason. */
static quamo_folder *s_list(const char *path)
{
    DIR *d = opendir(path);
    if (!d) {
        quamo_fail(QUAMO_ERR_IO, "%s: cannot open the folder", path);
        return NULL;
    }
    quamo_folder *f = calloc(1, sizeof *f);
    int64_t cap = 0;
    quamo_err err = f ? QUAMO_OK : QUAMO_ERR_NOMEM;
    for (struct dirent *de; !err && (de = readdir(d));) {
        if (!s_is_image_name(de->d_name)) continue;
        if (f->n >= QUAMO_IMAGE_FOLDER_MAX) {
            err = quamo_fail(QUAMO_ERR_TOO_BIG, "%s: more than %d images", path,
                             QUAMO_IMAGE_FOLDER_MAX);
            break;
        }
        if (f->n == cap) {
            cap = cap ? 2 * cap : 64;
            s_entry *e = realloc(f->e, (size_t)cap * sizeof *e);
            if (!e) {
                err = QUAMO_ERR_NOMEM;
                break;
            }
            f->e = e;
        }
        size_t len = strlen(path) + strlen(de->d_name) + 2;
        if (!(f->e[f->n].path = malloc(len))) {
            err = QUAMO_ERR_NOMEM;
            break;
        }
        snprintf(f->e[f->n].path, len, "%s/%s", path, de->d_name);
        f->e[f->n].bad = 0;
        f->n++;
    }
    closedir(d);
    if (err == QUAMO_ERR_NOMEM) quamo_fail(err, "%s: out of memory listing the folder", path);
    if (!err && f->n == 0)
        err = quamo_fail(QUAMO_ERR_NOT_FOUND, "%s: no image in the folder: expected *.jpg, "
                         "*.jpeg or *.png files", path);
    if (err) {
        quamo_image_folder_close(&f);
        return NULL;
    }
    qsort(f->e, (size_t)f->n, sizeof f->e[0], s_cmp);
    return f;
}

quamo_folder *quamo_image_folder_open(const char *path, uint32_t *max_w, uint32_t *max_h,
                                  int64_t *images, uint64_t *skipped, char *detail,
                                  size_t detail_size)
{
    quamo_folder *f = s_list(path);
    if (!f) return NULL;
    uint64_t max_px = 0, bad = 0;
    char first[512] = "";
    for (int64_t i = 0; i < f->n; i++) {
        uint8_t *data;
        size_t size;
        s_entry *e = &f->e[i];
        quamo_err err = quamo_picture_read_file(e->path, &data, &size);
        if (!err) err = quamo_picture_probe(data, size, e->path, &e->w, &e->h);
        free(data); /* NULL when the read failed */
        if (err) {
            e->bad = 1;
            if (!bad++) snprintf(first, sizeof first, "%s", quamo_last_error());
            continue;
        }
        if ((uint64_t)e->w * e->h > max_px) {
            max_px = (uint64_t)e->w * e->h;
            *max_w = e->w;
            *max_h = e->h;
        }
    }
    *images = f->n;
    *skipped = bad;
    if (bad == (uint64_t)f->n) {
        quamo_fail(QUAMO_ERR_PARSE, "%s: none of its %lld images is readable (first: %s)", path,
                   (long long)f->n, first);
        quamo_image_folder_close(&f);
        return NULL;
    }
    /* a folder's images may differ in size: frames carry their own, the largest bounds them */
    snprintf(detail, detail_size, "%lld images, %llu unreadable, largest %ux%u", (long long)f->n,
             (unsigned long long)bad, *max_w, *max_h);
    return f;
}

quamo_err quamo_image_folder_next(quamo_folder *f, uint8_t *rgb, size_t capacity, uint32_t *w,
                                  uint32_t *h)
{
    while (f->next < f->n && f->e[f->next].bad) f->next++;
    if (f->next >= f->n) return QUAMO_ERR_NOT_FOUND;
    s_entry *e = &f->e[f->next++];
    uint8_t *data;
    size_t size;
    quamo_err err = quamo_picture_read_file(e->path, &data, &size);
    if (!err) {
        err = quamo_picture_decode(data, size, e->path, rgb, capacity, w, h);
        free(data);
    }
    if (!err && (*w != e->w || *h != e->h))
        err = quamo_fail(QUAMO_ERR_PARSE, "%s: now %ux%u, was %ux%u at open", e->path, *w, *h,
                         e->w, e->h);
    if (err) {
        e->bad = 1;
        return quamo_fail(QUAMO_ERR_AGAIN, "%s", quamo_last_error());
    }
    return QUAMO_OK;
}

void quamo_image_folder_rewind(quamo_folder *f) { f->next = 0; }

void quamo_image_folder_close(quamo_folder **fp)
{
    if (!fp || !*fp) return;
    for (int64_t i = 0; i < (*fp)->n; i++) free((*fp)->e[i].path);
    free((*fp)->e);
    free(*fp);
    *fp = NULL;
}
