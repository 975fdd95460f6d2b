"""The FE engine in its own process (adapters/fe_client.py, adapters/fe_server.py): the real DOLFINx
shell answers through files and its control channel exactly as it answers in the coupler's process,
starts alone or under mpirun, and a dead, hung or failing engine is an engine error with its own
words, leaving no process behind."""
import json
import pickle
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from adapters import fe_protocol
from adapters.engine_error import NewtonError
from adapters.engine_process import _descendants
from adapters.fe_client import RemoteStructure
from conftest import ROOT, fe_servers, need

CASE = ROOT / "cases" / "three_idlers_quick"


def _case(**fe):
    from coupler.case.case import load_case

    return load_case(CASE).replace(fe=fe) if fe else load_case(CASE)


def _load(bm, seed=1):
    return np.random.default_rng(seed).normal(scale=5.0, size=bm.mesh.nodes.shape)  # N per node


def test_the_protocol_is_what_both_engines_have():
    """Every attribute and method a scene may ask for (adapters/fe_protocol.py) exists on the shells
    and on the process client, so no scene reaches past the protocol into one of them."""
    from adapters.dolfinx_shell import ShellModel
    from adapters.shell_nonlinear import NonlinearShellModel

    for name in fe_protocol.METHODS:
        for cls in (ShellModel, NonlinearShellModel, RemoteStructure):
            assert callable(getattr(cls, name, None)), (cls.__name__, name)
    for name in fe_protocol.ATTRIBUTES:
        assert isinstance(getattr(RemoteStructure, name, None), property), name


def test_the_engine_process_answers_bit_for_bit_as_in_process(tmp_path):
    """The quick conveyor's belt (26 190 dofs) in its own process and in this one: the same solve,
    membrane forces, strains, error-bar samples and tension update give identical float64 bits (the
    exchange is .npz and pickle, no text rounding), and the step's files are in the engine's folder."""
    need("dolfinx")
    from coupler.scenes.conveyor import model as conveyor_model

    bm, local = conveyor_model.build_model(_case(process="in_process"))
    bm2, remote = conveyor_model.build_model(_case(), tmp_path / "fe")
    try:
        assert isinstance(remote, RemoteStructure) and remote.n_dofs == local.n_dofs
        F = _load(bm)
        a, b = local.solve(F, self_weight=True), remote.solve(F, self_weight=True)
        for k in ("u", "reactions", "moments", "rotations", "dofs"):
            assert np.array_equal(getattr(a, k), getattr(b, k)), k
        assert np.array_equal(np.load(tmp_path / "fe" / "load.npz")["nodal_forces"], F)
        assert np.array_equal(np.load(tmp_path / "fe" / "solution.npz")["u"], a.u)
        assert np.array_equal(local.membrane_forces(a).N, remote.membrane_forces(b).N)
        assert np.array_equal(local.strains(a).strains, remote.strains(b).strains)
        for x, y in zip(local.solve_many([F, 2 * F], True), remote.solve_many([F, 2 * F], True)):
            assert np.array_equal(x.u, y.u)
        assert local.area == remote.area and np.array_equal(local.weight, remote.weight)
        assert local.section.A.tolist() == remote.section.A.tolist()
        local.update_tension(5e3)
        remote.update_tension(5e3)
        assert np.array_equal(local.solve(F, True).u, remote.solve(F, True).u)
    finally:
        remote.close()
    assert not fe_servers()


def test_the_coupler_side_never_imports_the_fe_engine():
    """Building and solving the belt through the engine process loads no DOLFINx, PETSc or MPI into
    the coupler (a fresh interpreter: this one has them from other tests)."""
    need("dolfinx")
    code = ("import sys, numpy as np; sys.path.insert(0, %r)\n"
            "from coupler.case.case import load_case\nfrom coupler.scenes.conveyor import model as conveyor_model\n"
            "import adapters.registry as r; r.versions()\n"
            "bm, m = conveyor_model.build_model(load_case(%r)); m.solve(np.zeros_like(bm.mesh.nodes), True)\n"
            "m.membrane_forces(m.solve(None, True)); m.close()\n"
            "print(sorted({k.split('.')[0] for k in sys.modules} & {'dolfinx', 'petsc4py', 'mpi4py', 'ufl', 'basix'}))"
            % (str(ROOT), str(CASE)))
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip().splitlines()[-1] == "[]"


