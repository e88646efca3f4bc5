"""Build script of the texture_features ament_python package; what it builds is in setup.cfg."""

from setuptools import setup

setup()
