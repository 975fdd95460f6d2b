"""Independent beds (dem.beds): the combination on synthetic numbers, the seeds
every bed and every LIGGGHTS insertion gets, the one-bed note; and one real two-bed run of
the reduced seed conveyor whose combined summary is checked against its beds' own."""
import json
import math
import os
import random

import numpy as np
import pytest

from adapters.liggghts_scripts import insertion_seeds
from coupler.statistics import bed_statistics as bs
from coupler.case.seeds import SEED_MIN, bed_seeds
from coupler.run.beds import ranks_each
from coupler.errors import CaseError, UserError
from coupler.case.sections import SEED_MAX, is_prime
from conftest import ROOT, run_case_to

QUICK = ROOT / "cases" / "three_idlers_quick"


# --------------------------------------------------------------------------- the combination
def test_t_quantiles():
    # one degree of freedom is the Cauchy distribution: t = tan(pi p / 2) exactly
    assert bs.t_quantile(bs.P95, 1) == pytest.approx(math.tan(math.pi * 0.95 / 2), rel=1e-9)  # 12.706
    assert bs.t_quantile(bs.P68, 1) == pytest.approx(math.tan(math.pi * bs.P68 / 2), rel=1e-9)  # 1.837
    assert bs.t_quantile(bs.P95, 3) == pytest.approx(3.182446, rel=1e-6)  # tables: t(0.975, 3)
    # many degrees of freedom: the normal's 1 and 1.96
    assert bs.t_quantile(bs.P68, 10**7) == pytest.approx(1.0, rel=1e-5)
    assert bs.t_quantile(bs.P95, 10**7) == pytest.approx(1.959964, rel=1e-5)


def test_two_beds_apart_give_the_between_bed_error():
    c = bs.combine([400.0, 404.0], [0.8, 0.6])
    s = 4.0 / math.sqrt(2)
    assert c.n == 2 and c.mean == 402.0 and c.between_bed_sd == pytest.approx(s)
    assert c.within_window_se == pytest.approx(math.sqrt((0.64 + 0.36) / 2))
    assert c.se == pytest.approx(s / math.sqrt(2)) and not c.floor_applied  # 2.0 N, not the windows' 0.5
    t68, t95 = math.tan(math.pi * bs.P68 / 2), math.tan(math.pi * 0.95 / 2)
    assert c.interval_68 == pytest.approx((402 - t68 * 2.0, 402 + t68 * 2.0))
    assert c.interval_95 == pytest.approx((402 - t95 * 2.0, 402 + t95 * 2.0))


def test_the_window_floor_protects_a_lucky_small_scatter():
    c = bs.combine([10.0, 10.001, 9.9995], [1.0, 1.0, 1.0])
    assert c.between_bed_sd < 0.001
    assert c.se == pytest.approx(1.0 / math.sqrt(3)) and c.floor_applied
    # without window errors there is no floor
    assert bs.combine([10.0, 10.001]).se == pytest.approx(0.001 / 2) and bs.combine([10.0, 10.001]).within_window_se is None
    # a bed without its window error: no floor either, the scatter alone
    assert bs.combine([10.0, 10.001], [1.0, None]).se == pytest.approx(0.001 / 2)


def test_one_bed_keeps_its_window_error_and_has_no_interval():
    c = bs.combine([61.8], [0.16])
    assert (c.n, c.mean, c.se, c.within_window_se) == (1, 61.8, 0.16, 0.16)
    assert c.between_bed_sd is None and c.interval_68 is None and c.interval_95 is None


def test_combine_arrays_is_combine_element_by_element():
    x, e = np.array([[1.0, 5.0], [3.0, 5.001]]), np.array([[0.1, 1.0], [0.1, 1.0]])
    mean, se = bs.combine_arrays(x, e)
    for j in range(2):
        c = bs.combine(x[:, j], e[:, j])
        assert mean[j] == pytest.approx(c.mean) and se[j] == pytest.approx(c.se)


