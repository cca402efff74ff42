"""The paper's four object sets as generated meshes and URDFs, and loading them into PyBullet.

``python -m autotrans.sim.objects [--out DIR]`` writes every set into ``assets/objects/<set>/``:
``<name>.obj`` (what the cameras see; also the known mesh for grasp-quality metrics),
``<name>_collision.obj`` (one convex piece per ``o`` group: PyBullet turns each into a convex hull
of a compound shape, which keeps contacts cheap), ``<name>.urdf`` and one ``index.json`` per set
with the specs. Generation is deterministic: the same code writes the same bytes.

Sizes and masses are those of the real things (REFERENCE.md, "The paper"; common product sizes:
0.5 l PET bottle 6.5 x 21 cm and ~25 g, 330 ml can 6.6 x 12.2 cm and ~15 g, 8 oz paper cup 8.0 cm across the rim,
5.6 cm at the bottom and 9.3 cm high: the paper chose every object to fit the 85 mm gripper, which
a 12 oz cup's 9 cm rim would not).
Masses of thin-walled things are given outright and spread over the solid collision volume;
tools take their masses from steel, wood and rubber densities. Inertia comes from the collision
pieces (trimesh's mass properties), written in the body's principal frame with its origin at the
centre of mass, so PyBullet's base pose is the object frame.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p
import trimesh

from autotrans.errors import InputError
from autotrans.files import write_atomic
from autotrans.package_data import assets_dir
from autotrans.sim.frames import matrix_to_pose


@dataclass(frozen=True)
class Material:
    """A surface and bulk material.

    Attributes:
        friction: Bullet lateral friction coefficient. Bullet multiplies the two bodies' values, so this
            is the coefficient against a partner of 1.0 (the gripper's rubber pads, rough asphalt).
        rolling: Bullet rolling friction (m): rolling-resistance coefficient times a typical radius. Bullet
            combines it with the partner's lateral friction, so it acts on the ground too. This is the URDF's
            value; a scene sets rolling and spinning friction from ``config.object_friction`` when it loads
            an object (``autotrans.sim.scene.apply_friction``).
        density: bulk density (kg/m^3) for solid parts; unused where an object's mass is given outright.
        rgba: display colour.
        depth_dropout: probability that a D415 depth pixel on this surface has no valid depth (a hole).
            Stereo depth needs texture and returned light: black surfaces absorb the projector's IR and
            show no texture, transparent ones let the pattern through (Intel: D400 cameras see through
            acrylic to the first opaque surface, support article 000030012; "dark gray and black colors
            absorb light", the RealSense maintainers in librealsense#6757; transparent scenes measured on
            the D415 in Sensors 22(19) 7378, 2022). The values are ours, not measured: holes on most of a
            black bag or a clear bottle, none on matte, light surfaces.
    """

    friction: float
    rolling: float
    density: float
    rgba: tuple[float, float, float, float]
    depth_dropout: float = 0.0


# Dry friction against rubber from engineering tables (approximate). Rolling: a light hollow thing on
# asphalt has a rolling-resistance coefficient of about 0.03-0.05; times a 3-4 cm radius gives ~1.5 mm.
MATERIALS: dict[str, Material] = {
    # LDPE trash bag, sags: no rolling; black, glossy: depth holes over about half of it
    "plastic_film": Material(0.6, 0.005, 920.0, (0.04, 0.04, 0.05, 1.0), depth_dropout=0.5),
    # clear PET bottle: the pattern passes through, depth mostly missing
    "plastic": Material(0.4, 0.0015, 1380.0, (0.55, 0.75, 0.85, 1.0), depth_dropout=0.6),
    "aluminium": Material(0.45, 0.0015, 2700.0, (0.75, 0.1, 0.1, 1.0)),  # painted can
    "paper": Material(0.5, 0.0015, 800.0, (0.95, 0.93, 0.88, 1.0)),  # coated paper cup
    "steel": Material(0.45, 0.0, 7850.0, (0.45, 0.47, 0.5, 1.0)),
    # A 2-3 mm steel socket around the handle's end, averaged over the solid cylinder it is modelled as.
    "steel_tube": Material(0.45, 0.0, 2700.0, (0.45, 0.47, 0.5, 1.0)),
    "wood": Material(0.55, 0.0005, 600.0, (0.65, 0.45, 0.25, 1.0)),  # ash handle
    "rubber": Material(0.9, 0.001, 1100.0, (0.15, 0.35, 0.15, 1.0)),
    "fruit_skin": Material(0.45, 0.0015, 850.0, (0.45, 0.75, 0.2, 1.0)),  # waxy apple/orange skin
}


@dataclass(frozen=True)
class ObjectSpec:
    """One generated object, as listed in its set's ``index.json``.

    Attributes:
        name: file stem, unique within the set.
        set_name: the object set (bags, garbage, tools, fruits).
        kind: what it is (bag, bottle, can, cup, rake, ...).
        material: key of :data:`MATERIALS` whose friction the object uses (the part a gripper holds).
        mass: kg.
        extents: axis-aligned size of the mesh in the object frame (m).
        inertia: principal moments of inertia about the centre of mass (kg m^2).
        friction: Bullet lateral friction.
        rolling_friction: Bullet rolling friction (m).
        rest: how the object is dropped into a pile: "upright", "side" (lying down) or "any".
        folder: the folder holding the files.
    """

    name: str
    set_name: str
    kind: str
    material: str
    mass: float
    extents: tuple[float, float, float]
    inertia: tuple[float, float, float]
    friction: float
    rolling_friction: float
    rest: str
    folder: Path

    @property
    def urdf(self) -> Path:
        """The URDF file."""
        return self.folder / f"{self.name}.urdf"

    @property
    def mesh(self) -> Path:
        """The visual mesh (OBJ)."""
        return self.folder / f"{self.name}.obj"

    @property
    def collision_mesh(self) -> Path:
        """The collision pieces (OBJ, one convex group each)."""
        return self.folder / f"{self.name}_collision.obj"


# --------------------------------------------------------------------------------------------------
# Shape builders (each returns the visual mesh and the convex collision pieces, in metres)
# --------------------------------------------------------------------------------------------------

Part = tuple[trimesh.Trimesh, str]  # a convex piece and its material


def load_mesh(path: Path) -> trimesh.Trimesh:
    """One mesh file as a single Trimesh, exactly as written (no merging or repair)."""
    return typing.cast(trimesh.Trimesh, trimesh.load(path, force="mesh", process=False))


def _concatenate(meshes: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """One mesh of several (trimesh types this as any Geometry; of Trimesh parts it makes a Trimesh)."""
    return typing.cast(trimesh.Trimesh, trimesh.util.concatenate(meshes))


def _triple(values: typing.Iterable[float]) -> tuple[float, float, float]:
    x, y, z = values
    return (x, y, z)


def _cylinder(radius: float, height: float, sections: int = 20) -> trimesh.Trimesh:
    return trimesh.creation.cylinder(radius=radius, height=height, sections=sections)


def _box(extents: Sequence[float], centre: Sequence[float]) -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=extents)
    box.apply_translation(centre)
    return box


def _revolve(profile: Sequence[tuple[float, float]], sections: int = 24) -> trimesh.Trimesh:
    """A closed solid of revolution about z from (radius, z) points, bottom to top."""
    line = np.array([[0.0, profile[0][1]], *profile, [0.0, profile[-1][1]]])
    return trimesh.creation.revolve(line, sections=sections)


def _lumpy_ellipsoid(
    rng: np.random.Generator, radii: Sequence[float], lumpiness: float, subdivisions: int = 3
) -> trimesh.Trimesh:
    """An icosphere scaled to ``radii`` with smooth random bumps (a few low-order waves)."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    directions = sphere.vertices.copy()
    bumps = np.zeros(len(directions))
    for _ in range(6):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        bumps += rng.uniform(0.3, 1.0) * np.cos(
            rng.integers(2, 5) * np.arccos(np.clip(directions @ axis, -1, 1)) + rng.uniform(0, 2 * math.pi)
        )
    bumps /= np.abs(bumps).max()
    vertices = directions * (1.0 + lumpiness * bumps)[:, None] * np.asarray(radii)
    return trimesh.Trimesh(vertices=vertices, faces=sphere.faces, process=True)


def _bag(rng: np.random.Generator, size: Sequence[float]) -> tuple[trimesh.Trimesh, list[Part]]:
    length, width, height = size
    body = _lumpy_ellipsoid(rng, (length / 2, width / 2, height / 2), lumpiness=0.08)
    body.apply_translation((0.0, 0.0, -body.bounds[0][2]))
    top = body.bounds[1][2]
    # The knot: gathered neck and two ears of film, thin enough for the 85 mm gripper.
    neck = _revolve([(0.035, top - 0.03), (0.018, top), (0.014, top + 0.03), (0.022, top + 0.06)], sections=12)
    ears = _box((0.09, 0.012, 0.03), (0.0, 0.0, top + 0.065))
    visual = _concatenate([body, neck, ears])
    return visual, [(body.convex_hull, "plastic_film"), (neck.convex_hull, "plastic_film"), (ears, "plastic_film")]


def _bottle(crushed: float) -> tuple[trimesh.Trimesh, list[Part]]:
    r = 0.0325
    bottle = _revolve(
        [(r * 0.92, 0.0), (r, 0.01), (r, 0.15), (0.0135, 0.185), (0.0135, 0.198), (0.0155, 0.2), (0.0155, 0.21)]
    )
    return _crush(bottle, crushed, "plastic")


def _can(crushed: float) -> tuple[trimesh.Trimesh, list[Part]]:
    can = _revolve([(0.026, 0.0), (0.033, 0.012), (0.033, 0.110), (0.027, 0.122)])
    return _crush(can, crushed, "aluminium")


def _cup(crushed: float) -> tuple[trimesh.Trimesh, list[Part]]:
    cup = _revolve([(0.028, 0.0), (0.040, 0.093)])
    return _crush(cup, crushed, "paper")


def _crush(mesh: trimesh.Trimesh, crushed: float, material: str) -> tuple[trimesh.Trimesh, list[Part]]:
    """Flatten a container across x by the fraction ``crushed`` (a stepped-on can or bottle)."""
    if crushed > 0:
        mesh = mesh.copy()
        mesh.apply_scale((1.0 - crushed, 1.0 + 0.35 * crushed, 1.0 - 0.15 * crushed))
    return mesh, [(mesh.convex_hull, material)]


def _long_tool(kind: str, length: float, handle_radius: float) -> tuple[trimesh.Trimesh, list[Part]]:
    """A long garden tool lying along x: wooden handle from x = 0 to ``length``, steel head at x = 0."""
    handle = _cylinder(handle_radius, length - 0.08, sections=16)
    handle.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, (0, 1, 0)))
    handle.apply_translation(((length + 0.08) / 2, 0.0, 0.0))
    socket = _cylinder(handle_radius + 0.003, 0.10, sections=16)
    socket.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, (0, 1, 0)))
    socket.apply_translation((0.05, 0.0, 0.0))
    parts: list[Part] = [(handle, "wood"), (socket, "steel_tube")]
    if kind == "rake":
        parts.append((_box((0.025, 0.36, 0.008), (0.0, 0.0, 0.0)), "steel"))
        for y in np.linspace(-0.165, 0.165, 12):
            parts.append((_box((0.006, 0.006, 0.07), (0.0, y, -0.035 - 0.004)), "steel"))
    elif kind == "shovel":
        blade = _box((0.24, 0.20, 0.003), (-0.12, 0.0, 0.0))  # 3 mm: thinner tunnels in Bullet
        parts.append((blade, "steel"))
    elif kind == "hoe":
        parts.append((_box((0.05, 0.02, 0.012), (-0.025, 0.0, 0.0)), "steel"))  # the neck
        parts.append((_box((0.004, 0.15, 0.10), (-0.052, 0.0, -0.045)), "steel"))  # the blade, square to the handle
    else:
        raise ValueError(f"unknown long tool {kind!r}")
    return _concatenate([m for m, _ in parts]), parts


