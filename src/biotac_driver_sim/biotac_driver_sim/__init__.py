"""Simulated Shadow Hand with five BioTacs: a pure numpy library the ROS node wraps.

The simulator is grounded in contact physics (texture spatial spectra, friction,
compliance, thermal effusivity, geometry), not in per-object signal templates, so that
recognition results obtained on it mean something.
"""
