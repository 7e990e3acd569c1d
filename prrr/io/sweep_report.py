"""A sweep in words: ``sweep.md`` (the best designs per variant) from the sweep's table.

Everything here is computed from :class:`prrr.io.sweep_tables.SweepTable`, the content of
``sweep.csv``, so that a fresh run and a folder read back give the same text.
"""

from __future__ import annotations

import json
import math

from prrr.config.sweep import Sweep
from prrr.io.sweep_tables import SweepRow, SweepTable

__all__ = ["sweep_markdown", "reproduction_section", "TOP"]

#: Designs listed per variant in ``sweep.md``.
TOP = 5
HEADS = {
    "peak_torque_norm": "peak ‖τ‖ [N·m]",
    "mean_torque_norm": "mean ‖τ‖ [N·m]",
    "max_abs_torque": "max |τ_i| [N·m]",
    "max_rail_force": "max |f_i| [N]",
    "rail_travel": "rail travel [m]",
    "near_singular_points": "near-singular points",
    "infeasible_points": "infeasible points",
    "peak_dynamic_torque_norm": "peak ‖τ‖ with inertia [N·m]",
    "rms_dynamic_torque_norm": "RMS ‖τ‖ with inertia [N·m]",
    "max_rail_speed": "max rail speed [m/s]",
    "max_dynamic_rail_force": "max |f_i| with inertia [N]",
}


def _cell(value: float | int | None) -> str:
    if value is None:
        return "–"
    if isinstance(value, int):
        return str(value)
    return f"{value:.4g}"


def _table(table: SweepTable, rows: tuple[SweepRow, ...], variant: bool, rank: bool) -> list[str]:
    head = (["rank"] if rank else []) + ["design", *(f"`{p}`" for p in table.paths)]
    head += (["variant"] if variant else []) + [HEADS[c].replace("|", "\\|") for c in table.columns]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for i, r in enumerate(rows, 1):
        cells = ([str(i)] if rank else []) + [r.design, *r.values] + ([r.variant] if variant else [])
        cells += [_cell(r.metric(c)) for c in table.columns]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def sweep_markdown(sweep: Sweep, table: SweepTable) -> str:
    """``sweep.md``: what was swept, the best designs of each variant by peak ‖τ‖, the Pareto front of peak
    torque against rail travel, and the designs skipped or failed. No timings (those are in ``sweep.json``)."""
    spec = sweep.spec
    sizes = " × ".join(f"`{p}` ({len(v)} values)" for p, v in spec.parameters)
    lines = [
        f"# Sweep `{sweep.name}`",
        "",
        f"{len(sweep.designs)} designs of `{sweep.source}`, mode `{spec.mode}`: {sizes}. Each design's optimiser "
        "seed is derived from the file's seed and the design's own values.",
        "",
        f"## Best designs per variant (lowest peak ‖τ‖, top {TOP})",
        "",
    ]
    for name in table.variants:
        best = table.best(name)
        lines += [f"### {name}", ""]
        if len({r.metrics for r in best}) == 1 and len(best) > 1:
            lines += [f"The same in all {len(best)} designs computed (the swept values do not change it):", ""]
            best = best[:1]
        lines += _table(table, best[:TOP], variant=False, rank=True) if best else ["No design computed."]
        lines.append("")
    front = table.pareto()
    lines += [
        "## Pareto front: peak ‖τ‖ against rail travel",
        "",
        "Designs and variants that no other beats in both (lower is better), by increasing rail travel.",
        "",
    ]
    lines += _table(table, front, variant=True, rank=False) if front else ["No design computed."]
    lines.append("")
    skipped = [r for r in table.rows if r.error.startswith("skipped: ")]
    failed = [r for r in table.rows if r.error and not r.error.startswith("skipped: ")]
    if skipped:
        lines += ["## Skipped designs", ""]
        lines += [f"- {r.design} ({', '.join(r.values)}): {r.error.removeprefix('skipped: ')}" for r in skipped]
        lines.append("")
    if failed:
        lines += ["## Failed", ""]
        lines += [f"- {r.design} {r.variant or '(whole design)'}: {r.error}" for r in failed]
        lines.append("")
    return "\n".join(lines)


#: The key paths and variant names of ``experiments/sweep_rails.yaml`` that :func:`reproduction_section` reads.
RAILS_PATH, LEGS_PATH, REFERENCE, REDUNDANT = "manipulator.rail_limits", "variants[1].redundant_legs", "3-RRR", "DOKR"
#: The paper's redundant sets, in its order (1-, 2-, 3-DOKR).
PAPER_SETS = ("[1]", "[1, 2]", "[1, 2, 3]")
#: The GA's solution quality (its benchmark target: within 0.1 % of the exhaustive optimum).
GA_TOL = 1e-3


def _legs_name(label: str) -> str:
    legs = json.loads(label)
    return f"{len(legs)}-DOKR, leg{'s' if len(legs) > 1 else ''} {', '.join(map(str, legs))}" if legs else "3-RRR"


