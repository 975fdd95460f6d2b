"""LIGGGHTS 3.8 input text for the coupler's scenes (pure string building, no engine).

Atom types: 1 = particles, 2 = containing walls, 3 = belt. Walls are separate meshes or
primitives so `surface_vel` (conveyor) acts on the belt alone.
"""
from __future__ import annotations

import numpy as np

from .interfaces import RAYLEIGH_LIMIT, DemMaterial, DemScene, rayleigh_time  # noqa: F401  (rayleigh_time re-exported)

# Most steps between two thermo lines: the coupler's watchdog (dem.silence_timeout) treats a
# silent LIGGGHTS as hung, so even a large run must print now and then.
THERMO_MAX = 1000


def contact_model(m: DemMaterial) -> str:
    """The same contact model for pairs and walls (LIGGGHTS' optimised combinations)."""
    return "model hertz tangential history" + (" rolling_friction cdt" if m.rolling_friction > 0 else "")


_PLANE = ("xplane", "yplane", "zplane")
# What the neutral DemScene.lost_particles means in LIGGGHTS' thermo_modify.
_LOST = {"stop": "error", "count": "ignore"}


# What a restart file already holds (LIGGGHTS refuses these once the box exists).
_BOX_COMMANDS = ("atom_style", "atom_modify", "boundary", "units", "region domain", "create_box")


def restart_header(scene: DemScene, restart: str, temporary_walls: bool) -> list[str]:
    """The header of a run continued from a restart file: the particles, box and contact
    histories come from the file; materials, pair style, walls and fixes are set again (a
    restart keeps no fix but its per-particle data). Temporary walls are left out once
    they were dropped."""
    lines = [f"read_restart {restart}"]
    for ln in header(scene):
        if ln.startswith(_BOX_COMMANDS) or (not temporary_walls and ln.startswith("fix skirt")):
            continue
        lines.append(ln)
    return lines


def write_restart(path: str) -> list[str]:
    return [f"write_restart {path}"]


def header(scene: DemScene) -> list[str]:
    m = scene.material
    b = scene.box
    fb = m.friction if m.belt_friction is None else m.belt_friction
    f = [[m.friction, m.wall_friction, fb],
         [m.wall_friction, m.wall_friction, m.wall_friction],
         [fb, m.wall_friction, fb]]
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
        *(["fix m5 all property/global coefficientRollingFriction peratomtypepair 3 "
           + " ".join([f"{m.rolling_friction:.6g}"] * 9)] if m.rolling_friction > 0 else []),
        f"pair_style gran {contact_model(m)}",
        "pair_coeff * *",
        f"timestep {scene.timestep:.9g}",
        f"fix gravi all gravity {g:.9g} vector {gx / g:.9g} {gy / g:.9g} {gz / g:.9g}",
    ]
    for i, pl in enumerate(scene.side_walls):
        lines.append(f"fix side{i} all wall/gran {contact_model(m)} primitive type 2 {_PLANE[pl.axis]} {pl.position:.9g}")
    for i, pl in enumerate(scene.temporary_walls):
        lines.append(f"fix skirt{i} all wall/gran {contact_model(m)} primitive type 2 {_PLANE[pl.axis]} {pl.position:.9g}")
    lines += [
        "fix integr all nve/sphere",
        f"fix ts all check/timestep/gran 1000 {RAYLEIGH_LIMIT:g} {RAYLEIGH_LIMIT:g}",
        "compute rke all erotate/sphere",
        # Lost particles mean a broken scene (a closed container loses none): let LIGGGHTS stop.
        "thermo_style custom step atoms ke c_rke",
        f"thermo_modify lost {_LOST[scene.lost_particles]} norm no",
    ]
    return lines


def belt_mesh(stl: str, surface_vel=None, model: str = "model hertz tangential history") -> list[str]:
    """Import the belt STL as a stress-recording mesh and make it a wall."""
    sv = "" if surface_vel is None else " surface_vel {:.9g} {:.9g} {:.9g}".format(*surface_vel)
    return [f"fix belt all mesh/surface/stress file {stl} type 3{sv}",
            f"fix beltwall all wall/gran {model} mesh n_meshes 1 meshes belt"]


def swap_belt(stl: str, surface_vel=None, model: str = "model hertz tangential history") -> list[str]:
    """Replace the belt by a new STL; the only order LIGGGHTS 3.8 accepts (see reference notes)."""
    return ["unfix beltwall", "unfix belt", *belt_mesh(stl, surface_vel, model)]


def _primes_after(n: int, count: int) -> list[int]:
    """LIGGGHTS wants every random seed prime and > 10000."""
    out, k = [], n + 1
    while len(out) < count:
        if k > 1 and all(k % d for d in range(2, int(k ** 0.5) + 1)):
            out.append(k)
        k += 1
    return out


# The particle templates' and the distribution's seeds as every run has had them: a case seed
# that is none of them keeps them, so a run repeats its earlier numbers exactly.
TEMPLATE_SEEDS_AFTER, DISTRIBUTION_SEED = 15485863, 32452843


