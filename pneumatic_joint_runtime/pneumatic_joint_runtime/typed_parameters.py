"""A node's parameters as one typed object, as generate_parameter_library's ``Params`` struct.

The object's class is generated from the node's schema (``parameter_schema``): a frozen
dataclass with a field per parameter, in the schema's order, of the type the schema gives
(``double`` a float, ``string_array`` a tuple of str, ...), so that the schema file is the one
definition of the names, types and defaults. A node reads ``params.mode``, not a dict; a set at
run time gives a new object (``dataclasses.replace``), checked as the first one was.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import field, make_dataclass

from pneumatic_joint_runtime.parameter_schema import ParameterSchema

#: The Python type of a parameter of each schema type.
PYTHON_TYPES = {"bool": bool, "int": int, "double": float, "string": str,
                "string_array": tuple[str, ...]}


class ParameterValueError(ValueError):
    """A value of the wrong type or outside its validation, or a name the schema lacks."""


#: The classes made so far, by what defines them: equal schemas share one.
_TYPES: dict[tuple[str, str], type] = {}


def parameters_type(schema: ParameterSchema) -> type:
    """The frozen dataclass of ``schema``'s parameters (named after the schema).

    Building one checks every value against its definition (``ParameterDefinition.check``):
    a wrong type or an invalid value raises ParameterValueError naming the parameter.
    """
    key = (schema.name, repr(schema.parameters))
    if key in _TYPES:
        return _TYPES[key]

    def check(self) -> None:
        for definition in schema.parameters:
            reason = definition.check(getattr(self, definition.name))
            if reason is not None:
                raise ParameterValueError(f"{schema.name}: {reason}")

    name = "".join(part.capitalize() for part in schema.name.split("_")) + "Parameters"
    _TYPES[key] = make_dataclass(
        name, [(p.name, PYTHON_TYPES[p.type], field(default=p.default))
               for p in schema.parameters],
        namespace={"__post_init__": check}, frozen=True)
    return _TYPES[key]


def typed_values(schema: ParameterSchema, values: Mapping[str, object]) -> dict[str, object]:
    """``values`` (by name) as the typed object's fields take them: a string array a tuple.

    Raises:
        ParameterValueError: a name ``schema`` does not define.
    """
    unknown = sorted(set(values) - set(schema.names))
    if unknown:
        raise ParameterValueError(f"{schema.name} has no parameter(s) {unknown}")
    return {name: tuple(value) if schema[name].type == "string_array" else value
            for name, value in values.items()}


def typed_parameters(schema: ParameterSchema, values: Mapping[str, object]):
    """The typed object of ``schema`` with ``values`` (by name; the rest their defaults)."""
    return parameters_type(schema)(**typed_values(schema, values))
