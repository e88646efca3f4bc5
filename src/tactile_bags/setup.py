"""Build script of the tactile_bags ament_python package; what it builds is in setup.cfg."""

from setuptools import setup

setup()
