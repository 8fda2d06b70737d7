"""Joint profiles: the physical parameters of one pneumatic swivel joint.

A profile is a YAML file (installed under ``share/pneumatic_joint_description/joints``); the plant
integrates it and the controller uses it as its nominal model. All values are SI (m³/rad, m³,
kg m², Pa, kg/s, s, rad); only angles may be written in degrees in the file, under keys that
end in ``_deg``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from pneumatic_joint_description.bounded_input import InputError, read_yaml_file


class ProfileError(ValueError):
    """A profile file is missing, malformed, or holds a physically impossible value."""


@dataclass(frozen=True)
class Friction:
    """Stribeck friction torque tau_f(omega) of the swivel seals and bearings.

    Attributes:
        coulomb: Coulomb (sliding) friction torque, N m.
        static: Static (breakaway) friction torque, N m; >= coulomb.
        stribeck_velocity: Velocity scale of the Stribeck dip, rad/s.
        viscous: Viscous coefficient, N m s/rad.
        enabled: False turns all friction off (the controller-only error is then ~0).
    """

    coulomb: float
    static: float
    stribeck_velocity: float
    viscous: float
    enabled: bool


@dataclass(frozen=True)
class Valve:
    """Mass-flow controlled proportional valve, one per chamber.

    Attributes:
        max_mass_flow: Saturation of the commanded flow, kg/s (symmetric).
        time_constant: First-order lag of the delivered flow, s.
    """

    max_mass_flow: float
    time_constant: float


@dataclass(frozen=True)
class Limits:
    """What a reference trajectory may ask of the joint.

    Attributes:
        angle_margin: Distance kept from the end stops, rad.
        max_velocity: rad/s.
        max_acceleration: rad/s².
    """

    angle_margin: float
    max_velocity: float
    max_acceleration: float


@dataclass(frozen=True)
class JointProfile:
    """Parameters of the joint model, [NH] eq. 1-2 plus dead volumes, friction and valve.

    Every value comes from a profile file (:func:`load_profile`); the default joint is
    :func:`default_profile`.

    Attributes:
        name: Profile name.
        v_spec: Specific displacement V_spec = A_eff r_eff, m³/rad.
        phi_max: Swivel range +-phi_max, rad (the end stops).
        v_dead: Dead volume of each chamber, m³.
        inertia: Inertia J of joint and link, kg m².
        n: Polytropic exponent, -.
        r_gas: Specific gas constant R, J/(kg K).
        temperature: Gas temperature T, K.
        p_supply: Supply pressure (absolute), Pa.
        p_atm: Ambient pressure (absolute), Pa.
        p_mean: Mean pressure p_m of the torque split ([NH] eq. 22), Pa.
        friction, valve, limits: see the respective classes.
    """

    name: str
    v_spec: float
    phi_max: float
    v_dead: float
    inertia: float
    n: float
    r_gas: float
    temperature: float
    p_supply: float
    p_atm: float
    p_mean: float
    friction: Friction
    valve: Valve
    limits: Limits

    def __post_init__(self) -> None:
        positive = ("v_spec", "phi_max", "v_dead", "inertia", "n", "r_gas", "temperature",
                    "p_supply", "p_atm", "p_mean")
        for key in positive:
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ProfileError(f"profile '{self.name}': {key} must be a finite number > 0, "
                                   f"got {value!r}")
        if not self.p_atm < self.p_mean < self.p_supply:
            raise ProfileError(f"profile '{self.name}': need p_atm < p_mean < p_supply")
        fr = self.friction
        for key in ("coulomb", "static", "stribeck_velocity", "viscous"):
            value = getattr(fr, key)
            if not (math.isfinite(value) and value >= 0):
                raise ProfileError(f"profile '{self.name}': friction.{key} must be >= 0")
        if fr.static < fr.coulomb or fr.stribeck_velocity <= 0:
            raise ProfileError(f"profile '{self.name}': need friction.static >= "
                               "friction.coulomb and stribeck_velocity > 0")
        if not (self.valve.max_mass_flow > 0 and self.valve.time_constant > 0):
            raise ProfileError(f"profile '{self.name}': valve values must be > 0")
        lim = self.limits
        if not (0 <= lim.angle_margin < self.phi_max and lim.max_velocity > 0
                and lim.max_acceleration > 0):
            raise ProfileError(f"profile '{self.name}': limits out of range")

    # --- derived quantities -------------------------------------------------------------
    @property
    def nrt(self) -> float:
        """The factor n R T between mass flow and pressure rate, J/kg ([NH] eq. 2b)."""
        return self.n * self.r_gas * self.temperature

    @property
    def max_torque(self) -> float:
        """Largest torque the drive can produce, V_spec (p_supply - p_atm), N m."""
        return self.v_spec * (self.p_supply - self.p_atm)

    @property
    def reachable_angle(self) -> float:
        """Largest reference angle a trajectory may use, phi_max - margin, rad."""
        return self.phi_max - self.limits.angle_margin

    def without_friction(self) -> JointProfile:
        """The same joint with friction switched off."""
        return replace(self, friction=replace(self.friction, enabled=False))


_SECTIONS = {"friction": Friction, "valve": Valve, "limits": Limits}
#: The name of the default joint's profile.
DEFAULT_PROFILE = "default_joint"


def _convert_degrees(data: dict, where: str) -> dict:
    """Turn ``<key>_deg`` entries into SI ``<key>`` entries (rad, rad/s, rad/s²)."""
    out = {}
    for key, value in data.items():
        if key.endswith("_deg"):
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ProfileError(f"{where}{key} must be a number, got {value!r}")
            out[key[: -len("_deg")]] = math.radians(value)
        else:
            out[key] = value
    return out


def profile_from_dict(data: dict) -> JointProfile:
    """Build a profile from a parsed YAML mapping; unknown keys are an error."""
    if not isinstance(data, dict):
        raise ProfileError("a profile must be a YAML mapping")
    top = _convert_degrees(data, "")
    kwargs = {}
    for key, value in top.items():
        if key in _SECTIONS:
            if not isinstance(value, dict):
                raise ProfileError(f"profile section '{key}' must be a mapping")
            cls = _SECTIONS[key]
            section = _convert_degrees(value, f"{key}.")
            unknown = set(section) - set(cls.__dataclass_fields__)
            if unknown:
                raise ProfileError(f"unknown key(s) in '{key}': {sorted(unknown)}")
            missing = set(cls.__dataclass_fields__) - set(section)
            if missing:
                raise ProfileError(f"missing key(s) in '{key}': {sorted(missing)}")
            kwargs[key] = cls(**section)
        elif key in JointProfile.__dataclass_fields__:
            kwargs[key] = value
        else:
            raise ProfileError(f"unknown profile key '{key}'")
    missing = set(JointProfile.__dataclass_fields__) - set(kwargs)
    if missing:
        raise ProfileError(f"missing profile key(s) {sorted(missing)}")
    for key, value in kwargs.items():
        if key not in _SECTIONS and key != "name":
            kwargs[key] = _number(key, value)
    return JointProfile(**kwargs)


def yaml_float(value):
    """``value``, or the float of a text that ``float()`` reads.

    YAML 1.1 reads an exponent without a sign (7.0e5) as text.
    """
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            pass
    return value


def _number(key: str, value) -> float:
    value = yaml_float(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProfileError(f"profile key '{key}' must be a number, got {value!r}")
    return float(value)


def profile_directory() -> Path:
    """Directory of the joint profiles: the installed ones, or the source's.

    The installed profiles are in share/pneumatic_joint_description/joints.
    """
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("pneumatic_joint_description")) / "joints"
    except Exception:  # not installed (plain source checkout, offline use)
        return Path(__file__).resolve().parent.parent / "joints"


def default_profile() -> JointProfile:
    """The default joint (``joints/default_joint.yaml``)."""
    return load_profile(DEFAULT_PROFILE)


def read_description(name_or_path: str, directory: Path, what: str,
                     error: type[ProfileError] = ProfileError) -> tuple[object, Path]:
    """The YAML contents of a description file, and its path.

    ``name_or_path`` is the name of a file in ``directory`` (without ``.yaml``) or a path;
    ``what`` names the kind in the errors ("joint profile", "robot").

    Raises:
        ProfileError: (``error``) no such file, naming the known ones, or an unreadable one.
    """
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = directory / f"{name_or_path}.yaml"
    try:
        return read_yaml_file(path), path
    except FileNotFoundError:
        known = sorted(p.stem for p in directory.glob("*.yaml"))
        raise error(f"no {what} '{name_or_path}' (known: {known})") from None
    except (OSError, InputError) as exc:
        raise error(f"cannot read {what} {path}: {exc}") from None


def load_profile(name_or_path: str) -> JointProfile:
    """Load a profile by name (``default_joint``, ``hand_axis``) or by path to a YAML file."""
    data, path = read_description(name_or_path, profile_directory(), "joint profile")
    try:
        return profile_from_dict(data)
    except TypeError as exc:
        raise ProfileError(f"{path}: {exc}") from None
