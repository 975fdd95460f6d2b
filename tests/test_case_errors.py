"""Bad case files stop with one clear paragraph (file, key, value, allowed), exit code 2,
no traceback, before any engine starts."""
import re

import pytest

from conftest import ROOT, need

QUICK = ROOT / "cases" / "beam_validation_quick" / "case.toml"


def make_case(tmp_path, edit, base=QUICK):
    text = base.read_text()
    new = edit(text)
    assert new != text, "the edit must change the case"
    d = tmp_path / "case"
    d.mkdir()
    (d / "case.toml").write_text(new)
    return d


def assert_user_error(res, *needles):
    assert res.returncode == 2, res.stdout + res.stderr
    assert "Traceback" not in res.stderr
    msg = res.stderr.strip()
    assert msg.startswith("error:")
    for n in needles:
        assert n in msg, f"{n!r} not in: {msg}"


def test_good_case_checks_ok(cli):
    res = cli("check", QUICK.parent)
    assert res.returncode == 0, res.stderr
    assert "Rayleigh" in res.stdout and "OK" in res.stdout


@pytest.mark.parametrize("edit, needles", [
    (lambda t: t.replace("[plate]\n", "[plate]\nlenght = 0.4\n"), ["plate.lenght", "unknown key", "length"]),
    (lambda t: re.sub(r"\nthickness = .*\n", "\n", t, count=1), ["plate.thickness", "required"]),
    (lambda t: t.replace("radius = 0.004", 'radius = "six mm"'), ["bulk.radius", "wrong type", "a number"]),
    (lambda t: t.replace("density = 2650.0", "density = -2650.0"), ["bulk.density", "-2650", "> 0"]),
    (lambda t: t.replace("element_size = 0.02", "element_size = 0.5"), ["plate.element_size", "larger than the plate"]),
    (lambda t: t.replace('method = "paper"', 'method = "magic"'), ["transfer.method", "'consistent'"]),
    (lambda t: re.sub(r"\ntimestep = \S+", "\ntimestep = 6.0e-4", t), ["dem.timestep", "Rayleigh"]),
    (lambda t: t.replace("[dem]\n", '[dem]\nexecutable = "liggghts-not-installed"\n'),
     ["liggghts-not-installed", "dem.executable", "apt-get install liggghts"]),
])
def test_bad_case_is_a_clear_error(tmp_path, cli, edit, needles):
    d = make_case(tmp_path, edit)
    res = cli("check", d)
    assert_user_error(res, str(d / "case.toml"), *needles)
    # Running (not only checking) fails the same way, before any engine starts.
    res = cli(d, "--quiet")
    assert_user_error(res, *needles)
    assert not (d / "results" / "dem").exists()


def test_missing_case_folder(tmp_path, cli):
    res = cli(tmp_path / "nope")
    assert_user_error(res, "nope", "no such folder")


def test_toml_syntax_error(tmp_path, cli):
    d = make_case(tmp_path, lambda t: t.replace("[plate]", "[plate"))
    assert_user_error(cli("check", d), "syntax")


def test_coupler_under_mpirun_is_a_clear_error(cli, monkeypatch):
    # What `mpirun -np 2 python -m coupler ...` sets; the coupler must not start twice.
    monkeypatch.setenv("OMPI_COMM_WORLD_SIZE", "2")
    res = cli("check", QUICK.parent)
    assert_user_error(res, "not under mpirun (2 ranks)", "without mpirun", "dem.ranks = 2")


