"""What a configuration file may say, declared once: :class:`Key` rows, and the error a settings class raises.

A kind's row (:mod:`rrarm.kinds.registry`) lists its keys as :class:`Key` declarations, and its settings
dataclass raises :class:`FieldError` naming the field it refuses; the readers of :mod:`rrarm.config` turn
both into a file's keys, their typed getters, the ``--help`` text, the manual's tables and the JSON Schema.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Key", "FieldError", "KEY_TYPES", "did_you_mean"]


#: The value types a key may have, as TOML writes them.
KEY_TYPES = (
    "number",
    "integer",
    "boolean",
    "string",
    "pair",
    "joint_values",
    "link_values",
    "pair_or_number",
    "rows",
    "numbers_or_number",
    "table",
    "list_of_numbers",
    "strings",
    "names",
)


class FieldError(ValueError):
    """A settings dataclass refusing a value: which field (None for the settings as a whole) and why.

    A reader turns it into its file's error naming the key that set the field; from Python it reads
    "field: message".
    """

    def __init__(self, field: str | None, message: str):
        self.field = field
        self.message = message
        super().__init__(message if field is None else f"{field}: {message}")


@dataclass(frozen=True)
class Key:
    """One key a TOML table may hold.

    Attributes
    ----------
    name : str
        The key as written in the file, e.g. ``"phase_deg"``.
    type : str
        One of :data:`KEY_TYPES`: ``"pair"`` two numbers, ``"joint_values"`` one number per joint of the arm (two, or 3 to 7 for an arm of
        ``[[arm.links]]``), ``"link_values"`` one number for every link or one per link, ``"pair_or_number"`` one number for both or two,
        ``"rows"`` two equal-length lists of numbers (one per joint), ``"numbers_or_number"`` one number or
        ``length`` numbers, ``"list_of_numbers"`` a non-empty list, ``"strings"`` a list of distinct strings
        from ``choices``, ``"names"`` a list (maybe empty) of distinct identifiers, ``"table"`` a sub-table.
    doc : str
        One line: what it is.
    unit : str
        SI unit as written in messages ("m", "rad/s", "N m"); "" for none.
    default : object
        The value taken when the key is left out, as the file would write it; None when there is none
        (required, or derived from other keys).
    choices : tuple of str
        The allowed strings of a ``"string"`` key.
    field : str or None
        The settings field it sets (default: ``name``).
    scale : float
        Factor from the file's unit to the field's (pi/180 for a ``_deg`` key).
    length : int
        How many numbers a ``"numbers_or_number"`` key takes.
    what : str or None
        What messages say the value is (default: the unit).
    """

    name: str
    type: str
    doc: str
    unit: str = ""
    default: object = None
    choices: tuple = ()
    field: str | None = None
    scale: float = 1.0
    length: int = 2
    what: str | None = None

    def __post_init__(self):
        if self.type not in KEY_TYPES:
            raise ValueError(f"Key {self.name!r}: type must be one of {', '.join(KEY_TYPES)}, got {self.type!r}")

    @property
    def target(self) -> str:
        """The settings field the key sets."""
        return self.field or self.name

    def describe(self) -> str:
        """What messages call the value: its ``what``, else its unit, else its doc."""
        return self.what if self.what is not None else (self.unit or self.doc)

    def to_si(self, value):
        """The value read from the file in the field's unit (degrees to radians, say)."""
        if self.scale == 1.0 or value is None:
            return value
        if isinstance(value, tuple):
            return tuple(v * self.scale for v in value)
        return value * self.scale


def did_you_mean(word, choices) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices`` to a misspelt ``word``, or "" when none is close.

    Parameters
    ----------
    word : object
        What a file wrote (a key, a type, a choice); anything but a string gets no suggestion.
    choices : iterable of str
        What it may be.
    """
    import difflib

    if not isinstance(word, str):
        return ""
    match = difflib.get_close_matches(word, [str(c) for c in choices], n=1, cutoff=0.6)
    return f" (did you mean {match[0]!r}?)" if match else ""
