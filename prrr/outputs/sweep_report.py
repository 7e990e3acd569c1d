"""A sweep in words: ``sweep.md`` (the best designs per variant) from the sweep's table.

Everything here is computed from :class:`prrr.outputs.sweep_tables.SweepTable`, the content of
``sweep.csv``, so that a fresh run and a folder read back give the same text.
"""

from __future__ import annotations

from prrr.description.sweep import Sweep
from prrr.outputs.sweep_tables import SweepRow, SweepTable

__all__ = ["sweep_markdown", "TOP"]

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
}


def _cell(value) -> str:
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
