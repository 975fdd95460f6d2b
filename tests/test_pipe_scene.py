"""The pipe conveyor scene (coupler/scenes/pipe/): `coupler check` refuses impossible pipes with
a one-paragraph error naming the key and what is allowed (no engine starts), and the geometry
behind the roll rule."""
import contextlib
import io
import math

import pytest

from conftest import ROOT
from coupler.cli import main
from coupler.scenes.pipe import dem, schema
from coupler.case.case import sections
from test_hostile_inputs import HOSTILE, answer, refused_answer

QUICK = ROOT / "cases" / "pipe_quick"


def check(tmp_path, changes: dict):
    """`coupler check` of cases/pipe_quick with ``changes`` {'sec.key': value}: (exit code, message)."""
    return answer(tmp_path, None, changes, base_text=(QUICK / "case.toml").read_text())


def refused(tmp_path, changes, key, *words):
    return refused_answer(tmp_path, (QUICK / "case.toml").read_text(), changes, key, *words)


def test_the_quick_and_full_cases_pass_check(tmp_path):
    for case in ("pipe_quick", "pipe"):
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(["check", str(ROOT / "cases" / case)])
        assert code == 0, err.getvalue()


CIRC = math.pi * (0.25 + 0.0112)  # the mid-surface's circumference: D = 250 mm inside, EP800/4 t = 11.2 mm


@pytest.mark.parametrize("width,why", [(0.7, "no overlap"), (CIRC, "no overlap"),
                                       (2 * CIRC + 0.01, "longer than the circumference")])
def test_an_overlap_that_is_none_or_longer_than_the_circumference_is_refused(tmp_path, width, why):
    refused(tmp_path, {"belt.width": width}, "belt.width", why, f"{CIRC:.4g}", f"{2 * CIRC:.4g}")


@pytest.mark.parametrize("fill", [1.2, -0.1, 0.0])
def test_a_fill_outside_0_to_1_is_refused(tmp_path, fill):
    refused(tmp_path, {"bulk.fill_ratio": fill}, "bulk.fill_ratio", "<= 1")


def test_a_fill_denser_than_spheres_pack_is_refused(tmp_path):
    refused(tmp_path, {"bulk.fill_ratio": 1.0, "bulk.bulk_density": 2000.0}, "bulk.fill_ratio", "random close packing")


def test_rolls_that_collide_or_cannot_close_the_hexagon_are_refused(tmp_path):
    s = (0.25 + 2 * 0.0112) / math.sqrt(3)  # EP800/4: t = 11.2 mm
    refused(tmp_path, {"pipe.roll_length": 1.01 * s}, "pipe.roll_length", "collide", f"{s:.4g}")
    refused(tmp_path, {"pipe.roll_length": 0.49 * s}, "pipe.roll_length", "close the hexagon", f"{s / 2:.4g}")
    assert check(tmp_path, {"pipe.roll_length": 0.99 * s})[0] == 0


def test_particles_too_large_for_the_pipe_are_refused(tmp_path):
    # D = 0.25 m: the largest lump 0.0833 m, r <= 0.04167 m
    refused(tmp_path, {"bulk.radius": 0.042}, "bulk.radius", "too large", "0.04167")
    assert check(tmp_path, {"bulk.radius": 0.041, "dem.timestep": 4e-4})[0] == 0


def test_too_few_elements_across_the_overlap_are_refused(tmp_path):
    # a 49 mm overlap under 34 mm elements: fewer than 2 across it
    refused(tmp_path, {"belt.width": 0.87, "pipe.n_circ": 24}, "pipe.n_circ", "overlap", "at least 34")
    assert check(tmp_path, {"belt.width": 0.87, "pipe.n_circ": 34})[0] == 0


def test_other_refusals(tmp_path):
    refused(tmp_path, {"pipe.element_size": 0.3}, "pipe.element_size", "quarter of the pitch")
    refused(tmp_path, {"pipe.station_layer": 0.6}, "pipe.station_layer", "half the pitch")
    refused(tmp_path, {"bulk.bulk_density": 2700.0}, "bulk.bulk_density", "particle density")
    refused(tmp_path, {"belt.thickness": 0.07, "belt_section.preset": "EP800/4"}, "belt.thickness")
    refused(tmp_path, {"bulk.seed": 10002}, "bulk.seed", "prime")
    refused(tmp_path, {"pipe.overlap_model": "glued"}, "pipe.overlap_model", "'sliding'")


