"""The offline path: plant, controller, sequencer and learner composed in one process, no ROS.

It is the same composition as the lockstep node stack (the nodes are thin adapters around
these classes, and lockstep delivers every value bit for bit), so both give the same per-trial
errors; the offline path only skips the transport, which makes it fast for studies.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from pneumatic_joint_bringup.experiment_config import (
    ExperimentConfig,
    report,
    resolve_trajectory,
    trial_entry,
)
from pneumatic_joint_bringup.joint_config import learning_file
from pneumatic_joint_control.joint_controller import JointController, Measurement
from pneumatic_joint_control.sequencer import Phase, TrialSequencer
from pneumatic_joint_description.profile import load_profile
from pneumatic_joint_ilc.learner import IterativeLearner, build_learning
from pneumatic_joint_ilc.trial_record import TrialAssembler
from pneumatic_joint_sim.simulator import PlantSimulator


def run_offline(config: ExperimentConfig,
                on_trial: Callable[[dict], None] | None = None) -> dict:
    """Run ``config.trials`` trials of the configured trajectory and return the report."""
    profile = load_profile(config.profile)
    gains = config.controller_gains(profile.name)
    plant = PlantSimulator(profile if config.friction else profile.without_friction(),
                           dt=config.dt, noise=config.noise_levels, seed=config.seed)
    sequencer = TrialSequencer(JointController(profile, gains, config.dt), config.dt,
                               rest_time=config.rest_time, return_hold=config.return_hold)
    law, bound, note = build_learning(profile, gains, config.dt, config.law, config.law_params,
                                      learning_file())
    # Deterministic, like lockstep: a trial skipped as disturbed would rerun bit for bit, so the
    # disturbed-trial rule (for realtime runs on a shared machine) is off.
    learner = IterativeLearner(law, bound, config.dt, disturbance_ratio=0.0)
    sequencer.start(resolve_trajectory(config, profile), config.trials, config.learning,
                    plant.measure()[0])
    cycle = sequencer.trajectory
    tid, n = cycle.trajectory_id, cycle.samples
    assembler = TrialAssembler()  # as the ILC node's, so both learn from the same trials
    trials: list[dict] = []
    started = time.monotonic()
    if config.learning:
        sequencer.offer_table(tid, 1, learner.first_table(tid, n))
    while sequencer.phase is not Phase.DONE:
        out = sequencer.step(Measurement(*plant.measure()))
        plant.advance((out.mass_flow_1, out.mass_flow_2))
        s = out.sample
        if s is not None:
            assembler.add(s.trial, s.k, s.trajectory_id, s.reference, s.angle, s.error,
                          s.feedforward_torque, s.feedback_torque)
        r = out.result
        if r is None:
            continue
        trial = assembler.finish(r.trial, r.trajectory_id, r.expected_samples, r.complete,
                                 r.abort_reason)
        if config.learning:
            # As the ILC node: the figures of the samples (equal to the result's).
            e_max, e_rms = trial.tracking_figures(cycle.tracked)
            if trial.complete and learner.screen_trial(tid, e_rms) is None:
                record, _ = learner.learn(tid, r.trial, trial.feedforward_torque, trial.error,
                                          trial.feedback_torque, e_max, e_rms)
                table = record.torque
            else:  # as the ILC node: the next trial runs on the table this one had
                table = learner.first_table(tid, n)
            sequencer.offer_table(tid, r.trial + 1, table)
        entry = trial_entry(r, started)
        trials.append(entry)
        if on_trial is not None:
            on_trial(entry)
    return report(config, tid, trials, convergence_bound=learner.bound, convergence_note=note,
                  wall_time_s=time.monotonic() - started,
                  simulated_time_s=plant.step_index * config.dt)
