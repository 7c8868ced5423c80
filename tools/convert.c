/* quamo-convert: import a mocap file (BVH, ASF/AMC, DeepMimic, AMP CSV, pose CSV) as an SMPL-24
 * clip and write it as a pose CSV (docs/pose-csv.md). */
#include "quamo/cli.h"
#include "quamo/clip.h"
#include "quamo/mocap.h"
#include "quamo/posecsv.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PROG "quamo-convert"

static void s_usage(FILE *f)
{
    fprintf(f, "usage: quamo-convert IN OUT.csv [--rate HZ] [--unit METRES] [--skip N]\n"
               "\n"
               "Imports a motion-capture file as SMPL-24 local rotations + root translation and\n"
               "writes it as a pose CSV (header time_s,root_x,root_y,root_z,j0_w,...,j23_z).\n"
               "IN: .bvh, .amc (its skeleton is the .asf beside it: 02_09.amc -> 02.asf), a\n"
               "DeepMimic .txt/.json, an AMP .csv or a pose .csv. OUT may be /dev/stdout. Prints\n"
               "frames, rate and the retarget residual (mean angle between SMPL and source bone\n"
               "directions) on stderr.\n"
               "\n"
               "  --rate HZ      resample to HZ (slerp), e.g. 25, 30 or 60; default: native rate\n"
               "  --unit METRES  BVH/ASF length unit in metres (default: detected / from the ASF)\n"
               "  --skip N       drop N leading frames (default: detect a T-pose lead-in)\n"
               "  --help         this text\n");
}

int main(int argc, char **argv)
{
    const char *in = NULL, *out = NULL;
    double rate = 0, v;
    quamo_mocap_options opt;
    quamo_mocap_options_default(&opt);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            s_usage(stdout);
            return 0;
        } else if (!strcmp(a, "--rate")) {
            if (quamo_cli_parse_number(PROG, a, i + 1 < argc ? argv[++i] : NULL, 1, 10000, NULL,
                                       &rate))
                return QUAMO_CLI_BAD_ARGS;
        } else if (!strcmp(a, "--unit")) {
            if (quamo_cli_parse_number(PROG, a, i + 1 < argc ? argv[++i] : NULL, 1e-6, 1e3, NULL,
                                       &opt.unit_m))
                return QUAMO_CLI_BAD_ARGS;
        } else if (!strcmp(a, "--skip")) {
            if (quamo_cli_parse_number(PROG, a, i + 1 < argc ? argv[++i] : NULL, 0, 1e7, NULL, &v))
                return QUAMO_CLI_BAD_ARGS;
            opt.skip_frames = (int)v;
        } else if (a[0] == '-' && a[1]) {
            return quamo_cli_error(PROG, "unknown option '%s'", a);
        } else if (!in) {
            in = a;
        } else if (!out) {
            out = a;
        } else {
            return quamo_cli_error(PROG, "one input and one output, got extra '%s'", a);
        }
    }
    if (!in || !out) {
        return quamo_cli_error(PROG, "need IN and OUT.csv");
    }
    quamo_mocap_info info;
    quamo_clip *clip = quamo_mocap_load_with(in, &opt, &info);
    if (!clip) {
        fprintf(stderr, "quamo-convert: %s\n", quamo_last_error());
        return 1;
    }
    int rc = 0;
    double native = clip->rate_hz;
    if (rate > 0) {
        quamo_clip *r = quamo_clip_resample(clip, rate);
        if (!r) {
            fprintf(stderr, "quamo-convert: %s\n", quamo_last_error());
            rc = 1;
            goto done;
        }
        quamo_clip_destroy(&clip);
        clip = r;
    }
    if (quamo_posecsv_write(clip, out) != QUAMO_OK) {
        fprintf(stderr, "quamo-convert: %s\n", quamo_last_error());
        rc = 1;
        goto done;
    }
    /* on stderr: stdout may be the data (OUT /dev/stdout) */
    fprintf(stderr,
            "%s: %s, %d frames at %.3f Hz (native %.3f Hz, %d source frames, %d lead-in "
            "skipped), unit %.6g m, residual %.2f deg (worst frame %.2f) -> %s\n",
            clip->name, info.format, clip->frames, clip->rate_hz, native, info.source_frames,
            info.lead_in_skipped, info.unit_m, clip->residual_deg, info.max_residual_deg, out);
done:
    quamo_clip_destroy(&clip);
    return rc;
}
