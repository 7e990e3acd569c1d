"""The words of the file schema (:mod:`prrr.config.schema`): a :class:`Key` of a :class:`Section`, of a value type.

A value type knows three things: its JSON Schema 2020-12 fragment (:meth:`json`), the kind of value a reader
writes (:meth:`kind`: ``number``, ``list``, ...) and the values it allows (:meth:`allowed`: ``> 0``,
``[x, y]``, ...), the last two for the reference tables of the documentation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

__all__ = [
    "Type",
    "Num",
    "Int",
    "Bool",
    "Text",
    "Name",
    "Choice",
    "Vec",
    "ListOf",
    "Union",
    "Ref",
    "Free",
    "Legs",
    "POSITIVE",
    "UNSET",
    "Key",
    "Section",
    "desc",
]


class Type(Protocol):
    """A value type of the schema."""

    def json(self) -> dict[str, Any]: ...
    def kind(self) -> str: ...
    def allowed(self) -> str: ...


def _g(x: float) -> str:
    return f"{x:g}"


@dataclass(frozen=True)
class Num:
    """A number in [low, high] (``strict_low``/``strict_high``: the bound excluded); ``inf``: ``.inf`` too."""

    low: float | None = None
    high: float | None = None
    strict_low: bool = False
    strict_high: bool = False
    inf: bool = False

    def json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"type": "number"}
        if self.low is not None:
            out["exclusiveMinimum" if self.strict_low else "minimum"] = self.low
        if self.high is not None:
            out["exclusiveMaximum" if self.strict_high else "maximum"] = self.high
        return out

    def kind(self) -> str:
        return "number"

    def allowed(self) -> str:
        lo, hi = self.low, self.high
        if lo is not None and hi is not None:
            text = f"{'(' if self.strict_low else '['}{_g(lo)}, {_g(hi)}{')' if self.strict_high else ']'}"
        elif lo is not None:
            text = f"{'>' if self.strict_low else '≥'} {_g(lo)}"
        elif hi is not None:
            text = f"{'<' if self.strict_high else '≤'} {_g(hi)}"
        else:
            text = ""
        return f"{text}, or .inf" if self.inf and text else ("any, or .inf" if self.inf else text)


@dataclass(frozen=True)
class Int:
    """A whole number in [low, high]; ``odd``: odd only."""

    low: int | None = None
    high: int | None = None
    odd: bool = False

    def json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"type": "integer"}
        if self.low is not None:
            out["minimum"] = self.low
        if self.high is not None:
            out["maximum"] = self.high
        if self.odd:
            out["not"] = {"multipleOf": 2}
        return out

    def kind(self) -> str:
        return "integer"

    def allowed(self) -> str:
        if self.low is not None and self.high is not None:
            text = f"{self.low} to {self.high}"
        elif self.low is not None:
            text = f"≥ {self.low}"
        else:
            text = f"≤ {self.high}" if self.high is not None else ""
        return f"odd, {text}" if self.odd else text


@dataclass(frozen=True)
class Bool:
    def json(self) -> dict[str, Any]:
        return {"type": "boolean"}

    def kind(self) -> str:
        return "boolean"

    def allowed(self) -> str:
        return "true, false"


@dataclass(frozen=True)
class Text:
    """A string with something other than white space in it."""

    def json(self) -> dict[str, Any]:
        return {"type": "string", "pattern": r"\S"}

    def kind(self) -> str:
        return "string"

    def allowed(self) -> str:
        return "not blank"


#: White space other than the plain space, and the control characters: none is printable.
_UNPRINTABLE = r"\x00-\x1f\x7f-\x9f\u00a0\u1680\u2000-\u200a\u2028\u2029\u202f\u205f\u3000"


@dataclass(frozen=True)
class Name:
    """A name that becomes a folder or file name (:func:`prrr.config.parser._file_name`)."""

    longest: int

    def json(self) -> dict[str, Any]:
        return {
            "type": "string",
            "minLength": 1,
            "maxLength": self.longest,
            "pattern": rf"^(?!\.\.?$)(?! )(?!.* $)[^/\\{_UNPRINTABLE}]+$",
        }

    def kind(self) -> str:
        return "string"

    def allowed(self) -> str:
        return f"a folder name: printable, no slashes, no leading or trailing spaces, at most {self.longest} characters"


@dataclass(frozen=True)
class Choice:
    values: tuple[str, ...]

    def json(self) -> dict[str, Any]:
        return {"enum": list(self.values)}

    def kind(self) -> str:
        return "string"

    def allowed(self) -> str:
        return ", ".join(f"`{v}`" for v in self.values)


@dataclass(frozen=True)
class Vec:
    """A list of exactly ``len(labels)`` values of ``item``, written ``[label, ...]``; ``nonzero``: not all 0."""

    labels: tuple[str, ...]
    item: Type = Num()
    nonzero: bool = False

    def json(self) -> dict[str, Any]:
        n = len(self.labels)
        out: dict[str, Any] = {"type": "array", "items": self.item.json(), "minItems": n, "maxItems": n}
        if self.nonzero:
            out["not"] = {"const": [0] * n}
        return out

    def kind(self) -> str:
        return "list"

    def allowed(self) -> str:
        inner = self.item.allowed()
        text = f"[{', '.join(self.labels)}]"
        if isinstance(self.item, Vec):
            return f"{text}, each {inner}"
        text = f"{text}{', each ' + inner if inner else ''}"
        return f"{text}, not all 0" if self.nonzero else text


@dataclass(frozen=True)
class ListOf:
    """A list of at least ``least`` values of ``item`` (``unique``: no value twice)."""

    item: Type
    least: int = 0
    unique: bool = False
    most: int | None = None

    def json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"type": "array", "items": self.item.json()}
        if self.least:
            out["minItems"] = self.least
        if self.most is not None:
            out["maxItems"] = self.most
        if self.unique:
            out["uniqueItems"] = True
        return out

    def kind(self) -> str:
        return "list"

    def allowed(self) -> str:
        size = {0: "", 1: "one or more "}.get(self.least, f"at least {self.least} ")
        inner = self.item.allowed()
        what = f"{self.item.kind()}s" + (f" ({inner})" if inner else "")
        return f"{size}{what}{', distinct' if self.unique else ''}"


@dataclass(frozen=True)
class Union:
    """One of several types."""

    options: tuple[Type, ...]

    def json(self) -> dict[str, Any]:
        return {"anyOf": [t.json() for t in self.options]}

    def kind(self) -> str:
        return " or ".join(dict.fromkeys(t.kind() for t in self.options))

    def allowed(self) -> str:
        return "; or ".join(t.allowed() or f"any {t.kind()}" for t in self.options)


@dataclass(frozen=True)
class Ref:
    """A mapping of its own keys: the section named ``name`` (a ``$defs`` entry and a table of the reference)."""

    name: str

    def json(self) -> dict[str, Any]:
        return {"$ref": f"#/$defs/{self.name}"}

    def kind(self) -> str:
        return "mapping"

    def allowed(self) -> str:
        return f"the keys of `{self.name}`"


@dataclass(frozen=True)
class Free:
    """Any value (a key whose checks the schema does not know: a new method's extra key)."""

    def json(self) -> dict[str, Any]:
        return {}

    def kind(self) -> str:
        return "any"

    def allowed(self) -> str:
        return ""


@dataclass(frozen=True)
class Legs:
    """Distinct leg numbers from 1, 2, 3 (:attr:`prrr.core.geometry.Manipulator.redundant_legs`)."""

    def json(self) -> dict[str, Any]:
        return {"type": "array", "items": {"type": "integer", "enum": [1, 2, 3]}, "uniqueItems": True}

    def kind(self) -> str:
        return "list"

    def allowed(self) -> str:
        return "distinct leg numbers from 1, 2, 3"


#: A number > 0.
POSITIVE = Num(0.0, strict_low=True)


class _Unset:
    def __repr__(self) -> str:
        return "UNSET"


#: A key without a default (a required key, or one whose default :attr:`Key.shown` says in words).
UNSET: Any = _Unset()


@dataclass(frozen=True)
class Key:
    """One key of a section.

    Attributes:
        name: the key.
        type: its values.
        meaning: one line.
        unit: of its numbers (``m``, ``deg``, ``N·m``), or ``""``.
        default: the value a file without the key gets (:data:`UNSET`: none, or one said by ``shown``).
        shown: the default in words, where it is not one value (``along the base sides``).
        required: a file must give it.
        nullable: ``null`` is accepted (it means the default).
        form: the form of its section that it belongs to (``""``: every form).
    """

    name: str
    type: Type
    meaning: str
    unit: str = ""
    default: Any = UNSET
    shown: str = ""
    required: bool = False
    nullable: bool = False
    form: str = ""


@dataclass(frozen=True)
class Section:
    """A mapping of keys: a ``$defs`` entry of the JSON Schema and a table of the reference.

    Attributes:
        name: the key path where a file first has it (``optimizer.ga``; also ``variants[i].optimizer.ga``).
        meaning: one or two sentences.
        keys: in the file's order.
        forms: alternative sets of keys (the trajectory's ``line``, ``waypoints``, ...); the first is the
            form of a section that names none.
        exclusive: pairs of keys a file may not give together.
        together: keys a file gives all or none of.
        nullable: ``null`` (an empty section) is accepted.
    """

    name: str
    meaning: str
    keys: tuple[Key, ...]
    forms: tuple[str, ...] = ()
    exclusive: tuple[tuple[str, str], ...] = ()
    together: tuple[str, ...] = ()
    nullable: bool = True


def desc(name: str, type_: Type, meaning: str, unit: str = "", **kw: Any) -> Key:
    """A :class:`Key` (``kw``: its other fields)."""
    return Key(name, type_, meaning, unit, **kw)
