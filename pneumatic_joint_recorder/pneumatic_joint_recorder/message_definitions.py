"""Message definitions and type hashes as rosbag2 (Jazzy) stores them in a bag.

- The schema text (rosbag2_cpp/message_definitions/local_message_definition_source.cpp): the
  installed ``share/<pkg>/msg/<T>.msg`` verbatim, then for each dependency (sorted, depth
  first, each once) a newline, a line of 80 ``=``, ``MSG: pkg/T`` and that definition. Falls
  back to the ``.idl`` files (``IDL:`` sections, encoding ``ros2idl``) like rosbag2.
- The type hash (``RIHS01_…``) comes from the ``.json`` type description rosidl installs beside
  the ``.msg``.

Packages are found with ``ament_index_python`` (``AMENT_PREFIX_PATH``).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

MAX_DEFINITION_DEPTH = 50  # ROSBAG2_CPP_LOCAL_MESSAGE_DEFINITION_SOURCE_MAX_RECURSION_DEPTH
# rosbag2's MSG_FIELD_TYPE_REGEX and PRIMITIVE_TYPES (local_message_definition_source.cpp).
_MSG_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_IDL_INCLUDE = re.compile(r"(?:^|\n)#include\s+(?:\"|<)([a-zA-Z0-9_/]+)\.idl(?:\"|>)")
_PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string"})
_ROS_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_TYPE_NAME = re.compile(rf"^({_ROS_NAME})/(?:({_ROS_NAME})/)?({_ROS_NAME})$")
DELIMITER = "=" * 80 + "\n"


class DefinitionNotFoundError(LookupError):
    """No installed interface definition for a type."""


@dataclass(frozen=True)
class MessageDefinition:
    """A schema as rosbag2 stores it: its encoding and the concatenated definition text."""

    type_name: str
    encoding: str  # "ros2msg", "ros2idl" or "unknown" (no definition found; empty text)
    text: str


def split_type(type_name: str) -> tuple[str, str, str]:
    """Package, namespace and name of ``pkg/msg/T`` (or ``pkg/T``); ValueError if it is none."""
    match = _TYPE_NAME.match(type_name)
    if not match:
        raise ValueError(f"not a ROS interface type name: {type_name!r}")
    package, namespace, name = match.groups()
    return package, namespace or "msg", name


def _interface_text(type_name: str, extension: str) -> str:
    """The installed ``share/<pkg>/<namespace>/<T><extension>`` of ``type_name``."""
    from ament_index_python.packages import get_package_share_directory

    package, namespace, name = split_type(type_name)
    try:
        path = Path(get_package_share_directory(package)) / namespace / f"{name}{extension}"
    except (LookupError, ValueError) as exc:  # PackageNotFoundError is a LookupError
        raise DefinitionNotFoundError(f"package {package!r} not found: {exc}") from None
    try:
        return path.read_text(encoding="utf-8")
    except OSError:
        raise DefinitionNotFoundError(f"no {extension} file for {type_name} ({path})") from None


def _dependencies(text: str, package: str, extension: str) -> list[str]:
    deps: set[str] = set()
    if extension == ".msg":
        for match in _MSG_FIELD_TYPE.finditer(text):
            name = match.group(1)
            if name in _PRIMITIVE_TYPES:
                continue
            deps.add(name if "/" in name else f"{package}/{name}")
    else:
        deps.update(m.group(1) for m in _IDL_INCLUDE.finditer(text))
    return sorted(deps)  # rosbag2 keeps them in a std::set


def _full_text(root: str, extension: str) -> str:
    tag = "MSG: " if extension == ".msg" else "IDL: "
    seen: set[str] = set()

    def append(type_name: str, depth: int) -> str:
        if depth <= 0:
            raise ValueError(f"max recursion depth reached resolving {root}")
        text = _interface_text(type_name, extension)
        result = text
        for dep in _dependencies(text, split_type(type_name)[0], extension):
            if dep not in seen:
                seen.add(dep)
                result += "\n" + DELIMITER + tag + dep + "\n" + append(dep, depth - 1)
        return result

    body = append(root, MAX_DEFINITION_DEPTH)
    return body if extension == ".msg" else DELIMITER + tag + root + "\n" + body


def message_definition(type_name: str) -> MessageDefinition:
    """The schema rosbag2 Jazzy would store for ``type_name`` ('pkg/msg/T').

    Raises:
        ValueError: ``type_name`` is no interface type name.
    """
    for extension, encoding in ((".msg", "ros2msg"), (".idl", "ros2idl")):
        try:
            return MessageDefinition(type_name, encoding, _full_text(type_name, extension))
        except DefinitionNotFoundError:
            continue
    return MessageDefinition(type_name, "unknown", "")


def type_description_hash(type_name: str) -> str:
    """The RIHS01 type hash of ``type_name`` from its installed type description (.json)."""
    try:
        description = json.loads(_interface_text(type_name, ".json"))
    except (DefinitionNotFoundError, ValueError):
        return ""
    for entry in description.get("type_hashes", []):
        if entry.get("type_name") == type_name:
            return entry.get("hash_string", "")
    return ""
