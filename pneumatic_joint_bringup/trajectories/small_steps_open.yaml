# Small steps in one direction, open: 0 -> 1° -> 2.5° -> 3°.
name: small_steps_open
preset: waypoints
start: {angle_deg: 0, hold: 0.5}
segments:
  - {angle_deg: 1, move_time: 0.3, hold: 0.6}
  - {angle_deg: 2.5, move_time: 0.3, hold: 0.6}
  - {angle_deg: 3, move_time: 0.3, hold: 0.5}
