"""ament_python build of we_bags: its executables (the rest is in setup.cfg)."""

from setuptools import setup

setup(
    entry_points={
        "console_scripts": [
            "we_filter_replay = we_bags.replay:main",
        ],
    },
)
