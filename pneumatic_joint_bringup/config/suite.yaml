# The public trajectory suite: every learning law runs on every trajectory here
# (python -m pneumatic_joint_bringup.suite). A trajectory is a file of ../trajectories; a case
# names the joint profile it runs on and optionally a plant variant
# (pneumatic_joint_description/plants): the plant then differs from the profile, while
# controller and law keep the nominal model (the mismatch rows).
cases:
  - {trajectory: default_rest_move.yaml, profile: default_joint}
  - {trajectory: open_waypoints.yaml, profile: default_joint}
  - {trajectory: closed_waypoints.yaml, profile: default_joint}
  - {trajectory: slow_long_plateaus.yaml, profile: default_joint}
  - {trajectory: velocity_limit.yaml, profile: default_joint}
  - {trajectory: small_moves.yaml, profile: default_joint}
  - {trajectory: small_steps_open.yaml, profile: default_joint}
  - {trajectory: sine_60deg_0p5hz.yaml, profile: default_joint}
  - {trajectory: sine_offset.yaml, profile: default_joint}
  - {trajectory: mixed_fast_slow.yaml, profile: default_joint}
  - {trajectory: long_60s.yaml, profile: default_joint}
  - {trajectory: default_rest_move.yaml, profile: hand_axis}
  - {trajectory: open_waypoints.yaml, profile: hand_axis}
  - {trajectory: small_moves.yaml, profile: hand_axis}
  - {trajectory: sine_60deg_0p5hz.yaml, profile: hand_axis}
  - {trajectory: default_rest_move.yaml, profile: default_joint, plant: heavy}
  - {trajectory: open_waypoints.yaml, profile: default_joint, plant: heavy}
  - {trajectory: sine_offset.yaml, profile: default_joint, plant: heavy}
  - {trajectory: default_rest_move.yaml, profile: default_joint, plant: sticky}
  - {trajectory: open_waypoints.yaml, profile: default_joint, plant: sticky}
  - {trajectory: sine_offset.yaml, profile: default_joint, plant: sticky}
  - {trajectory: default_rest_move.yaml, profile: default_joint, plant: heavy_sticky}
  - {trajectory: open_waypoints.yaml, profile: default_joint, plant: heavy_sticky}
  - {trajectory: sine_offset.yaml, profile: default_joint, plant: heavy_sticky}
  - {trajectory: default_rest_move.yaml, profile: default_joint, plant: dead_volume}
  - {trajectory: open_waypoints.yaml, profile: default_joint, plant: dead_volume}
  - {trajectory: sine_offset.yaml, profile: default_joint, plant: dead_volume}
  - {trajectory: default_rest_move.yaml, profile: default_joint, plant: slow_valve}
  - {trajectory: open_waypoints.yaml, profile: default_joint, plant: slow_valve}
  - {trajectory: sine_offset.yaml, profile: default_joint, plant: slow_valve}
  - {trajectory: default_rest_move.yaml, profile: default_joint, plant: low_supply}
  - {trajectory: open_waypoints.yaml, profile: default_joint, plant: low_supply}
  - {trajectory: sine_offset.yaml, profile: default_joint, plant: low_supply}
# The laws of the suite: a learning law with its parameters (law_params) and the controller
# gains it runs under: a gains file in this package's config/ (gains_file; default
# controller.yaml, the shipped loop) and overrides of its values (gains).
laws:
  feedback: {law: feedback}
  norm_optimal: {law: norm_optimal}
  # The paper's P-type under the shipped loop, and under the paper-like PI loop ([NH] eq. 10).
  p: {law: p}
  p_paper_loop: {law: p, gains_file: controller_paper.yaml}
  # Under the loop with integral action that holds plateaus in trial 1 (controller_pi.yaml):
  # the default law, the paper's P-type (its gain scaled with kp, 60/9.375 x the PD loop's,
  # delay 20 samples for the faster loop) and the P-type with the integrator transfer.
  feedback_pi_loop: {law: feedback, gains_file: controller_pi.yaml}
  p_pi_loop: {law: p, gains_file: controller_pi.yaml, law_params: {gain: 60.0, delay: 20}}
  pi_pi_loop: {law: pi, gains_file: controller_pi.yaml}
  # The default law after a fast start (law_config.FAST_START), under the shipped loop.
  feedback_fast: {law: feedback_fast}
  # The same with its step halved for each repeated rise of e_max (laws.RelaxedLaw) and the
  # default joint's steady γ of 0.5 on every joint (the hand axis' tuning has 0.3 for the
  # unrelaxed law, which hunts at 0.5).
  feedback_fast_relaxed: {law: feedback_fast, law_params: {step_relaxation: 0.5, gain: 0.5}}
  # The fast start under the loop with integral action (controller_pi.yaml).
  feedback_fast_pi_loop: {law: feedback_fast, gains_file: controller_pi.yaml}
