"""Where a result came from: the commit, whether the checkout was dirty, the command, versions.

Every summary the evaluation writes (``we_eval``'s ``summary.json``, ``we_sweep``'s
``sweep.json``) carries :func:`provenance` under ``"provenance"``::

    {"commit": "<40 hex>" or null, "dirty": bool or null, "command": [argv...],
     "python": "3.11.x", "versions": {"numpy": ..., "scipy": ..., "pybullet": ...},
     "started_utc": "YYYY-MM-DDTHH:MM:SSZ"}

``commit`` and ``dirty`` are ``null`` outside a git checkout (an installed package); ``dirty``
is true when ``git status --porcelain`` lists any change (another file's change too: a result
from a dirty checkout cannot be reproduced from its commit alone).
"""

from __future__ import annotations

import platform
import subprocess
import sys
import time
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path

__all__ = ["VERSIONED_PACKAGES", "provenance"]

#: The distributions whose versions decide the numbers.
VERSIONED_PACKAGES: tuple[str, ...] = ("numpy", "scipy", "pybullet")


def _git(args: Sequence[str], cwd: Path) -> str | None:
    try:
        done = subprocess.run(
            ["git", *args], cwd=cwd, capture_output=True, text=True, timeout=30, check=False
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout if done.returncode == 0 else None


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def provenance(argv: Sequence[str] | None = None, *, cwd: str | Path | None = None) -> dict:
    """The provenance of a run started now with ``argv`` (default ``sys.argv``) in the git
    checkout holding ``cwd`` (default: this module's directory)."""
    where = Path(cwd) if cwd is not None else Path(__file__).resolve().parent
    commit = _git(["rev-parse", "HEAD"], where)
    status = _git(["status", "--porcelain", "--untracked-files=no"], where)
    return {
        "commit": None if commit is None else commit.strip(),
        "dirty": None if status is None else bool(status.strip()),
        "command": list(sys.argv if argv is None else argv),
        "python": platform.python_version(),
        "versions": {name: _version(name) for name in VERSIONED_PACKAGES},
        "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
