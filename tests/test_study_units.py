"""Unit tests of the study's own logic: study.toml expansion and names, error
paragraphs, the case writer, the local pool's core accounting (fake runs), the Slurm
script, and the mpirun refusal. No engine runs here (the integration test is
tests/test_study_run.py)."""
import tomllib
from pathlib import Path
from types import SimpleNamespace

import pytest

from conftest import ROOT
from coupler.errors import CaseError, UserError
from coupler.study import slurm, toml_out
from coupler.run.local import run_pool
from coupler.study.runs import prepare
from coupler.study.spec import load_study

QUICK = ROOT / "cases" / "three_idlers_quick"


def write_study(folder: Path, body: str, base=QUICK) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "study.toml").write_text(f'[study]\nbase = "{base}"\n' + body)
    return folder


def test_grid_zip_and_listed_runs(tmp_path):
    s = load_study(write_study(tmp_path, """
zip = [["belt.pitch", "belt.idler_layer"]]
[axes]
"belt.tension" = {start = 5.0e3, stop = 25.0e3, step = 5.0e3}
"belt.pitch" = [0.8, 1.2]
"belt.idler_layer" = [0.08, 0.12]
[[run]]
name = "stiff"
belt_section.cord_bending_factor = 1.0
"""))
    grid = s.runs[:-1]
    assert len(grid) == 5 * 2  # the zipped pair is one dimension, not 2 x 2
    assert {(r.values["belt.pitch"], r.values["belt.idler_layer"]) for r in grid} == {(0.8, 0.08), (1.2, 0.12)}
    assert [r.values["belt.tension"] for r in grid[::2]] == [5e3, 10e3, 15e3, 20e3, 25e3]  # stop included
    assert grid[0].name == "tension_5000__pitch_0.8__idler_layer_0.08"
    assert s.runs[-1].name == "stiff" and s.runs[-1].values == {"belt_section.cord_bending_factor": 1.0}
    assert [r.index for r in s.runs] == list(range(11))


def test_names_keep_full_precision_only_where_needed(tmp_path):
    s = load_study(write_study(tmp_path, '[axes]\n"belt.tension" = [1.0000001e4, 1.0000002e4, 2e4]\n'))
    names = [r.name for r in s.runs]
    assert len(set(names)) == 3 and names[2].startswith("tension_")


@pytest.mark.parametrize("body, key", [
    ('[axes]\n"tension" = [1.0]\n', "axes.tension"),
    ('[axes]\n"belt.tension" = []\n', "axes.belt.tension"),
    ('[axes]\n"belt.tension" = {start = 5.0, stop = 1.0, step = 1.0}\n', "axes.belt.tension"),
    ('zip = [["belt.tension", "belt.pitch"]]\n[axes]\n"belt.tension" = [1.0]\n"belt.pitch" = [1.0, 2.0]\n',
     "study.zip"),
    ('[axis]\n"belt.tension" = [1.0]\n', "axis"),
    ('[[run]]\nname = "a"\n"belt.tension" = 1.0\n[[run]]\nname = "a"\n"belt.tension" = 2.0\n', "run"),
])
def test_study_file_errors_name_the_key(tmp_path, body, key):
    with pytest.raises(CaseError) as exc:
        load_study(write_study(tmp_path, body))
    assert exc.value.key == key and str(tmp_path / "study.toml") in str(exc.value)


def test_bad_axis_value_is_the_cases_error_said_of_the_study(tmp_path):
    study = load_study(write_study(tmp_path, '[axes]\n"belt.tension" = [1.0e4, -5.0]\n'))
    with pytest.raises(CaseError) as exc:
        prepare(study)
    msg = str(exc.value)
    assert msg.startswith(f"{tmp_path / 'study.toml'}: key 'axes.belt.tension'") and "-5.0" in msg and "> 0" in msg
    assert not (tmp_path / "runs").exists()  # validated before any run folder was written


def test_interaction_of_values_names_the_run(tmp_path):
    study = load_study(write_study(tmp_path, '[axes]\n"belt.pitch" = [0.1]\n'))
    with pytest.raises(UserError, match=r"run 'pitch_0.1' \(belt.pitch = 0.1.*belt.element_size"):
        prepare(study)


def test_cli_error_is_one_paragraph(tmp_path, cli):
    write_study(tmp_path, '[axes]\n"belt.spans" = [2.5]\n')
    res = cli("study", tmp_path, "--dry-run")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.count("\n") == 1 and "axes.belt.spans" in res.stderr and "an integer" in res.stderr