def test_every_key_has_its_unit_and_range_printed(tmp_path):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["keys", "pipe_conveyor"]) == 0
    text = out.getvalue()
    for key in ("diameter", "roll_length", "hexagon_offset_deg", "n_circ", "overlap_model", "fill_ratio",
                "fill_passes", "accelerate_time", "tension", "speed"):
        assert f"  {key}:" in text, key
    assert "in m; required" in text and "in N; required" in text


def test_roll_rule_geometry():
    """Two adjacent rolls of length s (the hexagon side) just touch at the corner, whatever their
    diameter: their outlines' inner corners meet on the bisector of the two roll axes."""
    rho = 0.13
    for R in (0.03, 0.06, 0.1):
        s = schema.hexagon_side(2 * rho, 0.0)
        d = rho + R  # the roll axes' distance from the pipe axis
        e = d / math.sqrt(3) - s / 2  # roll end to the corner of the axes' hexagon
        assert e * math.sin(math.radians(60)) - R * math.cos(math.radians(60)) == pytest.approx(0.0, abs=1e-12)


def test_fill_geometry():
    R = 0.12
    assert dem.segment_height(0.5, R) == pytest.approx(R, rel=1e-9)
    assert dem.segment_height(1.0, R) == pytest.approx(2 * R, rel=1e-6)
    h = dem.segment_height(0.75, R)
    phi = 2 * math.acos(1 - h / R)
    assert (phi - math.sin(phi)) / (2 * math.pi) == pytest.approx(0.75, rel=1e-9)


def test_hostile_values_of_the_scene_keys_get_an_answer_not_a_traceback(tmp_path):
    """The hostile corpus (tests/test_hostile_inputs.py) on this scene's own sections."""
    for sec in ("belt", "pipe", "bulk"):
        for k in sections("pipe_conveyor")[sec].keys:
            for v in HOSTILE:
                code, msg = check(tmp_path, {f"{sec}.{k}": v})
                assert code in (0, 2), (sec, k, v)
                if code == 2:
                    assert msg.startswith("error:") and "Traceback" not in msg and "\n" not in msg, (sec, k, v, msg)


def _scene(**kw):
    import numpy as np

    from adapters.interfaces import DemMaterial, DemScene

    mat = DemMaterial(0.01, 2650.0, 1e7, 0.25, 0.4, 0.5, 0.0)
    return DemScene(np.array([[0.0, 2.0], [-0.2, 0.2], [-0.2, 0.2]]), mat, 1e-4,
                    fill_region=np.array([[0.0, 2.0], [-0.1, 0.1], [-0.1, 0.1]]), fill_count=500,
                    periodic=(True, False, False), **kw)


def test_the_pour_into_a_cylinder_and_its_top_ups():
    """The DEM side's generic pour (adapters/liggghts_scripts.py): a cylinder region along x,
    top-ups to a target count with seeds that differ from every seed of the first pour."""
    import numpy as np

    from adapters import liggghts_scripts as S
    from coupler.case.sections import is_prime

    sc = _scene(fill_cylinder=(0, (0.0, 0.01), 0.09), fill_passes=3, fill_pass_time=0.3)
    pour = S.pour(sc)
    assert pour[0] == "region fill cylinder x 0 0.01 0.09 0 2 units box"
    assert pour[-1].endswith("particles_in_region 500 region fill") and "all_in no" in pour[-1]
    box = S.pour(_scene())[0]
    assert box.startswith("region fill block 0 2 -0.1 0.1 -0.1 0.1")
    pts = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.099], [1.0, 0.0, -0.081], [2.5, 0.0, 0.0], [0.5, 0.09, 0.05]])
    assert S.in_fill_region(sc, pts).tolist() == [True, True, False, False, False]
    assert S.in_fill_region(_scene(), pts).tolist() == [True, True, True, False, True]
    seeds = set()
    pour_seeds = {int(w) for ln in pour for w in ln.split() if w.isdigit() and int(w) > 10000}
    for k in (1, 2):
        lines = S.top_up(sc, k, 321)
        assert lines[0] == "unfix ins" and lines[1].endswith("particles_in_region 321 region fill")
        seed = int(lines[1].split("seed ")[1].split()[0])
        assert is_prime(seed) and seed > 10000 and seed not in pour_seeds | seeds
        seeds.add(seed)


