"""``python -m benchmarks [--quick] [--out DIR]``: run the benchmark figures and write the report.

Full mode writes ``BENCHMARKS.md`` at the repository root and ``benchmarks/results.json`` (or both into
``--out DIR``); quick mode (CI) runs tiny sizes to prove the harness works, and writes into ``--out``
or a fresh temporary folder, never over the committed report. Peers that are not installed are
skipped with a note.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "tolist"):
        return _jsonable(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return str(obj)
    return obj


def run(quick: bool, out: Path | None, config=None, log=None) -> dict:
    """Run the suite and write ``BENCHMARKS.md`` and ``results.json``; returns the results."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from benchmarks import suite
    from benchmarks.report import markdown, summary_rows
    from benchmarks.timing import load_average, machine_info

    log = log or (lambda msg: print(f"[bench] {msg}", file=sys.stderr, flush=True))
    config = config or (suite.QUICK if quick else suite.FULL)
    if out is None and quick:
        out = Path(tempfile.mkdtemp(prefix="prrr-bench-"))
    md_path = (out / "BENCHMARKS.md") if out else ROOT / "BENCHMARKS.md"
    json_path = (out / "results.json") if out else ROOT / "benchmarks" / "results.json"
    machine = machine_info(ROOT)
    t0 = time.perf_counter()
    figures = suite.run_suite(config, log)
    machine["load_average_end"] = load_average()
    command = "python -m benchmarks" + (" --quick" if quick else "") + (f" --out {out}" if out else "")
    results = {
        "command": command,
        "mode": config.mode,
        "wall_seconds": time.perf_counter() - t0,
        "machine": machine,
        "summary": summary_rows(figures),
        "figures": figures,
    }
    md_path.parent.mkdir(parents=True, exist_ok=True)
    json_path.parent.mkdir(parents=True, exist_ok=True)
    json_path.write_text(json.dumps(_jsonable(results), indent=2, allow_nan=False) + "\n", encoding="utf-8")
    md_path.write_text(markdown(results), encoding="utf-8")
    log(f"wrote {md_path} and {json_path} in {results['wall_seconds']:.0f} s")
    for row in results["summary"]:
        # Quick mode's sizes are far too small to judge a speed target: it only proves the harness runs.
        status = "not judged in quick mode" if quick else row["status"]
        log(f"  {row['figure']}: {row['measured']} (target {row['target']}: {status})")
    return results


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes, one repeat: proves the harness runs (CI)")
    ap.add_argument("--out", type=Path, default=None, help="folder for BENCHMARKS.md and results.json")
    args = ap.parse_args(argv)
    results = run(args.quick, args.out)
    return 1 if any("error" in f for f in results["figures"].values()) else 0


if __name__ == "__main__":
    sys.exit(main())