def test_dry_run_lists_runs_with_estimates(tmp_path, cli):
    res = cli("study", ROOT / "studies" / "tension_sweep", "--dry-run")
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert any(line.startswith("0  tension_5000") and "4311" in line for line in lines)
    assert any(line.startswith("4  tension_25000") for line in lines)
    assert "core-hours" in lines[-1]


def test_case_writer_round_trips():
    data = {"case": {"name": "x \"q\" ü", "kind": "conveyor"}, "belt": {"tension": 1e4, "spans": 2, "ok": True},
            "dem": {"extra_commands": ["a", "b"], "timestep": 2.5e-5}}
    assert tomllib.loads(toml_out.dumps(data, "two\nlines")) == data


class FakeJob:
    """A run that ends after a few polls; records how many ranks run at once."""
    live = []
    peak = 0

    def __init__(self, run, how):
        self.run, self.how, self.polls, self.log = run, how, 0, run.results / "run.log"
        FakeJob.live.append(self)
        FakeJob.peak = max(FakeJob.peak, sum(j.run.ranks for j in FakeJob.live))

    def poll(self):
        self.polls += 1
        if self.polls < self.run.length:
            return None
        FakeJob.live.remove(self)
        return 0

    def fraction(self):
        return self.polls / self.run.length

    def stop(self):
        FakeJob.live.remove(self)
        return 143


def fake_runs(tmp_path, ranks, length=3):
    return [(SimpleNamespace(name=f"r{i}", ranks=r, estimate_s=10.0, length=length, results=tmp_path / f"r{i}",
                             dir=tmp_path / f"r{i}"), "pending") for i, r in enumerate(ranks)]


def test_pool_fills_cores_and_never_oversubscribes(tmp_path, capsys):
    FakeJob.live, FakeJob.peak = [], 0
    codes = run_pool(fake_runs(tmp_path, [2, 1, 1, 2, 1]), cores=3, start=FakeJob, poll=0, every=0,
                     sleep=lambda s: None)
    assert codes == {f"r{i}": 0 for i in range(5)}
    assert FakeJob.peak == 3  # filled (2 + 1), never above the 3 cores
    err = capsys.readouterr().err
    assert "study" in err and "ETA" in err and "r4: no summary" in err


def test_pool_refuses_a_run_larger_than_the_machine(tmp_path):
    with pytest.raises(UserError, match="dem.ranks = 4 cores.*has 2"):
        run_pool(fake_runs(tmp_path, [1, 4]), cores=2, start=FakeJob)


def test_pool_stops_running_runs_on_interrupt(tmp_path):
    FakeJob.live, FakeJob.peak = [], 0
    calls = []

    def sleep(s):
        calls.append(s)
        if len(calls) == 2:
            raise KeyboardInterrupt("SIGTERM")

    with pytest.raises(KeyboardInterrupt):
        run_pool(fake_runs(tmp_path, [1, 1, 1], length=100), cores=2, start=FakeJob, poll=0, sleep=sleep)
    assert FakeJob.live == []  # both running fakes were stopped


def test_slurm_script_per_ranks_with_container(tmp_path):
    study = load_study(write_study(tmp_path, """
[axes]
"dem.ranks" = [1, 2]
"belt.tension" = [5.0e3, 1.0e4]
[slurm]
container = "img.sif"
partition = "short"
options = ["--mem=4G"]
"""))
    runs = prepare(study)
    paths = slurm.write_scripts(study, runs)
    assert [p.name for p in paths] == [f"{study.name}-ranks1.sbatch", f"{study.name}-ranks2.sbatch"]
    two = paths[1].read_text()
    assert "#SBATCH --ntasks=2" in two and "#SBATCH --array=2-3" in two and "#SBATCH --partition=short" in two
    assert "#SBATCH --mem=4G" in two and "#SBATCH --time=" in two
    last = two.strip().splitlines()[-1]
    assert last.startswith("exec apptainer exec --bind ") and f"{tmp_path / 'img.sif'} {slurm.IMAGE_PYTHON} -m " \
        "coupler study" in last and last.endswith('--task "$SLURM_ARRAY_TASK_ID"')


def test_array_spec():
    assert slurm.array_spec([0, 1, 2, 5, 7, 8]) == "0-2,5,7-8"
    assert slurm.array_spec([3]) == "3"


def test_task_id_out_of_range(tmp_path, cli):
    write_study(tmp_path, '[axes]\n"belt.tension" = [1.0e4]\n')
    res = cli("study", tmp_path, "--task", "3")
    assert res.returncode == 2 and "runs 0 to 0" in res.stderr and "Traceback" not in res.stderr


