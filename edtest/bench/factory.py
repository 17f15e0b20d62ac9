"""Choose and open the bench from a ``--bench`` spec.

==========================  ==================================================================
spec                        bench
==========================  ==================================================================
``sim``                     :class:`edtest.bench.sim.SimBench`: the simulated plant, compiled
``virtual``                 :class:`~edtest.bench.can.CanBench` on python-can's ``virtual``
                            interface, talking to the in-process bench emulator
                            (:mod:`edtest.bench.emulator`); lock-step as fast as the frames go unless
                            ``realtime=True``
``can0`` (any bare name)    SocketCAN channel ``can0``, real time
``<interface>:<channel>``   any python-can interface: ``pcan:PCAN_USBBUS1``, ``kvaser:0``,
                            ``vector:0``, ``slcan:/dev/ttyACM0``, ``virtual:lab``, ...
``NAME:ARGS``               any installed bench plug-in (entry point group ``edtest.benches``)
==========================  ==================================================================

Every row is an entry point (edtest's ``pyproject.toml``), dispatched by :func:`open_bench`
through :func:`edtest.plugins.resolve_bench`, the same way as a lab's own bench package.

A bus that cannot be opened raises :class:`~edtest.errors.BenchConnectionError` with one line
naming the bench, the interface and channel, and what to check.
"""

from __future__ import annotations

import errno
import logging
import tempfile
import uuid
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

import can

from edtest.bench.base import Bench, BenchIdentity
from edtest.bench.profile import BenchProfile, load_profile
from edtest.errors import BenchConnectionError
from edtest.params import TestSetup
from edtest.plugins import BenchFactory, BenchRequest, check_bare_name, resolve_bench

if TYPE_CHECKING:
    from edtest.bench.can import CanBench

_HINTS = {
    "pcan": "is the PEAK driver (PCAN-Basic) installed and the adapter plugged in?",
    "kvaser": "is Kvaser CANlib installed and the adapter plugged in?",
    "vector": "is the Vector XL driver installed (Windows only) and the channel assigned in Vector Hardware Config?",
    "ixxat": "is the IXXAT VCI driver installed and the adapter plugged in?",
    "slcan": "is pyserial installed and the serial port right (ls /dev/ttyACM* /dev/ttyUSB*)?",
    "serial": "is pyserial installed and the serial port right?",
    "neovi": "is python-ics installed and the device plugged in?",
    "gs_usb": "is pyusb installed and the adapter plugged in?",
}


def parse_bench_spec(spec: str) -> tuple[str, str]:
    """``"can0"`` -> ``("socketcan", "can0")``; ``"pcan:PCAN_USBBUS1"`` -> ``("pcan", "PCAN_USBBUS1")``.

    Raises
    ------
    BenchConnectionError
        For an empty spec or an interface python-can does not know.
    """
    text = spec.strip()
    if not text:
        raise BenchConnectionError("bench: empty --bench spec (expected sim, virtual, can0 or <interface>:<channel>)")
    interface, sep, channel = text.partition(":")
    if not sep:
        check_bare_name(spec)
        return "socketcan", text
    if interface not in can.interfaces.VALID_INTERFACES:
        known = ", ".join(sorted(can.interfaces.VALID_INTERFACES))
        raise BenchConnectionError(f"bench {spec}: python-can has no interface {interface!r} (known: {known})")
    if not channel:
        raise BenchConnectionError(f"bench {spec}: no channel after '{interface}:'")
    return interface, channel


def open_bus(spec: str, *, bitrate: int | None = None) -> can.BusABC:
    """Open a python-can bus for ``spec`` (``can0`` or ``<interface>:<channel>``).

    Raises
    ------
    BenchConnectionError
        One line naming the bench spec and what to check, whatever python-can or the driver raised.
    """
    interface, channel = parse_bench_spec(spec)
    kwargs: dict[str, Any] = {}
    if bitrate is not None and interface not in ("socketcan", "virtual", "udp_multicast"):
        kwargs["bitrate"] = bitrate
    if interface == "virtual":
        kwargs["receive_own_messages"] = False
    notes: list[str] = []
    handler = _Collect(notes)
    can_logger = logging.getLogger("can")
    saved = can_logger.propagate
    can_logger.addHandler(handler)
    can_logger.propagate = False  # driver warnings go into the one-line error, not the terminal
    try:
        return can.Bus(interface=interface, channel=channel, ignore_config=True, **kwargs)
    except Exception as error:  # drivers raise anything from OSError to NameError
        raise BenchConnectionError(_explain(spec, interface, channel, error, notes)) from None
    finally:
        can_logger.removeHandler(handler)
        can_logger.propagate = saved


