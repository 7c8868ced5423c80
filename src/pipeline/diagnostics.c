/* A filter node's FilterDiagnostics and NodeStatus payloads. See include/quamo/diagnostics.h. */
#include "quamo/diagnostics.h"

#include "quamo/msg.h"
#include "quamo/quat.h"
#include "quamo/security.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define S_STATUS_MAX_BYTES 4096
#define S_GAIN_FLOATS (3 * QUAMO_GAIN_ROWS)
#define S_TRACK_FLOATS (4 * S_GAIN_FLOATS + 2 * QUAMO_SMPL_JOINTS) /* kp kd ka bias, error, kv */

static const char *const s_transport_names[QUAMO_DIAG_TRANSPORT_COUNT] = {
    "transport_malformed", "transport_oversized",   "transport_dropped",
    "transport_seq_gaps",  "transport_seq_missing", "transport_no_header"};

typedef struct {
    uint64_t key;
    char name[QUAMO_SOURCE_MAX];
} s_source;

struct quamo_diagnostics {
    char node[QUAMO_NODE_NAME_MAX];
    char gains_mode[16];
    quamo_gains default_gains;
    int max_tracks;
    uint64_t seq;              /* periods encoded */
    uint64_t rejected_at_last; /* frames_rejected at the previous period */
    s_source *sources;         /* 2 * max_tracks */
    int n_sources;
    uint64_t last_key;
    int has_last_key;
    /* message storage */
    Quamo__FilterDiagnostics diag;
    Quamo__Header diag_header;
    Quamo__RejectCount reject_msgs[QUAMO_REJECT_KINDS];
    Quamo__RejectCount *reject_ptrs[QUAMO_REJECT_KINDS];
    Quamo__EventCount event_msgs[QUAMO_DIAG_EVENT_COUNT];
    Quamo__EventCount *event_ptrs[QUAMO_DIAG_EVENT_COUNT];
    Quamo__TrackDiagnostics *track_msgs;
    Quamo__TrackDiagnostics **track_ptrs;
    float (*track_floats)[S_TRACK_FLOATS];
    char (*track_sources)[QUAMO_SOURCE_MAX];
    uint8_t *diag_buf;
    uint8_t status_buf[S_STATUS_MAX_BYTES];
};

const char *quamo_diagnostics_event_name(int i)
{
    if (i >= 0 && i < QUAMO_TRACK_EVENT_COUNT) return quamo_track_event_name((quamo_track_event)i);
    if (i >= QUAMO_TRACK_EVENT_COUNT && i < QUAMO_DIAG_EVENT_COUNT)
        return s_transport_names[i - QUAMO_TRACK_EVENT_COUNT];
    return "unknown";
}

void quamo_diagnostics_events(const quamo_tracks *tracks, const quamo_diagnostics_counters *c,
                              uint64_t values[QUAMO_DIAG_EVENT_COUNT])
{
    quamo_tracks_counters tc;
    quamo_tracks_counters_get(tracks, &tc);
    for (int e = 0; e < QUAMO_TRACK_EVENT_COUNT; e++)
        values[e] = tc.count[e];
    for (int t = 0; t < QUAMO_DIAG_TRANSPORT_COUNT; t++)
        values[QUAMO_TRACK_EVENT_COUNT + t] = c->transport[t];
}

