"""The generated reproduction report: its verdicts and counts agree with the results files it reads."""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

import prrr.app.report
from prrr.app.cli import EXIT_OK, main
from prrr.app.report import report as write_report
from prrr.io.dynamics_report import DURATION_SWEEP
from prrr.io.report import REPORT_EXPERIMENTS, REPORT_SWEEP

ROOT = Path(__file__).resolve().parent.parent
SHORT = {"start": [0.395, 0.144], "end": [0.415, 0.144], "step": 0.001}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """The report of the four shipped experiments, each cut to 21 points around the 3-RRR singularity."""
    tmp = tmp_path_factory.mktemp("report")
    exps = tmp / "experiments"
    exps.mkdir()
    for name in REPORT_EXPERIMENTS:
        data = yaml.safe_load((ROOT / "experiments" / f"{name}.yaml").read_text())
        timing = data.get("trajectory", {}).get("timing")
        data["trajectory"] = dict(SHORT, timing=timing) if timing is not None else SHORT
        dynamics = bool(data.get("mujoco", {}).get("dynamics", False))
        data["mujoco"] = {"static_check": False, "replay": False, "dynamics": dynamics}
        data["video"] = {"enabled": False}
        (exps / f"{name}.yaml").write_text(yaml.safe_dump(data))
    data = yaml.safe_load((ROOT / "experiments" / f"{REPORT_SWEEP}.yaml").read_text())  # the sweep, as short
    data["trajectory"] = SHORT
    data["mujoco"] = {"static_check": False, "replay": False}
    (exps / f"{REPORT_SWEEP}.yaml").write_text(yaml.safe_dump(data))
    data = yaml.safe_load((ROOT / "experiments" / f"{DURATION_SWEEP}.yaml").read_text())  # timed, as short
    data["trajectory"] = dict(SHORT, timing=data["trajectory"]["timing"])
    (exps / f"{DURATION_SWEEP}.yaml").write_text(yaml.safe_dump(data))
    out = write_report(tmp / "results", tmp / "REPRODUCTION.md", progress=None, experiments=exps)
    return out.read_text(), tmp / "results"


