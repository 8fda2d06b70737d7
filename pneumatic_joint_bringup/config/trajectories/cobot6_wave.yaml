# A wave of cobot6 (pneumatic_joint_description/robots/cobot6.yaml): every joint leaves 0,
# visits one or two angles and comes back to rest at 0, each with its own amplitude and
# timing; at most 3 s, so the joints that finish early hold 0 until the last one is back.
# Peaks: at most 2.4 rad/s and 13 rad/s² (septic moves: 2.19 d/T and 7.51 d/T²), against
# 6 rad/s, 60 rad/s² and ±125° for both profiles.
name: cobot6_wave
joints:
  base_yaw:                   # 0 -> 40° -> 0, slow
    preset: rest_move
    move_time: 0.9
    plateaus:
      - {hold: 0.3, angle_deg: 0}
      - {hold: 0.5, angle_deg: 40}
      - {hold: 0.4, angle_deg: 0}
  shoulder_pitch:             # 0 -> 30° -> -20° -> 0
    preset: rest_move
    move_time: [0.6, 0.8, 0.6]
    plateaus:
      - {hold: 0.2, angle_deg: 0}
      - {hold: 0.3, angle_deg: 30}
      - {hold: 0.3, angle_deg: -20}
      - {hold: 0.2, angle_deg: 0}
  elbow_pitch:                # 0 -> -35° -> 0
    preset: waypoints
    start: {angle_deg: 0, hold: 0.4}
    segments:
      - {angle_deg: -35, move_time: 0.7, hold: 0.6}
      - {angle_deg: 0, move_time: 0.7, hold: 0.3}
  wrist_pitch:                # 0 -> 25° -> 0, quick moves, a long plateau
    preset: rest_move
    move_time: 0.5
    plateaus:
      - {hold: 0.6, angle_deg: 0}
      - {hold: 0.7, angle_deg: 25}
      - {hold: 0.5, angle_deg: 0}
  hand_pitch:                 # 0 -> 15° -> -15° -> 0
    preset: rest_move
    move_time: 0.6
    plateaus:
      - {hold: 0.3, angle_deg: 0}
      - {hold: 0.3, angle_deg: 15}
      - {hold: 0.3, angle_deg: -15}
      - {hold: 0.2, angle_deg: 0}
  hand_roll:                  # 0 -> 45° -> 0
    preset: rest_move
    move_time: 0.8
    plateaus:
      - {hold: 0.2, angle_deg: 0}
      - {hold: 0.6, angle_deg: 45}
      - {hold: 0.4, angle_deg: 0}
