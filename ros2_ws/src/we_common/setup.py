"""ament_python build of the we_common package."""

from setuptools import find_packages, setup

PACKAGE = "we_common"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="WE-Filter maintainers",
    maintainer_email="we-filter@example.org",
    description=(
        "Shared base of the WE-Filter packages: DDS isolation on one machine and the "
        "pytest fixtures of the node tests (no node, no project dependency)."
    ),
    license="Apache-2.0",
    tests_require=["pytest"],
)
