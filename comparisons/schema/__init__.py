"""The JSON Schema of ``summary.json`` (docs/contracts.md, section "summary.json"), and a validator.

``summary.schema.json`` (JSON Schema draft 2020-12) is the public contract of the results file
written by ``workbench run`` and ``workbench report DIR --format json``, as data. It ships inside
the package and is read through :mod:`importlib.resources`, so a wheel install finds it too.

:func:`validate_summary` checks a summary against it and raises :class:`SummarySchemaError`
naming the JSON path of the first problem (``$.checks[12].reason``). Beyond the schema it
enforces what JSON Schema cannot say: strict JSON (RFC 8259) has no NaN or Infinity, so every
number must be finite — a ``NaN`` / ``Infinity`` token in JSON text, or a non-finite float in a
dict, is refused wherever it is.

``jsonschema`` is a test/development dependency only: it is imported inside
:func:`validate_summary`, never when this module is imported.
"""

from __future__ import annotations

import functools
import json
import math
import os
from collections.abc import Iterator, Mapping
from copy import deepcopy
from importlib import resources
from typing import Any

__all__ = ["SCHEMA_FILE", "SCHEMA_PATH", "SummarySchemaError", "load_schema", "validate_summary"]

SCHEMA_FILE = "summary.schema.json"
#: The schema file inside the installed package (a ``pathlib.Path`` for an ordinary install; an
#: importlib.resources Traversable otherwise — read it with :func:`load_schema`).
SCHEMA_PATH = resources.files(__name__).joinpath(SCHEMA_FILE)


class SummarySchemaError(ValueError):
    """A summary that breaks the summary.json contract; ``path`` is the JSON path of the
    first problem (``$`` is the document), ``message`` what is wrong there."""

    def __init__(self, path: str, message: str) -> None:
        self.path, self.message = path, message
        super().__init__(f"summary.json does not match {SCHEMA_FILE} at {path}: {message}")


@functools.cache
def _schema_text() -> str:
    return SCHEMA_PATH.read_text(encoding="utf-8")


def load_schema() -> dict[str, Any]:
    """The summary.json schema as a dict (a fresh copy each call)."""
    return deepcopy(_parsed_schema())


@functools.cache
def _parsed_schema() -> dict[str, Any]:
    return json.loads(_schema_text())


# --- strict JSON -----------------------------------------------------------------------------
class _NonFiniteToken:
    """Stands where JSON text held a NaN / Infinity / -Infinity token, so that the token is
    reported at its path rather than by the parser without one."""

    def __init__(self, token: str) -> None:
        self.token = token


def json_path(parts: Any) -> str:
    """``["runs", 3, "status"]`` -> ``$.runs[3].status`` (keys that are not identifiers are
    quoted: ``$.native_parameters["E_star_Pa[sphere_wall]"]``)."""
    out = "$"
    for part in parts:
        if isinstance(part, int):
            out += f"[{part}]"
        elif isinstance(part, str) and part.isidentifier():
            out += f".{part}"
        else:
            out += f"[{json.dumps(str(part))}]"
    return out


def _non_finite(obj: Any, path: tuple = ()) -> Iterator[tuple[tuple, str]]:
    """(path, description) of every NaN / Infinity, in document order."""
    if isinstance(obj, _NonFiniteToken):
        yield path, f"{obj.token} token (strict JSON has no NaN or Infinity; write null)"
    elif isinstance(obj, float) and not math.isfinite(obj):
        yield path, (f"non-finite number {obj!r} (strict JSON has no NaN or Infinity: a "
                     f"non-finite result is null, an infinite parameter the string \"inf\")")
    elif isinstance(obj, Mapping):
        for key, value in obj.items():
            yield from _non_finite(value, (*path, key))
    elif isinstance(obj, list | tuple):
        for i, value in enumerate(obj):
            yield from _non_finite(value, (*path, i))


