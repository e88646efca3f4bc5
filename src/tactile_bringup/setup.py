"""Build script of the tactile_bringup ament_python package."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "tactile_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Tactile transfer maintainers",
    maintainer_email="maintainers@tactile-transfer.example.org",
    description="Bring-up of the whole tactile graph and the end-to-end demo.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "bringup = tactile_bringup.bringup:main",
            "demo = tactile_bringup.demo:main",
        ],
    },
)
