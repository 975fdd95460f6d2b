"""The pouch conveyor scene (coupler/scenes/pouch/): `coupler check` refuses impossible pouches with a
one-paragraph error; the FE belt formed from flat to the hanging belt's closed form; a reduced coupled
run with the real engines (LIGGGHTS and DOLFINx) that carries its bulk on its edge rollers."""
import numpy as np
import pytest

from conftest import ROOT
from coupler.case.case import sections
from test_hostile_inputs import HOSTILE, answer, refused_answer

QUICK = ROOT / "cases" / "pouch_quick"


def check(tmp_path, changes: dict):
    return answer(tmp_path, None, changes, base_text=(QUICK / "case.toml").read_text())


def refused(tmp_path, changes, key, *words):
    return refused_answer(tmp_path, (QUICK / "case.toml").read_text(), changes, key, *words)


def test_impossible_pouches_are_refused_naming_the_key(tmp_path):
    assert check(tmp_path, {})[0] == 0
    refused(tmp_path, {"pouch.spacing": 0.96}, "pouch.spacing", "hang between its edges")
    refused(tmp_path, {"bulk.cross_section": 0.5}, "bulk.cross_section", "overfilled")
    refused(tmp_path, {"bulk.radius": 0.07}, "bulk.radius", "too large to be poured")
    refused(tmp_path, {"pouch.roller_length": 0.25}, "pouch.roller_length", "2 x pouch.station_layer")
    refused(tmp_path, {"dem.settle_time": 1.0}, "dem.settle_time", "falls into the pouch")


def test_hostile_values_of_the_scene_keys_get_an_answer_not_a_traceback(tmp_path):
    for sec in ("pouch", "bulk"):
        for k in sections("pouch_conveyor")[sec].keys:
            for v in HOSTILE:
                code, msg = check(tmp_path, {f"{sec}.{k}": v})
                assert code in (0, 2), (sec, k, v)
                if code == 2:
                    assert msg.startswith("error:") and "Traceback" not in msg and "\n" not in msg, (sec, k, v, msg)


@pytest.fixture(scope="module")
def fe_pouch():
    from coupler.case.case import load_case
    from coupler.scenes.pouch.run import build_model, closed_form_load

    case = load_case(QUICK)
    case = case.replace(fe={"process": "in_process"})
    pm, model = build_model(case)
    return case, pm, model, closed_form_load(case, pm, model)


def test_the_formed_belt_pushes_its_edges_apart_as_a_flat_belt_would(fe_pouch):
    """Formed from flat to the pouch (the forming prestress M = D* k0), the belt alone, unloaded, wants to
    unbend: it pushes its edges outwards, so the rollers push back inwards (towards y = 0) -- a wrong sign of
    the reference curvature would pull them in. The forming prestress is self-equilibrated: no net force."""
    case, pm, model, _ = fe_pouch
    sol = model.solve()  # no load, no weight: the forming prestress alone
    R = sol.reactions
    for i in range(pm.n_spans + 1):
        left, right = R[pm.edge_nodes(i, "left"), 1].sum(), R[pm.edge_nodes(i, "right"), 1].sum()
        assert left > 0.0 > right, (i, left, right)
    assert np.abs(R.sum(axis=0)).max() < 1e-8 * np.abs(R).max()


def test_an_edge_force_outside_its_roller_pair_is_refused(fe_pouch):
    """The pouch's edge limit: a pair whose roller would pull lets the edge slip out (a narrow cone of 5 deg
    about the reference edge force, where the belt's bending turns the FE's edge force by more)."""
    from coupler.errors import StabilityError
    from coupler.scenes.pouch.report import outputs
    from coupler.scenes.pouch.run import slipping_out

    case, pm, model, F = fe_pouch
    o = outputs(case, pm, model.solve(F, self_weight=True))
    slipping_out(case, o, "the FE belt")  # 45 deg: every roller pushes
    narrow = case.replace(pouch={"roller_angle_deg": 5.0})
    with pytest.raises(StabilityError, match="slip out of its rollers.*pouch.roller_angle_deg"):
        slipping_out(narrow, outputs(narrow, pm, model.solve(F, self_weight=True)), "the FE belt")


def test_the_belt_under_the_closed_form_pressure_carries_it_on_its_edges(fe_pouch):
    """The FE alone under the closed form's bulk pressure and its own weight: the edges carry both to
    round-off (dead loads), the four edges of a station alike by symmetry (1e-6 of their force), and the
    nonlinear belt stays near the reference shape it was formed to (the closed form at this fill: the
    belt's bending moves it, by less than 2 % of the depth)."""
    case, pm, model, F = fe_pouch
    sol = model.solve(F, self_weight=True)
    from coupler.scenes.pouch.report import outputs

    o = outputs(case, pm, sol)
    weight = -F[:, 2].sum() - model.weight[2]
    assert o["vertical_N"]["cell"] == pytest.approx(weight, rel=1e-9)
    for s in range(pm.n_spans):
        left, right = o["edge_force_yz_N"][f"s{s}_left"], o["edge_force_yz_N"][f"s{s}_right"]
        assert left[1] == pytest.approx(right[1], rel=1e-6) and left[0] == pytest.approx(-right[0], rel=1e-6)
    assert abs(o["depth_mid_m"] - pm.reference.depth) < 0.02 * pm.reference.depth
    assert all(v > 0.0 for v in o["roller_N"].values())  # both rollers of every pair push


