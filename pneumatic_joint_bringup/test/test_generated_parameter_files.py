"""The files rendered from the parameter schemas and the per-joint configuration are up to
date: the parameter reference and the per-joint ROS parameter files."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from pneumatic_joint_bringup import joint_params_files, parameter_docs
from pneumatic_joint_bringup.joint_config import joint_gains
from pneumatic_joint_control.controller_parameters import controller_parameters
from pneumatic_joint_control.gain_parameters import GAIN_NAMES, gains_of

ROOT = Path(__file__).resolve().parents[2]
PARAMS_DIR = ROOT / "pneumatic_joint_bringup" / joint_params_files.PARAMS_DIR


def test_the_parameter_reference_is_what_the_schemas_render():
    committed = (ROOT / parameter_docs.DEFAULT_OUTPUT).read_text()
    assert committed == parameter_docs.render(), \
        "docs/parameters.md is stale: run python -m pneumatic_joint_bringup.parameter_docs"


def test_the_reference_has_a_row_per_parameter_of_each_node():
    text = parameter_docs.render()
    for _, schema in parameter_docs.NODES:
        section = text.split(f"\n## {schema().name}\n")[1].split("\n## ")[0]
        assert [line.split("`")[1] for line in section.splitlines()
                if line.startswith("| `")] == list(schema().names)


def test_there_is_a_parameter_file_per_joint_profile():
    assert sorted(p.stem for p in PARAMS_DIR.glob("*.yaml")) == joint_params_files.joint_profiles()
    assert "hand_axis" in joint_params_files.joint_profiles()


@pytest.mark.parametrize("profile", joint_params_files.joint_profiles())
def test_the_parameter_files_are_what_the_configuration_renders(profile):
    committed = (PARAMS_DIR / f"{profile}.yaml").read_text()
    assert committed == joint_params_files.render(profile), \
        f"config/params/{profile}.yaml is stale: run python -m " \
        "pneumatic_joint_bringup.joint_params_files"


@pytest.mark.parametrize("profile", joint_params_files.joint_profiles())
def test_a_parameter_file_holds_the_joints_gains_as_valid_parameter_values(profile):
    data = yaml.safe_load((PARAMS_DIR / f"{profile}.yaml").read_text())
    values = data["/**"]["ros__parameters"]
    assert values["profile"] == profile
    assert gains_of(values) == joint_gains(profile)
    schema = controller_parameters()
    assert all(schema[name].check(values[name]) is None for name in GAIN_NAMES)
