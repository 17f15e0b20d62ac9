"""The pytest plugin: each test plan a collector, each of its checks a pytest item.

::

    pytest --testplan testplans/ccbc_bus.yaml --bench sim [--report-dir reports] [--no-report]

How it fits pytest (public API only, after pytest's "non-python tests" example):

- ``pytest_configure`` loads and validates every ``--testplan`` early; any bad plan (YAML,
  unknown key, wrong value, missing file, unknown check type, ...) or a bad ``--bench`` spec is a
  :class:`pytest.UsageError`: one line per problem with file:line and field, exit code 4.
- The plan paths are added to the collection arguments (they replace ``testpaths`` when no path
  was given on the command line), and ``pytest_collect_file`` turns exactly those files into
  :class:`PlanFile` collectors. A comparison plan has one :class:`SystemNode` per drive system.
- The bench run executes once per plan (and drive system), lazily on its first item, cached in
  ``config.stash``; every :class:`CheckItem` asserts against it. A failing item reports the
  check's one-line message (measured value, limit, unit); the figures go into
  ``item.user_properties`` (JUnit XML ``<property>``).
- A progress line (cycle k of n, SOC, elapsed, ETA) is shown during the run, and the terminal
  summary gives the key results per plan and where its report is.
- Fixtures ``plan``, ``bench`` and ``run_record`` give users' own tests the same machinery
  (parametrized over the ``--testplan`` plans).

The terminal summary (section ``edtest``), per run::

    <plan>[ [<system>]]: <plan file> (sha256 <12 hex>) on bench <spec>
      stop: [ABORTED: ]<stop message>; <n> whole cycles[, stopped <s> s into cycle <k>], <km> km, <s> s
      energy <x> kWh/100 km (DC side), regen <x> %, final SOC <x> %
      speed tracking RMS <x> km/h, in band <x> %
      checks: <p> passed, <f> failed[ (<failed names>)]
      report: <run folder>/report.html | not written (--no-report) | NOT WRITTEN: <why>
    comparison report: <folder>/comparison.html          (comparison plans)
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import nullcontext
from pathlib import Path
from typing import Any

import pytest

from edtest.checks.registry import CheckParams, detail_lines
from edtest.errors import BenchConnectionError, EdtestError, PlanError
from edtest.progress import ProgressLine
from edtest.session import (
    BenchOptions,
    PlanRun,
    execute_plan,
    option_errors,
    write_comparison_report,
)
from edtest.session_run import load_checked_plan, summary_lines
from edtest.shipped import resolve_plan_path

_PLANS = pytest.StashKey[dict]()  # resolved plan path -> Plan
_RUNS = pytest.StashKey[dict]()  # (resolved plan path, system) -> PlanRun
_COMPARISONS = pytest.StashKey[list]()  # comparison report folders written
_WARNINGS = pytest.StashKey[list]()  # the plans' envelope warnings, one line each


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("edtest", "edtest: electric drive system test plans")
    group.addoption("--testplan", action="append", default=[], metavar="PATH",
                    help="run this test plan (YAML), or every *.yaml plan in this folder; "
                         "repeatable")
    group.addoption("--bench", default="sim", metavar="SPEC",
                    help="bench: sim (default), virtual, can0, <python-can interface>:<channel> "
                         "or NAME:ARGS of an installed bench plug-in (edtest plugins)")
    group.addoption("--bench-profile", default=None, metavar="PATH",
                    help="CAN benches: bench profile YAML mapping the bench's signals to your own "
                         "DBC (default: the shipped edtest_bench.dbc profile)")
    group.addoption("--realtime", action="store_true",
                    help="--bench virtual: pace on the wall clock instead of lock-step")
    group.addoption("--report-dir", default=None, metavar="DIR",
                    help="where each run's report folder goes (default: reports)")
    group.addoption("--no-report", action="store_true", help="do not write report folders")
    group.addoption("--no-pdf", action="store_true", help="write the HTML report only (faster)")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "edtest_check(type): an edtest plan check")
    wanted = config.getoption("testplan") or []
    plans: dict[Path, Any] = {}
    errors: list[str] = []
    warnings: list[str] = []
    base = Path(config.invocation_params.dir)
    for text in _plan_files(wanted, base, errors):
        path = resolve_plan_path(text, base)  # a bare name: testplans/<name> (design card)
        shown = Path(text) if path == base / text else path  # messages name it as the user did
        if not path.is_file():
            errors.append(f"--testplan {text}: file not found ({path})")
            continue
        try:  # the plan, and its demand against the envelopes (warnings: the report header)
            plans[path.resolve()], found = load_checked_plan(shown)
            warnings += found
        except PlanError as error:
            errors.append(str(error))
    spec = config.getoption("bench")
    if wanted:
        try:  # an unknown bench is a usage error up front; a real CAN interface is reached now
            from edtest.bench.factory import open_bus
            from edtest.plugins import BARE_NAME_BENCH, PYTHON_CAN_BENCH, resolve_bench

            entry, args = resolve_bench(spec)
            if entry.name in (BARE_NAME_BENCH, PYTHON_CAN_BENCH) and not errors:
                open_bus(args if entry.name == PYTHON_CAN_BENCH else f"socketcan:{args}").shutdown()
        except BenchConnectionError as error:
            errors.append(str(error))
    if wanted:  # (a bad bench profile is one of them: a usage error up front, like a bad plan)
        report_dir = config.getoption("report_dir")
        errors += option_errors(_bench_options(config), _report_root(config),
                                report_dir_given=report_dir is not None)
    if errors:
        raise pytest.UsageError("\n".join(errors))
    config.stash[_PLANS] = plans
    config.stash[_WARNINGS] = warnings
    config.stash[_RUNS] = {}
    config.stash[_COMPARISONS] = []
    if plans:
        plan_args = [str(p) for p in plans]
        if config.args_source == pytest.Config.ArgsSource.ARGS:
            config.args = list(config.args) + [a for a in plan_args if a not in config.args]
        else:  # no paths given: run the plans, not the whole testpaths
            config.args = plan_args


def _plan_files(wanted: list[str], base: Path, errors: list[str]) -> list[str]:
    """``--testplan`` values with each folder replaced by the ``*.yaml`` plans directly in it
    (a folder without one is an error in ``errors``: not a reason to run the whole testpaths)."""
    out: list[str] = []
    for text in wanted:
        folder = Path(text) if Path(text).is_absolute() else base / text
        if folder.is_dir():
            found = [str(Path(text) / p.name) for p in sorted(folder.glob("*.yaml"))]
            if not found:
                errors.append(f"--testplan {text}: no *.yaml plan in this folder ({folder})")
            out += found
        else:
            out.append(text)
    return out


@pytest.hookimpl(optionalhook=True)
def pytest_report_header(config: pytest.Config) -> list[str]:
    """The plans' envelope warnings (edtest.plan.envelope), once, at the start of the session."""
    return [f"edtest: {line}" for line in config.stash.get(_WARNINGS, [])]


