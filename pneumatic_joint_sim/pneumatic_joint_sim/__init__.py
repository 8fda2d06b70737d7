"""Simulated pneumatic swivel joint and its ROS 2 plant node."""
