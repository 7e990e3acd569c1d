"""The study's summary: the content of ``summary.json`` and the one-screen table the CLI prints."""

from __future__ import annotations

from prrr.description.experiment import resolved_settings
from prrr.outputs.tables import versions
from prrr.results import StudyResult

__all__ = ["summary_dict", "summary_table"]


def summary_dict(study: StudyResult) -> dict:
    """The content of ``summary.json``: settings, versions, seed and per-variant figures (no wall times)."""
    exp = study.experiment
    variants = []
    for res in study.variants:
        s = res.summary()
        s.pop("seconds", None)
        for name, sim in res.sim.items():
            s[f"mujoco_{name}"] = sim.get("summary", {})
        if res.tradeoff is not None:
            s["tradeoff"] = res.tradeoff
        variants.append(s)
    return {
        "experiment": exp.name,
        "source": exp.source,
        "settings": resolved_settings(exp),
        "seed": exp.optimizer.seed,
        "notes": list(getattr(exp, "notes", ())),
        "objective": exp.optimizer.objective,
        "wrench": exp.wrench(),
        "points": len(exp.poses()),
        "thresholds": {"cond_max": exp.thresholds.cond_max, "type1_min": exp.thresholds.type1_min},
        "versions": versions(),
        "variants": variants,
    }


def summary_table(study: StudyResult) -> str:
    """One screen of text: per variant the peak and mean torque norm, where the peak is, singular points."""
    head = f"{'variant':<16}{'method':<11}{'peak ‖τ‖ [N·m]':>16}{'at x [m]':>10}{'mean ‖τ‖':>11}{'near-sing.':>11}"
    head += f"{'max|f| [N]':>12}{'MJ static':>11}{'replay (at x)':>17}{'off line':>9}"
    lines = [
        f"{study.experiment.name}: {len(study.experiment.poses())} points, "
        f"load {study.experiment.load.force:g} N, objective {study.experiment.optimizer.objective}",
        head,
        "-" * len(head),
    ]
    for res in study.variants:
        s = res.summary()
        f = f"{s['max_abs_force']:.3g}" if "max_abs_force" in s else "-"
        st = res.sim.get("static", {}).get("summary", {})
        mj = f"{st['max_error']:.1e}" if st.get("max_error") is not None else ("FAILED" if "error" in st else "-")
        rp = res.sim.get("replay", {}).get("summary", {})
        if rp.get("max_rel_error") is not None:
            replay = f"{rp['max_rel_error']:.1e} ({rp['max_rel_error_at_x']:.3f})"
            off = str(rp.get("off_line_points", "-"))
        else:
            replay, off = ("FAILED" if "error" in rp else "-"), "-"
        if rp and not rp.get("stable", True):
            replay = "UNSTABLE"
        lines.append(
            f"{s['name']:<16}{s['method']:<11}{s['peak_torque_norm']:>16.4g}{s['peak_at_x']:>10.3f}"
            f"{s['mean_torque_norm']:>11.4g}{s['near_singular_points']:>11d}{f:>12}{mj:>11}{replay:>17}{off:>9}"
        )
    lines.append("MJ static: max |e_mj - e| / max(1, |e|) over the points.  replay: max relative error against the")
    lines.append(
        "analytic efforts of the configuration reached.  off line: points the simulated platform missed by > 1 mm."
    )
    lines.append(f"done in {study.seconds:.2f} s")
    return "\n".join(lines)
