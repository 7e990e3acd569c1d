"""Turning plain YAML mappings into checked frozen dataclasses, with errors that name the key path.

The configuration layer (:mod:`prrr.config`: the experiment file's parser, :mod:`prrr.config.parser`) is the
only place that reads dicts; everything deeper receives dataclasses, which check their own fields with these
functions. Errors are :class:`prrr.errors.ConfigError` with messages of the form
``paper.yaml: optimizer.ga.population: expected an integer >= 2, got 'ten'``.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

import numpy as np

from prrr.errors import ConfigError

T = TypeVar("T")

__all__ = [
    "one_line",
    "Context",
    "build",
    "show",
    "plain",
    "check_keys",
    "number",
    "integer",
    "boolean",
    "string",
    "choice",
    "number_list",
    "from_mapping",
]


def one_line(text: str) -> str:
    """``text`` with line breaks replaced by spaces, so that an error prints as one line."""
    return " ".join(text.splitlines())


@dataclasses.dataclass(frozen=True)
class Context:
    """Where a value came from: the file and the key path within it.

    A context without a file is relative: the checks of a dataclass's own fields (e.g.
    :class:`prrr.core.geometry.Manipulator`) raise from ``Context().at(field)``, and a loader that builds
    the dataclass with :func:`build` puts its own file and key path in front.
    """

    file: str = ""
    path: str = ""

    def at(self, key: str | int) -> Context:
        """The context of a child key (``a.b`` or ``a[1]``)."""
        if isinstance(key, int):
            return Context(self.file, f"{self.path}[{key}]")
        return Context(self.file, f"{self.path}.{key}" if self.path else key)

    def error(self, message: str) -> ConfigError:
        """A :class:`ConfigError` prefixed with the file and key path."""
        where = ": ".join(part for part in (self.file, self.path) if part)
        text = one_line(f"{where}: {message}" if where else message)
        return ConfigError(text, key=None if self.file else self.path, reason=one_line(message))

    def within(self, exc: ConfigError) -> ConfigError:
        """``exc`` raised here: a relative error's key path is appended to this one, any other is prefixed."""
        if exc.key is None:
            return self.error(str(exc))
        if not exc.key:
            return self.error(exc.reason)
        if exc.key.startswith("["):
            return Context(self.file, self.path + exc.key).error(exc.reason)
        return Context(self.file, f"{self.path}.{exc.key}" if self.path else exc.key).error(exc.reason)


def build(ctx: Context, factory: typing.Callable[..., T], /, **kwargs: Any) -> T:
    """``factory(**kwargs)``; a :class:`ConfigError` it raises is re-raised at ``ctx`` (:meth:`Context.within`)."""
    try:
        return factory(**kwargs)
    except ConfigError as exc:
        raise ctx.within(exc) from None


def plain(value: Any) -> Any:
    """NumPy arrays and scalars as Python lists and numbers, so that one set of checks serves all input."""
    return value.tolist() if isinstance(value, np.ndarray | np.generic) else value


