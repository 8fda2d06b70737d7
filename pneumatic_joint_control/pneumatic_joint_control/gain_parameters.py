"""The controller gains as ROS parameters, shared by the controller and the ILC.

Both nodes declare the group ``controller_gains`` (``params/gains_parameters.yaml``): the
controller runs its loop with these gains; the ILC models that loop with them until a run's
start event carries the gains the controller runs with (``pneumatic_joint_ilc.run_loop``).
Their defaults are the built-in gains (``ControllerGains``), supplied here, as values
(``gain_values``: ``torque_limit`` None, automatic, is 0.0). When ``gains_file`` is set, its
gains for the node's joint profile replace the gain parameters' values
(:func:`file_gain_values`).
"""

from __future__ import annotations

from functools import cache

from pneumatic_joint_control.gain_values import GAIN_NAMES, gain_values, gains_of
from pneumatic_joint_control.joint_controller import ControllerGains, GainsError, load_gains
from pneumatic_joint_runtime.package_files import resolve_path
from pneumatic_joint_runtime.parameter_schema import ParameterSchema, package_schema
from pneumatic_joint_runtime.ros_parameters import declare_parameters

#: The parameter that names a gains file.
GAINS_FILE = "gains_file"


def file_gain_values(gains_file: str, profile_name: str) -> dict[str, float] | None:
    """The gains of joint ``profile_name`` in ``gains_file`` as the values of the gain parameters.

    ``gains_file`` is a path or a ``package://`` URL; None when it is empty.

    Raises:
        GainsError: an unknown package, an unreadable file, unknown keys or invalid values.
    """
    if not gains_file:
        return None
    try:
        path = resolve_path(gains_file)
    except (LookupError, ValueError) as exc:
        raise GainsError(f"gains file {gains_file!r}: {exc}") from None
    return gain_values(load_gains(path, profile_name))


@cache
def gain_parameters() -> ParameterSchema:
    """The group ``controller_gains``, its gains' defaults those of ``ControllerGains()``."""
    defaults = gain_values(ControllerGains())
    return package_schema("pneumatic_joint_control", "params/gains_parameters.yaml",
                          {name: {"default_value": value} for name, value in defaults.items()})


def node_gains(node, schema: ParameterSchema, gains_file: str,
               profile_name: str) -> ControllerGains:
    """The gains of ``node``'s gain parameters, declared from ``schema`` at the first call.

    A lifecycle node calls it at configure: the first time, the parameters are declared with
    the gains of ``gains_file`` for ``profile_name`` replacing their values (when it is set);
    a reconfigure reads them as they are (``gains_file`` and the profile are read-only).

    Raises:
        GainsError: a bad gains file or an invalid gain.
    """
    if not node.has_parameter(GAIN_NAMES[0]):
        from_file = file_gain_values(gains_file, profile_name)
        declare_parameters(node, schema.select(GAIN_NAMES), from_file)
        if from_file is not None:
            node.get_logger().info(f"the gain parameters take the gains of {gains_file} for "
                                   f"'{profile_name}'")
    return gains_of({name: node.get_parameter(name).value for name in GAIN_NAMES})


def profile_gains(gains_file: str, profile_name: str) -> ControllerGains:
    """The gains of joint ``profile_name``: ``gains_file``'s, or the built-in ones without it.

    The nodes of a robot take every joint's gains so (they have no gain parameters: the joints'
    profiles differ).

    Raises:
        GainsError: a bad gains file or an invalid gain.
    """
    values = file_gain_values(gains_file, profile_name)
    return ControllerGains() if values is None else gains_of(values)
