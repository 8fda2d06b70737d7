# Parameters of every node with a realtime loop (the plant and the controller in realtime
# mode), in generate_parameter_library's schema (pneumatic_joint_runtime.parameter_schema).
realtime_node:
  realtime_priority:
    type: int
    # The SCHED_FIFO priority ros2_control's controller manager asks for its update loop (its
    # userdoc, "Determinism").
    default_value: 50
    description: >-
      Realtime: SCHED_FIFO priority of every thread of the process (its 1 kHz loop, the
      executor, the middleware's threads that deliver the 1 kHz messages); 0: normal
      scheduling. Needs CAP_SYS_NICE or an rtprio limit; without either the node runs normally
      scheduled and says so.
    read_only: true
    validation:
      bounds<>: [0, 99]
  timing_report_period:
    type: double
    default_value: 1.0
    description: "Realtime: period of the loop_timing report, s."
    read_only: true
    validation:
      bounds<>: [0.1, 60.0]
