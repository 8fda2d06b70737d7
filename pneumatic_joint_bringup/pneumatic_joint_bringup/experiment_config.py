"""What an experiment runs: trajectory, law, joint, noise, mode, trials; and its JSON report."""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from types import SimpleNamespace

from pneumatic_joint_bringup.joint_config import joint_gains, learning_file
from pneumatic_joint_control.controller_parameters import controller_parameters
from pneumatic_joint_control.joint_controller import ControllerGains, GainsError
from pneumatic_joint_control.robot_trajectory import RobotTrajectory, robot_trajectory_of_request
from pneumatic_joint_control.trajectory_file import load_definition
from pneumatic_joint_control.trial_cycle import DEFAULT_RETURN_HOLD
from pneumatic_joint_description.plant_variant import load_plant_variant
from pneumatic_joint_description.profile import JointProfile, ProfileError, load_profile
from pneumatic_joint_description.robot import Robot, load_robot, single_joint_robot
from pneumatic_joint_ilc.ilc_parameters import ilc_parameters
from pneumatic_joint_ilc.law_config import DEFAULT_LAW
from pneumatic_joint_ilc.learner import build_learning
from pneumatic_joint_sim.plant_parameters import plant_parameters
from pneumatic_joint_sim.sensor_noise import NoiseLevels

MODES = ("offline", "lockstep", "realtime")
_PLANT = plant_parameters().defaults()
#: Sensor noise of "noise on": the plant's noise parameters' defaults.
NOISE_ON = NoiseLevels(angle_std=math.radians(_PLANT["noise_angle_std_deg"]),
                       velocity_std=_PLANT["noise_velocity_std"],
                       pressure_std=_PLANT["noise_pressure_std_pa"])
#: Longest trajectory, s: the controller node's default max_duration.
MAX_DURATION = controller_parameters()["max_duration"].default


@dataclass(frozen=True)
class ExperimentConfig:
    """One experiment: mode, law, joint, trajectory, trial protocol, noise and friction.

    Attributes:
        trajectory: A preset name or the path of a waypoint YAML file.
        law_params: Overrides of the law's defaults (names of ``law_config.PARAMETER_NAMES``).
        gains: Overrides of the joint's controller gains (``ControllerGains`` fields, SI) of
            ``gains_file`` (None: the shipped ``controller.yaml``), for the controller and for the
            ILC's model of the loop alike.
        watchdog_timeout: The controller's plant-state watchdog, s (realtime); None keeps the
            node's default.
        robot: A robot description (name or file): the experiment runs every joint of it
            (``profile`` is then unused; the trajectory is a robot trajectory file, or a preset
            every joint runs for its own profile). None: the single joint of ``profile``.
        plant: A plant variant (name or file, ``plant_variant``) the plant's joints differ by
            from the profiles that controller and learning law keep as their model; None: the
            plant is the nominal joint.
    """

    mode: str = "offline"
    law: str = DEFAULT_LAW
    law_params: dict = field(default_factory=dict)
    gains: dict = field(default_factory=dict)
    gains_file: str | None = None
    profile: str = "default_joint"
    trajectory: str = "rest_move"
    trials: int = 20
    learning: bool = True
    noise: bool = False
    friction: bool = True
    seed: int = 0
    rest_time: float = controller_parameters()["rest_time"].default
    return_hold: float = DEFAULT_RETURN_HOLD
    dt: float = 1e-3
    watchdog_timeout: float | None = None
    robot: str | None = None
    plant: str | None = None

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        if self.watchdog_timeout is not None:  # refused here as the controller would
            reason = controller_parameters()["watchdog_timeout"].check(
                float(self.watchdog_timeout))
            if reason is not None:
                raise ValueError(reason)
        # A whole number for a real-valued law parameter (q_cutoff_hz=20): the offline law
        # takes it, the ILC node's parameter of type double refuses an integer; make both
        # agree.
        ilc = ilc_parameters()
        object.__setattr__(self, "law_params", {
            key: float(value) if key in ilc and ilc[key].type == "double"
            and isinstance(value, int) and not isinstance(value, bool) else value
            for key, value in self.law_params.items()})
        if not 1 <= self.trials <= 10_000:
            raise ValueError(f"trials must be 1..10000, got {self.trials}")
        try:  # a bad override or file is an error here, not in a node later
            overridden = ControllerGains.from_dict(self.gains)
            self.controller_gains(load_profile(self.profile).name)
        except GainsError as exc:
            raise ValueError(f"controller gains: {exc}") from None
        if "kp" in self.gains and not overridden.kp > 0:
            raise ValueError("controller gains: kp must be > 0 (the loop needs a position gain, "
                             "and the ILC's model of it)")
        # The law the ILC builds (also without learning: the node starts with it): refused
        # here, not by a node later.
        for profile in self.profiles():
            try:
                build_learning(profile, self.controller_gains(profile.name), self.dt, self.law,
                               self.law_params, learning_file())
            except ValueError as exc:  # unknown law or parameter, bad value, bound >= 1
                raise ValueError(f"learning law ({profile.name}): {exc}") from None
        self.plant_robot(self.joint_robot())  # a bad variant, or one making no valid profile

    def plant_robot(self, robot: Robot) -> Robot:
        """The robot the plant integrates: ``robot``, its joints' profiles varied by ``plant``."""
        if self.plant is None:
            return robot
        try:
            variant = load_plant_variant(self.plant)
            return replace(robot, joints=tuple(replace(joint, profile=variant.apply(joint.profile))
                                               for joint in robot.joints))
        except ProfileError as exc:
            raise ValueError(str(exc)) from None

    def joint_robot(self) -> Robot:
        """The robot the experiment runs: ``robot``'s, or the single joint of ``profile``."""
        if self.robot is None:
            return single_joint_robot(load_profile(self.profile))
        try:
            return load_robot(self.robot)
        except ProfileError as exc:
            raise ValueError(str(exc)) from None

    def profiles(self) -> list[JointProfile]:
        """The joints' profiles, each once, in the robot's order."""
        unique = {joint.profile.name: joint.profile for joint in self.joint_robot().joints}
        return list(unique.values())

    def controller_gains(self, profile_name: str) -> ControllerGains:
        """The gains of the joint ``profile_name`` from ``gains_file``, with ``gains`` applied.

        ``gains_file`` is a path, or a file name in the bringup's ``config/``; None: the shipped
        ``controller.yaml``.
        """
        return joint_gains(profile_name, self.gains_file, self.gains)

    @property
    def noise_levels(self) -> NoiseLevels:
        return NOISE_ON if self.noise else NoiseLevels()

    def trajectory_file(self) -> Path | None:
        path = Path(self.trajectory)
        return path if path.suffix in (".yaml", ".yml") else None


