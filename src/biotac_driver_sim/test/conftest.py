"""Shared fixtures: the shipped library and a small helper to build objects from dicts."""

from __future__ import annotations

import copy
from typing import Any

import pytest
from biotac_driver_sim.objects import (
    ObjectLibrary,
    ObjectSpec,
    library_from_mapping,
    shipped_library,
)

BASE_OBJECT: dict[str, Any] = {
    "name": "test grating",
    "role": "new",
    "geometry": {"shape": "flat", "grasp_width_mm": 60},
    "surface": {
        "components": [{"period_mm": 0.25, "amplitude_um": 20}],
        "roughness_um": 0.0,
        "spectral_slope": 2.0,
    },
    "friction": {"static": 0.5, "kinetic": 0.5, "stick_slip": 0.0},
    "compliance_mm_per_n": 0.05,
    "thermal_effusivity": 500,
}


def _make_object(**changes: Any) -> ObjectSpec:
    """An object from BASE_OBJECT with top-level or ``a__b`` nested fields replaced."""
    data = copy.deepcopy(BASE_OBJECT)
    for key, value in changes.items():
        target = data
        *path, last = key.split("__")
        for part in path:
            target = target[part]
        target[last] = value
    return library_from_mapping({"objects": [data]}, source="test")[data["name"]]


@pytest.fixture(scope="session")
def library() -> ObjectLibrary:
    return shipped_library()


@pytest.fixture
def base_object() -> dict[str, Any]:
    """A fresh copy of a valid object description (a flat single-period grating)."""
    return copy.deepcopy(BASE_OBJECT)


@pytest.fixture(scope="session")
def make_object() -> Any:
    """Factory: ``make_object(surface__roughness_um=3.0)`` builds a validated ObjectSpec."""
    return _make_object