def test_combine_tree_pairs_values_with_their_errors():
    beds = [{"loads_N": {"Fr1a": 60.0, "Fr2a": 400.0}, "loads_se_N": {"Fr1a": 0.2, "Fr2a": 0.8},
             "metrics": {"sag_m": 0.012, "sag_se_m": 1e-4, "per_span_N": [1.0, 2.0], "per_span_se_N": [0.1, 0.1],
                         "f_eq": 1.5e-3, "f_eq_se": 3e-5, "name": "roll gap", "cross_section_m2": 0.07,
                         "one_way": None, "count": 7}},
            {"loads_N": {"Fr1a": 62.0, "Fr2a": 404.0}, "loads_se_N": {"Fr1a": 0.2, "Fr2a": 0.6},
             "metrics": {"sag_m": 0.013, "sag_se_m": 1e-4, "per_span_N": [3.0, 2.0], "per_span_se_N": [0.1, 0.1],
                         "f_eq": 1.7e-3, "f_eq_se": 3e-5, "name": "roll gap", "cross_section_m2": 0.08,
                         "one_way": None, "count": 8}}]
    means, found = bs.combine_tree(beds)
    assert set(found) == {"loads_N.Fr1a", "loads_N.Fr2a", "metrics.sag_m", "metrics.per_span_N.0",
                          "metrics.per_span_N.1", "metrics.f_eq"}  # 'cross_section' is no '_se' pair
    assert means["loads_N"]["Fr2a"] == 402.0 and means["loads_se_N"]["Fr2a"] == pytest.approx(2.0)
    assert means["metrics"]["sag_se_m"] == pytest.approx(found["metrics.sag_m"].se)
    assert means["metrics"]["per_span_N"] == [2.0, 2.0] and means["metrics"]["per_span_se_N"][1] == pytest.approx(
        0.1 / math.sqrt(2))  # equal beds: the floor
    assert means["metrics"]["name"] == "roll gap" and means["metrics"]["one_way"] is None
    assert means["metrics"]["count"] == 7.5 and means["metrics"]["cross_section_m2"] == pytest.approx(0.075)


def test_mean_csv_averages_columns_and_combines_their_errors(tmp_path):
    from coupler.reports.bed_report import mean_csv

    for i, (w, se) in enumerate(((-0.010, 1e-5), (-0.012, 1e-5))):
        (tmp_path / f"b{i}.csv").write_text(f"x [m],w [m],w_se [m]\n0,0,0\n0.5,{w},{se}\n")
    mean_csv([tmp_path / "b0.csv", tmp_path / "b1.csv"], tmp_path / "mean.csv")
    rows = (tmp_path / "mean.csv").read_text().splitlines()
    assert rows[0] == "x [m],w [m],w_se [m]"
    x, w, se = map(float, rows[2].split(","))
    assert (x, w) == (0.5, pytest.approx(-0.011)) and se == pytest.approx(0.001)


def test_no_bed_done_fails_with_every_beds_error(tmp_path):
    from coupler.reports.bed_report import write_combined

    case = {"case": {"kind": "conveyor"}, "bulk": {"seed": 15485863}}
    found = {0: {"status": "failed", "error": "the DEM run reported an error"},
             1: {"status": "crashed", "error": "Traceback (most recent call last):\n  ...\nValueError: x"}}
    with pytest.raises(UserError, match=r"none of the 2 beds.*bed 0 \(seed 15485863\) failed: the DEM.*"
                                        r"bed 1 \(seed \d+\) crashed: ValueError: x"):
        write_combined(case, tmp_path, {"beds": {"requested": 2}}, found)


