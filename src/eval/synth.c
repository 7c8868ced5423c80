/* synth.c — a walking-and-gesturing SMPL-24 motion from sinusoids. */
#include "quamo/synth.h"

#include "quamo/quat.h"
#include "quamo/rng.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define DEG (M_PI / 180.0)

/* A few seeded per-motion constants: draw k + 1 of the splitmix64 stream from seed, in [0,1). */
static double s_seeded(uint64_t seed, int k)
{
    uint64_t state = seed + 0x9E3779B97F4A7C15ULL * (uint64_t)k;
    return quamo_rng_splitmix64_uniform(&state);
}

/* q = Rx(ax) ⊗ Ry(ay) ⊗ Rz(az) (intrinsic XYZ). */
static void s_euler_xyz(double ax, double ay, double az, double q[4])
{
    double a[3] = {ax, ay, az};
    quamo_quat_from_euler(a, "XYZ", q);
}

/* The pose at time t with the root at the origin horizontally (the caller places it). */
static void s_synth_pose(double t, uint64_t seed, quamo_pose *p)
{
    quamo_pose_rest(p);
    const double f = 0.9 * (1.0 + 0.06 * (s_seeded(seed, 0) - 0.5)); /* stride frequency, Hz */
    const double ph = 2.0 * M_PI * f * t + 2.0 * M_PI * s_seeded(seed, 1);
    const double amp = 1.0 + 0.1 * (s_seeded(seed, 2) - 0.5);
    const double s = sin(ph), c = cos(ph);

    /* heading turns ±20° slowly; the root translation is placed by the caller so that the
     * stance foot stays planted */
    const double turn_f = 0.05, yaw = 20.0 * DEG * sin(2.0 * M_PI * turn_f * t);
    double qyaw[4], qbody[4];
    double yaxis[3] = {0, 1, 0};
    quamo_quat_from_axis_angle(yaxis, yaw, qyaw);
    s_euler_xyz(3.0 * DEG + 2.0 * DEG * cos(2.0 * ph), 6.0 * DEG * s, 3.0 * DEG * c, qbody);
    quamo_quat_mul(qyaw, qbody, p->rot[QUAMO_PELVIS]);

    /* legs: flexion about x (negative = thigh forward); the right leg is half a cycle behind */
    for (int side = 0; side < 2; side++) {
        double sg = side == 0 ? 1.0 : -1.0;
        double phs = ph + (side ? M_PI : 0.0);
        int hip = side == 0 ? QUAMO_LEFT_HIP : QUAMO_RIGHT_HIP;
        int knee = side == 0 ? QUAMO_LEFT_KNEE : QUAMO_RIGHT_KNEE;
        int ankle = side == 0 ? QUAMO_LEFT_ANKLE : QUAMO_RIGHT_ANKLE;
        int foot = side == 0 ? QUAMO_LEFT_FOOT : QUAMO_RIGHT_FOOT;
        double hip_flex = -amp * (8.0 * DEG + 25.0 * DEG * sin(phs));
        /* the knee flexes most in swing, while the thigh moves forward */
        double kp = 0.5 * (1.0 + sin(phs - 0.9));
        double knee_flex = amp * (5.0 * DEG + 55.0 * DEG * kp * kp);
        double ankle_flex = -amp * 10.0 * DEG * sin(phs - 1.8);
        s_euler_xyz(hip_flex, sg * 4.0 * DEG * c, sg * 3.0 * DEG, p->rot[hip]);
        s_euler_xyz(knee_flex, 0, 0, p->rot[knee]);
        s_euler_xyz(ankle_flex, 0, 0, p->rot[ankle]);
        s_euler_xyz(-5.0 * DEG * kp, 0, 0, p->rot[foot]);
    }

    /* spine counter-rotates against the pelvis; slight forward lean */
    s_euler_xyz(2.0 * DEG, -3.0 * DEG * s, 0, p->rot[QUAMO_SPINE1]);
    s_euler_xyz(2.0 * DEG, -3.0 * DEG * s, -1.5 * DEG * c, p->rot[QUAMO_SPINE2]);
    s_euler_xyz(1.0 * DEG, -2.0 * DEG * s, 0, p->rot[QUAMO_SPINE3]);
    /* head: looks around slowly, nods */
    s_euler_xyz(-3.0 * DEG + 6.0 * DEG * sin(2.0 * M_PI * 0.3 * t + 1.0),
              25.0 * DEG * sin(2.0 * M_PI * 0.13 * t), 0, p->rot[QUAMO_NECK]);
    s_euler_xyz(4.0 * DEG * sin(2.0 * M_PI * 0.3 * t), 5.0 * DEG * sin(2.0 * M_PI * 0.2 * t), 0,
              p->rot[QUAMO_HEAD]);

    /* arms: down from the T-pose (about z), swing opposite to the legs (about x) */
    /* the right arm waves during the first 2.5 s of every 6 s: raised and oscillating */
    double cyc = fmod(t + 6.0 * s_seeded(seed, 3), 6.0);
    double wave = 0.0;
    if (cyc < 2.5)
        wave = sin(M_PI * cyc / 2.5);
    wave = wave * wave;
    for (int side = 0; side < 2; side++) {
        double sg = side == 0 ? 1.0 : -1.0;
        int collar = side == 0 ? QUAMO_LEFT_COLLAR : QUAMO_RIGHT_COLLAR;
        int sh = side == 0 ? QUAMO_LEFT_SHOULDER : QUAMO_RIGHT_SHOULDER;
        int el = side == 0 ? QUAMO_LEFT_ELBOW : QUAMO_RIGHT_ELBOW;
        int wr = side == 0 ? QUAMO_LEFT_WRIST : QUAMO_RIGHT_WRIST;
        double w = side == 1 ? wave : 0.0;
        double swing = amp * 20.0 * DEG * (-sg * s) * (1.0 - w);
        /* about z: 75° down from the T-pose; the waving arm goes 100° up instead */
        double lift = -sg * 75.0 * DEG * (1.0 - w) + sg * 100.0 * DEG * w;
        double qz[4], qx[4];
        double zaxis[3] = {0, 0, 1}, xaxis[3] = {1, 0, 0};
        quamo_quat_from_axis_angle(zaxis, lift, qz);
        quamo_quat_from_axis_angle(xaxis, swing, qx);
        quamo_quat_mul(qx, qz, p->rot[sh]);
        s_euler_xyz(0, 0, sg * 3.0 * DEG * c, p->rot[collar]);
        /* elbow flexion about the upper arm's local y bends the forearm forward (+z) */
        double flex = 15.0 * DEG + 10.0 * DEG * (0.5 + 0.5 * sg * s);
        double wflex = w * (50.0 * DEG + 30.0 * DEG * sin(2.0 * M_PI * 1.6 * t));
        s_euler_xyz(0, -sg * (flex + wflex), 0, p->rot[el]);
        s_euler_xyz(0, 0, sg * 8.0 * DEG * sin(2.0 * M_PI * 0.7 * t + side), p->rot[wr]);
    }
}

