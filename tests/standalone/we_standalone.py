"""The standalone workspace of `make test`: ros2_ws/src copied outside the repository.

colcon builds and tests every package there, with nothing of the repository around it, so that a
test reading a file outside its package, or a dependency missing from a package.xml, fails.

    python tests/standalone/we_standalone.py path      # the workspace directory
    python tests/standalone/we_standalone.py prepare   # remove it, copy ros2_ws/src to <it>/src
    python tests/standalone/we_standalone.py test COLCON [ARG ...]   # colcon test, two queues

`test` runs `COLCON test ARG ...` in the workspace as two colcon processes at once, each testing one
package at a time: :data:`SECOND_QUEUE` in one, every other package in the other. That is two
package suites at a time, as colcon's two parallel workers on a 2-core machine, but colcon's own
scheduler starts a package's tests only after its dependencies' tests have ended: one core waited
idle behind we_common, and we_evaluation, the longest suite, came last (211 s of colcon test on a
quiet 2-core machine; 153 s in each queue). Each queue logs to log/test_<n>; the results are in
build/<package>/ as before (`colcon test-result` reads them). The status is the first non-zero
status of the two (colcon test's own: test failures are `colcon test-result`'s).

The directory is `we_ws_<hash of the repository's path>` in the system's temporary directory, so
two clones do not share one. The copy leaves out build artifacts (__pycache__, *.egg-info, ...).

Under `colcon test` this module is also a pytest plugin (`PYTEST_PLUGINS=we_standalone`, with this
folder on PYTHONPATH). colcon puts the workspace's install/ on PYTHONPATH, but only for the
package's declared dependencies; the .venv also finds every package of the repository's
ros2_ws/src through its editable installs (setuptools' `__editable___*_finder` meta-path
finders), which would silently supply an undeclared dependency from the repository. Before the
package's conftest is loaded, the plugin removes those finders, so a test imports the copy or
nothing; at the end it writes where every top-level module came from beside the JUnit report
(build/<package>/import_origins.json), which tests/test_colcon_workspace.py checks.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
import tempfile
from fnmatch import fnmatch
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
# Left out of the copy: caches and egg-info anywhere, build trees at a package's top level.
ARTIFACTS = ("__pycache__", "*.egg-info", ".pytest_cache", ".hypothesis")
BUILD_TREES = ("build", "install", "log")
ORIGINS_FILE = "import_origins.json"
_EDITABLE_FINDER_PREFIX = "__editable___"
# The packages of the second colcon test queue: about half of the package-test time (the
# build/<package>/pytest.xml times of a quiet fresh-clone run: sim_operator 10 s, we_filter 56 s,
# we_bags 28 s, we_bringup 59 s; the first queue: we_common 33 s, hand_tracker 10 s, robot_policy
# 4 s, sim_robot 12 s, we_evaluation 94 s). A new package goes to the first queue.
SECOND_QUEUE = ("sim_operator", "we_filter", "we_bags", "we_bringup")
_blocked: list[str] = []


def workspace_dir(repo_root: Path = REPO_ROOT) -> Path:
    """The standalone workspace of the repository at ``repo_root`` (src/, build/, install/)."""
    digest = hashlib.sha256(str(repo_root.resolve()).encode()).hexdigest()[:12]
    return Path(tempfile.gettempdir()) / f"we_ws_{digest}"


def is_artifact(relative: Path) -> bool:
    """Whether ``relative`` (a path below ros2_ws/src) is left out of the copy."""
    parts = relative.parts
    if any(fnmatch(part, pattern) for part in parts for pattern in ARTIFACTS):
        return True
    return len(parts) > 1 and parts[1] in BUILD_TREES


def prepare(repo_root: Path = REPO_ROOT) -> Path:
    """A fresh workspace: the old one removed, ros2_ws/src copied to its src/ (no artifacts)."""
    workspace = workspace_dir(repo_root)
    source = repo_root / "ros2_ws" / "src"
    shutil.rmtree(workspace, ignore_errors=True)

    def ignore(folder: str, names: list[str]) -> list[str]:
        below = Path(folder).relative_to(source)
        return [name for name in names if is_artifact(below / name)]

    shutil.copytree(source, workspace / "src", ignore=ignore)
    return workspace


def pytest_load_initial_conftests(early_config) -> None:
    """Before any conftest: drop the editable installs' finders (pytest loads conftests last)."""
    kept = []
    for finder in sys.meta_path:
        module = getattr(finder, "__module__", "") or ""
        if module.startswith(_EDITABLE_FINDER_PREFIX):
            _blocked.append(module)
        else:
            kept.append(finder)
    sys.meta_path[:] = kept


def pytest_sessionfinish(session, exitstatus) -> None:
    """Beside the JUnit report: the file each top-level module was imported from."""
    report = getattr(session.config.option, "xmlpath", None)
    if not report:
        return
    modules = {
        name: getattr(module, "__file__", None)
        for name, module in sorted(sys.modules.items())
        if "." not in name
    }
    origins = {"blocked_finders": _blocked, "sys_path": sys.path, "modules": modules}
    path = Path(report).resolve().parent / ORIGINS_FILE
    path.write_text(json.dumps(origins, indent=1, sort_keys=True) + "\n", encoding="utf-8")


def queues(workspace: Path) -> list[list[str]]:
    """The package selections of the two colcon test queues (module docstring)."""
    present = sorted(p.parent.name for p in (workspace / "src").glob("*/package.xml"))
    second = [name for name in SECOND_QUEUE if name in present]
    first = [name for name in present if name not in second]
    return [["--packages-select", *names] for names in (first, second) if names]


def run_tests(colcon: str, colcon_args: list[str], workspace: Path | None = None) -> int:
    """``colcon test`` of the workspace in two queues at once (module docstring); the status."""
    workspace = workspace or workspace_dir()
    one_at_a_time = ("--parallel-workers", "1")
    processes = [
        subprocess.Popen(
            [
                colcon,
                "--log-base",
                f"log/test_{n}",
                "test",
                *colcon_args,
                *one_at_a_time,
                *selection,
            ],
            cwd=workspace,
        )
        for n, selection in enumerate(queues(workspace), 1)
    ]
    try:
        statuses = [process.wait() for process in processes]
    except KeyboardInterrupt:  # Ctrl-C reached the colcon processes too (one process group)
        for process in processes:
            process.wait()
        return 130
    return next((status for status in statuses if status != 0), 0)


def main(argv: list[str]) -> int:
    commands = {"path": workspace_dir, "prepare": prepare}
    if argv[:1] == ["test"] and len(argv) >= 2:
        return run_tests(argv[1], argv[2:])
    if len(argv) != 1 or argv[0] not in commands:
        usage = f"{{{'|'.join(commands)}}} | test COLCON [ARG ...]"
        print(f"usage: {Path(__file__).name} {usage}", file=sys.stderr)
        return 2
    print(commands[argv[0]]())
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
