"""Per-joint tuning of the learning laws (the bringup's config/learning.yaml) reaches the built
law."""

import pytest

from pneumatic_joint_bringup.joint_config import joint_gains, learning_file
from pneumatic_joint_description.profile import load_profile
from pneumatic_joint_ilc.law_config import LAW_DEFAULTS, UNSET
from pneumatic_joint_ilc.law_tuning import TuningError, joint_law_defaults
from pneumatic_joint_ilc.learner import build_learning


def _tuned(profile_name, law):
    return joint_law_defaults(profile_name, law, learning_file())


def _law(profile_name, law, params):
    profile = load_profile(profile_name)
    return build_learning(profile, joint_gains(profile.name), 1e-3, law, params,
                          learning_file())[0]


def test_the_hand_axis_gets_its_own_gain_and_the_default_joint_the_law_defaults():
    hand = _law("hand_axis", "feedback", {})
    default = _law("default_joint", "feedback", {})
    assert hand.gain == pytest.approx(_tuned("hand_axis", "feedback")["gain"])
    assert hand.gain != pytest.approx(LAW_DEFAULTS["feedback"]["gain"])
    assert default.gain == pytest.approx(LAW_DEFAULTS["feedback"]["gain"])
    # what the tuning does not name comes from the law's defaults
    assert hand.q.cutoff_hz == pytest.approx(LAW_DEFAULTS["feedback"]["q_cutoff_hz"])
    assert _law("hand_axis", "p", {}).gain == pytest.approx(
        _tuned("hand_axis", "p")["gain"])


def test_an_explicit_parameter_beats_the_tuning_and_unset_values_do_not():
    assert _law("hand_axis", "feedback", {"gain": 0.2}).gain == pytest.approx(0.2)
    unset = _law("hand_axis", "feedback", dict(UNSET))  # what the node passes when not set
    assert unset.gain == pytest.approx(_tuned("hand_axis", "feedback")["gain"])


@pytest.mark.parametrize("text, message", [
    ("profiles: [1, 2]", "'profiles' must map"),
    ("profiles: {hand_axis: {mystery: {gain: 1.0}}}", "unknown law"),
    ("profiles: {hand_axis: {feedback: {gian: 1.0}}}", "unknown parameter"),
    ("profiles: {hand_axis: {feedback: 3}}", "must map law names"),
    ("profiles: {hand_axis: [", "cannot read"),
])
def test_a_bad_tuning_file_is_a_clear_error(tmp_path, text, message):
    path = tmp_path / "learning.yaml"
    path.write_text(text)
    with pytest.raises(TuningError, match=message):
        joint_law_defaults("hand_axis", "feedback", path)


def test_a_joint_without_tuning_gets_nothing(tmp_path):
    path = tmp_path / "learning.yaml"
    path.write_text("profiles: {hand_axis: {feedback: {q_cutoff_hz: 10.0}}}\n")
    assert joint_law_defaults("my_new_joint", "feedback", path) == {}
    assert joint_law_defaults("hand_axis", "p", path) == {}
