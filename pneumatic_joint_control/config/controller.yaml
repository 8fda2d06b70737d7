# Gains of the joint controller (pneumatic_joint_control.joint_controller.ControllerGains), the
# shipped default: the stiction-damped loop for learning. SI units. Top-level keys: the default
# joint; `profiles` overrides them per joint profile name (load_gains(path, profile_name)).
# controller_paper.yaml holds the paper-like PI loop (ki 39.06, kd 0.75, pressure gain 150).
#
# Position loop: tau = J phi_dd_d + kd (phi_dot_d - phi_dot) + kp e + ki int e (paper eq. 10
#   plus flatness feedforward and a velocity term). kp is that of the paper-like loop (a
#   triple real pole at 12.5 rad/s: kp = 3 J w², J = 0.02 kg m²).
# No integral action (ki = 0): the learned table supplies what an integrator would, the steady
#   torque against friction, and supplies it the same way in every trial. An integrator's
#   state on a plateau where static friction holds the joint depends on the trial's history,
#   so the next breakaway comes at another moment in every trial, which is what the learning
#   cannot follow (on the suite: median 58x in 20 trials with ki 39, 111x without). The price:
#   without learning (and in the first trial of a trajectory) the friction's offsets on the
#   plateaus stay.
# Damping: just after a breakaway the Stribeck friction falls with speed at up to
#   (tau_s - tau_c) sqrt(2) exp(-1/2) / omega_s = 2.57 N m s/rad, more than a light velocity
#   term plus the viscous friction can damp, so the motion there is locally unstable and does
#   not repeat from trial to trial, which is what iterative learning needs. kd = 3 damps it
#   (kd + b = 3.05 N m s/rad).
# Pressure loop (paper eq. 9): nu_i = pdot_i,d - k_i (p_i - p_i,d). The rate of the kd term is
#   not fed forward to the pressure loop (see position_controller), so the damping loop's
#   crossover kd/J = 150 1/s needs a faster pressure loop: k_i = 500 1/s (3.3x; with the 2 ms
#   valve lag, phase margin ~40°).
# Trial 1 (no learning) tracks the default trajectory to ~2.3° (the paper-like loop: ~1.7°,
#   paper: ~1.8°); the learned trials are what this loop is for.
kp: 9.375             # N m/rad
ki: 0.0               # N m/(rad s)
kd: 3.0               # N m s/rad
pressure_gain: 500.0  # 1/s, k_i of eq. 9, both chambers
# |tau| limit (PI + ILC), N m. null: the largest torque whose pressure demands stay inside the
# clamps around p_m, 2 V_spec min(p_supply - margin - p_m, p_m - p_atm - margin) = 5.6 N m for
# the default joint. The anti-windup acts at this limit.
torque_limit: null
# Pressure demands are clamped to [p_atm + margin, p_supply - margin], Pa: twice the plant's
# valve fade-out band (1e4 Pa before supply/ambient), so a demand is always reachable.
pressure_margin: 2.0e+4
# |e| below which the PI does not integrate, rad (no integrator here; controller_paper.yaml
# keeps a deadband of 2e-4 rad).
integral_deadband: 0.0

profiles:
  # Hand axis (J = 0.002 kg m²): the default joint's gains scaled with J (the same kd/J).
  # Its Stribeck slope (1.03 N m s/rad) is steeper than this kd (damping it fully would need
  # kd/J ~500 1/s, beyond the pressure loop); its friction is large relative to its torque
  # (paper Remark 4.1).
  hand_axis:
    kp: 0.9375
    kd: 0.3
