/* The plain pose CSV: read and write. See quamo/posecsv.h and docs/pose-csv.md. */
#include "mocap/text.h"
#include "quamo/filecommit.h"
#include "quamo/mocap.h"
#include "quamo/posecsv.h"
#include "quamo/quat.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NCOL QUAMO_POSECSV_COLUMNS

static void s_column_name(int c, char *buf, size_t n)
{
    static const char *const head[4] = {"time_s", "root_x", "root_y", "root_z"};
    static const char comp[4] = {'w', 'x', 'y', 'z'};
    if (c < 4) snprintf(buf, n, "%s", head[c]);
    else snprintf(buf, n, "j%d_%c", (c - 4) / 4, comp[(c - 4) % 4]);
}

static int s_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Splits s on ',' in place, each field trimmed; keeps the first NCOL + 1 fields, returns how
 * many there are. */
static int s_split(char *s, char **field)
{
    int nf = 0;
    char *p = s;
    while (1) {
        char *comma = strchr(p, ',');
        if (comma) *comma = '\0';
        if (nf <= NCOL) {
            char *f = quamo_text_skip_space(p);
            char *e = f + strlen(f);
            while (e > f && (e[-1] == ' ' || e[-1] == '\t')) *--e = '\0';
            field[nf] = f;
        }
        nf++;
        if (!comma) break;
        p = comma + 1;
    }
    return nf;
}

/* The header: time_s,root_x,root_y,root_z,j0_w,...,j23_z exactly. */
static quamo_err s_check_header(const char *name, int line, char **field, int nf)
{
    for (int c = 0; c < NCOL; c++) {
        char want[16], q[QUAMO_TEXT_QUOTE_CAP];
        s_column_name(c, want, sizeof want);
        if (c >= nf || strcmp(field[c], want))
            return quamo_fail(QUAMO_ERR_PARSE,
                              "%s:%d:%d: header: expected column '%s', found '%s' (the header is "
                              "time_s,root_x,root_y,root_z,j0_w,...,j23_z)",
                              name, line, c + 1, want,
                              c < nf ? quamo_text_quote(q, sizeof q, field[c]) : "end of line");
    }
    if (nf != NCOL)
        return quamo_fail(QUAMO_ERR_PARSE, "%s:%d:%d: header has %d columns, expected %d", name,
                          line, NCOL + 1, nf, NCOL);
    return QUAMO_OK;
}

/* Room for one more row in *rows (capacity *cap rows, doubling from 1024, at most 10^7). */
static quamo_err s_reserve_row(double **rows, size_t *cap, size_t nrows, const char *name,
                               int line)
{
    if (nrows < *cap) return QUAMO_OK;
    size_t nc = *cap ? *cap * 2 : 1024;
    if (nc > 10000000)
        return quamo_fail(QUAMO_ERR_TOO_BIG, "%s:%d: more than 10^7 rows", name, line);
    double *r = realloc(*rows, nc * NCOL * sizeof *r);
    if (!r) return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", name);
    *rows = r;
    *cap = nc;
    return QUAMO_OK;
}

/* One row into r: NCOL finite numbers, a time not before the previous row's (prev, or NULL for
 * the first row), unit quaternions (normalized in place). */
static quamo_err s_parse_row(const char *name, int line, char **field, double *r,
                             const double *prev)
{
    for (int c = 0; c < NCOL; c++)
        if (quamo_text_parse_double(field[c], &r[c]) != 0) {
            char col[16], q[QUAMO_TEXT_QUOTE_CAP];
            s_column_name(c, col, sizeof col);
            return quamo_fail(QUAMO_ERR_PARSE, "%s:%d:%d: %s: expected a finite number, found '%s'",
                              name, line, c + 1, col, quamo_text_quote(q, sizeof q, field[c]));
        }
    if (prev && r[0] < prev[0])
        return quamo_fail(QUAMO_ERR_PARSE,
                          "%s:%d:1: time_s %.9g is before the previous row's %.9g: expected "
                          "non-decreasing times",
                          name, line, r[0], prev[0]);
    for (int j = 0; j < 24; j++) {
        double *q = r + 4 + 4 * j;
        double nq = quamo_quat_norm(q);
        if (fabs(nq - 1.0) > 0.1)
            return quamo_fail(QUAMO_ERR_INVALID,
                              "%s:%d:%d: joint %d quaternion has norm %.6g: expected a unit "
                              "quaternion (w,x,y,z)",
                              name, line, 5 + 4 * j, j, nq);
        quamo_quat_normalize(q, q);
    }
    return QUAMO_OK;
}

/* The nominal rate of nrows rows: 1 / the median positive time step, 0 when there is none. */
static quamo_err s_nominal_rate(const double *rows, size_t nrows, const char *name, double *rate)
{
    *rate = 0;
    if (nrows <= 1) return QUAMO_OK;
    double *gaps = malloc((nrows - 1) * sizeof *gaps);
    if (!gaps) return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", name);
    size_t ng = 0;
    for (size_t i = 1; i < nrows; i++) {
        double d = rows[i * NCOL] - rows[(i - 1) * NCOL];
        if (d > 0) gaps[ng++] = d;
    }
    if (ng) {
        qsort(gaps, ng, sizeof *gaps, s_cmp);
        *rate = 1.0 / gaps[ng / 2];
    }
    double step = ng ? gaps[ng / 2] : 0;
    free(gaps);
    if (!isfinite(*rate))
        return quamo_fail(QUAMO_ERR_INVALID, "%s: median time step %g s gives no finite frame "
                          "rate", name, step);
    if (ng && !(*rate >= QUAMO_MOCAP_MIN_RATE_HZ && *rate <= QUAMO_MOCAP_MAX_RATE_HZ))
        return quamo_fail(QUAMO_ERR_INVALID,
                          "%s: median time step %g s (%g Hz): expected a frame rate of %g..%g Hz",
                          name, 1.0 / *rate, *rate, QUAMO_MOCAP_MIN_RATE_HZ,
                          QUAMO_MOCAP_MAX_RATE_HZ);
    return QUAMO_OK;
}

