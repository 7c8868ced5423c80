/* quamo-play-mocap: plays a motion in real time as a pose estimator would: the noisy pose on
 * pose/raw (the estimator-noise model, frames it drops are not sent) and the ground truth on
 * pose/truth, both with the same capture stamp. */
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

#define S_MAX_TRACKS 64

static const char *s_usage =
    "usage: quamo-play-mocap --pub URL [options]\n"
    "\n"
    "Publishes a motion in real time: the pose with estimator-like noise on pose/raw and the\n"
    "ground truth on pose/truth (quamo.BodyPose, same stamp_ns = capture time on this clock).\n"
    "Without --clip it plays the embedded synthetic walking motion (no data needed).\n"
    "URL: tcp://, ipc://, inproc://; '@url' binds (the default), '>url' connects.\n"
    "\n"
    "  --pub URL          where to publish (required)\n"
    "  --clip FILE        play a clip file (BVH, AMC, DeepMimic, pose CSV: any format\n"
    "                     quamo-convert reads, see docs/mocap.md) instead of the embedded motion\n"
    "  --rate HZ          frames per second, 1..10000 (default 60)\n"
    "  --noise KIND       hmr2 (default), trace, or none\n"
    "  --seed N           noise and motion seed (default 1)\n"
    "  --tracks N         people in the stream, track ids 0..N-1, each its own motion and\n"
    "                     noise seed (default 1, at most 64)\n"
    "  --duration S       stop after S seconds (default: the clip once, 10 s for the embedded\n"
    "                     motion; with --loop until SIGINT unless given)\n"
    "  --loop             restart the clip at its end (stamps keep increasing)\n"
    "  --source NAME      header.source (default play-mocap)\n"
    "  --raw-topic T      default pose/raw\n"
    "  --truth-topic T    default pose/truth; 'none' to publish no truth\n"
    "  --start-delay S    wait S seconds after binding so subscribers can connect (default 0.5)\n"
    "  --help             this text\n";

typedef struct {
    const char *pub_url, *clip, *noise, *source, *raw_topic, *truth_topic;
    double rate, duration, start_delay;
    int loop, tracks, duration_given;
    uint64_t seed;
} s_options;

static const char *const s_value_options[] = {
    "--clip", "--duration", "--noise", "--pub", "--rate", "--raw-topic", "--seed", "--source",
    "--start-delay", "--tracks", "--truth-topic", NULL};

/* 1 when a is an option that takes a value (unknown options get their own message). */
static int s_takes_value(const char *a)
{
    for (const char *const *o = s_value_options; *o; o++)
        if (!strcmp(a, *o)) return 1;
    return 0;
}

static int s_bad(const char *opt, const char *val, const char *expected)
{
    fprintf(stderr, "quamo-play-mocap: %s %s: expected %s (see --help)\n", opt,
            val ? val : "(none)", expected);
    return -1;
}

static int s_parse_double(const char *opt, const char *val, double lo, double hi, double *dest)
{
    char *end = NULL;
    errno = 0;
    double v = val ? strtod(val, &end) : NAN;
    if (!val || end == val || *end || errno || !(v >= lo && v <= hi)) {
        char what[96];
        snprintf(what, sizeof what, "a number in [%g, %g]", lo, hi);
        return s_bad(opt, val, what);
    }
    *dest = v;
    return 0;
}

/* Like s_parse_double for a whole number; one message naming `expected` on failure. */
static int s_parse_whole(const char *opt, const char *val, double lo, double hi,
                         const char *expected, double *dest)
{
    char *end = NULL;
    errno = 0;
    double v = val ? strtod(val, &end) : NAN;
    if (!val || end == val || *end || errno || !(v >= lo && v <= hi) || v != floor(v))
        return s_bad(opt, val, expected);
    *dest = v;
    return 0;
}

