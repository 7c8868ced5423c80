/* quamo/mocap_options.h — the options every mocap reader takes and the info it fills. Below
 * the format dispatcher (quamo/mocap.h, src/mocap/mocap.c) and the readers alike, so that a
 * reader needs only this pair, never the dispatcher that calls it. */
#ifndef QUAMO_MOCAP_OPTIONS_H
#define QUAMO_MOCAP_OPTIONS_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double unit_m;   /* metres per file length unit; 0 = from the file (ASF units) or detected
                        from the rest-pose height (BVH: m, cm, inches, CMU 0.45-inch units) */
    int skip_frames; /* leading frames to drop; -1 = detect a T-pose lead-in (BVH, AMC) */
    double rate_hz;  /* AMC: the take's rate (the file has none; 0 = 120 Hz, CMU); AMP CSV:
                        overrides the '# fps=' comment; ignored elsewhere */
    const char *joint_map; /* BVH, ASF/AMC: a joint-map file (quamo/joint_match.h) instead of
                              matching the names; NULL = match */
} quamo_mocap_options;

typedef struct {
    char format[16];              /* "bvh", "amc", "deepmimic", "ampcsv", "posecsv" */
    double unit_m;                /* length unit used */
    int up_axis;                  /* source up axis before conversion: 1 = +y, 2 = +z */
    int lead_in_skipped;          /* leading frames dropped */
    int source_frames;            /* frames in the file */
    int source_joints;            /* joints in the source skeleton */
    double source_height_m;       /* rest-pose vertical extent of the source's joints, metres */
    double root_scale;            /* SMPL leg length / source leg length, applied to the root */
    double max_residual_deg;      /* largest per-frame mean residual */
    double bone_residual_deg[24]; /* mean per SMPL bone (by end joint) over all frames of the
                                     file, -1 = unmeasured */
    double bone_scale[24];        /* per-subject bone lengths / neutral SMPL lengths from the source
                                     rest pose (quamo_align_bone_scales; 1 = unknown): pass to
                                     quamo_body_scale_bones for a subject-sized body */
    int unit_given;               /* 1 = unit_m came from the options or the file, 0 = guessed */
    double arm_drop_deg;          /* rest pose: mean angle of the upper arms below horizontal */
    char rest_pose[8];            /* "T" (< 25 deg), "A" (25-65 deg), "I" (arms down), "?" */
    int joints_matched;           /* source joints that give an SMPL position */
    int joints_skipped;           /* the others (fingers, face, twist bones, ...) */
    char joint_map[4096];         /* the correspondence as a joint-map file with '#' lines naming
                                     the skipped joints (quamo_joint_map_format); "" = none */
} quamo_mocap_info;

/* Fills opt with the defaults: unit_m 0, skip_frames -1, rate_hz 0, joint_map NULL. */
void quamo_mocap_options_default(quamo_mocap_options *opt);

#ifdef __cplusplus
}
#endif

#endif