def _columns(folder: Path) -> dict[str, dict[str, np.ndarray]]:
    with open(folder / "trajectory.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    out: dict[str, dict[str, list]] = {}
    for r in rows:
        d = out.setdefault(r["variant"], {})
        for k, v in r.items():
            d.setdefault(k, []).append(v)
    return {
        name: {
            k: np.array([float(x) if x else np.nan for x in v])
            for k, v in d.items()
            if k not in ("variant", "singularity", "binding")
        }
        for name, d in out.items()
    }


def test_sweep_section_reads_the_sweeps_csv(report):
    text, results = report
    section = text[text.index("## Beyond the paper: which legs to make redundant") :]
    with open(results / "sweep_rails" / "sweep.csv", newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r["variant"] == "DOKR"]
    assert len(rows) == 42 and not any(r["error"] for r in rows)
    best = min(rows, key=lambda r: float(r["peak_torque_norm"]))
    assert f"({best['design']}): peak ‖τ‖ {float(best['peak_torque_norm']):.4g} N·m" in section
    assert "| redundant legs | [0.05, 0.1] * |" in section  # the paper's rail box is marked
    assert section.count("\n- rails ") == 6


def test_every_claim_has_a_verdict(report):
    text, _ = report
    for n in (1, 2, 3):
        m = re.search(rf"^## Claim {n}:.* — \*\*(holds|holds in part|does not hold)\*\*$", text, re.M)
        assert m, f"claim {n} has no verdict"


def test_claim3_counts_match_the_csv(report):
    text, results = report
    paper = _columns(results / "paper")
    zero = _columns(results / "paper-rails-from-zero")
    n = len(paper["3-RRR"]["x"])
    for a, b in (("1-DOKR", "2-DOKR"), ("2-DOKR", "3-DOKR"), ("1-DOKR", "3-DOKR")):
        pa, pb = paper[a]["objective"], paper[b]["objective"]
        za, zb = zero[a]["objective"], zero[b]["objective"]
        n_p = int(np.sum(pb <= pa * (1 + 1e-6)))
        n_z = int(np.sum(zb <= za * (1 + 1e-6)))
        row = re.search(rf"^\| {b} vs {a} \| (\d+) of {n} \| .* \| (\d+) of {n} \|$", text, re.M)
        assert row, f"no row for {b} vs {a}"
        assert (int(row.group(1)), int(row.group(2))) == (n_p, n_z)


def test_claim2_counts_match_the_csv(report):
    text, results = report
    paper = _columns(results / "paper")
    t0 = np.sqrt(sum(paper["3-RRR"][f"tau{i}"] ** 2 for i in (1, 2, 3)))
    for name in ("1-DOKR", "2-DOKR", "3-DOKR"):
        t = np.sqrt(sum(paper[name][f"tau{i}"] ** 2 for i in (1, 2, 3)))
        row = re.search(rf"^\| {name} \| (\d+) \|", text, re.M)
        assert row and int(row.group(1)) == int(np.sum(t < t0))


def test_singular_crossing_lies_where_the_csv_det_changes_sign(report):
    text, results = report
    rrr = _columns(results / "paper")["3-RRR"]
    flips = np.nonzero(np.sign(rrr["det_jx"][1:]) != np.sign(rrr["det_jx"][:-1]))[0]
    assert flips.size
    x_star = float(re.search(r"x\* = ([0-9.]+) m", text).group(1))
    assert rrr["x"][flips[0]] <= x_star <= rrr["x"][flips[0] + 1]
    # The torque grows like 1/distance: the tabulated products agree to 2 % at the three smallest distances.
    products = [float(v) for v in re.findall(r"^\| 1e-0[5-7] \| [^|]+ \| ([0-9.e+-]+) \|$", text, re.M)]
    assert len(products) == 3 and max(products) / min(products) < 1.02


def test_working_mode_table_marks_the_default(report):
    text, _ = report
    assert re.search(r"^\| `\+\+\+` \(default\) \| True \| 0\.405", text, re.M)


def test_dynamics_section_matches_its_summary(report):
    text, results = report
    import json

    summary = json.loads((results / "paper-dynamics" / "summary.json").read_text())
    for v in summary["variants"]:
        d = v["mujoco_dynamics"]
        row = re.search(rf"^\| {re.escape(v['name'])} \| ([^|]+) \| [^|]+ \| ([^|]+) \| ([0-9.]+) \|$", text, re.M)
        assert row, v["name"]
        # The report prints 3 significant digits.
        assert float(row.group(2)) == pytest.approx(d["max_abs_difference_from_static"], rel=5e-3)


def test_constrained_section_matches_the_csv(report):
    """The constrained table's peak ‖τ‖, its saving against the 3-RRR and the infeasible counts, recomputed
    from paper_constrained's trajectory.csv (τ and feasible columns)."""
    text, results = report
    cols = _columns(results / "paper_constrained")
    section = text[text.index("## Beyond the paper: under a real machine's limits") :]
    peak = {
        name: float(np.nanmax(np.linalg.norm([c["tau1"], c["tau2"], c["tau3"]], axis=0))) for name, c in cols.items()
    }
    for name, c in cols.items():
        row = re.search(
            rf"^\| {re.escape(name)} \| ([^|]+) \| ([^|]+) \| [^|]+ \| [^|]+ \| [^|]+ \| (\d+)", section, re.M
        )
        assert row, name
        assert float(row.group(1)) == pytest.approx(peak[name], rel=5e-4)
        assert int(row.group(3)) == int(np.sum(c["feasible"] == 0))
        if name != "3-RRR":
            saved = 100.0 * (1.0 - peak[name] / peak["3-RRR"])
            assert float(row.group(2).rstrip(" %")) == pytest.approx(saved, abs=0.051)


def test_left_out_sections_are_named_in_the_report_and_on_stderr(report, capsys, monkeypatch):
    """The fixture's paper run has no MuJoCo static check or replay: the report once dropped the MuJoCo
    section without a word. Now a line under the header and a note on stderr name it and say why."""
    text, results = report
    assert "## MuJoCo cross-check" not in text
    why = f"{results / 'paper'}/ has no MuJoCo static check or replay (run without --no-mujoco to include it)"
    ws = "the workspace section, because no workspace map was given (no workspace.yaml)"  # none in the fixture
    assert text.count("*Left out: ") == 2
    assert f"*Left out: the MuJoCo cross-check section, because {why}.*\n*Left out: {ws}.*" in text
    assert "## Beyond the paper: workspace maps" not in text
    assert text.index("*Left out: ") < text.index("## Which working mode")
    # The sections whose results are there are in (dynamics in paper-dynamics, the path variants in paper).
    assert "## Beyond statics: inertia" in text and "## Beyond the paper: rail schedules" in text
    # The same report again from the same folders (nothing reruns): one note per left-out section.
    capsys.readouterr()
    lines: list[str] = []
    again = write_report(
        results, results.parent / "again.md", experiments=results.parent / "experiments", log=lines.append
    )
    assert again.read_text() == text
    assert capsys.readouterr().err == ""  # the report's lines go to its log only
    assert lines == [
        f"prrr: note: report: left out the MuJoCo cross-check section, because {why}",
        f"prrr: note: report: left out {ws}",
    ]
    # The command line writes those lines on stderr.
    monkeypatch.setattr(prrr.app.report, "EXPERIMENTS_DIR", results.parent / "experiments")
    cli = results.parent / "cli.md"
    assert main(["report", "--results", str(results), "--out", str(cli), "--quiet"]) == EXIT_OK
    assert cli.read_text() == text
    out, err = capsys.readouterr()
    assert out.splitlines() == [str(cli)] and err.splitlines() == lines


def _cell(text: str) -> float:
    """A number of the moving section's tables (— is NaN)."""
    return math.nan if text.strip() == "—" else float(text)


def test_moving_section_matches_the_csv(report):
    """The moving section's per-variant figures of paper_fast, recomputed from its trajectory.csv: ‖τ‖ with
    inertia from MuJoCo's inverse dynamics columns (an independent model of the machine), its RMS over the
    t column by the trapezoid rule, the rails' speeds and accelerations, the rail forces; the savings against
    the 3-RRR from those; MuJoCo's agreement as its summary states it."""
    import json

    text, results = report
    section = text[text.index("## Beyond statics: the machine moving") :]
    part = section[section.index("`experiments/paper_fast.yaml`") : section.index("`experiments/paper_dynamics.yaml`")]
    cols = _columns(results / "paper-fast")
    summary = {v["name"]: v for v in json.loads((results / "paper-fast" / "summary.json").read_text())["variants"]}
    figures = {}
    for name, c in cols.items():
        norm = np.linalg.norm([c["tau1_dyn_mj"], c["tau2_dyn_mj"], c["tau3_dyn_mj"]], axis=0)
        t = c["t"]
        rms = math.sqrt(np.sum(np.diff(t) * (norm[1:] ** 2 + norm[:-1] ** 2) / 2) / (t[-1] - t[0]))
        legs = summary[name]["redundant_legs"]
        rails = [
            np.nanmax(np.abs(c[f"{q}{i}{s}"]))
            for q, s in (("rho", "_d"), ("rho", "_dd"), ("f", "_dyn_mj"))
            for i in legs
        ]
        k = len(legs)
        figures[name] = (
            float(np.max(norm)),
            rms,
            *(max(rails[j * k : (j + 1) * k], default=math.nan) for j in range(3)),
        )
    assert set(figures) == set(summary)
    for name, (peak, rms, speed, accel, force) in figures.items():
        row = re.search(rf"^\| {re.escape(name)} \| (\w+) \|" + r"([^|]+)\|" * 7 + "$", part, re.M)
        assert row, name
        assert row.group(1) == summary[name]["method"]
        printed = [_cell(row.group(j)) for j in (3, 4, 6, 7, 8)]
        for got, want in zip(printed, (peak, rms, speed, accel, force), strict=True):
            assert (math.isnan(got) and math.isnan(want)) or got == pytest.approx(want, rel=5e-3, abs=0.5), name
        saved = row.group(5).strip()
        if name != "3-RRR":
            ref = figures["3-RRR"]
            expect = [
                f"{100.0 * (1.0 - v / r):.1f} %" if v <= r else f"{v / r:.3g}× as much"
                for v, r in ((peak, ref[0]), (rms, ref[1]))
            ]
            got = saved.split(" / ")
            for g, e in zip(got, expect, strict=True):
                if e.endswith("%"):
                    assert float(g.rstrip(" %")) == pytest.approx(float(e.rstrip(" %")), abs=0.051), name
                else:
                    assert g.endswith("× as much") and float(g.split("×")[0]) == pytest.approx(
                        float(e.split("×")[0]), rel=5e-3
                    )
    for name, v in summary.items():
        d = v["mujoco_dynamics"]
        row = re.search(rf"^\| {re.escape(name)} \| ([^|]+) \| ([^|]+) \| ([^|]+) \| (\d+) \| ([^|]+) \|$", part, re.M)
        assert row, name
        assert float(row.group(1)) == pytest.approx(d["max_rel_error"], rel=0.06)
        assert float(row.group(1)) <= float(row.group(2))  # MuJoCo agrees with the analytic efforts
        assert _cell(row.group(3)) == pytest.approx(1e3 * d["max_tracking_error"], rel=5e-3)
        assert int(row.group(4)) == d["off_track_points"]
        assert float(row.group(5).rstrip(" %")) == pytest.approx(100 * d["rms_feedback_share"], rel=5e-3)
    for dyn in (n for n, v in summary.items() if v["method"] == "dynamic"):
        line = next(x for x in part.splitlines() if x.startswith(f"- {dyn} "))
        same = [n for n, v in summary.items() if v["redundant_legs"] == summary[dyn]["redundant_legs"] and n != dyn]
        assert same
        for other in same:
            seg = next(x for x in line.rstrip(".").split("; ") if f"against {other} (" in x)
            m = re.search(r"\): peak (.+), RMS (.+)$", seg)
            assert m, (dyn, other)
            for got, j in zip(m.groups(), (0, 1), strict=True):
                value, reference = figures[dyn][j], figures[other][j]
                if got.endswith("% lower"):
                    saved = 100.0 * (1.0 - value / reference)
                    assert float(got.split(" %")[0]) == pytest.approx(saved, abs=0.051), (dyn, other, got)
                else:
                    assert got.endswith("× as high") and float(got.split("×")[0]) == pytest.approx(
                        value / reference, rel=5e-3
                    )
    assert "fig10_static_vs_dynamic_torques.png" in part and "fig11_rail_speeds.png" in part


def test_the_traversal_time_table_is_the_duration_sweeps_csv(report):
    """Peak ‖τ‖ with inertia per variant and traversal time, as sweep_duration's sweep.csv has it."""
    text, results = report
    section = text[text.index("### The peak against the traversal time") :]
    with open(results / DURATION_SWEEP / "sweep.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    times = list(dict.fromkeys(r["trajectory.timing.duration"] for r in rows))
    assert times == ["0.25", "0.5", "1.0", "2.3"]
    head = re.search(r"^\| variant \| (.+) \|$", section, re.M)
    assert head and head.group(1).split(" | ") == [f"{t} s" for t in times]
    for name in dict.fromkeys(r["variant"] for r in rows):
        line = re.search(rf"^\| {re.escape(name)} \| (.+) \|$", section, re.M)
        assert line, name
        for cell, t in zip(line.group(1).split(" | "), times, strict=True):
            row = next(r for r in rows if r["variant"] == name and r["trajectory.timing.duration"] == t)
            assert float(cell) == pytest.approx(float(row["peak_dynamic_torque_norm"]), rel=5e-3, abs=0.5)
    assert f"results/{DURATION_SWEEP}/sweep_trajectory_timing_duration_moving.png" in section


def test_fastest_section_matches_the_summary_and_the_csv(report):
    """Each variant's least time in the fastest section is summary.json's; a stop names summary.json's stretch;
    MuJoCo's largest effort over its limit is recomputed from the CSV's inverse-dynamics columns."""
    import json

    text, results = report
    section = text[text.index("## How fast can it go") :]
    summary = json.loads((results / "paper-fastest" / "summary.json").read_text())
    cols = _columns(results / "paper-fastest")
    for v in summary["variants"]:
        row = next(line for line in section.splitlines() if line.startswith(f"| {v['name']} |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        if v["min_time"] is None:
            stop = v["no_traversal"]
            assert f"x = {stop['from_x']:.3f}..{stop['to_x']:.3f} m" in cells[2]
            continue
        assert float(cells[2]) == pytest.approx(v["min_time"], rel=1e-3)
        c = cols[v["name"]]
        tau = np.nanmax(np.abs([c[f"tau{i}_dyn_mj"] for i in (1, 2, 3)])) / 20.0
        force = max((np.nanmax(np.abs(c[f"f{leg}_dyn_mj"])) / 150.0 for leg in v["redundant_legs"]), default=0.0)
        assert float(cells[7].rstrip(" %")) == pytest.approx(100 * max(tau, force), abs=0.006)
        assert max(tau, force) <= 1.005
