"""report.html and the end-of-run charts ask the scene's plug-in (Scene.report_tables, charts, figures,
sag_history_key, history_of: coupler/scenes/__init__.py): each kind shows its own tables and sag, and no
kind gets another's (tests/test_structure.py keeps their names out of coupler/reports/)."""
import json

from coupler.reports import report_html, run_report

HISTORY = [{"iteration": 1, "residual_displacement": 1.0, "residual_load": None, "w_max_m": 0.004}]


def _folder(tmp_path, summary):
    out = tmp_path / summary["kind"]
    out.mkdir()
    (out / "summary.json").write_text(json.dumps(summary))
    (out / "case.toml").write_text('[case]\nname = "x"\n')
    return out


def test_each_kind_shows_its_own_tables_and_sag(tmp_path):
    loads = {k: 100.0 + i for i, k in enumerate(("Fr1a", "Fr1b", "Fa1", "Fr2a", "Fr2b", "Fr3a", "Fr3b", "Fa3"))}
    conveyor = {"kind": "conveyor", "bearing_loads_middle_station_N": loads,
                "metrics": {"sag_mid_span_m": 0.012, "sag_mid_span_se_m": 1e-4},
                "history": [{**HISTORY[0], "sag_mid_m": 0.0121, "sag_max_m": 0.5}]}
    rig = {"kind": "test_rig", "history": [{**HISTORY[0], "sag_max_m": 0.0345, "sag_mid_m": 0.5}]}
    plate = {"kind": "plate_validation", "element_types": {"quad9": {
        "w_max_dem_m": 1e-3, "w_max_uniform_m": 1.01e-3, "w_max_closed_form_m": 1.02e-3, "error_max_deflection": 0.01,
        "error_vs_closed_form": 0.02, "iterations": 3, "ended_by": "converged", "history": HISTORY}}}
    pipe = {"kind": "pipe_conveyor", "history": [{**HISTORY[0], "sag_mid_m": 0.0067}]}
    ctx = {s["kind"]: report_html.context(_folder(tmp_path, s)) for s in (conveyor, rig, plate, pipe)}
    assert [t["id"] for t in ctx["conveyor"]["tables"]] == ["bearing-loads", "sag"]
    bearing = ctx["conveyor"]["tables"][0]
    assert [r[0]["text"] for r in bearing["rows"]] == list(loads) and bearing["rows"][0][1] == {"text": "100.0",
                                                                                                  "cls": "sim"}
    assert [t["id"] for t in ctx["plate_validation"]["tables"]] == ["plate"]
    assert ctx["plate_validation"]["tables"][0]["rows"][0][-2:] == [{"text": "3", "cls": ""},
                                                                    {"text": "converged", "cls": "l"}]
    assert ctx["test_rig"]["tables"] == [] and ctx["pipe_conveyor"]["tables"] == []
    assert [ctx[k]["history"][0]["sag"] for k in ("conveyor", "test_rig", "pipe_conveyor", "plate_validation")] == [
        "12.10", "34.50", "6.70", "–"]  # the plate's history is its first element type's, without a sag


def test_the_charts_are_the_scenes(tmp_path):
    loads = {k: 100.0 for k in ("Fr1a", "Fr1b", "Fa1", "Fr2a", "Fr2b", "Fr3a", "Fr3b", "Fa3")}
    out = _folder(tmp_path, {"kind": "conveyor", "case": "x", "bearing_loads_middle_station_N": loads})
    assert [p.name for p in run_report.charts(out, {"kind": "conveyor"})] == ["bearing_loads.png"]
    assert (out / "bearing_loads.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    pipe = _folder(tmp_path, {"kind": "pipe_conveyor"})
    assert run_report.charts(pipe, {"kind": "pipe_conveyor"}) == [] and not list(pipe.glob("*.png"))
    stopped = tmp_path / "stopped"  # a conveyor run that stopped before its report: no chart, no error
    stopped.mkdir()
    (stopped / "summary.json").write_text(json.dumps({"kind": "conveyor"}))
    assert run_report.charts(stopped, {"kind": "conveyor"}) == []
