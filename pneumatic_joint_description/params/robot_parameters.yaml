# The parameter of every node that serves a robot (plant, controller, ILC), in
# generate_parameter_library's schema (pneumatic_joint_runtime.parameter_schema).
robot_node:
  robot:
    type: string
    default_value: ""
    description: >-
      Robot description: the name of a robot in share/pneumatic_joint_description/robots or
      the path of a robot YAML file; the node serves all its joints, in the file's order, each
      with the profile, load and gains its description and gains_file give it. Empty: a robot
      of one joint, described by the node's per-joint parameters (profile, joint_name,
      initial_angle_deg, initial pressures, load_torque and the gain parameters).
    read_only: true
