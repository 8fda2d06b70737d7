# Parameters of the Foxglove live view bridge, in generate_parameter_library's schema
# (pneumatic_joint_runtime.parameter_schema).
live_view:
  port:
    type: int
    default_value: 8765
    description: >-
      TCP port of the Foxglove WebSocket server on 127.0.0.1 (0: any free port; the log says
      which).
    read_only: true
    validation:
      bounds<>: [0, 65535]
  trial_sample_decimation:
    type: int
    default_value: 10
    description: >-
      Forward only the trial sample chunks that hold a sample whose index k is a multiple of
      this: with the controller's sample_chunk at 1 trial_sample streams at the control rate
      (1 kHz), and every 10th sample is plenty to watch without overloading this node or
      Foxglove; chunks of this many samples or more are all forwarded.
    read_only: true
    validation:
      bounds<>: [1, 1000]
