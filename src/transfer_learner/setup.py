"""Build script of the transfer_learner ament_python package."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "transfer_learner"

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
    description="Tactile transfer learning: LS-SVM priors, Multi-KT, online PA.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "transfer_learner_node = transfer_learner.node:main",
            "bag_replay = transfer_learner.replay:main",
            "bag_recorder = transfer_learner.recorder:main",
            "bag_reindex = transfer_learner.bag_repair:main",
        ],
    },
)
