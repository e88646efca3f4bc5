"""The object library: shipped content, role helpers and schema validation errors."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml
from biotac_driver_sim.errors import ObjectLibraryError, UnknownObjectError
from biotac_driver_sim.objects import (
    default_library_path,
    library_from_mapping,
    load_library,
    new_objects,
    parse_library,
    prior_objects,
)

PRIORS = (
    "red ball", "yellow ball", "rough ball", "orange", "apple", "colorful ball",
    "spongy ball", "pine-apple ball", "string ball", "mirror ball",
)
NEW = (
    "soft sponge", "memory sponge", "toothbrush", "floor brush", "rough star", "soap",
    "spray", "coffee capsule", "paper box", "cream tube", "baby feeder", "metal ruler",
)


def _lib(*objects: dict) -> dict:
    return {"schema_version": 1, "objects": list(objects)}


def test_shipped_library_has_the_papers_22_objects(library):
    assert set(library.names()) == set(PRIORS) | set(NEW)
    assert set(prior_objects()) == set(PRIORS)
    assert set(new_objects()) == set(NEW)
    assert default_library_path().name == "objects.yaml"
    assert default_library_path().is_file()


def test_shipped_objects_are_physical_descriptions(library):
    for obj in library.values():
        assert obj.thermal_effusivity > 0
        assert obj.friction.kinetic <= obj.friction.static
        radii = obj.geometry.principal_radii_mm()
        assert all(r > 0 for r in radii)
        if obj.geometry.shape == "sphere":
            assert radii[0] == radii[1] < math.inf


def test_unknown_object_is_a_value_error_naming_it(library):
    with pytest.raises(UnknownObjectError, match="unknown object 'banana'; known") as info:
        library["banana"]
    assert isinstance(info.value, ValueError)
    assert "banana" not in library
    assert "apple" in library
    assert library.get("banana") is None


def test_user_objects_load_from_yaml_and_merge(tmp_path, library, base_object):
    user = base_object | {"name": "my sandpaper"}
    path = tmp_path / "mine.yaml"
    path.write_text(yaml.safe_dump(_lib(user)), encoding="utf-8")
    mine = load_library(path)
    merged = library.merged(mine)
    assert merged["my sandpaper"].surface.components[0].period_mm == 0.25
    assert len(merged) == len(library) + 1
    with pytest.raises(ObjectLibraryError, match="defined twice"):
        merged.merged(mine)


@pytest.mark.parametrize(
    ("mutate", "field", "problem"),
    [
        (lambda o: o.update(colour="red"), "colour", "unknown field"),
        (lambda o: o["surface"].update(roughnes_um=1), "surface.roughnes_um", "unknown field"),
        (lambda o: o.pop("thermal_effusivity"), "thermal_effusivity", "missing required"),
        (lambda o: o["friction"].pop("kinetic"), "friction.kinetic", "missing required"),
        (lambda o: o.update(compliance_mm_per_n="soft"), "compliance_mm_per_n", "must be a number"),
        (lambda o: o["friction"].update(static=True), "friction.static", "must be a number"),
        (lambda o: o.update(thermal_effusivity=-5), "thermal_effusivity", "must be in"),
        (lambda o: o.update(creep_fraction=1.5), "creep_fraction", "must be in"),
        (lambda o: o["surface"].update(anisotropy=1.5), "surface.anisotropy", "must be in"),
        (
            lambda o: o["surface"]["components"][0].update(period_mm=0),
            "surface.components[0].period_mm",
            "must be in",
        ),
        (lambda o: o["friction"].update(kinetic=0.9), "friction.kinetic", "must not exceed"),
        (lambda o: o.update(role="old"), "role", "must be one of"),
        (lambda o: o["geometry"].update(shape="cube"), "geometry.shape", "must be one of"),
        (lambda o: o.update(geometry={"shape": "sphere"}), "geometry.radius_mm", "missing"),
        (lambda o: o["geometry"].update(radius_mm=30), "geometry.radius_mm", "unknown field"),
        (lambda o: o.update(surface=[1, 2]), "surface", "must be a mapping"),
        (lambda o: o.update(name=""), "name", "characters"),
    ],
)
def test_validation_errors_name_file_object_and_field(mutate, field, problem, base_object):
    obj = base_object
    mutate(obj)
    with pytest.raises(ObjectLibraryError) as info:
        library_from_mapping(_lib(obj), source="lib.yaml")
    message = str(info.value)
    assert message.startswith("lib.yaml: ")
    assert f"field {field!r}" in message
    assert problem in message
    if obj.get("name"):
        assert repr(obj["name"]) in message


def test_top_level_errors(base_object):
    with pytest.raises(ObjectLibraryError, match="unknown top-level"):
        library_from_mapping({"objects": [base_object], "extra": 1}, source="x")
    with pytest.raises(ObjectLibraryError, match="schema_version"):
        library_from_mapping({"schema_version": 2, "objects": [base_object]}, source="x")
    with pytest.raises(ObjectLibraryError, match="non-empty list"):
        library_from_mapping({"objects": []}, source="x")
    with pytest.raises(ObjectLibraryError, match="top level must be a mapping"):
        library_from_mapping([base_object], source="x")
    with pytest.raises(ObjectLibraryError, match="defined twice"):
        library_from_mapping(_lib(base_object, base_object), source="x")


def test_yaml_syntax_duplicate_keys_and_missing_file(tmp_path: Path):
    with pytest.raises(ObjectLibraryError, match="malformed YAML"):
        parse_library("objects: [\n", source="bad.yaml")
    with pytest.raises(ObjectLibraryError, match="duplicate key 'name'"):
        parse_library("objects:\n  - name: a\n    name: b\n", source="dup.yaml")
    with pytest.raises(ObjectLibraryError, match="cannot read"):
        load_library(tmp_path / "absent.yaml")