def _hand_fork() -> tuple[trimesh.Trimesh, list[Part]]:
    """A hand fork along x: rubber grip (x 0.16-0.30), steel shaft, three tines forward to x = 0."""
    grip = _cylinder(0.016, 0.13, sections=16)
    grip.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, (0, 1, 0)))
    grip.apply_translation((0.235, 0.0, 0.0))
    shaft = _box((0.05, 0.012, 0.012), (0.145, 0.0, 0.0))
    bridge = _box((0.012, 0.06, 0.008), (0.12, 0.0, 0.0))
    parts: list[Part] = [(grip, "rubber"), (shaft, "steel"), (bridge, "steel")]
    for y in (-0.025, 0.0, 0.025):
        parts.append((_box((0.115, 0.008, 0.005), (0.0575, y, 0.0)), "steel"))
    return _concatenate([m for m, _ in parts]), parts


def _fruit(rng: np.random.Generator, diameter: float, oblate: float) -> tuple[trimesh.Trimesh, list[Part]]:
    r = diameter / 2
    fruit = _lumpy_ellipsoid(rng, (r, r, r * (1.0 - oblate)), lumpiness=0.02, subdivisions=2)
    return fruit, [(fruit.convex_hull, "fruit_skin")]


def _without_rng(
    build: Callable[[], tuple[trimesh.Trimesh, list[Part]]],
) -> Callable[[np.random.Generator], tuple[trimesh.Trimesh, list[Part]]]:
    """A design's builder for shapes that draw nothing at random."""
    return lambda _rng: build()


