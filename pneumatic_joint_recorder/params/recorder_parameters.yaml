# Parameters of the recorder node, in generate_parameter_library's schema
# (pneumatic_joint_runtime.parameter_schema). storage_preset's default and allowed values are
# the bag writer's (DEFAULT_STORAGE_PRESET, STORAGE_PRESETS of
# pneumatic_joint_recorder.bag_writer), the default topics the stack's (STACK_TOPIC_TYPES of
# pneumatic_joint_recorder.stack_topics, which gives each its type):
# pneumatic_joint_recorder.recorder_parameters supplies them.
recorder:
  output:
    type: string
    default_value: ""
    description: >-
      Bag directory to create (it must not exist). Empty:
      runs/bag_<YYYY_MM_DD-HH_MM_SS> in the working directory.
    read_only: true
  topics:
    type: string_array
    # Default: the topics of one joint stack and of a robot's (relative: they follow the
    # node's namespace) and /clock.
    description: >-
      Topics to record; relative names are resolved in the node's namespace (and remapped).
    read_only: true
  max_bag_size_mb:
    type: double
    default_value: 0.0
    description: >-
      Start a new bag file <name>_<i>.mcap once the current one holds this many megabytes
      (10^6 bytes); 0: no split.
    read_only: true
    validation:
      bounds<>: [0.0, 1.0e+6]
  discovery_period:
    type: double
    default_value: 0.5
    description: How often the graph is polled for the topics, s.
    read_only: true
    validation:
      bounds<>: [0.05, 60.0]
  storage_preset:
    type: string
    description: MCAP storage preset, as rosbag2_storage_mcap's.
    read_only: true
  queue_depth:
    type: int
    default_value: 10000
    description: Depth of each subscription's queue (KEEP_LAST).
    read_only: true
    validation:
      bounds<>: [1, 100000]
