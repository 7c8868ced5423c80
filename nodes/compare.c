/* quamo-compare: the live demo's consumer. Joins pose/raw and pose/filtered with pose/truth by
 * (source, track, stamp) and prints the running MPJPE and Accel of each against the truth;
 * optionally re-runs the filter offline on the received raw frames and checks that the live
 * output is bit-identical; reports the filter's last diagnostics counters. */
#include "quamo/cli.h"
#include "quamo/gains.h"
#include "quamo/learn.h"
#include "quamo/msg.h"
#include "quamo/pipeline.h"
#include "quamo/tracks.h"
#include "quamo/transport.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "quamo-compare"

static const char s_about[] =
    "Subscribes to the raw, filtered and truth pose topics, pairs every estimate with the truth\n"
    "frame of the same source, track and stamp_ns, and prints once per period the running\n"
    "MPJPE (root-relative, mm) and Accel (mm/frame^2 at the stream's rate) of raw and filtered.\n"
    "Stops after --duration or on SIGINT/SIGTERM, then prints a summary; exits 1 (one line\n"
    "on stderr, no summary) when no raw or no filtered frame was ever paired with the truth.";

typedef struct {
    const char *sub_url, *raw, *filtered, *truth, *diag, *json, *gains;
    double duration, period, gap_timeout;
    int check_offline;
} s_options;

static int s_parse_args(int argc, char **argv, s_options *o)
{
    *o = (s_options){.raw = "pose/raw", .filtered = "pose/filtered", .truth = "pose/truth",
                     .diag = "diagnostics/filter", .period = 1, .gap_timeout = 0.5,
                     .gains = "learned"};
    int gains_k = 0, rc;
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_ENDPOINT("--sub", &o->sub_url,
                               "endpoints to connect to, comma-separated (e.g. the player's and\n"
                               "the filter's publishers)",
                               .required = 1),
        QUAMO_CLI_OPT_STRING("--raw", &o->raw, "T", "topic of the noisy poses"),
        QUAMO_CLI_OPT_STRING("--filtered", &o->filtered, "T", "topic of the filtered poses"),
        QUAMO_CLI_OPT_STRING("--truth", &o->truth, "T", "topic of the ground truth"),
        QUAMO_CLI_OPT_STRING("--diagnostics", &o->diag, "T", "the filter's diagnostics topic"),
        QUAMO_CLI_OPT_DOUBLE("--duration", &o->duration, 0.001, 1e7, "S", "stop after S seconds",
                             .def = "until SIGINT"),
        QUAMO_CLI_OPT_DOUBLE("--period", &o->period, 0, 3600, "S",
                             "print every S seconds (0 = only the summary)"),
        QUAMO_CLI_OPT_FLAG("--check-offline", &o->check_offline,
                           "re-filter the received raw frames here (same code, stamps -> same dt)\n"
                           "and count live frames that differ in any bit (tracks whose first raw\n"
                           "frame seen here is not seq 0 are skipped: joined after their start)"),
        QUAMO_CLI_OPT_DOUBLE("--gap-timeout", &o->gap_timeout, 1e-3, QUAMO_FILTER_MAX_DT_S, "S",
                             "the filter's --gap-timeout, for --check-offline"),
        QUAMO_CLI_OPT_CHOICE("--gains", &gains_k, quamo_cli_gain_names, "G",
                             "the filter's --gains, for --check-offline"),
        QUAMO_CLI_OPT_STRING("--json", &o->json, "FILE",
                             "write the summary as one JSON object to FILE"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_NEEDS, "--gap-timeout", "--check-offline", NULL},
        {QUAMO_CLI_NEEDS, "--gains", "--check-offline", NULL},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG, .usage = "--sub URL [options]", .about = s_about, .opts = opts, .rels = rels};
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) {
        if (rc == 0) exit(0);
        return rc;
    }
    o->gains = quamo_cli_gain_names[gains_k];
    return 0;
}

/* ---- truth frames by (key, track, stamp), most recent first ---- */

#define S_RING 1024
#define S_STREAMS 64

typedef struct {
    uint64_t key;
    uint32_t track;
    int64_t stamp_ns;
    uint64_t seq;                         /* truth seq: consecutive frames for Accel */
    double pos[QUAMO_SMPL_JOINTS][3];     /* root-relative, mm */
} s_truth;

