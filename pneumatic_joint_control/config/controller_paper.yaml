# The paper's loop: gains of the joint controller (ControllerGains, SI) with the position loop
# of paper eq. 10 as this project realises it (PI plus flatness feedforward and a light velocity
# term). The shipped default is controller.yaml, the stiction-damped loop; this file is the loop
# on which the paper's P-type law is measured (the suite's p_paper_loop). Top-level keys: the
# default joint; `profiles` overrides them per joint profile name.
#
# Pressure loop (paper eq. 9): nu_i = pdot_i,d - k_i (p_i - p_i,d), time constant 1/k_i.
#   k_i = 150 1/s (6.7 ms). The valve lags by 2 ms and the 1 kHz sample-and-hold adds ~0.5 ms:
#   the loop k_i/(s (1 + 0.002 s)) crosses over near 140 rad/s with ~70° phase margin (valve
#   17°, hold 4°), no overshoot. Faster gains help the friction-free error only slightly
#   (tracking is carried by the analytic pressure-rate feedforward) and amplify pressure noise.
#   The gain is discretised pole-matched, so 1/k_i is the sampled time constant too.
#
# Position loop: tau = J phi_dd_d + kd (phi_dot_d - phi_dot) + kp e + ki int e (eq. 10 plus
#   flatness feedforward and damping). With the ideal inner loop the error obeys
#   J e''' + kd e'' + kp e' + ki e = -d/dt(friction); the gains put a triple real pole at
#   -w:  kd = 3 J w,  kp = 3 J w²,  ki = J w³  (no overshoot, a plain G for the ILC).
#   w = 12.5 rad/s (2 Hz), because
#   - the rate of the kd term is not fed forward to the pressure loop (see
#     position_controller), so the damping loop's crossover kd/J = 3 w = 37.5 1/s must stay a
#     factor ~4 below k_i = 150 1/s;
#   - it is 40x below the valve corner (500 rad/s) and 250x below the 1 kHz Nyquist rate, so
#     late cycles and the valve lag do not matter for it;
#   - like the paper, the feedback alone is left with a friction error of ~1.7° on the default
#     trajectory (paper: ~1.8°), which the ILC is there to learn away (Remark 2.1); without
#     friction the error is ~0.005°. Faster poles cut the friction error (w = 18: 0.9°) but
#     break the rule above.
#   J = 0.02 kg m², w = 12.5 rad/s:
kp: 9.375            # N m/rad        3 J w²
ki: 39.0625          # N m/(rad s)    J w³
kd: 0.75             # N m s/rad      3 J w
pressure_gain: 150.0 # 1/s            k_i of eq. 9, both chambers
# |tau| limit (PI + ILC), N m. null: the largest torque whose demands stay inside the
# pressure clamps around p_m: 2 V_spec min(p_supply - margin - p_m, p_m - p_atm - margin)
# = 5.6 N m for the default joint. The anti-windup acts at this limit.
torque_limit: null
# Pressure demands are clamped to [p_atm + margin, p_supply - margin], Pa. Twice the plant's
# valve fade-out band (1e4 Pa before supply/ambient), so a demand is always reachable.
pressure_margin: 2.0e+4
# |e| below which the PI does not integrate, rad (0.0115°). Static friction holds the joint a
# hair off its plateau; without the deadband the integral of that residual ramps on for the
# whole plateau, trial after trial, the feedback-error law learns the ramp into the table, and
# dozens of trials later a plateau torque near breakaway lets the joint go early (measured:
# the fast law collapsed from 0.02° to 0.7° at trial ~35; with it, 200 trials fall monotonically
# to 0.004°). 2e-4 rad is far below the 0.5° stuck errors the loop has to remove in trial 1
# (e_max 1.6866° vs 1.6863° without) and 2.3 x the angle noise of the --noise setting; 5e-5
# rad was too small to stop the creep.
integral_deadband: 2.0e-4

profiles:
  # Hand axis (J = 0.002 kg m²): the same triple pole at 12.5 rad/s, gains scaled with J, so the
  # closed loop the ILC sees has the same shape for both joints. Its friction is large relative
  # to its torque (paper Remark 4.1): the feedback alone leaves ~9° on the default trajectory.
  hand_axis:
    kp: 0.9375
    ki: 3.90625
    kd: 0.075
    # No integral deadband: with it (2e-4 rad) the hand axis' breakaways are learned erratically
    # (5.9x in 20 trials instead of 18.5x). The price: after trial ~20 its plateau torques creep
    # up to breakaway and e_max rises again (README, Results).
    integral_deadband: 0.0
