"""Mesh convergence of the nonlinear belt on a troughed belt at large sag (FE alone).

The reduced seed conveyor's geometry (B 0.8 m, 30 deg three-roll sets, 0.315 m centre roll) on an
EP800/4 belt at 1.8 m pitch under the seed's uniform bulk load (0.07 m^2 x 1400 kg/m^3) and its
weight, belt.shell_model = 'nonlinear', at tensions that sag it 2-5 % of the pitch, on element
sizes 0.18, 0.09 and 0.045 m (the 0.1 m idler layers at 0.025 m). Prints per tension and mesh:
the mid-span sag, the centre and outer wing roll loads, Newton iterations and the solve's time;
and where the Newton iteration stops finding an equilibrium (the nonlinear shell's edge).
tests/test_nonlinear_trough_mesh.py runs the same belt (trough_case, solve_trough) on one span.

    .venv/bin/python benchmarks/nonlinear_trough_mesh.py      (about 6 min on 2 cores)
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from coupler.case.case import load_case  # noqa: E402
from coupler.errors import EngineError  # noqa: E402
from coupler.scenes.conveyor import model as conveyor_model  # noqa: E402
from coupler.scenes.conveyor.report import idler_loads, mid_sag  # noqa: E402

TENSIONS = (8e3, 4e3, 3e3, 2.5e3)  # N
SIZES = (0.18, 0.09, 0.045)  # m
G = 9.81  # m/s^2


def trough_case(tension: float, element_size: float, pitch: float = 1.8, spans: int = 2, shell_model="nonlinear",
                troughing_angle_deg: float = 30.0):
    """The quick case's trough (at ``troughing_angle_deg``) on an EP800/4 belt (17 kg/m^2) at ``pitch``, FE in
    this process."""
    base = load_case(ROOT / "cases" / "three_idlers_quick")
    return base.replace(belt={"pitch": pitch, "spans": spans, "mass_per_area": 17.0, "shell_model": shell_model,
                              "tension": tension, "element_size": element_size, "idler_layer": 0.1,
                              "troughing_angle_deg": troughing_angle_deg},
                        belt_section={"preset": "EP800/4"}, fe={"process": "in_process"})


def solve_trough(case, scales=(1.0,), linear: bool = False) -> list[dict]:
    """The belt under each of ``scales`` x (the seed's bulk spread evenly over the developed belt + its
    weight), in that order on one model (each Newton solve starts from the last one's equilibrium):
    per scale the sag (m), its ratio to the pitch, the middle station's roll loads (N), Newton
    iterations, dofs and seconds. ``linear``: the linearised shell's answers of the same model as well
    (key 'linear'). Raises EngineError where the Newton iteration finds no equilibrium."""
    b, m = case["belt"], case["bulk"]
    a = b["pitch"]
    t = time.perf_counter()
    bm, model = conveyor_model.build_model(case)
    # the bulk's weight per metre over the developed width and the belt's own, as one area load
    p = m["cross_section"] * m["bulk_density"] * G / (model.area / (a * b["spans"])) + b["mass_per_area"] * G

    def answer(sol):
        s = mid_sag(bm.mesh, sol.u, a)
        return {"sag": s, "sag_ratio": s / a, "loads": idler_loads(sol.reactions, bm.mesh.nodes, bm)}

    out = []
    try:
        for k in scales:
            f = model.area_load((0.0, 0.0, -k * p))
            sol = model.solve(f)
            r = {**answer(sol), "scale": k, "newton": sol.timings.get("newton_iterations"), "dofs": model.n_dofs,
                 "seconds": time.perf_counter() - t}
            if linear:
                r["linear"] = answer(model.solve_linear(f))
            out.append(r)
            t = time.perf_counter()
    finally:
        model.close()
    return out


def main() -> int:
    for T in TENSIONS:
        for h in SIZES:
            try:
                r = solve_trough(trough_case(T, h))[0]
            except EngineError as exc:
                print(f"T = {T / 1e3:.1f} kN, h = {h} m: no equilibrium ({str(exc)[:90]}...)", flush=True)
                break
            L = r["loads"]
            print(f"T = {T / 1e3:.1f} kN, h = {h} m, {r['dofs']} dofs: sag {1e3 * r['sag']:.2f} mm "
                  f"({100 * r['sag_ratio']:.2f} % of the pitch), Fr2a {L['Fr2a']:.1f} N, Fr1a {L['Fr1a']:.1f} N, "
                  f"Newton {r['newton']}, {r['seconds']:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
