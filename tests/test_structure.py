"""The layout the architecture promises (docs/architecture.md): a small root of coupler/,
every per-kind fact inside the scene plug-ins (coupler/scenes/), so that a new scene touches its
own module and one registration line, and imports that run one way down the rooms, no cycle."""
import ast
import functools
import re
from pathlib import Path

from coupler.scenes import registry

ROOT = Path(__file__).resolve().parents[1] / "coupler"
MAX_ROOT_MODULES = 8


def test_the_root_of_coupler_keeps_few_modules():
    modules = sorted(p.name for p in ROOT.glob("*.py"))
    assert len(modules) <= MAX_ROOT_MODULES, f"coupler/ holds {len(modules)} modules: {modules}"


def _is_kind(node) -> bool:
    """`kind`, `x.kind`, `d["kind"]` or `d.get("kind")`: an expression naming a case kind."""
    if isinstance(node, ast.Name):
        return node.id == "kind"
    if isinstance(node, ast.Attribute):
        return node.attr == "kind"
    if isinstance(node, ast.Subscript):
        return isinstance(node.slice, ast.Constant) and node.slice.value == "kind"
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "get":
        return bool(node.args) and isinstance(node.args[0], ast.Constant) and node.args[0].value == "kind"
    return False


def _literals(node):
    """The string literals of a constant or a tuple/list/set of them."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return [node.value]
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return [v for e in node.elts for v in _literals(e)]
    return []


def per_kind_branches(tree, kinds) -> list[tuple[int, str]]:
    """(line, what) of every place that knows a scene kind by name: a string literal equal to a
    registered kind (a comparison, a dict key, a tuple of kinds), or a comparison of a kind
    with a literal (a kind not registered yet counts too). Messages and docstrings that mention
    a kind inside a longer text are not branches."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in kinds:
            out.append((node.lineno, f"the literal {node.value!r}"))
        elif isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            if any(_is_kind(s) for s in sides):
                lits = [v for s in sides for v in _literals(s)]
                if lits:
                    out.append((node.lineno, f"kind compared with {lits}"))
    return sorted(set(out))


def test_the_finder_sees_the_branches_it_is_meant_to_catch():
    kinds = {"conveyor", "test_rig"}
    src = ('if case["case"]["kind"] == "pipe": pass\n'
           'if kind in ("a", "b"): pass\n'
           'KEYS = {"conveyor": 1}\n'
           'x = summary.get("kind") != "test_rig"\n'
           'msg = "a conveyor or test_rig case"\n'
           'if case["case"]["kind"] == other: pass\n')
    found = per_kind_branches(ast.parse(src), kinds)
    assert sorted({line for line, _ in found}) == [1, 2, 3, 4]


def test_no_per_kind_branch_outside_the_scene_plugins():
    kinds = set(registry())
    assert {"conveyor", "test_rig", "plate_validation"} <= kinds
    bad = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT.parent)
        if rel.parts[1] == "scenes":
            continue
        for line, what in per_kind_branches(ast.parse(path.read_text()), kinds):
            bad.append(f"{rel}:{line}: {what}")
    assert not bad, "per-kind facts outside coupler/scenes/ (ask the plug-in instead):\n" + "\n".join(bad)


# --------------------------------------------------------------------------- imports run one way
ARCHITECTURE = ROOT.parent / "docs" / "architecture.md"
# An import that breaks the order and waits for a file another change holds now; each must still be
# there (the test says when one has gone: remove it here).
WAITING: set = set()  # upward imports allowed for now, each with why: none


def room_order(text: str) -> list[tuple[str, ...]]:
    """The rooms of coupler/, highest first, from the first ``coupler/`` block of
    docs/architecture.md: each line indented two spaces names a room (its folders `name/` and root
    modules `name.py`, comma-separated, up to two spaces); deeper lines continue its description."""
    block = text.split("```\ncoupler/\n", 1)[1].split("```", 1)[0]
    rooms = []
    for line in block.splitlines():
        if line.startswith("  ") and not line.startswith("   "):
            names = re.split(r"\s{2,}", line.strip())[0]
            rooms.append(tuple(n.strip() for n in names.split(",")))
    return rooms


