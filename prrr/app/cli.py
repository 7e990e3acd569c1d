"""The ``prrr`` command line.

    prrr run [EXPERIMENT.yaml] [--out DIR] [--force] [--no-mujoco] [--video/--no-video]
    prrr render [EXPERIMENT.yaml] [--variant NAME] [--out FILE.mp4 | DIR] [--force]
    prrr workspace [EXPERIMENT.yaml] [--out DIR] [--force] [--workers N]
    prrr sweep [SWEEP.yaml] [--out DIR] [--workers N] [--dask ADDRESS|local] [--resume]
    prrr report [--results DIR] [--out REPRODUCTION.md]
    prrr models [EXPERIMENT.yaml] [--out DIR]
    prrr schema [experiment|workspace|sweep]

Exit status: 0 done; 2 an error the user can fix (a bad experiment file, a results folder that
would be overwritten, a bad command line, a file that cannot be read or written), printed as one
line on stderr without a traceback; 1 an unexpected internal error, printed as one line with a hint
to rerun with ``--debug`` for the traceback; 130, 143 or 129 interrupted by SIGINT (Ctrl-C), SIGTERM or
SIGHUP (128 + the signal's number): every process the command started is ended, nothing half-written is
left, and one line says what was kept (:mod:`prrr.app.signals`).
Notes on a valid but unusual experiment (e.g. a zero load) go to stderr as ``prrr: note: ...``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NoReturn

from prrr.app.console import Interrupted, default_experiment
from prrr.app.signals import stopping
from prrr.config.schema import KINDS
from prrr.core.validate import one_line
from prrr.errors import PrrrError
from prrr.study.executor import prestart, stop_fork_server

__all__ = ["main", "default_experiment", "EXIT_OK", "EXIT_INTERNAL", "EXIT_USER", "EXIT_INTERRUPTED"]

EXIT_OK, EXIT_INTERNAL, EXIT_USER, EXIT_INTERRUPTED = 0, 1, 2, 130

#: What an interrupted command kept, where it does not say so itself (sweep, render and report do).
_KEPT = {"run": "no results were written", "workspace": "no results were written"}


class _UsageError(Exception):
    """A bad command line (raised instead of argparse's two-line usage message and exit)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise _UsageError(f"{message} (see '{self.prog} --help')")


DEBUG_HELP = "on an error, show the Python traceback instead of one line"

_HELP = {
    "run": "run an experiment (default: experiments/paper.yaml) into a results folder",
    "render": "render the MuJoCo replay of one variant, or of every variant, to MP4",
    "workspace": "map reachability, singularities and optimal rails of every variant over the file's "
    "workspace: grid (default: experiments/workspace.yaml)",
    "sweep": "run a sweep of designs (default: experiments/sweep_rails.yaml) on all cores or a Dask cluster",
    "report": "regenerate REPRODUCTION.md from the results of the report's experiments, running those missing",
    "models": "regenerate the MJCF files of the paper's manipulators, or of an experiment's variants",
    "schema": "print the JSON Schema of the experiment, workspace or sweep files (for editors)",
}


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="prrr", description="3-RRR / 3-PRRR analysis, optimisation and simulation")
    p.add_argument("--debug", action="store_true", help=DEBUG_HELP)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help=_HELP["run"], description=_HELP["run"])
    run.add_argument("experiment", nargs="?", type=Path, help="experiment YAML file (default: experiments/paper.yaml)")
    run.add_argument("--out", type=Path, help="results folder (default: results/<name>/), replaced as a whole")
    run.add_argument(
        "--force",
        action="store_true",
        help="replace a results folder holding more than this run writes (videos, MuJoCo checks, figures, "
        "variants); never the experiment file, the working directory or files prrr did not write",
    )
    run.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo checks")
    run.add_argument("--video", dest="video", action="store_true", default=None, help="write videos")
    run.add_argument("--no-video", dest="video", action="store_false", help="do not write videos")
    run.add_argument("--no-figures", action="store_true", help="do not write figures")
    run.add_argument(
        "--workers",
        type=_positive,
        help="processes running the variants and videos in parallel (default: all cores; 1: one at a time)",
    )
    run.add_argument("--quiet", action="store_true", help="no progress bars")
    run.add_argument("--debug", action="store_true", help=DEBUG_HELP)

    render = sub.add_parser("render", help=_HELP["render"], description=_HELP["render"])
    render.add_argument(
        "experiment", nargs="?", type=Path, help="experiment YAML file (default: experiments/paper.yaml)"
    )
    render.add_argument("--variant", help="variant name (default: every variant)")
    render.add_argument(
        "--out",
        type=Path,
        help="an .mp4 file (with --variant), or a folder for one <variant>.mp4 each (default: results/<name>/)",
    )
    render.add_argument("--force", action="store_true", help="overwrite MP4 files that exist")
    render.add_argument("--quiet", action="store_true", help="no progress bars")
    render.add_argument("--debug", action="store_true", help=DEBUG_HELP)

    ws = sub.add_parser("workspace", help=_HELP["workspace"], description=_HELP["workspace"])
    ws.add_argument(
        "experiment",
        nargs="?",
        type=Path,
        help="experiment YAML file with a workspace: section (default: experiments/workspace.yaml)",
    )
    ws.add_argument("--out", type=Path, help="results folder (default: results/<name>-workspace/), replaced as a whole")
    ws.add_argument(
        "--force", action="store_true", help="replace a results folder holding more than this run writes (figures)"
    )
    ws.add_argument("--workers", type=int, help="processes for the optimisation (default: every usable CPU)")
    ws.add_argument("--no-figures", action="store_true", help="do not write figures")
    ws.add_argument("--quiet", action="store_true", help="no progress bars")
    ws.add_argument("--debug", action="store_true", help=DEBUG_HELP)
    sweep = sub.add_parser("sweep", help=_HELP["sweep"], description=_HELP["sweep"])
    sweep.add_argument("experiment", nargs="?", type=Path, help="sweep YAML file (an experiment with a sweep:)")
    sweep.add_argument("--out", type=Path, help="sweep folder (default: results/<name>/)")
    sweep.add_argument("--workers", type=_positive, help="local worker processes (default: all cores)")
    sweep.add_argument("--dask", metavar="ADDRESS|local", help="run on a Dask scheduler, or a new LocalCluster")
    sweep.add_argument("--resume", action="store_true", help="keep the designs an interrupted sweep finished")
    sweep.add_argument("--no-figures", action="store_true", help="do not write figures")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.add_argument("--debug", action="store_true", help=DEBUG_HELP)

    report = sub.add_parser("report", help=_HELP["report"], description=_HELP["report"])
    report.add_argument(
        "--results",
        type=Path,
        default=Path("results"),
        help="results root: <root>/<experiment name>/ of each report experiment (default: results/)",
    )
    report.add_argument(
        "--out", type=Path, default=Path("REPRODUCTION.md"), help="Markdown file to write (default: REPRODUCTION.md)"
    )
    report.add_argument("--quiet", action="store_true", help="no progress bars")
    report.add_argument("--debug", action="store_true", help=DEBUG_HELP)

    models = sub.add_parser("models", help=_HELP["models"], description=_HELP["models"])
    models.add_argument(
        "experiment",
        nargs="?",
        type=Path,
        help="experiment YAML file: write its variants' models (home keyframe at its first pose) instead of the "
        "paper's four",
    )
    models.add_argument(
        "--out",
        type=Path,
        default=None,
        help="folder for the .xml files (default: models/, or models/<experiment name>/ for an experiment, here)",
    )
    models.add_argument("--debug", action="store_true", help=DEBUG_HELP)

    schema = sub.add_parser("schema", help=_HELP["schema"], description=_HELP["schema"])
    schema.add_argument("kind", nargs="?", default="experiment", choices=KINDS, help="kind of file")
    schema.add_argument("--debug", action="store_true", help=DEBUG_HELP)
    return p


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def _cmd_run(args: argparse.Namespace) -> int:
    # The pool's fork server imports prrr.app.run (the module of its tasks: matplotlib, MuJoCo, seconds) while
    # this process imports it too, not after.
    prestart(args.workers, ["prrr.app.run"])
    try:
        from prrr.app.run import run_command

        run_command(
            args.experiment,
            args.out,
            force=args.force,
            quiet=args.quiet,
            mujoco=not args.no_mujoco,
            video=args.video,
            figures=not args.no_figures,
            workers=args.workers,
        )
    except BaseException:
        stop_fork_server()  # it may still be importing: a failed run ends at once
        raise
    return EXIT_OK


