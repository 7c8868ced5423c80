# Unitree H1 (19 DoF), the human-to-robot mapping of docs/retarget.md ("Mapping files").
# The H1 has no wrists and one-axis ankles and torso: those chains keep the part of the human
# rotation about their axis (the twist). Rest angles: the H1 posture of the SMPL T-pose, arms
# out sideways (shoulder roll ±90°), elbows straight (+90°: at zero they are bent forward).
# A keypoint is built on its anchor's (the pelvis without one), its scale the robot / SMPL-
# neutral length of that segment, from the URDF's zero-pose kinematics.
robot: h1
urdf: h1_description
root: pelvis
base: floating
root_scale: 1.1          # H1 pelvis ~1.04 m standing, SMPL ~0.95 m
limit_margin_deg: 2

home_deg: {}             # the zero pose

chains:
  # legs: hip yaw-roll-pitch from the pelvis, knee, ankle (pitch only)
  - {joints: [left_hip_yaw_joint, left_hip_roll_joint, left_hip_pitch_joint], smpl: left_hip}
  - {joints: [left_knee_joint], smpl: left_knee}
  - {joints: [left_ankle_joint], smpl: left_ankle}
  - {joints: [right_hip_yaw_joint, right_hip_roll_joint, right_hip_pitch_joint], smpl: right_hip}
  - {joints: [right_knee_joint], smpl: right_knee}
  - {joints: [right_ankle_joint], smpl: right_ankle}
  # torso yaw: the twist of the whole SMPL spine (spine1..3) about the vertical
  - {joints: [torso_joint], smpl: spine3, from: pelvis}
  - joints: [left_shoulder_pitch_joint, left_shoulder_roll_joint, left_shoulder_yaw_joint]
    smpl: left_shoulder
    from: spine3
    rest_deg: [0, 90, 0]
  - {joints: [left_elbow_joint], smpl: left_elbow, rest_deg: [90]}
  - joints: [right_shoulder_pitch_joint, right_shoulder_roll_joint, right_shoulder_yaw_joint]
    smpl: right_shoulder
    from: spine3
    rest_deg: [0, -90, 0]
  - {joints: [right_elbow_joint], smpl: right_elbow, rest_deg: [90]}

bodies:
  # a body's point (offset, link frame) is where the robot has the SMPL joint: torso at the
  # chest (SMPL spine3 height, scaled), shoulders at the roll joint
  - {link: torso_link, smpl: spine3, orientation_weight: 1, scale: 0.95, offset: [0, 0, 0.3]}
  - {link: left_hip_pitch_link, smpl: left_hip, orientation_weight: 1}
  - {link: left_knee_link, smpl: left_knee, position_weight: 2, orientation_weight: 1, scale: 1.03,
     anchor: left_hip_pitch_link}
  - {link: left_ankle_link, smpl: left_ankle, position_weight: 20, orientation_weight: 1, scale: 0.93,
     anchor: left_knee_link}
  - {link: right_hip_pitch_link, smpl: right_hip, orientation_weight: 1}
  - {link: right_knee_link, smpl: right_knee, position_weight: 2, orientation_weight: 1, scale: 1.03,
     anchor: right_hip_pitch_link}
  - {link: right_ankle_link, smpl: right_ankle, position_weight: 20, orientation_weight: 1, scale: 0.93,
     anchor: right_knee_link}
  - {link: left_shoulder_yaw_link, smpl: left_shoulder, orientation_weight: 1, scale: 1.0,
     anchor: torso_link, offset: [0, 0, 0.1343]}
  - {link: left_elbow_link, smpl: left_elbow, position_weight: 2, orientation_weight: 1, scale: 1.29,
     anchor: left_shoulder_yaw_link}
  - {link: right_shoulder_yaw_link, smpl: right_shoulder, orientation_weight: 1, scale: 1.0,
     anchor: torso_link, offset: [0, 0, 0.1343]}
  - {link: right_elbow_link, smpl: right_elbow, position_weight: 2, orientation_weight: 1, scale: 1.29,
     anchor: right_shoulder_yaw_link}
