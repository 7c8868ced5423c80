/* Source skeleton -> SMPL-24 through correspondences, calibration and the alignment IK.
 * See mocap/retarget.h. */
#include "mocap/retarget.h"
#include "quamo/quat.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void quamo_retarget_init(quamo_retarget *rt, int n)
{
    memset(rt, 0, sizeof *rt);
    rt->n = n;
    rt->unit_m = 1.0;
    rt->root_scale = 1.0;
    rt->arm_drop_deg = -1;
    quamo_quat_identity(rt->axes);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        rt->corr[j].pos = -1;
        rt->corr[j].seg = -1;
        quamo_quat_identity(rt->calib[j]);
    }
}

/* world rotation of source joint s in SMPL axes */
static void s_seg_rot(const quamo_retarget *rt, const double (*rot)[4], int s, double dest[4])
{
    quamo_quat_mul(rt->axes, rot[s], dest);
}

static void s_fill(quamo_retarget *rt, const double (*pos)[3], const double (*rot)[4])
{
    quamo_align_target *tg = &rt->tg;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        const quamo_corr *c = &rt->corr[j];
        tg->known[j] = c->pos >= 0;
        tg->has_hint[j] = 0;
        tg->hint_only[j] = (uint8_t)(c->rot_only != 0);
        if (c->pos < 0) continue;
        double p[3], o[3];
        quamo_quat_rotate(rot[c->pos], c->off, o);
        for (int k = 0; k < 3; k++) p[k] = (pos[c->pos][k] + o[k]) * rt->unit_m;
        quamo_quat_rotate(rt->axes, p, tg->pos[j]);
    }
}

static double s_dist(const double a[3], const double b[3])
{
    double d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
    return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

quamo_err quamo_retarget_calibrate(quamo_retarget *rt, const double (*pos)[3],
                                   const double (*rot)[4], const char *name)
{
    if (rt->corr[QUAMO_LEFT_HIP].pos < 0 || rt->corr[QUAMO_RIGHT_HIP].pos < 0)
        return quamo_fail(QUAMO_ERR_UNSUPPORTED, "%s: skeleton has no joints mapped to the SMPL hips",
                          name);
    s_fill(rt, pos, rot);
    quamo_pose rest;
    quamo_err err = quamo_align_solve(NULL, &rt->tg, &rest, NULL);
    if (err) return err;
    double x[QUAMO_SMPL_JOINTS][3], g[QUAMO_SMPL_JOINTS][4];
    quamo_smpl_fk(NULL, &rest, x, g);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        int s = rt->corr[j].seg;
        if (s < 0) continue;
        double sr[4], inv[4];
        s_seg_rot(rt, rot, s, sr);
        quamo_quat_conj(sr, inv);
        quamo_quat_mul(inv, g[j], rt->calib[j]);
        quamo_quat_normalize(rt->calib[j], rt->calib[j]);
    }
    /* root scale from leg length: keeps SMPL's feet on the source's floor */
    const quamo_align_target *tg = &rt->tg;
    double src = 0, ref = 0;
    int legs = 0;
    const int chain[2][3] = {{QUAMO_LEFT_HIP, QUAMO_LEFT_KNEE, QUAMO_LEFT_ANKLE},
                             {QUAMO_RIGHT_HIP, QUAMO_RIGHT_KNEE, QUAMO_RIGHT_ANKLE}};
    for (int l = 0; l < 2; l++) {
        const int *c = chain[l];
        if (!tg->known[c[0]] || !tg->known[c[1]] || !tg->known[c[2]]) continue;
        src += s_dist(tg->pos[c[0]], tg->pos[c[1]]) + s_dist(tg->pos[c[1]], tg->pos[c[2]]);
        ref += s_dist(x[c[0]], x[c[1]]) + s_dist(x[c[1]], x[c[2]]);
        legs++;
    }
    rt->root_scale = legs && src > 1e-6 ? ref / src : 1.0;
    /* rest height: the vertical extent of the mapped joints (ankle to head), plus the foot */
    double lo = 1e300, hi = -1e300;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        if (!tg->known[j]) continue;
        if (tg->pos[j][1] < lo) lo = tg->pos[j][1];
        if (tg->pos[j][1] > hi) hi = tg->pos[j][1];
    }
    rt->source_height_m = hi > lo ? hi - lo : 0.0;
    /* rest pose: the upper arms' angle below horizontal (T about 0, A about 45, I about 90) */
    double drop = 0;
    int arms = 0;
    for (int s = 0; s < 2; s++) {
        const double *a = tg->pos[QUAMO_LEFT_SHOULDER + s], *b = tg->pos[QUAMO_LEFT_ELBOW + s];
        double d = s_dist(a, b);
        if (!tg->known[QUAMO_LEFT_SHOULDER + s] || !tg->known[QUAMO_LEFT_ELBOW + s] || d <= 0)
            continue;
        drop += asin(fmax(-1.0, fmin(1.0, (a[1] - b[1]) / d))) * 180.0 / 3.14159265358979323846;
        arms++;
    }
    rt->arm_drop_deg = arms ? drop / arms : -1;
    quamo_align_bone_scales(tg, rt->bone_scale);
    return QUAMO_OK;
}

