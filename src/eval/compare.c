/* compare.c — live estimates joined with the truth, streaming metrics, offline replay check
 * (quamo/compare.h). */
#include "quamo/compare.h"

#include "quamo/smpl.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define S_RING 1024
#define S_STREAMS 64
#define S_PENDING 64
#define J QUAMO_SMPL_JOINTS

typedef struct {
    uint64_t key;
    uint32_t track;
    int64_t stamp_ns;
    uint64_t seq;         /* truth seq: consecutive frames for Accel */
    double pos[J][3];     /* global, mm */
} s_truth;

typedef struct {
    uint64_t key;
    uint32_t track;
    int used;
    quamo_metrics_stream hist;
} s_stream;

typedef struct {
    int used, kind;
    quamo_track_frame frame;
} s_pending;

/* Live and offline output of one input frame. */
typedef struct {
    uint64_t key;
    uint32_t track;
    int64_t stamp_ns;
    int have_live, have_offline;
    float live[100], offline[100];
} s_pair;

struct quamo_compare {
    s_truth truth[S_RING];
    size_t truth_next, truth_count;
    int64_t last_truth_stamp;
    s_stream streams[2][S_STREAMS];
    s_pending pending[S_PENDING];
    size_t pending_next;
    quamo_compare_summary sum;
    quamo_tracks *offline;
    s_pair pairs[S_RING];
    size_t pair_next;
    struct {
        uint64_t key;
        uint32_t track;
        int late;
    } joined[S_STREAMS];
    int n_joined;
};

quamo_compare *quamo_compare_new(quamo_tracks *offline)
{
    quamo_compare *c = calloc(1, sizeof *c);
    if (c)
        c->offline = offline;
    return c;
}

void quamo_compare_destroy(quamo_compare **self_p)
{
    if (!self_p || !*self_p)
        return;
    free(*self_p);
    *self_p = NULL;
}

static void s_positions_mm(const quamo_pose *pose, double out[J][3])
{
    quamo_smpl_fk(NULL, pose, out, NULL);
    for (int j = 0; j < J; j++)
        for (int k = 0; k < 3; k++)
            out[j][k] *= 1000.0;
}

static const s_truth *s_find_truth(const quamo_compare *c, uint64_t key, uint32_t track, int64_t stamp)
{
    for (size_t n = 0; n < c->truth_count; n++) {
        const s_truth *t = &c->truth[(c->truth_next + S_RING - 1 - n) % S_RING];
        if (t->stamp_ns == stamp && t->track == track && t->key == key)
            return t;
    }
    return NULL;
}

static s_stream *s_stream_of(quamo_compare *c, int kind, uint64_t key, uint32_t track)
{
    s_stream *free_slot = NULL, *v = c->streams[kind];
    for (int i = 0; i < S_STREAMS; i++) {
        if (v[i].used && v[i].key == key && v[i].track == track)
            return &v[i];
        if (!v[i].used && !free_slot)
            free_slot = &v[i];
    }
    if (!free_slot)
        return NULL;
    memset(free_slot, 0, sizeof *free_slot);
    free_slot->used = 1;
    free_slot->key = key;
    free_slot->track = track;
    return free_slot;
}

static void s_add(quamo_compare *c, int kind, const quamo_track_frame *f)
{
    const s_truth *t = s_find_truth(c, f->source_key, f->track_id, f->stamp_ns);
    if (!t) {
        s_pending *p = &c->pending[c->pending_next];
        c->pending_next = (c->pending_next + 1) % S_PENDING;
        if (p->used)
            c->sum.unmatched[p->kind]++;
        *p = (s_pending){1, kind, *f};
        return;
    }
    double est[J][3];
    s_positions_mm(&f->pose, est);
    s_stream *s = s_stream_of(c, kind, f->source_key, f->track_id);
    quamo_metrics_stream none; /* no slot left: MPJPE only */
    quamo_metrics_stream_reset(&none);
    if (quamo_metrics_stream_add(&c->sum.metrics[kind], s ? &s->hist : &none, (const double (*)[3])t->pos,
                                 (const double (*)[3])est, (long)t->seq) != 0) {
        c->sum.unmatched[kind]++;
        return;
    }
    int64_t *first = &c->sum.paired_first_ns[kind], *last = &c->sum.paired_last_ns[kind];
    if (!*first || f->stamp_ns < *first) *first = f->stamp_ns;
    if (!*last || f->stamp_ns > *last) *last = f->stamp_ns;
}

