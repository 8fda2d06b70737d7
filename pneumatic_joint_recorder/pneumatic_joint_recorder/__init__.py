"""The rosbag2-compatible MCAP recorder of the pneumatic joint stack and its bag writer."""