quamo_clip *quamo_synth_motion(double rate_hz, double seconds, uint64_t seed)
{
    if (!(rate_hz > 0 && rate_hz <= 10000) || !(seconds > 0 && seconds <= 3600)) {
        quamo_fail(QUAMO_ERR_INVALID, "synth: rate %g Hz and %g s: expected (0, 10000] Hz and "
                   "(0, 3600] s", rate_hz, seconds);
        return NULL;
    }
    int frames = (int)lround(rate_hz * seconds);
    if (frames < 3)
        frames = 3;
    quamo_clip *clip = quamo_clip_new(frames, rate_hz);
    if (!clip)
        return NULL;
    snprintf(clip->name, sizeof clip->name, "synth-walk");
    snprintf(clip->source, sizeof clip->source, "embedded");
    quamo_synth_stream stream;
    quamo_synth_stream_init(&stream, seed);
    for (int i = 0; i < frames; i++) quamo_synth_stream_next(&stream, clip->time_s[i], &clip->poses[i]);
    return clip;
}

void quamo_synth_stream_init(quamo_synth_stream *stream, uint64_t seed)
{
    memset(stream, 0, sizeof *stream);
    stream->seed = seed;
}

void quamo_synth_stream_next(quamo_synth_stream *stream, double t_s, quamo_pose *pose)
{
    /* Place the root so the lower foot is on the floor (y = 0) and does not slide: the root
     * moves by minus the stance foot's displacement relative to the pelvis. */
    s_synth_pose(t_s, stream->seed, pose);
    double pos[QUAMO_SMPL_JOINTS][3];
    quamo_smpl_fk(NULL, pose, pos, NULL); /* root at the origin */
    int stance = pos[QUAMO_LEFT_FOOT][1] < pos[QUAMO_RIGHT_FOOT][1] ? QUAMO_LEFT_FOOT
                                                                    : QUAMO_RIGHT_FOOT;
    double low = fmin(pos[QUAMO_LEFT_FOOT][1], pos[QUAMO_RIGHT_FOOT][1]);
    if (!stream->started) {
        pose->root[0] = pose->root[2] = 0.0;
        stream->started = 1;
    } else {
        pose->root[0] = stream->root[0] - (pos[stance][0] - stream->prev[stance][0]);
        pose->root[2] = stream->root[2] - (pos[stance][2] - stream->prev[stance][2]);
    }
    pose->root[1] = -low + 0.02; /* the foot joint sits about 2 cm above the sole */
    memcpy(stream->prev, pos, sizeof stream->prev);
    memcpy(stream->root, pose->root, sizeof stream->root);
}
