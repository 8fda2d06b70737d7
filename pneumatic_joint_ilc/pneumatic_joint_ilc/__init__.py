"""Iterative learning control node for the pneumatic joint."""
