"""ament_python build of we_filter: its executables (the rest is in setup.cfg)."""

from setuptools import setup

setup(
    entry_points={
        "console_scripts": [
            "we_filter_node = we_filter.we_filter_node:main",
        ],
    },
)