def reproduction_section(table: SweepTable, paper_rails: str, folder: str = "results/sweep_rails") -> list[str]:
    """The REPRODUCTION.md section of the rails × legs sweep: which design is best, and how much the
    paper's conclusions (redundancy lowers the torque; more redundant legs lower it more) depend on its
    rail limits ``paper_rails`` (as written in ``sweep.csv``, e.g. ``[0.05, 0.1]``).

    Every number is read from ``table`` (``sweep.csv``): peak ‖τ‖ per design, the 3-RRR's as the reference.
    """
    k_rails, k_legs = table.paths.index(RAILS_PATH), table.paths.index(LEGS_PATH)
    rows = table.computed(REDUNDANT)
    boxes = list(dict.fromkeys(r.values[k_rails] for r in table.rows))
    sets = list(dict.fromkeys(r.values[k_legs] for r in table.rows))
    peak = {(r.values[k_rails], r.values[k_legs]): r.number("peak_torque_norm") for r in rows}
    mean = {(r.values[k_rails], r.values[k_legs]): r.metric("mean_torque_norm") for r in rows}
    ref = table.computed(REFERENCE)
    rrr = max(r.number("peak_torque_norm") for r in ref) if ref else math.nan
    best = min(rows, key=lambda r: r.number("peak_torque_norm"))
    lines = [
        "## Beyond the paper: which legs to make redundant, and how long their rails",
        "",
        f"`experiments/sweep_rails.yaml` (`prrr sweep`, results in `{folder}/`): the paper's line, load and GA, "
        f"{len(boxes)} rail boxes (`{RAILS_PATH}`, the same for every redundant rail) × {len(sets)} sets of "
        f"redundant legs, {len(boxes) * len(sets)} designs; the 3-RRR's peak ‖τ‖ is {rrr:.4g} N·m. Peak ‖τ‖ [N·m] "
        "of each design (mean ‖τ‖ in brackets); the paper's box is marked *:",
        "",
        "| redundant legs | " + " | ".join(f"{b}{' *' if b == paper_rails else ''}" for b in boxes) + " |",
        "|---|" + "---|" * len(boxes),
    ]
    for s in sets:
        cells = []
        for b in boxes:
            v = peak.get((b, s))
            cells.append("–" if v is None else f"{v:.4g} ({mean[(b, s)]:.3g})")
        lines.append(f"| {s} | " + " | ".join(cells) + " |")
    lines += [
        "",
        f"Best design: {_legs_name(best.values[k_legs])} on rails {best.values[k_rails]} m ({best.design}): peak "
        f"‖τ‖ {best.metric('peak_torque_norm'):.4g} N·m, mean {best.metric('mean_torque_norm'):.4g} N·m, rail travel "
        f"{best.metric('rail_travel'):.3g} m, max rail force {best.metric('max_rail_force'):.4g} N.",
    ]
    in_paper_box = [r for r in rows if r.values[k_rails] == paper_rails]
    if in_paper_box:
        top = min(in_paper_box, key=lambda r: r.number("peak_torque_norm"))
        lines.append(
            f"With the paper's rails {paper_rails} m the best is {_legs_name(top.values[k_legs])}: peak ‖τ‖ "
            f"{top.metric('peak_torque_norm'):.4g} N·m."
        )
    lines += [
        "(Per-point optima, as in the paper: the rails may jump between points, hence the rail travel; "
        "`experiments/paper.yaml`'s path variants give schedules a rail can follow.)",
        "",
        "How the paper's conclusions depend on the rail limits (peak ‖τ‖; a step within the GA's "
        f"{GA_TOL:.1%} of the optimum counts as equal):",
        "",
    ]
    holds, below_all = [], []
    for b in boxes:
        have = [s for s in sets if (b, s) in peak]
        below = [s for s in have if peak[(b, s)] < rrr]
        if len(below) == len(have):
            below_all.append(b)
        chain = [peak[(b, s)] for s in PAPER_SETS if (b, s) in peak]
        if len(chain) < len(PAPER_SETS):
            order = "not all of the paper's sets computed"
        else:
            falls = all(y <= x * (1 + GA_TOL) for x, y in zip(chain[:-1], chain[1:], strict=True))
            if falls:
                holds.append(b)
            order = ("holds" if falls else "does not hold") + " (" + " → ".join(f"{v:.4g}" for v in chain) + ")"
        by_count: dict[int, list[str]] = {}
        for s in have:
            by_count.setdefault(len(json.loads(s)), []).append(s)
        ranks = []
        for n, group in sorted(by_count.items()):
            in_box = {s: peak[(b, s)] for s in group}
            group.sort(key=in_box.__getitem__)
            paper_set = next((s for s in PAPER_SETS if len(json.loads(s)) == n), None)
            rank = (
                f", the paper's {paper_set} {group.index(paper_set) + 1} of {len(group)}" if paper_set in group else ""
            )
            ranks.append(f"{n} leg{'s' if n > 1 else ''}: {group[0]}{rank}")
        lines.append(
            f"- rails {b} m{' (the paper)' if b == paper_rails else ''}: {len(below)} of {len(have)} redundant "
            f"sets have a lower peak ‖τ‖ than the 3-RRR; 1 → 2 → 3 redundant legs (the paper's 1-, 2-, 3-DOKR): "
            f"{order}; best set of {'; '.join(ranks)}."
        )
    lines += [
        "",
        f"So redundancy lowers the peak torque below the 3-RRR's on {len(below_all)} of {len(boxes)} rail boxes "
        f"with every set of legs, and the paper's more-legs-is-better ordering holds on {len(holds)} of "
        f"{len(boxes)} boxes ({', '.join(holds) or 'none'}). Where a box starts at ρ = 0, a set's configurations "
        "include those of each of its subsets (a rail left at 0 is the leg without it), so adding a leg cannot "
        "raise the optimum; a box that starts above 0 has no such guarantee.",
    ]
    return lines
