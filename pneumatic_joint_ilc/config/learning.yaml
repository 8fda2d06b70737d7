# Per-joint tuning of the learning laws: overrides of pneumatic_joint_ilc.laws.LAW_DEFAULTS
# (which are tuned for the default joint). `profiles` maps a joint profile name to
# law -> parameter -> value; a parameter set explicitly (node parameter, --law-param) wins.
# Every value here still passes the convergence check (eq. 20a) on the joint's model.
profiles:
  hand_axis:
    feedback:
      # The hand axis' friction is ~30 % of its torque (default joint ~7 %) and its loop does
      # not damp the Stribeck dip fully (controller.yaml): a smaller γ than the default
      # joint's (0.5) keeps its breakaways from being overcorrected.
      gain: 0.3
    p:
      # The default joint's k_p,ILC scaled with the inertia (0.002 / 0.02 kg m²): the same
      # loop shape, the same bound.
      gain: 1.0
    pd:
      gain: 1.0
      derivative_gain: 0.002
