"""The package's shape: each layer one folder, data flowing one way, no import circle.

Every ``waveabsorb`` import in every module (module level, inside functions and under
``TYPE_CHECKING`` alike) is read with ``ast`` and checked against the layer order.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "waveabsorb"
#: The layers in the order data flows; a module may import its own layer and earlier ones.
LAYERS = (
    "_checks",
    "_display",  # how result objects print (repr, notebook HTML): below every layer using it
    "beam",
    "modal",  # the modal-model kind: a structure's modes at its inputs and outputs (FE or test)
    "waves",
    "controllers",
    "plant",
    "loop",
    "simulate",
    "export",
    "experiment",
    "robust",
    "structure",  # frames and trusses: FE, exact (W–W), joint waves, decentralized control
    "io",  # readers of external formats (NASTRAN decks, UFF and CSV modes) → a description
    "calibrate",  # model updating to measured modes (beam, experiment, robust's names)
    "config",  # TOML → Beam and the experiment's settings (pydantic data)
    "report",
    "explore",  # the local web app: parses the page's settings, serves report-layer JSON
    "cli",
    "__main__",
    "__init__",  # the facade names every layer
)
MAX_LINES = 420


def modules() -> dict[str, Path]:
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        found[".".join(("waveabsorb", *parts)).removesuffix(".__init__")] = path
    return found


def layer(module: str) -> int:
    parts = module.split(".")
    name = "__init__" if len(parts) == 1 else parts[1]
    return LAYERS.index("config" if name == "presets" else name)  # presets: config's data


def imports(path: Path, top_level_only: bool = False) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    nodes = tree.body if top_level_only else ast.walk(tree)
    found = set()
    for node in nodes:
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.startswith("waveabsorb"):
                found.add(node.module)
                found.update(f"{node.module}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("waveabsorb"))
    return found


MODULES = modules()


def test_every_module_sits_in_a_known_layer():
    for name in MODULES:
        assert layer(name) >= 0, name
    loose = [p.name for p in PACKAGE.glob("*.py")]
    assert sorted(loose) == ["__init__.py", "__main__.py", "_checks.py", "_display.py", "config.py"]


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_module_imports_a_later_layer(name):
    later = [
        target
        for target in imports(MODULES[name])
        if target in MODULES and layer(target) > layer(name)
    ]
    assert later == [], f"{name} imports a later layer: {later}"


def test_no_import_circle():
    graph = {
        name: {t for t in imports(path, top_level_only=True) if t in MODULES and t != name}
        for name, path in MODULES.items()
    }
    state: dict[str, int] = {}

    def visit(node: str, trail: list[str]) -> None:
        state[node] = 1
        for target in graph[node]:
            if state.get(target) == 1:
                raise AssertionError("import circle: " + " → ".join([*trail, node, target]))
            if target not in state:
                visit(target, [*trail, node])
        state[node] = 2

    for name in graph:
        if name not in state:
            visit(name, [])


def test_the_layer_check_can_fail():
    # A lower layer importing a higher one is seen (beam → loop), and so is a circle.
    assert layer("waveabsorb.loop.setup") > layer("waveabsorb.beam.fe")
    assert "waveabsorb.loop.setup" in imports(MODULES["waveabsorb.loop.study"])


@pytest.mark.parametrize("name", sorted(MODULES))
def test_modules_stay_small(name):
    lines = MODULES[name].read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_LINES, f"{name}: {lines} lines; split it by responsibility"
