"""Steps every scene shares: the engines from the registry, the loop's settings from the
case, and a shell-wall problem (carrying surface of a displaced shell mesh as the DEM
wall, facet forces to nodal forces by the chosen transfer method)."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from adapters import registry
from meshes.facets import FacetError, facets_from_mesh, validate_facets
from meshes.wall_validity import check_wall, close_seam, seam_pairs

from .. import transfer
from ..transfer.element_loads import element_loads
from ..case.data import derived
from ..case.sections import FE
from ..coupling.fixed_point import FixedPointLoop, LoopSettings
from ..errors import MeshError
from ..reports.outputs import Table
from ..run import stop_signals
from ..run.checkpoint import Checkpoints


def keep_in_period(fac, reference, scene):
    """Along a periodic axis the wall keeps its undeformed coordinates: the DEM wall must tile
    the period exactly (closed seam, every vertex inside the box), and a shift along that axis
    is the belt sliding along itself, which the particles cannot see (its motion along the
    belt is the wall's surface velocity). The in-plane displacement along the belt can be
    large — the start-up's drag on a fabric belt (EP800/4, 30 kN) moved the FE belt 8-13 mm
    against its one axial restraint — and clipping it to the box collapsed the facets at the
    seam of a fabric belt. What is dropped moves the surface by u_x x its slope (< 1 mm there)."""
    for ax, per in enumerate(scene.periodic):
        if per:
            fac.vertices[:, :, ax] = reference.vertices[:, :, ax]
    return fac


def validate(fac, box, path_hint):
    try:
        validate_facets(fac, box=box)
    except FacetError as exc:
        raise MeshError(f"the belt STL for {path_hint} would be altered by the DEM engine: {exc}") from None


def mesh_keys(case) -> str:
    """The case keys of the belt mesh's size, for the messages: '<section>.element_size' and the refined layer's."""
    from . import registry

    scene = registry().get((case.get("case") or {}).get("kind"))
    sec = scene.transfer_keys[2] if scene is not None and scene.transfer_keys else "belt"
    layer = next((k for k in (case.get(sec) or {}) if k.endswith("_layer")), None)  # the refined layer at the supports
    return f"{sec}.element_size" + (f", {sec}.{layer}" if layer else "")


def wall_refusal(bad, label, u, keys: str = "belt.element_size, belt.idler_layer") -> str:
    """One paragraph: which swap, which facet, where, and what to change (``keys``: the case's mesh-size keys)."""
    x, y, z = bad.where
    umax = float(np.abs(u).max()) if u is not None else 0.0
    facet = f"facet {bad.facet} (element {bad.parent})" if bad.facet >= 0 else "the seam"
    return (f"the DEM wall for {label} is not valid ({bad.kind}): {facet} at x = {x:.4f} m, y = {y:.4f} m, "
            f"z = {z:.4f} m — {bad.detail}. The largest displacement of this wall is {1e3 * umax:.3g} mm. The "
            "run stops before the DEM engine reads it (LIGGGHTS 3.8 aborts on such a wall without a message); "
            "everything computed so far is in the results folder. What to change: a finer or more even mesh "
            f"there ({keys}), smaller swaps (dem.max_jump), or a stiffer/tauter belt "
            "if the displacement is that large.")


def make_dem(case, scene, out: Path, progress):
    d = case["dem"]
    return registry.make_dem(d["engine"], Path(out) / "dem", scene, executable=derived(case).executable, ranks=d["ranks"],
                             launcher=d["launcher"], launcher_args=d["launcher_args"],
                             progress=progress.update, silence_timeout=d["silence_timeout"])


def make_structure(case, mesh, section, supports, model: str = "linear", workdir=None, **options):
    """The scene's FE structure from the case's [fe] section: fe.engine's ``model`` shell ('linear',
    'nonlinear'), in a process of its own (fe.process = 'external', its folder ``workdir``, the run
    folder's fe/; None: a temporary folder) or in this one."""
    f = {**{k: key.default for k, key in FE.keys.items()}, **(case.get("fe") or {})}
    process = None
    if f["process"] == "external":
        process = {"workdir": None if workdir is None else Path(workdir), "ranks": f["ranks"],
                   "launcher": f["launcher"], "launcher_args": tuple(f["launcher_args"]), "timeout": f["timeout"]}
    structure = registry.make_structure(registry.structure_name(f["engine"], model), mesh, section, supports,
                                        process=process, **options)
    if process is None:
        stop_signals.retake()  # the engine's PETSc took this process's signals
    return structure


def history_reporter(summary, out, timers, progress, sag_name: str = "mid-span sag", store=None, line=None,
                     sag_key: str = "sag_mid_m"):
    """The loop's on_iteration: the history into summary.json (written at once, so a stopped
    run keeps it) and one progress line per iteration. A belt scene's by default (its history
    at summary['history'], a line with the sag, history key ``sag_key``); ``store(history)`` puts it elsewhere in the
    summary and ``line(last entry)`` words the line otherwise (the plate's, per element type)."""
    from ..progress import percent
    from ..reports.results import write_summary

    def belt_line(h):
        return (f"iteration {h['iteration']}: load {-h['total_force_N'][2]:.1f} N, {sag_name} "
                f"{1e3 * h[sag_key]:.2f} mm, residual u {percent(h['residual_displacement'])}, load field "
                f"{percent(h['residual_load'])} (noise {percent(h['noise_displacement'])} / "
                f"{percent(h['noise_load'])}), lost {100 * h['lost_fraction']:.3f} %")

    def on_iteration(history):
        if store is None:
            summary["history"] = history
        else:
            store(history)
        summary["wall_time_s"] = timers.report()
        write_summary(out, summary)
        progress.say((line or belt_line)(history[-1]))
    return on_iteration


def settled_dem(case, problem, scene, out: Path, progress, timers, wall):
    """The DEM engine started on ``wall`` with the scene's particles poured and settled for
    dem.settle_time; closed again if that fails, else the caller closes it (close_dem)."""
    dem = problem.dem = make_dem(case, scene, out, progress)
    try:
        with timers.phase("dem"):
            dem.start(wall)
            progress.begin("pour and settle", case["dem"]["settle_time"])
            dem.advance(case["dem"]["settle_time"], "settle")
    except BaseException:
        close_dem(dem, timers)
        raise
    return dem


class SceneCheckpoints:
    """A scene's side of the checkpoints (coupler/run/checkpoint.py), so that every scene resumes:
    the loop's on_checkpoint (the DEM restart and the loop's state at the top of every iteration,
    with the scene's own entries) and, for a resumed run, the DEM continued on the wall its
    checkpoint was written on. ``resume``: the checkpoint a resumed run starts from, else None."""

    def __init__(self, case, out: Path, timers, resume: dict | None = None):
        self.store, self.timers, self.resume = Checkpoints(out, case.source.path), timers, resume

    @property
    def state(self):
        """The loop's LoopState to continue from (None: a fresh run)."""
        return self.resume["loop"] if self.resume else None

    @property
    def scene(self) -> dict:
        """The scene's entries saved with the checkpoint ({} for a fresh run)."""
        return self.resume["scene"] if self.resume else {}

    def saver(self, dem, scene_state):
        """on_checkpoint for FixedPointLoop: ``scene_state()`` gives the scene's entries then."""
        def save(loop_state):
            with self.timers.phase("io"):
                return self.store.save(loop_state, dem, scene_state())
        return save

    def resume_on(self, dem, problem, wall0, progress, surface_velocity=None):
        """Start ``dem`` from the checkpoint's restart on the wall of its iteration (``wall0`` when
        that was the undeformed one, else the same facets rebuilt); returns those facets."""
        st = self.state
        facets = wall0 if not np.any(st.u_wall) else problem.wall(
            st.u_wall, f"the checkpointed wall of iteration {st.iteration}")
        dem.resume(self.resume["dem"], facets, surface_velocity=surface_velocity)
        progress.say(f"resumed at iteration {st.iteration} from {self.resume['dem'].restart}")
        return facets

    def resumed_dem(self, case, problem, scene, out: Path, progress, wall0, surface_velocity=None):
        """(DEM engine, facets): a new engine, resumed (resume_on); closed again if that fails."""
        dem = problem.dem = make_dem(case, scene, out, progress)
        try:
            with self.timers.phase("dem"):
                facets = self.resume_on(dem, problem, wall0, progress, surface_velocity)
        except BaseException:
            close_dem(dem, self.timers)
            raise
        return dem, facets


def run_loop_on_bed(problem, dem, model, settings, timers, progress, on_iteration, ckpt, summary, started, facets):
    """The shared loop on a bed counted from summary['dem']['particles_at_start'] (the rig's, the pipe's, the
    pouch's), each checkpoint keeping the summary['dem'] entries ``started``, which a resumed run takes back
    from its checkpoint first; returns the loop's result."""
    if ckpt.resume is not None:
        summary["dem"].update(ckpt.scene["dem_summary"])
    loop = FixedPointLoop(problem, dem, model, settings, timers, progress, on_iteration=on_iteration,
                          lost_reference=summary["dem"]["particles_at_start"],
                          on_checkpoint=ckpt.saver(dem, lambda: {"dem_summary": {
                              k: summary["dem"][k] for k in started}}))
    return loop.run(facets, resume=ckpt.state)


def close_dem(dem, timers):
    """Stop the DEM engine; the time it spent reading force dumps counts as I/O, not DEM."""
    dem.close()
    timers.seconds["dem"] -= dem.parse_time
    timers.seconds["io"] += dem.parse_time


def record_loop(summary, res, mode=None):
    """The loop's verdict and history into ``summary`` (summary.json's top level, or the
    plate's entry of one element type; ``mode`` where the scene names it)."""
    summary.update({"converged": res.converged, "ended_by": res.ended_by, "iterations": len(res.history),
                    **({"mode": mode} if mode is not None else {}), "accelerator": res.accelerator,
                    "history": res.history})


def loop_settings(case, radius, **extra) -> LoopSettings:
    """The loop's settings from the case's shared sections, the guards' advice the scene's (Scene.spill_advice,
    Scene.load_key); ``extra``: the scene's own (self-weight, belt speed, steady signals)."""
    from . import registry

    d, cp = case["dem"], case["coupling"]
    scene = registry()[case["case"]["kind"]]
    return LoopSettings(max_iterations=cp["max_iterations"], tolerance_displacement=cp["tolerance_displacement"],
                        tolerance_load=cp["tolerance_load"], relaxation=cp["relaxation"],
                        relaxation_factor=cp["relaxation_factor"], average_time=d["average_time"],
                        sample_interval=d["sample_interval"], relax_time=d["relax_time"],
                        swap_relax_time=d["relax_time"] / 4, max_jump=d["max_jump"], radius=radius,
                        mode=cp["mode"], lost_fraction_limit=d["lost_fraction_limit"],
                        spill_fraction_limit=d["spill_fraction_limit"], spill_advice=scene.spill_advice,
                        load_key=scene.load_key,
                        steady_wait_windows=d["steady_wait_windows"],
                        target_error=d["target_error"], max_average_time=d["max_average_time"],
                        # 'contact' samples the contacts over one more window per iteration
                        extra_window=d["average_time"] if case["transfer"]["method"] == "contact" else 0.0,
                        **extra)


class ShellWallProblem:
    """The DEM wall is the shell's carrying surface (mid-surface + offset along the normal);
    loads go back to the shell's nodes by ``transfer.method``. ``observe`` adds a scene's
    own entries to each iteration's history; ``guard`` (optional) judges each iteration's
    solution against the scene's run-time edges and raises StabilityError past one. Only the
    loop's solutions are guarded: the per-sample solves of a window (its error bars) are
    measured, not judged — one noisy sample must not stop a finished run."""

    def __init__(self, case, mesh, scene, timers, offset: float, observe=None, hint: str = "", guard=None):
        self.case, self.mesh, self.scene, self.timers = case, mesh, scene, timers
        self.dem = None  # set once the DEM engine runs ('contact' transfer samples it)
        self._operator = (None, None)  # (facets, its facet-to-node operator): built once per wall
        self.nodes = mesh.nodes
        self.offset, self.hint = offset, hint
        self._observe, self._guard = observe, guard
        self._reference = None  # the undeformed wall: every displaced wall is judged against it
        self._mid = None  # the undeformed mid-surface's facets (the offset's base)
        self._seam = []  # vertex pairs that are one point of the periodic seam
        self.seam_closed_m = 0.0  # the largest gap between the FE belt's two ends that a wall closed

    def wall(self, u, label: str):
        """The DEM wall of displacement ``u`` (None: undeformed), refused before the DEM
        engine reads it when it is not a wall the engine reads unaltered.

        The displaced wall is the undeformed carrying surface moved with the mid-surface:
        each vertex by the displacement of its mid-surface point, the offset (thickness/2)
        kept along the undeformed normal. Turning the offset with the shell's rotation theta
        would move the surface by (h/2) theta along itself and (h/2) theta^2 / 2 across it,
        which the particles cannot see — but at a concave fold narrower than the offset (the
        roll gap: 5 mm elements under a 6.5 mm offset) re-offsetting along deformed normals
        squeezed facets to half their shape (corpus case c02, a 13 mm steel-cord belt)."""
        tr, scene = self.case["transfer"], self.scene
        if self._reference is None:
            ref = facets_from_mesh(self.mesh, split=tr["split"], offset=self.offset)
            self._mid = facets_from_mesh(self.mesh, split=tr["split"])
            # the undeformed nodes' own coordinates along a periodic axis (the offset's normal
            # has round-off there: 1e-17 m outside the box is outside)
            self._reference = keep_in_period(ref, self._mid, scene)
            validate(self._reference, scene.box, f"{self.hint}the undeformed wall")
            self._seam = seam_pairs(self._reference, scene.box, scene.periodic)
        if u is None:
            return self._reference
        moved = facets_from_mesh(self.mesh.displaced(self.wall_displacement(u)), split=tr["split"],
                                 reference=self.mesh)
        # (nothing moves along a periodic axis: wall_displacement dropped it, the offset is the reference's)
        fac = replace(self._reference, vertices=self._reference.vertices + (moved.vertices - self._mid.vertices))
        self.seam_closed_m = max(self.seam_closed_m, close_seam(fac, self._seam))
        # judged against the undeformed wall first (its message says where and what to change),
        # then by the engine's own rules (duplicates, its node precision)
        bad = check_wall(fac, self._reference, scene.box, scene.periodic, scene.material.radius)
        if bad is not None:
            raise MeshError(wall_refusal(bad, f"{self.hint}{label}", u, mesh_keys(self.case)))
        validate(fac, scene.box, f"{self.hint}{label}")
        return fac

    def wall_displacement(self, u):
        """The displacement the wall takes (keep_in_period): none along a periodic axis."""
        per = [ax for ax, p in enumerate(getattr(self.scene, "periodic", ()) or ()) if p]
        if not per:
            return u
        u = np.array(u, dtype=float, copy=True)
        u[:, per] = 0.0
        return u

    def nodal_forces(self, forces, facets):
        if self.case["transfer"]["method"] == "contact":
            return nodal_forces(self.dem, self.mesh, facets, forces, "contact", self.case["dem"], self.timers)
        return self.linear_nodal_forces(forces.mean, facets)

    def linear_nodal_forces(self, facet_forces, facets):
        """The facet-to-node map of the method (consistent for 'contact', which needs
        contact points), built once per wall: the mean, the half-window means and every
        sample of a window go through the same operator."""
        if self._operator[0] is not facets:
            m = self.case["transfer"]["method"]
            self._operator = (facets, transfer.build_operator(self.mesh, facets, "consistent" if m == "contact" else m))
        return self._operator[1].apply(facet_forces)

    def observe(self, solution) -> dict:
        if self._guard:
            self._guard(solution)
        return self.measure(solution)

    def measure(self, solution) -> dict:
        return self._observe(solution) if self._observe else {}

    def output_series(self, forces, facets, structure, self_weight: bool) -> dict:
        """Each scalar output of ``observe`` per force sample of the window (bearing loads
        flattened to their names): what a target error is judged on."""
        from ..statistics import uncertainty

        def flat(sol):
            out = {}
            for k, v in self.measure(sol).items():
                if isinstance(v, dict):
                    out.update({kk: vv for kk, vv in v.items() if np.ndim(vv) == 0})
                elif np.ndim(v) == 0:
                    out[k] = v
            return out

        return uncertainty.per_sample(self, structure, forces, facets, self_weight, flat)


def nodal_forces(dem, mesh, fac, ff, method, d, timers):
    """Nodal forces by `method`; 'contact' samples the contacts over one more window."""
    if method != "contact":
        return transfer.nodal_forces(mesh, fac, ff.mean, method=method)
    with timers.phase("dem"):
        cs = dem.average_contacts(d["average_time"], d["sample_interval"])
    return transfer.nodal_forces(mesh, fac, method="contact",
                                 contacts=transfer.Contacts(cs.facet, cs.point, cs.force))



def load_tables(mesh, res) -> list:
    """The bulk's load on the belt from the last window, as files a user opens: nodal_forces.csv (as the
    FE model got it: for FE-only studies of the same load, in this tool or another) and element_loads.csv
    (per element: its facets' forces summed, over its wall area as traction, pressure and shear:
    coupler/transfer/element_loads.py)."""
    F = res.nodal_forces
    x = mesh.nodes
    e = element_loads(res.facets, res.facet_forces.mean)
    t = e.traction
    return [Table("nodal_forces.csv", {"x": x[:, 0], "y": x[:, 1], "z": x[:, 2], "Fx": F[:, 0], "Fy": F[:, 1],
                                       "Fz": F[:, 2]},
                  {"x": "m", "y": "m", "z": "m", "Fx": "N", "Fy": "N", "Fz": "N"}),
            Table("element_loads.csv", {"element": e.element, "x": e.centroid[:, 0], "y": e.centroid[:, 1],
                                        "z": e.centroid[:, 2], "area": e.area, "Fx": e.force[:, 0],
                                        "Fy": e.force[:, 1], "Fz": e.force[:, 2], "tx": t[:, 0], "ty": t[:, 1],
                                        "tz": t[:, 2], "pressure": e.pressure, "shear": e.shear},
                  {"element": "", "x": "m", "y": "m", "z": "m", "area": "m2", "Fx": "N", "Fy": "N", "Fz": "N",
                   "tx": "Pa", "ty": "Pa", "tz": "Pa", "pressure": "Pa", "shear": "Pa"})]