def test_an_engine_started_ahead_is_the_one_that_builds_the_model(tmp_path):
    """The runner starts the FE engine's interpreter and imports ahead (fe_client.prestart): the next
    structure of the same launch parameters is built by that very process, which then answers."""
    need("dolfinx")
    from adapters import fe_client
    from adapters.interfaces import ShellMaterial, Support
    from meshes.plate_geometry import plate_mesh

    fe_client.prestart()
    (ahead,) = fe_servers()
    mesh = plate_mesh(1.0, 0.2, 0.1, "quad9")
    clamp = np.flatnonzero(mesh.nodes[:, 0] < 1e-9)
    m = RemoteStructure("dolfinx_shell", mesh, ShellMaterial.isotropic(2e8, 0.3, 0.01, 10.0),
                        [Support(clamp, (0, 1, 2), rotations=(0, 1, 2))], {}, workdir=tmp_path / "fe")
    try:
        assert fe_servers() == [ahead] and m.proc.pid == ahead
        assert np.all(m.solve(None, True).u[:, 2] <= 0.0)  # a clamped plate under its weight hangs down
    finally:
        m.close()
    assert not fe_servers()


def test_a_solution_sent_back_goes_as_its_key_while_the_engine_holds_it(tmp_path):
    """membrane_forces or strains of a solution the engine returned: the request carries its key, not
    its arrays (an error-bar sample's strains cost no second transfer); once the engine has dropped it
    (more than fe_exchange.HELD solutions later) the whole solution goes, and the answer is the same."""
    need("dolfinx")
    from adapters import fe_exchange as ex
    from adapters.interfaces import ShellMaterial, Support
    from meshes.plate_geometry import plate_mesh

    mesh = plate_mesh(1.0, 0.2, 0.1, "quad9")
    clamp = np.flatnonzero(mesh.nodes[:, 0] < 1e-9)
    m = RemoteStructure("dolfinx_shell", mesh, ShellMaterial.isotropic(2e8, 0.3, 0.01, 10.0),
                        [Support(clamp, (0, 1, 2), rotations=(0, 1, 2))], {}, workdir=tmp_path / "fe")
    try:
        first = m.solve(None, True)
        whole = len(pickle.dumps(first))
        held = m.membrane_forces(first)
        assert (tmp_path / "fe" / ex.REQUEST).stat().st_size < 0.1 * whole
        m.solve_many([np.ones((len(mesh.nodes), 3))] * ex.HELD, True)  # the first one is dropped now
        again = m.membrane_forces(first)
        assert (tmp_path / "fe" / ex.REQUEST).stat().st_size > 0.9 * whole
        assert np.array_equal(held.N, again.N)
    finally:
        m.close()


def test_the_engine_runs_under_mpirun(tmp_path):
    """fe.launcher = 'mpirun': the engine is started by Open MPI's launcher (an mpirun below this
    process) and answers as the singleton does."""
    need("mpirun")
    need("dolfinx")
    from coupler.scenes.conveyor import model as conveyor_model

    bm, direct = conveyor_model.build_model(_case(), tmp_path / "a")
    bm, launched = conveyor_model.build_model(_case(launcher="mpirun"), tmp_path / "b")
    try:
        names = [open(f"/proc/{p}/comm").read().strip() for p in _descendants(os.getpid()) if os.path.exists(f"/proc/{p}")]
        assert "mpirun" in names, names
        F = _load(bm, 2)
        assert np.array_equal(direct.solve(F, True).u, launched.solve(F, True).u)
    finally:
        direct.close()
        launched.close()
    assert not fe_servers()


