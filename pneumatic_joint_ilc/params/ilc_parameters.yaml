# Parameters of the ILC node, in generate_parameter_library's schema
# (pneumatic_joint_runtime.parameter_schema). The node also has the shared group
# controller_gains (pneumatic_joint_control/params/gains_parameters.yaml): the loop it learns
# with, and robot_node (pneumatic_joint_description/params/robot_parameters.yaml). Defaults that the cores own are supplied by pneumatic_joint_ilc.ilc_parameters:
# disturbance_ratio and disturbance_limit (pneumatic_joint_ilc.learner), law and its allowed
# values (DEFAULT_LAW, LAW_DEFAULTS of pneumatic_joint_ilc.law_config) and the law parameters'
# "not set" values (UNSET of pneumatic_joint_ilc.law_config).
ilc:
  profile:
    type: string
    default_value: default_joint
    description: >-
      The one joint's profile when robot is empty (for the closed-loop model and the torque
      limit).
    read_only: true
  joint_name:
    type: string
    default_value: joint
    description: >-
      The one joint's name when robot is empty (the hardware_id of the ILC's /diagnostics, as
      the plant's and the controller's).
    read_only: true
  learning_file:
    type: string
    default_value: ""
    description: >-
      Learning-law tuning YAML (a path, or package://<package>/<path>): overrides of the laws'
      defaults per joint profile under 'profiles' (empty: the laws' defaults).
    read_only: true
  rate_hz:
    type: double
    default_value: 1000.0
    description: Control rate of the trials, Hz.
    read_only: true
    validation:
      bounds<>: [100.0, 10000.0]
  table_dir:
    type: string
    default_value: ""
    description: >-
      Directory of the persisted tables (empty: $ROS_HOME/pneumatic_joint_ilc/tables, ROS_HOME
      defaulting to ~/.ros).
    read_only: true
  disturbance_ratio:
    type: double
    description: >-
      A complete trial whose RMS error exceeds this multiple of the last learned trial's is
      taken as disturbed (a stall, a bump: nothing that repeats) and not learned from; 0:
      learn from every complete trial; else > 1 (at or below 1 a converging run would skip
      most trials).
    read_only: true
    validation:
      bounds<>: [0.0, 100.0]
  disturbance_limit:
    type: int
    description: >-
      At most this many disturbed trials in a row are skipped; the next is learned from (the
      plant changed).
    read_only: true
    validation:
      bounds<>: [1, 1000]
  law:
    type: string
    description: >-
      Learning law: feedback (feedback-error learning), feedback_fast (two first updates of a
      new table at γ = 1, then feedback), p (the paper's P-type), pi (P-type plus the loop's
      integrator transfer; needs ki > 0), pd or norm_optimal.
  gain:
    type: double
    description: >-
      Learning gain: k_p,ILC on e of the P/PD-type law, N m/rad; γ on the feedback torque of
      the feedback law; 0: the joint's tuning (learning_file) or the law's default.
    validation:
      bounds<>: [0.0, 1000.0]
  derivative_gain:
    type: double
    description: "PD-type: gain on de/dt, N m s/rad; 0: the joint's tuning or the law's default."
    validation:
      bounds<>: [0.0, 100.0]
  delay:
    type: int
    description: "ILC delay v of [NH] eq. 13, samples; -1: the joint's tuning or the law's default."
    validation:
      bounds<>: [-1, 1000]
  q_filter:
    type: string
    description: >-
      Zero-phase Q filter: gaussian, butterworth or none; empty: the joint's tuning or the
      law's default.
    validation:
      one_of<>: [["", gaussian, butterworth, none]]
  q_cutoff_hz:
    type: double
    description: "Cutoff of the Q filter, Hz; 0: the joint's tuning or the law's default."
    validation:
      bounds<>: [0.0, 500.0]
  q_order:
    type: int
    description: >-
      Order of the Butterworth Q filter (applied forward-backward); 0: the joint's tuning or
      the law's default.
    validation:
      bounds<>: [0, 8]
  step_relaxation:
    type: double
    description: >-
      Factor of the learning step for each rise of a trial's e_max above 1.1 x the previous
      trial's, the first rise of a table not counted (hunting at breakaways); the step stays
      >= 0.25 of the law's; 1: the law's own step always; 0: the joint's tuning or the
      default (1).
    validation:
      bounds<>: [0.0, 1.0]
  forgetting:
    type: double
    description: >-
      Forgetting factor α of u_{j+1} = Q((1 - α) u_j + L e_j), 0 <= α < 1; -1: the joint's
      tuning or the law's default.
    validation:
      bounds<>: [-1.0, 0.99]
  error_weight:
    type: double
    description: >-
      Norm-optimal: weight of the error norm, 1/rad²; 0: the joint's tuning or the law's
      default.
    validation:
      bounds<>: [0.0, 1.0e+12]
  input_weight:
    type: double
    description: >-
      Norm-optimal: weight of the table change, 1/(N m)²; 0: the joint's tuning or the law's
      default.
    validation:
      bounds<>: [0.0, 1.0e+12]
  iterations:
    type: int
    description: >-
      Norm-optimal: conjugate-gradient iterations per update; 0: the joint's tuning or the
      law's default.
    validation:
      bounds<>: [0, 10000]