def test_one_bed_done_reports_as_that_bed(tmp_path):
    from coupler.reports.bed_report import write_combined

    bed = tmp_path / "beds" / "bed_1"
    bed.mkdir(parents=True)
    (bed / "bearing_loads.txt").write_text("bed 1's table\n")
    (bed / "report.html").write_text("<html>")  # the bed's own report stays in its folder
    s1 = {"case": "x-bed1", "status": "done", "error_bars": "this bed's window only", "warnings": ["w"],
          "bearing_loads_middle_station_N": {"Fr2a": 401.0}, "bed_scatter": {"relative_sd": {"Fr2a": 0.01}}}
    found = {0: {"status": "failed", "error": "the DEM run reported an error"}, 1: s1}
    top = write_combined({"case": {"kind": "conveyor"}, "bulk": {"seed": 15485863}}, tmp_path,
                         {"case": "x", "beds": {"requested": 3}}, found)
    assert top["status"] == "done" and top["case"] == "x" and top["error_bars"] == "this bed's window only"
    assert top["bearing_loads_middle_station_N"] == {"Fr2a": 401.0} and "bed_scatter" in top
    b = top["beds"]
    assert (b["requested"], b["combined"], b["done"]) == (3, 1, [1])
    assert [r["status"] for r in b["failed"]] == ["failed", "not run"]
    assert any(w.startswith("bed 0 (seed 15485863) failed: the DEM") for w in top["warnings"])
    assert any("only bed 1 of 3 finished" in w for w in top["warnings"])
    assert (tmp_path / "bearing_loads.txt").read_text() == "bed 1's table\n" and not (tmp_path / "report.html").exists()


def test_the_beds_combine_what_the_scene_names(tmp_path):
    """Scene.bed_outputs: a pipe's beds give their metrics averaged and the membrane block of the bed with
    the least force, none of the conveyor's sections; the conveyor's its standard errors, its one-bed
    note dropped."""
    from coupler.reports import bed_report

    def pipe_bed(i, sag, n_min):
        return {"kind": "pipe_conveyor", "status": "done", "fe": {"dofs": 10}, "belt_section": {"thickness_m": 0.01},
                "dem": {"particles": 100 + i}, "metrics": {"sag_mid_m": sag, "sag_mid_se_m": 1e-4, "membrane_forces": {
                    "n_min_N_per_m": n_min, "prestress_N_per_m": 1e4}}}

    top = {}
    bed_report._combine(tmp_path, top, {"done": [0, 1], "requested": 2}, [pipe_bed(0, 0.010, -50.0),
                                                                         pipe_bed(1, 0.012, -80.0)])
    assert top["metrics"]["sag_mid_m"] == pytest.approx(0.011) and top["dem"]["particles"] == 100.5
    assert top["metrics"]["membrane_forces"] == {"n_min_N_per_m": -80.0, "prestress_N_per_m": 1e4, "of_bed": 1}
    assert top["fe"] == {"dofs": 10} and top["belt_section"] == {"thickness_m": 0.01}
    assert not {"standard_errors", "bearing_loads_middle_station_N", "baselines", "flexure_resistance"} & set(top)
    assert set(top["beds"]["outputs"]) == {"metrics.sag_mid_m"}

    def conveyor_bed(sag, n_min, carried):
        return {"kind": "conveyor", "status": "done", "bed_scatter": {"beds": 1}, "dem": {},
                "metrics": {"sag_mid_span_m": sag, "sag_mid_span_se_m": 1e-4,
                            "membrane_forces": {"min_principal": {"N_per_m": n_min}}},
                "load_carried": {"fraction": carried, "top_ups": []}}

    top = {"bed_scatter": {"beds": 1}}
    bed_report._combine(tmp_path, top, {"done": [0, 1], "requested": 2}, [conveyor_bed(0.010, -5.0, 1.0),
                                                                         conveyor_bed(0.012, -3.0, 0.98)])
    assert top["metrics"]["membrane_forces"] == {"min_principal": {"N_per_m": -5.0}, "of_bed": 0}
    # the load carried is the least of the beds' (the run's loads are those of that load at most)
    assert top["load_carried"] == {"fraction": 0.98, "top_ups": [], "of_bed": 1}
    assert top["standard_errors"]["sag_mid_span_m"] == pytest.approx(top["beds"]["outputs"]["metrics.sag_mid_span_m"]["se"])
    assert "bed_scatter" not in top and top["standard_errors"]["meaning"].startswith("the mean over 2 independent beds")


# --------------------------------------------------------------------------- seeds
def _seeds_to_check():
    rng = random.Random(21)
    edges = [10007, 15485863, 15485867, 15485917, 32452843, 32452867, SEED_MAX]
    primes = [p for p in (rng.randrange(SEED_MIN, SEED_MAX) for _ in range(6000)) if is_prime(p)]
    return edges + primes