@pytest.mark.parametrize("scene", ["conveyor linear", "conveyor nonlinear", "pipe contact"])
def test_the_fe_engine_on_two_ranks_answers_as_on_one(tmp_path, scene):
    """fe.ranks = 2 under mpirun: the shell's LU factorised and solved by MUMPS on both ranks
    (adapters/lu_solver.py) gives the one-rank answer to the direct solver's round-off. Bound: a
    backward-stable LU's error is eps x cond(K); the belts' K have cond ~1e6-1e8 (membrane against
    bending stiffness), so 1e-9 of the largest displacement and reaction is a bound with margin
    (measured 4e-14 linear, 6e-15 nonlinear, 1e-12 with the pipe's contact active set)."""
    need("mpirun")
    need("dolfinx")
    from coupler.case.case import load_case
    from coupler.scenes.conveyor import model as conveyor_model
    from coupler.scenes.pipe import run as pipe_run

    if scene.startswith("pipe"):
        case, build = load_case(ROOT / "cases" / "pipe_quick"), pipe_run.build_model
    else:
        case, build = _case().replace(belt={"shell_model": scene.split()[1]}), conveyor_model.build_model
    mesh, one = build(case, tmp_path / "one")
    mesh, two = build(case.replace(fe={"ranks": 2, "launcher": "mpirun"}), tmp_path / "two")
    try:
        F = np.zeros_like(mesh.mesh.nodes)  # the pipe: its own weight and forming prestress
        if not scene.startswith("pipe"):  # a bed's worth of downward nodal forces, about 1 N each
            F[:, 2] = -np.abs(np.random.default_rng(3).normal(size=len(F)))
        a, b = one.solve(F, True), two.solve(F, True)
        for k in ("u", "reactions"):
            x, y = getattr(a, k), getattr(b, k)
            assert np.abs(x - y).max() <= 1e-9 * np.abs(x).max(), (k, np.abs(x - y).max() / np.abs(x).max())
        if not scene.startswith("pipe"):  # the error bars' block solve through the distributed factor
            for x, y in zip(one.solve_many([F, 1.1 * F], True), two.solve_many([F, 1.1 * F], True)):
                assert np.abs(x.u - y.u).max() <= 1e-9 * np.abs(x.u).max()
    finally:
        one.close()
        two.close()
    assert not fe_servers()


def test_killing_the_fe_engine_mid_run_fails_the_run_and_resume_ends_on_the_uninterrupted_result(micro_conveyor, tmp_path, cli):
    """The FE process of a two-way run killed during its first window: the run stops at once with
    status 'failed' and an engine error naming the FE engine's call, LIGGGHTS is stopped too (no
    orphan), and `--resume` starts a new FE process and ends as the uninterrupted run did, within 3
    combined standard errors (a serial LIGGGHTS restart is exact: the numbers come out identical).
    The small conveyor (conftest.MICRO_CONVEYOR): its uninterrupted run the reference."""
    need("liggghts")
    from conftest import micro_conveyor_case

    _, _, ref = micro_conveyor
    case = micro_conveyor_case(tmp_path / "case")
    out = case / "results"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.Popen([sys.executable, "-m", "coupler", str(case), "--quiet"], cwd=ROOT, env=env, text=True,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)

    def at_iteration():
        try:
            return pickle.loads((out / "dem" / "checkpoint.pkl").read_bytes())["loop"].iteration
        except (OSError, EOFError, pickle.UnpicklingError, KeyError):
            return 0

    t0 = time.time()
    while at_iteration() < 1 and p.poll() is None and time.time() - t0 < 300:
        time.sleep(0.2)
    assert at_iteration() == 1, "no checkpoint of iteration 1 appeared"
    engines = [q for q in _descendants(p.pid)]
    fe = [q for q in engines if b"adapters.fe_server" in open(f"/proc/{q}/cmdline", "rb").read()]
    assert len(fe) == 1
    os.kill(fe[0], signal.SIGKILL)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 2 and "FE engine" in err and "SIGKILL" in err and "Traceback" not in err, err[-3000:]
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "FE engine" in s["error"]
    assert not [q for q in engines if os.path.exists(f"/proc/{q}") and "zombie" not in open(f"/proc/{q}/status").read().lower()]

    res = cli(case, "--quiet", "--resume")
    assert res.returncode == 0, res.stderr[-3000:]
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "done" and s["resumed"][-1]["from_iteration"] == 1
    assert s["iterations"] == ref["iterations"] and s["ended_by"] == ref["ended_by"]
    got, want = s["bearing_loads_middle_station_N"], ref["bearing_loads_middle_station_N"]
    se1, se2 = s["bearing_loads_middle_station_se_N"], ref["bearing_loads_middle_station_se_N"]
    for k in got:
        assert abs(got[k] - want[k]) <= 3 * (se1[k] ** 2 + se2[k] ** 2) ** 0.5, (k, got[k], want[k])