/* Running metrics of one estimate stream (raw or filtered). */
typedef struct {
    uint64_t key;
    uint32_t track;
    int used, n_hist;
    uint64_t seq_hist[2];                 /* truth seqs of the last two frames */
    double est_hist[2][QUAMO_SMPL_JOINTS][3], gt_hist[2][QUAMO_SMPL_JOINTS][3];
} s_stream;

typedef struct {
    double mpjpe_sum, accel_sum;
    uint64_t frames, accel_frames, unmatched;
    s_stream streams[S_STREAMS];
} s_metric;

/* Estimates that arrived before their truth frame (another connection may overtake). */
#define S_PENDING 64
typedef struct {
    int used;
    int filtered;
    quamo_pose_input in;
} s_pending;

/* Offline replay entries: live and offline output of one input frame. */
typedef struct {
    uint64_t key;
    uint32_t track;
    int64_t stamp_ns;
    int have_live, have_offline;
    float live[100], offline[100];
} s_pair;

typedef struct {
    s_options opt;
    quamo_sub *sub;
    quamo_arena *arena;
    s_truth truth[S_RING];
    size_t truth_next, truth_count;
    s_metric raw, filt;
    s_pending pending[S_PENDING];
    size_t pending_next;
    uint64_t n_truth, n_raw, n_filt, n_diag, n_bad;
    double rate_hz_est;
    int64_t last_truth_stamp;
    /* offline check */
    quamo_tracks *tracks;
    quamo_gains gains;
    quamo_learn_model *model;   /* --gains learned */
    quamo_learn_runner *runner;
    s_pair pairs[S_RING];
    size_t pair_next;
    uint64_t compared, mismatched, unpaired_live, offline_rejected, offline_skipped;
    /* streams whose first raw frame seen here was not seq 0: this consumer joined after the
     * filter had started the track, so an offline replay cannot reproduce it */
    struct {
        uint64_t key;
        uint32_t track;
        int late;
    } joined[S_STREAMS];
    int n_joined;
    /* the filter's last diagnostics */
    char diag_json[8192];
} s_cmp;

static void s_positions_mm(const quamo_pose *pose, double out[QUAMO_SMPL_JOINTS][3])
{
    double p[QUAMO_SMPL_JOINTS][3];
    quamo_smpl_fk(NULL, pose, p, NULL);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 3; k++) out[j][k] = 1000.0 * (p[j][k] - p[0][k]);
}

static const s_truth *s_find_truth(const s_cmp *c, uint64_t key, uint32_t track, int64_t stamp)
{
    for (size_t n = 0; n < c->truth_count; n++) {
        const s_truth *t = &c->truth[(c->truth_next + S_RING - 1 - n) % S_RING];
        if (t->stamp_ns == stamp && t->track == track && t->key == key) return t;
    }
    return NULL;
}

static s_stream *s_stream_of(s_metric *m, uint64_t key, uint32_t track)
{
    s_stream *free_slot = NULL;
    for (int i = 0; i < S_STREAMS; i++) {
        if (m->streams[i].used && m->streams[i].key == key && m->streams[i].track == track)
            return &m->streams[i];
        if (!m->streams[i].used && !free_slot) free_slot = &m->streams[i];
    }
    if (!free_slot) return NULL;
    memset(free_slot, 0, sizeof *free_slot);
    free_slot->used = 1;
    free_slot->key = key;
    free_slot->track = track;
    return free_slot;
}

