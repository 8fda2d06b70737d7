# Per-joint tuning of the learning laws: overrides of pneumatic_joint_ilc.laws.LAW_DEFAULTS
# (which are tuned for the default joint). `profiles` maps a joint profile name to
# law -> parameter -> value; a parameter set explicitly (node parameter, --law-param) wins.
# Every value here still passes the convergence check (eq. 20a) on the joint's model.
profiles:
  hand_axis:
    feedback:
      # The hand axis' friction is ~30 % of its torque (default joint ~7 %): with the default
      # 15 Hz Q the table's breakaway spikes grow until trial ~15 and the error jumps back up
      # (8.5x in 20 trials, not monotone). A 10 Hz Q learns them more slowly but
      # monotonically: 8.70° -> 0.47° in 20 trials (18.5x), and holds over 200 trials.
      q_cutoff_hz: 10.0
