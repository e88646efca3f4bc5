"""The object library: physical descriptions of the objects the hand can explore.

Objects are described only by physics (surface spatial spectrum, friction, compliance,
thermal effusivity, geometry), never by signal templates, so a recogniser trained on the
simulator has to learn what a real one would. The library is YAML, validated by a
hand-written schema check whose errors name the file, the object and the field; users
add objects by writing more YAML (see ``docs/simulator.md``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, Literal

import yaml

from biotac_driver_sim.errors import ObjectLibraryError, UnknownObjectError

SCHEMA_VERSION: Final[int] = 1
ROLES: Final[tuple[str, ...]] = ("prior", "new")
SHAPES: Final[tuple[str, ...]] = ("sphere", "cylinder", "flat", "edged")
MAX_COMPONENTS: Final[int] = 8
MAX_NAME_LENGTH: Final[int] = 64
LIBRARY_FILENAME: Final[str] = "objects.yaml"
MATERIALS_FILENAME: Final[str] = "materials_20.yaml"
"""The real dataset's 20 flat materials (``protocol: flat_slide``)."""
PROTOCOLS: Final[tuple[str, ...]] = ("in_hand", "flat_slide")
"""Exploration protocols a library can ask for: ``in_hand`` (the paper's grasp, two fingers
slide while three hold; the default) or ``flat_slide`` (one fingertip pressed lightly on a
flat sample and slid across it, as in the real dataset)."""

Shape = Literal["sphere", "cylinder", "flat", "edged"]
Role = Literal["prior", "new"]
Protocol = Literal["in_hand", "flat_slide"]


@dataclass(frozen=True)
class TextureComponent:
    """One dominant spatial period of a surface: a grating of this period and amplitude."""

    period_mm: float
    amplitude_um: float


@dataclass(frozen=True)
class Surface:
    """Surface height statistics: dominant periods plus a broadband (fractal) part.

    The broadband part has the power spectral density
    ``S(k) ∝ (1 + (2π·k·L)²)^(-slope/2)`` (L the correlation length) scaled to an RMS height
    of ``roughness_um``. ``anisotropy`` (0 isotropic, 1 ideal grating) says how much the
    dominant periods depend on the sliding direction; ``patchiness`` (0 uniform) how much
    the texture amplitude varies from one region of the object to another.
    """

    components: tuple[TextureComponent, ...]
    roughness_um: float
    spectral_slope: float
    correlation_length_mm: float
    anisotropy: float
    patchiness: float


@dataclass(frozen=True)
class Friction:
    """Coulomb friction of BioTac skin on the surface, and its propensity to stick-slip."""

    static: float
    kinetic: float
    stick_slip: float


@dataclass(frozen=True)
class Geometry:
    """Macroscopic shape at the contact and the grasp aperture it imposes on the hand."""

    shape: Shape
    radius_mm: float | None
    edge_radius_mm: float | None
    grasp_width_mm: float

    def principal_radii_mm(self) -> tuple[float, float]:
        """Radii of curvature (across, along) of the object surface; ``inf`` when flat."""
        if self.shape == "sphere":
            assert self.radius_mm is not None
            return (self.radius_mm, self.radius_mm)
        if self.shape == "cylinder":
            assert self.radius_mm is not None
            return (self.radius_mm, math.inf)
        if self.shape == "edged":
            assert self.edge_radius_mm is not None
            return (self.edge_radius_mm, math.inf)
        return (math.inf, math.inf)


@dataclass(frozen=True)
class ObjectSpec:
    """One explorable object: its name, role (prior or new task) and physics."""

    name: str
    role: Role
    description: str
    geometry: Geometry
    surface: Surface
    friction: Friction
    compliance_mm_per_n: float
    thermal_effusivity: float
    creep_fraction: float = 0.0
    """How far the material's compliance grows under a held load within a few seconds
    (viscoelastic creep, over its instantaneous value); used by the flat slide's held
    press, 0 for a library that does not give it."""


