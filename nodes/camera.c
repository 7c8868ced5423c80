/* quamo-camera: publishes images from a camera (libcamera), a video file (Y4M natively, MP4
 * and others through FFmpeg), a folder of JPEG/PNG images or a synthetic test pattern as
 * quamo.Image (rgb8) on image/<name>, paced in real time; docs/camera.md. */
#include "quamo/camera_node.h"
#include "quamo/cli.h"
#include "quamo/image.h"
#include "quamo/signals.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "quamo-camera"

static const char s_about[] =
    "Publishes frames as quamo.Image (encoding rgb8) on image/<name> with the capture time in\n"
    "header.stamp_ns (files: the start time plus the frame's time) and the first trace hop, and\n"
    "a heartbeat on status/<name>. Files play in real time at their own rate unless --fast.\n"
    "SOURCE: libcamera or libcamera:ID (a camera; --list shows them), a .y4m file, another\n"
    "video file (MP4/H.264, MKV, ... through FFmpeg), a folder of .jpg/.jpeg/.png images\n"
    "(sorted by name; unreadable ones are skipped and counted) or pattern (synthetic).\n"
    "URL: tcp://, ipc://, inproc://; '@url' binds (the default), '>url' connects.";

static const char s_notes[] =
    "Exit status: 0 when the source was played to its end (or --count, or SIGINT), 1 when the\n"
    "source failed (unreadable, no camera) or a send failed, 2 on bad arguments.";

typedef struct {
    const char *pub_url, *source, *size, *name;
    double fps, start_delay, status_period;
    int loop, fast, list, hwm;
    uint64_t count, max_payload;
    uint32_t width, height;
} s_options;

/* "WxH" with both in 1..QUAMO_IMAGE_MAX_DIM; returns 0 or -1. */
static int s_parse_size(const char *s, uint32_t *w, uint32_t *h)
{
    char *end;
    unsigned long a = strtoul(s, &end, 10), b;
    if (s[0] < '0' || s[0] > '9' || (*end != 'x' && *end != 'X') || end[1] < '0' || end[1] > '9')
        return -1;
    b = strtoul(end + 1, &end, 10);
    if (*end || !a || !b || a > QUAMO_IMAGE_MAX_DIM || b > QUAMO_IMAGE_MAX_DIM ||
        (unsigned long long)a * b > QUAMO_IMAGE_MAX_PIXELS)
        return -1;
    *w = (uint32_t)a;
    *h = (uint32_t)b;
    return 0;
}