def _as_document(summary: Any) -> Any:
    """A parsed summary: a Mapping as it is; ``str``/``bytes`` as JSON text; a path-like as the
    file it names."""
    if isinstance(summary, os.PathLike):
        with open(summary, "rb") as fh:
            summary = fh.read()
    if isinstance(summary, str | bytes | bytearray):
        try:
            return json.loads(summary, parse_constant=_NonFiniteToken)
        except ValueError as exc:
            raise SummarySchemaError("$", f"not JSON: {exc}") from exc
    return summary


# --- validation ------------------------------------------------------------------------------
def _document_order(instance: Any, path: Any) -> tuple[int, ...]:
    """A sort key placing ``path`` where it occurs in the document (dict keys by position)."""
    key, node = [], instance
    for part in path:
        if isinstance(node, Mapping):
            names = list(node)
            key.append(names.index(part) if part in names else len(names))
            node = node.get(part)
        elif isinstance(node, list) and isinstance(part, int):
            key.append(part)
            node = node[part] if 0 <= part < len(node) else None
        else:
            key.append(0)
            node = None
    return tuple(key)


@functools.cache
def _validator() -> Any:
    try:
        import jsonschema
    except ImportError as exc:  # a test/dev dependency only
        raise ImportError("validate_summary needs jsonschema (a test/dev dependency: "
                          "pip install jsonschema)") from exc

    def finite_number(checker: Any, instance: Any) -> bool:
        return (isinstance(instance, int | float) and not isinstance(instance, bool)
                and math.isfinite(instance))

    def finite_integer(checker: Any, instance: Any) -> bool:
        return finite_number(checker, instance) and float(instance).is_integer()

    schema = _parsed_schema()
    base = jsonschema.validators.validator_for(schema)
    base.check_schema(schema)
    checker = base.TYPE_CHECKER.redefine_many({"number": finite_number,
                                               "integer": finite_integer})
    strict = jsonschema.validators.extend(base, type_checker=checker)
    return strict(schema)


def validate_summary(summary: Any) -> None:
    """Raise :class:`SummarySchemaError` unless ``summary`` satisfies the summary.json contract.

    ``summary``: the parsed dict, its JSON text (``str``/``bytes``), or a path to the file.
    The error names the JSON path of the first problem in document order (``$.runs[0]`` for a
    missing field of the first run, ``$.checks[7].verdict`` for an unknown verdict).
    """
    validator = _validator()  # first: it says how to get jsonschema when it is missing
    from jsonschema.exceptions import best_match

    document = _as_document(summary)
    for path, what in _non_finite(document):
        raise SummarySchemaError(json_path(path), what)
    errors = list(validator.iter_errors(document))
    if not errors:
        return
    first = min(_document_order(document, e.absolute_path) for e in errors)
    error = best_match(e for e in errors if _document_order(document, e.absolute_path) == first)
    raise SummarySchemaError(json_path(error.absolute_path), _describe(error))


def _describe(error: Any) -> str:
    """The validator's message, with the schema rule's description when it has one (the if/then
    rules say what they require) and without echoing a whole run or check back."""
    message = error.message
    if len(message) > 300:
        message = message[:300] + " ..."
    rule = None
    for parent in _schema_parents(error):
        if isinstance(parent, Mapping) and isinstance(parent.get("description"), str) \
                and ("if" in parent or "then" in parent):
            rule = parent["description"]
            break
    where = "/".join(str(p) for p in error.absolute_schema_path)
    return message + (f" (rule: {rule})" if rule else "") + f" [schema: {where}]"


def _schema_parents(error: Any) -> Iterator[Any]:
    """The schema objects along the failing keyword's schema path, innermost first."""
    root = _parsed_schema()

    def follow(node: Any) -> Any:  # a local $ref, as jsonschema's schema paths skip it
        while isinstance(node, Mapping) and isinstance(node.get("$ref"), str) \
                and node["$ref"].startswith("#/"):
            target = root
            for name in node["$ref"][2:].split("/"):
                target = target[name.replace("~1", "/").replace("~0", "~")]
            node = target
        return node

    node, nodes = root, []
    for part in error.absolute_schema_path:
        try:
            if isinstance(node, Mapping) and part not in node:
                node = follow(node)
            node = node[part]
        except (KeyError, IndexError, TypeError):
            break
        nodes.append(node)
    return reversed(nodes)
