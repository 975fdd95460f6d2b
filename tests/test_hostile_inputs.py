"""A hostile-input corpus generated from the case schema: for every key of every scene,
values that are nan, inf, negative, zero, huge, of the wrong type; plus files in the
wrong encoding. `coupler check` must answer each with exit 0 or a one-paragraph user
error (exit 2), never a traceback. Runs in-process (no engine starts: check runs none)."""
import contextlib
import io
import math
import tomllib

import pytest

from conftest import ROOT
from coupler.case.case import sections
from coupler.cli import main

BASES = {"conveyor": ROOT / "cases" / "three_idlers_quick" / "case.toml",
         "plate_validation": ROOT / "cases" / "beam_validation_quick" / "case.toml",
         "test_rig": ROOT / "cases" / "test_rig_quick" / "case.toml"}
HOSTILE = [float("nan"), float("inf"), -float("inf"), -1.0, 0, 1e300, -1e300, "text", [1.5], True, 10**30]


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if v != v else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return "[" + ", ".join(toml_value(x) for x in v) + "]"


def toml_text(data: dict) -> str:
    out = []
    for sec, keys in data.items():
        out.append(f"[{sec}]")
        out += [f"{k} = {toml_value(v)}" for k, v in keys.items()]
        out.append("")
    return "\n".join(out)


def corpus():
    cases = []
    for kind, path in BASES.items():
        base = tomllib.loads(path.read_text())
        for sec, section in sections(kind).items():
            for key in section.keys:
                for v in HOSTILE:
                    data = {s: dict(k) for s, k in base.items()}
                    data.setdefault(sec, {})[key] = v
                    cases.append((f"{kind}-{sec}.{key}={v!r}", toml_text(data).encode()))
        text = path.read_text()
        cases += [(f"{kind}-latin1", ("# Grüße\n" + text).encode("latin-1", "replace")),
                  (f"{kind}-utf16", text.encode("utf-16")), (f"{kind}-binary", b"\x00\xff" * 50),
                  (f"{kind}-empty", b""), (f"{kind}-not-toml", b"[belt\nwidth = ")]
    return cases


CORPUS = corpus()


def test_the_corpus_is_large():
    assert len(CORPUS) >= 200, len(CORPUS)


@pytest.mark.parametrize("name,payload", CORPUS, ids=[c[0] for c in CORPUS])
def test_hostile_case_gets_an_answer_not_a_traceback(tmp_path, name, payload):
    (tmp_path / "case.toml").write_bytes(payload)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["check", str(tmp_path)])  # an uncaught exception fails the test
    assert code in (0, 2), (name, code)
    if code == 2:
        msg = err.getvalue().strip()
        assert msg.startswith("error:") and "Traceback" not in msg and "\n" not in msg, (name, msg)


# ---------------------------------------------------------------- every number has a physical bound


def number_keys():
    out = []
    for kind in BASES:
        for sec, section in sections(kind).items():
            for k, key in section.keys.items():
                if key.type in (int, float) or (key.type is list and key.item in (int, float)):
                    out.append((kind, sec, k, key))
    return out


NUMBER_KEYS = number_keys()


def answer(tmp_path, kind, changes: dict, base_text=None):
    """`coupler check` of the kind's base case with ``changes`` {'sec.key': value}: (exit code, stderr)."""
    data = tomllib.loads(base_text or BASES[kind].read_text())
    for dotted, v in changes.items():
        sec, k = dotted.split(".")
        data.setdefault(sec, {})[k] = v
    (tmp_path / "case.toml").write_text(toml_text(data))
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["check", str(tmp_path)])
    return code, err.getvalue().strip()


