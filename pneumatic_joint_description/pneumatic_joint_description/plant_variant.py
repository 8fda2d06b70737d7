"""Plant variants: a real joint that differs from the nominal profile its controller uses.

A variant is a YAML file (installed under ``share/pneumatic_joint_description/plants``) of
factors on a nominal profile's physical parameters and of absolute values that replace them;
it applies to any joint profile. The plant integrates the varied profile while controller and
learning law keep the nominal one, which is how a model mismatch is studied:

    name: heavy_sticky
    scale: {inertia: 1.5, friction: 1.33}   # factors (friction: Coulomb, static, viscous)
    values: {p_supply: 6.0e+5}              # SI values replacing the nominal ones

Parameters a variant may change (``SCALED``): ``inertia`` (kg m²), ``friction`` (the Coulomb,
static and viscous torques together), ``v_dead`` (m³), ``valve_time_constant`` (s),
``p_supply`` (Pa, absolute).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from pneumatic_joint_description.profile import (
    JointProfile,
    ProfileError,
    profile_directory,
    read_description,
    yaml_float,
)

#: The parameters a variant may change.
SCALED = ("inertia", "friction", "v_dead", "valve_time_constant", "p_supply")


@dataclass(frozen=True)
class PlantVariant:
    """Factors and values that turn a nominal profile into the plant's.

    Attributes:
        name: Variant name.
        scale: Parameter -> factor (> 0), dimensionless.
        values: Parameter -> value replacing the nominal one, SI (> 0).
    """

    name: str
    scale: dict[str, float]
    values: dict[str, float]

    def __post_init__(self) -> None:
        for what, mapping in (("scale", self.scale), ("values", self.values)):
            unknown = sorted(set(mapping) - set(SCALED))
            if unknown:
                raise ProfileError(f"plant variant '{self.name}': unknown {what} key(s) "
                                   f"{unknown}; known: {list(SCALED)}")
            for key, value in mapping.items():
                if isinstance(value, bool) or not isinstance(value, (int, float)) \
                        or not (math.isfinite(value) and value > 0):
                    raise ProfileError(f"plant variant '{self.name}': {what}.{key} must be "
                                       f"a finite number > 0, got {value!r}")
        both = sorted(set(self.scale) & set(self.values))
        if both:
            raise ProfileError(f"plant variant '{self.name}': {both} both scaled and set")

    def apply(self, profile: JointProfile) -> JointProfile:
        """The plant's profile: ``profile`` with this variant's factors and values.

        Raises:
            ProfileError: the result is not a valid profile (e.g. a supply below p_mean).
        """
        def value(key: str, nominal: float) -> float:
            return self.values.get(key, nominal * self.scale.get(key, 1.0))

        fr = profile.friction
        factor = self.scale.get("friction", 1.0)
        if "friction" in self.values:
            raise ProfileError(f"plant variant '{self.name}': friction can only be scaled")
        friction = replace(fr, coulomb=fr.coulomb * factor, static=fr.static * factor,
                           viscous=fr.viscous * factor)
        valve = replace(profile.valve, time_constant=value("valve_time_constant",
                                                           profile.valve.time_constant))
        return replace(profile, name=f"{profile.name}+{self.name}",
                       inertia=value("inertia", profile.inertia),
                       v_dead=value("v_dead", profile.v_dead),
                       p_supply=value("p_supply", profile.p_supply),
                       friction=friction, valve=valve)


def plant_directory() -> Path:
    """Directory of the plant variants: beside the joint profiles."""
    return profile_directory().parent / "plants"


def load_plant_variant(name_or_path: str) -> PlantVariant:
    """A variant by name (a file of ``plants/``) or by path to a YAML file.

    Raises:
        ProfileError: no such file, or a malformed one.
    """
    data, path = read_description(name_or_path, plant_directory(), "plant variant")
    if not isinstance(data, dict) or set(data) - {"name", "scale", "values"} \
            or not isinstance(data.get("name"), str):
        raise ProfileError(f"{path}: a plant variant is a mapping of name, scale, values")
    scale, values = data.get("scale") or {}, data.get("values") or {}
    if not isinstance(scale, dict) or not isinstance(values, dict):
        raise ProfileError(f"{path}: scale and values must be mappings")
    values = {key: yaml_float(v) for key, v in values.items()}
    return PlantVariant(data["name"], dict(scale), values)
