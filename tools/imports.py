"""Measure the package structure: imports running back up the pipeline, circles across packages.

Builds the import graph of ``edtest`` with :mod:`ast` (every ``import``/``from ... import`` in a
module, including lazy imports inside functions and ``TYPE_CHECKING`` blocks: each is a real
dependency of the code), then prints

- the layer of every package (ground floor 0 up to the composition root),
- every import that runs back up (a module importing a package of a *higher* layer),
- every circle that crosses a package: the strongly connected components of the module graph that
  hold modules of more than one package, and the elementary cycles of the package graph,
- every module circle inside one package (a component of several modules of one package),
- the line counts of the largest modules.

The last line is one JSON object. Usage::

    python tools/imports.py [--root edtest]
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
from collections.abc import Iterator
from pathlib import Path

# The layers, ground floor first: a package may import its own layer and those below it.
# Derived from what each package needs to do its one job (the pipeline of the README read as
# "what must exist before this can be built"): contracts and constants at the bottom, physics
# next, then the control system, the benches (which run control and plant), the run loop, the
# measures taken from the finished record, the checks on them, the report, the plan (it names
# checks and maps), and the composition root that joins them.
LAYERS: dict[str, int] = {
    # ground floor: contracts, units, errors, parameters, plain data
    "edtest": 0, "constants": 0, "errors": 0, "params": 0, "signals": 0, "yamlmarks": 0,
    "vectors": 0, "record": 0, "slots": 0, "plugins": 0,
    "params_plant": 0, "plankey": 0,  # the realistic plant's parameters; plan_key of both
    "fsutil": 0,  # atomic writes and the run-folder marker
    "table": 0,  # a streamed run's record on disk (the run record's data)
    "malloc": 0,  # the heap: freed channel-sized arrays returned to the system
    "kernels": 0,  # compiled numba kernels: cached on disk, compiled in a child process
    "interrupts": 0,  # SIGINT/SIGTERM/SIGHUP to one stop request
    "shipped": 0,  # where the shipped cycles and plans are (checkout or installed package)
    "data": 0,  # edtest/data/eds/make_map.py: a script that writes the shipped map
    "cycles": 1,
    "plant": 2,  # the physics of the bench's devices (EDS envelope, battery, dyno)
    "vehicle": 3,  # the demand: the vehicle model, its regen limit and flags on the EDS envelope
    "control": 4,
    "bench": 5,
    "emulator": 11,  # `python -m edtest.emulator` before it became edtest/emulate.py: a root
    "emulate": 11,  # `python -m edtest.emulate`: the emulator command (plan + bench), a root
    "run": 6,
    "characterise": 7,  # the characterisation run (GB/T 18488 grid) and its analysis: above metrics
    "conformance": 6,  # docs/can.md device conformance test: drives a bench before any run
    "metrics": 7,
    "checks": 8,
    "report": 9,
    "plan": 10,
    "fit": 10,  # identification tools (edtest fit-battery)
    # the composition root and its adapters
    "session": 11, "cli": 11, "pytest_plugin": 11, "__main__": 11, "session_characterisation": 11,
    "identify_cli": 11,  # edtest identify: plan + bench + the identification run, a root
    "runfolder": 11,  # a run folder's life (streamed, reported, resumed): joins run and report
    "livefolder": 11,  # the run folder while its run goes (created, streamed, finished): run + report
    "sweep": 11,  # edtest sweep: variants of a plan through the session, on Dask
    "session_run": 11,  # edtest run PLAN / pytest --testplan: the plan file checked, run, summed up
    "progress": 11,  # the live progress line of those fronts
}


def module_name(path: Path, root: Path) -> str:
    rel = path.relative_to(root.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def package_of(mod: str) -> str:
    parts = mod.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def imports_of(path: Path, mod: str, is_pkg: bool, known: set[str]) -> Iterator[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
    for node in ast.walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = base[: len(base) - (node.level - 1)]
                prefix = ".".join(anchor + ([node.module] if node.module else []))
            else:
                prefix = node.module or ""
            # ``from pkg import sub`` of a submodule depends on that module, not on what
            # pkg/__init__.py defines (as ``from pkg.sub import x`` does); any other name is
            # taken from the module ``prefix`` itself
            subs = [f"{prefix}.{a.name}" for a in node.names]
            targets = [s for s in subs if s in known]
            if len(targets) < len(subs):
                targets.append(prefix)
        for t in targets:
            # resolve to the longest known module name
            parts = t.split(".")
            while parts and ".".join(parts) not in known:
                parts.pop()
            if parts:
                name = ".".join(parts)
                if name != mod:
                    yield name


def sccs(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]
    sys.setrecursionlimit(10000)

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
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
            out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def simple_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """All elementary cycles of a small graph (each reported once, from its smallest node)."""
    nodes = sorted(graph)
    found: list[list[str]] = []
    for start in nodes:
        def dfs(v: str, path: list[str], seen: set[str]) -> None:
            for w in sorted(graph.get(v, ())):
                if w == start:
                    found.append(path[:])
                elif w > start and w not in seen:
                    seen.add(w)
                    path.append(w)
                    dfs(w, path, seen)
                    path.pop()
                    seen.discard(w)
        dfs(start, [start], {start})
    return found


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--root", default=str(Path(__file__).resolve().parents[1] / "edtest"))
    ap.add_argument("--largest", type=int, default=10)
    args = ap.parse_args(argv)
    root = Path(args.root).resolve()
    files = {module_name(p, root): p for p in sorted(root.rglob("*.py"))}
    known = set(files)
    graph: dict[str, set[str]] = {m: set() for m in files}
    for mod, path in files.items():
        for t in imports_of(path, mod, path.name == "__init__.py", known):
            graph[mod].add(t)

    unknown = sorted({package_of(m) for m in files} - set(LAYERS))
    if unknown:
        print(f"packages without a layer: {unknown}", file=sys.stderr)
        return 2

    up: list[tuple[str, str]] = []
    for mod, targets in graph.items():
        for t in targets:
            pa, pb = package_of(mod), package_of(t)
            if pa != pb and LAYERS[pb] > LAYERS[pa] and pb != "edtest":
                up.append((mod, t))
    up.sort()

    components = sccs(graph)
    cross = [c for c in components if len({package_of(m) for m in c}) > 1]
    inside = [c for c in components if len(c) > 1 and len({package_of(m) for m in c}) == 1]
    pgraph: dict[str, set[str]] = {}
    for mod, targets in graph.items():
        pa = package_of(mod)
        for t in targets:
            pb = package_of(t)
            if pa != pb and pb != "edtest":
                pgraph.setdefault(pa, set()).add(pb)
        pgraph.setdefault(pa, set())
    pcycles = simple_cycles(pgraph)

    print("imports running back up (module -> imported module, layer -> layer):")
    for a, b in up:
        print(f"  {a} -> {b}   ({LAYERS[package_of(a)]} -> {LAYERS[package_of(b)]})")
    print(f"module circles that cross a package (strongly connected components): {len(cross)}")
    for c in cross:
        print(f"  [{len(c)} modules] " + ", ".join(c))
    print(f"module circles inside one package (strongly connected components): {len(inside)}")
    for c in inside:
        print(f"  [{len(c)} modules] " + ", ".join(c))
    print(f"package circles (elementary cycles of the package graph): {len(pcycles)}")
    for c in pcycles:
        print("  " + " -> ".join(c + [c[0]]))
    sizes = sorted(((sum(1 for _ in p.open(encoding="utf-8")), m) for m, p in files.items()),
                   reverse=True)
    print("largest modules (lines):")
    for n, m in sizes[: args.largest]:
        print(f"  {n:5d} {m}")
    print(json.dumps({
        "modules": len(files),
        "import_edges": sum(len(v) for v in graph.values()),
        "imports_back_up": len(up),
        "package_pairs_back_up": len({(package_of(a), package_of(b)) for a, b in up}),
        "module_circles_across_packages": len(cross),
        "modules_in_those_circles": sum(len(c) for c in cross),
        "module_circles_in_packages": len(inside),
        "modules_in_package_circles": sum(len(c) for c in inside),
        "package_circles": len(pcycles),
        "largest_modules": {m: n for n, m in sizes[: args.largest]},
        "modules_over_400_lines": sum(1 for n, _ in sizes if n > 400),
    }))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