def test_installed_command_works_from_anywhere(tmp_path):
    """The set-up installs the project: the `coupler` command runs outside the checkout."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    exe = Path(sys.executable).parent / "coupler"
    assert exe.exists(), f"{exe}: the project is not installed in this interpreter's environment"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    res = subprocess.run([str(exe), "check", str(QUICK.parent)], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "OK" in res.stdout


CONVEYOR = ROOT / "cases" / "three_idlers_quick" / "case.toml"


@pytest.mark.parametrize("edit, needles", [
    # an old case file: the stiffnesses moved into [belt_section]
    (lambda t: t.replace("[belt]\n", "[belt]\nE_L = 9.5e9\n"), ["belt.E_L", "it is now belt_section.E_L"]),
    (lambda t: t.replace('preset = "ST2500"', ""), ["belt_section.form", "give form or preset"]),
    (lambda t: t.replace('preset = "ST2500"', 'preset = "ST2500"\nplies = 3'),
     ["belt_section.plies", "form 'fabric'", "not of form 'steel_cord'"]),
    (lambda t: t.replace('preset = "ST2500"', 'preset = "ST2500"\ncord_diameter = 0.02'),
     ["belt_section.cord_diameter", "cords that overlap"]),
    (lambda t: t.replace('preset = "ST2500"', 'form = "measured"\nmembrane_L = 2e8'),
     ["belt_section.", "form 'measured' needs it"]),
    (lambda t: t.replace("[belt]\n", "[belt]\nthickness = 0.03\n"), ["belt.thickness", "contradicts the belt section"]),
    (lambda t: t.replace("spans = 2 ", "spans = 0 "), ["belt.spans", ">= 1"]),
    # DIN 15207-1's roll diameters, 89 ... 219 mm: a diameter in mm instead of m is caught
    (lambda t: t.replace("[belt]\n", "[belt]\nroll_diameter = 108.0\n"), ["belt.roll_diameter", "0.219"]),
])
def test_bad_conveyor_case_is_a_clear_error(tmp_path, cli, edit, needles):
    d = make_case(tmp_path, edit, CONVEYOR)
    res = cli("check", d)
    assert_user_error(res, str(d / "case.toml"), *needles)


RIG = ROOT / "cases" / "test_rig_quick" / "case.toml"
# The rig's keys before they took the conveyor's names (the shipped rig as it was written then)
RIG_MOVED = {"tension": "tension", "troughing_angle_deg": "troughing_angle_deg", "centre_roll": "centre_roll",
             "roll_gap": "roll_gap", "element_size": "element_size", "idler_layer": "frame_layer",
             "cell_type": "cell_type"}


def _old_rig(text):
    """test_rig_quick in the names it had before: the shared keys under [rig], the bulk [gravel]."""
    moved = [line for line in text.splitlines() if line.split("=")[0].strip() in RIG_MOVED]
    for line in moved:
        text = text.replace(line + "\n", "")
    old = [line.replace(line.split("=")[0].strip(), RIG_MOVED[line.split("=")[0].strip()], 1) for line in moved]
    return text.replace("[rig]\n", "[rig]\n" + "\n".join(old) + "\n").replace("[bulk]\n", "[gravel]\n")


@pytest.mark.parametrize("base, edit, needles", [
    # the rig's keys with the conveyor's names: every old name in one message, the first one as the key
    (RIG, _old_rig, ["'rig.troughing_angle_deg' has moved: it is now belt.troughing_angle_deg",
                     "rig.tension is now belt.tension", "rig.frame_layer is now belt.idler_layer",
                     "rig.element_size is now belt.element_size", "rig.cell_type is now belt.cell_type",
                     "rig.roll_gap is now belt.roll_gap", "rig.centre_roll is now belt.centre_roll",
                     "[gravel] is now [bulk]"]),
    (RIG, lambda t: t.replace("[rig]\n", "[rig]\nframe_layer = 0.1\n"), ["'rig.frame_layer'", "belt.idler_layer"]),
    (RIG, lambda t: t.replace("[bulk]\n", "[gravel]\n"), ["'[gravel]' has moved: it is now [bulk]"]),
    (QUICK, lambda t: t.replace("[bulk]\n", "[particles]\n"), ["'[particles]' has moved: it is now [bulk]"]),
])
def test_an_old_name_is_answered_with_where_it_moved(tmp_path, cli, base, edit, needles):
    d = make_case(tmp_path, edit, base)
    assert_user_error(cli("check", d), str(d / "case.toml"), *needles)
    assert "\n" not in cli("check", d).stderr.strip()  # one paragraph


def test_keys_documents_the_belt_section_with_units(cli):
    res = cli("keys", "conveyor")
    assert res.returncode == 0, res.stderr
    out = res.stdout
    for needle in ("[belt_section]", "bending_L", "in N m", "membrane_L", "in N/m", "cord_diameter", "preset"):
        assert needle in out, needle


def test_results_folder_that_is_not_a_results_folder_is_refused(tmp_path, cli):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    res = cli(QUICK.parent, "--out", out, "--quiet")
    assert_user_error(res, str(out), "no summary.json")
    assert (out / "thesis.tex").read_text() == "precious"


def test_out_naming_a_file_or_a_read_only_place_is_a_clear_error(tmp_path, cli):
    import os
    import subprocess

    f = tmp_path / "afile"
    f.write_text("x")
    assert_user_error(cli(QUICK.parent, "--out", f, "--quiet"), str(f), "is a file")
    assert f.read_text() == "x"
    ro = tmp_path / "ro"
    ro.mkdir()
    # root ignores permissions: a read-only file system is what stops it
    mounted = os.geteuid() == 0 and subprocess.run(["mount", "-t", "tmpfs", "-o", "ro", "tmpfs", str(ro)],
                                                   capture_output=True).returncode == 0
    if not mounted:
        ro.chmod(0o555)
    try:
        assert_user_error(cli(QUICK.parent, "--out", ro, "--quiet"), str(ro), "not writable")
        assert_user_error(cli(QUICK.parent, "--out", ro / "sub", "--quiet"), "cannot be created")
    finally:
        if mounted:
            subprocess.run(["umount", str(ro)], check=True)
        ro.chmod(0o755)


def test_a_second_run_into_a_locked_folder_is_refused(tmp_path, cli):
    import fcntl

    out = tmp_path / "results"
    out.mkdir()
    with open(out / ".coupler.lock", "a+") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)  # a run in progress holds it
        fh.write("pid 12345\n")
        fh.flush()
        res = cli(QUICK.parent, "--out", out, "--quiet")
    assert_user_error(res, "another run (pid 12345) is writing into", str(out))


@pytest.mark.parametrize("edit, needles", [
    (lambda t: t.replace('kind = "conveyor"', 'kind = ["conveyor"]'), ["case.kind", "'conveyor'"]),
    (lambda t: 'case = "conveyor"\n' + re.sub(r"\[case\]\n(.*\n){3}", "", t, count=1), ["'case'", "a table"]),
    (lambda t: re.sub(r"\ntension = \S+", "\ntension = inf", t), ["belt.tension", "inf", "finite"]),
    (lambda t: re.sub(r"\ncross_section = \S+", "\ncross_section = inf", t), ["bulk.cross_section", "inf"]),
    (lambda t: re.sub(r"\nyoungs_modulus = \S+", "\nyoungs_modulus = inf", t), ["bulk.youngs_modulus"]),
    (lambda t: re.sub(r"\nroll_gap = \S+", "\nroll_gap = nan", t), ["belt.roll_gap", "nan"]),
])
def test_everyday_mistakes_are_clear_errors(tmp_path, cli, edit, needles):
    d = make_case(tmp_path, edit, CONVEYOR)
    assert_user_error(cli("check", d), str(d / "case.toml"), *needles)


@pytest.mark.parametrize("payload", [
    "# Grüße\n".encode("latin-1"),  # a Latin-1 comment
    "# case\n".encode("utf-16"),  # UTF-16 with a BOM
    b"\xff\xfe\x00\x00binary\x00",
])
def test_a_case_file_that_is_not_utf8_is_a_clear_error(tmp_path, cli, payload):
    d = tmp_path / "case"
    d.mkdir()
    (d / "case.toml").write_bytes(payload + CONVEYOR.read_bytes())
    assert_user_error(cli("check", d), str(d / "case.toml"), "UTF-8")


@pytest.mark.parametrize("seed", [10001, 2**31 + 11])  # 10001 = 73 x 137; above int32 (2^31 + 11 is prime)
def test_a_seed_liggghts_cannot_take_is_refused(tmp_path, cli, seed):
    d = make_case(tmp_path, lambda t: t.replace("[bulk]\n", f"[bulk]\nseed = {seed}\n"))
    assert_user_error(cli("check", d), "bulk.seed", str(seed), "prime")


def test_a_relative_executable_is_resolved_where_the_user_runs(tmp_path, cli):
    (tmp_path / "bin").mkdir()
    exe = tmp_path / "bin" / "liggghts"
    exe.symlink_to(need("liggghts"))
    d = make_case(tmp_path, lambda t: t.replace("[dem]\n", '[dem]\nexecutable = "bin/liggghts"\n'))
    res = cli("check", d, cwd=tmp_path)
    assert res.returncode == 0, res.stderr


def test_a_truncated_force_dump_is_an_engine_error_naming_the_file(tmp_path):
    import numpy as np

    from adapters.engine_error import EngineError
    from adapters.interfaces import DemMaterial, DemScene
    from adapters.liggghts_adapter import LiggghtsDEM

    class Stub(LiggghtsDEM):  # the file handling of average_forces, without a LIGGGHTS run
        def __init__(self, workdir):
            self.workdir, self.n_facets, self.step, self.parse_time = workdir, 2, 0, 0.0
            self.scene = DemScene(np.zeros((3, 2)), DemMaterial(0.01, 2650, 5e7, 0.25, 0.4, 0.5, 0.0), 1e-4)
            self.proc = type("P", (), {"n_blocks": 0})()
            self._ke = None

        def _block(self, *a, **k):
            (self.workdir / "forces").mkdir(exist_ok=True)
            (self.workdir / "forces" / "w001_10.vtk").write_text("# vtk DataFile\nCELL_DATA 2\nFIELD Fi")

    with pytest.raises(EngineError, match="w001_10.vtk is damaged or truncated"):
        Stub(tmp_path).average_forces(0.001, 0.001)


@pytest.mark.parametrize("edit, needles", [
    # sizes that cannot fit: refused by `check` with the estimate, before anything is allocated
    (lambda t: re.sub(r"\nelement_size = \S+", "\nelement_size = 1e-5", t), ["(size)", "GB", "dofs"]),
    # (simulated times inside their bound of an hour, dem.* <= 3600 s, that the budget still refuses)
    (lambda t: re.sub(r"\nsettle_time = \S+", "\nsettle_time = 3000", t).replace(
        "[case]\n", "[case]\nmax_wall_hours = 1\n"), ["case.max_wall_hours", "h of DEM"]),
    (lambda t: re.sub(r"\naverage_time = \S+", "\naverage_time = 3000", t), ["dem.sample_interval", "dump files"]),
    # geometry that cannot hold the load
    (lambda t: re.sub(r"\ncross_section = \S+", "\ncross_section = 1.0", t),
     ["bulk.cross_section", "what this trough holds"]),
    (lambda t: re.sub(r"\nradius = \S+", "\nradius = 0.2", t), ["bulk.radius", "quarter of the centre roll"]),
])
def test_sizes_and_loads_that_cannot_fit_are_refused_with_the_estimate(tmp_path, cli, edit, needles):
    d = make_case(tmp_path, edit, CONVEYOR)
    assert_user_error(cli("check", d), str(d / "case.toml"), *needles)


def test_check_prints_the_size_estimate(cli):
    res = cli("check", CONVEYOR.parent)
    assert res.returncode == 0 and "estimate:" in res.stdout and "particles" in res.stdout


def test_a_full_disk_during_a_run_is_one_clear_error(tmp_path, monkeypatch, capsys):
    """The scene's writes fail with ENOSPC: the run ends with one paragraph and
    summary.json says 'failed' (a fake scene: the coupler's own error path)."""
    import errno
    import json

    from coupler.run import runner
    from coupler.cli import main

    def full_disk(case, out, summary, quiet=False):
        raise OSError(errno.ENOSPC, "No space left on device", str(out / "dem" / "forces" / "w001_50.vtk"))

    fake = type("S", (), {"run": staticmethod(full_disk), "budget": None,
                          "particles": staticmethod(lambda c: c["bulk"])})()
    monkeypatch.setattr(runner, "_scene", lambda case: fake)
    out = tmp_path / "results"
    code = main([str(QUICK.parent), "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and "the disk is full" in err and "w001_50.vtk" in err and "Traceback" not in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "disk is full" in s["error"]


def test_calibrate_mistakes_are_clear_errors(tmp_path, cli):
    """Calibration inputs are checked before any FE model is built: a measured file with the
    wrong header, a non-number, a run folder that is not one, an unknown parameter."""
    bad = tmp_path / "m.csv"
    bad.write_text("x,y,z\n0.5,0.0,-0.01\n")
    assert_user_error(cli("calibrate", tmp_path, "--measured", bad), str(bad), "lacks w", "x [m],y [m],w [m]")
    bad.write_text("x [m],y [m],w [m]\n0.5,0.0,oops\n")
    assert_user_error(cli("calibrate", tmp_path, "--measured", bad), "line 2", "not 3 numbers")
    good = ROOT / "docs" / "examples" / "measured_profiles.csv"
    assert_user_error(cli("calibrate", tmp_path, "--measured", good), "not a run's results folder")
    assert_user_error(cli("calibrate", tmp_path, "--measured", good, "--params", "G_XY"), "G_XY", "G_LT, E_T")


def test_a_hostfile_must_be_named_absolutely(tmp_path, cli):
    """LIGGGHTS starts in the run's own folder: a relative hostfile would not be found there."""
    d = make_case(tmp_path, lambda t: t.replace("[dem]\n", '[dem]\nlauncher_args = ["--hostfile", "hosts.txt"]\n'))
    assert_user_error(cli("check", d), "dem.launcher_args", "absolute path of an existing file", "hosts.txt")
    hosts = tmp_path / "hosts.txt"
    hosts.write_text("localhost slots=2\n")
    (d / "case.toml").write_text((d / "case.toml").read_text().replace('"hosts.txt"', f'"{hosts}"'))
    res = cli("check", d)
    assert res.returncode == 0, res.stderr