static int s_parse_args(int argc, char **argv, s_options *o)
{
    *o = (s_options){.noise = "hmr2", .source = "play-mocap", .raw_topic = "pose/raw",
                     .truth_topic = "pose/truth", .rate = 60, .start_delay = 0.5, .tracks = 1,
                     .seed = 1};
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        double d;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            fputs(s_usage, stdout);
            exit(0);
        }
        if (!strcmp(a, "--loop")) {
            o->loop = 1;
            continue;
        }
        if (!s_takes_value(a)) {
            fprintf(stderr, "quamo-play-mocap: unknown option %s (see --help)\n", a);
            return -1;
        }
        if (!v) return s_bad(a, NULL, "a value");
        i++;
        if (!strcmp(a, "--pub")) o->pub_url = v;
        else if (!strcmp(a, "--clip")) o->clip = v;
        else if (!strcmp(a, "--source")) o->source = v;
        else if (!strcmp(a, "--raw-topic")) o->raw_topic = v;
        else if (!strcmp(a, "--truth-topic")) o->truth_topic = v;
        else if (!strcmp(a, "--noise")) {
            quamo_noise_params p;
            if (strcmp(v, "none") && quamo_noise_preset(v, &p) != 0)
                return s_bad(a, v, "hmr2, trace or none");
            o->noise = v;
        } else if (!strcmp(a, "--rate")) {
            if (s_parse_double(a, v, 1, 10000, &o->rate)) return -1;
        } else if (!strcmp(a, "--duration")) {
            if (s_parse_double(a, v, 0.001, 1e7, &o->duration)) return -1;
            o->duration_given = 1;
        } else if (!strcmp(a, "--start-delay")) {
            if (s_parse_double(a, v, 0, 60, &o->start_delay)) return -1;
        } else if (!strcmp(a, "--seed")) {
            if (s_parse_whole(a, v, 0, 9007199254740992.0, "a non-negative integer", &d)) return -1;
            o->seed = (uint64_t)d;
        } else if (!strcmp(a, "--tracks")) {
            if (s_parse_whole(a, v, 1, S_MAX_TRACKS, "an integer in [1, 64]", &d)) return -1;
            o->tracks = (int)d;
        } else {
            fprintf(stderr, "quamo-play-mocap: unknown option %s (see --help)\n", a);
            return -1;
        }
    }
    if (!o->pub_url) return s_bad("--pub", NULL, "an endpoint URL, e.g. @ipc:///tmp/quamo/raw");
    if (!strcmp(o->truth_topic, "none")) o->truth_topic = NULL;
    return 0;
}

static quamo_clip *s_load_clip(const s_options *o)
{
    quamo_clip *clip = quamo_mocap_load(o->clip);
    if (!clip)
        fprintf(stderr, "quamo-play-mocap: --clip %s: %s\n", o->clip, quamo_last_error());
    return clip;
}

static void s_sleep_until(int64_t mono_ns)
{
    struct timespec ts = {.tv_sec = mono_ns / 1000000000, .tv_nsec = mono_ns % 1000000000};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR)
        if (quamo_signal_stop_requested()) return;
}

int main(int argc, char **argv)
{
    s_options o;
    if (s_parse_args(argc, argv, &o) != 0) return 2;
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

    s_sleep_until(quamo_clock_monotonic_ns() + (int64_t)(o.start_delay * 1e9));
    int64_t period_ns = (int64_t)llround(1e9 / o.rate);
    int64_t t0_mono = quamo_clock_monotonic_ns();
    int64_t t0_real = quamo_clock_realtime_ns();
    uint64_t seq_raw[S_MAX_TRACKS] = {0}, seq_truth[S_MAX_TRACKS] = {0};
    uint64_t sent_raw = 0, sent_truth = 0, dropped = 0, errors = 0;
    static uint8_t buf[QUAMO_POSE_MSG_MAX_BYTES];
    long i;
    for (i = 0; i < frames && !quamo_signal_stop_requested(); i++) {
        s_sleep_until(t0_mono + i * period_ns);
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
    s_sleep_until(quamo_clock_monotonic_ns() + 200000000);
done:
    quamo_pub_destroy(&pub);
    quamo_clip_destroy(&clip);
    quamo_transport_shutdown();
    return rc;
}