def test_every_liggghts_seed_of_an_insertion_is_a_distinct_prime():
    """For any accepted case seed (a prime > 10000, < 2^31): the insertion's, the distribution's
    and every template's seed are primes > 10000 and all different (LIGGGHTS 3.8 aborts otherwise)."""
    seeds = _seeds_to_check()
    assert len(seeds) > 200
    for seed in seeds:
        for n in (1, 3):
            templates, dist = insertion_seeds(seed, n)
            every = [seed, *templates, dist]
            assert len(set(every)) == len(every), (seed, every)
            assert all(is_prime(s) and 10000 < s <= SEED_MAX for s in every), (seed, every)
    # the seeds every run has had stay where no collision moves them: old runs repeat exactly
    assert insertion_seeds(15485863, 2) == ([15485867, 15485917], 32452843)
    assert insertion_seeds(32452843, 1) == ([15485867], 32452867)
    assert insertion_seeds(15485867, 1) == ([15485917], 32452843)


def test_bed_seeds_are_distinct_primes_and_bed_0_is_the_case_seed():
    for seed in _seeds_to_check()[:300]:
        s = bed_seeds(seed, 8)
        assert s[0] == seed and len(set(s)) == 8
        assert all(is_prime(x) and SEED_MIN <= x <= SEED_MAX for x in s)
        assert bed_seeds(seed, 3) == s[:3]  # bed k's seed does not depend on how many beds run
    assert len(set(bed_seeds(15485863, 64))) == 64


def test_ranks_per_bed():
    case = {"dem": {"ranks": 2}}
    assert ranks_each(case, 2, 2) == 1  # 2 beds on 2 cores: one rank each
    assert ranks_each(case, 2, 4) == 2  # the cores hold beds x dem.ranks
    assert ranks_each(case, 4, 2) == 1
    # a growing run's round of fewer beds than cores (fill): an even share of the cores, whatever dem.ranks
    one = {"dem": {"ranks": 1}}
    assert ranks_each(one, 1, 2, fill=True) == 2 and ranks_each(one, 1, 2) == 1
    assert ranks_each(one, 3, 8, fill=True) == 2 and ranks_each(one, 3, 2, fill=True) == 1


def test_bed_cases_differ_only_in_seed_and_cores(tmp_path):
    """Each bed's case.toml is the case as run (fidelity 'fixed', every key), one bed, its own seed;
    several ranks of beds side by side are not bound to the same cores; a bed started with other
    dem.ranks keeps its case file (so a resumed run keeps its checkpoints)."""
    import tomllib

    from coupler.run.beds import plan
    from coupler.case.case import load_case

    case = tmp_path / "case"
    case.mkdir()
    (case / "case.toml").write_text((QUICK / "case.toml").read_text().replace("ranks = 1", "ranks = 2\nbeds = 3"))
    c = load_case(case)
    beds = plan(c, tmp_path / "out", range(3), cores=6)
    assert [b.seed for b in beds] == bed_seeds(15485863, 3) and [b.ranks for b in beds] == [2, 2, 2]
    data = [tomllib.loads(b.text) for b in beds]
    assert [d["bulk"]["seed"] for d in data] == [b.seed for b in beds]
    assert all(d["dem"]["beds"] == 1 and d["case"]["fidelity"] == "fixed" for d in data)
    assert data[0]["dem"]["launcher_args"] == ["--bind-to", "none"]
    strip = lambda d: {**d, "bulk": {**d["bulk"], "seed": 0}, "case": {**d["case"], "name": ""}}  # noqa: E731
    assert strip(data[0]) == strip(data[2])
    assert (beds[1].dir / "case.toml").read_text() == beds[1].text
    # fewer cores now: a new bed would get one rank, the written ones keep theirs
    again = plan(c, tmp_path / "out", range(4), cores=2)
    assert [b.ranks for b in again] == [2, 2, 2, 1] and again[0].text == beds[0].text
    assert tomllib.loads(again[3].text)["dem"]["launcher_args"] == []  # one rank: no mpirun to unbind