class _Collect(logging.Handler):
    def __init__(self, notes: list[str]) -> None:
        super().__init__(logging.WARNING)
        self.notes = notes

    def emit(self, record: logging.LogRecord) -> None:
        self.notes.append(record.getMessage())


def _explain(spec: str, interface: str, channel: str, error: Exception, notes: list[str]) -> str:
    detail = (str(error) or type(error).__name__).splitlines()[0]
    if interface == "socketcan":
        code = getattr(error, "errno", None)
        if code == errno.ENODEV:
            return (f"bench {spec}: SocketCAN channel '{channel}' not found — is the interface up? "
                    f"(ip link show {channel})")
        if code == errno.ENETDOWN:
            return (f"bench {spec}: SocketCAN channel '{channel}' is down — bring it up "
                    f"(ip link set {channel} up type can bitrate 500000)")
        if code in (errno.EAFNOSUPPORT, errno.EPROTONOSUPPORT):
            reason = getattr(error, "strerror", None) or detail
            return (f"bench {spec}: SocketCAN channel '{channel}' not found — is the interface up? "
                    f"(ip link show {channel}; this machine has no SocketCAN: {reason}; modprobe can_raw)")
        return f"bench {spec}: SocketCAN channel '{channel}' cannot be opened ({detail}) — check ip link show {channel}"
    hint = _HINTS.get(interface, "is its driver installed and the device connected?")
    notes = [n for n in notes if not n.startswith("uptime library")]
    note = f"; {notes[-1]}" if notes and notes[-1] not in detail else ""
    return (f"bench {spec}: python-can interface '{interface}' channel '{channel}' cannot be opened "
            f"({detail}{note}) — {hint}")


def open_bench(
    spec: str,
    setup: TestSetup,
    *,
    log_dir: Path | None = None,
    realtime: bool | None = None,
    profile: BenchProfile | str | Path | None = None,
) -> Bench:
    """Open the bench named by ``spec`` for ``setup``, through the ``edtest.benches`` entry points.

    Parameters
    ----------
    spec
        ``sim``, ``virtual``, ``can0``, ``<interface>:<channel>`` or ``NAME:ARGS`` of any
        installed bench plug-in (:func:`edtest.plugins.resolve_bench`).
    setup
        The test setup.
    log_dir
        Where the CAN log (BLF/ASC) of the run goes, e.g. the report folder; None: a new
        temporary directory (the path is in ``bench.extras()["can_log"]``).
    realtime
        CAN benches: pace on the wall clock (default for real interfaces) or run lock-step
        (default for ``virtual``).
    profile
        Bench profile (path or loaded); None: the shipped default for ``edtest_bench.dbc``.
    """
    ep, args = resolve_bench(spec)
    try:
        factory: BenchFactory = ep.load()
    except Exception as error:  # a broken plug-in: say which one
        raise BenchConnectionError(f"bench {spec}: the bench plug-in {ep.name} = {ep.value} "
                                   f"cannot be loaded ({type(error).__name__}: {error})") from None
    bench = factory(args, setup, BenchRequest(spec.strip(), log_dir, realtime, profile))
    if not isinstance(bench, Bench):
        raise BenchConnectionError(f"bench {spec}: the bench plug-in {ep.name} = {ep.value} "
                                   f"returned {type(bench).__name__}, not an edtest Bench")
    return bench


# --- the shipped benches, registered in pyproject.toml like any lab's plug-in ------------------
def sim_bench(args: str, setup: TestSetup, request: BenchRequest) -> Bench:
    """``--bench sim``: the simulated plant in one compiled kernel."""
    from edtest.bench.sim import SimBench

    if args:
        raise BenchConnectionError(f"bench {request.spec}: the sim bench takes no arguments")
    return SimBench(setup)


def virtual_bench(args: str, setup: TestSetup, request: BenchRequest) -> Bench:
    """``--bench virtual``: CanBench and the bench emulator on python-can's ``virtual`` bus.

    ``virtual:NAME`` is python-can's virtual channel NAME (as ``<interface>:<channel>``), where
    e.g. ``python -m edtest.emulate --bench virtual:NAME`` answers.
    """
    if args:  # virtual:NAME: python-can's virtual channel NAME, a CAN bench without emulator
        return _can_bench("virtual", args, setup, request)
    prof = _profile(request)
    return open_virtual_bench(setup, profile=prof, log_dir=request.log_dir,
                              realtime=bool(request.realtime))


