# Per-joint tuning of the learning laws: overrides of pneumatic_joint_ilc.laws.LAW_DEFAULTS
# (which are tuned for the default joint). `profiles` maps a joint profile name to
# law -> parameter -> value; a parameter set explicitly (node parameter, --law-param) wins.
# Every value here still passes the convergence check (eq. 20a) on the joint's model.
profiles:
  hand_axis:
    feedback:
      # The hand axis' friction is ~30 % of its torque (default joint ~7 %) and its loop cannot
      # damp the Stribeck dip (controller.yaml). Its breakaway torques are learned with a
      # slower, smoother update than the default joint's: a Gaussian Q at 10 Hz, γ 0.7, v 8.
      gain: 0.7
      delay: 8
      q_filter: gaussian
      q_cutoff_hz: 10.0
    p:
      # The default joint's k_p,ILC scaled with the inertia (0.002 / 0.02 kg m²): the same
      # loop shape, the same bound.
      gain: 1.0
    pd:
      gain: 1.0
      derivative_gain: 0.002
