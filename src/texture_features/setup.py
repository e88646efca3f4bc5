"""Build script of the texture_features ament_python package."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "texture_features"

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
    description="Tactile texture descriptors per exploration trial.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "texture_features_node = texture_features.node:main",
            "extract_descriptors = texture_features.cli:main",
        ],
    },
)
