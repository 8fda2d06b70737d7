# A six-axis pneumatic cobot in the spirit of the paper's robot: the paper's joint
# (default_joint) for the four axes near the base, the hand axis of Remark 4.1 for the last
# two. Each load is the gravity torque of the link the joint carries, -m g l sin(phi + phi0)
# (mass in kg, length to the centre of mass in m, phi0: the link's angle from the vertical
# at phi = 0); an axis about the vertical or about its link's own axis carries none.
name: cobot6
joints:
  - name: base_yaw          # about the vertical
    profile: default_joint
  - name: shoulder_pitch
    profile: default_joint
    load: {mass: 0.6, length: 0.25, offset_deg: 0.0}     # m g l 1.47 N m of 6
  - name: elbow_pitch
    profile: default_joint
    load: {mass: 0.5, length: 0.2, offset_deg: 20.0}     # 0.98 N m
  - name: wrist_pitch
    profile: default_joint
    load: {mass: 0.3, length: 0.15, offset_deg: 0.0}     # 0.44 N m
  - name: hand_pitch
    profile: hand_axis
    load: {mass: 0.1, length: 0.08, offset_deg: 0.0}     # 0.08 N m of 0.6
  - name: hand_roll         # about its link's own axis
    profile: hand_axis