@dataclass(frozen=True)
class _Design:
    name: str
    kind: str
    build: Callable[[np.random.Generator], tuple[trimesh.Trimesh, list[Part]]]
    material: str
    mass: float | None  # None: from the parts' densities
    rest: str
    rgba: tuple[float, float, float, float] | None = None


def _designs() -> dict[str, list[_Design]]:
    bags = [
        _Design("bag_small", "bag", lambda g: _bag(g, (0.30, 0.26, 0.22)), "plastic_film", 0.6, "upright"),
        _Design("bag_medium", "bag", lambda g: _bag(g, (0.40, 0.34, 0.26)), "plastic_film", 1.5, "upright"),
        # Fills the 0.51 x 0.605 basket's floor.
        _Design("bag_large", "bag", lambda g: _bag(g, (0.48, 0.56, 0.28)), "plastic_film", 3.0, "upright"),
    ]
    garbage: list[_Design] = []
    for i, crushed in enumerate((0.0, 0.0, 0.0, 0.0, 0.5)):
        rest = "upright" if i < 2 else "side"
        garbage.append(
            _Design(
                f"bottle_{i + 1}", "bottle", _without_rng(functools.partial(_bottle, crushed)), "plastic", 0.025, rest
            )
        )
    for i, crushed in enumerate((0.0, 0.0, 0.0, 0.55, 0.6)):
        rest = "upright" if i < 2 else "side"
        garbage.append(
            _Design(f"can_{i + 1}", "can", _without_rng(functools.partial(_can, crushed)), "aluminium", 0.015, rest)
        )
    for i, crushed in enumerate((0.0, 0.0, 0.0, 0.0, 0.45)):
        rest = "upright" if i < 2 else "side"
        garbage.append(
            _Design(f"cup_{i + 1}", "cup", _without_rng(functools.partial(_cup, crushed)), "paper", 0.010, rest)
        )
    tools = [
        _Design("rake", "rake", lambda g: _long_tool("rake", 1.50, 0.014), "wood", None, "flat"),
        _Design("shovel", "shovel", lambda g: _long_tool("shovel", 1.05, 0.016), "wood", None, "flat"),
        _Design("hoe", "hoe", lambda g: _long_tool("hoe", 1.40, 0.0135), "wood", None, "flat"),
        _Design("hand_fork", "hand_fork", lambda g: _hand_fork(), "rubber", None, "flat"),
    ]
    apple = (0.45, 0.75, 0.2, 1.0)
    orange = (0.95, 0.55, 0.05, 1.0)
    fruits = [
        _Design(f"apple_{i + 1}", "apple", lambda g: _fruit(g, 0.075, 0.1), "fruit_skin", 0.18, "any", apple)
        for i in range(3)
    ]
    fruits += [
        _Design(f"orange_{i + 1}", "orange", lambda g: _fruit(g, 0.080, 0.04), "fruit_skin", 0.20, "any", orange)
        for i in range(3)
    ]
    return {"bags": bags, "garbage": garbage, "tools": tools, "fruits": fruits}


