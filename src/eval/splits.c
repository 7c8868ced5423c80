/* splits.c — TRAIN / VALIDATION / TEST of the shared clips. */
#include "quamo/splits.h"

#include "quamo/common.h"
#include "quamo/mocap.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *const s_test[] = {
    "mocap/cmu/asfamc/02_01.amc", "mocap/cmu/asfamc/02_03.amc", "mocap/cmu/asfamc/02_05.amc",
    "mocap/cmu/asfamc/02_07.amc", "mocap/cmu/asfamc/11_01.amc", "mocap/cmu/bvh/131_03_scaled_m.bvh",
};
/* CMU takes drawn like TEST's: a sibling of a TEST take where the data has one (walk 02_02,
 * swordplay 02_08, 131_01), jump and balance, and a fast salsa take (VALIDATION v5,
 * docs/learn.md) */
static const char *const s_validation[] = {
    "mocap/cmu/asfamc/02_02.amc", "mocap/cmu/asfamc/02_04.amc", "mocap/cmu/asfamc/02_08.amc",
    "mocap/cmu/bvh/131_01_scaled_m.bvh", "mocap/cmu/bvh/61_01_salsa_scaled.bvh",
};
static const char *const s_train_fixed[] = {
    "mocap/cmu/asfamc/01_01.amc",          "mocap/cmu/asfamc/02_06.amc",
    "mocap/cmu/bvh/01_01_fairmotion.bvh",  "mocap/cmu/bvh/60_01_salsa_scaled.bvh",
};

int quamo_split_parse(const char *name, quamo_split *split)
{
    if (!name)
        return -1;
    if (strcmp(name, "train") == 0)
        *split = QUAMO_SPLIT_TRAIN;
    else if (strcmp(name, "validation") == 0 || strcmp(name, "val") == 0)
        *split = QUAMO_SPLIT_VALIDATION;
    else if (strcmp(name, "test") == 0)
        *split = QUAMO_SPLIT_TEST;
    else
        return -1;
    return 0;
}

const char *quamo_split_name(quamo_split split)
{
    return split == QUAMO_SPLIT_TEST ? "test" : split == QUAMO_SPLIT_VALIDATION ? "validation" : "train";
}

quamo_split quamo_split_of(const char *rel)
{
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(s_test); i++)
        if (strcmp(rel, s_test[i]) == 0)
            return QUAMO_SPLIT_TEST;
    for (size_t i = 0; i < QUAMO_ARRAY_LEN(s_validation); i++)
        if (strcmp(rel, s_validation[i]) == 0)
            return QUAMO_SPLIT_VALIDATION;
    return QUAMO_SPLIT_TRAIN;
}

typedef struct {
    char **v;
    int n, cap;
} list;

static int s_push(list *l, const char *dir, const char *rel)
{
    if (l->n == l->cap) {
        int cap = l->cap ? 2 * l->cap : 16;
        char **v = realloc(l->v, (size_t)cap * sizeof *v);
        if (!v)
            return -1;
        l->v = v;
        l->cap = cap;
    }
    size_t len = strlen(dir) + strlen(rel) + 2;
    char *s = malloc(len);
    if (!s)
        return -1;
    snprintf(s, len, "%s/%s", dir, rel);
    l->v[l->n++] = s;
    return 0;
}

static int s_exists_dir(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

static int s_exists(const char *dir, const char *rel)
{
    char buf[4096];
    struct stat st;
    snprintf(buf, sizeof buf, "%s/%s", dir, rel);
    return stat(buf, &st) == 0 && S_ISREG(st.st_mode);
}

/* adds every TRAIN clip the one lister (quamo_mocap_list) finds under data_dir/sub */
static int s_push_dir(list *l, const char *data_dir, const char *sub)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", data_dir, sub);
    char **v = NULL;
    int n = 0, rc = 0;
    if (!s_exists_dir(path) || quamo_mocap_list(path, &v, &n) != 0)
        return 0; /* a folder that is not there holds no clips of the split */
    for (int i = 0; i < n && rc == 0; i++) {
        const char *rel = v[i] + strlen(data_dir) + 1;
        if (quamo_split_of(rel) == QUAMO_SPLIT_TRAIN)
            rc = s_push(l, data_dir, rel);
    }
    quamo_mocap_list_free(&v, n);
    return rc;
}

int quamo_split_list(quamo_split split, const char *data_dir, char ***paths, int *count, int *missing)
{
    if (!data_dir)
        data_dir = quamo_default_data_dir();
    list l = {0};
    int miss = 0, rc = 0;
    const char *const *fixed = split == QUAMO_SPLIT_TEST ? s_test
                               : split == QUAMO_SPLIT_VALIDATION ? s_validation : s_train_fixed;
    size_t nfixed = split == QUAMO_SPLIT_TEST ? QUAMO_ARRAY_LEN(s_test)
                    : split == QUAMO_SPLIT_VALIDATION ? QUAMO_ARRAY_LEN(s_validation)
                                                      : QUAMO_ARRAY_LEN(s_train_fixed);
    for (size_t i = 0; i < nfixed && rc == 0; i++) {
        if (s_exists(data_dir, fixed[i]))
            rc = s_push(&l, data_dir, fixed[i]);
        else
            miss++;
    }
    if (split == QUAMO_SPLIT_TRAIN && rc == 0) {
        rc = s_push_dir(&l, data_dir, "mocap/deepmimic/motions");
        if (rc == 0)
            rc = s_push_dir(&l, data_dir, "mocap/amp_cmu/csv");
    }
    if (rc != 0) {
        quamo_split_free(&l.v, l.n);
        return quamo_fail(QUAMO_ERR_NOMEM, "splits: no memory");
    }
    *paths = l.v;
    *count = l.n;
    if (missing)
        *missing = miss;
    return 0;
}

void quamo_split_free(char ***paths, int count)
{
    if (!paths || !*paths)
        return;
    for (int i = 0; i < count; i++)
        free((*paths)[i]);
    free(*paths);
    *paths = NULL;
}
