"""The plugin installs the double only when no module named rclpy imports."""

import os
import subprocess
import sys
import textwrap

import pytest


def _run_pytest(tmp_path, extra_path=None):
    test = tmp_path / "test_probe.py"
    test.write_text(
        textwrap.dedent(
            """
            import rclpy

            def test_probe():
                print("RCLPY_IS", rclpy.__name__, getattr(rclpy, "MARK", None))
            """
        )
    )
    env = dict(os.environ)
    if extra_path is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(extra_path), env.get("PYTHONPATH", "")])
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider", str(test)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def test_plugin_leaves_an_importable_rclpy_alone(tmp_path):
    fake = tmp_path / "fake"
    (fake / "rclpy").mkdir(parents=True)
    (fake / "rclpy" / "__init__.py").write_text("MARK = 'real'\n")
    out = _run_pytest(tmp_path, extra_path=fake)
    assert "RCLPY_IS rclpy real" in out


def test_plugin_installs_double_when_rclpy_is_missing(tmp_path):
    if not _double_active():
        pytest.skip("real rclpy is importable here: the double is not installed")
    out = _run_pytest(tmp_path)
    assert "RCLPY_IS rclpy_double.top_level None" in out


def _double_active() -> bool:
    import rclpy_double

    return rclpy_double.installed()