def show(value: Any) -> str:
    """A short one-line rendering of a given value for an error message."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 200:
        return f"an integer of {value.bit_length()} bits"
    try:
        text = repr(value)
    except (ValueError, RecursionError):  # an integer too long to print, a pathological nesting
        text = f"<{type(value).__name__}>"
    return text if len(text) <= 60 else text[:57] + "..."


def _key_label(key: Any) -> str:
    """A key as it appears in a key path: plain names bare, anything else by ``repr``."""
    if isinstance(key, str) and key.isprintable() and key.strip() == key and key and len(key) <= 60:
        return key
    return show(key)


def check_keys(ctx: Context, mapping: Any, allowed: typing.Iterable[str], required: typing.Iterable[str] = ()) -> dict:
    """Check that ``mapping`` is a mapping with only ``allowed`` keys and all ``required`` ones."""
    if mapping is None:
        mapping = {}
    if not isinstance(mapping, Mapping):
        raise ctx.error(f"expected a mapping of keys, got {show(mapping)}")
    allowed = list(allowed)
    for key in mapping:
        if not isinstance(key, str) or key not in allowed:
            near = difflib.get_close_matches(str(key) if isinstance(key, str) else "", allowed, n=1, cutoff=0.6)
            hint = f"; did you mean {near[0]!r}?" if near else f"; valid keys: {', '.join(allowed)}"
            raise ctx.at(_key_label(key)).error(f"unknown key {show(key)}{hint}")
    for key in required:
        if key not in mapping:
            raise ctx.at(key).error("missing required key")
    return dict(mapping)


def number(
    ctx: Context,
    value: Any,
    *,
    low: float | None = None,
    high: float | None = None,
    strict_low: bool = False,
    allow_inf: bool = False,
    or_else: str = "",
) -> float:
    """A real number, optionally bounded (``low < value`` when ``strict_low``).

    ``or_else`` names what else the key takes (``"a list of 3 numbers [m]"``), so that a value of another
    type is refused as ``expected a number or a list of 3 numbers [m], got ...``.
    """
    value = plain(value)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ctx.error(f"expected a number{' or ' + or_else if or_else else ''}, got {show(value)}")
    try:
        value = float(value)
    except OverflowError:
        raise ctx.error(f"expected a finite number, got {show(value)}") from None
    if math.isnan(value) or (math.isinf(value) and not allow_inf):
        raise ctx.error(f"expected a finite number, got {value}")
    if low is not None and (value <= low if strict_low else value < low):
        raise ctx.error(f"expected a number {'>' if strict_low else '>='} {low}, got {value}")
    if high is not None and value > high:
        raise ctx.error(f"expected a number <= {high}, got {value}")
    return value


def integer(ctx: Context, value: Any, *, low: int | None = None, high: int | None = None) -> int:
    """An integer, optionally bounded."""
    value = plain(value)
    if isinstance(value, bool) or not isinstance(value, int):
        raise ctx.error(f"expected an integer, got {show(value)}")
    if low is not None and value < low:
        raise ctx.error(f"expected an integer >= {low}, got {show(value)}")
    if high is not None and value > high:
        raise ctx.error(f"expected an integer <= {high}, got {show(value)}")
    return int(value)


def boolean(ctx: Context, value: Any) -> bool:
    """true or false."""
    if not isinstance(value, bool):
        raise ctx.error(f"expected true or false, got {show(value)}")
    return value


def string(ctx: Context, value: Any) -> str:
    """A non-empty string."""
    if not isinstance(value, str) or not value.strip():
        raise ctx.error(f"expected a non-empty string, got {show(value)}")
    return value


def choice(ctx: Context, value: Any, choices: typing.Sequence[str], or_else: str = "") -> str:
    """One of a fixed set of strings (``or_else``: what else the key takes, named in the refusal)."""
    if not isinstance(value, str) or value not in choices:
        near = difflib.get_close_matches(str(value), list(choices), n=1, cutoff=0.5)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        listed = repr(choices[0]) if len(choices) == 1 else f"one of {', '.join(map(repr, choices))}"
        other = f" or {or_else}" if or_else else ""
        raise ctx.error(f"expected {listed}{other}, got {show(value)}{hint}")
    return value


def number_list(ctx: Context, value: Any, length: int, **bounds: Any) -> list[float]:
    """A list of exactly ``length`` numbers."""
    value = plain(value)
    if not isinstance(value, list | tuple) or len(value) != length:
        raise ctx.error(f"expected a list of {length} numbers, got {show(value)}")
    return [number(ctx.at(i), v, **bounds) for i, v in enumerate(value)]


def _convert(ctx: Context, annotation: Any, value: Any) -> Any:
    """Check ``value`` against a simple type annotation (float, int, bool, str, X | None)."""
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(annotation)
        if value is None and type(None) in args:
            return None
        others = [a for a in args if a is not type(None)]
        errors = []
        for arg in others:
            try:
                return _convert(ctx, arg, value)
            except ConfigError as exc:
                errors.append(exc)
        if errors:
            raise errors[0]
    if dataclasses.is_dataclass(annotation) and isinstance(annotation, type):
        if dataclasses.is_dataclass(value):
            return value
        return from_mapping(ctx, annotation, value)
    if annotation is float:
        return number(ctx, value, allow_inf=True)
    if annotation is int:
        return integer(ctx, value)
    if annotation is bool:
        return boolean(ctx, value)
    if annotation is str:
        return string(ctx, value)
    return value


def from_mapping(ctx: Context, cls: type, mapping: Any, exclude: typing.Iterable[str] = ()) -> Any:
    """Build the frozen dataclass ``cls`` from a mapping of its field names.

    Unknown keys are refused (with the nearest valid one suggested), values are type-checked against
    the field annotations, omitted keys take the dataclass defaults, and a :class:`ConfigError` raised
    by the dataclass's own checks is re-raised with the file and key path in front.
    """
    exclude = set(exclude)
    hints = typing.get_type_hints(cls)
    fields = [f for f in dataclasses.fields(cls) if f.init and not f.name.startswith("_") and f.name not in exclude]
    data = check_keys(ctx, mapping, [f.name for f in fields])
    kwargs = {key: _convert(ctx.at(key), hints.get(key, Any), value) for key, value in data.items()}
    try:
        return build(ctx, cls, **kwargs)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ctx.error(f"invalid settings: {exc}") from None
