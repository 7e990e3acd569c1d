"""Running an experiment end to end: study, MuJoCo checks, files, figures, videos, summary table."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

from prrr.experiment import Experiment
from prrr.output import atomic_folder, versions, write_csv, write_summary
from prrr.study import StudyResult, run_study

__all__ = ["run_experiment", "summary_table", "summary_dict", "TqdmProgress"]


class TqdmProgress:
    """A ``progress(label, done, total)`` callback drawing one tqdm bar per label on stderr."""

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled
        self.bars: dict[str, object] = {}

    def __call__(self, label: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        from tqdm import tqdm

        bar = self.bars.get(label)
        if bar is None:
            # One bar at a time: finish the others (an optimiser that stopped early has finished).
            self.close()
            bar = tqdm(
                total=total or None, desc=f"{label:>18}", unit="it", file=sys.stderr, leave=True, dynamic_ncols=True
            )
            self.bars[label] = bar
        bar.update(done - bar.n)  # type: ignore[attr-defined]

    def close(self) -> None:
        for bar in self.bars.values():
            if bar.total:  # type: ignore[attr-defined]
                bar.update(bar.total - bar.n)  # type: ignore[attr-defined]  # an early stop is a finish
            bar.close()  # type: ignore[attr-defined]
        self.bars.clear()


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
        "settings": exp.raw,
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


def run_experiment(
    exp: Experiment,
    out: Path,
    force: bool = False,
    progress: bool = True,
    mujoco: bool = True,
    video: bool | None = None,
    figures: bool = True,
    log: Callable[[str], None] | None = None,
) -> StudyResult:
    """Run ``exp`` and write ``trajectory.csv``, ``summary.json`` and figures into ``out``, atomically.

    Args:
        out: results folder; written completely or not at all (see :func:`prrr.output.atomic_folder`).
        force: replace an existing folder that is not a complete prrr run.
        progress: tqdm bars on stderr.
        mujoco: run the MuJoCo checks the file enables (False: none).
        video: write the videos (None: as the file says).
        figures: write the PNG figures.
        log: where one-line notes go (e.g. a missing GL backend); default stderr.
    """
    log = log or (lambda msg: print(msg, file=sys.stderr))
    bars = TqdmProgress(progress)
    with atomic_folder(Path(out), force=force) as tmp:
        try:
            study = run_study(exp, bars, mujoco=mujoco)
        finally:
            bars.close()
        write_csv(tmp / "trajectory.csv", study.variants)
        write_summary(tmp / "summary.json", summary_dict(study))
        if figures:
            from prrr.figures import write_figures

            write_figures(study, tmp)
        if video if video is not None else exp.video.enabled:
            from prrr.errors import RenderError

            try:
                from prrr.render import render_study

                render_study(study, tmp, progress=progress)
            except RenderError as exc:
                log(f"prrr: video skipped: {exc}")
    return study
