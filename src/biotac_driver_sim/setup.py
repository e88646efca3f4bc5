"""Build script of the biotac_driver_sim ament_python package; what it builds is in setup.cfg."""

from setuptools import setup

setup()