def test_beds_refused_for_a_kind_not_built_for_them(tmp_path):
    from coupler.case.case import load_case

    case = tmp_path / "rig"
    case.mkdir()
    text = (ROOT / "cases" / "test_rig_quick" / "case.toml").read_text()
    (case / "case.toml").write_text(text.replace("[dem]\n", "[dem]\nbeds = 2\n"))
    with pytest.raises(CaseError, match=r"dem\.beds.*1 for a 'test_rig' case.*conveyor"):
        load_case(case)
    (case / "case.toml").write_text((QUICK / "case.toml").read_text().replace("[dem]\n", "[dem]\nbeds = 65\n"))
    with pytest.raises(CaseError, match=r"dem\.beds.*<= 64"):
        load_case(case)


# --------------------------------------------------------------------------- one bed says so
def test_typical_scatter_from_the_measurement_or_the_benchmarks_file(tmp_path):
    from coupler.scenes.conveyor.report import typical_scatter

    t = typical_scatter(tmp_path / "none.csv")
    assert t["Fr3a"]["relative_sd"] == 0.023 and t["sag_mid_span"]["relative_sd"] == 0.018
    assert t["Fr1a"]["source"].startswith("six beds of cases/three_idlers_quick") and t["Fr1a"]["beds"] == 6
    f = tmp_path / "bed_scatter.csv"
    f.write_text("output,relative_sd,beds,scene,source\nFr1a,0.012,8,three_idlers,the coverage benchmark\n")
    assert typical_scatter(f) == {"Fr1a": {"relative_sd": 0.012, "beds": 8, "scene": "three_idlers",
                                              "source": "the coverage benchmark"}}
    f.write_text("output,relative_sd\nFr1a,zero\n")  # broken: the measurement, and the reason
    t = typical_scatter(f)
    assert t["Fr1a"]["relative_sd"] == 0.007 and "unreadable" in t["Fr1a"]["source"]


def test_table1_only_for_the_seed_geometry():
    from coupler.baselines import analytic
    from coupler.scenes.conveyor.report import seed_scene_differences

    case = {"belt": {"width": 0.8, "pitch": 1.0, "troughing_angle_deg": 30.0, "centre_roll": 0.315,
                     "tension": 10e3, "speed": 2.0}, "bulk": {"cross_section": 0.07, "bulk_density": 1400.0}}
    assert seed_scene_differences(case) == []
    case["belt"]["tension"] = 10.05e3  # within 1 %
    assert seed_scene_differences(case) == []
    case["belt"]["width"], case["belt"]["troughing_angle_deg"] = 1.2, 35.0
    assert seed_scene_differences(case) == ["belt.width = 1.2 (the seed's: 0.8 m)",
                                            "belt.troughing_angle_deg = 35 (the seed's: 30 deg)"]
    t = analytic.baseline_table({})
    assert "Table 1" in analytic.format_baseline_table(t, analytic.SEED_TABLE1["fem_dem"])
    # the report's table: Table 1's columns and the one line saying why they are gone
    from coupler.scenes.conveyor.page import bearing_table

    s = {"bearing_loads_middle_station_N": analytic.SEED_TABLE1["fem_dem"], "baselines": {
        "seed_table1_N": analytic.SEED_TABLE1, "seed_table1_applies": False,
        "seed_table1_note": "the seed's Table 1 (Dratt et al. 2012) is left out: it is the seed's scene, not this one"}}
    table = bearing_table(s)
    assert not any("Table 1" in c for c in table["columns"]) and "not this one" in table["note"]
    s["baselines"]["seed_table1_applies"] = True
    assert sum("Table 1" in c for c in bearing_table(s)["columns"]) == 2
    assert "Table 1" not in analytic.format_baseline_table(t, analytic.SEED_TABLE1["fem_dem"], seed_columns=False)


