/* quamo/joint_match.h — which source joint is which SMPL-24 joint, from the joint names and the
 * skeleton's tree, or from a joint-map file (docs/mocap.md "Joint matching").
 *
 * Names are split into tokens (case, '_', '-', '.', ':', ' ', camel-case and letter/digit
 * boundaries; a prefix before the last ':' such as "mixamorig:" is dropped), side markers are
 * found wherever they stand (Left/Right, L/R, l/r glued to a part word: lThigh, rhip, thigh_l,
 * upperarm.L) and each name gets a body-part class (thigh / upper leg / up leg / femur, shin /
 * calf / knee / lower leg, ...). The tree then decides: the pelvis is the lowest common ancestor
 * of the two legs, the spine top the one of the two wrists and the head, the chains between
 * them give the spine, neck, arms and legs, and ambiguous words (shoulder, hip, leg, arm, hand)
 * take the slot their place in the chain leaves. Joints that are no SMPL joint (fingers, face,
 * twist/roll bones, helpers, a root above the hips, a joint at its parent's place) are skipped
 * and counted.
 *
 * ASF bones (quamo_skeleton_desc.asf_bones): joint i is where bone i starts (its parent's end;
 * a leaf's end is its End Site), and three rules follow from ASF's extra bone end: the neck
 * base, where the first of two or more neck bones starts (CMU lowerneck), is SMPL's spine3 when
 * the spine leaves it without a joint, and the next neck bone's start the neck; the hand is
 * where the one bone after the wrist starts (CMU lhand); the collars, which start at that neck
 * base too, are bridged by the IK instead of following their rotation.
 */
#ifndef QUAMO_JOINT_MATCH_H
#define QUAMO_JOINT_MATCH_H

#include "quamo/common.h"
#include "quamo/smpl.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Joints the matcher takes (the BVH reader's limit; ASF has at most 255 bones). */
#define QUAMO_JOINT_MATCH_MAX 1024
/* Bytes a joint-map file may have. */
#define QUAMO_JOINT_MAP_MAX_BYTES (256 * 1024)

/* A source skeleton as the matcher sees it. Parents come before their children. */
typedef struct {
    int n;                     /* joints, 1..QUAMO_JOINT_MATCH_MAX */
    const char *const *names;  /* joint names */
    const int *parent;         /* parent index, -1 for the root */
    const double (*offset)[3]; /* rest offset from the parent, source units */
    const int *has_end;        /* 1 = the joint has an End Site (may be NULL: none) */
    const double (*end)[3];    /* its offset in the joint's frame (may be NULL) */
    int asf_bones;             /* 1 = ASF bones (above); 0 = joints (BVH, humanoids) */
} quamo_skeleton_desc;

/* Why a source joint is no SMPL position. */
typedef enum {
    QUAMO_JM_USED = 0,   /* gives an SMPL joint's position (role[i] >= 0) */
    QUAMO_JM_TWIST_ONLY, /* gives only an SMPL joint's twist (hint) */
    QUAMO_JM_FINGER,
    QUAMO_JM_FACE,
    QUAMO_JM_ROLL,       /* twist / roll bones */
    QUAMO_JM_HELPER,     /* ik, ctrl, end, nub, props */
    QUAMO_JM_ROOT,       /* a root above the pelvis */
    QUAMO_JM_DUPLICATE,  /* at its parent's place (zero offset) */
    QUAMO_JM_OTHER,      /* none of the above (e.g. a hip bone, an extra spine or neck joint) */
    QUAMO_JM_REASONS
} quamo_jm_reason;

/* The correspondence: per SMPL joint, the source joint at its place (plus an offset in that
 * joint's frame: an End Site or a point between two joints), the source joint whose rotation
 * gives its twist, and whether it follows that rotation only. */
typedef struct {
    int pos[QUAMO_SMPL_JOINTS];          /* -1 = no position */
    double off[QUAMO_SMPL_JOINTS][3];    /* source units, in pos's frame */
    int seg[QUAMO_SMPL_JOINTS];          /* -1 = none */
    int rot_only[QUAMO_SMPL_JOINTS];     /* 1 = no position: follow seg's rotation */
    int n;                               /* source joints */
    short role[QUAMO_JOINT_MATCH_MAX];   /* SMPL joint whose position it gives, else -1 */
    unsigned char why[QUAMO_JOINT_MATCH_MAX]; /* quamo_jm_reason */
    int skipped[QUAMO_JM_REASONS];       /* counts by reason */
    int from_file;                       /* 1 = read from a joint-map file */
} quamo_joint_match;

/* Matches sk to SMPL-24 by names and tree. Returns QUAMO_OK, or QUAMO_ERR_UNSUPPORTED when a
 * joint SMPL needs (pelvis, hips, knees, ankles, shoulders, elbows, wrists, neck or head) has no
 * source joint, with quamo_last_error naming file, the source root and every missing SMPL
 * joint. */
quamo_err quamo_joint_match_infer(const quamo_skeleton_desc *sk, quamo_joint_match *m,
                                  const char *file);

/* Reads a joint-map file (docs/mocap.md "Joint-map file") for sk into m. Lines:
 *   SMPL_JOINT SOURCE|- [offset X Y Z] [twist SOURCE|-] [rotation-only]
 * names in double quotes may hold spaces; '#' starts a comment; SMPL joints not listed have no
 * source. Returns QUAMO_OK, or QUAMO_ERR_IO / QUAMO_ERR_PARSE / QUAMO_ERR_TOO_BIG with
 * quamo_last_error naming map_path:line and the field. */
quamo_err quamo_joint_map_read(const char *map_path, const quamo_skeleton_desc *sk,
                               quamo_joint_match *m);

/* Parses a joint map held in text[0..len) (map_name is for messages); as quamo_joint_map_read. */
quamo_err quamo_joint_map_parse(const char *text, size_t len, const char *map_name,
                                const quamo_skeleton_desc *sk, quamo_joint_match *m);

/* Writes m as a joint-map file (readable by quamo_joint_map_read, the same correspondence)
 * followed by '#' lines naming the skipped joints by reason, into buf[0..cap) (cut, NUL-ended,
 * when cap is short). Returns the length it needed. */
size_t quamo_joint_map_format(const quamo_joint_match *m, const quamo_skeleton_desc *sk,
                              char *buf, size_t cap);

/* The reason's word for reports ("finger", "face", ...). */
const char *quamo_jm_reason_name(quamo_jm_reason r);

#ifdef __cplusplus
}
#endif

#endif