def room_of(rel: str, rooms) -> int | None:
    """Rank of the room holding the module at ``rel`` (path in coupler/), 0 for the highest: the room
    naming the file itself (scenes/__init__.py, errors.py) before the one naming its folder."""
    folder = rel.split("/")[0] + "/" if "/" in rel else None
    for want in (rel, folder):
        for rank, names in enumerate(rooms):
            if want in names:
                return rank
    return None


@functools.cache
def module_files(root: Path = ROOT) -> dict[str, Path]:
    """Every module of the package at ``root`` by dotted name; a package is its __init__."""
    out = {}
    for p in sorted(root.rglob("*.py")):
        parts = p.relative_to(root.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    return out


def _import_module_literal(node) -> str | None:
    """The name in ``importlib.import_module("coupler.x")`` / ``import_module(...)`` / ``__import__(...)``."""
    f = node.func
    name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None
    if name in ("import_module", "__import__") and node.args and isinstance(node.args[0], ast.Constant) \
            and isinstance(node.args[0].value, str):
        return node.args[0].value
    return None


def imports_of(name: str, tree, is_package: bool, known) -> list[tuple[int, str]]:
    """(line, module) of every import of one of ``known`` in the module ``name``: module-level and
    inside functions, absolute and relative. ``import a.b`` and an import of a package count as
    importing that module (a package: its __init__); ``from a import b`` counts as importing the
    submodule a.b where b is one, else a; an import of a name inside a module, that module."""
    here = name.split(".") if is_package else name.split(".")[:-1]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join([*here[:len(here) - node.level + 1], *([node.module] if node.module else [])])
            subs = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in known]
            targets = subs if len(subs) == len(node.names) else [base, *subs]
        elif isinstance(node, ast.Call) and _import_module_literal(node):
            targets = [_import_module_literal(node)]
        else:
            continue
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name:
                found.append((node.lineno, t))
    return found


def import_graph(root: Path = ROOT) -> dict[str, dict[str, int]]:
    """module -> {module it imports: first line}, over the package at ``root``."""
    files = module_files(root)
    graph = {}
    for name, path in files.items():
        edges = graph.setdefault(name, {})
        for line, target in imports_of(name, ast.parse(path.read_text()), path.name == "__init__.py", files):
            edges.setdefault(target, line)
    return graph


def cycles(graph) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(out)


def _rel(name: str) -> str:
    """coupler.scenes.pipe.run -> scenes/pipe/run.py; a package -> its __init__.py."""
    path = module_files()[name]
    return path.relative_to(ROOT).as_posix()


def test_the_import_reader_sees_every_form(tmp_path):
    pkg = tmp_path / "coupler"
    for f, src in {"__init__.py": "", "errors.py": "",
                   "a/__init__.py": "from . import registry_name\n",
                   "a/x.py": "from . import y, registry_name\nfrom ..errors import E\n",
                   "a/y.py": "def f():\n    from coupler.b import z\n    import coupler.b\n",
                   "b/__init__.py": "import importlib\nM = importlib.import_module('coupler.a.x')\n",
                   "b/z.py": "import numpy\nfrom .. import errors\nfrom ..a.x import thing\n"}.items():
        (pkg / f).parent.mkdir(parents=True, exist_ok=True)
        (pkg / f).write_text(src)
    g = import_graph(pkg)
    assert g["coupler.a"] == {}  # a name of the package itself
    assert set(g["coupler.a.x"]) == {"coupler.a.y", "coupler.a", "coupler.errors"}
    assert set(g["coupler.a.y"]) == {"coupler.b.z", "coupler.b"}  # inside a function
    assert set(g["coupler.b"]) == {"coupler.a.x"}  # importlib with a literal
    assert set(g["coupler.b.z"]) == {"coupler.errors", "coupler.a.x"}
    assert cycles(g) == [["coupler.a.x", "coupler.a.y", "coupler.b", "coupler.b.z"]]
    rooms = room_order("```\ncoupler/\n  b/            high\n  a/, errors.py   low\n"
                       "                  more words\n  a/x.py          a file's own room\n```\n")
    assert rooms == [("b/",), ("a/", "errors.py"), ("a/x.py",)]
    assert [room_of(r, rooms) for r in ("b/z.py", "a/y.py", "a/x.py", "errors.py", "c/q.py")] == [0, 1, 2, 1, None]


