# Parameters of every node on the stack's streams (the plant, the controller, the ILC, the
# recorder), in generate_parameter_library's schema (pneumatic_joint_runtime.parameter_schema).
# The key and the MAC: pneumatic_joint_runtime.membership; docs/security.md.
membership:
  key_file:
    type: string
    default_value: ""
    description: >-
      The stack's key file: every stream message is signed and verified with its key (a
      message without a valid MAC is ignored and counted). "": $ROS_HOME/pneumatic_joint/stack.key
      ($ROS_HOME defaults to ~/.ros), created by the first node that needs it. Give every node
      of one stack the same file; a key file must be a regular file of mode 0600 of this user,
      with 32 bytes.
    read_only: true
  authenticate:
    type: bool
    default_value: true
    description: >-
      Sign and verify the stream messages. false (for benchmarks and trusted single-user
      setups only): messages go out without a MAC and every message is taken, so any process
      on the domain can command the plant or teach the ILC; the nodes of a stack must agree.
    read_only: true