SET_NAMES = ("bags", "garbage", "tools", "fruits")

# --------------------------------------------------------------------------------------------------
# Generation
# --------------------------------------------------------------------------------------------------


def _mass_properties(parts: list[Part], mass: float | None) -> tuple[float, np.ndarray, np.ndarray]:
    """Total mass, centre of mass and 3x3 inertia about it, summing the convex pieces (parallel axes)."""
    weights = np.array([m.volume * MATERIALS[mat].density for m, mat in parts])
    total = float(weights.sum()) if mass is None else mass
    masses = total * weights / weights.sum()
    centres = np.array([m.center_mass for m, _ in parts])
    com = (masses[:, None] * centres).sum(axis=0) / total
    inertia = np.zeros((3, 3))
    for (mesh, _), m_i, c_i in zip(parts, masses, centres, strict=True):
        piece = mesh.copy()
        piece.density = m_i / piece.volume
        d = c_i - com
        inertia += piece.moment_inertia + m_i * (d @ d * np.eye(3) - np.outer(d, d))
    return total, com, inertia


def _principal_rotation(inertia: np.ndarray) -> np.ndarray:
    """Rotation whose columns are the principal axes, ordered and signed to stay close to x, y, z.

    Near-diagonal tensors (every symmetric design) keep the identity: their eigenvectors are
    ill-defined where moments repeat and would differ between LAPACK builds.
    """
    off_diagonal = np.abs(inertia - np.diag(np.diag(inertia))).max()
    if off_diagonal <= 1e-3 * np.abs(np.diag(inertia)).max():
        return np.eye(3)
    _, vectors = np.linalg.eigh(inertia)
    order = [int(np.argmax(np.abs(vectors[i]))) for i in range(3)]
    if len(set(order)) < 3:
        order = [0, 1, 2]
    rotation = vectors[:, order]
    rotation *= np.sign(np.diag(rotation) + 1e-12)
    if np.linalg.det(rotation) < 0:
        rotation[:, 2] *= -1
    return rotation


