"""Stage boundaries: perception/ and planning/ are pure libraries; sim/ never reaches into them."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FORBIDDEN = {
    "common": {"sim", "perception", "planning", "assist"},
    "perception": {"sim", "planning", "assist", "pybullet"},
    "planning": {"sim", "perception", "assist", "pybullet"},
    "sim": {"perception", "planning", "assist"},
}


def imported_roots(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    roots = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            roots.add(node.module.split(".")[0])
    return roots


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_respect_stage_boundaries(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files, f"{package}/ has no modules"
    bad = {str(f.relative_to(ROOT)): sorted(imported_roots(f) & FORBIDDEN[package]) for f in files}
    assert {k: v for k, v in bad.items() if v} == {}


_CLIENT_FREE = {"connect", "getMatrixFromQuaternion", "getQuaternionFromEuler", "getEulerFromQuaternion",
                "computeViewMatrix", "multiplyTransforms", "invertTransform", "computeProjectionMatrix",
                "computeProjectionMatrixFOV", "isNumpyEnabled", "getDataPath"}


def test_no_default_pybullet_client():
    """Every PyBullet call that touches a world names its client (physicsClientId=...)."""
    for f in sorted((ROOT / "sim").rglob("*.py")) + sorted((ROOT / "assist").rglob("*.py")):
        tree = ast.parse(f.read_text())
        aliases = {a.asname or a.name for n in ast.walk(tree) if isinstance(n, ast.Import)
                   for a in n.names if a.name == "pybullet"}
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
                    and isinstance(node.func.value, ast.Name) and node.func.value.id in aliases \
                    and node.func.attr not in _CLIENT_FREE and not node.func.attr.isupper():
                kws = {k.arg for k in node.keywords}
                assert "physicsClientId" in kws, f"{f.name}:{node.lineno} {node.func.attr}() without physicsClientId"


# ----------------------------------------------------------------------------- inside assist/
# Which rooms of assist/ may import which (docs/architecture.md). The control code (docking,
# shared_control, intent) never sees the evaluation, the scripted users, drawing or the CLI; intent
# is pure reasoning over locations and joystick input.
ASSIST_FORBIDDEN = {
    "intent": {"sim", "planning", "perception", "pybullet", "assist.docking", "assist.shared_control", "assist.users",
               "assist.evaluation", "assist.draw", "assist.commands", "assist.experiments", "assist.runner"},
    "docking": {"sim", "assist.shared_control", "assist.users", "assist.evaluation", "assist.draw", "assist.commands",
                "assist.experiments", "assist.runner"},
    "shared_control": {"sim", "assist.users", "assist.evaluation", "assist.draw", "assist.commands",
                       "assist.experiments", "assist.runner"},
    "users": {"sim", "planning", "assist.docking", "assist.shared_control", "assist.evaluation", "assist.draw",
              "assist.commands", "assist.experiments", "assist.runner"},
    "evaluation": {"assist.draw", "assist.commands", "assist.experiments", "assist.runner"},
    "draw": {"assist.commands", "assist.experiments", "assist.runner"},
    "experiments": {"assist.commands"},
}


def imported_modules(path: Path) -> set[str]:
    """Every absolute module name `path` imports (from-imports also as module.name)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}
    return out


def _hits(mods: set[str], forbidden: set[str]) -> list[str]:
    return sorted(m for m in mods for f in forbidden if m == f or m.startswith(f + "."))


@pytest.mark.parametrize("room", sorted(ASSIST_FORBIDDEN))
def test_assist_rooms_import_only_what_they_may(room):
    files = sorted((ROOT / "assist" / room).rglob("*.py"))
    assert files, f"assist/{room}/ has no modules"
    bad = {str(f.relative_to(ROOT)): _hits(imported_modules(f), ASSIST_FORBIDDEN[room]) for f in files}
    assert {k: v for k, v in bad.items() if v} == {}


def _module_name(f: Path) -> str:
    parts = list(f.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _project_modules() -> dict[str, Path]:
    return {_module_name(f): f for pkg in ("common", "perception", "planning", "sim", "assist")
            for f in sorted((ROOT / pkg).rglob("*.py"))}


def test_nothing_imports_a_command_or_the_cli():
    """CLI modules are leaves: only the CLI finds the commands, and only __main__ imports the CLI."""
    bad = {}
    for name, f in _project_modules().items():
        if name.startswith("assist.commands") or name in ("assist.cli", "assist.__main__"):
            continue
        hits = _hits(imported_modules(f), {"assist.commands", "assist.cli"})
        if hits:
            bad[name] = hits
    assert bad == {}


def test_draw_is_imported_only_by_commands_and_experiments():
    bad = {}
    for name, f in _project_modules().items():
        if name.split(".")[:2] in (["assist", "commands"], ["assist", "experiments"], ["assist", "draw"]):
            continue
        hits = _hits(imported_modules(f), {"assist.draw"})
        if hits:
            bad[name] = hits
    assert bad == {}


def test_no_import_cycles():
    mods = _project_modules()
    graph = {}
    for name, f in mods.items():
        deps = set()
        for m in imported_modules(f):
            while m and m not in mods:
                m = m.rpartition(".")[0]
            if m and m != name:
                deps.add(m)
        graph[name] = deps
    cycles, state = [], {}

    def visit(n, stack):
        state[n] = 1
        stack.append(n)
        for d in sorted(graph[n]):
            if state.get(d) == 1:
                cycles.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d, stack)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n, [])
    assert cycles == []


def test_imports_inside_functions_say_why():
    """An import inside a function defers a heavy or optional dependency; a comment on its line or the
    line above says which."""
    bad = []
    for f in sorted((ROOT / "assist").rglob("*.py")):
        lines = f.read_text().splitlines()
        tree = ast.parse("\n".join(lines))
        for fn in ast.walk(tree):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    here, above = lines[node.lineno - 1], lines[node.lineno - 2] if node.lineno > 1 else ""
                    if "#" not in here and not above.strip().startswith("#"):
                        bad.append(f"{f.relative_to(ROOT)}:{node.lineno}")
    assert sorted(set(bad)) == []


def test_assist_modules_and_functions_stay_small():
    """No module over 400 lines and no function over 80 in assist/."""
    big = []
    for f in sorted((ROOT / "assist").rglob("*.py")):
        text = f.read_text()
        if len(text.splitlines()) > 400:
            big.append(f"{f.relative_to(ROOT)}: {len(text.splitlines())} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.end_lineno - node.lineno + 1 > 80:
                big.append(f"{f.relative_to(ROOT)}:{node.lineno} {node.name}: {node.end_lineno - node.lineno + 1} lines")
    assert big == []
