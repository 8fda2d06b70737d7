"""The live view's channels: every field of each message, as JSON that its schema describes and
Foxglove's JSON Schema reader takes; and the shipped Foxglove layout plots fields that exist.
"""

from __future__ import annotations

import array
import json
import math
import re
from pathlib import Path

import pytest
from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from pneumatic_joint_bringup.demo import DEMO_TOPICS
from pneumatic_joint_bringup.live_view import LAYOUT
from pneumatic_joint_bringup.live_view_channels import (
    FEEDFORWARD_TABLE,
    JOINT_STATE,
    LIVE_TOPICS,
    RUN_EVENT,
    TRIAL_RESULT,
    TRIAL_SAMPLE,
    finite_or_none,
)
from pneumatic_joint_msgs.msg import FeedforwardTable, RunEvent, TrialResult, TrialSample

LAYOUT_FILE = Path(__file__).resolve().parents[2] / "pneumatic_joint_bringup" / LAYOUT
MESSAGES = {"joint_states": JointState, "trial_sample": TrialSample,
            "trial_result": TrialResult, "run_event": RunEvent,
            "feedforward_table": FeedforwardTable}
#: The property types Foxglove's JSON Schema reader turns into fields (one type per property).
FOXGLOVE_TYPES = {"object", "array", "number", "integer", "boolean", "string"}


def conforms(value, schema: dict) -> bool:
    """Whether ``value`` is of ``schema`` (the subset of JSON Schema the channels use; a number
    may be None, JSON null, for a float that is not finite)."""
    kind = schema["type"]
    if kind == "object":
        return isinstance(value, dict) and value.keys() == schema["properties"].keys() and all(
            conforms(value[k], s) for k, s in schema["properties"].items())
    if kind == "array":
        return isinstance(value, list) and all(conforms(v, schema["items"]) for v in value)
    if kind == "number":
        return value is None or (isinstance(value, float) and math.isfinite(value))
    if kind == "integer":
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, {"boolean": bool, "string": str}[kind])


def foxglove_readable(schema: dict) -> bool:
    """Whether Foxglove's JSON Schema reader takes ``schema``: single types it knows, arrays of
    one item type, objects with properties."""
    kind = schema.get("type")
    if not isinstance(kind, str) or kind not in FOXGLOVE_TYPES:
        return False
    if kind == "object":
        return all(foxglove_readable(s) for s in schema["properties"].values())
    if kind == "array":
        return foxglove_readable(schema["items"]) and schema["items"]["type"] != "array"
    return True


def stamp(sec: int, nanosec: int) -> Header:
    return Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id="joint")


@pytest.mark.parametrize("topic", sorted(LIVE_TOPICS))
def test_each_format_has_every_field_of_its_message_and_its_type_name(topic):
    msg_type, fmt = MESSAGES[topic], LIVE_TOPICS[topic]
    assert list(fmt.fields) == list(msg_type.get_fields_and_field_types())
    package, name = msg_type.__module__.split(".")[0], msg_type.__name__
    assert fmt.type_name == f"{package}/msg/{name}"
    schema = fmt.schema()
    assert schema["title"] == fmt.type_name and foxglove_readable(schema)


def test_a_trial_result_becomes_a_dict_of_its_fields():
    msg = TrialResult(header=stamp(7, 5), source=2**64 - 1, trial=3,
                      trajectory_id="0123456789abcdef", name=["a", "b"],
                      joint_trajectory_id=["0123456789abcdef", "fedcba9876543210"],
                      learning=True, samples=6800,
                      expected_samples=6801, complete=False, abort_reason="watchdog",
                      e_max=[0.0125, 0.5], e_rms=[0.004, 0.25], table_trial=[3, 2],
                      table_source=["matched", "previous"], start_angle_error=[-1e-4, 0.0],
                      start_velocity=[2e-3, 0.0], foreign_messages=4, mac=list(range(16)))
    data = TRIAL_RESULT.to_dict(msg)
    assert data == {"header": {"stamp": {"sec": 7, "nanosec": 5}, "frame_id": "joint"},
                    "source": 2**64 - 1, "trial": 3, "trajectory_id": "0123456789abcdef",
                    "name": ["a", "b"],
                    "joint_trajectory_id": ["0123456789abcdef", "fedcba9876543210"],
                    "learning": True, "samples": 6800, "expected_samples": 6801, "complete": False,
                    "abort_reason": "watchdog", "e_max": [0.0125, 0.5], "e_rms": [0.004, 0.25],
                    "table_trial": [3, 2], "table_source": ["matched", "previous"],
                    "start_angle_error": [-1e-4, 0.0], "start_velocity": [2e-3, 0.0],
                    "foreign_messages": 4, "mac": list(range(16))}
    assert conforms(data, TRIAL_RESULT.schema())


