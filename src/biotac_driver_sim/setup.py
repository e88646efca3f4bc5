"""Build script of the biotac_driver_sim ament_python package."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "biotac_driver_sim"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Tactile transfer maintainers",
    maintainer_email="maintainers@tactile-transfer.example.org",
    description="Simulated Shadow Hand with five BioTacs.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "biotac_sim_node = biotac_driver_sim.node:main",
        ],
    },
)