@pytest.fixture(scope="module")
def quick_pouch(tmp_path_factory):
    """A reduced cases/pouch_quick (a shorter window, no pictures or VTK): the real engines."""
    import tomllib

    from conftest import module_run
    from test_hostile_inputs import toml_text

    data = tomllib.loads((QUICK / "case.toml").read_text())
    data["dem"].update(average_time=0.6, sample_interval=0.1)
    data["coupling"]["max_iterations"] = 4
    data["output"] = {"plots": False, "vtk": False}
    case_dir = tmp_path_factory.mktemp("pouch_case")
    (case_dir / "case.toml").write_text(toml_text(data))
    return module_run(tmp_path_factory, case_dir, "pouch_quick")


def test_the_pouch_carries_belt_and_bulk_on_its_edge_rollers(quick_pouch):
    out, s = quick_pouch
    m = s["metrics"]
    assert s["kind"] == "pouch_conveyor" and s["status"] == "done", s.get("error")
    # vertical equilibrium per pitch: the edges against belt + the bulk's weight; the wall force is the bed's
    # weight in the mean only: 1 %, or 3 standard errors of the window where they are larger
    err, se = m["vertical_balance_error"], m["vertical_balance_error_se"]
    assert se is not None and abs(err) <= max(0.01, 3 * se), (err, se)
    assert abs(m["fe_balance_error"]) < 1e-6  # the FE's edges balance the loads it was given (round-off)
    assert m["cross_section_carried_m2"] == pytest.approx(m["cross_section_asked_m2"], rel=0.01)
    # every roller pushes, each with its standard error from the window's samples
    assert all(v > 0.0 for v in m["roller_N"].values()) and not m["rollers_pulling"]
    assert all(m["roller_se_N"][k] is not None and m["roller_se_N"][k] > 0.0 for k in m["roller_N"])
    # a symmetric pouch: the two edges of each station carry alike within max(3 %, 3 SE)
    for k, v in m["symmetry"].items():
        station = m["vertical_edge_load_per_pitch_N"] / 2
        assert abs(v["difference_N"]) <= max(0.03 * station, 3 * v["difference_se_N"]), (k, v)
    # the pouch hangs deeper between the stations than at them; its shape is written across at both
    assert m["depth_mid_m"] > m["depth_station_m"] > 0.0 and m["sag_mid_m"] > 0.0
    head = (out / "cross_section.csv").read_text().splitlines()[0]
    assert head.startswith("s [m],y_station [m],z_station [m],y_mid [m],z_mid [m]")
    # the force across peaks next to a station's rollers, which hold each edge over pouch.roller_length only
    mf = m["membrane_forces"]
    assert mf["n22_max_N_per_m"] > mf["n22_mid_span_max_N_per_m"] > 0.0, mf
    head = (out / "edge_rollers.csv").read_text().splitlines()[0]
    assert head == "station,side,roller,closed_form_load [N],loaded [N],loaded_se [N]"
    for f in ("pouch.txt", "summary.json", "nodal_forces.csv", "element_loads.csv", "report.html"):
        assert (out / f).is_file(), f


def test_auto_fidelity_chooses_the_pouchs_run_control(tmp_path):
    """fidelity = 'auto' on the quick pouch without its run-control keys: `coupler check` chooses them by the
    poured-bed rules (coupler/scenes/poured_bed.py), the pours a fall into the pouch apart, two beds to start."""
    import contextlib
    import io
    import re

    from coupler.cli import main

    drop = ("timestep", "settle_time", "average_time", "sample_interval", "max_jump", "relax_time", "accelerate_time",
            "max_iterations", "mode")
    text = (QUICK / "case.toml").read_text().replace('fidelity = "fixed"', 'fidelity = "auto"')
    (tmp_path / "case.toml").write_text("\n".join(line for line in text.splitlines()
                                                  if not re.match(rf"^({'|'.join(drop)}) =", line)))
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        assert main(["check", str(tmp_path)]) == 0, out.getvalue()
    said = out.getvalue()
    assert re.search(r"dem\.settle_time = [\d.]+ chosen: 3 pours [\d.]+ s apart \(1\.5 x the fall [\d.]+ s into the pouch\)",
                     said), said
    assert "dem.beds = 2 chosen" in said and "coupling.mode = 'two-way' chosen" in said


def test_top_ups_of_a_region_the_bed_has_fallen_out_of(tmp_path):
    """A pouch is poured from above: its bed falls out of the fill region, which each pass then finds empty
    (or already full: the last pass's insertion, made during the settling run, put the rest in). Real
    LIGGGHTS: the passes end with every particle inserted, no top-up asks 3.8 for 'particles_in_region 0'
    (its insert/pack aborts on that: the study's 0.04 m2 run died of it)."""
    from adapters.interfaces import DemMaterial, DemScene
    from adapters.liggghts_adapter import LiggghtsDEM
    from meshes.facets import facets_from_mesh
    from meshes.plate_geometry import plate_mesh

    mat = DemMaterial(0.01, 2650.0, 1e7, 0.25, 0.4, 0.5, 0.0)
    floor = facets_from_mesh(plate_mesh(0.4, 0.2, 0.05, "quad9"), "coarse")  # z = 0, under the fall
    # a thin region holds about 115 at the random insertion's 0.3: 115, 115, then 70 inserted, the last during the
    # third pass's settling, with the region empty again
    sc = DemScene(np.array([[0.0, 0.4], [0.0, 0.2], [-0.05, 0.3]]), mat, 1e-4, periodic=(True, True, False),
                  fill_region=np.array([[0.0, 0.4], [0.0, 0.2], [0.15, 0.17]]), fill_count=300, fill_passes=4,
                  fill_pass_time=0.25)
    dem = LiggghtsDEM(tmp_path, sc)
    try:
        dem.start(floor)
        dem.advance(1.2, "settle")
        assert dem.inserted == 300 and dem.atoms == 300
    finally:
        dem.close()