def _obj_text(meshes: Sequence[trimesh.Trimesh]) -> str:
    """OBJ text with one ``o`` group per mesh, numbers rounded so the files stay small and stable."""
    lines = ["# generated by python -m autotrans.sim.objects"]
    offset = 1
    for i, mesh in enumerate(meshes):
        lines.append(f"o part{i}")
        vertices = np.round(mesh.vertices, 5) + 0.0  # + 0.0 turns -0.0 into 0.0
        lines.extend(f"v {x:.5f} {y:.5f} {z:.5f}" for x, y, z in vertices)
        lines.extend(f"f {a + offset} {b + offset} {c + offset}" for a, b, c in mesh.faces)
        offset += len(mesh.vertices)
    return "\n".join(lines) + "\n"


def _urdf_text(name: str, mass: float, inertia: np.ndarray, material: Material, rgba: Sequence[float]) -> str:
    colour = " ".join(f"{c:g}" for c in rgba)
    return f"""<?xml version="1.0"?>
<!-- generated by python -m autotrans.sim.objects -->
<robot name="{name}">
  <link name="base">
    <contact>
      <lateral_friction value="{material.friction:g}"/>
      <rolling_friction value="{material.rolling:g}"/>
      <spinning_friction value="0"/>
      <friction_anchor/>
    </contact>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="{mass:.6g}"/>
      <inertia ixx="{inertia[0]:.6e}" ixy="0" ixz="0" iyy="{inertia[1]:.6e}" iyz="0" izz="{inertia[2]:.6e}"/>
    </inertial>
    <visual>
      <geometry><mesh filename="{name}.obj"/></geometry>
      <material name="{name}_colour"><color rgba="{colour}"/></material>
    </visual>
    <collision>
      <geometry><mesh filename="{name}_collision.obj"/></geometry>
    </collision>
  </link>
</robot>
"""


