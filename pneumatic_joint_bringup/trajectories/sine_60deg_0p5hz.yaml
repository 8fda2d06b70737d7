# ±60° at 0.5 Hz, 4 cycles (faded in and out over one period).
name: sine_60deg_0p5hz
preset: sine
amplitude_deg: 60
frequency: 0.5
cycles: 4
