# A long one: 60 s, twelve moves of 1 s with 4 s plateaus, across the range, open (ends at 40°).
name: long_60s
preset: rest_move
move_time: 1.0
plateaus:
  - {hold: 4.0, angle_deg: 0}
  - {hold: 4.0, angle_deg: 40}
  - {hold: 4.0, angle_deg: -20}
  - {hold: 4.0, angle_deg: 80}
  - {hold: 4.0, angle_deg: 10}
  - {hold: 4.0, angle_deg: -70}
  - {hold: 4.0, angle_deg: -30}
  - {hold: 4.0, angle_deg: 50}
  - {hold: 4.0, angle_deg: 20}
  - {hold: 4.0, angle_deg: -50}
  - {hold: 4.0, angle_deg: 0}
  - {hold: 4.0, angle_deg: 60}
  - {hold: 0.0, angle_deg: 40}
