"""Checkpoints of a coupled run (coupler/run/checkpoint.py) through the DemEngine protocol's
checkpoint/resume verbs: a small fake engine here; the real resume of a killed LIGGGHTS run is
tests/test_conveyor.py's."""
import inspect
import pickle

import pytest

from adapters.interfaces import DemCheckpoint, DemEngine
from coupler.errors import UserError
from coupler.run.checkpoint import FORMAT, Checkpoints


class FakeDem:
    """Writes a restart file per checkpoint, as the LIGGGHTS adapter does."""

    def __init__(self, folder):
        self.folder, self.step = folder, 0

    def checkpoint(self, name):
        self.step += 100
        path = self.folder / f"{name}.restart"
        path.write_text("restart")
        return DemCheckpoint(str(path), {"step": self.step})


class State:
    def __init__(self, iteration):
        self.iteration = iteration


def _points(tmp_path):
    case = tmp_path / "case.toml"
    case.write_text("[case]\nname = 'x'\n")
    cp = Checkpoints(tmp_path, case)
    cp.folder.mkdir()
    return cp, case


def test_a_checkpoint_round_trips_and_only_the_newest_restart_is_kept(tmp_path):
    cp, _ = _points(tmp_path)
    dem = FakeDem(cp.folder)
    cp.save(State(1), dem, {"sag": 1.0})
    first = cp.load()["dem"]
    cp.save(State(2), dem, {"sag": 2.0})
    data = cp.load()
    assert isinstance(data["dem"], DemCheckpoint) and data["dem"].engine_state == {"step": 200}
    assert data["loop"].iteration == 2 and data["scene"] == {"sag": 2.0} and cp.resumable() == 2
    assert not (cp.folder / "checkpoint_it001.restart").exists() and first.restart != data["dem"].restart
    assert (cp.folder / "checkpoint_it002.restart").is_file()


def test_an_edited_case_or_an_old_format_is_refused(tmp_path):
    cp, case = _points(tmp_path)
    cp.save(State(1), FakeDem(cp.folder), {})
    case.write_text("[case]\nname = 'y'\n")
    with pytest.raises(UserError, match="changed since"):
        cp.load()
    # a checkpoint of format 1 held the DEM state as a dict: refused with its own message
    data = pickle.loads(cp.path.read_bytes())
    data.update(format=FORMAT - 1, dem={"restart": data["dem"].restart})
    cp.path.write_bytes(pickle.dumps(data))
    with pytest.raises(UserError, match="another version"):
        cp.load()
    assert cp.resumable() is None


def test_the_liggghts_adapter_has_every_verb_of_the_protocol():
    from adapters.liggghts_adapter import LiggghtsDEM

    verbs = [n for n, v in vars(DemEngine).items() if callable(v) and not n.startswith("_")]
    assert {"checkpoint", "resume", "start", "average_forces"} <= set(verbs)
    for name in verbs:
        proto, real = inspect.signature(getattr(DemEngine, name)), inspect.signature(getattr(LiggghtsDEM, name))
        assert list(proto.parameters) == list(real.parameters), name


@pytest.mark.parametrize("damage", ["truncated", "foreign", "not a pickle", "empty"])
def test_a_damaged_or_foreign_checkpoint_is_a_clear_refusal(tmp_path, damage):
    """A kill while the state file is replaced cannot leave it half written (it is renamed into place),
    but a disk or a user can: each of these is one UserError naming the file, never a traceback."""
    cp, _ = _points(tmp_path)
    cp.save(State(1), FakeDem(cp.folder), {})
    raw = cp.path.read_bytes()
    cp.path.write_bytes({"truncated": raw[: len(raw) // 2], "foreign": pickle.dumps(["not", "a", "checkpoint"]),
                         "not a pickle": b"summary: running\n", "empty": b""}[damage])
    with pytest.raises(UserError) as err:
        cp.load()
    assert str(cp.path) in str(err.value) and "without --resume" in str(err.value)
    assert cp.resumable() is None
