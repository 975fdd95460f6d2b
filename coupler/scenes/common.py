"""Steps every scene shares: the engines from the registry, the loop's settings from the
case, and a shell-wall problem (carrying surface of a displaced shell mesh as the DEM
wall, facet forces to nodal forces by the chosen transfer method)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from adapters import registry
from meshes.facets import FacetError, facets_from_mesh, validate_facets

from .. import transfer
from ..coupling.fixed_point import LoopSettings
from ..errors import MeshError


def keep_in_period(fac, scene):
    """A periodic DEM box is the plate itself: in-plane shell displacements (nm, from
    friction) would push edge vertices out of it, so they are clipped to the period."""
    for ax, per in enumerate(scene.periodic):
        if per:
            np.clip(fac.vertices[:, :, ax], scene.box[ax, 0], scene.box[ax, 1], out=fac.vertices[:, :, ax])
    return fac


def validate(fac, box, path_hint):
    try:
        validate_facets(fac, box=box)
    except FacetError as exc:
        raise MeshError(f"the belt STL for {path_hint} would be altered by the DEM engine: {exc}") from None


def make_dem(case, scene, out: Path, progress):
    d = case["dem"]
    return registry.make_dem(d["engine"], Path(out) / "dem", scene, executable=d["executable"], ranks=d["ranks"],
                             launcher=d["launcher"], launcher_args=d["launcher_args"],
                             progress=progress.update, silence_timeout=d["silence_timeout"])


def history_reporter(summary, out, timers, progress, sag_name: str = "mid-span sag"):
    """The loop's on_iteration for a belt scene: the history into summary.json (written at
    once, so a stopped run keeps it) and one progress line per iteration."""
    from ..progress import percent
    from ..results import write_summary

    def on_iteration(history):
        summary["history"] = history
        summary["wall_time_s"] = timers.report()
        write_summary(out, summary)
        h = history[-1]
        progress.say(f"iteration {h['iteration']}: load {-h['total_force_N'][2]:.1f} N, {sag_name} "
                     f"{1e3 * h['sag_mid_m']:.2f} mm, residual u {percent(h['residual_displacement'])}, load field "
                     f"{percent(h['residual_load'])} (noise {percent(h['noise_displacement'])} / "
                     f"{percent(h['noise_load'])}), lost {100 * h['lost_fraction']:.3f} %")
    return on_iteration


def close_dem(dem, timers):
    """Stop the DEM engine; the time it spent reading force dumps counts as I/O, not DEM."""
    dem.close()
    timers.seconds["dem"] -= dem.parse_time
    timers.seconds["io"] += dem.parse_time


def record_loop(summary, res, mode):
    """The loop's verdict and history into summary.json's top level."""
    summary.update({"converged": res.converged, "ended_by": res.ended_by, "iterations": len(res.history),
                    "mode": mode, "accelerator": res.accelerator, "history": res.history})


def loop_settings(case, radius, **extra) -> LoopSettings:
    d, cp = case["dem"], case["coupling"]
    return LoopSettings(max_iterations=cp["max_iterations"], tolerance_displacement=cp["tolerance_displacement"],
                        tolerance_load=cp["tolerance_load"], relaxation=cp["relaxation"],
                        relaxation_factor=cp["relaxation_factor"], average_time=d["average_time"],
                        sample_interval=d["sample_interval"], relax_time=d["relax_time"],
                        swap_relax_time=d["relax_time"] / 4, max_jump=d["max_jump"], radius=radius,
                        mode=cp["mode"], lost_fraction_limit=d["lost_fraction_limit"],
                        spill_fraction_limit=d["spill_fraction_limit"],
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

    def wall(self, u, label: str):
        tr, scene = self.case["transfer"], self.scene
        mesh = self.mesh if u is None else self.mesh.displaced(u)
        fac = keep_in_period(facets_from_mesh(mesh, split=tr["split"], offset=self.offset), scene)
        validate(fac, scene.box, f"{self.hint}{label}")
        return fac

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
        from .. import uncertainty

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