def generate(out_dir: Path | None = None, seed: int = 415) -> dict[str, list[ObjectSpec]]:
    """Write every object set under ``out_dir`` (``assets/objects`` by default) and return their specs.

    Args:
        out_dir: the folder that gets one subfolder per set.
        seed: seed of the shape noise (bag lumps, fruit bumps); each object draws from its own stream.
    """
    out_dir = Path(out_dir) if out_dir is not None else assets_dir() / "objects"
    result: dict[str, list[ObjectSpec]] = {}
    for set_index, (set_name, designs) in enumerate(_designs().items()):
        folder = out_dir / set_name
        specs = []
        for index, design in enumerate(designs):
            rng = np.random.default_rng([seed, set_index, index])
            visual, parts = design.build(rng)
            mass, com, inertia = _mass_properties(parts, design.mass)
            rotation = _principal_rotation(inertia)
            transform = np.eye(4)
            transform[:3, :3] = rotation.T
            transform[:3, 3] = -rotation.T @ com
            visual = visual.copy()
            visual.apply_transform(transform)
            pieces = []
            for mesh, _ in parts:
                piece = mesh.copy()
                piece.apply_transform(transform)
                pieces.append(piece)
            principal = np.diag(rotation.T @ inertia @ rotation)
            material = MATERIALS[design.material]
            rgba = design.rgba or material.rgba
            write_atomic(folder / f"{design.name}.obj", _obj_text([visual]))
            write_atomic(folder / f"{design.name}_collision.obj", _obj_text(pieces))
            write_atomic(folder / f"{design.name}.urdf", _urdf_text(design.name, mass, principal, material, rgba))
            extents = visual.bounds[1] - visual.bounds[0]
            specs.append(
                ObjectSpec(
                    name=design.name,
                    set_name=set_name,
                    kind=design.kind,
                    material=design.material,
                    mass=round(mass, 6),
                    extents=_triple(round(float(e), 5) for e in extents),
                    inertia=_triple(float(f"{i:.6e}") for i in principal),
                    friction=material.friction,
                    rolling_friction=material.rolling,
                    rest=design.rest,
                    folder=folder,
                )
            )
        index_rows = [{k: v for k, v in vars(s).items() if k != "folder"} for s in specs]
        write_atomic(folder / "index.json", json.dumps(index_rows, indent=1) + "\n")
        result[set_name] = specs
    return result


# --------------------------------------------------------------------------------------------------
# Registry and loading
# --------------------------------------------------------------------------------------------------


def read_set(folder: Path, set_name: str) -> list[ObjectSpec]:
    """The specs of one generated set from its ``index.json``.

    Raises:
        InputError: when the index is missing or malformed.
    """
    index = folder / "index.json"
    try:
        rows = json.loads(index.read_text(encoding="utf-8"))
        return [
            ObjectSpec(
                **{
                    **row,
                    "extents": tuple(row["extents"]),
                    "inertia": tuple(row["inertia"]),
                    "set_name": set_name,
                    "folder": folder,
                }
            )
            for row in rows
        ]
    except OSError:
        raise InputError(
            f"{index}: missing; regenerate the object sets with `python -m autotrans.sim.objects`"
        ) from None
    except (ValueError, TypeError, KeyError) as error:
        raise InputError(f"{index}: malformed ({error}); regenerate with `python -m autotrans.sim.objects`") from None


def _read_generated_sets() -> dict[str, list[ObjectSpec]]:
    root = assets_dir() / "objects"
    return {name: read_set(root / name, name) for name in SET_NAMES if (root / name / "index.json").exists()}


_object_sets: dict[str, list[ObjectSpec]] | None = None


def __getattr__(name: str) -> dict[str, list[ObjectSpec]]:
    """``OBJECT_SETS``: the generated sets by name, read on first use so the generator runs on stale files."""
    global _object_sets
    if name != "OBJECT_SETS":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    if _object_sets is None:
        _object_sets = _read_generated_sets()
    return _object_sets


def load_object(client: int, spec: ObjectSpec, pose: np.ndarray) -> int:
    """Load one object into a PyBullet client at a 4x4 world pose (its frame: centre of mass, principal axes).

    Returns:
        The new body's id.
    """
    position, orientation = matrix_to_pose(pose)
    # Keep the inertia computed from the collision pieces rather than Bullet's bounding-box estimate.
    return p.loadURDF(str(spec.urdf), position, orientation, flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: regenerate the object sets."""
    parser = argparse.ArgumentParser(prog="python -m autotrans.sim.objects", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="output folder (default: the package's assets/objects)")
    args = parser.parse_args(argv)
    sets = generate(args.out)
    for name, specs in sets.items():
        print(f"{name}: {len(specs)} objects, {sum(s.mass for s in specs):.3f} kg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
