# Parameters of every lifecycle node of the stack (the plant, the controller, the ILC), in
# generate_parameter_library's schema (pneumatic_joint_runtime.parameter_schema).
managed_node:
  managed:
    type: bool
    default_value: false
    description: >-
      Wait for a lifecycle manager: the node starts unconfigured and is configured, activated
      and deactivated through its lifecycle services (lifecycle_msgs ChangeState); a failed
      configure is answered and the node stays up. false: the node configures and activates
      itself at start, and a configuration error ends it with exit code 2.
    read_only: true
