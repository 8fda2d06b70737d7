# ROS parameters of the default_joint joint's nodes (--params-file): its profile, its gains
# (config/controller.yaml) and its learning-law tuning (config/learning.yaml). Rendered from those
# files by `python -m pneumatic_joint_bringup.joint_params_files`: edit them, not this file.
/**:
  ros__parameters:
    profile: default_joint
    kp: 9.375
    ki: 0.0
    kd: 3.0
    pressure_gain: 500.0
    torque_limit: 0.0
    pressure_margin: 20000.0
    integral_deadband: 0.0
    learning_file: package://pneumatic_joint_bringup/config/learning.yaml