static void s_add_estimate(s_cmp *c, s_metric *m, const quamo_pose_input *in)
{
    const s_truth *t = s_find_truth(c, in->frame.source_key, in->frame.track_id,
                                    in->frame.stamp_ns);
    if (!t) {
        s_pending *p = &c->pending[c->pending_next];
        c->pending_next = (c->pending_next + 1) % S_PENDING;
        if (p->used) (p->filtered ? &c->filt : &c->raw)->unmatched++;
        p->used = 1;
        p->filtered = m == &c->filt;
        p->in = *in;
        return;
    }
    double est[QUAMO_SMPL_JOINTS][3];
    s_positions_mm(&in->frame.pose, est);
    double e = 0;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        double d[3] = {est[j][0] - t->pos[j][0], est[j][1] - t->pos[j][1],
                       est[j][2] - t->pos[j][2]};
        e += sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    }
    if (!isfinite(e)) {
        m->unmatched++;
        return;
    }
    m->mpjpe_sum += e / QUAMO_SMPL_JOINTS;
    m->frames++;
    s_stream *s = s_stream_of(m, in->frame.source_key, in->frame.track_id);
    if (!s) return;
    if (s->n_hist == 2 && s->seq_hist[1] + 1 == t->seq && s->seq_hist[0] + 2 == t->seq) {
        double a = 0;
        for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
            double d2 = 0;
            for (int k = 0; k < 3; k++) {
                double ae = s->est_hist[0][j][k] - 2 * s->est_hist[1][j][k] + est[j][k];
                double ag = s->gt_hist[0][j][k] - 2 * s->gt_hist[1][j][k] + t->pos[j][k];
                d2 += (ae - ag) * (ae - ag);
            }
            a += sqrt(d2);
        }
        m->accel_sum += a / QUAMO_SMPL_JOINTS;
        m->accel_frames++;
    }
    if (s->n_hist == 2) {
        memcpy(s->est_hist[0], s->est_hist[1], sizeof s->est_hist[0]);
        memcpy(s->gt_hist[0], s->gt_hist[1], sizeof s->gt_hist[0]);
        s->seq_hist[0] = s->seq_hist[1];
    }
    int slot = s->n_hist == 2 ? 1 : s->n_hist++;
    memcpy(s->est_hist[slot], est, sizeof est);
    memcpy(s->gt_hist[slot], t->pos, sizeof t->pos);
    s->seq_hist[slot] = t->seq;
}

static s_pair *s_pair_of(s_cmp *c, const quamo_track_frame *f)
{
    for (size_t n = 0; n < S_RING; n++) {
        s_pair *p = &c->pairs[(c->pair_next + S_RING - 1 - n) % S_RING];
        if ((p->have_live || p->have_offline) && p->stamp_ns == f->stamp_ns &&
            p->track == f->track_id && p->key == f->source_key)
            return p;
    }
    s_pair *p = &c->pairs[c->pair_next];
    if (p->have_live && !p->have_offline) c->unpaired_live++;
    c->pair_next = (c->pair_next + 1) % S_RING;
    memset(p, 0, sizeof *p);
    p->key = f->source_key;
    p->track = f->track_id;
    p->stamp_ns = f->stamp_ns;
    return p;
}

static void s_pose_floats(const quamo_pose *pose, float out[100])
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        for (int k = 0; k < 4; k++) out[4 * j + k] = (float)pose->rot[j][k];
    for (int k = 0; k < 3; k++) out[96 + k] = (float)pose->root[k];
    out[99] = 0;
}

static void s_pair_check(s_cmp *c, s_pair *p)
{
    if (!p->have_live || !p->have_offline) return;
    c->compared++;
    if (memcmp(p->live, p->offline, sizeof p->live) != 0) c->mismatched++;
    p->have_live = p->have_offline = 0;
}

static void s_on_raw(s_cmp *c, const quamo_pose_input *in)
{
    c->n_raw++;
    s_add_estimate(c, &c->raw, in);
    if (!c->tracks) return;
    int j;
    for (j = 0; j < c->n_joined; j++)
        if (c->joined[j].key == in->frame.source_key && c->joined[j].track == in->frame.track_id)
            break;
    if (j == c->n_joined && j < S_STREAMS) {
        c->joined[j].key = in->frame.source_key;
        c->joined[j].track = in->frame.track_id;
        c->joined[j].late = in->frame.seq != 0;
        c->n_joined++;
        if (c->joined[j].late)
            fprintf(stderr, "quamo-compare: joined track %u at seq %llu, after its start: its "
                            "frames are not checked against the offline replay\n",
                    (unsigned)in->frame.track_id, (unsigned long long)in->frame.seq);
    }
    if (j == S_STREAMS || c->joined[j].late) {
        c->offline_skipped++;
        return;
    }
    quamo_pose out;
    /* offline: no arrival clock (now 0), exactly the node's decode and track manager */
    if (quamo_tracks_push(c->tracks, &in->frame, 0, &out, NULL) != QUAMO_OK) {
        c->offline_rejected++;
        return;
    }
    s_pair *p = s_pair_of(c, &in->frame);
    s_pose_floats(&out, p->offline);
    p->have_offline = 1;
    s_pair_check(c, p);
}

