# Controller gains per joint profile: overrides of the controller's built-in gains
# (pneumatic_joint_control.joint_controller.ControllerGains, those of the default joint: the
# stiction-damped loop for learning; their values: docs/parameters.md). Top-level keys apply to
# every joint; `profiles` maps a joint profile name to its own overrides. SI units. Why these
# gains: docs/design.md, "Control". The ROS parameter files config/params/<profile>.yaml are
# rendered from this file and learning.yaml (python -m pneumatic_joint_bringup.joint_params_files).
profiles:
  # Hand axis (J = 0.002 kg m²): the default joint's gains scaled with J (the same kd/J).
  hand_axis:
    kp: 0.9375
    kd: 0.3