/* Fills *o from argv; returns 1 to go on, else 0 with *exit_code (help shown or refused). */
static int s_parse_args(int argc, char **argv, s_options *o, int *exit_code)
{
    *o = (s_options){.source = "libcamera", .name = "camera0", .start_delay = 0.5,
                     .status_period = 1, .hwm = 16, .max_payload = QUAMO_DEFAULT_MAX_PAYLOAD};
    quamo_cli_opt opts[] = {
        QUAMO_CLI_OPT_ENDPOINT("--pub", &o->pub_url, "where to publish"),
        QUAMO_CLI_OPT_STRING("--source", &o->source, "SOURCE",
                             "libcamera[:ID], FILE, DIR or pattern (see above)"),
        QUAMO_CLI_OPT_STRING("--size", &o->size, "WxH",
                             "scale every frame to W x H (bilinear; a camera is asked for it,\n"
                             "the pattern drawn at it); default: the source's own",
                             .def = ""),
        QUAMO_CLI_OPT_DOUBLE("--fps", &o->fps, 0.01, 1000, "N",
                             "frame rate: frame i is due at i/N s (files: instead of their own\n"
                             "rate; a camera is asked for it); default: the source's own, 30 for\n"
                             "the pattern and folders", .def = ""),
        QUAMO_CLI_OPT_FLAG("--loop", &o->loop,
                           "files, folders: start again at the end (stamps keep increasing)"),
        QUAMO_CLI_OPT_FLAG("--fast", &o->fast,
                           "files, folders, pattern: no pacing, as fast as frames decode (the\n"
                           "stamps still follow the rate)"),
        QUAMO_CLI_OPT_STRING("--name", &o->name, "N",
                             "topics image/N and status/N, header.source, frame_id, trace hop"),
        QUAMO_CLI_OPT_UINT("--count", &o->count, 1, UINT64_MAX, "N",
                           "stop after N frames published", .def = ""),
        QUAMO_CLI_OPT_UINT("--max-payload", &o->max_payload, 1024, 1u << 30, "BYTES",
                           "bound of one Image message: a larger frame size is refused at start"),
        QUAMO_CLI_OPT_INT("--hwm", &o->hwm, 0, 1000000, "N",
                          "messages queued per subscriber before frames are dropped (0: no\n"
                          "limit)"),
        QUAMO_CLI_OPT_DOUBLE("--start-delay", &o->start_delay, 0, 60, "S",
                             "wait S seconds after binding so subscribers can connect"),
        QUAMO_CLI_OPT_DOUBLE("--status-period", &o->status_period, 0.01, 3600, "S",
                             "status/<name> heartbeat period"),
        QUAMO_CLI_OPT_FLAG("--list", &o->list, "print the cameras libcamera sees and exit"),
        QUAMO_CLI_END,
    };
    static const quamo_cli_rel rels[] = {
        {QUAMO_CLI_CONFLICT, "--list", "--pub", NULL},
        {QUAMO_CLI_CONFLICT, "--list", "--source", NULL},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {.prog = PROG,
                                 .usage = "--pub URL [--source SOURCE] [options]\n--list",
                                 .about = s_about,
                                 .notes = s_notes,
                                 .opts = opts,
                                 .rels = rels};
    if (!quamo_cli_parse(&spec, argc, argv, exit_code)) return 0;
    if (!o->list && !o->pub_url) {
        *exit_code = quamo_cli_error(PROG, "--pub is required: expected --pub URL or --list");
        return 0;
    }
    if (o->size && s_parse_size(o->size, &o->width, &o->height) != 0) {
        *exit_code = quamo_cli_bad_value(PROG, "--size", o->size,
                                         "WxH, each 1..8192, at most 4096x4096 pixels");
        return 0;
    }
    return 1;
}

static int s_list(void)
{
    char text[8192];
    int n = quamo_image_list_cameras(text, sizeof text);
    if (n < 0) {
        fprintf(stderr, "%s: --list: %s\n", PROG, quamo_last_error());
        return 1;
    }
    if (n == 0) {
        fprintf(stderr, "%s: no camera found (libcamera sees none)\n", PROG);
        return 1;
    }
    fputs(text, stdout);
    return 0;
}

static void s_line(void *user, const char *line)
{
    (void)user;
    fprintf(stderr, "%s\n", line);
}

int main(int argc, char **argv)
{
    s_options o;
    int exit_code;
    if (!s_parse_args(argc, argv, &o, &exit_code)) return exit_code;
    if (o.list) return s_list();
    quamo_signal_install();
    const quamo_camera_node_options nopt = {.name = o.name,
                                            .fast = o.fast,
                                            .count = (int64_t)o.count,
                                            .max_payload = (size_t)o.max_payload,
                                            .hwm = o.hwm,
                                            .start_delay_s = o.start_delay,
                                            .status_period_s = o.status_period,
                                            .log = s_line,
                                            .log_prefix = PROG};
    const quamo_image_source_options sopt = {
        .source = o.source, .width = o.width, .height = o.height, .fps = o.fps, .loop = o.loop};
    quamo_camera_node *node = quamo_camera_node_new(&nopt, &sopt, o.pub_url);
    if (!node) {
        fprintf(stderr, "%s: %s\n", PROG, quamo_last_error());
        quamo_transport_shutdown();
        return 1;
    }
    quamo_camera_node_stats st;
    quamo_err err = quamo_camera_node_run(node, &st);
    if (err) fprintf(stderr, "%s: %s\n", PROG, quamo_last_error());
    /* the publisher drops unsent messages on close: give the last frames time to leave */
    quamo_clock_sleep_until(quamo_clock_monotonic_ns() + 200000000, 0);
    quamo_camera_node_destroy(&node);
    quamo_transport_shutdown();
    return err || st.send_errors ? 1 : 0;
}
