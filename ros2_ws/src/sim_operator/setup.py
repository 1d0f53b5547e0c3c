"""ament_python build of sim_operator: its executables (the rest is in setup.cfg)."""

from setuptools import setup

setup(
    entry_points={
        "console_scripts": [
            "sim_operator_node = sim_operator.sim_operator_node:main",
        ],
    },
)
