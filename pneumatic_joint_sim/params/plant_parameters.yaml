# Parameters of the plant node, in generate_parameter_library's schema
# (pneumatic_joint_runtime.parameter_schema). The node also has the shared group
# realtime_node (pneumatic_joint_runtime/params/realtime_parameters.yaml) and robot_node
# (pneumatic_joint_description/params/robot_parameters.yaml: which robot it simulates). The
# per-joint parameters (profile, joint_name, initial_*, load_torque) describe the one joint of
# an empty robot; a robot's description gives its joints' (each starts at 0 rad, at rest).
plant:
  profile:
    type: string
    default_value: default_joint
    description: >-
      The one joint's profile when robot is empty: the name of a profile in share/pneumatic_joint_description/joints or the
      path of a profile YAML file.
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
    description: Simulation step rate, Hz.
    read_only: true
    validation:
      bounds<>: [100.0, 10000.0]
  friction:
    type: bool
    default_value: true
    description: "Plant friction on (false: the profile's friction is switched off)."
    read_only: true
  noise:
    type: bool
    default_value: false
    description: Sensor noise on (at the levels of the noise_* parameters).
    read_only: true
  noise_angle_std_deg:
    type: double
    default_value: 0.005
    description: Angle sensor noise, standard deviation, deg.
    read_only: true
    validation:
      bounds<>: [0.0, 5.0]
  noise_velocity_std:
    type: double
    default_value: 0.0
    description: Velocity sensor noise, standard deviation, rad/s.
    read_only: true
    validation:
      bounds<>: [0.0, 10.0]
  noise_pressure_std_pa:
    type: double
    default_value: 500.0
    description: Pressure sensor noise, standard deviation, Pa.
    read_only: true
    validation:
      bounds<>: [0.0, 1.0e+5]
  seed:
    type: int
    default_value: 0
    description: Seed of the sensor noise generator.
    read_only: true
    validation:
      bounds<>: [0, 2147483647]
  initial_angle_deg:
    type: double
    default_value: 0.0
    description: Initial (and reset) joint angle, deg.
    read_only: true
    validation:
      bounds<>: [-135.0, 135.0]
  initial_pressure_1_pa:
    type: double
    default_value: 0.0
    description: "Initial chamber 1 pressure, Pa (0: the profile's mean pressure)."
    read_only: true
    validation:
      bounds<>: [0.0, 2.0e+6]
  initial_pressure_2_pa:
    type: double
    default_value: 0.0
    description: "Initial chamber 2 pressure, Pa (0: the profile's mean pressure)."
    read_only: true
    validation:
      bounds<>: [0.0, 2.0e+6]
  load_torque:
    type: double
    default_value: 0.0
    description: External load torque on the one joint when robot is empty, N m.
    validation:
      bounds<>: [-50.0, 50.0]
  command_timeout:
    type: double
    default_value: 0.0
    description: >-
      Realtime: age of the latest command after which the valves close, s (0: 0.02).
      Lockstep: wall time a connected controller may take to answer a step before it is done
      with the valves closed, s (0: 10).
    validation:
      bounds<>: [0.0, 60.0]
  command_delay_steps:
    type: int
    default_value: 2
    description: >-
      Realtime: steps between a state and the integration that uses its answer: step n -> n+1
      is integrated with the command answering step n + 1 - this (1: the state just
      published, as in lockstep; the controller then has one period for its round trip). A
      late answer is replaced by the newest older command and counted
      (loop_timing.late_commands).
    read_only: true
    validation:
      bounds<>: [1, 100]
  joint_state_decimation:
    type: int
    default_value: 10
    description: Publish sensor_msgs/JointState every N steps.
    read_only: true
    validation:
      bounds<>: [1, 1000]
  joint_name:
    type: string
    default_value: joint
    description: >-
      The one joint's name when robot is empty, in sensor_msgs/JointState; the robot's name
      is the header's frame_id.
    read_only: true
  clock_decimation:
    type: int
    default_value: 10
    description: >-
      Lockstep: publish /clock every N steps (the states carry the exact step time in their
      stamps; every message costs a round trip's share).
    read_only: true
    validation:
      bounds<>: [1, 1000]
