"""ament_python build of the we_bringup package."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "we_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        (f"share/{PACKAGE}/config", glob("config/*")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="WE-Filter maintainers",
    maintainer_email="we-filter@example.org",
    description=(
        "Bringup of the WE-Filter pipeline: its one description, the launch file, a runner "
        "for installs without ros2 launch, a rosbag2 recorder and player."
    ),
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "we_pipeline = we_bringup.runner:main",
            "we_record = we_bringup.recorder_node:main",
            "we_bag_play = we_bringup.bag_player_node:main",
            "we_relay = we_bringup.relay_node:main",
            "we_faults = we_bringup.fault_matrix:main",
        ],
    },
)
