# Ends elsewhere than it starts: 0 -> 45° -> -30° -> 10°, 0.7 s moves.
name: open_waypoints
preset: waypoints
start: {angle_deg: 0, hold: 0.5}
segments:
  - {angle_deg: 45, move_time: 0.7, hold: 0.8}
  - {angle_deg: -30, move_time: 0.7, hold: 0.8}
  - {angle_deg: 10, move_time: 0.7, hold: 0.5}
