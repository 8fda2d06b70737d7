# The controller gains as parameters, in generate_parameter_library's schema
# (pneumatic_joint_runtime.parameter_schema): a group that the controller and the ILC (its
# model of the loop until a run's start event carries the gains the controller runs with) both
# declare, so that either a gains file or these parameters describe the loop to both. The
# gains' defaults are the built-in gains, ControllerGains of
# pneumatic_joint_control.joint_controller: pneumatic_joint_control.gain_parameters supplies
# them.
controller_gains:
  gains_file:
    type: string
    default_value: ""
    description: >-
      Controller gains YAML (a path, or package://<package>/<path>): overrides of the built-in
      gains, per joint profile under 'profiles': every joint takes the gains of its profile.
      For the one joint of an empty robot, its gains replace the values of the gain
      parameters (kp, ki, kd, pressure_gain, torque_limit, pressure_margin,
      integral_deadband), which hold when it is empty; a robot's joints take the built-in
      gains then.
    read_only: true
  kp:
    type: double
    description: Proportional gain of the position PI, N m/rad.
    read_only: true
    validation:
      gt_eq<>: [0.0]
  ki:
    type: double
    description: Integral gain of the position PI, N m/(rad s).
    read_only: true
    validation:
      gt_eq<>: [0.0]
  kd:
    type: double
    description: Velocity (damping) gain, N m s/rad.
    read_only: true
    validation:
      gt_eq<>: [0.0]
  pressure_gain:
    type: double
    description: >-
      Gain k_i of the pressure loops ([NH] eq. 9), both chambers, 1/s; the pressure time
      constant is 1/k_i.
    read_only: true
    validation:
      gt<>: [0.0]
  torque_limit:
    type: double
    description: >-
      Limit of |tau| (PI + ILC), N m; 0: automatic, the largest torque whose pressure demands
      stay inside the clamps around p_m, 2 V_spec min(p_supply - margin - p_m, p_m - p_atm -
      margin).
    read_only: true
    validation:
      gt_eq<>: [0.0]
  pressure_margin:
    type: double
    description: Distance of the pressure demands from p_atm and p_supply, Pa.
    read_only: true
    validation:
      gt_eq<>: [0.0]
  integral_deadband:
    type: double
    description: "|e| below which the PI does not integrate, rad."
    read_only: true
    validation:
      gt_eq<>: [0.0]