/* The clip of nrows rows at `rate` (0: unknown), named after path. Caller owns the result. */
static quamo_clip *s_to_clip(const double *rows, size_t nrows, double rate, const char *path,
                             const char *name)
{
    quamo_clip *clip = quamo_clip_new((int)nrows, rate > 0 ? rate : 1.0);
    if (!clip) {
        quamo_fail(QUAMO_ERR_NOMEM, "%s: %s", name, quamo_last_error());
        return NULL;
    }
    clip->rate_hz = rate;
    quamo_text_stem(path, clip->name, sizeof clip->name);
    snprintf(clip->source, sizeof clip->source, "%s", path);
    for (size_t i = 0; i < nrows; i++) {
        const double *r = rows + i * NCOL;
        clip->time_s[i] = r[0];
        clip->present[i] = 1;
        memcpy(clip->poses[i].root, r + 1, 3 * sizeof(double));
        memcpy(clip->poses[i].rot, r + 4, 96 * sizeof(double));
    }
    return clip;
}

quamo_clip *quamo_posecsv_read(const char *path)
{
    quamo_text t;
    if (quamo_text_open(&t, path) != QUAMO_OK) return NULL;
    const char *name = t.name;
    quamo_clip *clip = NULL;
    double *rows = NULL;
    size_t nrows = 0, cap = 0;
    char *line;
    int header = 0;
    while ((line = quamo_text_next_line(&t))) {
        char *s = quamo_text_skip_space(line);
        if (!*s || *s == '#') continue;
        char *field[NCOL + 1];
        int nf = s_split(s, field);
        if (!header) {
            if (s_check_header(name, t.line, field, nf) != QUAMO_OK) goto fail;
            header = 1;
            continue;
        }
        if (nf != NCOL) {
            quamo_fail(QUAMO_ERR_PARSE, "%s:%d:%d: row has %d fields, expected %d", name, t.line,
                       nf < NCOL ? nf + 1 : NCOL + 1, nf, NCOL);
            goto fail;
        }
        if (s_reserve_row(&rows, &cap, nrows, name, t.line) != QUAMO_OK) goto fail;
        double *r = rows + nrows * NCOL;
        if (s_parse_row(name, t.line, field, r, nrows > 0 ? r - NCOL : NULL) != QUAMO_OK)
            goto fail;
        nrows++;
    }
    if (!header) {
        quamo_fail(QUAMO_ERR_PARSE, "%s:%d: empty file: expected the header time_s,root_x,...",
                   name, t.line);
        goto fail;
    }
    if (nrows == 0) {
        quamo_fail(QUAMO_ERR_TRUNCATED, "%s:%d: no rows after the header", name, t.line);
        goto fail;
    }
    double rate = 0;
    if (s_nominal_rate(rows, nrows, name, &rate) != QUAMO_OK) goto fail;
    clip = s_to_clip(rows, nrows, rate, path, name);
fail:
    free(rows);
    quamo_text_close(&t);
    return clip;
}

/* QUAMO_OK when every value of the rows written is finite, else the error naming the first
 * (the reader would refuse the file: never write one). */
static quamo_err s_check_finite(const quamo_clip *clip, const char *path)
{
    for (int i = 0; i < clip->frames; i++) {
        if (!clip->present[i]) continue;
        const quamo_pose *p = &clip->poses[i];
        for (int c = 0; c < NCOL; c++) {
            double v = c == 0 ? clip->time_s[i] : c < 4 ? p->root[c - 1]
                                                        : p->rot[(c - 4) / 4][(c - 4) % 4];
            if (isfinite(v)) continue;
            char col[16];
            s_column_name(c, col, sizeof col);
            return quamo_fail(QUAMO_ERR_INVALID, "%s: frame %d: %s is %g: refusing to write a "
                              "value that is not finite", path, i, col, v);
        }
    }
    return QUAMO_OK;
}

quamo_err quamo_posecsv_write(const quamo_clip *clip, const char *path)
{
    if (!clip || !path) return quamo_fail(QUAMO_ERR_INVALID, "posecsv: no clip or path");
    quamo_err err = s_check_finite(clip, path);
    if (err != QUAMO_OK) return err;
    quamo_filecommit fc;
    FILE *f = quamo_filecommit_open(&fc, path, "w");
    if (!f) return QUAMO_ERR_IO;
    for (int c = 0; c < NCOL; c++) {
        char col[16];
        s_column_name(c, col, sizeof col);
        fprintf(f, "%s%s", c ? "," : "", col);
    }
    fputc('\n', f);
    for (int i = 0; i < clip->frames; i++) {
        if (!clip->present[i]) continue;
        const quamo_pose *p = &clip->poses[i];
        fprintf(f, "%.9g,%.9g,%.9g,%.9g", clip->time_s[i], p->root[0], p->root[1], p->root[2]);
        for (int j = 0; j < 24; j++)
            fprintf(f, ",%.9g,%.9g,%.9g,%.9g", p->rot[j][0], p->rot[j][1], p->rot[j][2],
                    p->rot[j][3]);
        fputc('\n', f);
    }
    return quamo_filecommit_finish(&fc);
}