class ObjectLibrary(Mapping[str, ObjectSpec]):
    """An ordered, immutable collection of objects keyed by name.

    ``protocol`` is how the hand explores this library's objects (one of PROTOCOLS).
    """

    def __init__(
        self, objects: Sequence[ObjectSpec], source: str = "<memory>",
        protocol: Protocol = "in_hand",
    ) -> None:
        if protocol not in PROTOCOLS:
            raise ObjectLibraryError(
                f"{source}: protocol {protocol!r} unknown; choose one of {', '.join(PROTOCOLS)}"
            )
        by_name: dict[str, ObjectSpec] = {}
        for obj in objects:
            if obj.name in by_name:
                raise ObjectLibraryError(f"{source}: object {obj.name!r} is defined twice")
            by_name[obj.name] = obj
        self._objects = by_name
        self.source = source
        self.protocol: Protocol = protocol

    def __getitem__(self, name: str) -> ObjectSpec:
        try:
            return self._objects[name]
        except KeyError:
            raise UnknownObjectError(
                f"unknown object {name!r}; known objects: {', '.join(self._objects)}"
            ) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._objects)

    def __len__(self) -> int:
        return len(self._objects)

    def names(self) -> tuple[str, ...]:
        """All object names in file order."""
        return tuple(self._objects)

    def with_role(self, role: Role) -> tuple[str, ...]:
        """Names of the objects of one role, in file order."""
        return tuple(n for n, o in self._objects.items() if o.role == role)

    def merged(self, other: ObjectLibrary) -> ObjectLibrary:
        """A library with this one's objects followed by the other's (names must not clash,
        protocols must agree)."""
        if other.protocol != self.protocol:
            raise ObjectLibraryError(
                f"cannot merge {other.source} (protocol {other.protocol}) into {self.source} "
                f"(protocol {self.protocol}): one library is explored one way; "
                "set the same 'protocol' in both files"
            )
        return ObjectLibrary(
            [*self._objects.values(), *other._objects.values()],
            source=f"{self.source}+{other.source}",
            protocol=self.protocol,
        )


def default_library_path(filename: str = LIBRARY_FILENAME) -> Path:
    """Path of a shipped library file (``objects.yaml`` unless ``filename`` names another).

    Candidates, first match wins: ``<source package>/config/objects.yaml`` (a checkout,
    next to this module's directory), ``<module dir>/objects.yaml`` (installed as package
    data), ``<install prefix>/share/biotac_driver_sim/config/objects.yaml`` derived from
    this module's site-packages location (a colcon install), and the same share path under
    every ``AMENT_PREFIX_PATH`` entry. No ROS import is needed for any of them.
    """
    here = Path(__file__).resolve().parent
    share = Path("share") / "biotac_driver_sim" / "config" / filename
    candidates = [here.parent / "config" / filename, here / filename]
    if len(here.parents) > 3:
        candidates.append(here.parents[3] / share)
    candidates += [
        Path(prefix) / share
        for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)
        if prefix
    ]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise ObjectLibraryError(
        f"cannot find the shipped {filename}; looked in: "
        + ", ".join(str(c) for c in candidates)
    )


def load_library(path: str | Path | None = None) -> ObjectLibrary:
    """Load and validate a library file (the shipped one when ``path`` is None)."""
    file = Path(path) if path is not None else default_library_path()
    try:
        text = file.read_text(encoding="utf-8")
    except OSError as exc:
        raise ObjectLibraryError(f"{file}: cannot read object library: {exc}") from exc
    return parse_library(text, source=str(file))


def parse_library(text: str, source: str = "<string>") -> ObjectLibrary:
    """Parse and validate library YAML text; ``source`` names it in error messages."""
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)
    except yaml.YAMLError as exc:
        raise ObjectLibraryError(f"{source}: malformed YAML: {exc}") from exc
    return library_from_mapping(data, source=source)


def library_from_mapping(data: Any, source: str = "<mapping>") -> ObjectLibrary:
    """Validate already-parsed library data (a mapping with an ``objects`` list)."""
    if not isinstance(data, dict):
        raise ObjectLibraryError(f"{source}: top level must be a mapping with an 'objects' list")
    unknown = set(data) - {"schema_version", "protocol", "objects"}
    if unknown:
        raise ObjectLibraryError(
            f"{source}: unknown top-level field(s) {sorted(map(str, unknown))}; "
            "allowed: schema_version, protocol, objects"
        )
    protocol = data.get("protocol", "in_hand")
    if not isinstance(protocol, str) or protocol not in PROTOCOLS:
        raise ObjectLibraryError(
            f"{source}: field 'protocol': must be one of {', '.join(PROTOCOLS)}, "
            f"got {protocol!r}"
        )
    version = data.get("schema_version", SCHEMA_VERSION)
    if version != SCHEMA_VERSION or isinstance(version, bool):
        raise ObjectLibraryError(
            f"{source}: schema_version {version!r} not supported (expected {SCHEMA_VERSION})"
        )
    objects = data.get("objects")
    if not isinstance(objects, list) or not objects:
        raise ObjectLibraryError(f"{source}: 'objects' must be a non-empty list")
    specs = [_parse_object(entry, index, source) for index, entry in enumerate(objects)]
    return ObjectLibrary(
        specs, source=source, protocol="flat_slide" if protocol == "flat_slide" else "in_hand"
    )


