"""The floors of the house, enforced: every import in ``assistant/`` (a lazy one inside a function
too) points down the layers, no two floors import each other, and Qt stays in ``ui/`` and
``app.py``.  Read with ``ast``, so nothing is imported and a broken module is still judged.

The floors, top first (README, "Where the code lives"); a floor may import any floor below it,
never one above, and the floors joined by ``|`` are side by side and import neither each other:

    __main__ > cli > app > ui | url_schemes > verify | doctor > session > link > sim > capture
      > traffic > protocol > chassis_models | messages | exit_status | pathcheck | std_streams
      | logfile | threads | resources | (the package's own ``__init__``: the version)

and the link stands on the traffic floor alone: it imports neither the simulator nor the
capture files (their URL schemes are registered from the top, ``url_schemes.py``).
"""
from __future__ import annotations

import ast
import pathlib
from dataclasses import dataclass

import pytest

import assistant

ROOT = pathlib.Path(assistant.__file__).parent

# Top first.  A name is a sub-package of assistant/ or a module directly in it.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("__main__",),
    ("cli",),
    ("app",),
    ("ui", "url_schemes"),
    ("verify", "doctor", "tee", "wireshark"),
    ("session",),
    ("link",),
    ("sim",),
    ("capture",),
    ("traffic",),
    ("protocol",),
    ("chassis_models", "messages", "exit_status", "pathcheck", "std_streams", "logfile",
     "threads", "resources", "__init__"),
)
# The bottom floor's helpers are one floor by job, not side by side: they may use each other
# (the cycle check still holds them to one direction).
SHARED_FLOOR = LAYERS[-1]
# Arrows the layers would allow but the house does not want, with the reason.
FORBIDDEN: dict[tuple[str, str], str] = {
    ("link", "sim"): "the link opens sim:// through pyserial; cli/app register the scheme",
    ("link", "capture"): "the link opens replay:// through pyserial; cli/app register it",
}
QT_PACKAGES = ("PySide6", "shiboken6", "PyQt5", "PyQt6", "pyqtgraph")
QT_ALLOWED = ("ui", "app")


@dataclass(frozen=True)
class Arrow:
    """One import: from module ``source`` (dotted, under assistant) to ``target`` (dotted)."""
    source: str
    target: str
    line: int

    def where(self) -> str:
        return f"{self.source}:{self.line} imports {self.target}"


def module_name(path: pathlib.Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def arrows_of(path: pathlib.Path) -> list[Arrow]:
    """Every import in the file, at any depth (``if``, ``try``, inside functions)."""
    source = module_name(path)
    package = source if path.name == "__init__.py" else source.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            found += [Arrow(source, alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target == "assistant" or (node.level and not node.module):
                # ``from .. import capture``: the names may be sub-packages, each an arrow
                found += [Arrow(source, f"{target}.{alias.name}", node.lineno)
                          for alias in node.names]
            else:
                found.append(Arrow(source, target, node.lineno))
    return found


def floor_name(module: str) -> str:
    """The floor a dotted module under assistant sits on: its sub-package or its own name."""
    parts = module.split(".")
    if len(parts) == 1:
        return "__init__"
    name = parts[1]
    if (ROOT / name).is_dir() or (ROOT / f"{name}.py").is_file():
        return name
    return "__init__"  # ``from assistant import __version__``


def all_arrows() -> list[Arrow]:
    return [a for path in sorted(ROOT.rglob("*.py")) for a in arrows_of(path)]


def floor_index() -> dict[str, int]:
    return {name: i for i, layer in enumerate(LAYERS) for name in layer}


def layer_breaks(arrows: list[Arrow]) -> list[str]:
    index = floor_index()
    broken = []
    for a in arrows:
        if a.target.split(".")[0] != "assistant":
            continue
        here, there = floor_name(a.source), floor_name(a.target)
        if here == there:
            continue
        if here not in index or there not in index:
            broken.append(f"{a.where()}: {(here if here not in index else there)} has no floor")
        elif index[there] < index[here]:
            broken.append(f"{a.where()}: {here} may not import {there}, a floor above it")
        elif index[there] == index[here] and LAYERS[index[here]] is not SHARED_FLOOR:
            broken.append(f"{a.where()}: {here} and {there} stand side by side")
    return broken


def forbidden_arrows(arrows: list[Arrow]) -> list[str]:
    return [f"{a.where()}: {FORBIDDEN[key]}" for a in arrows
            if a.target.split(".")[0] == "assistant"
            and (key := (floor_name(a.source), floor_name(a.target))) in FORBIDDEN]


def floor_cycles(arrows: list[Arrow]) -> list[list[str]]:
    """The groups of floors that reach each other through imports (Tarjan's strongly connected
    components with more than one floor)."""
    graph: dict[str, set[str]] = {}
    for a in arrows:
        if a.target.split(".")[0] == "assistant":
            here, there = floor_name(a.source), floor_name(a.target)
            if here != there:
                graph.setdefault(here, set()).add(there)
                graph.setdefault(there, set())
    order: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[list[str]] = []

    def visit(node: str) -> None:
        order[node] = low[node] = len(order)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph[node]):
            if nxt not in order:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], order[nxt])
        if low[node] == order[node]:
            group = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                group.append(top)
                if top == node:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    for node in sorted(graph):
        if node not in order:
            visit(node)
    return groups


