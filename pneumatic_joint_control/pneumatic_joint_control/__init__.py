"""1 kHz joint controller: flatness-based pressure loop, PI position loop with feedforward, torque split, trajectories run trial after trial by service."""