def pytest_xdist_make_scheduler(config: pytest.Config, log: Any) -> Any:
    """Under ``pytest -n`` (pytest-xdist), the checks of one plan (and drive system) go to one
    worker, so that its bench run executes once; other tests are shared out by module."""
    if not config.stash.get(_PLANS, {}) or config.getoption("dist", "load") != "load":
        return None
    from xdist.scheduler import LoadScopeScheduling

    return LoadScopeScheduling(config, log)


def pytest_collect_file(file_path: Path, parent: pytest.Collector) -> pytest.Collector | None:
    plans = parent.config.stash.get(_PLANS, {})
    if file_path.resolve() in plans:
        return PlanFile.from_parent(parent, path=file_path)
    return None


# --- collection -------------------------------------------------------------------------------
class PlanFile(pytest.File):
    """One test plan: its checks (or, for a comparison plan, its drive systems)."""

    def collect(self) -> Iterator[pytest.Item | pytest.Collector]:
        plan = self.config.stash[_PLANS][self.path.resolve()]
        if plan.systems:
            for system in plan.systems:
                yield SystemNode.from_parent(self, name=system.name, plan=plan, system=system.name)
        else:
            yield from _items(self, plan, None)


class SystemNode(pytest.Collector):
    """One drive system of a comparison plan; its items are the plan's checks."""

    def __init__(self, *, plan: Any, system: str, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.plan, self.system = plan, system

    def collect(self) -> Iterator[pytest.Item]:
        yield from _items(self, self.plan, self.system)


def _items(parent: pytest.Collector, plan: Any, system: str | None) -> Iterator[pytest.Item]:
    if not plan.checks:
        yield CheckItem.from_parent(parent, name="run", plan=plan, system=system, check=None)
    for check in plan.checks:
        yield CheckItem.from_parent(parent, name=check.name, plan=plan, system=system, check=check)


class CheckFailed(AssertionError):
    """A check's verdict was FAIL (its message says measured value, limit and unit)."""


class CheckItem(pytest.Item):
    """One check of a plan, judged against the plan's (cached) bench run."""

    def __init__(self, *, plan: Any, system: str | None, check: CheckParams | None,
                 **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.plan, self.system, self.check = plan, system, check
        self.add_marker(pytest.mark.edtest_check(check.type if check else "run"))

    def runtest(self) -> None:
        outcome = get_run(self.config, self.plan, self.system)
        self.user_properties.append(("plan_sha256", self.plan.sha256))
        record = outcome.record
        if record is None:
            raise CheckFailed(f"run failed: {outcome.error}")
        if record.stop.code.name == "INTERRUPTED":  # Ctrl-C: judge this plan, then stop
            self.session.shouldstop = "edtest: run interrupted by the operator (Ctrl-C)"
        if self.check is None:  # a plan without checks: the run itself must complete
            stop = record.stop
            if stop.aborted:
                raise CheckFailed(f"run aborted: {stop.message}")
            return
        res = outcome.result(self.check.name)
        self.user_properties += [("check_type", res.type), ("measured", res.measured),
                                 ("unit", res.unit), ("limit", res.limit),
                                 ("verdict", "pass" if res.passed else "fail")]
        if not res.passed:
            raise CheckFailed("\n".join([res.message, *detail_lines(res)]))

    def repr_failure(self, excinfo: pytest.ExceptionInfo[BaseException], style: Any = None) -> Any:
        if isinstance(excinfo.value, (CheckFailed, EdtestError)):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self) -> tuple[Path, int | None, str]:
        line = self.plan.line_of("checks", self.plan.checks.index(self.check)) if self.check else None
        what = f"{self.check.type} check {self.name}" if self.check else "run"
        what += f" [{self.system}]" if self.system else ""
        return self.path, (line - 1) if line else None, what


# --- the run, once per plan and system ------------------------------------------------------
def get_run(config: pytest.Config, plan: Any, system: str | None) -> PlanRun:
    """The (cached) run of ``plan`` for drive system ``system``; runs it on first use."""
    runs = config.stash[_RUNS]
    key = (plan.path.resolve(), system)
    if key not in runs:
        runs[key] = _execute(config, plan, system)
    outcome = runs[key]
    if outcome.error is not None:
        raise outcome.error
    return outcome


def _report_root(config: pytest.Config) -> Path | None:
    if config.getoption("no_report"):
        return None
    return Path(config.invocation_params.dir) / (config.getoption("report_dir") or "reports")


def _execute(config: pytest.Config, plan: Any, system: str | None) -> PlanRun:
    progress = _progress(config, plan.name + (f"[{system}]" if system else ""),
                         plan.to_setup(system))
    try:
        return execute_plan(plan, system, bench=_bench_options(config),
                            report_root=_report_root(config), pdf=not config.getoption("no_pdf"),
                            progress=progress)
    except BenchConnectionError as error:
        pytest.exit(f"edtest: {error}", returncode=pytest.ExitCode.USAGE_ERROR)
    finally:
        progress.close()


def _bench_options(config: pytest.Config) -> BenchOptions:
    profile = config.getoption("bench_profile")
    return BenchOptions(
        spec=config.getoption("bench"),
        profile=None if profile is None else Path(config.invocation_params.dir) / profile,
        realtime=True if config.getoption("realtime") else None)


def _progress(config: pytest.Config, label: str, setup: Any) -> ProgressLine:
    """The live progress line, written through pytest's terminal reporter (capture suspended)."""
    tr = config.pluginmanager.get_plugin("terminalreporter")
    capman = config.pluginmanager.get_plugin("capturemanager")

    def write(text: str, newline: bool) -> None:
        if tr is None:
            return
        with capman.global_and_fixture_disabled() if capman else nullcontext():
            if newline:
                tr.write_line(text)
            else:
                tr.write(text, flush=True)

    return ProgressLine(label, setup, write, tty=bool(tr is not None and tr.isatty()))


# --- session end: comparison report, terminal summary ---------------------------------------
def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    runs = session.config.stash.get(_RUNS, {})
    by_plan: dict[Path, list[PlanRun]] = {}
    for (path, system), outcome in runs.items():
        if system is not None and outcome.record is not None:
            by_plan.setdefault(path, []).append(outcome)
    root = _report_root(session.config)
    if root is not None:
        for outcomes in by_plan.values():
            if len(outcomes) == len(outcomes[0].plan.system_names):  # -k may select a few
                session.config.stash[_COMPARISONS].append(write_comparison_report(
                    outcomes, root, pdf=not session.config.getoption("no_pdf")))
    if any(o.report_failed for o in runs.values()) and session.exitstatus == 0:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter: Any, exitstatus: int, config: pytest.Config) -> None:
    runs = config.stash.get(_RUNS, {})
    if not runs:
        return
    terminalreporter.section("edtest")
    for outcome in runs.values():
        for line in summary_lines(outcome):
            terminalreporter.write_line(line)
    for line in config.stash.get(_COMPARISONS, []):
        terminalreporter.write_line(line)


# --- fixtures for users' own tests ----------------------------------------------------------
def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    plans = metafunc.config.stash.get(_PLANS, {})
    if "plan" in metafunc.fixturenames and plans:
        metafunc.parametrize("plan", list(plans.values()), ids=[p.name for p in plans.values()],
                             scope="session")


@pytest.fixture(scope="session")
def plan() -> Any:
    """The loaded :class:`~edtest.plan.Plan` of each ``--testplan`` (skips when none is given)."""
    pytest.skip("no --testplan given")


@pytest.fixture
def bench(plan: Any, pytestconfig: pytest.Config) -> Iterator[Any]:
    """A freshly opened bench (``--bench``) for the plan's setup; closed after the test."""
    from edtest.bench.factory import open_bench

    opts = _bench_options(pytestconfig)
    with open_bench(opts.spec, plan.to_setup(), profile=opts.profile, realtime=opts.realtime) as b:
        yield b


@pytest.fixture
def run_record(plan: Any, pytestconfig: pytest.Config) -> Any:
    """The plan's :class:`~edtest.record.RunRecord`, from the same cached run as its checks
    (a comparison plan: its first drive system's)."""
    return get_run(pytestconfig, plan, plan.system_names[0] if plan.systems else None).record