_shipped: ObjectLibrary | None = None
_materials: ObjectLibrary | None = None


def shipped_library() -> ObjectLibrary:
    """The shipped library, loaded once and cached (it is immutable)."""
    global _shipped
    if _shipped is None:
        _shipped = load_library()
    return _shipped


def materials_library() -> ObjectLibrary:
    """The real dataset's 20 flat materials (``protocol: flat_slide``), loaded once."""
    global _materials
    if _materials is None:
        _materials = load_library(default_library_path(MATERIALS_FILENAME))
    return _materials


def prior_objects(library: ObjectLibrary | None = None) -> tuple[str, ...]:
    """Names of the prior-task objects (the paper's 10 spheres in the shipped library)."""
    return (library or shipped_library()).with_role("prior")


def new_objects(library: ObjectLibrary | None = None) -> tuple[str, ...]:
    """Names of the new-task objects (the paper's 12 in the shipped library)."""
    return (library or shipped_library()).with_role("new")


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate mapping keys instead of keeping the last one."""


def _construct_unique_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    mapping: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if key in mapping:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark
            )
        mapping[key] = loader.construct_object(value_node, deep=True)
    return mapping


_UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
    _construct_unique_mapping,
)


class _Where:
    """Formats error messages naming the file, the object and the field."""

    def __init__(self, source: str, obj: str) -> None:
        self.source = source
        self.obj = obj

    def error(self, field: str, problem: str) -> ObjectLibraryError:
        return ObjectLibraryError(f"{self.source}: object {self.obj}: field {field!r}: {problem}")


def _check_fields(
    where: _Where, prefix: str, data: Any, required: set[str], optional: set[str]
) -> dict[str, Any]:
    if not isinstance(data, dict):
        raise where.error(prefix or "<object>", f"must be a mapping, got {type(data).__name__}")
    name = f"{prefix}." if prefix else ""
    for key in data:
        if key not in required | optional:
            allowed = ", ".join(sorted(required | optional))
            raise where.error(f"{name}{key}", f"unknown field (allowed here: {allowed})")
    for key in sorted(required):
        if key not in data:
            raise where.error(f"{name}{key}", "missing required field")
    return data


def _number(where: _Where, field: str, value: Any, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise where.error(field, f"must be a number, got {type(value).__name__} {value!r}")
    number = float(value)
    if not math.isfinite(number) or not low <= number <= high:
        raise where.error(field, f"must be in [{low:g}, {high:g}], got {value!r}")
    return number


def _string(where: _Where, field: str, value: Any, choices: tuple[str, ...] | None = None) -> str:
    if not isinstance(value, str):
        raise where.error(field, f"must be a string, got {type(value).__name__} {value!r}")
    if choices is not None and value not in choices:
        raise where.error(field, f"must be one of {', '.join(choices)}, got {value!r}")
    return value


def _parse_object(entry: Any, index: int, source: str) -> ObjectSpec:
    label = f"#{index + 1}"
    if isinstance(entry, dict) and isinstance(entry.get("name"), str):
        label = repr(entry["name"])
    where = _Where(source, label)
    data = _check_fields(
        where,
        "",
        entry,
        required={"name", "geometry", "surface", "friction", "compliance_mm_per_n",
                  "thermal_effusivity"},
        optional={"role", "description", "creep_fraction"},
    )
    name = _string(where, "name", data["name"]).strip()
    if not name or len(name) > MAX_NAME_LENGTH:
        raise where.error("name", f"must be 1..{MAX_NAME_LENGTH} characters, got {name!r}")
    role = _string(where, "role", data.get("role", "new"), ROLES)
    description = _string(where, "description", data.get("description", ""))
    return ObjectSpec(
        name=name,
        role="prior" if role == "prior" else "new",
        description=description,
        geometry=_parse_geometry(where, data["geometry"]),
        surface=_parse_surface(where, data["surface"]),
        friction=_parse_friction(where, data["friction"]),
        compliance_mm_per_n=_number(
            where, "compliance_mm_per_n", data["compliance_mm_per_n"], 0.0, 20.0
        ),
        thermal_effusivity=_number(
            where, "thermal_effusivity", data["thermal_effusivity"], 1.0, 40000.0
        ),
        creep_fraction=_number(where, "creep_fraction", data.get("creep_fraction", 0.0),
                               0.0, 1.0),
    )


def _parse_geometry(where: _Where, raw: Any) -> Geometry:
    shape_value = raw.get("shape") if isinstance(raw, dict) else None
    needs: dict[str, set[str]] = {
        "sphere": {"radius_mm"},
        "cylinder": {"radius_mm"},
        "flat": {"grasp_width_mm"},
        "edged": {"edge_radius_mm", "grasp_width_mm"},
    }
    if isinstance(raw, dict) and "shape" not in raw:
        raise where.error("geometry.shape", "missing required field")
    if isinstance(raw, dict):
        shape = _string(where, "geometry.shape", shape_value, SHAPES)
        required = {"shape"} | needs[shape]
        optional = {"grasp_width_mm"} - required
    else:
        shape, required, optional = "flat", set(), set()
    data = _check_fields(where, "geometry", raw, required, optional)
    radius = edge = None
    if "radius_mm" in data:
        radius = _number(where, "geometry.radius_mm", data["radius_mm"], 5.0, 500.0)
    if "edge_radius_mm" in data:
        edge = _number(where, "geometry.edge_radius_mm", data["edge_radius_mm"], 0.1, 20.0)
    if "grasp_width_mm" in data:
        width = _number(where, "geometry.grasp_width_mm", data["grasp_width_mm"], 10.0, 200.0)
    else:
        assert radius is not None
        width = min(2.0 * radius, 200.0)
    return Geometry(
        shape=shape,  # type: ignore[arg-type]  # checked against SHAPES above
        radius_mm=radius,
        edge_radius_mm=edge,
        grasp_width_mm=width,
    )


def _parse_surface(where: _Where, raw: Any) -> Surface:
    data = _check_fields(
        where,
        "surface",
        raw,
        required={"roughness_um", "spectral_slope"},
        optional={"components", "correlation_length_mm", "anisotropy", "patchiness"},
    )
    items = data.get("components", [])
    if not isinstance(items, list) or len(items) > MAX_COMPONENTS:
        raise where.error(
            "surface.components", f"must be a list of at most {MAX_COMPONENTS} mappings"
        )
    components = []
    for i, item in enumerate(items):
        field = f"surface.components[{i}]"
        comp = _check_fields(where, field, item, {"period_mm", "amplitude_um"}, set())
        components.append(
            TextureComponent(
                period_mm=_number(where, f"{field}.period_mm", comp["period_mm"], 0.05, 50.0),
                amplitude_um=_number(
                    where, f"{field}.amplitude_um", comp["amplitude_um"], 0.0, 2000.0
                ),
            )
        )
    return Surface(
        components=tuple(components),
        roughness_um=_number(where, "surface.roughness_um", data["roughness_um"], 0.0, 500.0),
        spectral_slope=_number(where, "surface.spectral_slope", data["spectral_slope"], 0.0, 6.0),
        correlation_length_mm=_number(
            where, "surface.correlation_length_mm", data.get("correlation_length_mm", 1.0),
            0.01, 20.0,
        ),
        anisotropy=_number(where, "surface.anisotropy", data.get("anisotropy", 0.0), 0.0, 1.0),
        patchiness=_number(where, "surface.patchiness", data.get("patchiness", 0.0), 0.0, 1.0),
    )


def _parse_friction(where: _Where, raw: Any) -> Friction:
    data = _check_fields(where, "friction", raw, {"static", "kinetic", "stick_slip"}, set())
    static = _number(where, "friction.static", data["static"], 0.05, 3.0)
    kinetic = _number(where, "friction.kinetic", data["kinetic"], 0.05, 3.0)
    if kinetic > static:
        raise where.error(
            "friction.kinetic", f"must not exceed friction.static ({kinetic:g} > {static:g})"
        )
    return Friction(
        static=static,
        kinetic=kinetic,
        stick_slip=_number(where, "friction.stick_slip", data["stick_slip"], 0.0, 1.0),
    )