static void s_on_filtered(s_cmp *c, const quamo_pose_input *in)
{
    c->n_filt++;
    s_add_estimate(c, &c->filt, in);
    if (!c->tracks) return;
    s_pair *p = s_pair_of(c, &in->frame);
    s_pose_floats(&in->frame.pose, p->live);
    p->have_live = 1;
    s_pair_check(c, p);
}

static void s_on_truth(s_cmp *c, const quamo_pose_input *in)
{
    c->n_truth++;
    s_truth *t = &c->truth[c->truth_next];
    c->truth_next = (c->truth_next + 1) % S_RING;
    if (c->truth_count < S_RING) c->truth_count++;
    t->key = in->frame.source_key;
    t->track = in->frame.track_id;
    if (t->track == 0 && c->last_truth_stamp && in->frame.stamp_ns > c->last_truth_stamp)
        c->rate_hz_est = 1e9 / (double)(in->frame.stamp_ns - c->last_truth_stamp);
    if (t->track == 0) c->last_truth_stamp = in->frame.stamp_ns;
    t->stamp_ns = in->frame.stamp_ns;
    t->seq = in->frame.seq;
    s_positions_mm(&in->frame.pose, t->pos);
    for (size_t i = 0; i < S_PENDING; i++) {
        s_pending *p = &c->pending[i];
        if (p->used && p->in.frame.stamp_ns == t->stamp_ns && p->in.frame.track_id == t->track &&
            p->in.frame.source_key == t->key) {
            p->used = 0;
            s_add_estimate(c, p->filtered ? &c->filt : &c->raw, &p->in);
        }
    }
}

static void s_on_diag(s_cmp *c, const quamo_sub_msg *m)
{
    quamo_err err;
    Quamo__FilterDiagnostics *d = (Quamo__FilterDiagnostics *)quamo_msg_unpack(
        &quamo__filter_diagnostics__descriptor, c->arena, m->data, m->size, &err);
    if (!d) {
        c->n_bad++;
        return;
    }
    c->n_diag++;
    size_t len = 0;
    len += (size_t)snprintf(c->diag_json + len, sizeof c->diag_json - len,
                            "{\"frames_in\":%llu,\"frames_out\":%llu,\"tracks\":%zu,"
                            "\"processing_p50_ns\":%llu,\"processing_p99_ns\":%llu",
                            (unsigned long long)d->frames_in, (unsigned long long)d->frames_out,
                            d->n_tracks, (unsigned long long)d->processing_p50_ns,
                            (unsigned long long)d->processing_p99_ns);
    for (size_t i = 0; i < d->n_events && len < sizeof c->diag_json - 80; i++) {
        const char *name = d->events[i]->name ? d->events[i]->name : "";
        int ok = name[0] != 0;
        for (const char *p = name; *p; p++) ok &= (*p == '_' || (*p >= 'a' && *p <= 'z'));
        if (!ok || strlen(name) > 40) continue; /* names from the wire: print only sane ones */
        len += (size_t)snprintf(c->diag_json + len, sizeof c->diag_json - len, ",\"%s\":%llu",
                                name, (unsigned long long)d->events[i]->count);
    }
    if (len < sizeof c->diag_json - 2) snprintf(c->diag_json + len, sizeof c->diag_json - len, "}");
}

static double s_mean(double sum, uint64_t n)
{
    return n ? sum / (double)n : NAN;
}

/* v with the given decimals into dest (16 bytes), or "-" when v is not finite. */
static void s_fig(char dest[16], double v, int decimals)
{
    if (isfinite(v))
        snprintf(dest, 16, "%.*f", decimals, v);
    else
        snprintf(dest, 16, "-");
}

static void s_print(const s_cmp *c, double t_s)
{
    if (!c->raw.frames && !c->filt.frames) { /* nothing paired with the truth yet: no NaNs */
        printf("t=%5.1f s  waiting for frames paired with the truth | frames raw %llu filtered "
               "%llu truth %llu\n",
               t_s, (unsigned long long)c->n_raw, (unsigned long long)c->n_filt,
               (unsigned long long)c->n_truth);
        fflush(stdout);
        return;
    }
    char f[4][16]; /* a side with no paired frame yet reads "-", not nan */
    s_fig(f[0], s_mean(c->raw.mpjpe_sum, c->raw.frames), 1);
    s_fig(f[1], s_mean(c->raw.accel_sum, c->raw.accel_frames), 2);
    s_fig(f[2], s_mean(c->filt.mpjpe_sum, c->filt.frames), 1);
    s_fig(f[3], s_mean(c->filt.accel_sum, c->filt.accel_frames), 2);
    printf("t=%5.1f s  raw: MPJPE %6s mm  Accel %6s mm/f^2 | filtered: MPJPE %6s mm  "
           "Accel %6s mm/f^2 | frames raw %llu filtered %llu truth %llu\n",
           t_s, f[0], f[1], f[2], f[3], (unsigned long long)c->n_raw, (unsigned long long)c->n_filt,
           (unsigned long long)c->n_truth);
    fflush(stdout);
}

