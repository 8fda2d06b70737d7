"""The nodes' parameters over the parameter services: a per-joint parameter file configures the
controller and the ILC alike, the descriptors carry the schema, a gains file replaces the gain
parameters, and an invalid value is refused with the reason while the node runs on."""

from __future__ import annotations

import pytest
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient

from pneumatic_joint_bringup.joint_config import joint_gains, learning_file
from pneumatic_joint_bringup.processes import NodeProcess
from pneumatic_joint_control.controller_parameters import controller_parameters
from pneumatic_joint_control.gain_parameters import GAIN_NAMES, gain_values
from pneumatic_joint_description.profile import load_profile
from pneumatic_joint_ilc.law_config import DEFAULT_LAW, LAW_DEFAULTS
from pneumatic_joint_ilc.learner import build_learning
from pneumatic_joint_runtime.package_files import package_directory

pytestmark = pytest.mark.integration
#: The shipped parameter file of the hand axis, where the nodes find it installed.
HAND_AXIS = package_directory("pneumatic_joint_bringup") / "config" / "params" / "hand_axis.yaml"


def parameter_client(probe, node: str) -> AsyncParameterClient:
    client = AsyncParameterClient(probe.node, node)
    probe.spin_until(client.services_are_ready, 30, f"the parameter services of {node}")
    return client


def answer(probe, future, what: str):
    probe.spin_until(future.done, 10, what)
    return future.result()


def read(probe, client: AsyncParameterClient, names: list[str]) -> dict:
    response = answer(probe, client.get_parameters(names), "get_parameters")
    return dict(zip(names, map(parameter_value_to_python, response.values), strict=True))


def set_one(probe, client: AsyncParameterClient, parameter: Parameter):
    response = answer(probe, client.set_parameters([parameter]), "set_parameters")
    return response.results[0]


def test_a_joint_parameter_file_configures_the_controller_and_the_ilc_alike(
        launch, probe, tmp_path):
    controller = launch("pneumatic_joint_control", "controller", params_file=HAND_AXIS,
                        params={"mode": "lockstep", "rest_time": 0.25})
    ilc = launch("pneumatic_joint_ilc", "ilc", params_file=HAND_AXIS,
                 params={"table_dir": str(tmp_path / "tables")})
    gains = gain_values(joint_gains("hand_axis"))
    for node in ("controller", "ilc"):
        values = read(probe, parameter_client(probe, node), ["profile", *GAIN_NAMES])
        assert values == {"profile": "hand_axis", **gains}, node
    assert gains["kp"] != controller_parameters()["kp"].default  # the joint's own, not built in

    # The controller's other parameters: a -p beside the file, and the schema's defaults.
    client = parameter_client(probe, "controller")
    assert read(probe, client, ["mode", "rest_time", "max_duration"]) == {
        "mode": "lockstep", "rest_time": 0.25,
        "max_duration": controller_parameters()["max_duration"].default}
    described = answer(probe, client.describe_parameters(["kp", "mode", "pressure_gain"]),
                       "describe_parameters").descriptors
    kp, mode, pressure_gain = described
    assert kp.read_only and "N m/rad" in kp.description
    assert kp.floating_point_range[0].from_value == 0.0
    assert mode.additional_constraints == "one of: realtime, lockstep"
    assert pressure_gain.additional_constraints == "> 0.0"

    # The ILC models the hand axis' loop with the hand axis' law tuning (the file's
    # learning_file, a package URL): the bound it logs is the offline one.
    assert read(probe, parameter_client(probe, "ilc"), ["learning_file"])["learning_file"] == \
        "package://pneumatic_joint_bringup/config/learning.yaml"
    _, bound, _ = build_learning(load_profile("hand_axis"), joint_gains("hand_axis"), 1e-3,
                                 DEFAULT_LAW, {}, learning_file())
    probe.spin_until(lambda: "convergence bound" in ilc.output(), 10, "the ILC's law")
    # One joint, one bound: the offline one.
    assert "ilc for 'joint' (1 joint(s)): " in ilc.output()
    assert f"convergence bound(s) {bound:.6f}, " in ilc.output()
    assert controller.running() and ilc.running()


def test_a_parameter_given_beside_the_file_wins_over_the_files(launch, probe):
    launch("pneumatic_joint_control", "controller", params_file=HAND_AXIS,
           params={"mode": "lockstep", "kd": 0.5})
    values = read(probe, parameter_client(probe, "controller"), ["kp", "kd"])
    assert values == {"kp": gain_values(joint_gains("hand_axis"))["kp"], "kd": 0.5}


