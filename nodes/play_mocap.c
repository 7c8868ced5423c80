/* quamo-play-mocap: plays a motion in real time as a pose estimator would: the noisy pose on
 * pose/raw (the estimator-noise model, frames it drops are not sent) and the ground truth on
 * pose/truth, both with the same capture stamp. */
#include "quamo/cli.h"
#include "quamo/clip.h"
#include "quamo/mocap.h"
#include "quamo/msg.h"
#include "quamo/noise.h"
#include "quamo/pipeline.h"
#include "quamo/synth.h"
#include "quamo/transport.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define PROG "quamo-play-mocap"

#define S_MAX_TRACKS 64

static const char s_about[] =
    "Publishes a motion in real time: the pose with estimator-like noise on pose/raw and the\n"
    "ground truth on pose/truth (quamo.BodyPose, same stamp_ns = capture time on this clock).\n"
    "Without --clip it plays the embedded synthetic walking motion (no data needed).\n"
    "URL: tcp://, ipc://, inproc://; '@url' binds (the default), '>url' connects.";

typedef struct {
    const char *pub_url, *clip, *noise, *source, *raw_topic, *truth_topic;
    double rate, duration, start_delay;
    int loop, tracks, duration_given;
    uint64_t seed;
} s_options;

/* Fills *o from argv; returns 1 to go on, else 0 with *exit_code (help shown or refused). */
static int s_parse_args(int argc, char **argv, s_options *o, int *exit_code)
{
    *o = (s_options){.noise = "hmr2", .source = "play-mocap", .raw_topic = "pose/raw",
                     .truth_topic = "pose/truth", .rate = 60, .start_delay = 0.5, .tracks = 1,
                     .seed = 1};
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_ENDPOINT("--pub", &o->pub_url, "where to publish", .required = 1),
        QUAMO_CLI_OPT_STRING(
            "--clip", &o->clip, "FILE",
            "play a clip file (BVH, AMC, DeepMimic, pose CSV: any format\n"
            "quamo-convert reads, see docs/mocap.md) instead of the embedded motion"),
        QUAMO_CLI_OPT_DOUBLE("--rate", &o->rate, 1, 10000, "HZ", "frames per second"),
        QUAMO_CLI_OPT_STRING("--noise", &o->noise, "KIND", "hmr2, trace, or none"),
        QUAMO_CLI_OPT_UINT("--seed", &o->seed, 0, 1ull << 53, "N", "noise and motion seed"),
        QUAMO_CLI_OPT_INT("--tracks", &o->tracks, 1, S_MAX_TRACKS, "N",
                          "people in the stream, track ids 0..N-1, each its own motion and\n"
                          "noise seed"),
        QUAMO_CLI_OPT_DOUBLE("--duration", &o->duration, 0.001, 1e7, "S",
                             "stop after S seconds (default: the clip once, 10 s for the embedded\n"
                             "motion; with --loop until SIGINT unless given)",
                             .def = ""),
        QUAMO_CLI_OPT_FLAG("--loop", &o->loop,
                           "restart the clip at its end (stamps keep increasing)"),
        QUAMO_CLI_OPT_STRING("--source", &o->source, "NAME", "header.source"),
        QUAMO_CLI_OPT_STRING("--raw-topic", &o->raw_topic, "T", "topic of the noisy poses"),
        QUAMO_CLI_OPT_STRING("--truth-topic", &o->truth_topic, "T",
                             "topic of the ground truth; 'none' to publish no truth"),
        QUAMO_CLI_OPT_DOUBLE("--start-delay", &o->start_delay, 0, 60, "S",
                             "wait S seconds after binding so subscribers can connect"),
        QUAMO_CLI_END,
    };
    const quamo_cli_spec spec = {
        .prog = PROG, .usage = "--pub URL [options]", .about = s_about, .opts = opts};
    if (!quamo_cli_parse(&spec, argc, argv, exit_code)) return 0;
    o->duration_given = quamo_cli_given(&spec, "--duration");
    quamo_noise_params p;
    if (strcmp(o->noise, "none") && quamo_noise_preset(o->noise, &p) != 0) {
        *exit_code = quamo_cli_bad_value(PROG, "--noise", o->noise, "hmr2, trace or none");
        return 0;
    }
    if (!strcmp(o->truth_topic, "none")) o->truth_topic = NULL;
    return 1;
}

static quamo_clip *s_load_clip(const s_options *o)
{
    quamo_clip *clip = quamo_mocap_load(o->clip);
    if (!clip)
        fprintf(stderr, "quamo-play-mocap: --clip %s: %s\n", o->clip, quamo_last_error());
    return clip;
}

