# Ends where it starts: 0 -> 30° -> 0 -> -60° -> 0.
name: closed_waypoints
preset: waypoints
start: {angle_deg: 0, hold: 0.5}
segments:
  - {angle_deg: 30, move_time: 0.6, hold: 0.8}
  - {angle_deg: 0, move_time: 0.6, hold: 0.8}
  - {angle_deg: -60, move_time: 0.9, hold: 0.8}
  - {angle_deg: 0, move_time: 0.9, hold: 0.5}
