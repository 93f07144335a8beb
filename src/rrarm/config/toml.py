"""The configuration toolkit: TOML tables read through declared keys, one error type, JSON Schema from the same keys.

Every file rrarm reads (scenarios, studies, sweeps, grading files) is TOML
mapped onto frozen dataclasses that validate themselves. What a file may
say is declared once, as :class:`Key` rows (name, type, unit, default, one
line of documentation, the field it sets); from those rows come the reader's
allowed keys and typed getters, the ``--help`` text, the manual's table of
keys and the JSON Schema an editor validates with (``rrarm schema``).

A problem raises :class:`ConfigError` (``ScenarioError`` for scenarios) with
a one-line message that names the file, the key and what is allowed.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..model.planar import MAX_LINKS, MIN_LINKS
from ..kinds.keys import KEY_TYPES, FieldError, Key, did_you_mean

# Key and FieldError are declared with the kinds (rrarm.kinds.keys) and read here; named here as before.
__all__ = [
    "ConfigError",
    "FieldError",
    "Key",
    "KEY_TYPES",
    "VALUE_TYPES",
    "ValueType",
    "Table",
    "read_toml",
    "merged",
    "key_schema",
    "keys_schema",
    "SCHEMA_DIALECT",
]

#: The JSON Schema dialect of every schema rrarm writes.
SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"


class ConfigError(ValueError):
    """A configuration file that cannot be used; the message is one line naming the key."""


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


class Table:
    """One TOML table being read: typed getters, and unknown keys rejected at the end.

    Parameters
    ----------
    data : dict
        The table as ``tomllib`` parsed it.
    where : str
        Its name in messages, e.g. ``"controller.model"``; "" for the top level.
    origin : str
        The file (or variant) in messages.
    error : type
        The exception raised, a subclass of :class:`ConfigError`.
    """

    def __init__(self, data, where: str, origin: str, error: type = ConfigError):
        self.where = where
        self.origin = origin
        self.error = error
        self.allowed: tuple = ()
        self.joints = 2  # how many numbers a "joint_values" key takes: the arm's joints, once known
        if not isinstance(data, dict):
            self.fail(None, f"must be a table ([{where}]), got {type(data).__name__}")
        self.data = data
        self.used: set[str] = set()

    def fail(self, key, message):
        """Raise the table's error naming ``key`` (or the table itself for None)."""
        location = f"[{self.where}]" if key is None else (f"[{self.where}].{key}" if self.where else key)
        raise self.error(f"{self.origin}: {location}: {message}")

    def sub(self, key: str) -> "Table":
        """The sub-table ``key`` (empty if absent), marked as used."""
        self.used.add(key)
        return Table(self.data.get(key, {}), f"{self.where}.{key}" if self.where else key, self.origin, self.error)

    def has(self, key):
        return key in self.data

    def take(self, key):
        """The raw value of ``key``, marked as used."""
        self.used.add(key)
        return self.data[key]

    def number(self, key, what):
        value = self.take(key)
        if not _is_number(value):
            self.fail(key, f"must be a finite number ({what}), got {value!r}")
        return float(value)

    def integer(self, key, what):
        value = self.take(key)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"must be a whole number ({what}), got {value!r}")
        return value

    def boolean(self, key, what):
        value = self.take(key)
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false ({what}), got {value!r}")
        return value

    def string(self, key, what, choices=None):
        value = self.take(key)
        if not isinstance(value, str):
            self.fail(key, f"must be a string ({what}), got {value!r}")
        if choices and value not in choices:
            self.fail(
                key,
                f"must be one of {', '.join(repr(c) for c in choices)}, got {value!r}{did_you_mean(value, choices)}",
            )
        return value

    def numbers(self, key, what, n, *, scalar_ok=False):
        """``n`` finite numbers (one number for all of them if ``scalar_ok``), as a tuple of float."""
        value = self.take(key)
        if scalar_ok and _is_number(value):
            value = [value] * n
        if not (isinstance(value, list) and len(value) == n and all(_is_number(v) for v in value)):
            count = "two" if n == 2 else str(n)
            form = f"a number or a list of {count} numbers" if scalar_ok else f"a list of {count} numbers"
            self.fail(key, f"must be {form} ({what}), got {value!r}")
        return tuple(float(v) for v in value)

    def pair(self, key, what, *, scalar_ok=False):
        return self.numbers(key, what, 2, scalar_ok=scalar_ok)

    def number_list(self, key, what):
        """A non-empty list of finite numbers."""
        value = self.take(key)
        if not (isinstance(value, list) and value and all(_is_number(v) for v in value)):
            self.fail(key, f"must be a non-empty list of numbers ({what}), got {value!r}")
        return tuple(float(v) for v in value)

    def strings(self, key, what, choices):
        """A non-empty list of distinct strings, each one of ``choices``; a tuple."""
        value = self.take(key)
        ok = (
            isinstance(value, list)
            and value
            and all(isinstance(v, str) and v in choices for v in value)
            and len(set(value)) == len(value)
        )
        if not ok:
            self.fail(key, f"must be a list of distinct names from {', '.join(choices)} ({what}), got {value!r}")
        return tuple(value)

    def names(self, key, what):
        """A list (possibly empty) of distinct Python identifiers, such as package names; a tuple."""
        value = self.take(key)
        ok = (
            isinstance(value, list)
            and all(isinstance(v, str) and v.isidentifier() for v in value)
            and len(set(value)) == len(value)
        )
        if not ok:
            self.fail(key, f'must be a list of distinct names ({what}), e.g. ["rrarm", "pinocchio"], got {value!r}')
        return tuple(value)

    def rows(self, key, what):
        """Two rows of equal length K >= 1, one per joint, of finite numbers."""
        value = self.take(key)
        ok = (
            isinstance(value, list)
            and len(value) == 2
            and all(isinstance(row, list) and len(row) == len(value[0]) and len(row) >= 1 for row in value)
            and all(_is_number(v) for row in value for v in row)
        )
        if not ok:
            self.fail(key, f"must be two lists of the same length, one per joint ({what}), got {value!r}")
        return tuple(tuple(float(v) for v in row) for row in value)

    def read(self, key: Key):
        """The value of a declared key, typed as its declaration says (:data:`VALUE_TYPES`), in the field's unit."""
        return key.to_si(VALUE_TYPES[key.type].read(self, key, key.describe()))

    def table(self, key, what):
        """A sub-table's raw value (read through its own keys by whoever declared it)."""
        value = self.take(key)
        if not isinstance(value, dict):
            self.fail(key, f"must be a table ([{self.where}.{key}]), got {type(value).__name__}")
        return value

    def read_keys(self, keys, *, skip=()) -> dict:
        """Every declared key present (but those in ``skip``), by target field; two keys of one field refused.

        Alternatives (``phase_deg`` and ``phase_rad``) set the same field: giving both is an error naming them.
        """
        params, source = {}, {}
        for key in keys:
            if key.name in skip or key.type == "table" or not self.has(key.name):
                continue
            if key.target in source:
                self.fail(key.name, f"give only one of {source[key.target]}, {key.name}")
            source[key.target] = key.name
            params[key.target] = self.read(key)
        return params

    def one_of(self, keys, *, required):
        """The single key of ``keys`` present (alternative units), or None."""
        present = [k for k in keys if k in self.data]
        if len(present) > 1:
            self.fail(present[1], f"give only one of {', '.join(keys)}")
        if not present and required:
            self.fail(None, f"missing value: give {' or '.join(keys)}")
        return present[0] if present else None

    def finish(self):
        """Refuse the first key present that was not read, listing the allowed ones."""
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            hint = f"; allowed keys: {', '.join(self.allowed)}" if self.allowed else ""
            self.fail(unknown[0], f"unknown key{did_you_mean(unknown[0], self.allowed)}{hint}")


