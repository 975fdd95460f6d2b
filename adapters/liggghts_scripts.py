"""LIGGGHTS 3.8 input text for the coupler's scenes (pure string building, no engine).

Atom types: 1 = particles, 2 = containing walls, 3 = belt. Walls are separate meshes or
primitives so `surface_vel` (conveyor) acts on the belt alone.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class DemMaterial:
    radius: float  # m
    density: float  # kg/m^3
    youngs_modulus: float  # Pa
    poisson_ratio: float
    restitution: float
    friction: float  # particle-particle and particle-belt
    wall_friction: float  # particle-side wall


@dataclass
class DemScene:
    box: np.ndarray  # (3, 2) lo/hi, m
    material: DemMaterial
    timestep: float  # s
    gravity: tuple = (0.0, 0.0, -9.81)  # m/s^2
    side_planes: list = field(default_factory=list)  # [("xplane", 0.0), ...]
    fill_region: np.ndarray | None = None  # (3, 2) box particles are poured into
    fill_fraction: float = 0.3
    seed: int = 15485863
    extra_commands: list = field(default_factory=list)
    periodic: tuple = (False, False, False)  # periodic axes: box bounds are the period


def rayleigh_time(radius: float, density: float, youngs: float, poisson: float) -> float:
    """Rayleigh wave time of a sphere (the criterion LIGGGHTS' check/timestep/gran uses), s."""
    shear = youngs / (2.0 * (1.0 + poisson))
    return np.pi * radius * np.sqrt(density / shear) / (0.1631 * poisson + 0.8766)


def header(scene: DemScene) -> list[str]:
    m = scene.material
    b = scene.box
    f = [[m.friction, m.wall_friction, m.friction],
         [m.wall_friction, m.wall_friction, m.wall_friction],
         [m.friction, m.wall_friction, m.friction]]
    fric = " ".join(f"{v:.6g}" for row in f for v in row)
    e = " ".join([f"{m.restitution:.6g}"] * 9)
    gx, gy, gz = scene.gravity
    g = float(np.linalg.norm(scene.gravity))
    lines = [
        "# scene: particles (type 1), walls (type 2), belt (type 3); SI units",
        "atom_style granular",
        "atom_modify map array",
        "boundary " + " ".join("p" if p else "f" for p in scene.periodic),
        "newton off",
        "communicate single vel yes",
        "units si",
        f"region domain block {b[0,0]:.9g} {b[0,1]:.9g} {b[1,0]:.9g} {b[1,1]:.9g} {b[2,0]:.9g} {b[2,1]:.9g} units box",
        "create_box 3 domain",
        f"neighbor {0.5 * m.radius:.6g} bin",
        "neigh_modify delay 0",
        f"fix m1 all property/global youngsModulus peratomtype {m.youngs_modulus:.6g} {m.youngs_modulus:.6g} {m.youngs_modulus:.6g}",
        f"fix m2 all property/global poissonsRatio peratomtype {m.poisson_ratio:.6g} {m.poisson_ratio:.6g} {m.poisson_ratio:.6g}",
        f"fix m3 all property/global coefficientRestitution peratomtypepair 3 {e}",
        f"fix m4 all property/global coefficientFriction peratomtypepair 3 {fric}",
        "pair_style gran model hertz tangential history",
        "pair_coeff * *",
        f"timestep {scene.timestep:.9g}",
        f"fix gravi all gravity {g:.9g} vector {gx / g:.9g} {gy / g:.9g} {gz / g:.9g}",
    ]
    for i, (kind, pos) in enumerate(scene.side_planes):
        lines.append(f"fix side{i} all wall/gran model hertz tangential history primitive type 2 {kind} {pos:.9g}")
    lines += [
        "fix integr all nve/sphere",
        "fix ts all check/timestep/gran 1000 0.2 0.2",
        "compute rke all erotate/sphere",
        # Lost particles mean a broken scene (a closed container loses none): let LIGGGHTS stop.
        "thermo_style custom step atoms ke c_rke",
        "thermo_modify lost error norm no",
    ]
    return lines


def belt_mesh(stl: str, surface_vel=None) -> list[str]:
    """Import the belt STL as a stress-recording mesh and make it a wall."""
    sv = "" if surface_vel is None else " surface_vel {:.9g} {:.9g} {:.9g}".format(*surface_vel)
    return [f"fix belt all mesh/surface/stress file {stl} type 3{sv}",
            "fix beltwall all wall/gran model hertz tangential history mesh n_meshes 1 meshes belt"]


def swap_belt(stl: str, surface_vel=None) -> list[str]:
    """Replace the belt by a new STL; the only order LIGGGHTS 3.8 accepts (see reference notes)."""
    return ["unfix beltwall", "unfix belt", *belt_mesh(stl, surface_vel)]


def pour(scene: DemScene) -> list[str]:
    m, r = scene.material, scene.fill_region
    return [
        f"region fill block {r[0,0]:.9g} {r[0,1]:.9g} {r[1,0]:.9g} {r[1,1]:.9g} {r[2,0]:.9g} {r[2,1]:.9g} units box",
        f"fix pts all particletemplate/sphere 15485867 atom_type 1 density constant {m.density:.9g} radius constant {m.radius:.9g}",
        "fix pdd all particledistribution/discrete 32452843 1 pts 1.0",
        f"fix ins all insert/pack seed {scene.seed} distributiontemplate pdd insert_every once "
        f"overlapcheck yes all_in yes volumefraction_region {scene.fill_fraction:.6g} region fill",
    ]


def run(steps: int, thermo_every: int) -> list[str]:
    return [f"thermo {max(1, thermo_every)}", f"run {int(steps)}"]


def sample(pattern: str, every: int, steps: int) -> list[str]:
    """Dump per-triangle forces every `every` steps during a run of `steps` steps."""
    return [f"dump fdump all mesh/vtk {every} {pattern} id area f belt",
            f"run {int(steps)}",
            "undump fdump"]
