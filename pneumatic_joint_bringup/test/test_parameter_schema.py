"""The nodes' parameter schemas: every default exists
once (the cores' constants reach the nodes' schemas), the gains map to parameters and back."""

from __future__ import annotations

import dataclasses
import math

import pytest

from pneumatic_joint_bringup import parameter_docs
from pneumatic_joint_bringup.experiment_config import MAX_DURATION, NOISE_ON, ExperimentConfig
from pneumatic_joint_bringup.joint_config import config_file, joint_gains
from pneumatic_joint_control.controller_parameters import controller_parameters
from pneumatic_joint_control.gain_parameters import (
    GAIN_NAMES,
    file_gain_values,
    gain_parameters,
    gain_values,
    gains_of,
)
from pneumatic_joint_control.joint_controller import ControllerGains, GainsError
from pneumatic_joint_control.trial_cycle import DEFAULT_RETURN_HOLD
from pneumatic_joint_ilc.ilc_parameters import LAW_PARAMETERS, ilc_parameters
from pneumatic_joint_ilc.law_config import DEFAULT_LAW, LAW_DEFAULTS, UNSET
from pneumatic_joint_ilc.learner import DEFAULT_DISTURBANCE_LIMIT, DEFAULT_DISTURBANCE_RATIO
from pneumatic_joint_recorder.bag_writer import DEFAULT_STORAGE_PRESET, STORAGE_PRESETS
from pneumatic_joint_recorder.recorder_parameters import recorder_parameters
from pneumatic_joint_runtime.package_files import package_directory, resolve_path
from pneumatic_joint_runtime.realtime_parameters import realtime_parameters
from pneumatic_joint_runtime.typed_parameters import PYTHON_TYPES, parameters_type
from pneumatic_joint_sim.plant_parameters import plant_parameters

NODE_SCHEMAS = [plant_parameters, controller_parameters, ilc_parameters, recorder_parameters]

@pytest.mark.parametrize("schema", NODE_SCHEMAS, ids=lambda s: s.__name__)
def test_every_node_schema_loads_and_names_its_files(schema):
    loaded = schema()
    assert loaded.parameters and all(s.endswith(".yaml") for s in loaded.sources)
    assert all(p.description for p in loaded.parameters)


@pytest.mark.parametrize("schema", [schema for _, schema in parameter_docs.NODES],
                         ids=lambda s: s.__name__)
def test_every_node_reads_a_typed_object_of_exactly_its_schemas_parameters(schema):
    loaded = schema()
    fields = dataclasses.fields(parameters_type(loaded))
    assert [(f.name, f.type, f.default) for f in fields] == [
        (p.name, PYTHON_TYPES[p.type], p.default) for p in loaded.parameters]


def test_check_gives_the_reason_of_an_invalid_value():
    rate = controller_parameters()["rate_hz"]
    assert rate.check(1000.0) is None
    assert rate.check(5.0) == "rate_hz must be within [100.0, 10000.0], got 5.0"
    assert rate.check(math.nan) is not None
    assert rate.check(1000) == "rate_hz must be of type double, got 1000"
    gain = controller_parameters()["pressure_gain"]
    assert gain.check(0.0) == "pressure_gain must be > 0.0, got 0.0"
    assert controller_parameters()["kp"].check(-1.0) == "kp must be >= 0.0, got -1.0"
    assert controller_parameters()["mode"].check("fast") == \
        "mode must be one of ['realtime', 'lockstep'], got 'fast'"


def test_the_defaults_the_cores_own_reach_the_schemas():
    controller, ilc = controller_parameters(), ilc_parameters()
    assert controller["return_hold"].default == DEFAULT_RETURN_HOLD
    assert gains_of(controller.select(GAIN_NAMES).defaults()) == ControllerGains()
    assert gains_of(ilc.select(GAIN_NAMES).defaults()) == ControllerGains()
    assert ilc["law"].default == DEFAULT_LAW
    assert ilc["law"].choices == tuple(sorted(LAW_DEFAULTS))
    assert {name: ilc[name].default for name in UNSET} == UNSET
    assert set(LAW_PARAMETERS) == {"law", *UNSET}
    assert ilc["disturbance_ratio"].default == DEFAULT_DISTURBANCE_RATIO
    assert ilc["disturbance_limit"].default == DEFAULT_DISTURBANCE_LIMIT
    assert recorder_parameters()["storage_preset"].default == DEFAULT_STORAGE_PRESET
    assert recorder_parameters()["storage_preset"].choices == tuple(STORAGE_PRESETS)


def test_the_experiment_reads_the_nodes_defaults_from_their_schemas():
    controller, plant = controller_parameters(), plant_parameters()
    assert controller["max_duration"].default == MAX_DURATION
    assert ExperimentConfig().rest_time == controller["rest_time"].default
    assert NOISE_ON.angle_std == math.radians(plant["noise_angle_std_deg"].default)
    assert NOISE_ON.pressure_std == plant["noise_pressure_std_pa"].default
    with pytest.raises(ValueError, match=r"watchdog_timeout must be within \[0.002, 1.0\]"):
        ExperimentConfig(mode="realtime", watchdog_timeout=5.0)


def test_shared_groups_are_the_same_entries_in_every_node():
    for name in GAIN_NAMES:
        assert controller_parameters()[name] == ilc_parameters()[name] == gain_parameters()[name]
    for definition in realtime_parameters().parameters:
        assert controller_parameters()[definition.name] == definition
        assert plant_parameters()[definition.name] == definition


def test_gains_map_to_parameters_and_back():
    assert gain_values(ControllerGains())["torque_limit"] == 0.0  # automatic
    limited = ControllerGains(kp=1, torque_limit=2.5)
    values = gain_values(limited)
    assert all(isinstance(v, float) for v in values.values())  # ROS doubles, not ints
    assert gains_of(values) == limited
    with pytest.raises(GainsError):
        gains_of({**values, "kp": math.inf})


def test_a_gains_file_gives_the_gain_parameters_of_the_profile():
    assert file_gain_values("", "hand_axis") is None
    hand = file_gain_values(str(config_file("controller.yaml")), "hand_axis")
    assert gains_of(hand) == joint_gains("hand_axis") != ControllerGains()
    url = "package://pneumatic_joint_bringup/config/controller.yaml"
    assert file_gain_values(url, "hand_axis") == hand
    with pytest.raises(GainsError, match="no_such_package"):
        file_gain_values("package://no_such_package/gains.yaml", "hand_axis")


def test_package_urls_name_the_files_a_package_ships():
    share = package_directory("pneumatic_joint_bringup")
    assert resolve_path("package://pneumatic_joint_bringup/config/learning.yaml") == \
        share / "config" / "learning.yaml"
    assert resolve_path("relative/gains.yaml").as_posix() == "relative/gains.yaml"
    with pytest.raises(ValueError, match="package://<package>/<path>"):
        resolve_path("package://pneumatic_joint_bringup")