# ---------------------------------------------------------------- the quick pipe with real LIGGGHTS and DOLFINx


@pytest.fixture(scope="module")
def quick_pipe(tmp_path_factory):
    from conftest import module_run

    return module_run(tmp_path_factory, QUICK, "pipe_quick")


def test_the_rolls_carry_belt_and_bulk_and_the_pipe_is_filled(quick_pipe):
    out, s = quick_pipe
    m = s["metrics"]
    assert s["status"] == "done" and s["kind"] == "pipe_conveyor"
    # Vertical equilibrium per pitch: the FE reactions balance the nodal loads and the self-weight exactly
    # (test below); the wall force is the bed's weight in the long-time mean only, and this coarse bed tumbles:
    # one 1 s window's mean carries a standard error of ~1.5 % (measured: +1.7 % +- 1.5 %; the conveyor's
    # steady bed 0.06-0.09 %). 1 %, or 3 standard errors of the window where they are larger.
    err, se = m["vertical_balance_error"], m["vertical_balance_error_se"]
    assert se is not None and abs(err) <= max(0.01, 3 * se), (err, se)
    # the pours put in what the filling ratio asks (the insertion is counted, not sampled)
    assert s["dem"]["particles_inserted"] >= 0.99 * s["dem"]["particles_requested"]
    assert m["fill_ratio_in_pipe"] == pytest.approx(m["fill_ratio_asked"], rel=0.01)
    # the empty belt presses on its rolls (the forming prestress), the bulk adds to the bottom roll
    c0, c = m["roll_contact_empty_N"], m["roll_contact_N"]
    assert all(v >= 0.0 for v in list(c0.values()) + list(c.values()))
    assert c["s1_r0"] > c0["s1_r0"] > 0.0
    head = (out / "roll_forces.csv").read_text().splitlines()[0]
    assert head == "station,roll,angle [degree],empty [N],loaded [N],loaded_se [N]"
    assert m["vertical_per_station_N"].keys() == {"station_0", "station_1"}
    for f in ("pipe.txt", "summary.json", "nodal_forces.csv", "element_loads.csv", "belt.xdmf", "roll_forces.png"):
        assert (out / f).is_file(), f


def test_the_fe_rolls_balance_the_loads_they_were_given(quick_pipe):
    # the supports' reactions balance the loads to round-off (1e-6 is far above it); with every station node on
    # a roll and the axial hold left out, the bulk's drag along x met no support and 0.94 % of the load went missing
    assert abs(quick_pipe[1]["metrics"]["fe_balance_error"]) < 1e-6


def _quick_case(**pipe):
    from coupler.case.case import load_case

    case = load_case(QUICK)
    return case.replace(pipe=pipe) if pipe else case


def test_the_rolls_and_lines_the_report_reads():
    """Geometry only (no engine): each station node on exactly one roll, the mirror pairs of the hexagon,
    the bottom line."""
    import numpy as np

    from coupler.scenes.pipe import mesh, report, run

    pm = mesh.mesh_of(_quick_case())
    nodes = [n for n, _ in mesh.roll_nodes(pm)]
    allnodes = np.concatenate(nodes)
    assert len(np.unique(allnodes)) == len(allnodes)  # no node on two rolls
    assert set(allnodes) == set(np.concatenate([r.nodes for r in pm.rolls]))
    assert report.mirror_pairs(pm) == [(1, 5), (2, 4)]  # -30 <-> 210 deg, 30 <-> 150 deg
    assert report.mirror_pairs(mesh.mesh_of(_quick_case(hexagon_offset_deg=10.0))) == []
    bl = report.bottom_line(pm)
    X = pm.mesh.nodes[bl]
    assert np.all(np.diff(X[:, 0]) > 0) and np.allclose(X[:, 1], 0.0, atol=1e-12) and np.all(X[:, 2] < 0)
    for mu in (0.0, 0.35):  # the running belt (frictionless rolls, the turn held at one node) and at rest
        sup = run.supports(_quick_case(roll_friction=mu), pm)
        held = [s for s in sup if s.components in ((0,), (0, 1))]
        nodes = np.concatenate([s.nodes for s in held])
        assert len(nodes) > 0 and not np.isin(nodes, allnodes).any()  # u_x held off the rolls, next to the station
        assert len(np.unique(pm.mesh.nodes[nodes, 0])) == 1
        turn = [s for s in held if s.components == (0, 1)]
        if mu:
            assert not turn  # the rolls' friction holds the turn
        else:
            assert len(turn) == 1 and list(turn[0].nodes) == [mesh.twist_hold(pm)]
            assert pm.mesh.nodes[mesh.twist_hold(pm), 2] == pm.mesh.nodes[nodes, 2].min()  # the bottom