def qt_outside_ui(arrows: list[Arrow]) -> list[str]:
    return [a.where() for a in arrows
            if a.target.split(".")[0] in QT_PACKAGES and floor_name(a.source) not in QT_ALLOWED]


# -- the contracts -------------------------------------------------------------------------------

def test_every_floor_of_the_house_is_named_in_the_layers():
    names = {p.stem for p in ROOT.glob("*.py")} | {p.name for p in ROOT.iterdir()
                                                     if (p / "__init__.py").is_file()}
    assert names - set(floor_index()) == set(), "a new module: give it a floor in LAYERS"


def test_no_import_points_up_the_layers():
    broken = layer_breaks(all_arrows())
    assert not broken, "\n".join(broken)


def test_the_link_needs_neither_the_simulator_nor_the_capture_files():
    found = forbidden_arrows(all_arrows())
    assert not found, "\n".join(found)


def test_no_two_floors_import_each_other():
    cycles = floor_cycles(all_arrows())
    assert not cycles, "floors that reach each other: " + "; ".join(" ".join(c) for c in cycles)


def test_qt_is_imported_in_ui_and_app_only():
    found = qt_outside_ui(all_arrows())
    assert not found, "\n".join(found)


# -- the checker itself catches what it should ---------------------------------------------------

def test_a_lazy_import_inside_a_function_counts(tmp_path):
    module = ROOT / "link" / "core.py"
    arrows = arrows_of(module)
    assert arrows and all(a.source == "assistant.link.core" for a in arrows)
    fake = [Arrow("assistant.capture.cli", "assistant.cli", 7),
            Arrow("assistant.cli", "assistant.capture.cli", 9),
            Arrow("assistant.session.log", "PySide6.QtCore", 3)]
    assert layer_breaks(fake) == [
        "assistant.capture.cli:7 imports assistant.cli: capture may not import cli, a floor above it"]
    assert floor_cycles(fake) == [["capture", "cli"]]
    assert qt_outside_ui(fake) == ["assistant.session.log:3 imports PySide6.QtCore"]
    assert forbidden_arrows([Arrow("assistant.link.line", "assistant.sim", 16)]) == [
        "assistant.link.line:16 imports assistant.sim: the link opens sim:// through pyserial; "
        "cli/app register the scheme"]
    source = tmp_path / "lazy.py"
    source.write_text("def f():\n    from ..cli import event_json\n    import PySide6.QtCore\n",
                      encoding="utf-8")
    nodes = [n for n in ast.walk(ast.parse(source.read_text(encoding="utf-8")))
             if isinstance(n, (ast.Import, ast.ImportFrom))]
    assert len(nodes) == 2  # ast.walk reaches into function bodies


def test_relative_imports_resolve_to_the_floor_they_name():
    by_target = {a.target for a in arrows_of(ROOT / "capture" / "cli.py")}
    assert any(t.startswith("assistant.capture.") for t in by_target)
    assert floor_name("assistant") == "__init__"
    assert floor_name("assistant.ui.main_window") == "ui"
    assert floor_name("assistant.cli") == "cli"


def readme_floors(path: pathlib.Path) -> list[tuple[str, ...]]:
    """The floors as the README's picture draws them, top first (the code block after the
    line that starts "The floors, top first" in English, "代码分层" in Chinese)."""
    text = path.read_text(encoding="utf-8")
    marker = "The floors, top first" if "zh-CN" not in path.name else "代码分层"
    block = text[text.index(marker):].split("```", 2)[1]
    floors: list[list[str]] = []
    for line in block.splitlines()[1:]:
        if not line.strip():
            continue
        names = line.split("  ")[0] if not line.startswith("  |") else line.split("  ")[1]
        if "assistant/__init__.py" in line:
            names += " | __init__"
        found = [n.strip().removesuffix(".py").removesuffix("/") for n in names.split("|")]
        found = [n for n in found if n]
        if line.startswith("  |"):
            floors[-1] += found
        else:
            floors.append(found)
    return [tuple(sorted(f)) for f in floors]


@pytest.mark.parametrize("readme", ["README.md", "README.zh-CN.md"])
def test_the_readme_draws_the_floors_this_test_enforces(readme):
    path = ROOT.parent / readme
    if not path.is_file():
        pytest.skip("an installed package without its README")
    assert readme_floors(path) == [tuple(sorted(layer)) for layer in LAYERS]
