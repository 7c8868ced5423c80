/* embed.c — the embedding API (quamo/embed.h): quamo-filter's track manager behind a
 * pose-in, pose-out face, and fixed-gain filtering of skeletons other than SMPL-24. */
#include "quamo/embed.h"
#include "quamo/tuned_defaults.h"

#include "quamo/common.h"
#include "quamo/filter.h"
#include "quamo/pipeline.h"
#include "quamo/posecsv.h"
#include "quamo/tracks.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define J QUAMO_SMPL_JOINTS

struct quamo_stream {
    int joints;
    quamo_pipeline_tracks *smpl; /* SMPL-24: what quamo-filter runs */
    uint64_t seq;
    /* any other skeleton: ceil(joints / 24) filter states of 24 slots, one gain set */
    quamo_filter_state *states;
    int n_states;
    quamo_gains gains;
    quamo_filter_config cfg;
    int have_last;         /* 0 = no frame yet (or since a reset) */
    int64_t last_stamp_ns;
    quamo_pose *ref, *out;  /* n_states scratch poses */
};

void quamo_stream_options_default(quamo_stream_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->joints = QUAMO_STREAM_SMPL_JOINTS;
    opt->gains = QUAMO_STREAM_LEARNED;
}

/* Every joint's row the mean of the tuned fixed gains over SMPL's body joints 1..23 (the
 * global orientation's row is the pelvis's own); the root row kept. */
static quamo_err s_generic_gains(quamo_gains *g)
{
    quamo_gains tuned;
    quamo_err err = quamo_pipeline_gains("fixed", &tuned);
    if (err != QUAMO_OK) return err;
    *g = tuned;
    for (int a = 0; a < 3; a++) {
        double kp = 0, kd = 0, ka = 0;
        for (int j = 1; j < J; j++) {
            kp += tuned.kp[j][a];
            kd += tuned.kd[j][a];
            ka += tuned.ka[j][a];
        }
        for (int j = 0; j < J; j++) {
            g->kp[j][a] = kp / (J - 1);
            g->kd[j][a] = kd / (J - 1);
            g->ka[j][a] = ka / (J - 1);
            g->bias[j][a] = 0.0;
        }
    }
    return QUAMO_OK;
}

static quamo_err s_new_generic(quamo_stream *self)
{
    self->n_states = (self->joints + J - 1) / J;
    self->states = calloc((size_t)self->n_states, sizeof *self->states);
    self->ref = calloc((size_t)self->n_states, sizeof *self->ref);
    self->out = calloc((size_t)self->n_states, sizeof *self->out);
    if (!self->states || !self->ref || !self->out)
        return quamo_fail(QUAMO_ERR_NOMEM, "stream: out of memory for %d joints", self->joints);
    for (int k = 0; k < self->n_states; k++) {
        quamo_filter_reset(&self->states[k]);
        for (int j = 0; j < J; j++) self->ref[k].rot[j][0] = 1.0; /* unused slots: identity */
    }
    quamo_filter_config_default(&self->cfg);
    quamo_gain_groups_config(&quamo_tuned.fixed, &self->cfg);
    return s_generic_gains(&self->gains);
}

quamo_stream *quamo_stream_new(const quamo_stream_options *opt)
{
    quamo_stream_options def;
    if (!opt) {
        quamo_stream_options_default(&def);
        opt = &def;
    }
    if (opt->joints < 1 || opt->joints > QUAMO_STREAM_MAX_JOINTS) {
        quamo_fail(QUAMO_ERR_INVALID, "stream: %d joints: expected 1..%d", opt->joints,
                   QUAMO_STREAM_MAX_JOINTS);
        return NULL;
    }
    if (opt->gains != QUAMO_STREAM_LEARNED && opt->gains != QUAMO_STREAM_FIXED) {
        quamo_fail(QUAMO_ERR_INVALID, "stream: gains %d: expected QUAMO_STREAM_LEARNED or "
                   "QUAMO_STREAM_FIXED", (int)opt->gains);
        return NULL;
    }
    const int smpl = opt->joints == J;
    if (!smpl && (opt->gains == QUAMO_STREAM_LEARNED || opt->weights)) {
        quamo_fail(QUAMO_ERR_INVALID, "stream: learned gains need SMPL-24 (%d joints given): "
                   "take QUAMO_STREAM_FIXED for another skeleton", opt->joints);
        return NULL;
    }
    if (opt->gains == QUAMO_STREAM_FIXED && opt->weights) {
        quamo_fail(QUAMO_ERR_INVALID, "stream: a weights file has no effect with fixed gains");
        return NULL;
    }
    quamo_stream *self = calloc(1, sizeof *self);
    if (!self) {
        quamo_fail(QUAMO_ERR_NOMEM, "stream: out of memory");
        return NULL;
    }
    self->joints = opt->joints;
    if (smpl) {
        quamo_tracks_config cfg;
        quamo_tracks_config_default(&cfg);
        cfg.capacity = 1;
        cfg.gap_timeout_s = QUAMO_STREAM_GAP_S;
        self->smpl = quamo_pipeline_tracks_new(
            opt->gains == QUAMO_STREAM_LEARNED ? "learned" : "fixed", opt->weights, &cfg);
        if (self->smpl) return self;
    } else if (s_new_generic(self) == QUAMO_OK) {
        return self;
    }
    quamo_stream_destroy(&self);
    return NULL;
}

