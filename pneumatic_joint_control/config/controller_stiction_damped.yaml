# The stiction-damped loop for the default joint (README, Results; reasoning in controller.yaml):
# k_d above the Stribeck dip's steepest slope (2.57 N m s/rad), the pressure loop 3.3x faster
# to keep k_d/J = 150 1/s well inside it. The other gains are controller.yaml's (the defaults).
# With the feedback-error law at gain 0.5: 136x in 20 trials. Give this file to the controller
# and to the ILC alike (`gains_file`; the ILC's model must be of the same loop), and `gain: 0.5`
# to the ILC; the experiment and the demo do that with
# `--gain kd=3 --gain pressure_gain=500 --law-param gain=0.5`.
# For the default joint only: other joints (hand_axis) need gains scaled to their inertia.
kd: 3.0               # N m s/rad   (controller.yaml: 0.75)
pressure_gain: 500.0  # 1/s         (controller.yaml: 150)
