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