/* The reject reason an event counter adds to (NONE: not a reject). */
static quamo_reject s_reject_of(int i)
{
    switch (i) {
    case QUAMO_TRACK_REJECT_NONFINITE:
        return QUAMO_REJECT_NON_FINITE;
    case QUAMO_TRACK_REJECT_ZERO_QUAT:
        return QUAMO_REJECT_ZERO_QUATERNION;
    case QUAMO_TRACK_REJECT_NON_UNIT:
        return QUAMO_REJECT_NON_UNIT_QUATERNION;
    case QUAMO_TRACK_REPAIR_RENORMALIZED:
        return QUAMO_RENORMALIZED;
    case QUAMO_TRACK_MALFORMED:
        return QUAMO_REJECT_MALFORMED;
    case QUAMO_TRACK_OVERSIZED:
        return QUAMO_REJECT_OVERSIZED;
    case QUAMO_TRACK_WRONG_JOINT_COUNT:
        return QUAMO_REJECT_JOINT_COUNT;
    case QUAMO_TRACK_DROP_DUPLICATE:
        return QUAMO_REJECT_DUPLICATE;
    case QUAMO_TRACK_DROP_OUT_OF_ORDER:
        return QUAMO_REJECT_OUT_OF_ORDER;
    case QUAMO_TRACK_REJECT_STAMP_INVALID:
    case QUAMO_TRACK_REJECT_STAMP_FUTURE:
    case QUAMO_TRACK_REJECT_STAMP_PAST:
    case QUAMO_TRACK_REJECT_DT_JUMP:
        return QUAMO_REJECT_BAD_STAMP;
    case QUAMO_TRACK_EVENT_COUNT + QUAMO_DIAG_TRANSPORT_MALFORMED:
        return QUAMO_REJECT_MALFORMED;
    case QUAMO_TRACK_EVENT_COUNT + QUAMO_DIAG_TRANSPORT_OVERSIZED:
        return QUAMO_REJECT_OVERSIZED;
    case QUAMO_TRACK_EVENT_COUNT + QUAMO_DIAG_TRANSPORT_NO_HEADER:
        return QUAMO_REJECT_NO_HEADER;
    default:
        return QUAMO_REJECT_NONE;
    }
}

quamo_diagnostics *quamo_diagnostics_new(const char *node, const char *gains_mode,
                                         const quamo_gains *default_gains, int max_tracks)
{
    if (!node || strlen(node) >= QUAMO_NODE_NAME_MAX || !gains_mode ||
        strlen(gains_mode) >= sizeof((quamo_diagnostics *)0)->gains_mode || !default_gains ||
        max_tracks < 1 || max_tracks > 65536) {
        quamo_fail(QUAMO_ERR_INVALID,
                   "diagnostics: node name (< %d bytes), gains mode, default "
                   "gains and 1..65536 tracks expected",
                   QUAMO_NODE_NAME_MAX);
        return NULL;
    }
    quamo_diagnostics *self = calloc(1, sizeof *self);
    if (!self) goto fail;
    snprintf(self->node, sizeof self->node, "%s", node);
    snprintf(self->gains_mode, sizeof self->gains_mode, "%s", gains_mode);
    self->default_gains = *default_gains;
    self->max_tracks = max_tracks;
    size_t T = (size_t)max_tracks;
    self->sources = calloc(2 * T, sizeof *self->sources);
    self->track_msgs = calloc(T, sizeof *self->track_msgs);
    self->track_ptrs = calloc(T, sizeof *self->track_ptrs);
    self->track_floats = calloc(T, sizeof *self->track_floats);
    self->track_sources = calloc(T, sizeof *self->track_sources);
    self->diag_buf = malloc(QUAMO_DIAG_MAX_BYTES);
    if (!self->sources || !self->track_msgs || !self->track_ptrs || !self->track_floats ||
        !self->track_sources || !self->diag_buf)
        goto fail;
    quamo__filter_diagnostics__init(&self->diag);
    quamo__header__init(&self->diag_header);
    self->diag.header = &self->diag_header;
    self->diag_header.source = self->node;
    self->diag.node = self->node;
    self->diag.gains_mode = self->gains_mode;
    for (int i = 0; i < QUAMO_REJECT_KINDS; i++) {
        quamo__reject_count__init(&self->reject_msgs[i]);
        self->reject_ptrs[i] = &self->reject_msgs[i];
    }
    self->diag.rejects = self->reject_ptrs;
    for (int i = 0; i < QUAMO_DIAG_EVENT_COUNT; i++) {
        quamo__event_count__init(&self->event_msgs[i]);
        self->event_ptrs[i] = &self->event_msgs[i];
        self->event_msgs[i].name = (char *)quamo_diagnostics_event_name(i);
    }
    self->diag.n_events = QUAMO_DIAG_EVENT_COUNT;
    self->diag.events = self->event_ptrs;
    for (size_t i = 0; i < T; i++) {
        quamo__track_diagnostics__init(&self->track_msgs[i]);
        self->track_ptrs[i] = &self->track_msgs[i];
    }
    self->diag.tracks = self->track_ptrs;
    return self;
fail:
    quamo_diagnostics_destroy(&self);
    quamo_fail(QUAMO_ERR_NOMEM, "diagnostics of %d tracks: out of memory", max_tracks);
    return NULL;
}

