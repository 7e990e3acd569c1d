"""``prrr schema``: the JSON Schema of the experiment, workspace or sweep files, on stdout."""

from __future__ import annotations

import sys

from prrr.config.schema import KINDS, schema_text

__all__ = ["KINDS", "schema_command"]


def schema_command(kind: str) -> None:
    """Print the JSON Schema of ``kind`` (:data:`KINDS`), as shipped in ``prrr/schemas/<kind>.schema.json``."""
    sys.stdout.write(schema_text(kind))
