"""The type stubs describe the extension as built: every class, function
and public member in `_native.pyi` exists, and every public member of the
extension is in the stubs."""

import ast
from pathlib import Path

import panelshield
from panelshield import _native

STUB = Path(panelshield.__file__).with_name("_native.pyi")
ALIASES = {"JSON", "StepDict", "PlanLike", "SnapshotLike", "TraceStep", "Vector6", "PlannerFn", "PrefixVerdict"}


def stub_names():
    tree = ast.parse(STUB.read_text())
    classes, functions, values = {}, set(), set()
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            members = set()
            for b in node.body:
                if isinstance(b, ast.FunctionDef):
                    members.add(b.name)
                elif isinstance(b, ast.AnnAssign) and isinstance(b.target, ast.Name):
                    members.add(b.target.id)
            classes[node.name] = members
        elif isinstance(node, ast.FunctionDef):
            functions.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            values.add(node.target.id)
        elif isinstance(node, ast.Assign):
            values.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return classes, functions, values - ALIASES


def test_stubs_match_the_extension():
    classes, functions, values = stub_names()
    public = {n for n in dir(_native) if not n.startswith("_")} | {"__version__"}
    assert set(classes) | functions | values == public
    for name, members in classes.items():
        cls = getattr(_native, name)
        if issubclass(cls, BaseException):
            continue  # exception attributes are set on each instance (tested elsewhere)
        for m in members - {"__init__"}:
            assert hasattr(cls, m), f"{name}.{m} is in the stubs but not in the extension"
        actual = {m for m in dir(cls) if not m.startswith("_")}
        missing = actual - members
        assert not missing, f"{name}: {sorted(missing)} are not in the stubs"


def test_package_is_typed():
    assert (STUB.parent / "py.typed").exists()
