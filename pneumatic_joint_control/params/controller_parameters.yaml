# Parameters of the controller node, in generate_parameter_library's schema
# (pneumatic_joint_runtime.parameter_schema). The node also has the shared groups realtime_node
# (pneumatic_joint_runtime/params/realtime_parameters.yaml) and controller_gains
# (gains_parameters.yaml) and robot_node (pneumatic_joint_description/params/
# robot_parameters.yaml: which robot it controls). return_hold's default is the trial cycle's DEFAULT_RETURN_HOLD
# (pneumatic_joint_control.trial_cycle): pneumatic_joint_control.controller_parameters
# supplies it.
controller:
  profile:
    type: string
    default_value: default_joint
    description: >-
      The one joint's profile (nominal model) when robot is empty: the name of a profile in
      share/pneumatic_joint_description/joints or the path of a profile YAML file.
    read_only: true
  joint_name:
    type: string
    default_value: joint
    description: >-
      The one joint's name when robot is empty (a JointTrajectory request must name it, or
      no joint).
    read_only: true
  mode:
    type: string
    default_value: realtime
    description: Timing mode.
    read_only: true
    validation:
      one_of<>: [[realtime, lockstep]]
  rate_hz:
    type: double
    default_value: 1000.0
    description: Control rate, Hz (also the trajectory sample rate).
    read_only: true
    validation:
      bounds<>: [100.0, 10000.0]
  rest_time:
    type: double
    default_value: 0.5
    description: Rest phase before each trial, holding the start angle, s.
    read_only: true
    validation:
      bounds<>: [0.0, 60.0]
  return_hold:
    type: double
    description: >-
      Hold at the start angle that ends the trial cycle of a trajectory ending elsewhere than
      it starts (the learned way back to the start), s.
    read_only: true
    validation:
      bounds<>: [0.0, 60.0]
  max_duration:
    type: double
    default_value: 120.0
    description: Longest trajectory a request may ask for, s.
    validation:
      bounds<>: [0.01, 600.0]
  watchdog_timeout:
    type: double
    default_value: 0.02
    description: >-
      Realtime: silence of the plant (no state) after which the valves close and a running
      trial is aborted, s; counted while the controller is awake, so that a pause of its own
      process adds at most a few periods.
    validation:
      bounds<>: [0.002, 1.0]
  catch_up_limit:
    type: int
    default_value: 10
    description: >-
      Realtime: trial samples whose plant states never reached the controller (it stalled
      longer than its plant_state queue holds) are played with the next measurement if they
      are at most this many (the trial stays complete and can teach); more are skipped and the
      trial is not learned from. 0: always skip.
    read_only: true
    validation:
      bounds<>: [0, 100]
  sample_chunk:
    type: int
    default_value: 50
    description: >-
      Trial samples per TrialSample message: the controller publishes a trial's samples in
      chunks of this many consecutive control steps (and the last, shorter chunk of a trial
      before its result) instead of a message per step, which costs the loop more than its
      step. 1: a message per step.
    read_only: true
    validation:
      bounds<>: [1, 1000]
  plant_timeout:
    type: double
    default_value: 2.0
    description: >-
      Lockstep: wall time without a plant state after which a run in progress is aborted (a
      waiting plant repeats its state every 50 ms), s.
    validation:
      bounds<>: [0.1, 600.0]
  table_wait_timeout:
    type: double
    default_value: 5.0
    description: >-
      Lockstep: longest wall time to wait for the ILC's table of the next trial before running
      it without, s.
    validation:
      bounds<>: [0.0, 60.0]