def read_toml(path: Path, error: type = ConfigError, *, what: str = "a scenario .toml file") -> dict:
    """The TOML document at ``path``, or ``error`` naming the file and what is wrong with it."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise error(f"{path}: no such file; give the path of {what}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{path}: cannot read it: {exc}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML: {exc}") from None


def merged(base: dict, override: dict) -> dict:
    """``base`` with ``override`` laid over it, tables merged key by key."""
    out = dict(base)
    for key, value in override.items():
        out[key] = merged(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


_NUMBER = {"type": "number"}


def _numbers_schema(n: int) -> dict:
    return {"oneOf": [_NUMBER, {"type": "array", "items": _NUMBER, "minItems": n, "maxItems": n}]}


@dataclass(frozen=True)
class ValueType:
    """One type a key's value may have (:data:`rrarm.kinds.keys.KEY_TYPES`): how a table reads it, and its schema.

    Attributes
    ----------
    name : str
        The type a :class:`~rrarm.kinds.keys.Key` declares, e.g. ``"pair_or_number"``.
    read : callable
        ``read(table, key, what) -> value``: the value of ``key`` in ``table``, checked, or the table's error
        naming the key and ``what`` the value is.
    schema : callable
        ``schema(key) -> dict``: the JSON Schema of the value (its documentation is added by :func:`key_schema`).
    """

    name: str
    read: Callable
    schema: Callable


#: Every value type, by the name a key declares: the reader and the schema come from the same row.
VALUE_TYPES = {
    row.name: row
    for row in (
        ValueType("number", lambda t, k, what: t.number(k.name, what), lambda k: dict(_NUMBER)),
        ValueType("integer", lambda t, k, what: t.integer(k.name, what), lambda k: {"type": "integer"}),
        ValueType("boolean", lambda t, k, what: t.boolean(k.name, what), lambda k: {"type": "boolean"}),
        ValueType(
            "string",
            lambda t, k, what: t.string(k.name, what, k.choices),
            lambda k: {"type": "string", **({"enum": list(k.choices)} if k.choices else {})},
        ),
        ValueType(
            "pair",
            lambda t, k, what: t.pair(k.name, what),
            lambda k: {"type": "array", "items": _NUMBER, "minItems": 2, "maxItems": 2},
        ),
        ValueType(
            "joint_values",
            lambda t, k, what: t.numbers(k.name, what, t.joints),
            lambda k: {"type": "array", "items": _NUMBER, "minItems": MIN_LINKS, "maxItems": MAX_LINKS},
        ),
        ValueType(
            "link_values",
            lambda t, k, what: t.numbers(k.name, what, t.joints, scalar_ok=True),
            lambda k: {
                "oneOf": [_NUMBER, {"type": "array", "items": _NUMBER, "minItems": MIN_LINKS, "maxItems": MAX_LINKS}]
            },
        ),
        ValueType(
            "pair_or_number", lambda t, k, what: t.pair(k.name, what, scalar_ok=True), lambda k: _numbers_schema(2)
        ),
        ValueType(
            "numbers_or_number",
            lambda t, k, what: t.numbers(k.name, what, k.length, scalar_ok=True),
            lambda k: _numbers_schema(k.length),
        ),
        ValueType(
            "list_of_numbers",
            lambda t, k, what: t.number_list(k.name, what),
            lambda k: {"type": "array", "items": _NUMBER, "minItems": 1},
        ),
        ValueType(
            "rows",
            lambda t, k, what: t.rows(k.name, what),
            lambda k: {
                "type": "array",
                "minItems": 2,
                "maxItems": 2,
                "items": {"type": "array", "items": _NUMBER, "minItems": 1},
            },
        ),
        ValueType(
            "strings",
            lambda t, k, what: t.strings(k.name, what, k.choices),
            lambda k: {
                "type": "array",
                "items": {"type": "string", "enum": list(k.choices)},
                "minItems": 1,
                "uniqueItems": True,
            },
        ),
        ValueType(
            "names",
            lambda t, k, what: t.names(k.name, what),
            lambda k: {
                "type": "array",
                "items": {"type": "string", "pattern": "^[A-Za-z_][A-Za-z0-9_]*$"},
                "uniqueItems": True,
            },
        ),
        ValueType("table", lambda t, k, what: t.table(k.name, what), lambda k: {"type": "object"}),
    )
}
if set(VALUE_TYPES) != set(KEY_TYPES):  # a type a key may declare must be read and described here
    raise RuntimeError(f"the value types {sorted(VALUE_TYPES)} are not the keys' types {sorted(KEY_TYPES)}")


def key_schema(key: Key) -> dict:
    """The JSON Schema of one key's value, with its documentation, unit and default."""
    schema = VALUE_TYPES[key.type].schema(key)
    unit = f" [{key.unit}]" if key.unit else ""
    schema["description"] = f"{key.doc}{unit}"
    if key.default is not None:
        schema["default"] = list(key.default) if isinstance(key.default, tuple) else key.default
    return schema


def keys_schema(keys, *, doc: str = "", closed: bool = True, subtables: dict | None = None) -> dict:
    """The JSON Schema of a table holding ``keys`` (and ``subtables``: name -> schema); closed refuses others."""
    properties = {key.name: key_schema(key) for key in keys if key.type != "table"}
    properties.update(subtables or {})
    schema = {"type": "object", "properties": properties}
    if doc:
        schema["description"] = doc
    if closed:
        schema["additionalProperties"] = False
    return schema