# --------------------------------------------------------------------------- a real two-bed run
@pytest.mark.whole_machine  # the two beds run side by side on both cores
def test_two_beds_combine_into_the_top_level_results(tmp_path):
    """The reduced seed conveyor one-way, dem.beds = 2 (the two beds in parallel): RESULTS/beds/
    holds two ordinary runs, the top level their combination by the formulas above."""
    case = tmp_path / "case"
    case.mkdir()
    text = (QUICK / "case.toml").read_text().replace('mode = "two-way"', 'mode = "one-way"')
    text = text.replace("ranks = 1", "ranks = 1\nbeds = 2") + "\n[output]\nvtk = false\nplots = false\n"
    (case / "case.toml").write_text(text)
    out = tmp_path / "results"
    top, res = run_case_to(case, out)
    assert top["status"] == "done", top.get("error")
    b = top["beds"]
    assert (b["requested"], b["combined"], b["failed"]) == (2, 2, [])
    seed = 15485863  # the quick case leaves bulk.seed at its default
    beds = [json.loads((out / "beds" / f"bed_{i}" / "summary.json").read_text()) for i in range(2)]
    assert all(s["status"] == "done" and s["error_bars"] == "this bed's window only" for s in beds)
    used = [(out / "beds" / f"bed_{i}" / "case_used.toml").read_text() for i in range(2)]
    assert f"\nseed = {seed}\n" in used[0] and f"\nseed = {b['seeds'][1]}\n" in used[1] and b["seeds"][1] != seed
    assert "[beds" in res.stderr and "bed_1: done" in res.stderr  # progress lines name the beds
    t68, t95 = math.tan(math.pi * bs.P68 / 2), math.tan(math.pi * 0.95 / 2)  # Student t, 1 degree of freedom
    checked = 0
    for k in ("Fr1a", "Fr1b", "Fr2a", "Fr2b", "Fr3a", "Fr3b", "sag"):
        v_path, se_path = (("metrics", "sag_mid_span_m"), ("metrics", "sag_mid_span_se_m")) if k == "sag" else (
            ("bearing_loads_middle_station_N", k), ("bearing_loads_middle_station_se_N", k))
        x = [s[v_path[0]][v_path[1]] for s in beds]
        e = [s[se_path[0]][se_path[1]] for s in beds]
        mean, s_ = (x[0] + x[1]) / 2, abs(x[0] - x[1]) / math.sqrt(2)
        se = max(s_ / math.sqrt(2), math.sqrt((e[0] ** 2 + e[1] ** 2) / 2 / 2))
        assert top[v_path[0]][v_path[1]] == pytest.approx(mean, rel=1e-12)
        assert top[se_path[0]][se_path[1]] == pytest.approx(se, rel=1e-12)
        o = b["outputs"][".".join(v_path)]
        assert o["beds"] == 2 and o["between_bed_sd"] == pytest.approx(s_, rel=1e-12)
        # scipy's t quantile is exact to ~1e-11 relative (against the closed form tan(pi p / 2))
        assert o["interval_68"] == pytest.approx([mean - t68 * se, mean + t68 * se], rel=1e-9)
        assert o["interval_95"] == pytest.approx([mean - t95 * se, mean + t95 * se], rel=1e-9)
        checked += 1
    assert checked == 7
    # the flexure resistance and its error come through the same rule
    fx = [s["flexure_resistance"]["resistance_N"] for s in beds]
    assert top["flexure_resistance"]["resistance_N"] == pytest.approx(sum(fx) / 2, rel=1e-12)
    # and the main resistance: its sum is the beds' mean, its SE the combined one, shown in the table
    mr = [s["main_resistance"] for s in beds]
    assert top["main_resistance"]["sum_N_per_m"] == pytest.approx((mr[0]["sum_N_per_m"] + mr[1]["sum_N_per_m"]) / 2,
                                                                    rel=1e-12)
    o = b["outputs"]["main_resistance.sum_N_per_m"]
    assert o["beds"] == 2 and top["main_resistance"]["sum_se_N_per_m"] == pytest.approx(o["se"], rel=1e-12)
    # the files at the top say what they hold
    txt = (out / "bearing_loads.txt").read_text()
    assert "mean of 2 beds" in txt and "Independent beds: 2 combined of 2" in txt and "window only" not in txt
    assert "main resistance, carrying strand [N/m]" in txt
    csv = (out / "bearing_loads.csv").read_text()
    assert "\nbetween_bed_sd," in csv and "\ninterval_95_high," in csv
    assert len((out / "beds.csv").read_text().strip().splitlines()) == 3
    w = [np.genfromtxt(d / "deflection_longitudinal.csv", delimiter=",", skip_header=1)
         for d in (out / "beds" / "bed_0", out / "beds" / "bed_1", out)]
    assert np.allclose(w[2][:, 1], (w[0][:, 1] + w[1][:, 1]) / 2, rtol=1e-8, atol=1e-12)
    html = (out / "report.html").read_text()
    assert f">{top['bearing_loads_middle_station_N']['Fr2a']:.1f}<" in html and "mean of 2 beds" in html
    # a study counts this run as one: collect reads the combined numbers
    from coupler.study.collect import metrics

    assert metrics(top)["Fr2a [N]"] == top["bearing_loads_middle_station_N"]["Fr2a"]


