# ±30° at 1 Hz around an offset of 20°, 5 cycles (the approach moves the joint there).
name: sine_offset
preset: sine
amplitude_deg: 30
frequency: 1.0
cycles: 5
offset_deg: 20
