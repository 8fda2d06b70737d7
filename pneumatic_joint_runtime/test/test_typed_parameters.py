"""A node's typed parameter object: the schema's fields and types, checked values, kept current
by the accepted sets (``ParameterListener``)."""

from __future__ import annotations

import dataclasses
import textwrap

import pytest
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter

from pneumatic_joint_runtime.parameter_schema import load_schema
from pneumatic_joint_runtime.ros_parameters import declare_parameters
from pneumatic_joint_runtime.typed_parameters import (
    PYTHON_TYPES,
    ParameterValueError,
    parameters_type,
    typed_parameters,
)

SCHEMA = textwrap.dedent("""\
    test_node:
      rate_hz:
        description: Control rate, Hz.
        type: double
        validation:
          bounds<>: [100.0, 10000.0]
        default_value: 1000.0
      seed:
        type: int
        default_value: 1
        description: Seed.
      noise:
        type: bool
        default_value: false
        description: Sensor noise.
      mode:
        type: string
        default_value: lockstep
        description: Timing mode.
        validation:
          one_of<>: [[lockstep, realtime]]
      topics:
        type: string_array
        default_value: [a, b]
        description: Topics.
    """)


@pytest.fixture
def schema(tmp_path):
    path = tmp_path / "parameters.yaml"
    path.write_text(SCHEMA)
    return load_schema(path)


def test_the_typed_object_has_exactly_the_schemas_fields_types_and_defaults(schema):
    cls = parameters_type(schema)
    assert cls.__name__ == "TestNodeParameters"
    fields = dataclasses.fields(cls)
    assert tuple(f.name for f in fields) == schema.names
    assert [f.type for f in fields] == [PYTHON_TYPES[p.type] for p in schema.parameters]
    params = cls()
    assert dataclasses.asdict(params) == schema.defaults()
    assert (params.rate_hz, params.mode, params.topics) == (1000.0, "lockstep", ("a", "b"))


def test_the_typed_object_is_frozen_and_a_set_is_a_replace(schema):
    params = typed_parameters(schema, {"seed": 7, "topics": ["c"]})
    assert (params.seed, params.topics) == (7, ("c",))
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.seed = 8
    assert dataclasses.replace(params, mode="realtime").mode == "realtime"


@pytest.mark.parametrize("values, message", [
    ({"rate_hz": "fast"}, "test_node: rate_hz must be of type double, got 'fast'"),
    ({"rate_hz": 1000}, "rate_hz must be of type double, got 1000"),
    ({"noise": 1}, "noise must be of type bool, got 1"),
    ({"seed": True}, "seed must be of type int, got True"),
    ({"rate_hz": 50.0}, r"rate_hz must be within \[100.0, 10000.0\], got 50.0"),
    ({"mode": "fast"}, r"mode must be one of \['lockstep', 'realtime'\], got 'fast'"),
    ({"rate_hzz": 1000.0, "sed": 1}, r"test_node has no parameter\(s\) \['rate_hzz', 'sed'\]"),
])
def test_a_wrong_type_value_or_name_fails_naming_it(schema, values, message):
    with pytest.raises(ParameterValueError, match=message):
        typed_parameters(schema, values)


def test_a_replace_is_checked_as_the_first_object_was(schema):
    with pytest.raises(ParameterValueError, match="seed must be of type int"):
        dataclasses.replace(typed_parameters(schema, {}), seed="1")
    with pytest.raises(TypeError, match="sed"):
        dataclasses.replace(typed_parameters(schema, {}), sed=1)


@pytest.fixture
def node():
    context = rclpy.Context()
    rclpy.init(context=context)
    node = Node("typed_parameters_test", context=context)
    yield node
    node.destroy_node()
    rclpy.shutdown(context=context)


def test_the_listener_takes_each_accepted_set_and_no_refused_one(schema, node):
    refuse_seed = {13}
    listener = declare_parameters(
        node, schema, on_set=lambda changes: "unlucky" if changes.get("seed") in refuse_seed
        else None)
    assert listener.params == parameters_type(schema)()
    first = listener.params
    assert node.set_parameters([Parameter("seed", value=7),
                                Parameter("topics", value=["x", "y"])])[0].successful
    assert (listener.params.seed, listener.params.topics) == (7, ("x", "y"))
    assert first.seed == 1  # an earlier object does not change
    for refused in (Parameter("seed", value=13), Parameter("mode", value="fast")):
        assert not node.set_parameters([refused])[0].successful
    assert (listener.params.seed, listener.params.mode) == (7, "lockstep")


def test_equal_schemas_share_one_class(schema, tmp_path):
    again = tmp_path / "again.yaml"
    again.write_text(SCHEMA)
    assert parameters_type(load_schema(again)) is parameters_type(schema)
    assert parameters_type(schema.without(["seed"])) is not parameters_type(schema)