def test_mpirun_is_refused_in_one_line_by_rank_0_only(monkeypatch, capsys):
    from coupler import cli

    monkeypatch.setenv("OMPI_COMM_WORLD_SIZE", "2")
    monkeypatch.setenv("OMPI_COMM_WORLD_RANK", "0")
    assert cli.main(["cases/three_idlers_quick"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "-m coupler cases/three_idlers_quick' without mpirun" in err
    assert "dem.ranks = 2 in cases/three_idlers_quick/case.toml" in err
    monkeypatch.setenv("OMPI_COMM_WORLD_RANK", "1")
    with pytest.raises(SystemExit) as exc:
        cli.main(["cases/three_idlers_quick"])
    assert exc.value.code == 2 and capsys.readouterr().err == ""


def test_unset_leaves_a_base_key_out(tmp_path):
    study = load_study(write_study(tmp_path, """
unset = ["belt_section.preset"]
[set]
"belt_section.form" = "homogeneous"
[axes]
"belt_section.E_T" = [1.0e7]
"""))
    assert "preset" not in study.base_data["belt_section"]
    with pytest.raises(UserError, match="belt_section"):  # a homogeneous section needs more keys than E_T
        prepare(study)
    with pytest.raises(CaseError, match="study.unset"):
        load_study(write_study(tmp_path / "b", 'unset = ["belt.nothing"]\n[axes]\n"belt.tension" = [1.0]\n'))


def test_slurm_throttle(tmp_path):
    study = load_study(write_study(tmp_path, '[axes]\n"belt.tension" = [1.0e4, 2.0e4]\n[slurm]\nmax_running = 1\n'))
    assert "#SBATCH --array=0-1%1" in slurm.script(study, prepare(study, write=False))


def test_a_run_of_n_beds_asks_for_n_x_ranks_cores(tmp_path, capsys):
    """dem.beds = N (coupler/run/beds.py): the Slurm task of such a run gets dem.ranks x N tasks; the
    local pool counts it as that many cores, at most all of them (its beds share what it gets)."""
    study = load_study(write_study(tmp_path, '[set]\n"dem.beds" = 3\n[axes]\n"belt.tension" = [1.0e4, 2.0e4]\n'))
    runs = prepare(study, write=False)
    assert [(r.ranks, r.cpus) for r in runs] == [(1, 3), (1, 3)]
    text = slurm.script(study, runs)
    assert "#SBATCH --ntasks=3" in text and "#SBATCH --array=0-1" in text
    FakeJob.live, FakeJob.peak = [], 0
    jobs = [(SimpleNamespace(name=f"r{i}", ranks=1, cpus=c, estimate_s=10.0, length=3, results=tmp_path / f"r{i}",
                             dir=tmp_path / f"r{i}"), "pending") for i, c in enumerate((3, 1, 2))]
    peak = []

    class BedsJob(FakeJob):  # records the cores in use, counted as beds x ranks
        def __init__(self, run, how):
            super().__init__(run, how)
            peak.append(sum(min(j.run.cpus, 4) for j in FakeJob.live))

    assert run_pool(jobs, cores=4, start=BedsJob, poll=0, every=0, sleep=lambda s: None) == {"r0": 0, "r1": 0, "r2": 0}
    assert max(peak) == 4  # 3 + 1 at once, the 2-core run after: never above the 4 cores
    assert "r0: started (from the start, 3 cores" in capsys.readouterr().err
    # more beds x ranks than the machine has: the run takes all of it (its beds run in turn), not refused
    big = [(SimpleNamespace(name="b", ranks=1, cpus=8, estimate_s=1.0, length=1, results=tmp_path / "b",
                            dir=tmp_path / "b"), "pending")]
    assert run_pool(big, cores=2, start=FakeJob, poll=0, every=0, sleep=lambda s: None) == {"b": 0}


def test_mpirun_of_the_watched_command_says_it_once(tmp_path):
    """`python -m coupler` runs the case in a watched child: under mpirun's environment the refusal is
    still rank 0's one line, and another rank still leaves without a word (no watcher speaks for it)."""
    import os
    import subprocess
    import sys

    for rank, said in (("0", 1), ("1", 0)):
        env = dict(os.environ, PYTHONPATH=str(ROOT), OMPI_COMM_WORLD_SIZE="2", OMPI_COMM_WORLD_RANK=rank)
        res = subprocess.run([sys.executable, "-m", "coupler", str(QUICK)], capture_output=True, text=True, env=env,
                             cwd=tmp_path, timeout=120)
        assert res.returncode == 2 and res.stderr.count("\n") == said, res.stderr