def refused_answer(tmp_path, base_text, changes, key, *words) -> str:
    """`coupler check` of ``base_text`` with ``changes`` refuses with one paragraph naming ``key``, what is
    allowed and each of ``words``; the message."""
    code, msg = answer(tmp_path, None, changes, base_text=base_text)
    assert code == 2, msg
    assert msg.startswith("error:") and "\n" not in msg and "Traceback" not in msg, msg
    assert f"key '{key}'" in msg and "Allowed:" in msg, msg
    for w in words:
        assert w in msg, (w, msg)
    return msg


def test_every_number_key_has_an_upper_bound():
    """Stated in `coupler keys` (Key.allowed); a seed's bound is LIGGGHTS' int, checked with its primality."""
    unbounded = [f"{kind}: {sec}.{k}" for kind, sec, k, key in NUMBER_KEYS if key.max is None
                 and not (k == "seed" and "2147483647" in key.doc)]
    assert not unbounded, unbounded
    assert all("<=" in key.allowed() for kind, sec, k, key in NUMBER_KEYS if k != "seed")


@pytest.mark.parametrize("kind,sec,k,key", NUMBER_KEYS, ids=[f"{c[0]}-{c[1]}.{c[2]}" for c in NUMBER_KEYS])
def test_a_huge_number_is_refused_naming_its_key(tmp_path, kind, sec, k, key):
    huge = 10**30 if key.type is int else [1e300] if key.type is list else 1e300
    code, msg = answer(tmp_path, kind, {f"{sec}.{k}": huge})
    assert code == 2 and f"key '{sec}.{k}'" in msg, msg


# Inputs a corpus of a thousand generated typos found slipping through `check` (a run then died inside
# PETSc or LIGGGHTS, or the refusal named another key): each is refused, naming the key the user wrote.
SLIPPED = [
    ("conveyor", {"belt.tension": 1e300}, "'belt.tension'", "<= 1e+07, in N"),
    ("test_rig", {"belt.tension": 1e300}, "'belt.tension'", "<= 1e+07, in N"),
    ("plate_validation", {"plate.youngs_modulus": 1e300}, "'plate.youngs_modulus'", "<= 1e+12, in Pa"),
    ("conveyor", {"dem.executable": "./"}, "dem.executable = './'", "is a folder, not an executable file"),
    ("plate_validation", {"dem.executable": "./"}, "dem.executable = './'", "is a folder, not an executable file"),
    ("conveyor", {"belt.idler_layer": 1e-7}, "'belt.idler_layer'", ">= 0.005, <= 5, in m"),
    ("conveyor", {"belt.idler_layer": 0.02}, "'belt.idler_layer'", "at least half belt.element_size (0.025 m"),
    ("test_rig", {"belt.idler_layer": 1e-7}, "'belt.idler_layer'", ">= 0.005"),
    ("test_rig", {"belt.idler_layer": 0.02}, "'belt.idler_layer'", "at least half belt.element_size"),
    ("conveyor", {"coupling.tolerance_displacement": 1e300}, "'coupling.tolerance_displacement'", "<= 1"),
    ("conveyor", {"coupling.tolerance_load": 1e300}, "'coupling.tolerance_load'", "<= 1"),
    ("plate_validation", {"coupling.tolerance_load": 1e300}, "'coupling.tolerance_load'", "<= 1"),
    ("conveyor", {"dem.silence_timeout": 1e300}, "'dem.silence_timeout'", "<= 604800, in s"),
    ("conveyor", {"case.max_wall_hours": 1e300}, "'case.max_wall_hours'", "<= 8760, in h"),
    ("test_rig", {"case.max_wall_hours": 1e300}, "'case.max_wall_hours'", "<= 8760, in h"),
    ("conveyor", {"belt.roll_gap": 1e300}, "'belt.roll_gap'", "<= 0.1, in m"),
    # a gap within its bound that leaves the wing rolls off the belt: the gap is named, not the centre roll
    ("conveyor", {"belt.roll_gap": 0.09, "belt.width": 0.45}, "'belt.roll_gap'",
     "less than (belt.width - belt.centre_roll) / 2 = 0.0675 m"),
    ("conveyor", {"belt.centre_roll": 0.9}, "'belt.centre_roll'", "less than the belt width 0.8 m"),
    # too long a centre roll with the usual gap: the roll is named
    ("conveyor", {"belt.centre_roll": 0.79}, "'belt.centre_roll'", "minus the two roll gaps (0.78 m)"),
    ("test_rig", {"belt.centre_roll": 0.795}, "'belt.centre_roll'", "minus the roll gap (0.79 m)"),
    ("test_rig", {"belt.roll_gap": 0.09, "belt.width": 0.4}, "'belt.roll_gap'", "less than belt.width - belt.centre_roll"),
]


