"""Per-joint tuning of the learning laws: ``config/learning.yaml``.

``LAW_DEFAULTS`` (``laws``) are tuned for the default joint. A joint whose closed loop or
friction differs enough to need other values gets them from this file, the way the controller
gains get per-profile overrides from ``controller.yaml``: parameters are files, not code, and
a user adding a joint adds its tuning next to its profile.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from pneumatic_joint_ilc.laws import LAW_DEFAULTS, PARAMETER_NAMES


class TuningError(ValueError):
    """The tuning file is unreadable or names an unknown law or parameter."""


def default_tuning_file() -> Path:
    """The installed ``share/pneumatic_joint_ilc/config/learning.yaml`` (or the source's)."""
    try:
        from ament_index_python.packages import get_package_share_directory

        share = Path(get_package_share_directory("pneumatic_joint_ilc"))
    except Exception:  # not installed: a plain source checkout (offline studies, unit tests)
        share = Path(__file__).resolve().parent.parent
    return share / "config" / "learning.yaml"


def joint_law_defaults(profile_name: str, law: str, path: str | Path | None = None) -> dict:
    """The tuned parameters of ``law`` for joint ``profile_name`` (empty: the law's defaults).

    Args:
        profile_name: Joint profile name (``JointProfile.name``).
        law: Law name ("p", "pd", "feedback", "norm_optimal").
        path: Tuning file; None: :func:`default_tuning_file`.

    Raises:
        TuningError: unreadable file, or an entry with an unknown law or parameter.
    """
    path = Path(path) if path is not None else default_tuning_file()
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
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