void quamo_diagnostics_destroy(quamo_diagnostics **self_p)
{
    if (!self_p || !*self_p) return;
    quamo_diagnostics *self = *self_p;
    free(self->sources);
    free(self->track_msgs);
    free(self->track_ptrs);
    free(self->track_floats);
    free(self->track_sources);
    free(self->diag_buf);
    free(self);
    *self_p = NULL;
}

void quamo_diagnostics_note_source(quamo_diagnostics *self, uint64_t key, const char *source)
{
    if (self->has_last_key && key == self->last_key) return;
    self->last_key = key;
    self->has_last_key = 1;
    for (int i = 0; i < self->n_sources; i++)
        if (self->sources[i].key == key) return;
    const int cap = 2 * self->max_tracks;
    int slot = self->n_sources < cap ? self->n_sources++ : (int)(key % (uint64_t)cap);
    self->sources[slot].key = key;
    snprintf(self->sources[slot].name, sizeof self->sources[slot].name, "%s", source ? source : "");
}

static const char *s_source_name(const quamo_diagnostics *self, uint64_t key)
{
    for (int i = 0; i < self->n_sources; i++)
        if (self->sources[i].key == key) return self->sources[i].name;
    return "";
}

/* The event counters and, folded from them, the reject reasons with a count. */
static void s_fill_counts(quamo_diagnostics *self, const uint64_t values[QUAMO_DIAG_EVENT_COUNT])
{
    uint64_t rejects[QUAMO_REJECT_KINDS] = {0};
    for (int i = 0; i < QUAMO_DIAG_EVENT_COUNT; i++) {
        quamo_reject r = s_reject_of(i);
        if (r != QUAMO_REJECT_NONE) rejects[r] += values[i];
        self->event_msgs[i].count = values[i];
    }
    size_t nr = 0;
    for (int r = 1; r < QUAMO_REJECT_KINDS; r++)
        if (rejects[r]) {
            self->reject_msgs[nr].reason = (Quamo__RejectReason)r;
            self->reject_msgs[nr].count = rejects[r];
            nr++;
        }
    self->diag.n_rejects = nr;
}

/* One track's entry: gains of its last step (else the defaults), error angle per joint. */
static void s_fill_track(quamo_diagnostics *self, size_t k, const quamo_track_info *info)
{
    Quamo__TrackDiagnostics *td = &self->track_msgs[k];
    float *fl = self->track_floats[k];
    const int G = S_GAIN_FLOATS;
    td->track_id = info->track_id;
    snprintf(self->track_sources[k], QUAMO_SOURCE_MAX, "%s", s_source_name(self, info->source_key));
    td->source = self->track_sources[k];
    td->frames = info->frames;
    td->reinitialized = info->started ? info->started - 1 : 0;
    const quamo_gains *g = info->gains ? info->gains : &self->default_gains;
    for (int r = 0; r < QUAMO_GAIN_ROWS; r++)
        for (int c = 0; c < 3; c++) {
            fl[0 * G + 3 * r + c] = (float)g->kp[r][c];
            fl[1 * G + 3 * r + c] = (float)g->kd[r][c];
            fl[2 * G + 3 * r + c] = (float)g->ka[r][c];
            fl[3 * G + 3 * r + c] = (float)g->bias[r][c];
        }
    td->n_kp = td->n_kd = td->n_ka = td->n_bias = (size_t)G;
    td->kp = fl;
    td->kd = fl + G;
    td->ka = fl + 2 * G;
    td->bias = fl + 3 * G;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        fl[4 * G + j] =
            (float)quamo_quat_angle_between(info->state->q[j], info->state->ref_prev[j]);
    td->n_error = QUAMO_SMPL_JOINTS;
    td->error = fl + 4 * G;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) fl[4 * G + QUAMO_SMPL_JOINTS + j] = (float)g->kv[j];
    td->n_kv = QUAMO_SMPL_JOINTS;
    td->kv = fl + 4 * G + QUAMO_SMPL_JOINTS;
    td->last_dt_present_case = QUAMO__TRACK_DIAGNOSTICS__LAST_DT_PRESENT_LAST_DT_S;
    td->last_dt_s = (float)info->last_dt_s;
}

