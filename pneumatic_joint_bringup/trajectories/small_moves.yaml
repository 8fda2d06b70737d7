# Small moves near stiction: 1-3° steps, 0.4 s moves, 0.8 s plateaus, closed.
name: small_moves
preset: waypoints
start: {angle_deg: 0, hold: 0.5}
segments:
  - {angle_deg: 2, move_time: 0.4, hold: 0.8}
  - {angle_deg: -1, move_time: 0.4, hold: 0.8}
  - {angle_deg: 2, move_time: 0.4, hold: 0.8}
  - {angle_deg: 0, move_time: 0.4, hold: 0.5}
