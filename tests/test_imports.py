"""The product's import graph: no library module imports a CLI module, no import cycle (lazy,
function-level imports included), and ``plumbing`` imports nothing of the product.

Every module is parsed with :mod:`ast` (nothing is imported), so an import inside a function
counts as much as one at the top: it runs as soon as that function does, and a cycle through it
is still a knot a reader has to untie.  An edge goes to the module an import names, not to
the packages above it (``import a.b`` also runs ``a/__init__``, but a package that re-exports
its modules is not a cycle with each of them).  ``python tests/test_imports.py [ROOT]`` prints
the figures.
"""

from __future__ import annotations

import ast
import functools
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("plumbing", "codec", "placement", "runtime")

# The CLI layer: argument parsing and printing only.  ``*/commands/*`` and ``*/commands.py``
# (robot-place subcommands), ``*/cli*.py`` and everything under ``runtime/cli/``.  Not
# ``plumbing.cli_parser``: the parser class every command shares is plumbing, not a command.
CLI_MODULE = re.compile(r"(^|\.)(commands|cli)(\.|$)|(^|\.)cli_[a-z_]*$")

# Cycles allowed, one frozenset of module names each with its reason beside it: none is left
# (the extension registries name their members instead of importing them, and the detector
# families build codec.detection_record.Detection without importing codec.detection).
ALLOWED_CYCLES: list[frozenset[str]] = []


def module_files(root: Path = ROOT) -> dict[str, Path]:
    """Dotted module name -> file, for every module of the product's packages."""
    out: dict[str, Path] = {}
    for pkg in PACKAGES:
        for f in sorted((root / pkg).rglob("*.py")):
            parts = f.relative_to(root).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


def _nearest_module(name: str, modules: dict[str, Path]) -> str | None:
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def imports_of(module: str, path: Path, modules: dict[str, Path]) -> dict[str, int]:
    """{product module: first line} of every import in ``path``, at any depth (function-level
    and ``TYPE_CHECKING`` ones too).  ``from a import b`` names ``a.b`` when that is a module,
    else ``a`` (``b`` is then a name defined in ``a``)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    edges: dict[str, int] = {}
    for node in ast.walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                stem = ".".join(base + ([node.module] if node.module else []))
            else:
                stem = node.module or ""
            for a in node.names:
                sub = f"{stem}.{a.name}"
                targets.append(sub if sub in modules else stem)
        for t in targets:
            target = _nearest_module(t, modules)
            if target is not None and target != module:
                edges.setdefault(target, node.lineno)
    return edges


def import_graph(root: Path = ROOT) -> dict[str, dict[str, int]]:
    """module -> {imported product module: first line of the import}."""
    modules = module_files(root)
    return {m: imports_of(m, f, modules) for m, f in modules.items()}


def strongly_connected(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    out: list[list[str]] = []
    counter = 0
    for start in graph:
        if start in index:
            continue
        work = [(start, iter(graph[start]))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, it = work[-1]
            for nxt in it:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(graph.get(nxt, {}))))
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    comp = []
                    while True:
                        m = stack.pop()
                        on_stack.discard(m)
                        comp.append(m)
                        if m == node:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return sorted(out)


@functools.cache
def product_graph() -> dict[str, dict[str, int]]:
    """The repository's graph, built once for the tests below."""
    return import_graph()


def is_cli(module: str) -> bool:
    return module.split(".")[0] != "plumbing" and bool(CLI_MODULE.search(module))


def library_to_cli(graph: dict[str, dict[str, int]]) -> list[str]:
    """``library.module:line -> cli.module`` for each import of a CLI module by a library one."""
    return [
        f"{m}:{line} -> {t}"
        for m, edges in sorted(graph.items())
        if not is_cli(m)
        for t, line in sorted(edges.items())
        if is_cli(t)
    ]


def _describe(comp: list[str], graph: dict[str, dict[str, int]]) -> str:
    members = set(comp)
    edges = [
        f"{m}:{line} -> {t}"
        for m in comp
        for t, line in sorted(graph[m].items())
        if t in members
    ]
    return f"{len(comp)} modules: " + "; ".join(edges)


def test_the_graph_sees_lazy_and_relative_imports(tmp_path):
    """The checks below can fail: a function-level import and a relative one are both edges,
    and a two-module cycle through a lazy import is found."""
    pkg = tmp_path / "runtime"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("def f():\n    from runtime.b import g\n    return g\n")
    (pkg / "b.py").write_text("from . import a\n\ndef g():\n    return a\n")
    (pkg / "cli.py").write_text("")
    (pkg / "c.py").write_text("def h():\n    import runtime.cli\n")
    for other in PACKAGES:
        (tmp_path / other).mkdir(exist_ok=True)
    graph = import_graph(tmp_path)
    assert graph["runtime.a"] == {"runtime.b": 2}
    assert graph["runtime.b"] == {"runtime.a": 1}
    assert strongly_connected(graph) == [["runtime.a", "runtime.b"]]
    assert library_to_cli(graph) == ["runtime.c:2 -> runtime.cli"]


def test_cli_module_names():
    cli = ["codec.cli", "codec.cli_calibrate", "placement.cli", "placement.commands._common",
           "placement.commands", "runtime.cli.run", "runtime.compare.commands"]
    lib = ["plumbing.cli_parser", "placement.sweep", "runtime.compare.experiment",
           "codec.calibration_file", "runtime.localization.bench", "runtime.clock"]
    assert [m for m in cli if not is_cli(m)] == []
    assert [m for m in lib if is_cli(m)] == []


def test_no_library_module_imports_a_cli_module():
    """Library code never imports CLI code: the commands parse arguments and call the library,
    never the other way round (lazy imports included)."""
    offenders = library_to_cli(product_graph())
    assert not offenders, "\n".join(offenders)


def test_no_import_cycle_lazy_imports_included():
    graph = product_graph()
    found = strongly_connected(graph)
    cycles = [c for c in found if frozenset(c) not in ALLOWED_CYCLES]
    assert not cycles, "\n".join(_describe(c, graph) for c in cycles)
    stale = [sorted(c) for c in ALLOWED_CYCLES if sorted(c) not in found]
    assert not stale, f"allowed cycles that are gone (delete their ALLOWED_CYCLES entry): {stale}"


def test_plumbing_imports_nothing_of_the_product():
    graph = product_graph()
    offenders = [
        f"{m}:{line} -> {t}"
        for m, edges in graph.items()
        if m.split(".")[0] == "plumbing"
        for t, line in edges.items()
        if t.split(".")[0] != "plumbing"
    ]
    assert not offenders, offenders


if __name__ == "__main__":
    where = Path(sys.argv[1]).resolve() if len(sys.argv) > 1 else ROOT
    g = import_graph(where)
    lib = library_to_cli(g)
    sccs = strongly_connected(g)
    print(f"modules: {len(g)}")
    print(f"library modules importing a CLI module: {len({x.split(':')[0] for x in lib})}")
    for x in lib:
        print("   ", x)
    print(f"import cycles (strongly connected components > 1): {len(sccs)}")
    for c in sccs:
        print("   ", _describe(c, g))