quamo_err quamo_retarget_frame(quamo_retarget *rt, const double (*pos)[3],
                               const double (*rot)[4], quamo_pose *out, double *residual_deg)
{
    s_fill(rt, pos, rot);
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        int s = rt->corr[j].seg;
        if (s < 0) continue;
        double sr[4];
        s_seg_rot(rt, rot, s, sr);
        quamo_quat_mul(sr, rt->calib[j], rt->tg.hint[j]);
        rt->tg.has_hint[j] = 1;
    }
    quamo_align_stats st;
    quamo_err err = quamo_align_solve(NULL, &rt->tg, out, &st);
    if (err) return err;
    /* root from the hips, scaled by the leg-length ratio: the SMPL hips sit where the source's
     * hips are (scaled), so its feet meet the source's floor whatever the pelvis design */
    const double *pl = rt->tg.pos[QUAMO_LEFT_HIP], *pr = rt->tg.pos[QUAMO_RIGHT_HIP];
    double mr[3], m[3];
    for (int k = 0; k < 3; k++)
        mr[k] = 0.5 * (quamo_smpl_offsets_m[QUAMO_LEFT_HIP][k] +
                       quamo_smpl_offsets_m[QUAMO_RIGHT_HIP][k]);
    quamo_quat_rotate(out->rot[0], mr, m);
    for (int k = 0; k < 3; k++) out->root[k] = rt->root_scale * 0.5 * (pl[k] + pr[k]) - m[k];
    if (residual_deg) *residual_deg = st.residual_deg;
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        if (st.bone_deg[j] >= 0) {
            rt->bone_sum[j] += st.bone_deg[j];
            rt->bone_n[j]++;
        }
    return QUAMO_OK;
}

void quamo_retarget_use_match(quamo_retarget *rt, const quamo_joint_match *m,
                              const quamo_skeleton_desc *sk)
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++) {
        quamo_corr *c = &rt->corr[j];
        c->pos = m->pos[j];
        c->seg = m->seg[j];
        c->rot_only = m->rot_only[j];
        memcpy(c->off, m->off[j], sizeof c->off);
    }
    quamo_joint_map_format(m, sk, rt->jm_text, sizeof rt->jm_text);
    rt->jm_matched = m->skipped[QUAMO_JM_USED];
    rt->jm_skipped = m->n - m->skipped[QUAMO_JM_USED];
}

quamo_err quamo_retarget_match(quamo_retarget *rt, const quamo_skeleton_desc *sk,
                               const quamo_mocap_options *opt, const char *file)
{
    quamo_joint_match *m = malloc(sizeof *m);
    if (!m) return quamo_fail(QUAMO_ERR_NOMEM, "%s: out of memory", file);
    quamo_err err = opt && opt->joint_map ? quamo_joint_map_read(opt->joint_map, sk, m)
                                          : quamo_joint_match_infer(sk, m, file);
    if (err == QUAMO_OK) quamo_retarget_use_match(rt, m, sk);
    free(m);
    return err;
}

void quamo_retarget_bone_means(const quamo_retarget *rt, double dest[QUAMO_SMPL_JOINTS])
{
    for (int j = 0; j < QUAMO_SMPL_JOINTS; j++)
        dest[j] = rt->bone_n[j] ? rt->bone_sum[j] / rt->bone_n[j] : -1.0;
}

void quamo_retarget_fill_info(const quamo_retarget *rt, const char *format, int up_axis,
                              int source_joints, quamo_mocap_info *info)
{
    if (!info) return;
    snprintf(info->format, sizeof info->format, "%s", format);
    info->unit_m = rt->unit_m;
    info->up_axis = up_axis;
    info->source_joints = source_joints;
    info->source_height_m = rt->source_height_m;
    info->root_scale = rt->root_scale;
    quamo_retarget_bone_means(rt, info->bone_residual_deg);
    info->unit_given = rt->unit_given;
    info->arm_drop_deg = rt->arm_drop_deg;
    double a = rt->arm_drop_deg;
    snprintf(info->rest_pose, sizeof info->rest_pose, "%s",
             a < -30 ? "?" : a < 25 ? "T" : a < 65 ? "A" : "I");
    memcpy(info->joint_map, rt->jm_text, sizeof info->joint_map);
    info->joints_matched = rt->jm_matched;
    info->joints_skipped = rt->jm_skipped;
    memcpy(info->bone_scale, rt->bone_scale, sizeof info->bone_scale);
}