static void s_json_num(FILE *f, const char *name, double v)
{
    if (isfinite(v))
        fprintf(f, ",\"%s\":%.6g", name, v);
    else
        fprintf(f, ",\"%s\":null", name);
}

static int s_write_json(const s_cmp *c, const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "quamo-compare: --json %s: %s\n", path, strerror(errno));
        return -1;
    }
    fprintf(f, "{\"raw_frames\":%llu,\"filtered_frames\":%llu,\"truth_frames\":%llu,"
               "\"diagnostics_messages\":%llu,\"undecodable\":%llu",
            (unsigned long long)c->n_raw, (unsigned long long)c->n_filt,
            (unsigned long long)c->n_truth, (unsigned long long)c->n_diag,
            (unsigned long long)c->n_bad);
    s_json_num(f, "rate_hz", c->rate_hz_est);
    s_json_num(f, "raw_mpjpe_mm", s_mean(c->raw.mpjpe_sum, c->raw.frames));
    s_json_num(f, "raw_accel_mm_f2", s_mean(c->raw.accel_sum, c->raw.accel_frames));
    s_json_num(f, "filtered_mpjpe_mm", s_mean(c->filt.mpjpe_sum, c->filt.frames));
    s_json_num(f, "filtered_accel_mm_f2", s_mean(c->filt.accel_sum, c->filt.accel_frames));
    fprintf(f, ",\"raw_unmatched\":%llu,\"filtered_unmatched\":%llu",
            (unsigned long long)c->raw.unmatched, (unsigned long long)c->filt.unmatched);
    if (c->tracks)
        fprintf(f, ",\"offline_compared\":%llu,\"offline_mismatched\":%llu,"
                   "\"offline_rejected\":%llu,\"offline_skipped_late_join\":%llu",
                (unsigned long long)c->compared, (unsigned long long)c->mismatched,
                (unsigned long long)c->offline_rejected, (unsigned long long)c->offline_skipped);
    fprintf(f, ",\"diagnostics\":%s}\n", c->diag_json[0] ? c->diag_json : "null");
    return fclose(f) == 0 ? 0 : -1;
}

