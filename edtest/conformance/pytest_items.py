"""pytest items for the conformance test: ``pytest --conformance --bench can0`` (or ``virtual``).

One item per clause and subject (device or message), named ``"<clause> <subject>: <title>"``;
the sequence runs once, on the first item, and every item asserts its clause's verdict with the
measured value and the limit (also in ``user_properties``, i.e. JUnit XML). A clause the host
could not judge (an overloaded machine for the jitter) is a skip with that reason. The option
``--bench`` is the edtest plugin's; ``--bench-profile`` applies too.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from edtest.errors import EdtestError

_REPORT = pytest.StashKey[dict]()
_MARK = Path(__file__)  # the collection argument standing for the conformance test


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("edtest")
    group.addoption("--conformance", action="store_true",
                    help="test the --bench devices against docs/can.md, one item per clause (real time)")


def pytest_configure(config: pytest.Config) -> None:
    if not config.getoption("conformance", False):
        return
    spec = config.getoption("bench")
    if spec.strip() == "sim":
        raise pytest.UsageError("--conformance needs a CAN bench: --bench virtual, can0 or <interface>:<channel>")
    config.stash[_REPORT] = {}
    arg = str(_MARK)
    if config.args_source == pytest.Config.ArgsSource.ARGS:
        config.args = list(config.args) + [arg]
    else:
        config.args = [a for a in config.args if a.endswith((".yaml", ".yml"))] + [arg]


def pytest_collect_file(file_path: Path, parent: pytest.Collector) -> pytest.Collector | None:
    if parent.config.getoption("conformance", False) and file_path == _MARK:
        return ConformanceFile.from_parent(parent, path=file_path, name="conformance")
    return None


def _profile(config: pytest.Config) -> Any:
    from edtest.bench.profile import load_profile

    profile = config.getoption("bench_profile")
    return load_profile(None if profile is None else Path(config.invocation_params.dir) / profile)


class ConformanceFile(pytest.File):
    """The conformance test of the ``--bench`` devices: its clauses."""

    def collect(self) -> Iterator[pytest.Item]:
        from edtest.conformance.clauses import clause_names

        for name in clause_names(_profile(self.config)):
            yield ClauseItem.from_parent(self, name=name)


class ClauseFailed(AssertionError):
    """A clause's verdict was FAIL."""


class ClauseItem(pytest.Item):
    """One clause for one device or message."""

    def runtest(self) -> None:
        from edtest.conformance import conformance_of_spec

        store = self.config.stash[_REPORT]
        if "report" not in store:
            store["report"] = conformance_of_spec(self.config.getoption("bench"), _profile(self.config))
        report = store["report"]
        result = next((r for r in report.results if r.name == self.name), None)
        if result is None:
            raise ClauseFailed(f"{self.name}: not judged by this run")
        self.user_properties += [("measured", result.measured), ("limit", result.limit),
                                 ("verdict", result.verdict)]
        if result.verdict == "not judged":
            pytest.skip(f"{self.name}: {result.measured}")
        if result.verdict == "fail":
            raise ClauseFailed(f"{result.subject} fails {result.clause} ({result.title}): measured "
                               f"{result.measured}; limit {result.limit}")

    def repr_failure(self, excinfo: pytest.ExceptionInfo[BaseException], style: Any = None) -> Any:
        if isinstance(excinfo.value, (ClauseFailed, EdtestError)):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self) -> tuple[Path, int | None, str]:
        return self.path, None, f"conformance {self.name}"
