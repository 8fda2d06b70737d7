# Slow moves (2.5 s) over large angles and long plateaus (2 s), open: ends at 20°.
name: slow_long_plateaus
preset: waypoints
start: {angle_deg: 0, hold: 1.0}
segments:
  - {angle_deg: 90, move_time: 2.5, hold: 2.0}
  - {angle_deg: -90, move_time: 2.5, hold: 2.0}
  - {angle_deg: 20, move_time: 2.5, hold: 1.0}
