# Unitree G1 (29 DoF), the human-to-robot mapping of docs/retarget.md ("Mapping files").
# Correspondences after GMR's smplx_to_g1 table (body pairs and weights as a reference); the
# rest angles are the G1 posture of the SMPL T-pose: arms out sideways (shoulder roll ±90°),
# elbows straight (the G1's zero pose has them bent 90° forward, straight is +90°), palms down.
# A keypoint is built on its anchor's (the pelvis without one), its scale the robot / SMPL-
# neutral length of that segment, from the URDF's zero-pose kinematics.
robot: g1
urdf: g1_29dof_rev_1_0
root: pelvis
base: floating
root_scale: 0.8          # G1 pelvis ~0.79 m standing, SMPL ~0.95 m
limit_margin_deg: 2

home_deg: {}             # the zero pose: legs straight, arms down, elbows bent forward

chains:
  # legs: hip pitch-roll-yaw from the pelvis, knee, ankle pitch-roll
  - {joints: [left_hip_pitch_joint, left_hip_roll_joint, left_hip_yaw_joint], smpl: left_hip}
  - {joints: [left_knee_joint], smpl: left_knee}
  - {joints: [left_ankle_pitch_joint, left_ankle_roll_joint], smpl: left_ankle}
  - {joints: [right_hip_pitch_joint, right_hip_roll_joint, right_hip_yaw_joint], smpl: right_hip}
  - {joints: [right_knee_joint], smpl: right_knee}
  - {joints: [right_ankle_pitch_joint, right_ankle_roll_joint], smpl: right_ankle}
  # waist yaw-roll-pitch: the whole SMPL spine (spine1..3) relative to the pelvis
  - {joints: [waist_yaw_joint, waist_roll_joint, waist_pitch_joint], smpl: spine3, from: pelvis}
  # arms: the shoulder relative to the chest (through the collar, which the G1 does not have)
  - joints: [left_shoulder_pitch_joint, left_shoulder_roll_joint, left_shoulder_yaw_joint]
    smpl: left_shoulder
    from: spine3
    rest_deg: [0, 90, 0]
  - {joints: [left_elbow_joint], smpl: left_elbow, rest_deg: [90]}
  - {joints: [left_wrist_roll_joint, left_wrist_pitch_joint, left_wrist_yaw_joint], smpl: left_wrist}
  - joints: [right_shoulder_pitch_joint, right_shoulder_roll_joint, right_shoulder_yaw_joint]
    smpl: right_shoulder
    from: spine3
    rest_deg: [0, -90, 0]
  - {joints: [right_elbow_joint], smpl: right_elbow, rest_deg: [90]}
  - {joints: [right_wrist_roll_joint, right_wrist_pitch_joint, right_wrist_yaw_joint], smpl: right_wrist}

bodies:
  # a body's point (offset, link frame) is where the robot has the SMPL joint: torso at the
  # chest (SMPL spine3 height, scaled), hips at the hip pitch joint, shoulders at the roll joint
  - {link: torso_link, smpl: spine3, orientation_weight: 1, scale: 0.8, offset: [0, 0, 0.21]}
  - {link: left_hip_yaw_link, smpl: left_hip, orientation_weight: 1, offset: [-0.0197, -0.052, 0.1541]}
  - {link: left_knee_link, smpl: left_knee, position_weight: 2, orientation_weight: 1, scale: 0.88,
     anchor: left_hip_yaw_link}
  - {link: left_ankle_roll_link, smpl: left_ankle, position_weight: 20, orientation_weight: 1,
     scale: 0.74, anchor: left_knee_link}
  - {link: right_hip_yaw_link, smpl: right_hip, orientation_weight: 1, offset: [-0.0197, 0.052, 0.1541]}
  - {link: right_knee_link, smpl: right_knee, position_weight: 2, orientation_weight: 1, scale: 0.88,
     anchor: right_hip_yaw_link}
  - {link: right_ankle_roll_link, smpl: right_ankle, position_weight: 20, orientation_weight: 1,
     scale: 0.74, anchor: right_knee_link}
  - {link: left_shoulder_yaw_link, smpl: left_shoulder, orientation_weight: 1, scale: 0.57,
     anchor: torso_link, offset: [0, -0.0062, 0.1032]}
  - {link: left_elbow_link, smpl: left_elbow, position_weight: 2, orientation_weight: 1, scale: 0.72,
     anchor: left_shoulder_yaw_link}
  - {link: left_rubber_hand, smpl: left_hand, position_weight: 4, orientation_weight: 1, scale: 0.64,
     anchor: left_elbow_link}
  - {link: right_shoulder_yaw_link, smpl: right_shoulder, orientation_weight: 1, scale: 0.57,
     anchor: torso_link, offset: [0, 0.0062, 0.1032]}
  - {link: right_elbow_link, smpl: right_elbow, position_weight: 2, orientation_weight: 1, scale: 0.72,
     anchor: right_shoulder_yaw_link}
  - {link: right_rubber_hand, smpl: right_hand, position_weight: 4, orientation_weight: 1, scale: 0.64,
     anchor: right_elbow_link}
