"""Node parameters declared in YAML, in generate_parameter_library's schema (the subset used here).

A schema file has one top-level key, the node's name (or the name of a group of parameters
that several nodes share), which maps parameter names to their entries::

    controller:
      rate_hz:
        type: double
        default_value: 1000.0
        description: Control rate, Hz.
        read_only: true
        validation:
          bounds<>: [100.0, 10000.0]

Types: ``bool``, ``int``, ``double``, ``string``, ``string_array``. Validators: ``bounds<>:
[lower, upper]`` (inclusive; int and double), ``gt<>: [value]`` and ``gt_eq<>: [value]``
(double) and ``one_of<>: [[a, b, ...]]`` (string). Anything else (nested structures, mapped
parameters, custom validators, other keys) is refused with an error that names it.

Every default exists once. A default that a ROS-free core defines (``DEFAULT_RETURN_HOLD`` of
the trial cycle, the ``ControllerGains``, the laws' ``DEFAULT_LAW`` and ``UNSET``, ...) is the
core's: the schema entry leaves ``default_value`` out and the node's parameter module supplies
it from the core (``supplied``); so are the allowed values of a ``one_of<>`` that a core
defines. Every other default is the schema file's, and code that needs it reads it from the
schema. A key given both by the file and by the code, or a default given by neither, is an
error.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from pneumatic_joint_description.bounded_input import InputError, read_yaml_file
from pneumatic_joint_runtime.package_files import package_directory


class SchemaError(ValueError):
    """A schema file is unreadable, or holds an entry or a value this reader does not accept."""


#: The schema's types and the Python values they take (bool is no int here).
TYPES = ("bool", "int", "double", "string", "string_array")
ENTRY_KEYS = frozenset({"type", "default_value", "description", "read_only", "validation"})
#: What the code may supply for an entry (see the module docstring).
SUPPLIED_KEYS = frozenset({"default_value", "validation"})
NUMERIC_VALIDATORS = ("bounds<>", "gt<>", "gt_eq<>")
VALIDATORS = (*NUMERIC_VALIDATORS, "one_of<>")
_NAME = re.compile(r"[a-z][a-z0-9_]*")


@dataclass(frozen=True)
class ParameterDefinition:
    """One parameter of a schema.

    Attributes:
        name: Parameter name.
        type: One of ``TYPES``.
        default: Default value (a tuple for ``string_array``, a float for ``double``).
        description: What the parameter is, with its unit.
        read_only: Settable only at start-up.
        validation: Validator name -> its arguments as in the schema, e.g.
            ``{"bounds<>": (100.0, 10000.0)}``, ``{"one_of<>": (("a", "b"),)}``.
    """

    name: str
    type: str
    default: object
    description: str
    read_only: bool
    validation: Mapping[str, tuple]

    @property
    def lower(self) -> tuple[float, bool] | None:
        """The lower limit and whether it is allowed itself, or None."""
        for validator in NUMERIC_VALIDATORS:  # a definition has one of them at most
            if validator in self.validation:
                return self.validation[validator][0], validator != "gt<>"
        return None

    @property
    def upper(self) -> float | None:
        """The (inclusive) upper limit, or None."""
        return self.validation["bounds<>"][1] if "bounds<>" in self.validation else None

    @property
    def choices(self) -> tuple | None:
        """The allowed values (``one_of<>``), or None."""
        return self.validation["one_of<>"][0] if "one_of<>" in self.validation else None

    def check(self, value) -> str | None:
        """Why ``value`` is not a valid value of this parameter, or None if it is."""
        if not _is_of_type(self.type, value):
            return f"{self.name} must be of type {self.type}, got {value!r}"
        lower, upper, choices = self.lower, self.upper, self.choices
        # Written so that NaN fails every limit.
        if (lower is not None and not (value >= lower[0] if lower[1] else value > lower[0])) \
                or (upper is not None and not value <= upper):
            return f"{self.name} must be {self.constraint()}, got {value!r}"
        if choices is not None and value not in choices:
            return f"{self.name} must be one of {list(choices)}, got {value!r}"
        return None

    def constraint(self) -> str:
        """The validation in words: "within [100.0, 10000.0]", ">= 0.0", "one of: a, b".

        An empty string without one.
        """
        if self.choices is not None:
            return "one of: " + ", ".join(repr(c) if c == "" else str(c) for c in self.choices)
        lower, upper = self.lower, self.upper
        if upper is not None:
            return f"within [{lower[0]!r}, {upper!r}]"
        if lower is not None:
            return f"{'>=' if lower[1] else '>'} {lower[0]!r}"
        return ""


@dataclass(frozen=True)
class ParameterSchema:
    """The parameters of a node, or of a group that several nodes share, in declaration order.

    Attributes:
        name: The schema's top-level key: the node's name, or the group's.
        parameters: The definitions; names are unique.
        sources: The schema files they come from (``<package>/<path>`` for a package's file).
    """

    name: str
    parameters: tuple[ParameterDefinition, ...]
    sources: tuple[str, ...]

    def __post_init__(self) -> None:
        names = [p.name for p in self.parameters]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise SchemaError(f"{self.name}: parameter(s) {twice} defined more than once "
                              f"(in {', '.join(self.sources)})")

    def __contains__(self, name: str) -> bool:
        return any(p.name == name for p in self.parameters)

    def __getitem__(self, name: str) -> ParameterDefinition:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(f"{self.name} has no parameter {name!r}")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def defaults(self) -> dict[str, object]:
        """Every parameter's default, by name."""
        return {p.name: p.default for p in self.parameters}

    def including(self, *groups: ParameterSchema) -> ParameterSchema:
        """This schema followed by the parameters of the shared ``groups``, under its name.

        Raises:
            SchemaError: a parameter name occurs twice.
        """
        return ParameterSchema(self.name, self.parameters + tuple(
            p for g in groups for p in g.parameters), self.sources + tuple(
            s for g in groups for s in g.sources))

    def select(self, names: Iterable[str]) -> ParameterSchema:
        """The parameters ``names`` of this schema (KeyError for one it does not have)."""
        wanted = set(names)
        missing = sorted(wanted - set(self.names))
        if missing:
            raise KeyError(f"{self.name} has no parameter(s) {missing}")
        return ParameterSchema(self.name, tuple(p for p in self.parameters if p.name in wanted),
                               self.sources)

    def without(self, names: Iterable[str]) -> ParameterSchema:
        """The parameters of this schema except ``names``."""
        return self.select(set(self.names) - set(names))


def load_schema(path: Path, supplied: Mapping[str, Mapping] | None = None,
                source: str | None = None) -> ParameterSchema:
    """Read the schema file ``path`` (module docstring).

    Args:
        path: The YAML file.
        supplied: What the code supplies, by parameter name: entry keys of ``SUPPLIED_KEYS``
            (a ``default_value``, or ``validation`` with the validators it owns).
        source: How the schema names the file (default: ``path``).

    Raises:
        SchemaError: an unreadable file, an unsupported key, type or validator, a value of the
            wrong type or one its own validation refuses, a key given by both the file and the
            code, or a parameter without a default.
    """
    source = source or str(path)
    try:
        data = read_yaml_file(path)
    except (OSError, InputError) as exc:
        raise SchemaError(f"cannot read the parameter schema {path}: {exc}") from None
    if not isinstance(data, dict) or len(data) != 1:
        raise SchemaError(f"{source}: a schema has one top-level key, the node's name")
    (name, entries), = data.items()
    if not isinstance(entries, dict) or not entries:
        raise SchemaError(f"{source}: {name} must map parameter names to their entries")
    supplied = dict(supplied or {})
    unknown = sorted(set(supplied) - set(entries))
    if unknown:
        raise SchemaError(f"{source}: the code supplies values for {unknown}, which the "
                          "schema does not define")
    parameters = tuple(
        _definition(key, _merged(entry, supplied.get(key, {}), f"{source}: {name}.{key}"),
                    f"{source}: {name}.{key}")
        for key, entry in entries.items())
    return ParameterSchema(str(name), parameters, (source,))


def package_schema(package: str, relative: str,
                   supplied: Mapping[str, Mapping] | None = None) -> ParameterSchema:
    """The schema file ``relative`` that ``package`` ships (``load_schema``)."""
    return load_schema(package_directory(package) / relative, supplied,
                       source=f"{package}/{relative}")


def _merged(entry, extra: Mapping, where: str) -> dict:
    """The file's ``entry`` with what the code supplies for it."""
    if not isinstance(entry, dict):
        raise SchemaError(f"{where}: an entry is a mapping of {sorted(ENTRY_KEYS)}")
    unknown = sorted(set(extra) - SUPPLIED_KEYS)
    if unknown:
        raise SchemaError(f"{where}: the code may supply only {sorted(SUPPLIED_KEYS)}, not "
                          f"{unknown}")
    merged = dict(entry)
    if "default_value" in extra:
        if "default_value" in entry:
            raise SchemaError(f"{where}: default_value is given by the schema file and by the "
                              "code; it must exist once")
        merged["default_value"] = extra["default_value"]
    if "validation" in extra:
        validation = dict(entry.get("validation") or {})
        both = sorted(set(validation) & set(extra["validation"]))
        if both:
            raise SchemaError(f"{where}: validation {both} is given by the schema file and by "
                              "the code; it must exist once")
        merged["validation"] = {**validation, **extra["validation"]}
    return merged


def _definition(name, entry: dict, where: str) -> ParameterDefinition:
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise SchemaError(f"{where}: a parameter name is lower case letters, digits and '_'")
    if "type" not in entry:
        raise SchemaError(f"{where}: no 'type' (nested parameter structures are not supported)")
    unknown = sorted(set(entry) - ENTRY_KEYS)
    if unknown:
        raise SchemaError(f"{where}: unknown key(s) {unknown}; supported: {sorted(ENTRY_KEYS)}")
    kind = entry["type"]
    if kind not in TYPES:
        raise SchemaError(f"{where}: unsupported type {kind!r}; supported: {list(TYPES)}")
    description = entry.get("description")
    if not isinstance(description, str) or not description.strip():
        raise SchemaError(f"{where}: needs a description (with the unit)")
    read_only = entry.get("read_only", False)
    if not isinstance(read_only, bool):
        raise SchemaError(f"{where}: read_only must be true or false, got {read_only!r}")
    if "default_value" not in entry:
        raise SchemaError(f"{where}: no default_value, neither in the schema file nor supplied "
                          "by the code (parameters without a default are not supported)")
    definition = ParameterDefinition(
        name, kind, _value(kind, entry["default_value"], f"{where}: default_value"),
        " ".join(description.split()), read_only,
        _validation(kind, entry.get("validation") or {}, where))
    reason = definition.check(definition.default)
    if reason is not None:
        raise SchemaError(f"{where}: the default_value fails its own validation: {reason}")
    return definition


def _is_of_type(kind: str, value) -> bool:
    if kind == "bool":
        return isinstance(value, bool)
    if kind == "int":
        return isinstance(value, int) and not isinstance(value, bool)
    if kind == "double":
        return isinstance(value, float)
    if kind == "string":
        return isinstance(value, str)
    return isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value)