def test_a_joint_state_keeps_its_header_and_arrays():
    msg = JointState(header=stamp(12, 345_000_000), name=["joint"], position=[0.5],
                     velocity=[-1.25], effort=[3.0])
    data = JOINT_STATE.to_dict(msg)
    assert data == {"header": {"stamp": {"sec": 12, "nanosec": 345_000_000},
                               "frame_id": "joint"},
                    "name": ["joint"], "position": [0.5], "velocity": [-1.25], "effort": [3.0]}
    assert conforms(data, JOINT_STATE.schema())


def test_every_message_of_the_live_topics_is_plain_json():
    messages = [
        (TRIAL_SAMPLE, TrialSample(trial=2, k_first=40, count=2, trajectory_id="ab",
                                   reference=[0.1, 0.2], angle=[0.09, 0.19],
                                   error=[0.01, 0.01], feedforward_torque=[0.5, 0.5],
                                   feedback_torque=[-0.2, -0.1])),
        (RUN_EVENT, RunEvent(header=stamp(1, 2), event="started", trajectory_id="ab",
                             repetitions=20, samples=6801, sample_period=0.001, learning=True,
                             message="")),
        (FEEDFORWARD_TABLE, FeedforwardTable(trajectory_id="ab", trial=4, sample_period=0.001,
                                             name=["joint"], delay=[12], law="feedback",
                                             convergence_bound=[0.6], samples=3,
                                             torque=array.array("d", [0.0, 0.25, -0.5]))),
    ]
    for fmt, msg in messages:
        data = fmt.to_dict(msg)
        assert conforms(data, fmt.schema())
        assert json.loads(json.dumps(data, allow_nan=False)) == data
    assert FEEDFORWARD_TABLE.to_dict(messages[2][1])["torque"] == [0.0, 0.25, -0.5]


def test_a_float_that_is_not_finite_is_sent_as_null():
    assert [finite_or_none(v) for v in (1.5, math.nan, math.inf, -math.inf)] == \
        [1.5, None, None, None]
    msg = JointState(header=stamp(0, 0), name=["joint"], position=[math.nan],
                     velocity=[math.inf], effort=[1.0])
    data = JOINT_STATE.to_dict(msg)
    assert data["position"] == [None] and data["velocity"] == [None]
    json.dumps(data, allow_nan=False)  # JSON has no NaN: Foxglove could not parse one


# --- the layout ---------------------------------------------------------------------------
def layout_leaves(node) -> list[str]:
    """The panel ids of a layout tree (react-mosaic: an id, or first/second/direction)."""
    if isinstance(node, str):
        return [node]
    assert node["direction"] in ("row", "column")
    return layout_leaves(node["first"]) + layout_leaves(node["second"])


def plotted_paths(layout: dict) -> list[str]:
    paths = []
    for config in layout["configById"].values():
        paths += [p["value"] for p in config["paths"]]
        if "xAxisPath" in config:
            paths.append(config["xAxisPath"]["value"])
    return paths


def test_the_layout_places_every_panel_it_configures():
    layout = json.loads(LAYOUT_FILE.read_text())
    assert {"configById", "layout", "globalVariables", "userNodes"} <= layout.keys()
    leaves = layout_leaves(layout["layout"])
    assert sorted(leaves) == sorted(layout["configById"])
    assert all(re.fullmatch(r"Plot![\w-]+", panel) for panel in leaves)


def test_the_layout_plots_fields_of_recorded_live_topics():
    layout = json.loads(LAYOUT_FILE.read_text())
    paths = plotted_paths(layout)
    assert {"/trial_sample.reference[0]", "/trial_sample.angle[0]", "/trial_sample.error[0]",
            "/trial_result.e_max[0]", "/trial_result.e_rms[0]",
            "/trial_result.trial"} <= set(paths)
    for path in paths:
        topic, field, _index = re.fullmatch(r"/(\w+)\.(\w+)(\[\d+\])?", path).groups()
        assert topic in DEMO_TOPICS and topic in LIVE_TOPICS, path  # in the bag and live
        assert field in LIVE_TOPICS[topic].fields, path
    trials = layout["configById"]["Plot!trials"]
    assert trials["xAxisVal"] == "custom"  # e_max, e_rms against the trial number
