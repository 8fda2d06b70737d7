# Parameters of every node that serves a whole robot (robot_plant, robot_controller,
# robot_ilc), in generate_parameter_library's schema (pneumatic_joint_runtime.parameter_schema).
robot_node:
  robot:
    type: string
    default_value: cobot6
    description: >-
      Robot description: the name of a robot in share/pneumatic_joint_description/robots or
      the path of a robot YAML file. The node serves all its joints, in the file's order.
    read_only: true