def _value(kind: str, value, where: str):
    """``value`` as the Python value of a ``kind`` parameter (an int for a double is taken)."""
    if kind == "double" and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if kind == "string_array" and isinstance(value, list):
        value = tuple(value)
    if not _is_of_type(kind, value):
        raise SchemaError(f"{where}: {value!r} is not of type {kind}")
    return value


def _validation(kind: str, validation, where: str) -> dict[str, tuple]:
    if not isinstance(validation, dict):
        raise SchemaError(f"{where}: validation must map validators to their arguments")
    unknown = sorted(set(validation) - set(VALIDATORS))
    if unknown:
        raise SchemaError(f"{where}: unsupported validator(s) {unknown}; supported: "
                          f"{list(VALIDATORS)}")
    limits = [v for v in NUMERIC_VALIDATORS if v in validation]
    if limits and kind not in ("int", "double"):
        raise SchemaError(f"{where}: {limits} apply to int and double parameters only")
    if kind == "int" and limits not in ([], ["bounds<>"]):
        raise SchemaError(f"{where}: an int parameter takes bounds<> only")
    if len(limits) > 1:
        raise SchemaError(f"{where}: {limits} cannot be used together")
    if "one_of<>" in validation and kind != "string":
        raise SchemaError(f"{where}: one_of<> is supported for string parameters only")
    result = {}
    for validator, args in validation.items():
        size = 2 if validator == "bounds<>" else 1
        if not isinstance(args, list) or len(args) != size:
            raise SchemaError(f"{where}: {validator} takes a list of {size} argument(s), got "
                              f"{args!r}")
        if validator == "one_of<>":
            choices = args[0]
            if not isinstance(choices, list) or not choices \
                    or not all(isinstance(c, str) for c in choices):
                raise SchemaError(f"{where}: one_of<> takes [[value, ...]] (strings), got "
                                  f"{args!r}")
            result[validator] = (tuple(choices),)
            continue
        numbers = tuple(_value(kind, a, f"{where}: {validator}") for a in args)
        if not all(math.isfinite(n) for n in numbers) or (size == 2 and numbers[0] > numbers[1]):
            raise SchemaError(f"{where}: {validator} {list(numbers)} is not a finite range")
        result[validator] = numbers
    return result
