"""How fine the belt's FE mesh must be: the reduced seed belt (ST2500, 10 kN, 1 m pitch)
under its self-weight plus the seed's bulk weight spread over the width (mass per area
raised by A rho_b / B), solved on meshes from coarse to fine. Prints the mid-span sag and
the middle station's radial roll loads against the finest mesh: what the element-size rule
of case.fidelity = 'auto' (coupler/scenes/conveyor/fidelity.py) rests on.

    .venv/bin/python benchmarks/mesh_convergence.py      (FE only, about 1 min)
"""
import copy
import sys
from pathlib import Path

import numpy as np

from case_runs import ROOT, write_rows

sys.path.insert(0, str(ROOT))

from coupler.baselines.bearing_loads import bearing_loads  # noqa: E402
from coupler.case.case import load_case  # noqa: E402
from coupler.scenes.conveyor.model import build_model  # noqa: E402
from coupler.scenes.conveyor.report import mid_sag  # noqa: E402

# (element size in the spans [m], refined layer at the idlers [m]; its elements are a quarter of it)
MESHES = [(0.2, 0.2), (0.1, 0.1), (0.05, 0.1), (0.05, 0.05), (0.025, 0.1), (0.025, 0.05), (0.0125, 0.05)]


def main(out: Path):
    base = load_case(ROOT / "cases" / "three_idlers_quick")
    b, m = base["belt"], base["bulk"]
    rows = []
    for h, layer in MESHES:
        case = copy.deepcopy(base)
        case["belt"].update(element_size=h, idler_layer=layer,
                            mass_per_area=b["mass_per_area"] + m["cross_section"] * m["bulk_density"] / b["width"])
        bm, model = build_model(case)
        sol = model.solve(np.zeros_like(bm.mesh.nodes), self_weight=True)
        mid = next(x for x in bearing_loads(sol.reactions, bm.mesh.nodes, bm.rolls) if x["station"] == bm.n_spans // 2)
        rows.append({"element_size_m": h, "idler_layer_m": layer, "dofs": model.n_dofs,
                     "sag_mm": 1e3 * mid_sag(bm.mesh, sol.u, b["pitch"]), "Fr1a": mid["Fr1a"], "Fr2a": mid["Fr2a"]})
    ref = rows[-1]
    for r in rows:
        r.update({k + "_error": r[k] / ref[k] - 1 for k in ("sag_mm", "Fr1a", "Fr2a")})
        print(f"h = {r['element_size_m']:6.4f} m, layer {r['idler_layer_m']:.3f} m ({r['dofs']:6d} dofs): sag "
              f"{r['sag_mm']:.3f} mm ({100 * r['sag_mm_error']:+.2f} %), Fr1a {r['Fr1a']:.2f} N "
              f"({100 * r['Fr1a_error']:+.2f} %), Fr2a {r['Fr2a']:.2f} N ({100 * r['Fr2a_error']:+.2f} %)")
    out.mkdir(parents=True, exist_ok=True)
    write_rows(out / "mesh_convergence.csv", rows)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs")
