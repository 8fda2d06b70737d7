# Per-joint tuning of the learning laws: overrides of pneumatic_joint_ilc.laws.LAW_DEFAULTS
# (which are tuned for the default joint). `profiles` maps a joint profile name to
# law -> parameter -> value; a parameter set explicitly (node parameter, --law-param) wins.
# Every value here still passes the convergence check (eq. 20a) on the joint's model.
profiles:
  hand_axis:
    feedback:
      # The hand axis' friction is ~30 % of its torque (default joint ~7 %). Its breakaway
      # torques are learned monotonically only with a slower, smoother update than the
      # default joint's: a Gaussian Q at 10 Hz, γ 0.7, v 8 (and no integral deadband, see
      # controller.yaml): 8.70° -> 0.47° in 20 trials (18.5x). The default joint's tuning
      # (Butterworth 30 Hz, γ 0.8) gives 4.5x and is not monotone here; a 15 Hz Gaussian 8.5x.
      gain: 0.7
      delay: 8
      q_filter: gaussian
      q_cutoff_hz: 10.0
