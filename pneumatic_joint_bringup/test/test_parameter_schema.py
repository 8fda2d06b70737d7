"""The parameter schemas: the reader refuses what it does not support, every default exists
once (the cores' constants reach the nodes' schemas), the gains map to parameters and back."""

from __future__ import annotations

import math
import textwrap

import pytest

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
from pneumatic_joint_runtime.parameter_schema import SchemaError, load_schema
from pneumatic_joint_runtime.realtime_parameters import realtime_parameters
from pneumatic_joint_sim.plant_parameters import plant_parameters

NODE_SCHEMAS = [plant_parameters, controller_parameters, ilc_parameters, recorder_parameters]

RATE = textwrap.dedent("""\
    rate_hz:
      type: double
      default_value: 1000.0
      description: Control rate, Hz.
      read_only: true
      validation:
        bounds<>: [100.0, 10000.0]
    """)


def schema_file(tmp_path, entries: str, node: str = "node"):
    path = tmp_path / "parameters.yaml"
    path.write_text(f"{node}:\n" + textwrap.indent(entries, "  "))
    return path


@pytest.mark.parametrize("schema", NODE_SCHEMAS, ids=lambda s: s.__name__)
def test_every_node_schema_loads_and_names_its_files(schema):
    loaded = schema()
    assert loaded.parameters and all(s.endswith(".yaml") for s in loaded.sources)
    assert all(p.description for p in loaded.parameters)


def test_a_schema_file_reads_as_generate_parameter_library_declares_it(tmp_path):
    schema = load_schema(schema_file(tmp_path, RATE + textwrap.dedent("""\
        mode:
          type: string
          default_value: realtime
          description: Timing mode.
          validation:
            one_of<>: [[realtime, lockstep]]
        """)))
    assert schema.name == "node" and schema.names == ("rate_hz", "mode")
    rate = schema["rate_hz"]
    assert (rate.type, rate.default, rate.read_only) == ("double", 1000.0, True)
    assert (rate.lower, rate.upper) == ((100.0, True), 10000.0)
    assert schema["mode"].choices == ("realtime", "lockstep")
    assert not schema["mode"].read_only


BAD_ENTRIES = [
    ("rate_hz:\n  type: double\n  default_value: 1.0\n  description: x\n  unit: Hz\n",
     "unknown key(s) ['unit']"),
    ("gains:\n  kp:\n    type: double\n    default_value: 1.0\n    description: x\n",
     "nested parameter structures are not supported"),
    ("rate_hz:\n  type: float\n  default_value: 1.0\n  description: x\n",
     "unsupported type 'float'"),
    ("rate_hz:\n  type: double\n  default_value: 1.0\n  description: x\n"
     "  validation:\n    lt<>: [2.0]\n", "unsupported validator(s) ['lt<>']"),
    ("rate_hz:\n  type: double\n  default_value: 1.0\n  description: x\n"
     "  validation:\n    bounds<>: [0.0, 2.0]\n    gt<>: [0.0]\n", "cannot be used together"),
    ("rate_hz:\n  type: double\n  default_value: 1e6\n  description: x\n",  # YAML: a string
     "'1e6' is not of type double"),
    ("seed:\n  type: int\n  default_value: 1.5\n  description: x\n", "1.5 is not of type int"),
    ("seed:\n  type: int\n  default_value: 1\n  description: x\n"
     "  validation:\n    gt_eq<>: [0]\n", "an int parameter takes bounds<> only"),
    ("rate_hz:\n  type: double\n  default_value: 5.0\n  description: x\n"
     "  validation:\n    bounds<>: [100.0, 10000.0]\n", "fails its own validation"),
    ("rate_hz:\n  type: double\n  description: x\n", "no default_value"),
    ("rate_hz:\n  type: double\n  default_value: 1.0\n", "needs a description"),
    ("mode:\n  type: string\n  default_value: a\n  description: x\n"
     "  validation:\n    one_of<>: [[1, 2]]\n", "one_of<> takes [[value, ...]]"),
]


@pytest.mark.parametrize(("entries", "message"), BAD_ENTRIES, ids=[m for _, m in BAD_ENTRIES])
def test_what_the_reader_does_not_support_is_refused_by_name(tmp_path, entries, message):
    with pytest.raises(SchemaError) as error:
        load_schema(schema_file(tmp_path, entries))
    assert message in str(error.value)
    assert "node." in str(error.value)  # names the parameter


def test_a_schema_has_one_top_level_key(tmp_path):
    path = tmp_path / "two.yaml"
    path.write_text("a:\n  x: {type: bool, default_value: true, description: x}\nb: {}\n")
    with pytest.raises(SchemaError, match="one top-level key"):
        load_schema(path)


def test_a_default_is_given_once_by_the_file_or_by_the_code(tmp_path):
    path = schema_file(tmp_path, RATE)
    with pytest.raises(SchemaError, match="by the schema file and by the code"):
        load_schema(path, {"rate_hz": {"default_value": 500.0}})
    with pytest.raises(SchemaError, match="the schema does not define"):
        load_schema(path, {"rate": {"default_value": 500.0}})
    with pytest.raises(SchemaError, match="may supply only"):
        load_schema(path, {"rate_hz": {"description": "x"}})
    no_default = schema_file(tmp_path, "hold:\n  type: double\n  description: Hold, s.\n")
    assert load_schema(no_default, {"hold": {"default_value": 0.5}})["hold"].default == 0.5
    with pytest.raises(SchemaError, match="not of type double"):  # the code's value checked too
        load_schema(no_default, {"hold": {"default_value": "0.5"}})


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