def resolve_trajectory(config: ExperimentConfig, robot: Robot) -> RobotTrajectory:
    """The validated trajectory of ``config`` for ``robot``, as the controller builds it.

    A preset (every joint runs it for its own profile, with the preset's defaults) or a
    trajectory file (a robot trajectory file, or for a robot of one joint a single-joint file),
    read with the bounds of every input file; errors name the file.
    """
    def of_request(preset: str, definition: str) -> RobotTrajectory:
        request = SimpleNamespace(preset=preset, parameters=[], waypoint_times=[],
                                  waypoint_angles=[], definition=definition,
                                  joint_trajectory=SimpleNamespace(joint_names=[], points=[]))
        return robot_trajectory_of_request(request, robot, config.dt, MAX_DURATION)

    path = config.trajectory_file()
    if path is None:
        return of_request(config.trajectory, "")
    return load_definition(path, lambda text, _path: of_request("", text))


def trial_entry(result, started: float) -> dict:
    """One row of the report's ``trials`` from a trial result, errors in degrees.

    Args:
        result: A ``TrialResultData`` or a ``TrialResult`` message (errors in rad).
        started: The monotonic time the experiment started, s, for the elapsed time.
    """
    entry = {"trial": int(result.trial), "e_max_deg": math.degrees(result.e_max),
             "e_rms_deg": math.degrees(result.e_rms), "complete": bool(result.complete),
             "start_error_deg": math.degrees(result.start_angle_error),
             "start_velocity_deg_s": math.degrees(result.start_velocity),
             "table_source": result.table_source,
             "elapsed_s": round(time.monotonic() - started, 3)}
    # A result message counts the messages without the stack's MAC its controller refused in
    # the trial: a row says so only when there were some (offline runs have none).
    foreign = getattr(result, "foreign_messages", 0)
    if foreign:
        entry["foreign_messages"] = int(foreign)
    return entry


def report(config: ExperimentConfig, robot: Robot, trajectory_id: str,
           joint_trials: list[list[dict]], joint_extra: list[dict] | None = None,
           **extra) -> dict:
    """The experiment's JSON report: the run, and per joint (robot order) its trial rows.

    ``trajectory_id`` is the trial cycle's (every joint's tables' key); ``joints[i]``: the
    joint's name, profile, the peak of its load (N m), ``trajectory_id``, its ``trials`` rows
    and ``joint_extra[i]`` (e.g. its law's convergence bound); ``extra``: run-wide entries.
    """
    joints = [{"name": joint.name, "profile": joint.profile.name,
               "load_peak_nm": joint.load.peak if joint.load is not None else 0.0,
               "trajectory_id": trajectory_id, **more, "trials": trials}
              for joint, trials, more in zip(robot.joints, joint_trials,
                                             joint_extra or [{} for _ in robot.joints],
                                             strict=True)]
    return {"mode": config.mode, "law": config.law, "robot": robot.name,
            "trajectory_id": trajectory_id, "joints": joints, "config": asdict(config),
            **extra}


def trial_entries(result, started: float) -> list[dict] | None:
    """Per joint the ``trial_entry`` row of a TrialResult message (its arrays per joint).

    None for a result whose arrays do not have one value per joint (not a controller's).
    """
    columns = (result.e_max, result.e_rms, result.start_angle_error, result.start_velocity,
               result.table_source)
    if any(len(column) != len(result.name) for column in columns) or not result.name:
        return None
    return [trial_entry(SimpleNamespace(
        trial=result.trial, complete=result.complete, e_max=e_max, e_rms=e_rms,
        start_angle_error=start_error, start_velocity=start_velocity, table_source=source,
        foreign_messages=result.foreign_messages),
        started) for e_max, e_rms, start_error, start_velocity, source in zip(*columns,
                                                                             strict=True)]
