"""Runs of the pneumatic joint stack: the experiment command (offline, lockstep, realtime), the rosbag2 MCAP recorder, the convergence report and the demo."""
