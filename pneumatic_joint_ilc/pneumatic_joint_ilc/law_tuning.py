"""Per-joint tuning of the learning laws: a YAML file of overrides per joint profile.

``LAW_DEFAULTS`` (``law_config``) are tuned for the default joint. A joint whose closed loop or
friction differs enough to need other values gets them from a tuning file (the bringup ships
``config/learning.yaml``), the way the controller gains get per-profile overrides from a gains
file: parameters are files, not code.
"""

from __future__ import annotations

from pathlib import Path

from pneumatic_joint_description.bounded_input import InputError, read_yaml_file
from pneumatic_joint_ilc.law_config import LAW_DEFAULTS, PARAMETER_NAMES


class TuningError(ValueError):
    """The tuning file is unreadable or names an unknown law or parameter."""


def joint_law_defaults(profile_name: str, law: str, path: str | Path | None) -> dict:
    """The tuned parameters of ``law`` for joint ``profile_name`` (empty: the law's defaults).

    Args:
        profile_name: Joint profile name (``JointProfile.name``).
        law: Law name ("p", "pd", "feedback", "norm_optimal").
        path: Tuning file; None: no tuning (the law's defaults).

    Raises:
        TuningError: unreadable file, or an entry with an unknown law or parameter.
    """
    if path is None:
        return {}
    path = Path(path)
    try:
        data = read_yaml_file(path) or {}
    except (OSError, InputError) as exc:
        raise TuningError(f"cannot read the learning tuning file {path}: {exc}") from None
    profiles = data.get("profiles", {}) if isinstance(data, dict) else None
    if not isinstance(profiles, dict):
        raise TuningError(f"{path}: 'profiles' must map a profile name to law settings")
    laws = profiles.get(profile_name) or {}
    if not isinstance(laws, dict) or not all(isinstance(v, dict) for v in laws.values()):
        raise TuningError(f"{path}: profiles.{profile_name} must map law names to parameters")
    unknown_laws = sorted(set(laws) - set(LAW_DEFAULTS))
    if unknown_laws:
        raise TuningError(f"{path}: profiles.{profile_name}: unknown law(s) {unknown_laws}")
    values = dict(laws.get(law) or {})
    unknown = sorted(set(values) - PARAMETER_NAMES)
    if unknown:
        raise TuningError(f"{path}: profiles.{profile_name}.{law}: unknown parameter(s) "
                          f"{unknown}; known: {sorted(PARAMETER_NAMES)}")
    return values