def test_the_overlap_model_decides_what_the_empty_belt_presses_on_its_rolls():
    """FE only (DOLFINx): with the overlap welded the top roll lifts off, as the ring's closed form says
    (coupler/scenes/pipe/ring.py, welded: 411/324/775/0/736/364 N/m on the default pipe — not zero: the
    welded overlap is a stiffer arc of the ring, docs/pipe-conveyor.md); with the layers sliding the forming
    moment opens the ring against every roll."""
    import numpy as np

    from coupler.scenes.pipe import report, run

    out = {}
    for model in ("welded", "sliding"):
        pm, fe = run.build_model(_quick_case(overlap_model=model))
        sol = fe.solve(np.zeros_like(pm.mesh.nodes), self_weight=True)
        o = report.outputs(pm, sol)
        w = -fe.weight[2]
        assert o["vertical_N"]["cell"] == pytest.approx(w, rel=1e-6)  # the reactions balance the weight
        out[model] = o["contact_N"]
    welded, sliding = out["welded"], out["sliding"]
    for s in (0, 1):
        assert welded[f"s{s}_r3"] <= 1e-6 * w  # the top roll: nothing to carry
        assert all(sliding[f"s{s}_r{k}"] > 0.1 * w / 12 for k in range(6))
    # the forming pushes: measured 8 x the welded belt's contact forces at station 1 of pipe_quick (1443 N against
    # 177 N, frictionless rolls; 3.5 x with mu = 0.35)
    assert sum(sliding.values()) > 2 * sum(welded.values())


def test_the_layered_welded_belt_formed_freely_presses_its_upper_side_rolls(monkeypatch):
    """FE only (DOLFINx), the welded EP800/4 belt at 0.1 m pitch (stations nearly a line support): formed without
    membrane force (run.forming_strain) it presses the 30 and 150 degree rolls (measured 72 and 62 N/m against
    a weight of 126 N/m); with the curvature alone (e0 = 0: bent about its mid-surface, B k0 = 21.9 kN/m round
    the pipe released by the solve) it shrinks off them (78, 48, 0, 0, 0, 48 N/m: its weight only;
    docs/pipe-conveyor.md, "The layered section")."""
    import numpy as np

    from coupler.scenes.pipe import report, run

    case = _quick_case(pitch=0.1, element_size=0.025, station_layer=None)
    upper = {}
    for free in (True, False):
        if not free:
            monkeypatch.setattr(run, "forming_strain", lambda section, k0: np.zeros_like(k0))
        pm, fe = run.build_model(case)
        o = report.outputs(pm, fe.solve(np.zeros_like(pm.mesh.nodes), self_weight=True))
        w = float(-fe.weight[2]) / (pm.n_spans * pm.pitch)  # N per metre of pipe
        upper[free] = np.array([o["contact_N"][f"s1_r{k}"] for k in (2, 4)]) / pm.pitch
    assert np.all(upper[True] > 0.25 * w)
    assert np.all(upper[False] <= 1e-6 * w)


