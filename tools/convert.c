/* quamo-convert: import a mocap file (BVH, ASF/AMC, DeepMimic, AMP CSV, pose CSV) as an SMPL-24
 * clip and write it as a pose CSV (docs/pose-csv.md). */
#include "quamo/cli.h"
#include "quamo/clip.h"
#include "quamo/mocap.h"
#include "quamo/posecsv.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define PROG "quamo-convert"

static const char s_about[] =
    "Imports a motion-capture file as SMPL-24 local rotations + root translation and\n"
    "writes it as a pose CSV (header time_s,root_x,root_y,root_z,j0_w,...,j23_z).\n"
    "IN: .bvh, .amc (its skeleton is the .asf beside it: 02_09.amc -> 02.asf), a\n"
    "DeepMimic .txt/.json, an AMP .csv or a pose .csv. OUT may be /dev/stdout. Prints\n"
    "frames, rate and the retarget residual (mean angle between SMPL and source bone\n"
    "directions) on stderr. --info adds the import report (which source joint became\n"
    "which SMPL joint, the skipped ones, the rest pose, the unit and the residual);\n"
    "with IN alone it only reports. --print-map writes the inferred joint map to\n"
    "stdout, to edit and give back with --joint-map (docs/mocap.md).";

int main(int argc, char **argv)
{
    const char *files[2];
    int n_files = 0;
    double rate = 0;
    int info_flag = 0, print_map = 0;
    quamo_mocap_options opt;
    quamo_mocap_options_default(&opt);
    quamo_cli_opt opts[] = {
        QUAMO_CLI_POSITIONAL("FILE", files, &n_files, 1, "IN, then OUT.csv"),
        QUAMO_CLI_OPT_DOUBLE("--rate", &rate, 1, 10000, "HZ",
                             "resample to HZ (slerp), e.g. 25, 30 or 60", .def = "native rate"),
        QUAMO_CLI_OPT_DOUBLE("--unit", &opt.unit_m, 1e-6, 1e3, "METRES",
                             "BVH/ASF length unit in metres", .def = "detected / from the ASF"),
        QUAMO_CLI_OPT_INT("--skip", &opt.skip_frames, 0, 10000000, "N", "drop N leading frames",
                          .def = "detect a T-pose lead-in"),
        QUAMO_CLI_OPT_STRING("--joint-map", &opt.joint_map, "FILE",
                             "BVH, ASF/AMC: SMPL joint <- source joint from FILE, not by names",
                             .def = "match by name parts and the tree"),
        QUAMO_CLI_OPT_FLAG("--info", &info_flag, "print the import report on stderr"),
        QUAMO_CLI_OPT_FLAG("--print-map", &print_map,
                           "write the joint map to stdout (IN alone), for --joint-map"),
        QUAMO_CLI_END,
    };
    const quamo_cli_rel rels[] = {
        {QUAMO_CLI_CONFLICT, "--print-map", "--info", "the map is the report's first part"},
        {QUAMO_CLI_CONFLICT, "--print-map", "--rate", "no CSV is written"},
        QUAMO_CLI_REL_END,
    };
    const quamo_cli_spec spec = {.prog = PROG,
                                 .usage = "IN OUT.csv [--rate HZ] [--unit METRES] [--skip N] "
                                          "[--joint-map FILE] [--info]\n"
                                          "IN --info | --print-map [--joint-map FILE]",
                                 .about = s_about,
                                 .opts = opts,
                                 .rels = rels};
    int rc;
    if (!quamo_cli_parse(&spec, argc, argv, &rc)) return rc;
    const char *in = files[0], *out = n_files > 1 ? files[1] : NULL;
    if (!out && !info_flag && !print_map)
        return quamo_cli_error(PROG, "expected IN OUT.csv (or IN with --info or --print-map)");
    if (out && print_map)
        return quamo_cli_error(PROG, "--print-map writes the map to stdout: give IN alone");
    if (!out && rate > 0) return quamo_cli_error(PROG, "--rate has no effect without OUT.csv");
    size_t in_len = strlen(in);
    const char *ext = in_len >= 4 ? in + in_len - 4 : "";
    if (opt.joint_map && strcasecmp(ext, ".bvh") && strcasecmp(ext, ".amc"))
        return quamo_cli_error(PROG, "--joint-map has no effect on %s: only a .bvh or .amc IN "
                                     "takes one (the other formats have fixed joint names)", in);
    static quamo_mocap_info info;
    quamo_clip *clip = quamo_mocap_load_with(in, &opt, &info);
    if (!clip) {
        fprintf(stderr, "quamo-convert: %s\n", quamo_last_error());
        return 1;
    }
    rc = 0;
    if (print_map || info_flag) {
        if (!info.joint_map[0]) {
            fprintf(stderr, PROG ": %s: a %s file has a fixed correspondence, no joint map\n",
                    in, info.format);
            if (print_map) rc = 1;
        }
        if (print_map) fputs(info.joint_map, stdout);
        if (info_flag) {
            char line[512];
            quamo_mocap_info_summary(&info, clip->residual_deg, line, sizeof line);
            fprintf(stderr, "%s: %s\n%s", clip->name, line, info.joint_map);
        }
        if (!out) goto done;
    }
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