def test_a_growing_run_adds_the_beds_its_scatter_says_it_misses(monkeypatch, tmp_path):
    # fidelity 'auto' (dem.max_beds): rounds of beds run until every scene output's combined standard
    # error meets dem.target_error, each round the beds the 1/sqrt(N) law asks for (not a doubling);
    # fake beds whose scatter shrinks exactly as 1/sqrt(N)
    import coupler.run.beds as beds

    ran = []
    monkeypatch.setattr(beds, "run_more_beds", lambda case, out, idx, **kw: ran.append(list(idx)))

    def combine(case, out, summary, indices):
        n = len(list(indices))
        summary["beds"] = {"outputs": {
            "bearing_loads_middle_station_N.Fr1a": {"mean": 60.0, "se": 60.0 * 0.03 / (n / 2) ** 0.5},
            "bearing_loads_middle_station_N.Fr2a": {"mean": 400.0, "se": 400.0 * 0.005 / (n / 2) ** 0.5},
            "bearing_loads_middle_station_N.Fa1": {"mean": 1e-12, "se": 1.0},  # axial: not judged
            "flexure_resistance.resistance_N": {"mean": 4.7e-16, "se": 1.3e-15},  # one-way's: consistent with 0
            "metrics.sag_mid_span_m": {"mean": 0.0125, "se": 0.0125 * 0.01}}}
        return summary

    monkeypatch.setattr(beds, "combine_beds", combine)
    case = {"case": {"name": "c", "kind": "conveyor", "max_wall_hours": 1.0}, "dem": {"target_error": 0.02, "max_beds": 8}}
    summary = {}
    combine(case, tmp_path, summary, range(2))
    n = beds._grow(case, tmp_path, summary, 2, 2, True, beds.time.perf_counter())
    # Fr1a (15 % of Fr2a: above the group floor, its own target) 3 % at 2 beds: 2 x (3/2)^2 = 4.5 -> 5 beds
    # in one round, 1.90 % there: done, where rounds of two ran 6 beds
    assert n == 5 and ran == [[2, 3, 4]] and summary["beds"]["grown_by"] == "target_error"
    assert [r["beds"] for r in summary["beds"]["rounds"]] == [2, 5]
    assert summary["beds"]["rounds"][0]["worst_output"] == "bearing_loads_middle_station_N.Fr1a"
    # the same beds with a stricter target go to dem.max_beds in one round, and say so
    ran.clear()
    case["dem"]["target_error"] = 0.001
    combine(case, tmp_path, summary, range(2))
    assert beds._grow(case, tmp_path, summary, 2, 2, True, beds.time.perf_counter()) == 8
    assert summary["beds"]["grown_by"] == "max_beds" and ran == [[2, 3, 4, 5, 6, 7]]
    # an estimate that falls short is followed by another round: a scatter that shrinks slower than 1/sqrt(N)
    ran.clear()
    case["dem"]["target_error"] = 0.02
    slow = lambda case, out, summary, idx: summary.update(beds={"outputs": {  # noqa: E731
        "metrics.sag_mid_span_m": {"mean": 1.0, "se": 0.03 * (2 / len(list(idx))) ** 0.25}}})
    monkeypatch.setattr(beds, "combine_beds", slow)
    slow(case, tmp_path, summary, range(2))
    assert beds._grow(case, tmp_path, summary, 2, 2, True, beds.time.perf_counter()) == 8
    assert ran[0] == [2, 3, 4] and len(ran) >= 2  # 5 beds first (the law), then more on what 5 measured


