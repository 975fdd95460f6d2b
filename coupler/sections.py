"""Case sections every scene shares: [case], [dem], [transfer], [coupling], [output].

A scene adds its own sections (its geometry, its bulk material) in its plug-in
(``coupler/scenes/``). Every key is declared once with its type, SI unit and range.
"""
from __future__ import annotations

from adapters.interfaces import RAYLEIGH_LIMIT, RAYLEIGH_LIMIT_SOURCE

from .schema import Key, Section


def case_section(kinds) -> Section:
    return Section("What the case is.", {
        "name": Key(str, "case name, used in summary.json"),
        "kind": Key(str, "which scene to build", choices=tuple(kinds)),
        "description": Key(str, "one line for humans", default=""),
        "fidelity": Key(str, "'auto': keys the case leaves out that the scene can choose (conveyor: coupling "
                        "mode, mesh, particle size, time step, windows) are chosen from the scene's physics, each "
                        "with its reason in summary.json; 'fixed': every setting as written, defaults as documented",
                        default="auto", choices=("auto", "fixed")),
        "max_wall_hours": Key(float, "refuse the case when its estimated DEM wall time exceeds this",
                              unit="h", default=168.0, gt=0.0),
    })


DEM = Section("DEM run control.", {
    "engine": Key(str, "DEM engine", default="liggghts", choices=("liggghts",)),
    "timestep": Key(float, f"DEM time step; must stay below {100 * RAYLEIGH_LIMIT:g} % of the Rayleigh time: "
                    f"{RAYLEIGH_LIMIT_SOURCE}",
                    unit="s", gt=0.0),
    "settle_time": Key(float, "time to let the poured bed settle before any averaging", unit="s", gt=0.0),
    "relax_time": Key(float, "time after each shape update before forces are sampled (each staged swap "
                      "relaxes a quarter of it more)", unit="s", default=0.01, min=0.0),
    "average_time": Key(float, "length of the force-averaging window", unit="s", gt=0.0),
    "sample_interval": Key(float, "time between force samples inside the window", unit="s", gt=0.0),
    "ranks": Key(int, "MPI ranks of the DEM run (1 = serial)", default=1, min=1, max=256),
    "executable": Key(str, "LIGGGHTS binary (name on PATH or path)", default="liggghts"),
    "launcher": Key(str, "how LIGGGHTS starts on dem.ranks > 1: 'mpirun' (Open MPI, this machine or a "
                    "hostfile) or 'srun' (inside a Slurm allocation, across its nodes)", default="mpirun",
                    choices=("mpirun", "srun")),
    "launcher_args": Key(list, "extra arguments for the launcher, e.g. ['--hostfile', '/abs/path/hosts'] or "
                         "['--map-by', 'node'] (mpirun) for a run across nodes; paths must be absolute",
                         item=str, default=[]),
    "extra_commands": Key(list, "raw LIGGGHTS commands appended to the scene set-up (expert use)",
                          item=str, default=[]),
    # max: one swap of 0.3 r threw particles out of the seed's settled bed (E = 10 MPa, the softest
    # documented modulus); coupler/swap_limits.py warns earlier, per bulk (benchmarks/stability/swaps.py)
    "max_jump": Key(float, "largest mesh displacement per swap, as a fraction of the particle radius",
                    default=0.1, gt=0.0, max=0.25),
    "silence_timeout": Key(float, "stop with an error when the DEM engine prints nothing for this long "
                           "(a hung engine; LIGGGHTS prints thermo lines while it runs)", unit="s",
                           default=600.0, gt=0.0),
    "steady_wait_windows": Key(int, "windows still in a start-up transient (load or kinetic energy drifting "
                               "against their noise) that are discarded at most, per coupling iteration, "
                               "before the run averages one anyway and says so", default=2, min=0, max=50),
    "target_error": Key(float, "end each averaging window when every output of the scene (bearing loads, sag) "
                        "is known to this relative standard error (1 sigma, autocorrelation included); "
                        "dem.average_time is then the shortest window; none = fixed windows", default=None,
                        gt=0.0, max=1.0),
    "max_average_time": Key(float, "longest averaging window when dem.target_error is set (default 4 x "
                            "dem.average_time)", unit="s", default=None, gt=0.0),
    "lost_fraction_limit": Key(float, "stop when more than this fraction of the particles is behind the "
                               "wall or has left the domain", default=0.001, gt=0.0, max=0.5),
    # 1 % spilled takes 1 % off the carried load, the loads' bed-to-bed scatter (benchmarks/stability/overload.py)
    "spill_fraction_limit": Key(float, "stop when more than this fraction of the poured particles has gone over the "
                                "belt's edges (at the start-up, or falling off now): an overloaded belt carries less "
                                "than the case asks", default=0.01, gt=0.0, max=1.0),
})

