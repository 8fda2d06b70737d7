"""ROS 2 plumbing of the stack's nodes: loops, realtime scheduling, QoS, parameters, node main."""
