# Moves at the joint's velocity limit (60° in 0.4 s: 5.7 of 6 rad/s, 49 of 60 rad/s²), short
# plateaus (0.2 s), open: ends at 30°.
name: velocity_limit
preset: waypoints
start: {angle_deg: 0, hold: 0.5}
segments:
  - {angle_deg: 60, move_time: 0.4, hold: 0.2}
  - {angle_deg: 0, move_time: 0.4, hold: 0.2}
  - {angle_deg: -60, move_time: 0.4, hold: 0.2}
  - {angle_deg: -30, move_time: 0.3, hold: 0.5}
