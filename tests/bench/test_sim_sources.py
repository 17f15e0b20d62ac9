"""The kernel's cache guard hashes the sources the kernel is built from, found by their imports."""

import shutil
from pathlib import Path

import edtest.bench.sim as sim

PACKAGE = Path(sim.__file__).resolve().parent.parent


def copy_package(tmp_path: Path) -> Path:
    root = tmp_path / "edtest"
    shutil.copytree(PACKAGE, root, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    return root


def test_the_modules_the_kernel_inlines_are_hashed():
    sources = sim.kernel_sources()
    assert list(sources) == sorted(set(sources))  # deterministic: sorted, each once
    for rel in ("bench/sim.py", "control/system.py", "control/battery_state.py",
                "control/preview.py", "plant/plant.py", "plant/battery.py", "plant/eds.py",
                "plant/numerics.py", "plant/thevenin.py", "plant/realistic.py", "vectors.py"):
        assert rel in sources, rel
    assert not any(rel.startswith(("report/", "metrics/", "checks/")) for rel in sources)
    assert all((PACKAGE / rel).is_file() for rel in sources)


def test_a_changed_inlined_source_changes_the_hash_and_another_does_not(tmp_path):
    root = copy_package(tmp_path)
    before = sim._sources_hash(root)
    assert before == sim._sources_hash(PACKAGE) == sim._sources_hash()  # by path and bytes only
    for rel in ("plant/battery.py", "control/battery_state.py"):
        path = root / rel
        text = path.read_text(encoding="utf-8")
        path.write_text(text + "\n# changed\n", encoding="utf-8")
        assert sim._sources_hash(root) != before, rel
        path.write_text(text, encoding="utf-8")
        assert sim._sources_hash(root) == before
    unrelated = root / "report" / "effmap.py"  # not part of the kernel: the cache is kept
    unrelated.write_text(unrelated.read_text(encoding="utf-8") + "\n# changed\n", encoding="utf-8")
    assert sim._sources_hash(root) == before


def test_a_module_newly_imported_by_an_inlined_one_joins_the_sources(tmp_path):
    root = copy_package(tmp_path)
    before = sim.kernel_sources(root)
    (root / "plant" / "extra.py").write_text("X = 1.0\n", encoding="utf-8")
    assert sim.kernel_sources(root) == before  # not imported: not part of the kernel
    battery = root / "plant" / "battery.py"
    battery.write_text(battery.read_text(encoding="utf-8") + "\nfrom edtest.plant.extra import X\n",
                       encoding="utf-8")
    assert "plant/extra.py" in sim.kernel_sources(root)