def test_a_small_member_of_a_group_is_judged_against_a_tenth_of_its_largest():
    """A pipe station whose 150 deg roll carries 20 N of the station's 2.2 kN: its 12.6 % alone would grow the
    run; judged against a tenth of the station's largest roll (GROUP_FLOOR) it is known to 2.8 %. A member
    above the floor keeps its own relative error; outputs outside the groups (the sag) too."""
    import coupler.run.beds as beds

    rolls = {"r1": 900.0, "r2": 500.0, "r3": 20.0, "r4": 0.0, "r5": 500.0, "r6": 280.0}
    out = {f"metrics.roll_contact_N.s1_{k}": {"mean": v, "se": 0.126 * v if k == "r3" else 0.01 * v + 1e-9}
           for k, v in rolls.items()}
    out["metrics.sag_mid_m"] = {"mean": 0.01, "se": 0.0001}
    rel = beds.relative_errors({"beds": {"outputs": out}}, "pipe_conveyor")
    assert rel["metrics.roll_contact_N.s1_r3"] == pytest.approx(0.126 * 20.0 / (beds.GROUP_FLOOR * 900.0))
    assert rel["metrics.roll_contact_N.s1_r2"] == pytest.approx(0.01, rel=1e-6)
    assert rel["metrics.sag_mid_m"] == pytest.approx(0.01)
    assert "metrics.roll_contact_N.s1_r4" not in rel  # zero within its error: nothing to meet
    assert beds.worst_relative_error({"beds": {"outputs": out}}, "pipe_conveyor")[0] == "metrics.roll_contact_N.s1_r3"
    # another station is another group: its own largest
    out["metrics.roll_contact_N.s2_r1"] = {"mean": 30.0, "se": 0.3}
    assert beds.relative_errors({"beds": {"outputs": out}}, "pipe_conveyor")["metrics.roll_contact_N.s2_r1"] == \
        pytest.approx(0.01)


def test_only_the_first_bed_done_renders_and_the_top_shows_its_pictures(monkeypatch, tmp_path):
    """The render claim (coupler/reports/run_report.py claim_render): with the claim named in the
    environment, a failed bed does not take it, the first bed done does and renders, a later one
    is told whose pictures are shown; the top level copies the claimant's pictures, not bed 0's."""
    from coupler.reports import run_report
    from coupler.run import beds

    out = tmp_path / "results"
    folders = [beds.bed_folder(out, i) for i in range(3)]
    for f in folders:
        f.mkdir(parents=True)
    with beds._render_once(out) as claim:
        assert run_report.claim_render(folders[0], {"status": "failed"}) == "a run that ended well"
        assert run_report.claim_render(folders[2], {"status": "done"}) is None  # bed 2 ended first: it renders
        assert run_report.claim_render(folders[1], {"status": "done"}) == str(folders[2])
        for i, f in enumerate(folders):
            (f / "summary.json").write_text(json.dumps({"status": "failed" if i == 0 else "done", "kind": "conveyor",
                                                        "bearing_loads_middle_station_N": {"Fr2a": 400.0}}))
            (f / "bearing_loads.png").write_bytes(b"bed %d" % i)  # a chart: made again from the beds' mean
            (f / "deflection_longitudinal.png").write_bytes(b"bed %d" % i)
        (folders[2] / "scene_oblique.png").write_bytes(b"rendered")
        summary = {"beds": {}}
        beds._pictures_of_one_bed(out, summary, claim)
    assert summary["beds"]["pictures_from"] == "bed_2" and (out / "scene_oblique.png").read_bytes() == b"rendered"
    assert (out / "deflection_longitudinal.png").read_bytes() == b"bed 2"
    assert not (out / "bearing_loads.png").exists()
    assert not claim.exists() and run_report.RENDER_CLAIM_ENV not in os.environ
    assert run_report.claim_render(folders[1], {"status": "done"}) is None  # a run alone always renders
