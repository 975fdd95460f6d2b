"""One writer of results (docs/architecture.md, the report step): a scene builds result objects
(coupler/reports/outputs.py) and coupler/reports/results.py alone dumps summary.json and writes
the CSVs, text tables, plots, pictures and fields. The greps below hold every scene to that, a new
one (coupler/scenes/<room>/) included, and every other module of coupler/ too: a module that writes
a file of its own (a lock, a log, a checkpoint, report.html, a study's files) is named in OWN_FILES
with why; the writer itself is checked on small objects."""
import ast
import csv
from pathlib import Path

import numpy as np

from coupler.reports import outputs, results

ROOT = Path(__file__).resolve().parents[1] / "coupler"
WRITER = ROOT / "reports" / "results.py"
# Methods that put bytes in a file; `X.write(...)` (and VTK's `X.Write()`) is one unless X is the writer
# module itself. json.dumps only makes a string: the write_text it feeds is the write.
WRITING_METHODS = {"write_text", "write_bytes", "savetxt", "savez", "savefig", "to_csv", "dump", "writer",
                   "DictWriter", "Write"}
# shutil's copies put a file where it was not
COPYING = {"copy", "copy2", "copyfile", "copytree", "move"}
# The modules of coupler/ that write files of their own, not a run's results, each with why
OWN_FILES = {
    "calibrate.py": "`coupler calibrate`, a command of its own after a run: calibration.json and its fit's CSV",
    "reports/report_html.py": "report.html, the page of the folder (the template's text, replaced atomically; "
                              "a failure page when it cannot be built)",
    "reports/run_report.py": "the render claim of a multi-bed run (which bed renders its scene), a lock file",
    "reports/bed_report.py": "copies a lone finished bed's files up (the writer wrote them in the bed's folder)",
    "route/cells.py": "`coupler route`'s cells folder, a study of its own: the base case's copy and study.toml of "
                      "each cell study, the return strand's FE answers kept beside them (replaced atomically)",
    "run/bed_library.py": "the bed library's entries (LIGGGHTS restarts and their record, outside the run folder)",
    "run/beds.py": "the beds' case files, the copy of the case, one bed's pictures copied up, the pool's null stream",
    "run/checkpoint.py": "a resumable run's checkpoint (pickle beside the engine's restart)",
    "run/launch.py": "a study run's log, appended",
    "run/run_folder.py": "the run folder's lock and the space kept for the last record",
    "run/runner.py": "the copy of the case and case_used.toml, the fatal-signal trace",
    "run/supervisor.py": "the watcher's copy of the child's output (run.log)",
    "scenes/conveyor/beds.py": "the bed library's candidate restart set aside in the run folder (an engine file)",
    "study/": "`coupler study`, a command of its own over many runs: its runs' cases and states, study.csv, the "
              "charts, study.html, Slurm scripts",
}


def _mode(call, first: int = 1) -> str:
    """The mode of open(path, mode) (``first`` = 1) or path.open(mode) (0); 'r' when not given."""
    args = list(call.args[first:first + 1]) + [k.value for k in call.keywords if k.arg == "mode"]
    return args[0].value if args and isinstance(args[0], ast.Constant) and isinstance(args[0].value, str) else "r"


def file_writes(tree) -> list[tuple[int, str]]:
    """(line, what) of every call in ``tree`` that writes a file itself."""
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        f = node.func
        if isinstance(f, ast.Name) and f.id == "open" and set(_mode(node)) & set("wax+"):
            found.append((node.lineno, f"open(..., {_mode(node)!r})"))
        elif isinstance(f, ast.Attribute):
            owner = f.value.id if isinstance(f.value, ast.Name) else None
            if f.attr in WRITING_METHODS and not (f.attr == "dumps" and owner != "json"):
                found.append((node.lineno, f"{owner or '...'}.{f.attr}(...)"))
            elif f.attr == "open" and set(_mode(node, 0)) & set("wax+"):
                found.append((node.lineno, f"{owner or '...'}.open({_mode(node, 0)!r})"))
            elif f.attr == "write" and owner != "results":
                found.append((node.lineno, f"{owner or '...'}.write(...)"))
            elif f.attr in COPYING and owner == "shutil":
                found.append((node.lineno, f"shutil.{f.attr}(...)"))
    return sorted(found)


def test_the_finder_sees_each_way_of_writing_a_file():
    src = ('(out / "a.txt").write_text("x")\n'
           'fh = open(p, "w")\n'
           'np.savetxt(p, a)\n'
           'w = csv.writer(fh)\n'
           'json.dump(summary, fh)\n'
           'model.write(out / "belt.xdmf", sol)\n'
           'meshio.write(str(p), m)\n'
           'with p.open("a") as fh: pass\n'
           'fig.savefig(p)\n'
           'w = vtk.vtkPNGWriter(); w.Write()\n'
           'shutil.copy(src, out / "a.png")\n'
           # not writes: reading, the writer module, a string's own dumps
           'open(p).read(); open(p, "rb"); results.write(out, items); text = p.read_text()\n'
           'tomllib.loads(s); pickle.dumps(x); json.dumps(v)\n')
    assert [line for line, _ in file_writes(ast.parse(src))] == [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]


