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
from coupler.case import sections
from coupler.cli import main

BASES = {"conveyor": ROOT / "cases" / "three_idlers_quick" / "case.toml",
         "plate_validation": ROOT / "cases" / "beam_validation_quick" / "case.toml"}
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
