"""The two colcon test queues of `make test` (tests/standalone/we_standalone.py `test`): every
package is tested, in exactly one queue, and the second queue names packages that exist.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
PACKAGES = sorted(p.parent.name for p in (REPO_ROOT / "ros2_ws" / "src").glob("*/package.xml"))

_spec = importlib.util.spec_from_file_location(
    "_we_standalone_queues", REPO_ROOT / "tests" / "standalone" / "we_standalone.py"
)
standalone = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(standalone)


def _workspace(root: Path, names: list[str]) -> Path:
    for name in names:
        (root / "src" / name).mkdir(parents=True)
        (root / "src" / name / "package.xml").write_text("<package/>\n", encoding="utf-8")
    return root


def _selected(queue: list[str]) -> list[str]:
    assert queue[0] == "--packages-select"
    return queue[1:]


def test_the_second_queue_names_only_packages_of_the_workspace():
    assert set(standalone.SECOND_QUEUE) <= set(PACKAGES), standalone.SECOND_QUEUE


def test_every_package_is_in_exactly_one_of_two_queues(tmp_path):
    first, second = standalone.queues(_workspace(tmp_path, PACKAGES))
    assert sorted(_selected(first) + _selected(second)) == PACKAGES
    assert _selected(second) == list(standalone.SECOND_QUEUE)


def test_a_new_package_goes_to_the_first_queue(tmp_path):
    first, second = standalone.queues(_workspace(tmp_path, [*PACKAGES, "a_new_package"]))
    assert "a_new_package" in _selected(first)
    assert "a_new_package" not in _selected(second)


def test_a_workspace_without_the_second_queues_packages_has_one_queue(tmp_path):
    (queue,) = standalone.queues(_workspace(tmp_path, ["we_common", "robot_policy"]))
    assert _selected(queue) == ["robot_policy", "we_common"]
