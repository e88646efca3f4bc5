"""Build script of the transfer_learner ament_python package; what it builds is in setup.cfg."""

from setuptools import setup

setup()
