# ROS parameters of the hand_axis joint's nodes (--params-file): its profile, its gains
# (config/controller.yaml) and its learning-law tuning (config/learning.yaml). Rendered from those
# files by `python -m pneumatic_joint_bringup.joint_params_files`: edit them, not this file.
/**:
  ros__parameters:
    profile: hand_axis
    kp: 0.9375
    ki: 0.0
    kd: 0.3
    pressure_gain: 500.0
    torque_limit: 0.0
    pressure_margin: 20000.0
    integral_deadband: 0.0
    learning_file: package://pneumatic_joint_bringup/config/learning.yaml
