"""What the documentation generates from the package at build time (MkDocs hooks, see mkdocs.yml).

- ``reference/commands.md``: each ``<!-- prrr:command NAME -->`` marker becomes the usage line and the table
  of arguments of ``prrr NAME``, read from the command line's own argparse parser (:func:`command_markdown`).
- ``reference/experiment-schema.md``: every key of the experiment, workspace and sweep files, from
  ``prrr.config.schema.reference_markdown()``, the one schema the loader's JSON Schemas come from.
- Docstrings' Sphinx roles (``:func:`prrr.x.y```, which the API reference shows as written), as code that
  links to the object where the site documents it (:func:`sphinx_roles`).
- ``images/geometry.png``: the conventions figure, drawn by :mod:`prrr.io.geometry_figure` from a
  ``Manipulator``, in place of the committed copy (which README.md shows; tests/test_docs.py keeps it current).
"""

from __future__ import annotations

import argparse
import re
import tempfile
from pathlib import Path
from typing import Any

SCHEMA_PAGE = "reference/experiment-schema.md"
FIGURE = "images/geometry.png"
_MARKER = re.compile(r"<!-- prrr:command (\w+) -->")
_ROLE = re.compile(r":(?:func|class|meth|mod|data|attr|exc|obj):<code>(~?)([\w.]+)</code>")


def _cell(text: str) -> str:
    """Text for a Markdown table cell (``<name>`` shown as written, not taken for HTML)."""
    return " ".join(text.split()).replace("|", r"\|").replace("<", "&lt;").replace(">", "&gt;")


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    from prrr.app.cli import _parser

    action = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def command_markdown(name: str) -> str:
    """The usage line and the table of arguments of ``prrr <name>``, from the argparse parser."""
    sub = _subparsers()[name]
    formatter = argparse.HelpFormatter(sub.prog, width=100)
    formatter.add_usage(sub.usage, sub._actions, sub._mutually_exclusive_groups)
    rows = []
    for action in sub._actions:
        if "-h" in action.option_strings:
            continue
        if action.option_strings:
            metavar = "" if action.nargs == 0 else f" {action.metavar or action.dest.upper()}"
            shown = ", ".join(f"`{o}{metavar}`" for o in action.option_strings)
        else:
            shown = f"`{action.metavar or action.dest.upper()}`"
        rows.append(f"| {shown} | {_cell(action.help or '')} |")
    usage = formatter.format_help().strip()
    return "\n".join(["```text", usage, "```", "", "| argument | what |", "|---|---|", *rows])


def render_commands(markdown: str) -> str:
    """``markdown`` with every ``<!-- prrr:command NAME -->`` marker replaced by :func:`command_markdown`."""
    return _MARKER.sub(lambda m: command_markdown(m.group(1)), markdown)


def on_config(config: Any) -> Any:
    """Add the generated experiment-file reference to the navigation."""
    for section in config["nav"]:
        if isinstance(section, dict) and "Reference" in section:
            section["Reference"].insert(1, {"Every key of the files": SCHEMA_PAGE})
    return config


def on_files(files: Any, config: Any) -> Any:
    """Add the generated pages and figure."""
    from mkdocs.structure.files import File

    from prrr.config.schema import reference_markdown

    files.append(File.generated(config, SCHEMA_PAGE, content=reference_markdown()))
    from prrr.io.geometry_figure import write_geometry_figure

    with tempfile.TemporaryDirectory() as tmp:
        png = write_geometry_figure(Path(tmp) / "geometry.png").read_bytes()
    committed = files.get_file_from_path(FIGURE)
    if committed is not None:
        files.remove(committed)
    files.append(File.generated(config, FIGURE, content=png))
    return files


def sphinx_roles(html: str) -> str:
    """``:func:<code>~prrr.a.b</code>`` (a docstring's role, rendered) as ``<code>b</code>``, an optional
    cross-reference to ``prrr.a.b`` (a link where the site documents it, plain code elsewhere)."""

    def code(match: re.Match[str]) -> str:
        short, target = match.group(1) == "~", match.group(2)
        shown = f"<code>{target.rsplit('.', 1)[-1] if short else target}</code>"
        return f'<autoref identifier="{target}" optional>{shown}</autoref>' if target.startswith("prrr.") else shown

    return _ROLE.sub(code, html)


def on_page_content(html: str, page: Any, config: Any, files: Any) -> str:
    """The docstrings' Sphinx roles as code and cross-references (autorefs resolves them afterwards)."""
    return sphinx_roles(html)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Fill the command reference's markers."""
    return render_commands(markdown) if page.file.src_uri == "reference/commands.md" else markdown
