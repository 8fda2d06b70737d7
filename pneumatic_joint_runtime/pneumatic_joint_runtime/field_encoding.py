"""A canonical byte string of a ROS message's field values, for a MAC over them (ROS-free).

``field_encoder(msg_type)(msg)`` is one byte string of every field of ``msg`` but the
``skip`` ones, nested messages included: first every fixed-size scalar, little-endian, in
field order (depth first), then every variable-size value (strings, arrays) in field order,
each with its length before it. Two messages of one type with different field values have
different encodings (the scalars have a fixed layout, every variable part is
length-prefixed), which is what a MAC over the encoding needs to cover every field.

It works on the message objects of rclpy's generated classes: it reads the type's
``get_fields_and_field_types()`` once and compiles one function of the message: a
``struct.pack`` of its scalars and a ``bytes.join``. Serializing the message instead
(``rclpy.serialization``) costs many times more, and a raw subscription's bytes must then be
deserialized as well.
"""

from __future__ import annotations

import array
import functools
import keyword
import re
import struct
from collections.abc import Callable

import numpy as np

#: ``struct`` codes of the fixed-size scalar types of the ROS interface definition language.
SCALAR_CODES = {"boolean": "?", "float": "f", "double": "d", "int8": "b", "uint8": "B",
                "int16": "h", "uint16": "H", "int32": "i", "uint32": "I", "int64": "q",
                "uint64": "Q"}
_LENGTH = struct.Struct("<I")
_SEQUENCE = re.compile(r"^sequence<([^,>]+)(?:, ?\d+)?>$")
_ARRAY = re.compile(r"^(.+)\[(\d+)\]$")


def _string(value: str) -> bytes:
    data = value.encode()
    return _LENGTH.pack(len(data)) + data


def _element_encoder(element: str) -> Callable[[object], bytes]:
    """How one array's value of elements of type ``element`` becomes bytes (length first)."""
    if element in SCALAR_CODES:
        code = SCALAR_CODES[element]

        def numbers(value) -> bytes:
            if isinstance(value, (np.ndarray, array.array)):
                data = value.tobytes()  # the machine's order: little-endian on every host here
            else:  # a list (booleans, or a value a user set as a list)
                data = struct.pack(f"<{len(value)}{code}", *value)
            return _LENGTH.pack(len(value)) + data
        return numbers
    if element == "string" or element.startswith("string<"):
        return lambda value: _LENGTH.pack(len(value)) + b"".join(map(_string, value))
    if "/" in element:
        def messages(value) -> bytes:
            return _LENGTH.pack(len(value)) + b"".join(
                field_encoder(type(item))(item) for item in value)
        return messages
    raise TypeError(f"arrays of {element} are not supported by the field encoding")


@functools.cache
def field_encoder(msg_type, skip: tuple[str, ...] = ()) -> Callable[[object], bytes]:
    """``encode(msg)``: the canonical bytes of the fields of a ``msg_type`` message but ``skip``.

    Args:
        msg_type: A generated ROS message class.
        skip: Top-level fields left out (the MAC itself).

    Raises:
        TypeError: A field of a type the encoding does not support (``wstring``, ``char``,
            ``octet``): said when the encoder is made, not at the first message.
    """
    codes: list[str] = []
    paths: list[str] = []
    variable: list[tuple[str, Callable]] = []
    _plan(msg_type, "", skip, codes, paths, variable)
    return _compile(struct.Struct("<" + "".join(codes)), paths, variable)


def _plan(msg_type, prefix: str, skip, codes: list, paths: list, variable: list) -> None:
    sample = msg_type()
    for name, kind in msg_type.get_fields_and_field_types().items():
        if name in skip:
            continue
        # A generated class keeps each field in the slot ``_<name>`` behind a property:
        # reading the slot skips the property's Python call (the encoding's largest cost).
        slot = f"_{name}"
        path = prefix + (slot if slot in getattr(msg_type, "__slots__", ()) else name)
        if kind in SCALAR_CODES:
            codes.append(SCALAR_CODES[kind])
            paths.append(path)
        elif kind == "string" or kind.startswith("string<"):
            variable.append((path, _string))
        elif (match := _SEQUENCE.match(kind) or _ARRAY.match(kind)) is not None:
            variable.append((path, _element_encoder(match.group(1))))
        elif "/" in kind:
            _plan(type(getattr(sample, name)), path + ".", (), codes, paths, variable)
        else:
            raise TypeError(f"{msg_type.__name__}.{name}: fields of type {kind} are not "
                            "supported by the field encoding")


def _compile(scalars: struct.Struct, paths: list[str],
             variable: list[tuple[str, Callable]]) -> Callable[[object], bytes]:
    """The encoding as one straight-line function of the message, compiled once per type.

    A loop over the fields costs a few Python calls per field, and a MAC is computed on every
    stream message: one function that reads each field where it is
    (``msg._header._stamp._sec``) and packs them costs a fraction of it. The paths are the
    type's own field names.
    """
    for path in [*paths, *(p for p, _ in variable)]:
        if not all(part.isidentifier() and not keyword.iskeyword(part)
                   for part in path.split(".")):
            raise TypeError(f"field path {path!r} is not a Python attribute path")
    namespace = {"pack": scalars.pack, "length": _LENGTH.pack}
    lines, parts = [], [f"pack({', '.join(f'msg.{p}' for p in paths)})"]
    for i, (path, encoder) in enumerate(variable):
        if encoder is _string:  # inline: the headers' frame_id, the trajectory ids
            lines.append(f"    s{i} = msg.{path}.encode()")
            parts += [f"length(len(s{i}))", f"s{i}"]
        else:
            namespace[f"encode{i}"] = encoder
            parts.append(f"encode{i}(msg.{path})")
    source = ("def encode(msg):\n" + "".join(f"{line}\n" for line in lines)
              + f"    return b''.join(({', '.join(parts)},))\n")
    exec(source, namespace)  # the source holds only the type's own field names
    return namespace["encode"]