def test_the_running_belts_rolls_push_along_their_normals_and_one_node_holds_the_turn():
    """FE only (DOLFINx), the sliding overlap: pipe.roll_friction = 0 (the running belt; a roll takes an axial
    force only through lateral creep, i.e. while the pipe turns) leaves every roll force along the roll's
    normal, and the moment that would turn the pipe about its axis is what the one holding node carries:
    the rolls' and the hold's moments about the axis balance the weight's (which has none about the axis
    through the centre only for a symmetric belt: the overlap is not). With mu = 0.35 the rolls' friction
    holds the turn and the node carries nothing about the axis."""
    import numpy as np

    from coupler.scenes.pipe import report, run

    for mu in (0.0, 0.35):
        pm, fe = run.build_model(_quick_case(overlap_model="sliding", roll_friction=mu))
        sol = fe.solve(np.zeros_like(pm.mesh.nodes), self_weight=True)
        o = report.outputs(pm, sol)
        w = float(-fe.weight[2])
        friction = np.array([r["friction_N"] for r in o["rolls"]])
        X = pm.mesh.nodes
        weight = fe.area_load(fe.weight / fe.area)  # the self-weight as nodal forces
        about_axis = lambda F: float(np.cross(X, F)[:, 0].sum())  # noqa: E731
        # statics to round-off (LU: 1e-12 of the forces; 1e-8 leaves room), arm the pipe's radius
        assert abs(about_axis(sol.reactions) + about_axis(weight)) < 1e-8 * w * pm.radius
        if mu:
            assert o["twist_hold_moment_Nm"] == 0.0 and np.abs(friction).max() > 1e-3 * w
        else:
            assert np.abs(friction).max() < 1e-8 * w  # no axial force on any roll
            # the sliding overlap is not mirror-symmetric (one edge presses, the other lifts): it drives a turn
            # (measured -10.4 N m on pipe_quick, 0.3 w R)
            assert abs(o["twist_hold_moment_Nm"]) > 0.01 * w * pm.radius


def _auto_quick_text(max_beds=2) -> str:
    """pipe_quick with case.fidelity = 'auto': the DEM's run control and the coupling left to the rules (the
    pours, the rank and, for the test's time, the beds pinned)."""
    import re

    t = (QUICK / "case.toml").read_text().replace('fidelity = "fixed"', 'fidelity = "auto"')
    t = t[:t.index("[dem]")] + f"[dem]\nfill_passes = 3\nranks = 1\nmax_beds = {max_beds}\n\n" + t[t.index("[transfer]"):]
    return re.sub(r"\[coupling\][^\[]*", "[coupling]\n\n", t)


def test_auto_fidelity_chooses_the_pipes_run_control_from_its_rules(tmp_path):
    """case.fidelity = 'auto' on a pipe: every DEM run-control key and the coupling mode chosen by a stated rule
    (coupler/scenes/pipe/fidelity.py), the values those rules give for pipe_quick."""
    import json

    from coupler.case.case import load_case
    from coupler.scenes.pipe.dem import pass_time

    (tmp_path / "case.toml").write_text(_auto_quick_text(max_beds=8).replace("max_beds = 8\n", ""))
    case = load_case(tmp_path)
    d = case["dem"]
    made = {c["key"]: c for c in case.fidelity_choices}
    transit = case["pipe"]["pitch"] * case["pipe"]["spans"] / case["belt"]["speed"]
    assert d["average_time"] == pytest.approx(transit) and d["accelerate_time"] == pytest.approx(max(0.5, transit))
    assert d["sample_interval"] == pytest.approx(d["average_time"] / 10)
    assert d["settle_time"] == pytest.approx(3 * pass_time(case) + 2 * pass_time(case) / 1.5, abs=0.005)
    assert d["beds"] == 2 and d["max_beds"] == 8 and case["coupling"]["mode"] == "two-way"
    assert all(made[k]["reason"] for k in ("dem.timestep", "dem.settle_time", "dem.beds", "coupling.mode"))
    json.dumps([dict(c) for c in case.fidelity_choices])  # what summary.json records


