/* tests/robot_toy.h — a small humanoid URDF and its mapping, for the data-free robot tests and
 * the mapping-file fuzz target: a waist yaw, a pitch-roll-yaw left shoulder with exactly
 * orthogonal axes (so the SMPL T-pose, roll = 90°, is exactly its gimbal lock), an elbow, a
 * continuous forearm twist, and a pitch-roll-yaw left hip with a knee. */
#ifndef QUAMO_TESTS_ROBOT_TOY_H
#define QUAMO_TESTS_ROBOT_TOY_H

#define TOY_J(name, type, parent, child, xyz, axis, limit)                                     \
    "<joint name='" name "' type='" type "'><parent link='" parent "'/><child link='" child    \
    "'/><origin xyz='" xyz "'/><axis xyz='" axis "'/>" limit "</joint>\n"
#define TOY_LIM(lo, hi) "<limit lower='" lo "' upper='" hi "' velocity='10' effort='10'/>"

static const char toy_urdf[] =
    "<?xml version='1.0'?>\n<robot name='toy'>\n"
    "<link name='pelvis'/><link name='torso'/><link name='l_sp'/><link name='l_sr'/>"
    "<link name='l_sy'/><link name='l_elbow'/><link name='l_fore'/><link name='l_hand'/>"
    "<link name='l_hp'/><link name='l_hr'/><link name='l_hy'/><link name='l_knee'/>\n"
    TOY_J("waist_yaw", "revolute", "pelvis", "torso", "0 0 0.1", "0 0 1", TOY_LIM("-2.5", "2.5"))
    TOY_J("l_sh_pitch", "revolute", "torso", "l_sp", "0 0.15 0.3", "0 1 0", TOY_LIM("-3", "3"))
    TOY_J("l_sh_roll", "revolute", "l_sp", "l_sr", "0 0 0", "1 0 0", TOY_LIM("-2", "2.5"))
    TOY_J("l_sh_yaw", "revolute", "l_sr", "l_sy", "0 0 -0.12", "0 0 1", TOY_LIM("-2.6", "2.6"))
    TOY_J("l_elbow_j", "revolute", "l_sy", "l_elbow", "0 0 -0.12", "0 1 0", TOY_LIM("-2.5", "0.2"))
    TOY_J("l_twist", "continuous", "l_elbow", "l_fore", "0 0 -0.1", "0 0 1",
          "<limit velocity='10' effort='5'/>")
    "<joint name='l_palm' type='fixed'><parent link='l_fore'/><child link='l_hand'/>"
    "<origin xyz='0 0 -0.12'/></joint>\n"
    TOY_J("l_hip_pitch", "revolute", "pelvis", "l_hp", "0 0.08 -0.05", "0 1 0", TOY_LIM("-2", "2"))
    TOY_J("l_hip_roll", "revolute", "l_hp", "l_hr", "0 0 0", "1 0 0", TOY_LIM("-1", "1"))
    TOY_J("l_hip_yaw", "revolute", "l_hr", "l_hy", "0 0 -0.05", "0 0 1", TOY_LIM("-1", "1"))
    TOY_J("l_knee_j", "revolute", "l_hy", "l_knee", "0 0 -0.3", "0 1 0", TOY_LIM("0", "2.5"))
    "</robot>\n";

static const char toy_map[] =
    "# the toy's mapping\n"
    "robot: toy\n"
    "urdf: toy\n"
    "root: pelvis\n"
    "base: floating\n"
    "root_scale: 0.5\n"
    "limit_margin_deg: 2\n"
    "home_deg: {l_knee_j: 10}\n"
    "chains:\n"
    "  - {joints: [waist_yaw], smpl: spine3, from: pelvis}\n"
    "  - joints: [l_sh_pitch, l_sh_roll, l_sh_yaw]\n"
    "    smpl: left_shoulder\n"
    "    from: spine3\n"
    "    rest_deg: [0, 90, 0]\n"
    "  - {joints: [l_elbow_j], smpl: left_elbow}\n"
    "  - {joints: [l_twist], smpl: left_wrist}\n"
    "  - {joints: [l_hip_pitch, l_hip_roll, l_hip_yaw], smpl: left_hip}\n"
    "  - {joints: [l_knee_j], smpl: left_knee}\n"
    "bodies:\n"
    "  - {link: torso, smpl: spine3, orientation_weight: 1}\n"
    "  - {link: l_sy, smpl: left_shoulder, orientation_weight: 1}\n"
    "  - {link: l_elbow, smpl: left_elbow, orientation_weight: 1}\n"
    "  - {link: l_hand, smpl: left_wrist, position_weight: 0, orientation_weight: 1,\n"
    "     offset: [0, 0, 0]}\n"
    "  - {link: l_knee, smpl: left_knee, position_weight: 1, orientation_weight: 1, scale: 0.8}\n";

#endif