int main(int argc, char **argv)
{
    static s_cmp cmp;
    s_cmp *c = &cmp;
    if (s_parse_args(argc, argv, &c->opt) != 0) return 2;
    quamo_signal_install();
    int rc = 1;
    c->arena = quamo_arena_new(1 << 20);
    c->sub = quamo_sub_new(c->opt.sub_url);
    if (!c->arena || !c->sub) {
        fprintf(stderr, "quamo-compare: --sub %s: %s\n", c->opt.sub_url, quamo_last_error());
        goto done;
    }
    quamo_topic_opts topts;
    quamo_topic_opts_default(&topts);
    topts.queue_max = 10000;
    const char *topics[] = {c->opt.truth, c->opt.raw, c->opt.filtered, c->opt.diag};
    for (size_t i = 0; i < 4; i++)
        if (quamo_sub_subscribe(c->sub, topics[i], &topts) != QUAMO_OK) {
            fprintf(stderr, "quamo-compare: topic %s: %s\n", topics[i], quamo_last_error());
            goto done;
        }
    if (c->opt.check_offline) {
        quamo_tracks_config cfg;
        quamo_tracks_config_default(&cfg);
        cfg.gap_timeout_s = c->opt.gap_timeout;
        cfg.log_prefix = "quamo-compare (offline filter)";
        int learned = !strcmp(c->opt.gains, "learned");
        if (quamo_pipeline_gains(learned ? "fixed" : c->opt.gains, &c->gains) != 0) {
            fprintf(stderr, "quamo-compare: --gains %s: %s\n", c->opt.gains, quamo_last_error());
            goto done;
        }
        if (learned) { /* the same provider quamo-filter --gains learned uses */
            c->model = quamo_learn_model_load_default();
            c->runner = c->model ? quamo_learn_runner_new(c->model, 1) : NULL;
            if (!c->runner) {
                fprintf(stderr, "quamo-compare: --gains learned: %s\n", quamo_last_error());
                goto done;
            }
            c->tracks = quamo_tracks_new(&cfg, quamo_learn_tracks_gains, c->runner);
        } else {
            c->tracks = quamo_tracks_new(&cfg, quamo_tracks_fixed_gains, &c->gains);
        }
        if (!c->tracks) {
            fprintf(stderr, "quamo-compare: %s\n", quamo_last_error());
            goto done;
        }
    }
    int64_t start = quamo_clock_monotonic_ns();
    int64_t end = c->opt.duration > 0 ? start + (int64_t)(c->opt.duration * 1e9) : 0;
    int64_t period_ns = (int64_t)(c->opt.period * 1e9);
    int64_t next_print = start + period_ns;
    static quamo_pose_input in;
    while (!quamo_signal_stop_requested()) {
        int64_t now = quamo_clock_monotonic_ns();
        if (end && now >= end) break;
        if (period_ns > 0 && now >= next_print) {
            s_print(c, (double)(now - start) * 1e-9);
            next_print += period_ns;
        }
        quamo_sub_msg m;
        quamo_err err = quamo_sub_recv(c->sub, 50, &m);
        if (err == QUAMO_ERR_AGAIN) continue;
        if (err != QUAMO_OK) {
            fprintf(stderr, "quamo-compare: receive failed: %s\n", quamo_last_error());
            break;
        }
        if (!strcmp(m.topic, c->opt.diag)) {
            s_on_diag(c, &m);
            continue;
        }
        if (quamo_pipeline_decode(c->arena, m.data, m.size, 1 << 20, &in, NULL, 0) !=
            QUAMO_TRACK_FRAME_IN) {
            c->n_bad++;
            continue;
        }
        if (!strcmp(m.topic, c->opt.truth)) s_on_truth(c, &in);
        else if (!strcmp(m.topic, c->opt.raw)) s_on_raw(c, &in);
        else if (!strcmp(m.topic, c->opt.filtered)) s_on_filtered(c, &in);
    }
    for (size_t i = 0; i < S_PENDING; i++)
        if (c->pending[i].used) (c->pending[i].filtered ? &c->filt : &c->raw)->unmatched++;
    if (!c->raw.frames || !c->filt.frames) { /* no comparison to give: a summary would be NaN */
        fprintf(stderr,
                "quamo-compare: no frame was compared with the truth on --sub %s: %s "
                "(topics %s, %s with %s; received raw %llu, filtered %llu, truth %llu)\n",
                c->opt.sub_url,
                !c->raw.frames && !c->filt.frames ? "nothing paired"
                : !c->raw.frames                  ? "no raw frame paired"
                                 : "no filtered frame paired, is a filter running?",
                c->opt.raw, c->opt.filtered, c->opt.truth, (unsigned long long)c->n_raw,
                (unsigned long long)c->n_filt, (unsigned long long)c->n_truth);
        if (c->opt.json) s_write_json(c, c->opt.json); /* the counts, figures null */
        goto done;
    }
    s_print(c, (double)(quamo_clock_monotonic_ns() - start) * 1e-9);
    printf("summary at %.0f Hz: raw MPJPE %.1f mm, Accel %.2f mm/f^2 -> filtered MPJPE %.1f mm, "
           "Accel %.2f mm/f^2",
           c->rate_hz_est, s_mean(c->raw.mpjpe_sum, c->raw.frames),
           s_mean(c->raw.accel_sum, c->raw.accel_frames),
           s_mean(c->filt.mpjpe_sum, c->filt.frames),
           s_mean(c->filt.accel_sum, c->filt.accel_frames));
    if (c->tracks)
        printf("; live = offline: %llu of %llu frames bit-identical",
               (unsigned long long)(c->compared - c->mismatched), (unsigned long long)c->compared);
    printf("\n");
    rc = 0;
    if (c->opt.json && s_write_json(c, c->opt.json) != 0) rc = 1;
done:
    quamo_tracks_destroy(&c->tracks);
    quamo_learn_runner_destroy(&c->runner);
    quamo_learn_model_destroy(&c->model);
    quamo_sub_destroy(&c->sub);
    quamo_arena_destroy(&c->arena);
    quamo_transport_shutdown();
    return rc;
}
