"""What `colcon build` and `colcon test` of ros2_ws left behind is a complete, tested workspace.

`make test` runs `colcon build` and `colcon test` (the packages' own tests, once) before pytest
over tests/; these checks read their results instead of running them a second time. Run alone
without a build, they skip and say so. Every package of ros2_ws/src is checked (the arguments
`package_name` and `node_package`, from tests/conftest.py).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

WORKSPACE = Path(__file__).resolve().parents[1] / "ros2_ws"
INSTALL, BUILD = WORKSPACE / "install", WORKSPACE / "build"

# `make test` sets it: there, a missing build or test report is a failure, not a reason to skip.
REQUIRED = os.environ.get("WE_FILTER_REQUIRE_COLCON") == "1"


def _missing(reason: str) -> None:
    if REQUIRED:
        pytest.fail(f"{reason} (WE_FILTER_REQUIRE_COLCON=1)")
    pytest.skip(reason)


@pytest.fixture(autouse=True)
def _built_workspace() -> None:
    if not (INSTALL / "setup.sh").is_file():
        _missing(
            "no colcon install tree in ros2_ws/install: `make test` runs `colcon build` first "
            "(or: cd ros2_ws && colcon build)"
        )


def test_every_node_package_declares_its_node_executable(workspace, node_package):
    scripts = workspace.package(node_package).console_scripts
    assert f"{node_package}_node" in scripts, f"{node_package}/setup.py: no {node_package}_node"


def test_every_console_script_is_installed_as_an_executable_under_lib(workspace, package_name):
    scripts = workspace.package(package_name).console_scripts
    if not scripts:
        pytest.skip(f"{package_name}/setup.py declares no console script")
    for executable in scripts:
        path = INSTALL / package_name / "lib" / package_name / executable
        assert path.is_file(), f"`ros2 run {package_name} {executable}` would not find {path}"
        assert os.access(path, os.X_OK), f"{path} is not executable"


def test_launch_and_parameter_files_are_installed_as_in_the_sources(workspace, package_name):
    package = workspace.package(package_name)
    share = INSTALL / package_name / "share" / package_name
    for folder, sources in (("launch", package.launch_files), ("config", package.config_files)):
        installed = sorted(p.name for p in (share / folder).glob("*"))
        assert installed == sorted(
            p.name for p in sources
        ), f"{share / folder} differs from the sources: a stale build? run colcon build again"


def test_package_is_registered_in_the_ament_index_with_its_manifest(workspace, package_name):
    name = package_name
    index = INSTALL / name / "share" / "ament_index" / "resource_index" / "packages" / name
    assert index.is_file(), f"{name} is not in the ament index: ros2 run/launch cannot find it"
    installed = INSTALL / name / "share" / name / "package.xml"
    assert installed.read_bytes() == workspace.package(name).manifest.read_bytes()


def _junit_totals(path: Path) -> tuple[int, int]:
    """(tests run, failures + errors) of a pytest JUnit XML report."""
    root = ET.parse(path).getroot()
    suites = [root] if root.tag == "testsuite" else list(root.iter("testsuite"))
    tests = sum(int(s.get("tests", 0)) - int(s.get("skipped", 0)) for s in suites)
    bad = sum(int(s.get("failures", 0)) + int(s.get("errors", 0)) for s in suites)
    return tests, bad


def test_colcon_test_ran_the_package_tests_and_all_passed(workspace, package_name):
    name = package_name
    if not workspace.package(name).test_files:
        pytest.skip(f"{name} has no tests in test/ yet")
    report = BUILD / name / "pytest.xml"
    if not report.is_file():
        _missing(f"no {report}: `make test` runs `colcon test` before pytest")
    tests, bad = _junit_totals(report)
    assert tests > 0, f"colcon test ran no test of {name} ({report})"
    assert bad == 0, f"{bad} failing tests of {name}: see `colcon test-result --verbose`"
