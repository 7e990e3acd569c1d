"""Sweep files: an experiment plus a ``sweep:`` section, expanded into designs before any work.

A sweep file is an experiment file (see :mod:`prrr.config.experiment`) with one more section::

    sweep:
      parameters:                      # key path -> list of values
        manipulator.rail_limits: [[0.05, 0.10], [0.0, 0.2]]
        variants[1].redundant_legs: [[1], [2], [1, 2]]
      mode: grid                       # grid (cartesian product, default) | zip (lists of equal length)
      on_unreachable: error            # error (default) | skip: a design whose trajectory is out of reach

Each design is the experiment with those overrides. A key path is a chain of keys of the experiment file
separated by dots, with ``[i]`` to pick an entry of a list (``variants[1].optimizer.method``). Every design
is parsed and physically checked here, before any design runs; a refused design names the design, its
values and the key path. The optimiser seed of each design (``optimizer.seed`` and any variant's own) is
derived from the file's seed and the design's own values (:func:`design_seed`), never from the order in
which designs run, so any executor and any number of workers give the same numbers.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from prrr._version import __version__
from prrr.config.experiment import read_document
from prrr.config.parser import DEFAULT_VARIANTS, TOP_KEYS, parse_experiment
from prrr.config.specs import Experiment
from prrr.core.validate import Context, check_keys, choice, one_line
from prrr.errors import UnreachableTrajectory

__all__ = [
    "SweepSpec",
    "Design",
    "Sweep",
    "load_sweep",
    "parse_sweep",
    "design_seed",
    "canonical",
    "value_label",
    "MODES",
    "ON_UNREACHABLE",
    "MAX_DESIGNS",
]

MODES = ("grid", "zip")
ON_UNREACHABLE = ("error", "skip")
#: Most designs a sweep may expand to (each is parsed and checked up front).
MAX_DESIGNS = 100_000
#: Top-level keys a sweep may not override (the name is the sweep's).
FIXED_KEYS = ("name",)
_SEGMENT = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)")


def canonical(value: Any) -> str:
    """The canonical JSON text of a plain YAML value: sorted keys, no spaces, floats by ``repr``.

    Raises:
        TypeError, ValueError: a value JSON cannot hold (a date, NaN, a set).
    """
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False, ensure_ascii=False)


def value_label(value: Any) -> str:
    """A swept value as it is written in ``sweep.csv`` and on the figures: ``[0.05, 0.1]``, ``46.46``, ``ga``."""
    return value if isinstance(value, str) else json.dumps(value, sort_keys=True, ensure_ascii=False)


@dataclass(frozen=True)
class SweepSpec:
    """The ``sweep:`` section.

    Attributes:
        parameters: (key path, values) in the order of the file; each values tuple non-empty, no value twice.
        mode: ``grid`` (every combination; the first parameter varies slowest) or ``zip`` (the i-th values
            together).
        on_unreachable: ``error`` refuses a design whose trajectory is out of reach; ``skip`` lists it as
            skipped with the reason.
    """

    parameters: tuple[tuple[str, tuple[Any, ...]], ...]
    mode: str = "grid"
    on_unreachable: str = "error"

    @property
    def paths(self) -> tuple[str, ...]:
        """The swept key paths, in order."""
        return tuple(path for path, _ in self.parameters)


@dataclass(frozen=True)
class Design:
    """One design of a sweep: the experiment with the design's overrides.

    Attributes:
        index: position in the expansion (0-based).
        id: ``d<index>`` zero-padded to the sweep's size, e.g. ``d07``.
        values: one value per swept key path, in the order of :attr:`SweepSpec.parameters`.
        settings: the design's whole experiment mapping (overrides and derived seeds applied), what a worker
            parses and runs.
        key: SHA-256 of the canonical JSON of ``settings`` and the prrr version: the design's name in the store.
        experiment: the parsed, checked experiment; None when skipped.
        skipped: why the design is skipped (``on_unreachable: skip``), else None.
    """

    index: int
    id: str
    values: tuple[Any, ...]
    settings: Any
    key: str
    experiment: Experiment | None
    skipped: str | None = None


@dataclass(frozen=True)
class Sweep:
    """A checked sweep file.

    Attributes:
        name: the experiment's name (the default results folder).
        source: the file.
        spec: the ``sweep:`` section.
        base: the experiment mapping without ``sweep`` (what every design overrides).
        designs: every design, in expansion order.
    """

    name: str
    source: str
    spec: SweepSpec
    base: Any
    designs: tuple[Design, ...]

    @property
    def runnable(self) -> tuple[Design, ...]:
        """The designs that are not skipped."""
        return tuple(d for d in self.designs if d.skipped is None)


def _parse_path(ctx: Context, path: Any) -> list[str | int]:
    """``a.b[2].c`` as ``["a", "b", 2, "c"]``."""
    if not isinstance(path, str) or not path:
        raise ctx.error(f"expected a key path such as 'manipulator.rail_limits', got {path!r}")
    steps: list[str | int] = []
    for segment in path.split("."):
        m = _SEGMENT.fullmatch(segment)
        if m is None:
            raise ctx.error(
                f"expected a key path of names separated by dots, with [i] for a list entry "
                f"(e.g. 'variants[1].redundant_legs'), got {path!r}"
            )
        steps.append(m.group(1))
        steps += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    top = steps[0]
    allowed = [k for k in TOP_KEYS if k not in FIXED_KEYS]
    if top not in allowed:
        raise ctx.error(f"cannot sweep {top!r}; a key path starts with one of: {', '.join(allowed)}")
    return steps


def _set(ctx: Context, data: dict, steps: list[str | int], value: Any) -> None:
    """Set ``value`` at ``steps`` in ``data`` (missing mappings are created, list entries must exist)."""
    node: Any = data
    for depth, step in enumerate(steps):
        last = depth == len(steps) - 1
        if isinstance(step, int):
            if not isinstance(node, list) or step >= len(node):
                size = f"a list of {len(node)} entries" if isinstance(node, list) else f"not a list ({node!r})"
                raise ctx.error(f"no entry [{step}] to override: the file's value there is {size}")
            if last:
                node[step] = copy.deepcopy(value)
            else:
                node = node[step]
            continue
        if not isinstance(node, dict):
            raise ctx.error(f"no key {step!r} to override: the file's value there is not a mapping ({node!r})")
        if last:
            node[step] = copy.deepcopy(value)
        else:
            if node.get(step) is None:
                following = steps[depth + 1]
                if step == "variants" and depth == 0:
                    node[step] = copy.deepcopy(DEFAULT_VARIANTS)
                elif isinstance(following, int):
                    raise ctx.error(f"no list {step!r} in the file to pick entry [{following}] of")
                else:
                    node[step] = {}
            node = node[step]


def _spec(ctx: Context, data: Any) -> tuple[SweepSpec, list[list[str | int]]]:
    data = check_keys(ctx, data, ("parameters", "mode", "on_unreachable"), required=("parameters",))
    mode = choice(ctx.at("mode"), data.get("mode", SweepSpec.mode), MODES)
    given = data.get("on_unreachable", SweepSpec.on_unreachable)
    on_unreachable = choice(ctx.at("on_unreachable"), given, ON_UNREACHABLE)
    params = data["parameters"]
    pc = ctx.at("parameters")
    if not isinstance(params, dict) or not params:
        raise pc.error(f"expected a mapping of key paths to lists of values, got {params!r}")
    parameters: list[tuple[str, tuple[Any, ...]]] = []
    steps: list[list[str | int]] = []
    for path, values in params.items():
        c = pc.at(str(path))
        s = _parse_path(c, path)
        if not isinstance(values, list) or not values:
            raise c.error(f"expected a non-empty list of values, got {values!r}")
        seen: dict[str, int] = {}
        for i, v in enumerate(values):
            try:
                text = canonical(v)
            except (TypeError, ValueError):
                raise c.at(i).error(f"expected a plain value (number, string, list, mapping), got {v!r}") from None
            if text in seen:
                raise c.at(i).error(f"value {value_label(v)} is listed twice (also [{seen[text]}])")
            seen[text] = i
        for other_path, other in zip(parameters, steps, strict=True):
            short, long = sorted((s, other), key=len)
            if long[: len(short)] == short:
                raise c.error(f"overlaps the swept key path {other_path[0]!r}; sweep one or the other")
        parameters.append((path, tuple(values)))
        steps.append(s)
    sizes = [len(v) for _, v in parameters]
    if mode == "zip" and len(set(sizes)) > 1:
        listed = ", ".join(f"{p}: {n}" for (p, _), n in zip(parameters, sizes, strict=True))
        raise pc.error(f"mode zip needs lists of equal length, got {listed}")
    count = sizes[0] if mode == "zip" else math.prod(sizes)
    if count > MAX_DESIGNS:
        raise pc.error(f"expected at most {MAX_DESIGNS} designs, got {count} ({' x '.join(map(str, sizes))})")
    return SweepSpec(tuple(parameters), mode, on_unreachable), steps


def design_seed(seed: int, spec: SweepSpec, values: tuple[Any, ...]) -> int:
    """The optimiser seed of a design: from the file's ``seed`` and the design's own values only.

    ``numpy.random.SeedSequence`` over the seed and the SHA-256 of the canonical JSON of the design's
    (key path, value) pairs; a non-negative 63-bit integer. Independent of the design's position, of the
    other designs and of scheduling.
    """
    pairs = [[path, value] for path, value in zip(spec.paths, values, strict=True)]
    digest = hashlib.sha256(canonical(pairs).encode("utf-8")).digest()
    words = np.frombuffer(digest, dtype="<u4").tolist()
    state = np.random.SeedSequence([seed, *words]).generate_state(1, np.uint64)
    return int(state[0] >> np.uint64(1))


def _with_seeds(settings: dict, spec: SweepSpec, values: tuple[Any, ...]) -> dict:
    """``settings`` with ``optimizer.seed`` and every variant's own seed replaced by :func:`design_seed`.

    A seed that is not a non-negative integer is left for :func:`parse_experiment` to refuse.
    """

    def derive(opt: Any) -> None:
        if isinstance(opt, dict):
            seed = opt.get("seed", 0)
            if isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0:
                opt["seed"] = design_seed(seed, spec, values)

    opt = settings.get("optimizer")
    if opt is None:
        opt = settings["optimizer"] = {}
    derive(opt)
    for variant in settings.get("variants") or ():
        if isinstance(variant, dict) and isinstance(variant.get("optimizer"), dict) and "seed" in variant["optimizer"]:
            derive(variant["optimizer"])
    return settings


def _design_key(settings: Any) -> str:
    return hashlib.sha256(canonical({"prrr": __version__, "settings": settings}).encode("utf-8")).hexdigest()


def parse_sweep(data: Any, source: str = "<memory>") -> Sweep:
    """Check a sweep document and expand it into designs, each parsed and physically checked.

    Raises:
        ConfigError: a bad ``sweep:`` section (naming its key path), or a design that is refused, as
            ``<source>: sweep design d03 (manipulator.rail_limits = [0.1, 0.05]): <the experiment's error>``.
    """
    root = Context(source)
    if not isinstance(data, dict):
        raise root.error(f"expected a mapping of keys, got {data!r}")
    if "sweep" not in data:
        raise root.at("sweep").error(
            "missing required key (a sweep file has a 'sweep:' section; see docs/tutorials/sweeps.md)"
        )
    spec, steps = _spec(root.at("sweep"), data["sweep"])
    base = {k: copy.deepcopy(v) for k, v in data.items() if k != "sweep"}
    if spec.mode == "grid":
        combos = list(itertools.product(*(values for _, values in spec.parameters)))
    else:
        combos = list(zip(*(values for _, values in spec.parameters), strict=True))
    width = len(str(len(combos) - 1))
    designs = []
    for index, values in enumerate(combos):
        design_id = f"d{index:0{width}d}"
        label = ", ".join(f"{p} = {value_label(v)}" for p, v in zip(spec.paths, values, strict=True))
        where = f"{source}: sweep design {design_id} ({label})"
        settings = copy.deepcopy(base)
        for path, s, value in zip(spec.paths, steps, values, strict=True):
            _set(Context(where, path), settings, s, value)
        settings = _with_seeds(settings, spec, values)
        try:
            exp, skipped = parse_experiment(settings, source=where), None
        except UnreachableTrajectory as exc:
            if spec.on_unreachable == "error":
                raise
            exp, skipped = None, one_line(str(exc).removeprefix(f"{where}: "))
        designs.append(Design(index, design_id, tuple(values), settings, _design_key(settings), exp, skipped))
    name = designs[0].experiment.name if designs[0].experiment is not None else str(base.get("name"))
    return Sweep(name=name, source=source, spec=spec, base=base, designs=tuple(designs))


def load_sweep(path: str | Path) -> Sweep:
    """Read a sweep file and expand it (see :func:`parse_sweep`).

    Raises:
        ConfigError: an unreadable file, a YAML syntax error, a bad ``sweep:`` section or a refused design.
    """
    return parse_sweep(read_document(path), source=str(path))