def socketcan_bench(args: str, setup: TestSetup, request: BenchRequest) -> Bench:
    """``--bench can0`` / ``socketcan:can0``: a real bench on a SocketCAN channel."""
    if not args:
        raise BenchConnectionError(f"bench {request.spec}: no channel after 'socketcan:'")
    return _can_bench("socketcan", args, setup, request)


def python_can_bench(args: str, setup: TestSetup, request: BenchRequest) -> Bench:
    """``--bench <interface>:<channel>`` (or ``can:<interface>:<channel>``): any python-can bus."""
    interface, channel = parse_bench_spec(args)
    return _can_bench(interface, channel, setup, request)


def _bus_spec(interface: str, channel: str, spec: str) -> str:
    """The user's own spec where it names this bus (``can0``), for the messages; else canonical."""
    try:
        if parse_bench_spec(spec) == (interface, channel):
            return spec.strip()
    except BenchConnectionError:
        pass
    return f"{interface}:{channel}"


def _profile(request: BenchRequest) -> BenchProfile:
    prof = request.profile
    return prof if isinstance(prof, BenchProfile) else load_profile(prof)


def _can_bench(interface: str, channel: str, setup: TestSetup, request: BenchRequest) -> Bench:
    from edtest.bench.can import CanBench

    prof = _profile(request)
    bus = open_bus(_bus_spec(interface, channel, request.spec), bitrate=prof.bitrate)
    log_root = _log_root(request.log_dir)
    rt = True if request.realtime is None else request.realtime
    identity = BenchIdentity(f"{interface}:{channel}", f"CAN bench on python-can {interface} channel {channel}",
                             {**_details(prof), "interface": interface, "channel": channel,
                              "bitrate": str(prof.bitrate)}, signal_step=prof.recorded_step())
    safe_name = channel.replace("/", "_").replace(":", "_")
    return CanBench(bus, setup, prof, identity=identity, realtime=rt,
                    log_path=log_root / f"can_{interface}_{safe_name}_{_stamp()}.{prof.log_format}")


def open_virtual_bench(
    setup: TestSetup,
    *,
    profile: BenchProfile | None = None,
    log_dir: Path | None = None,
    realtime: bool = False,
    injections: list | None = None,
) -> CanBench:
    """A CanBench and the in-process bench emulator on a fresh python-can ``virtual`` channel.

    Lock-step (``realtime=False``): the emulator is stepped right after each set of command
    frames; real time: the emulator runs in its own thread on its own clock. ``injections``
    (:class:`edtest.bench.emulator_io.Injection`) make the emulator misbehave, for tests and dry runs.
    """
    from edtest.bench.can import CanBench
    from edtest.bench.emulator import BenchEmulator

    prof = profile or load_profile()
    channel = f"edtest-{uuid.uuid4().hex[:12]}"
    emulator = BenchEmulator(setup, open_bus(f"virtual:{channel}"), prof, injections=injections)
    bus = open_bus(f"virtual:{channel}")
    how = "real time" if realtime else "lock-step, as fast as the frames go"
    identity = BenchIdentity("virtual", f"CAN bench emulator on python-can's virtual interface ({how})",
                             {**_details(prof), "interface": "virtual", "channel": channel},
                             signal_step=prof.recorded_step())
    bench = CanBench(bus, setup, prof, identity=identity, realtime=realtime,
                     log_path=_log_root(log_dir) / f"can_virtual_{_stamp()}.{prof.log_format}",
                     peer=None if realtime else emulator.step_lockstep)
    bench.emulator = emulator
    if realtime:
        emulator.start()
    bench.add_closer(emulator.close)
    return bench


def _log_root(log_dir: Path | None) -> Path:
    return Path(log_dir) if log_dir is not None else Path(tempfile.mkdtemp(prefix="edtest-can-"))


def _stamp() -> str:
    return datetime.now(UTC).strftime("%Y%m%dT%H%M%S%fZ")


def _details(prof: BenchProfile) -> dict[str, str]:
    return {"dbc": prof.dbc_path.name, "dbc_sha256": prof.dbc_sha256, "profile": prof.name}