def test_independent_beds_of_the_pipe_combine_into_its_tables(tmp_path, cli):
    """Real engines: pipe_quick with case.fidelity = 'auto' (two beds side by side, one rank each; the beds not
    grown past two for the test's time): the top-level roll_forces.csv and pipe.txt are the beds' mean, every
    roll force's standard error includes the scatter between the beds (at least s / sqrt(N)), and the beds' own
    runs stay in their folders."""
    import csv
    import json

    import numpy as np

    case = tmp_path / "case"
    case.mkdir()
    (case / "case.toml").write_text(_auto_quick_text())
    res = cli(case)
    assert res.returncode == 0, res.stderr[-3000:]
    out = case / "results"
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "done" and s["beds"]["combined"] == 2
    assert s["fidelity"]["setting"] == "auto" and any(c["key"] == "dem.beds" for c in s["fidelity"]["choices"])
    beds = [json.loads((out / "beds" / f"bed_{i}" / "summary.json").read_text()) for i in (0, 1)]
    rows = {(int(r["station"]), int(r["roll"])): r for r in csv.DictReader(open(out / "roll_forces.csv"))}
    outs = s["beds"]["outputs"]
    for (st, k), r in rows.items():
        key = f"s{st}_r{k}"
        values = [b["metrics"]["roll_contact_N"][key] for b in beds]
        # the CSV keeps 9 significant digits of the combined summary: a relative rounding of at most 5e-9
        assert float(r["loaded [N]"]) == pytest.approx(np.mean(values), rel=1e-8, abs=1e-9)
        o = outs[f"metrics.roll_contact_N.{key}"]
        assert o["beds"] == 2 and o["se"] >= np.std(values, ddof=1) / np.sqrt(2) * (1 - 1e-9)
        assert float(r["loaded_se [N]"]) == pytest.approx(o["se"], rel=1e-8, abs=1e-9)
    assert "independent beds: 2 combined" in (out / "pipe.txt").read_text()
    assert "metrics.sag_mid_m" in outs and "metrics.twist_hold_moment_Nm" in outs


def test_a_killed_pipe_run_resumes_to_the_uninterrupted_numbers(quick_pipe, tmp_path):
    """A power cut (SIGKILL to the coupler and its LIGGGHTS) in the last iteration of the
    uninterrupted run; --resume continues from that iteration's checkpoint. One serial LIGGGHTS
    rank continued from its restart repeats the trajectory (measured identical to the last digit),
    so the tolerance is round-off (1e-9 relative), not the window's standard error."""
    from conftest import killed_and_resumed

    _, ref = quick_pipe
    last = ref["iterations"]
    s = killed_and_resumed(QUICK, tmp_path / "results", lambda d: d["loop"].iteration >= last)
    assert s["status"] == "done" and s["resumed"][-1]["from_iteration"] == last
    assert [h["iteration"] for h in s["history"]] == list(range(1, last + 1)) and s["ended_by"] == ref["ended_by"]
    for k in ("vertical_roll_load_per_pitch_N", "sag_mid_m", "ovality_mid", "twist_hold_moment_Nm"):
        assert s["metrics"][k] == pytest.approx(ref["metrics"][k], rel=1e-9), k
    assert s["metrics"]["roll_contact_N"] == pytest.approx(ref["metrics"]["roll_contact_N"], rel=1e-9)
    assert s["dem"]["particles_at_start"] == ref["dem"]["particles_at_start"]


def test_a_pipe_study_collects_the_pipe_s_own_outputs(quick_pipe, tmp_path):
    """A study of the pipe (its first run the real quick run's folder, the second not run): study.csv
    has the pipe's columns (sag, ovality, every roll's contact force with its SE, as the run names its
    rolls), not the conveyor's bearing loads; the page shows them, a chart is drawn against the axis."""
    from conftest import one_run_study

    out, s = quick_pipe
    rows, page = one_run_study(tmp_path / "study", QUICK, out, "belt.tension", [30.0e3, 35.0e3])
    first, second = rows
    m = s["metrics"]
    assert first["status"] == "done" and second["status"] == "not run"
    assert float(first["sag_mid [m]"]) == pytest.approx(m["sag_mid_m"], rel=1e-12)
    assert float(first["ovality_mid_se [-]"]) == pytest.approx(m["ovality_mid_se"], rel=1e-12)
    for k, v in m["roll_contact_N"].items():
        assert float(first[f"roll_contact_{k} [N]"]) == pytest.approx(v, rel=1e-12, abs=1e-12)
        assert float(first[f"roll_contact_{k}_se [N]"]) == pytest.approx(m["roll_contact_se_N"][k], rel=1e-12, abs=1e-12)
        assert second[f"roll_contact_{k} [N]"] == ""
    assert not any(c.startswith(("Fr2a", "flexure")) for c in first)
    assert "roll_contact_s0_r0 [N]" in page and f"{m['roll_contact_N']['s0_r0']:.1f}" in page
    assert (tmp_path / "study" / "study_belt.tension.png").stat().st_size > 10_000