def _cmd_render(args: argparse.Namespace) -> int:
    from prrr.app.render import render_command

    render_command(args.experiment, args.variant, args.out, quiet=args.quiet, force=args.force)
    return EXIT_OK


def _cmd_workspace(args: argparse.Namespace) -> int:
    from prrr.app.workspace import workspace_command

    if args.workers is not None and args.workers < 1:
        raise PrrrError(f"argument --workers: expected an integer >= 1, got {args.workers}")
    workspace_command(
        args.experiment, args.out, force=args.force, quiet=args.quiet, figures=not args.no_figures, workers=args.workers
    )
    return EXIT_OK


def _cmd_sweep(args: argparse.Namespace) -> int:
    from prrr.app.sweep import sweep_command

    sweep_command(
        args.experiment,
        args.out,
        resume=args.resume,
        quiet=args.quiet,
        figures=not args.no_figures,
        workers=args.workers,
        dask=args.dask,
    )
    return EXIT_OK


def _cmd_report(args: argparse.Namespace) -> int:
    from prrr.app.report import report_command

    report_command(args.results, args.out, quiet=args.quiet)
    return EXIT_OK


def _cmd_models(args: argparse.Namespace) -> int:
    from prrr.app.models import models_command

    models_command(args.experiment, args.out)
    return EXIT_OK