void quamo_stream_destroy(quamo_stream **self_p)
{
    if (!self_p || !*self_p) return;
    quamo_stream *self = *self_p;
    quamo_pipeline_tracks_destroy(&self->smpl);
    free(self->states);
    free(self->ref);
    free(self->out);
    free(self);
    *self_p = NULL;
}

static int s_step_smpl(quamo_stream *self, const double *rot, const double root[3],
                       int64_t stamp_ns, double *out_rot, double out_root[3])
{
    quamo_track_frame f;
    memset(&f, 0, sizeof f);
    f.seq = self->seq;
    f.stamp_ns = stamp_ns + 1; /* the track manager takes stamps > 0; only differences count */
    memcpy(f.pose.root, root, sizeof f.pose.root);
    memcpy(f.pose.rot, rot, sizeof f.pose.rot);
    quamo_pose out;
    quamo_track_result res;
    quamo_err err = quamo_tracks_push(self->smpl->tracks, &f, 0, &out, &res);
    if (err != QUAMO_OK)
        return quamo_fail(err, "stream: frame at %lld ns %s", (long long)stamp_ns,
                          quamo_track_event_name(res.outcome));
    self->seq++;
    if (out_rot) memcpy(out_rot, out.rot, sizeof out.rot);
    if (out_root) memcpy(out_root, out.root, sizeof out.root);
    return QUAMO_OK;
}

/* Checks and renormalizes the frame into self->ref (as the track manager does). */
static int s_load_generic(quamo_stream *self, const double *rot, const double root[3],
                          int64_t stamp_ns)
{
    for (int k = 0; k < 3; k++)
        if (!isfinite(root[k]))
            return quamo_fail(QUAMO_ERR_INVALID, "stream: frame at %lld ns: root[%d] is %g",
                              (long long)stamp_ns, k, root[k]);
    for (int i = 0; i < self->joints; i++) {
        const double *q = rot + 4 * i;
        double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (!isfinite(n) || n < 1e-6 || fabs(n - 1.0) >= 1e-3)
            return quamo_fail(QUAMO_ERR_INVALID, "stream: frame at %lld ns: joint %d quaternion "
                              "norm %g: expected a unit quaternion", (long long)stamp_ns, i, n);
        for (int c = 0; c < 4; c++) self->ref[i / J].rot[i % J][c] = q[c] / n;
    }
    memcpy(self->ref[0].root, root, sizeof self->ref[0].root);
    return QUAMO_OK;
}

static int s_step_generic(quamo_stream *self, const double *rot, const double root[3],
                          int64_t stamp_ns, double *out_rot, double out_root[3])
{
    if (self->have_last && stamp_ns <= self->last_stamp_ns)
        return quamo_fail(QUAMO_ERR_AGAIN, "stream: frame at %lld ns %s", (long long)stamp_ns,
                          stamp_ns == self->last_stamp_ns ? "drop_duplicate"
                                                          : "drop_out_of_order");
    int err = s_load_generic(self, rot, root, stamp_ns);
    if (err != QUAMO_OK) return err;
    double dt = self->have_last ? (double)(stamp_ns - self->last_stamp_ns) * 1e-9 : 0.0;
    if (dt > QUAMO_STREAM_GAP_S) dt = 0.0; /* a gap: start again at this frame */
    for (int k = 0; k < self->n_states; k++) {
        if (dt == 0.0) quamo_filter_reset(&self->states[k]);
        err = quamo_filter_step(&self->states[k], &self->ref[k], &self->gains,
                                dt > 0 ? dt : 1.0, &self->cfg, &self->out[k]);
        if (err != QUAMO_OK) return err;
    }
    self->last_stamp_ns = stamp_ns;
    self->have_last = 1;
    for (int i = 0; out_rot && i < self->joints; i++)
        memcpy(out_rot + 4 * i, self->out[i / J].rot[i % J], 4 * sizeof(double));
    if (out_root) memcpy(out_root, self->out[0].root, 3 * sizeof(double));
    return QUAMO_OK;
}

