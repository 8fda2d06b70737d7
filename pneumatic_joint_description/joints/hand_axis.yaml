# Hand axis (paper Remark 4.1): a tiny drive whose friction is large relative to its torque
# (static friction ~30 % of the torque at 6 bar, against ~7 % for the default joint).
name: hand_axis
v_spec: 1.0e-6          # m³/rad: 0.6 N m at 6 bar difference
phi_max_deg: 135.0
v_dead: 1.0e-6          # m³
inertia: 0.002          # kg m²
n: 1.3
r_gas: 287.0
temperature: 293.15
p_supply: 7.0e+5
p_atm: 1.0e+5
p_mean: 4.0e+5
friction:
  coulomb: 0.12
  static: 0.18
  stribeck_velocity: 0.05
  viscous: 0.01
  enabled: true
valve:
  max_mass_flow: 1.0e-4
  time_constant: 2.0e-3
limits:
  angle_margin_deg: 10.0
  max_velocity: 6.0
  max_acceleration: 60.0
