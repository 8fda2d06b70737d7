"""Joint profiles: one YAML file per joint, the only source of a joint's values."""

from __future__ import annotations

import math

import pytest
import yaml

from pneumatic_joint_description.profile import (
    ProfileError,
    default_profile,
    load_profile,
    profile_directory,
)

SHIPPED = sorted(p.stem for p in profile_directory().glob("*.yaml"))


def test_the_shipped_profiles_load_by_name_and_carry_their_own_name():
    assert {"default_joint", "hand_axis"} <= set(SHIPPED)
    for name in SHIPPED:
        assert load_profile(name).name == name
    assert default_profile() == load_profile("default_joint")


def test_degrees_in_the_file_are_radians_in_the_profile():
    data = yaml.safe_load((profile_directory() / "default_joint.yaml").read_text())
    profile = default_profile()
    assert profile.phi_max == math.radians(data["phi_max_deg"])
    assert profile.limits.angle_margin == math.radians(data["limits"]["angle_margin_deg"])


def test_a_new_joint_is_one_file(tmp_path):
    data = yaml.safe_load((profile_directory() / "default_joint.yaml").read_text())
    data.update(name="elbow", inertia=0.05)
    path = tmp_path / "elbow.yaml"
    path.write_text(yaml.safe_dump(data))
    elbow = load_profile(str(path))
    assert (elbow.name, elbow.inertia) == ("elbow", 0.05)
    assert elbow.friction == default_profile().friction


@pytest.mark.parametrize("drop, message", [
    (("inertia",), r"missing profile key\(s\) \['inertia'\]"),
    (("friction", "viscous"), r"missing key\(s\) in 'friction': \['viscous'\]"),
])
def test_a_profile_missing_a_value_is_refused_with_the_key(tmp_path, drop, message):
    data = yaml.safe_load((profile_directory() / "default_joint.yaml").read_text())
    section = data
    for key in drop[:-1]:
        section = section[key]
    del section[drop[-1]]
    path = tmp_path / "incomplete.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ProfileError, match=message):
        load_profile(str(path))


def test_unknown_keys_and_names_are_refused(tmp_path):
    data = yaml.safe_load((profile_directory() / "default_joint.yaml").read_text())
    path = tmp_path / "typo.yaml"
    path.write_text(yaml.safe_dump({**data, "inertai": 0.02}))
    with pytest.raises(ProfileError, match="unknown profile key 'inertai'"):
        load_profile(str(path))
    with pytest.raises(ProfileError, match="no joint profile 'nope'"):
        load_profile("nope")