void quamo_compare_truth(quamo_compare *c, const quamo_track_frame *f)
{
    c->sum.received[2]++;
    s_truth *t = &c->truth[c->truth_next];
    c->truth_next = (c->truth_next + 1) % S_RING;
    if (c->truth_count < S_RING)
        c->truth_count++;
    t->key = f->source_key;
    t->track = f->track_id;
    if (t->track == 0 && c->last_truth_stamp && f->stamp_ns > c->last_truth_stamp)
        c->sum.rate_hz = 1e9 / (double)(f->stamp_ns - c->last_truth_stamp);
    if (t->track == 0)
        c->last_truth_stamp = f->stamp_ns;
    t->stamp_ns = f->stamp_ns;
    t->seq = f->seq;
    s_positions_mm(&f->pose, t->pos);
    for (size_t i = 0; i < S_PENDING; i++) {
        s_pending *p = &c->pending[i];
        if (p->used && p->frame.stamp_ns == t->stamp_ns && p->frame.track_id == t->track &&
            p->frame.source_key == t->key) {
            p->used = 0;
            s_add(c, p->kind, &p->frame);
        }
    }
}

static s_pair *s_pair_of(quamo_compare *c, const quamo_track_frame *f)
{
    for (size_t n = 0; n < S_RING; n++) {
        s_pair *p = &c->pairs[(c->pair_next + S_RING - 1 - n) % S_RING];
        if ((p->have_live || p->have_offline) && p->stamp_ns == f->stamp_ns &&
            p->track == f->track_id && p->key == f->source_key)
            return p;
    }
    s_pair *p = &c->pairs[c->pair_next];
    if (p->have_live && !p->have_offline)
        c->sum.unpaired_live++;
    c->pair_next = (c->pair_next + 1) % S_RING;
    memset(p, 0, sizeof *p);
    p->key = f->source_key;
    p->track = f->track_id;
    p->stamp_ns = f->stamp_ns;
    return p;
}

static void s_pose_floats(const quamo_pose *pose, float out[100])
{
    for (int j = 0; j < J; j++)
        for (int k = 0; k < 4; k++)
            out[4 * j + k] = (float)pose->rot[j][k];
    for (int k = 0; k < 3; k++)
        out[96 + k] = (float)pose->root[k];
    out[99] = 0;
}

static void s_pair_check(quamo_compare *c, s_pair *p)
{
    if (!p->have_live || !p->have_offline)
        return;
    c->sum.compared++;
    if (memcmp(p->live, p->offline, sizeof p->live) != 0)
        c->sum.mismatched++;
    p->have_live = p->have_offline = 0;
}

/* The replay of one raw frame; returns 1 for a track first seen after its start. */
static int s_replay(quamo_compare *c, const quamo_track_frame *f)
{
    int j, late_now = 0;
    for (j = 0; j < c->n_joined; j++)
        if (c->joined[j].key == f->source_key && c->joined[j].track == f->track_id)
            break;
    if (j == c->n_joined && j < S_STREAMS) {
        c->joined[j].key = f->source_key;
        c->joined[j].track = f->track_id;
        c->joined[j].late = late_now = f->seq != 0;
        c->n_joined++;
    }
    if (j == S_STREAMS || c->joined[j].late) {
        c->sum.offline_skipped++;
        return late_now;
    }
    quamo_pose out;
    /* no arrival clock (now 0): exactly the node's track manager */
    if (quamo_tracks_push(c->offline, f, 0, &out, NULL) != QUAMO_OK) {
        c->sum.offline_rejected++;
        return 0;
    }
    s_pair *p = s_pair_of(c, f);
    s_pose_floats(&out, p->offline);
    p->have_offline = 1;
    s_pair_check(c, p);
    return 0;
}

int quamo_compare_estimate(quamo_compare *c, quamo_compare_kind kind, const quamo_track_frame *f)
{
    c->sum.received[kind]++;
    s_add(c, kind, f);
    if (!c->offline)
        return 0;
    if (kind == QUAMO_COMPARE_RAW)
        return s_replay(c, f);
    s_pair *p = s_pair_of(c, f);
    s_pose_floats(&f->pose, p->live);
    p->have_live = 1;
    s_pair_check(c, p);
    return 0;
}

void quamo_compare_summary_get(const quamo_compare *c, quamo_compare_summary *out)
{
    *out = c->sum;
    for (size_t i = 0; i < S_PENDING; i++)
        if (c->pending[i].used)
            out->unmatched[c->pending[i].kind]++;
}

/* MPJPE and Accel of both kinds: raw MPJPE, raw Accel, filtered MPJPE, filtered Accel. */
static void s_figures(const quamo_compare_summary *s, double v[4])
{
    for (int k = 0; k < 2; k++) {
        quamo_metrics_result r;
        quamo_metrics_finish(&s->metrics[k], &r);
        v[2 * k] = r.mpjpe_mm;
        v[2 * k + 1] = r.accel_mm_f2;
    }
}

