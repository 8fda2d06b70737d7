# Fast and slow moves mixed, short and long plateaus, open: ends at -15°.
name: mixed_fast_slow
preset: waypoints
start: {angle_deg: 0, hold: 0.3}
segments:
  - {angle_deg: 50, move_time: 0.5, hold: 0.2}
  - {angle_deg: 40, move_time: 1.5, hold: 1.5}
  - {angle_deg: -40, move_time: 0.8, hold: 0.3}
  - {angle_deg: -15, move_time: 2.0, hold: 0.5}
