"""Test support: an in-memory double of the rclpy Jazzy subset the nodes use.

Installed into the development venv only. Its pytest plugin puts the double in place of rclpy (and
of the message packages) when, and only when, `import rclpy` fails. Product code never imports it.
"""

from setuptools import find_packages, setup

setup(
    name="rclpy_double",
    version="0.1.0",
    packages=find_packages(),
    entry_points={"pytest11": ["rclpy_double = rclpy_double.plugin"]},
)
