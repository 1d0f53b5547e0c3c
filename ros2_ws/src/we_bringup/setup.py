"""ament_python build of we_bringup: its executables (the rest is in setup.cfg)."""

from setuptools import setup

setup(
    entry_points={
        "console_scripts": [
            "we_pipeline = we_bringup.runner:main",
            "we_record = we_bringup.recorder_node:main",
            "we_bag_play = we_bringup.bag_player_node:main",
        ],
    },
)