def _cmd_schema(args: argparse.Namespace) -> int:
    from prrr.app.schema import schema_command

    schema_command(args.kind)
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``prrr`` console script; returns the exit status (see the module docstring)."""
    with stopping():
        try:
            return _main(sys.argv[1:] if argv is None else list(argv))
        except KeyboardInterrupt as exc:  # before a command ran, or while it said how it ended
            return _interrupted(Interrupted(exc))


def _main(argv: list[str]) -> int:
    debug = "--debug" in argv
    try:
        args = _parser().parse_args(argv)
    except _UsageError as exc:
        print(one_line(f"prrr: error: {exc}"), file=sys.stderr)
        return EXIT_USER
    commands = {
        "run": _cmd_run,
        "render": _cmd_render,
        "workspace": _cmd_workspace,
        "sweep": _cmd_sweep,
        "report": _cmd_report,
        "models": _cmd_models,
        "schema": _cmd_schema,
    }
    try:
        return commands[args.command](args)
    except PrrrError as exc:
        if debug:
            raise
        print(one_line(f"prrr: error: {exc}"), file=sys.stderr)
        return EXIT_USER
    except OSError as exc:  # a file the user named cannot be read or written: permissions, full disk...
        if debug:
            raise
        where = f"{exc.filename}: " if exc.filename else ""
        print(one_line(f"prrr: error: {where}{exc.strerror or exc}"), file=sys.stderr)
        return EXIT_USER
    except Interrupted as exc:
        return _interrupted(exc)
    except KeyboardInterrupt as exc:  # a signal (prrr.app.signals.Stop), or Python's own Ctrl-C
        return _interrupted(Interrupted(exc, _KEPT.get(args.command, "")))
    except Exception as exc:  # noqa: BLE001 - the one place that turns surprises into a hint
        if debug:
            raise
        print(
            one_line(f"prrr: internal error: {type(exc).__name__}: {exc} (rerun with --debug for the traceback)"),
            file=sys.stderr,
        )
        return EXIT_INTERNAL


def _interrupted(exc: Interrupted) -> int:
    """Say what an interrupted command kept; end the fork server, which may still be starting."""
    stop_fork_server()
    print(exc, file=sys.stderr)
    return exc.status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