def insertion_seeds(insert_seed: int, n_templates: int) -> tuple[list[int], int]:
    """(template seeds, distribution seed) for an insertion seeded with ``insert_seed``: primes
    > 10000, all different from each other and from ``insert_seed`` (3.8 aborts at set-up when
    any two of one insertion's seeds are equal). Each steps to the next prime past a taken one."""
    taken, templates, k = {insert_seed}, [], TEMPLATE_SEEDS_AFTER
    while len(templates) < n_templates:
        k = _primes_after(k, 1)[0]
        if k not in taken:
            templates.append(k)
            taken.add(k)
    dist = DISTRIBUTION_SEED
    while dist in taken:
        dist = _primes_after(dist, 1)[0]
    return templates, dist


def fill_region(scene: DemScene) -> str:
    r, c = scene.fill_region, scene.fill_cylinder
    if c is None:
        return f"region fill block {r[0,0]:.9g} {r[0,1]:.9g} {r[1,0]:.9g} {r[1,1]:.9g} {r[2,0]:.9g} {r[2,1]:.9g} units box"
    axis, (c1, c2), radius = c
    lo, hi = r[axis]
    return f"region fill cylinder {'xyz'[axis]} {c1:.9g} {c2:.9g} {radius:.9g} {lo:.9g} {hi:.9g} units box"


def _insert(scene: DemScene, fix: str, seed: int, target: str, tag: str = "") -> str:
    # In a periodic box all_in would keep every centre r away from the seams and leave
    # a gap in the poured bed there; periodic insertion wraps particles instead.
    return (f"fix {fix} all insert/pack seed {seed} distributiontemplate pdd{tag} insert_every once overlapcheck yes "
            f"all_in {'no' if any(scene.periodic) else 'yes'} {target} region fill{tag}")


def _pour_fixes(scene: DemScene, tag: str, templates: list[int], dist: int) -> list[str]:
    """The particle templates and their distribution, fix ids suffixed ``tag``."""
    m = scene.material
    sizes = m.sizes()
    lines = [f"fix pts{i}{tag} all particletemplate/sphere {templates[i]} atom_type 1 density constant {m.density:.9g} "
             f"radius constant {rad:.9g}" for i, (rad, _) in enumerate(sizes)]
    mix = " ".join(f"pts{i}{tag} {f:.9g}" for i, (_, f) in enumerate(sizes))  # mass fractions
    return lines + [f"fix pdd{tag} all particledistribution/discrete {dist} {len(sizes)} {mix}"]


def pour(scene: DemScene) -> list[str]:
    seeds, dist_seed = insertion_seeds(scene.seed, len(scene.material.sizes()))
    target = (f"particles_in_region {scene.fill_count}" if scene.fill_count
              else f"volumefraction_region {scene.fill_fraction:.6g}")
    return [fill_region(scene), *_pour_fixes(scene, "", seeds, dist_seed), _insert(scene, "ins", scene.seed, target)]


def top_up(scene: DemScene, n_pass: int, target: int) -> list[str]:
    """Pass ``n_pass`` (1, 2, ...) after the first pour: the region filled to ``target`` particle
    centres (those in it now plus the pour's missing ones). Its seed is a prime > 10000 that none
    of the pour's seeds is (3.8 aborts on two equal seeds of one insertion)."""
    templates, dist = insertion_seeds(scene.seed, len(scene.material.sizes()))
    taken, seed = {scene.seed, dist, *templates}, scene.seed + 1000 * n_pass
    while True:
        seed = _primes_after(seed, 1)[0]
        if seed not in taken:
            break
    return ["unfix ins", _insert(scene, "ins", seed, f"particles_in_region {int(target)}")]


def pour_more(scene: DemScene, k: int, target: int) -> list[str]:
    """Top-up ``k`` (1, 2, ...) of a bed already on the belt: the fill region filled to ``target``
    particle centres (free space only: overlapcheck), with a region, templates, distribution and
    insertion of its own (ids suffixed ``_more{k}``): a bed read from a restart has none of the
    pour's fixes. Seeds: primes > 10000, none equal to another of this insertion's (3.8 aborts)."""
    templates, dist = insertion_seeds(scene.seed + 7919 * k, len(scene.material.sizes()))
    seed = _primes_after(max(templates + [dist]) + 7919 * k, 1)[0]
    tag = f"_more{k}"
    return [fill_region(scene).replace("region fill ", f"region fill{tag} ", 1), *_pour_fixes(scene, tag, templates, dist),
            _insert(scene, f"ins{tag}", seed, f"particles_in_region {int(target)}", tag)]


def in_fill_region(scene: DemScene, points) -> np.ndarray:
    """Which points (particle centres) lie inside the fill region: what LIGGGHTS counts for its target."""
    p, r = np.asarray(points, dtype=float).reshape(-1, 3), scene.fill_region
    if scene.fill_cylinder is None:
        return np.all((p >= r[:, 0]) & (p <= r[:, 1]), axis=1)
    axis, (c1, c2), radius = scene.fill_cylinder
    a, b = (ax for ax in range(3) if ax != axis)
    along = (p[:, axis] >= r[axis, 0]) & (p[:, axis] <= r[axis, 1])
    return along & (np.hypot(p[:, a] - c1, p[:, b] - c2) <= radius)


