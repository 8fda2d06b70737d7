"""Iterative learning control node: learns the feedforward torque table of a repeated trajectory from each trial's error."""