void quamo_compare_format_line(const quamo_compare *c, double t_s, char *buf, size_t size)
{
    quamo_compare_summary s;
    quamo_compare_summary_get(c, &s);
    unsigned long long nr = s.received[0], nf = s.received[1], nt = s.received[2];
    if (!s.metrics[0].frames && !s.metrics[1].frames) { /* nothing paired yet: no NaNs */
        snprintf(buf, size, "t=%5.1f s  waiting for frames paired with the truth | frames raw %llu "
                            "filtered %llu truth %llu", t_s, nr, nf, nt);
        return;
    }
    double v[4];
    s_figures(&s, v);
    char f[4][16]; /* a side with no paired frame yet reads "-", not nan */
    for (int k = 0; k < 4; k++) {
        if (isfinite(v[k]))
            snprintf(f[k], sizeof f[k], "%.*f", k % 2 ? 2 : 1, v[k]);
        else
            snprintf(f[k], sizeof f[k], "-");
    }
    snprintf(buf, size, "t=%5.1f s  raw: MPJPE %6s mm  Accel %6s mm/f^2 | filtered: MPJPE %6s mm  "
                        "Accel %6s mm/f^2 | frames raw %llu filtered %llu truth %llu",
             t_s, f[0], f[1], f[2], f[3], nr, nf, nt);
}

int quamo_compare_format_summary(const quamo_compare *c, char *buf, size_t size)
{
    quamo_compare_summary s;
    quamo_compare_summary_get(c, &s);
    int raw = s.metrics[0].frames > 0, filtered = s.metrics[1].frames > 0;
    if (!raw || !filtered) {
        snprintf(buf, size, "%s", !raw && !filtered ? "nothing paired"
                                  : !raw            ? "no raw frame paired"
                                                    : "no filtered frame paired, is a filter running?");
        return -1;
    }
    double v[4];
    s_figures(&s, v);
    int n = snprintf(buf, size, "summary at %.0f Hz: raw MPJPE %.1f mm, Accel %.2f mm/f^2 -> "
                                "filtered MPJPE %.1f mm, Accel %.2f mm/f^2",
                     s.rate_hz, v[0], v[1], v[2], v[3]);
    if (c->offline && n > 0 && (size_t)n < size)
        snprintf(buf + n, size - (size_t)n, "; live = offline: %llu of %llu frames bit-identical",
                 (unsigned long long)(s.compared - s.mismatched), (unsigned long long)s.compared);
    return 0;
}

static void s_json_num(FILE *f, const char *name, double v)
{
    if (isfinite(v))
        fprintf(f, ",\"%s\":%.6g", name, v);
    else
        fprintf(f, ",\"%s\":null", name);
}

quamo_err quamo_compare_write_json(const quamo_compare *c, const char *path, const char *extra)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return quamo_fail(QUAMO_ERR_IO, "%s: %s", path, strerror(errno));
    quamo_compare_summary s;
    quamo_compare_summary_get(c, &s);
    double v[4];
    s_figures(&s, v);
    fprintf(f, "{\"raw_frames\":%llu,\"filtered_frames\":%llu,\"truth_frames\":%llu",
            (unsigned long long)s.received[0], (unsigned long long)s.received[1],
            (unsigned long long)s.received[2]);
    s_json_num(f, "rate_hz", s.rate_hz);
    static const char *const names[4] = {"raw_mpjpe_mm", "raw_accel_mm_f2", "filtered_mpjpe_mm",
                                         "filtered_accel_mm_f2"};
    for (int k = 0; k < 4; k++)
        s_json_num(f, names[k], v[k]);
    fprintf(f, ",\"raw_unmatched\":%llu,\"filtered_unmatched\":%llu",
            (unsigned long long)s.unmatched[0], (unsigned long long)s.unmatched[1]);
    fprintf(f, ",\"raw_paired_stamps_ns\":[%lld,%lld],\"filtered_paired_stamps_ns\":[%lld,%lld]",
            (long long)s.paired_first_ns[0], (long long)s.paired_last_ns[0],
            (long long)s.paired_first_ns[1], (long long)s.paired_last_ns[1]);
    if (c->offline)
        fprintf(f, ",\"offline_compared\":%llu,\"offline_mismatched\":%llu,"
                   "\"offline_rejected\":%llu,\"offline_skipped_late_join\":%llu",
                (unsigned long long)s.compared, (unsigned long long)s.mismatched,
                (unsigned long long)s.offline_rejected, (unsigned long long)s.offline_skipped);
    fprintf(f, "%s}\n", extra ? extra : "");
    return fclose(f) == 0 ? QUAMO_OK : quamo_fail(QUAMO_ERR_IO, "%s: write failed", path);
}