def run(steps: int, thermo_every: int) -> list[str]:
    return [f"thermo {min(THERMO_MAX, max(1, thermo_every))}", f"run {int(steps)}"]


def sample(pattern: str, every: int, steps: int) -> list[str]:
    """Dump per-triangle forces every `every` steps during a run of `steps` steps. Binary: the
    ASCII dump (11 digits) cost 7 % of a window's loop time on the quick conveyor, binary 1.4 %
    (benchmarks/dem_throughput.py); the values are the same doubles, unrounded."""
    return [f"dump fdump all mesh/vtk {every} {pattern} id area f belt",
            "dump_modify fdump binary yes",
            *run(steps, steps // 20),
            "undump fdump"]


# compute wall/gran/local of the belt's wall fix. With these keywords LIGGGHTS 3.8 fills the
# columns in this fixed order (the order of the keywords does not matter, see
# compute_pair_gran_local.cpp, add_wall_1/add_wall_2):
#   pos   -> 1-3 contact point (closest point of the triangle to the particle centre),
#            4-6 particle centre
#   id    -> 7 index of the mesh in the wall fix, 8 triangle id, 9 particle id
#   force -> 10-12 contact force ON THE PARTICLE
#   delta -> 13 overlap (radius - centre-to-wall distance)
# (`contactPoint` exists in 3.8 but is never written for wall contacts: not used.)
CONTACT_COMPUTE = "beltcwl"
CONTACT_KEYWORDS = ("pos", "id", "force", "delta")
CONTACT_COLUMNS = {"point": slice(0, 3), "centre": slice(3, 6), "mesh": 6, "facet": 7, "particle": 8,
                   "force_on_particle": slice(9, 12), "overlap": 12}
N_CONTACT_COLUMNS = 13


def contact_sample(pattern: str, every: int, steps: int) -> list[str]:
    """Dump every particle-belt contact every `every` steps during a run of `steps` steps.

    LIGGGHTS 3.8 refuses `compute wall/gran/local` once the time step counter is > 0 ("Need to
    define this compute before first run"), so the compute is created at a momentary
    `reset_timestep 0` and the counter is put back at once (both resets cancel in every fix
    that reacts to them: insert, insert/stream, output schedules). It registers with the
    last-defined mesh wall/gran fix, and `unfix beltwall` is an error while it exists: it is
    removed at the end of the window, so swap_belt works afterwards.
    """
    c = CONTACT_COMPUTE
    cols = " ".join(f"c_{c}[{i}]" for i in range(1, N_CONTACT_COLUMNS + 1))
    fmt = " ".join(["%.12g"] * N_CONTACT_COLUMNS)
    return [f"variable {c}_now equal step",
            f"variable {c}_step equal ${{{c}_now}}",  # the current step, frozen
            "reset_timestep 0",
            f"compute {c} all wall/gran/local {' '.join(CONTACT_KEYWORDS)}",
            f"reset_timestep ${{{c}_step}}",
            f"dump {c}dump all local {every} {pattern} {cols}",
            f'dump_modify {c}dump format "{fmt}"',
            *run(steps, steps // 20),
            f"undump {c}dump",
            f"uncompute {c}",
            f"variable {c}_now delete",
            f"variable {c}_step delete"]


def particle_snapshot(path: str) -> list[str]:
    """Positions, velocities and radii of all particles, written once now."""
    return [f"dump pdump all custom 1 {path} id x y z vx vy vz radius",
            "run 0", "undump pdump"]


def displace(shift) -> list[str]:
    """Move every particle by ``shift`` (m); across a periodic boundary they wrap. 3.8 refuses
    displace_atoms while per-atom data read from a restart file waits for its fixes ("Cannot
    displace_atoms after reading restart file with per-atom info"): a `run 0` hands it over first."""
    return ["run 0", "displace_atoms all move {:.9g} {:.9g} {:.9g} units box".format(*shift)]


def kick(sd: float, seeds) -> list[str]:
    """Add a random velocity to every particle: each component normal with mean 0 and standard
    deviation ``sd`` (m/s), three seeds (one per component). 3.8 has no `velocity create` (its
    velocity command knows set/ramp/zero/setAngular): atom-style variables of normal() do it.
    Seeds must be primes > 10000; 3.8 seeds one generator per process with the first normal()'s
    seed and ignores later ones (variable.cpp): later kicks continue that sequence."""
    names = ("bedkx", "bedky", "bedkz")
    return ([f"variable {n} atom normal(0,{sd:.9g},{int(s)})" for n, s in zip(names, seeds)]
            + ["velocity all set " + " ".join(f"v_{n}" for n in names) + " sum yes"]
            + [f"variable {n} delete" for n in names])


def remove_temporary_walls(scene: DemScene) -> list[str]:
    return [f"unfix skirt{i}" for i in range(len(scene.temporary_walls))]