def test_no_scene_writes_a_file_itself():
    """Every module of coupler/scenes/ (a scene's own room too) hands its files to the writer (an engine's
    file of its own named in OWN_FILES aside)."""
    bad = []
    for path in sorted((ROOT / "scenes").rglob("*.py")):
        if _own_files_of(path.relative_to(ROOT).as_posix()):
            continue
        for line, what in file_writes(ast.parse(path.read_text())):
            bad.append(f"{path.relative_to(ROOT.parent)}:{line}: {what}")
    assert not bad, ("a scene writes a result file itself (build coupler/reports/outputs.py objects and hand "
                     "them to `write` of coupler/reports/results.py):\n" + "\n".join(bad))


def _own_files_of(rel: str) -> str | None:
    return next((why for name, why in OWN_FILES.items() if rel == name or (name.endswith("/") and rel.startswith(name))),
                None)


def test_every_module_hands_its_results_to_the_writer():
    """Every module of coupler/ (the reports' too: the charts, the renderer) writes through results.py,
    or is named in OWN_FILES with the files of its own it writes; a name there that writes nothing
    any more goes."""
    bad, named = [], set()
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        found = file_writes(ast.parse(path.read_text()))
        if path == WRITER or not found:
            continue
        if _own_files_of(rel):
            named.add(next(n for n in OWN_FILES if rel == n or (n.endswith("/") and rel.startswith(n))))
            continue
        bad += [f"coupler/{rel}:{line}: {what}" for line, what in found]
    assert not bad, ("a module writes a file itself (hand coupler/reports/outputs.py objects to `write` of "
                     "coupler/reports/results.py, or name it in OWN_FILES with why):\n" + "\n".join(bad))
    assert named == set(OWN_FILES), f"named in OWN_FILES but writing nothing: {sorted(set(OWN_FILES) - named)}"


def test_summary_json_is_dumped_in_one_module():
    """json.dump(s) of anything named summary, and every CSV writer of a run, only in results.py."""
    bad = []
    for path in sorted(ROOT.rglob("*.py")):
        if path == WRITER:
            continue
        rel = path.relative_to(ROOT.parent)
        for node in ast.walk(ast.parse(path.read_text())):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)):
                continue
            owner = node.func.value.id if isinstance(node.func.value, ast.Name) else None
            named = " ".join(ast.unparse(a) for a in node.args)
            if owner == "json" and node.func.attr in ("dump", "dumps") and "summary" in named:
                bad.append(f"{rel}:{node.lineno}: json.{node.func.attr}({named})")
            # a run's results folder is filled by scenes/, reports/, run/ and coupling/ (calibrate.py and
            # study/ are commands of their own with their own files)
            if rel.parts[1] in ("scenes", "reports", "run", "coupling") and node.func.attr in ("writer", "savetxt") \
                    and owner in ("csv", "np", "numpy"):
                bad.append(f"{rel}:{node.lineno}: {owner}.{node.func.attr}")
    assert not bad, "summary.json or a result CSV written outside coupler/reports/results.py:\n" + "\n".join(bad)


def test_the_writer_writes_each_object_as_the_files_always_were(tmp_path):
    items = [outputs.Table("t.csv", {"x": np.array([0.0, 0.5]), "w": np.array([-1e-3, np.nan])}, {"x": "m"}),
             outputs.Rows("r.csv", ["source", "Fr2a [N]"], [["simulation", "401.25"]], line_end="\n"),
             outputs.Rows("b.csv", ["bed", "status"], [[0, "done, late"]]),
             outputs.Text("n.txt", "line 1\nline 2"),
             outputs.ParticleField("none.vtu", np.zeros((0, 3)))]
    written = results.write(tmp_path, items)
    assert [p.name for p in written] == ["t.csv", "r.csv", "b.csv", "n.txt"]  # no particles, no file
    assert (tmp_path / "t.csv").read_bytes() == b"x [m],w\r\n0,-0.001\r\n0.5,nan\r\n"
    assert (tmp_path / "r.csv").read_bytes() == b"source,Fr2a [N]\nsimulation,401.25\n"
    with open(tmp_path / "b.csv", newline="") as fh:  # a cell with a comma stays one cell
        assert list(csv.reader(fh)) == [["bed", "status"], ["0", "done, late"]]
    assert (tmp_path / "n.txt").read_text() == "line 1\nline 2\n"
    assert not (tmp_path / "none.vtu").exists()