def test_every_module_sits_in_a_room_of_the_stated_order():
    rooms = room_order(ARCHITECTURE.read_text())
    assert len(rooms) >= 10, rooms
    homeless = [_rel(m) for m in module_files() if room_of(_rel(m), rooms) is None]
    assert not homeless, f"modules in no room of docs/architecture.md's coupler/ block: {homeless}"
    named = {n for names in rooms for n in names}
    gone = [n for n in named if not (ROOT / n).exists()]
    assert not gone, f"rooms in docs/architecture.md that coupler/ does not hold: {gone}"


def test_imports_run_one_way_down_the_rooms():
    """A module imports from its own room or the rooms below it (docs/architecture.md), never from
    one above: module-level and function-level imports alike."""
    rooms = room_order(ARCHITECTURE.read_text())
    up, waiting = [], set()
    for m, edges in import_graph().items():
        for t, line in edges.items():
            a, b = room_of(_rel(m), rooms), room_of(_rel(t), rooms)
            if b < a:
                if (m, t) in WAITING:
                    waiting.add((m, t))
                    continue
                up.append(f"coupler/{_rel(m)}:{line} imports {t} ({', '.join(rooms[b])} above {', '.join(rooms[a])})")
    assert not up, "imports from a room above the importer's (docs/architecture.md):\n" + "\n".join(sorted(up))
    assert waiting == WAITING, f"no longer imported, remove from WAITING: {sorted(WAITING - waiting)}"


# --------------------------------------------------------------------------- every scene a package
# A scene that borrows another scene's module instead of a shared one, with why (each must still be
# there: the test says when one has gone)
BORROWED = {("coupler.scenes.pouch.dem", "coupler.scenes.pipe.dem"): "the pipe's particle material and pour fraction",
            ("coupler.scenes.pouch.run", "coupler.scenes.pipe.run"): "the pipe's forming strain of a curved belt",
            ("coupler.scenes.pouch.schema", "coupler.scenes.pipe.schema"): "the pipe's [belt] and [dem] sections"}


def test_every_scene_is_a_package_with_its_plugin():
    """Each name the registry loads is a package of coupler/scenes/ whose __init__.py assigns PLUGIN, every
    package there is one of them, and no module beside them (what scenes share) is a plug-in."""
    from coupler import scenes

    here = ROOT / "scenes"
    packages = sorted(p.parent.name for p in here.glob("*/__init__.py"))
    assert packages == sorted(scenes._MODULES), f"packages {packages}, registered {sorted(scenes._MODULES)}"

    def assigns_plugin(path):
        return any(isinstance(n, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "PLUGIN" for t in n.targets)
                   for n in ast.parse(path.read_text()).body)

    assert all(assigns_plugin(here / name / "__init__.py") for name in packages)
    assert not [p.name for p in here.glob("*.py") if assigns_plugin(p)], "a plug-in outside a scene package"
    assert {s.kind for s in registry().values()} == set(registry())


def test_no_scene_imports_another_scenes_modules():
    """What two scenes share is a module beside them (common.py, bed_keys.py, bed_fidelity.py, ...), not one
    scene's internals imported by another (BORROWED names the ones left)."""
    from coupler import scenes

    def scene_of(module):
        parts = module.split(".")
        return parts[2] if len(parts) > 2 and parts[:2] == ["coupler", "scenes"] and parts[2] in scenes._MODULES else None

    bad, borrowed = [], set()
    for m, edges in import_graph().items():
        for t, line in edges.items():
            a, b = scene_of(m), scene_of(t)
            if a and b and a != b:
                if (m, t) in BORROWED:
                    borrowed.add((m, t))
                    continue
                bad.append(f"coupler/{_rel(m)}:{line} imports {t}")
    assert not bad, "a scene importing another scene's modules (move what they share beside them):\n" + "\n".join(bad)
    assert borrowed == set(BORROWED), f"no longer imported, remove from BORROWED: {sorted(set(BORROWED) - borrowed)}"