def test_an_error_inside_the_engine_comes_back_as_itself_and_the_engine_answers_on(tmp_path):
    """An engine error raised in the FE process (here a Newton failure, which the scenes report as
    a failed run) reaches the coupler as the same exception with its own words; a call outside the
    protocol is refused; the engine then answers the next call."""
    need("dolfinx")
    from adapters.interfaces import ShellMaterial, Support
    from meshes.plate_geometry import plate_mesh

    mesh = plate_mesh(1.0, 0.2, 0.1, "quad9")
    ends = np.flatnonzero((mesh.nodes[:, 0] < 1e-9) | (mesh.nodes[:, 0] > 1 - 1e-9))
    # a slack strip (no tension) under a load far beyond what it carries: Newton gives up
    m = RemoteStructure("dolfinx_shell_nonlinear", mesh, ShellMaterial.isotropic(2e6, 0.3, 0.002, 1.0),
                        [Support(ends, (0, 1, 2))], {"tension": 0.0, "axis": (1, 0, 0), "max_iter": 3,
                                                     "n_steps": 1, "min_step": 0.5},
                        workdir=tmp_path / "fe")
    try:
        F = np.zeros((len(mesh.nodes), 3))
        F[:, 2] = -1e5
        with pytest.raises(NewtonError) as err:
            m.solve(F)
        assert "no equilibrium" in str(err.value)
        with pytest.raises(AttributeError, match="protocol"):
            m._call("_assemble_and_factorise")
        assert np.array_equal(m.solve(np.zeros_like(F)).u, np.zeros_like(F))  # unloaded: u = 0 exactly
    finally:
        m.close()


def test_a_structure_that_cannot_be_built_says_why_and_leaves_nothing(tmp_path):
    need("dolfinx")
    from adapters.interfaces import ShellMaterial, Support
    from meshes.plate_geometry import plate_mesh

    mesh = plate_mesh(1.0, 0.2, 0.25, "quad9")
    with pytest.raises(Exception) as err:  # a support on a node the mesh does not have
        RemoteStructure("dolfinx_shell", mesh, ShellMaterial.isotropic(2e8, 0.3, 0.01, 10.0),
                        [Support(np.array([10 ** 6]), (0, 1, 2))], {}, workdir=tmp_path / "fe")
    assert "in the FE engine process" in "".join(getattr(err.value, "__notes__", []))  # its own traceback
    assert not fe_servers()




@pytest.mark.parametrize("fe, key, words", [
    ('ranks = 2', "fe.launcher", "'mpirun' or 'srun' when fe.ranks > 1"),
    ('ranks = 2\nlauncher = "mpirun"\nprocess = "in_process"', "fe.process", "'external' when fe.ranks > 1"),
    ('launcher = "mpirun"\nlauncher_args = ["--hostfile", "hosts"]', "fe.launcher_args", "absolute path"),
    ('timeout = 0.0', "fe.timeout", "> 0"),
])
def test_a_wrong_fe_section_is_one_paragraph_naming_its_key(tmp_path, fe, key, words):
    """The [fe] keys are checked with the case (and the launcher's files before any engine starts):
    the message names case.toml, the key and what is allowed."""
    from coupler.case.case import load_case
    from coupler.errors import CaseError
    from coupler.run import runner

    (tmp_path / "case.toml").write_text((CASE / "case.toml").read_text() + f"\n[fe]\n{fe}\n")
    with pytest.raises(CaseError) as err:
        runner.preflight(load_case(tmp_path))
    text = str(err.value)
    assert str(tmp_path / "case.toml") in text and f"'{key}'" in text and words in text, text