TRANSFER = Section("How DEM facet forces become FE nodal forces.", {
    "method": Key(str, "load transfer method", default="paper",
                  choices=("paper", "consistent", "contact")),
    "compare": Key(list, "further methods whose FE deflection is reported side by side", item=str,
                   default=[], choices=("paper", "consistent", "contact")),
    "split": Key(str, "STL facets per element: coarse (seed: quad 2, triangle 1) or fine (quad 8, tri 4)",
                 default="coarse", choices=("coarse", "fine")),
})

COUPLING = Section("The two-way iteration (coupler/coupling/fixed_point.py).", {
    "mode": Key(str, "two-way (iterate shape and loads) or one-way (rigid wall: loads, deflection once)",
                default="two-way", choices=("two-way", "one-way")),
    "max_iterations": Key(int, "coupling iterations at most (iteration 1 is the one-way answer)",
                          default=2, min=1, max=200),
    "tolerance_displacement": Key(float, "convergence: max |u_fe - u_wall| (the unrelaxed FE answer against "
                                  "the shape the DEM wall has), relative to the max deflection",
                                  default=0.01, gt=0.0),
    "tolerance_load": Key(float, "convergence: change of the nodal-force field between iterations, "
                          "relative L2 norm", default=0.01, gt=0.0),
    "relaxation": Key(str, "displacement update: constant under-relaxation or Aitken",
                      default="aitken", choices=("constant", "aitken")),
    "relaxation_factor": Key(float, "constant factor, or Aitken's first factor", default=0.7,
                             gt=0.0, max=1.0),
    "startup": Key(str, "the belt's start-up (scenes that have one): 'rigid' (the wall stays flat, iteration 1 "
                   "is the one-way answer) or 'coupled' (the wall follows the FE answer while the bed comes up "
                   "to speed: two-way at close to one-way cost, no one-way answer)", default="rigid",
                   choices=("rigid", "coupled")),
})

OUTPUT = Section("What is written besides summary.json.", {
    "vtk": Key(bool, "write belt displacement for ParaView", default=True),
    "plots": Key(bool, "write PNG plots", default=True),
}, required=False)


SEED_MAX = 2**31 - 1  # LIGGGHTS 3.8 reads seeds as int


def is_prime(n: int) -> bool:
    if n < 2:
        return False
    if n % 2 == 0:
        return n == 2
    f = 3
    while f * f <= n:
        if n % f == 0:
            return False
        f += 2
    return True


def check_seed(path, key: str, seed: int) -> None:
    """LIGGGHTS 3.8 aborts without a message on a seed that is not a prime > 10000."""
    from .errors import CaseError

    if seed > SEED_MAX or not is_prime(seed):
        raise CaseError(path, key, seed, f"a prime number between 10001 and {SEED_MAX} (e.g. 15485863, 32452843)",
                        f"the value {seed}, which is not such a prime (LIGGGHTS 3.8 would stop without a message)")


def check_windows(path, d: dict) -> None:
    """A window that ends on a target error needs room to grow."""
    from .errors import CaseError

    if d.get("max_average_time") is not None and d["max_average_time"] < d["average_time"]:
        raise CaseError(path, "dem.max_average_time", d["max_average_time"],
                        f"at least dem.average_time ({d['average_time']:g} s), the shortest window")