int main(int argc, char **argv)
{
    s_options o;
    int exit_code;
    if (!s_parse_args(argc, argv, &o, &exit_code)) return exit_code;
    quamo_signal_install();
    int rc = 1;
    quamo_clip *clip = NULL;
    quamo_pub *pub = NULL;
    static quamo_noise_state noise[S_MAX_TRACKS];
    quamo_noise_params np;
    int use_noise = strcmp(o.noise, "none") != 0;
    if (use_noise) quamo_noise_preset(o.noise, &np);

    if (o.clip) {
        quamo_clip *loaded = s_load_clip(&o);
        if (!loaded) goto done;
        clip = quamo_clip_resample(loaded, o.rate);
        quamo_clip_destroy(&loaded);
        if (!clip) {
            fprintf(stderr, "quamo-play-mocap: --clip %s: resampling to %g Hz failed: %s\n",
                    o.clip, o.rate, quamo_last_error());
            goto done;
        }
    }
    double seconds = o.duration_given ? o.duration
                     : clip           ? (o.loop ? 1e7 : clip->frames / o.rate)
                                      : (o.loop ? 1e7 : 10.0);
    long frames = (long)llround(seconds * o.rate);
    if (clip && !o.loop && frames > clip->frames) frames = clip->frames;

    pub = quamo_pub_new(o.pub_url);
    if (!pub) {
        fprintf(stderr, "quamo-play-mocap: --pub %s: %s\n", o.pub_url, quamo_last_error());
        goto done;
    }
    const char *ep = quamo_pub_endpoint(pub);
    fprintf(stderr, "quamo-play-mocap: publishing %s%s%s on %s at %g Hz, noise %s, %d track(s), "
                    "%s\n",
            o.raw_topic, o.truth_topic ? " and " : "", o.truth_topic ? o.truth_topic : "",
            ep && ep[0] ? ep : o.pub_url, o.rate, o.noise, o.tracks,
            clip ? clip->source : "embedded synthetic motion");
    static quamo_synth_stream synth[S_MAX_TRACKS];
    for (int k = 0; k < o.tracks; k++) {
        if (use_noise) quamo_noise_init(&noise[k], &np, o.seed * 1000003u + (uint64_t)k);
        quamo_synth_stream_init(&synth[k], o.seed + (uint64_t)k);
    }

    quamo_clock_sleep_until(quamo_clock_monotonic_ns() + (int64_t)(o.start_delay * 1e9), 0);
    int64_t period_ns = (int64_t)llround(1e9 / o.rate);
    int64_t t0_mono = quamo_clock_monotonic_ns();
    int64_t t0_real = quamo_clock_realtime_ns();
    uint64_t seq_raw[S_MAX_TRACKS] = {0}, seq_truth[S_MAX_TRACKS] = {0};
    uint64_t sent_raw = 0, sent_truth = 0, dropped = 0, errors = 0;
    static uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    long i;
    for (i = 0; i < frames && !quamo_signal_stop_requested(); i++) {
        quamo_clock_sleep_until(t0_mono + i * period_ns, 0);
        if (quamo_signal_stop_requested()) break;
        int64_t stamp = t0_real + i * period_ns;
        for (int k = 0; k < o.tracks; k++) {
            quamo_pose truth, raw;
            if (clip) {
                truth = clip->poses[i % clip->frames];
                truth.root[0] += 1.5 * k; /* people side by side */
            } else {
                quamo_synth_stream_next(&synth[k], (double)i / o.rate, &truth);
                truth.root[0] += 1.5 * k;
            }
            size_t size;
            if (o.truth_topic) { /* truth first: a consumer has it when the estimate arrives */
                if (quamo_pipeline_encode_source(o.source, "play-mocap", (uint32_t)k,
                                                 seq_truth[k], stamp, &truth, buf, sizeof buf,
                                                 &size) == QUAMO_OK &&
                    quamo_pub_send(pub, o.truth_topic, buf, size) == QUAMO_OK) {
                    seq_truth[k]++;
                    sent_truth++;
                } else {
                    errors++;
                }
            }
            int present = 1;
            if (use_noise)
                present = quamo_noise_next(&noise[k], &truth, i == 0 ? 0.0 : 1.0 / o.rate, &raw);
            else
                raw = truth;
            if (!present) {
                dropped++;
                continue;
            }
            if (quamo_pipeline_encode_source(o.source, "play-mocap", (uint32_t)k, seq_raw[k],
                                             stamp, &raw, buf, sizeof buf, &size) == QUAMO_OK &&
                quamo_pub_send(pub, o.raw_topic, buf, size) == QUAMO_OK) {
                seq_raw[k]++;
                sent_raw++;
            } else {
                errors++;
            }
        }
    }
    fprintf(stderr, "quamo-play-mocap: %ld frames played: %llu raw, %llu truth sent, %llu dropped "
                    "by the noise model, %llu send errors\n",
            i, (unsigned long long)sent_raw, (unsigned long long)sent_truth,
            (unsigned long long)dropped, (unsigned long long)errors);
    rc = errors ? 1 : 0;
    /* the publisher drops unsent messages on close: give the last frames time to leave */
    quamo_clock_sleep_until(quamo_clock_monotonic_ns() + 200000000, 0);
done:
    quamo_pub_destroy(&pub);
    quamo_clip_destroy(&clip);
    quamo_transport_shutdown();
    return rc;
}