@pytest.mark.parametrize("kind,changes,key,allowed", SLIPPED, ids=[f"{c[0]}-{c[1]}" for c in SLIPPED])
def test_the_inputs_that_slipped_through_are_refused_by_check(tmp_path, kind, changes, key, allowed):
    code, msg = answer(tmp_path, kind, changes)
    assert code == 2 and key in msg and allowed in msg, msg
    assert msg.startswith("error:") and "Traceback" not in msg and "\n" not in msg


def test_the_bounds_refuse_nothing_shipped():
    """Every shipped case passes `check`, every run of every shipped study its validation."""
    from coupler.study.runs import prepare
    from coupler.study.spec import load_study

    for case in sorted((ROOT / "cases").glob("*/case.toml")):
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(["check", str(case.parent)])
        assert code == 0, (case, err.getvalue())
    for study in sorted((ROOT / "studies").glob("*/study.toml")):
        assert prepare(load_study(study.parent), write=False)


def test_a_case_folder_the_user_cannot_enter_is_a_clear_error(tmp_path, monkeypatch):
    """The operating system refuses to look inside the folder (simulated: this may run as root)."""
    import errno
    import pathlib

    real = pathlib.Path.is_file

    def refused(self):
        if self.name == "case.toml":
            raise PermissionError(errno.EACCES, "Permission denied", str(self))
        return real(self)

    monkeypatch.setattr(pathlib.Path, "is_file", refused)
    code, msg = answer(tmp_path, "plate_validation", {})
    assert code == 2 and f"error: {tmp_path}: key 'CASE_DIR' has no access (Permission denied" in msg, msg
    assert "\n" not in msg


def test_an_unreadable_case_folder_for_real(tmp_path):
    """chmod 000 for a user the permissions bind (root: run as 'nobody' through setpriv)."""
    import os
    import shutil
    import subprocess
    import sys
    import tempfile

    prefix = []
    if os.geteuid() == 0:
        if shutil.which("setpriv") is None:
            pytest.skip("root without setpriv: permissions do not bind")
        prefix = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"]
    top = tempfile.mkdtemp(prefix="coupler-noread-", dir="/tmp")  # a place 'nobody' may pass through
    try:
        os.chmod(top, 0o755)
        d = os.path.join(top, "case")
        os.mkdir(d)
        shutil.copy(BASES["plate_validation"], d)
        # 'nobody' may not pass through the clone's folder (a clone under /root): it runs a copy of
        # the packages and the interpreter the venv links to (the venv shares the system's packages)
        src = os.path.join(top, "src")
        for pkg in ("coupler", "adapters", "meshes"):
            shutil.copytree(ROOT / pkg, os.path.join(src, pkg), ignore=shutil.ignore_patterns("__pycache__"))
        os.chmod(d, 0)
        res = subprocess.run(prefix + [os.path.realpath(sys.executable), "-m", "coupler", "check", d],
                             capture_output=True, text=True, timeout=120,
                             env=dict(os.environ, PYTHONPATH=src, HOME=top), cwd=top)
        assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
        assert f"{d}: key 'CASE_DIR' has no access (Permission denied" in res.stderr
    finally:
        os.chmod(d, 0o755)
        shutil.rmtree(top)