def test_no_import_cycle_even_inside_functions():
    graph = import_graph()
    found = cycles(graph)
    lines = []
    for comp in found:
        lines.append("a cycle through " + ", ".join(comp))
        lines += [f"    coupler/{_rel(m)}:{graph[m][t]} imports {t}" for m in comp for t in graph[m] if t in comp]
    assert not found, "import cycles (module-level or inside functions):\n" + "\n".join(lines)


def test_the_layers_below_coupler_import_nothing_above_them():
    """adapters/ and meshes/ stay below coupler/, meshes/ below adapters/ (docs/architecture.md)."""
    layers = ("coupler", "adapters", "meshes")  # highest first
    bad = []
    for rank, layer in enumerate(layers[1:], 1):
        for path in sorted((ROOT.parent / layer).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and not node.level:
                    names = [node.module]
                elif isinstance(node, ast.Call) and _import_module_literal(node):
                    names = [_import_module_literal(node)]
                else:
                    continue
                bad += [f"{path.relative_to(ROOT.parent)}:{node.lineno} imports {n}" for n in names
                        if n.split(".")[0] in layers[:rank]]
    assert not bad, "imports from a layer above:\n" + "\n".join(bad)


# The engine-facing modules of adapters/: the coupler reaches them only through the registry and the FE
# engine's process (docs/architecture.md, "Two engines, two processes")
ENGINE_FACING = ("adapters.dolfinx_shell", "adapters.shell_nonlinear", "adapters.dolfinx_compat", "adapters.lu_solver",
                 "adapters.fe_server", "adapters.liggghts_process", "adapters.liggghts_scripts")


def test_the_coupler_imports_no_engine_facing_module():
    """coupler/ names no module of adapters/ that imports an engine (DOLFINx, PETSc, the LIGGGHTS
    process) or speaks its words: those are the adapters' business (the registry, fe_client)."""
    bad, read = [], 0
    for path in sorted(ROOT.rglob("*.py")):
        read += 1
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            else:
                continue
            bad += [f"{path.relative_to(ROOT.parent)}:{node.lineno} imports {n}" for n in names if n in ENGINE_FACING]
    assert read > 50 and not bad, "engine-facing modules imported by the coupler:\n" + "\n".join(bad)


# --------------------------------------------------------------------------- scene outputs outside the scenes
# Rooms that hold one scene's facts by design: baselines/ are the closed forms of particular scenes (DIN 22101
# and the Krause/Hettler model of the conveyor's idler, the rig's trough beam), imported by the scene they
# belong to. Every other room is generic and asks the plug-in (Scene hooks) for what a scene shows.
SCENE_ROOMS = ("scenes", "baselines")
# Words that name what one scene computes (a summary key, a file, a table), beside those the plug-ins name
# themselves (scene_words)
SCENE_OUTPUT_WORDS = {"bearing", "bearing_loads", "roll_forces", "roll_contact", "table1", "krause_hettler",
                      "main_resistance", "flexure_resistance", "bed_scatter", "element_types", "membrane_forces",
                      "sag_mid_m", "sag_max_m", "sag_mid_span", "ovality", "twist_hold_moment"}
# A generic module that still names a scene's output or key, waiting for a file another change holds now
# (each must still be there: the test says when one has gone)
WAITING_OUTPUTS: dict = {}


# A scene's own key that a generic room reads for its own machinery, with why
MACHINERY_KEYS = {"dem.bed_cache_limit": "the bed library's own size limit (run/bed_library.py), a key of every "
                                         "scene that keeps its beds there: the conveyor alone so far"}


@functools.cache
def scene_words() -> frozenset:
    """The names the scenes give their outputs: every StudyOutput a plug-in names (an empty summary names
    them all but the per-roll ones), each scene's history sag, the files of its figures, the conveyor's
    Table 1 keys, and SCENE_OUTPUT_WORDS."""
    from coupler.scenes.conveyor.report import TABLE1_KEYS

    words = set(SCENE_OUTPUT_WORDS) | set(TABLE1_KEYS)
    for scene in registry().values():
        words |= {o.name for o in (scene.study_outputs({}) if scene.study_outputs else [])}
        words |= {scene.sag_history_key} - {None}
        words |= {Path(f).stem for f, _ in scene.figures}
    return frozenset(words)


@functools.cache
def scene_only_keys() -> frozenset:
    """'section.key' of every case key only one scene has: that scene's own key (one that several
    scenes share, as the belts' belt.tension, is a shared fact)."""
    import collections

    have = collections.Counter(f"{s}.{k}" for scene in registry().values() for s in scene.sections
                               for k in scene.sections[s].keys)
    return frozenset(k for k, n in have.items() if n == 1 and k not in MACHINERY_KEYS)


def _docstrings(tree) -> set:
    return {id(n.body[0].value) for n in ast.walk(tree)
            if isinstance(n, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and n.body
            and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}


def scene_outputs_named(tree, words, keys) -> list[tuple[int, str]]:
    """(line, what) of every name of a scene's output in code: an identifier (a name, attribute, function,
    argument or keyword) or a key-like string literal (no spaces: a summary key, a dotted path, a file name)
    in which one of ``words`` stands as a whole ('_'-separated) part; and every case key of ``keys`` named in
    any string (an error's advice). Docstrings and comments are prose, not read."""
    docs = _docstrings(tree)
    found = []

    def named(text):
        return sorted(w for w in words if re.search(rf"(?<![A-Za-z0-9]){re.escape(w)}(?![A-Za-z0-9])", text))

    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs:
            text = node.value
            if not re.search(r"\s", text):
                found += [(node.lineno, f"{w!r} in {text!r}") for w in named(text)]
            found += [(node.lineno, f"the scene's key {k} in {text[:60]!r}")
                      for k in sorted(keys) if re.search(rf"(?<![\w.]){re.escape(k)}(?!\w)", text)]
            continue
        ident = (node.id if isinstance(node, ast.Name) else node.attr if isinstance(node, ast.Attribute)
                 else node.name if isinstance(node, (ast.FunctionDef, ast.ClassDef)) else node.arg
                 if isinstance(node, (ast.arg, ast.keyword)) and node.arg else None)
        if ident:
            found += [(node.lineno, f"{w!r} in the name {ident}") for w in named(ident)]
    return sorted(set(found))


def test_the_output_finder_sees_names_and_keys_not_prose():
    src = ('"""A docstring on bearing loads and bulk.cross_section."""\n'
           'x = s["bearing_loads_middle_station_N"]\n'
           'y = h.get("sag_mid_m")\n'
           'def bearing_table(s): pass\n'
           'msg = "Reduce bulk.cross_section."\n'
           'ok = "the bearing loads may change"  # prose, and a comment on sag_mid_m\n'
           'z = f(sag_key="sag")\n'
           'w = "metrics.Fr1a"\n')
    found = scene_outputs_named(ast.parse(src), {"bearing", "sag_mid_m", "Fr1a"}, {"bulk.cross_section"})
    assert sorted({line for line, _ in found}) == [2, 3, 4, 5, 8]


def test_generic_rooms_name_no_scene_output_or_key():
    """Outside the scene plug-ins (and the closed forms of baselines/) no module names what one scene
    computes: reports, bed combining, studies and the loop ask the plug-in (Scene.report_tables, charts,
    figures, sag_history_key, bed_outputs, study_outputs, spill_advice ...)."""
    words, keys = scene_words(), scene_only_keys()
    assert {"Fr1a", "sag_max", "sag_mid", "bearing_loads", "deflection_quad9"} <= words
    # the conveyor's own key; the conveyor's and the pouch's bulk.cross_section, and every belt's tension, are shared
    assert "belt.shell_model" in keys and "bulk.cross_section" not in keys and "dem.timestep" not in keys \
        and "belt.tension" not in keys
    bad, waiting = [], set()
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel.split("/")[0] in SCENE_ROOMS:
            continue
        found = scene_outputs_named(ast.parse(path.read_text()), words, keys)
        if found and rel in WAITING_OUTPUTS:
            waiting.add(rel)
            continue
        bad += [f"coupler/{rel}:{line}: {what}" for line, what in found]
    assert not bad, "a scene's outputs named outside the scenes (ask the plug-in through a Scene hook):\n" + "\n".join(bad)
    assert waiting == set(WAITING_OUTPUTS), f"no longer naming one, remove from WAITING_OUTPUTS: {set(WAITING_OUTPUTS) - waiting}"