static quamo_err s_encode_status(quamo_diagnostics *self, const quamo_diagnostics_input *in,
                                 uint32_t tracks_active, quamo_diagnostics_payloads *out)
{
    const quamo_diagnostics_counters *c = in->counters;
    Quamo__NodeStatus st;
    quamo__node_status__init(&st);
    Quamo__Header h;
    quamo__header__init(&h);
    h.stamp_ns = in->now_ns;
    h.seq = self->seq;
    h.source = self->node;
    st.header = &h;
    st.node = self->node;
    st.state = c->frames_rejected > self->rejected_at_last ? QUAMO__NODE_STATE__NODE_STATE_DEGRADED
                                                           : QUAMO__NODE_STATE__NODE_STATE_RUNNING;
    st.uptime_ns = in->uptime_ns;
    st.messages_in = c->frames_in;
    st.messages_out = c->frames_out;
    st.messages_dropped = c->transport[QUAMO_DIAG_TRANSPORT_DROPPED];
    st.messages_rejected = c->frames_rejected + c->transport[QUAMO_DIAG_TRANSPORT_MALFORMED] +
                           c->transport[QUAMO_DIAG_TRANSPORT_OVERSIZED];
    st.detail = (char *)(in->detail ? in->detail : "");
    st.pid = in->pid;
    st.tracks_active = tracks_active;
    st.auth_denied = quamo_security_denied();
    out->status = self->status_buf;
    return quamo_msg_pack(&st.base, self->status_buf, sizeof self->status_buf, &out->status_size);
}

quamo_err quamo_diagnostics_encode(quamo_diagnostics *self, const quamo_diagnostics_input *in,
                                   quamo_diagnostics_payloads *out)
{
    memset(out, 0, sizeof *out);
    uint64_t values[QUAMO_DIAG_EVENT_COUNT];
    quamo_diagnostics_events(in->tracks, in->counters, values);
    self->diag_header.stamp_ns = in->now_ns;
    self->diag_header.seq = self->seq;
    self->diag.frames_in = in->counters->frames_in;
    self->diag.frames_out = in->counters->frames_out;
    s_fill_counts(self, values);
    size_t nt = 0;
    quamo_track_info info;
    while (nt < (size_t)self->max_tracks && quamo_tracks_info(in->tracks, (int)nt, &info) == 0) {
        s_fill_track(self, nt, &info);
        nt++;
    }
    self->diag.n_tracks = nt;
    int64_t p50 = 0, p99 = 0, max = 0;
    if (in->latency) {
        quamo_latency_summary(in->latency, &p50, &p99, &max);
        quamo_latency_reset(in->latency);
    }
    self->diag.processing_p50_ns = (uint64_t)p50;
    self->diag.processing_p99_ns = (uint64_t)p99;
    self->diag.processing_max_ns = (uint64_t)max;
    quamo_err err = quamo_msg_pack(&self->diag.base, self->diag_buf, QUAMO_DIAG_MAX_BYTES,
                                   &out->diagnostics_size);
    if (err == QUAMO_OK)
        out->diagnostics = self->diag_buf;
    else
        out->diagnostics_size = 0;
    quamo_err serr = s_encode_status(self, in, (uint32_t)nt, out);
    if (serr != QUAMO_OK) out->status = NULL;
    self->rejected_at_last = in->counters->frames_rejected;
    self->seq++;
    return err != QUAMO_OK ? err : serr;
}