int quamo_stream_step(quamo_stream *self, const double *rot, const double root[3],
                      int64_t stamp_ns, double *out_rot, double out_root[3])
{
    if (!self || !rot || !root) return quamo_fail(QUAMO_ERR_INVALID, "stream: step: NULL argument");
    if (stamp_ns < 0 || stamp_ns == INT64_MAX)
        return quamo_fail(QUAMO_ERR_INVALID, "stream: stamp %lld ns: expected >= 0",
                          (long long)stamp_ns);
    return self->smpl ? s_step_smpl(self, rot, root, stamp_ns, out_rot, out_root)
                      : s_step_generic(self, rot, root, stamp_ns, out_rot, out_root);
}

int quamo_stream_velocity(const quamo_stream *self, double *omega, double root_velocity[3])
{
    if (!self) return quamo_fail(QUAMO_ERR_INVALID, "stream: velocity: NULL stream");
    if (self->smpl) {
        const quamo_filter_state *st = quamo_tracks_state(self->smpl->tracks, 0);
        if (!st || !st->initialized)
            return quamo_fail(QUAMO_ERR_AGAIN, "stream: no frame filtered yet");
        if (omega) memcpy(omega, st->omega, sizeof st->omega);
        if (root_velocity) memcpy(root_velocity, st->v, sizeof st->v);
        return QUAMO_OK;
    }
    if (!self->have_last) return quamo_fail(QUAMO_ERR_AGAIN, "stream: no frame filtered yet");
    for (int i = 0; omega && i < self->joints; i++)
        memcpy(omega + 3 * i, self->states[i / J].omega[i % J], 3 * sizeof(double));
    if (root_velocity) memcpy(root_velocity, self->states[0].v, 3 * sizeof(double));
    return QUAMO_OK;
}

int quamo_stream_joints(const quamo_stream *self)
{
    return self ? self->joints : 0;
}

void quamo_stream_reset(quamo_stream *self)
{
    if (!self) return;
    if (self->smpl) {
        quamo_tracks_clear(self->smpl->tracks);
        self->seq = 0;
        return;
    }
    for (int k = 0; k < self->n_states; k++) quamo_filter_reset(&self->states[k]);
    self->have_last = 0;
}

const char *quamo_stream_version(void)
{
    return quamo_version();
}

const char *quamo_stream_last_error(void)
{
    return quamo_last_error();
}

int quamo_stream_filter_csv(const quamo_stream_options *opt, const char *in_path,
                            const char *out_path, long *dropped)
{
    if (dropped) *dropped = 0;
    if (!in_path || !out_path) return quamo_fail(QUAMO_ERR_INVALID, "stream: csv: NULL path");
    quamo_err err = quamo_path_check_new_output(in_path, out_path);
    if (err != QUAMO_OK) return err;
    quamo_stream_options o;
    if (opt) o = *opt; else quamo_stream_options_default(&o);
    o.joints = J;
    quamo_clip *clip = quamo_posecsv_read(in_path);
    if (!clip) return QUAMO_ERR_PARSE; /* quamo_last_error names file, line and column */
    quamo_stream *s = quamo_stream_new(&o);
    if (!s) err = QUAMO_ERR_INVALID;
    for (int t = 0; s && t < clip->frames; t++) {
        quamo_pose *p = &clip->poses[t];
        int64_t stamp = (int64_t)llround(clip->time_s[t] * 1e9);
        int e = quamo_stream_step(s, &p->rot[0][0], p->root, stamp, &p->rot[0][0], p->root);
        clip->present[t] = e == QUAMO_OK;
        if (e != QUAMO_OK && dropped) ++*dropped;
    }
    if (err == QUAMO_OK) err = quamo_posecsv_write(clip, out_path);
    quamo_stream_destroy(&s);
    quamo_clip_destroy(&clip);
    return err;
}