def test_a_gains_file_replaces_the_gain_parameters_and_says_so(launch, probe):
    url = "package://pneumatic_joint_bringup/config/controller.yaml"
    controller = launch("pneumatic_joint_control", "controller", params={
        "mode": "lockstep", "profile": "hand_axis", "gains_file": url, "kd": 5.0})
    values = read(probe, parameter_client(probe, "controller"), list(GAIN_NAMES))
    assert values == gain_values(joint_gains("hand_axis"))  # kd 5.0 given, the file's holds
    assert f"the gain parameters take the gains of {url} for 'hand_axis'" in controller.output()


def test_invalid_values_are_refused_with_the_reason_and_the_node_runs_on(launch, probe,
                                                                          tmp_path):
    controller = launch("pneumatic_joint_control", "controller", params={"mode": "lockstep"})
    client = parameter_client(probe, "controller")
    refused = {
        "out of range": Parameter("max_duration", Parameter.Type.DOUBLE, 1000.0),
        "Wrong parameter type": Parameter("max_duration", Parameter.Type.STRING, "long"),
        "read-only": Parameter("kp", Parameter.Type.DOUBLE, 1.0),
    }
    for reason, parameter in refused.items():
        result = set_one(probe, client, parameter)
        assert not result.successful and reason in result.reason, (parameter.name, result)
    default = controller_parameters()["max_duration"].default
    assert read(probe, client, ["max_duration", "kp"]) == {
        "max_duration": default, "kp": controller_parameters()["kp"].default}
    assert set_one(probe, client, Parameter("max_duration", Parameter.Type.DOUBLE,
                                            60.0)).successful
    assert read(probe, client, ["max_duration"]) == {"max_duration": 60.0}
    assert controller.running()

    # The ILC: a choice the schema does not allow, a law that would not converge; a valid
    # change rebuilds the law.
    ilc = launch("pneumatic_joint_ilc", "ilc", params={"table_dir": str(tmp_path / "tables")})
    client = parameter_client(probe, "ilc")
    result = set_one(probe, client, Parameter("law", Parameter.Type.STRING, "bogus"))
    assert not result.successful
    assert result.reason == f"law must be one of {sorted(LAW_DEFAULTS)}, got 'bogus'"
    assert {"feedback", "p", "norm_optimal"} <= set(LAW_DEFAULTS)
    result = set_one(probe, client, Parameter("gain", Parameter.Type.DOUBLE, 200.0))
    assert not result.successful and "fails the convergence check" in result.reason, result
    assert read(probe, client, ["law", "gain"]) == {"law": DEFAULT_LAW, "gain": 0.0}
    assert set_one(probe, client, Parameter("law", Parameter.Type.STRING, "p")).successful
    probe.spin_until(lambda: "law now p" in ilc.output(), 10, "the rebuilt law")
    assert ilc.running()


@pytest.mark.parametrize(("params", "reason"), [
    ({"kp": -1.0}, "Parameter kp out of range"),  # the descriptor's range, checked by rclpy
    ({"pressure_gain": 0.0}, "pressure_gain must be > 0.0, got 0.0"),  # the schema's check
    ({"mode": "fast"}, "mode must be one of ['realtime', 'lockstep'], got 'fast'"),
    ({"rate_hz": 1000}, "expecting type 'DOUBLE'"),  # an integer for a double
])
def test_an_invalid_start_up_value_ends_the_controller_with_the_reason(ros_domain, tmp_path,
                                                                        params, reason):
    controller = NodeProcess("pneumatic_joint_control", "controller", tmp_path, params)
    assert controller.proc.wait(30) == 2
    output = controller.output()
    assert f"controller: parameter {next(iter(params))}: " in output and reason in output, output


def test_a_misspelt_parameter_in_a_parameter_file_is_warned_about(launch, probe, tmp_path):
    """``kpp`` and ``rest_tme`` name no parameter: the controller says which ones were meant.
    The plant's ``seed`` in the same ``/**`` section is another node's: nothing is said."""
    params = tmp_path / "typos.yaml"
    params.write_text("/**:\n  ros__parameters:\n    kpp: 20.0\n    rest_tme: 1.0\n"
                      "    seed: 3\n    mode: lockstep\n")
    controller = launch("pneumatic_joint_control", "controller", params_file=params)
    client = parameter_client(probe, "/controller")
    # Configured (its parameter services answer the gains, declared at configure).
    probe.spin_until(lambda: "did you mean 'rest_time'" in controller.output(), 30,
                     "the warning about rest_tme")
    assert read(probe, client, ["kp"])["kp"] != 20.0
    output = controller.output()
    assert "'kpp' given at start-up is not a parameter of this node" in output
    assert "did you mean 'kp'" in output
    assert "'seed'" not in output
