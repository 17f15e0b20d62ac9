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
==========================  ==================================================================

A bus that cannot be opened raises :class:`~edtest.errors.BenchConnectionError` with one line
naming the bench, the interface and channel, and what to check.
"""

from __future__ import annotations

import errno
import logging
import tempfile
import uuid
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING

import can

from edtest.bench.base import Bench, BenchIdentity
from edtest.bench.profile import BenchProfile, load_profile
from edtest.errors import BenchConnectionError
from edtest.params import TestSetup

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
    kwargs: dict[str, object] = {}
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
    return f"bench {spec}: python-can interface '{interface}' channel '{channel}' cannot be opened ({detail}{note}) — {hint}"


def open_bench(
    spec: str,
    setup: TestSetup,
    *,
    log_dir: Path | None = None,
    realtime: bool | None = None,
    profile: BenchProfile | str | Path | None = None,
) -> Bench:
    """Open the bench named by ``spec`` for ``setup``.

    Parameters
    ----------
    spec
        ``sim``, ``virtual``, ``can0`` or ``<interface>:<channel>``.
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
    from edtest.bench.can import CanBench

    kind = spec.strip()
    if kind == "sim":
        from edtest.bench.sim import SimBench

        return SimBench(setup)
    prof = profile if isinstance(profile, BenchProfile) else load_profile(profile)
    if kind == "virtual":
        return open_virtual_bench(setup, profile=prof, log_dir=log_dir, realtime=bool(realtime))
    interface, channel = parse_bench_spec(kind)
    bus = open_bus(kind, bitrate=prof.bitrate)
    log_root = _log_root(log_dir)
    rt = True if realtime is None else realtime
    identity = BenchIdentity(f"{interface}:{channel}", f"CAN bench on python-can {interface} channel {channel}",
                             {**_details(prof), "interface": interface, "channel": channel,
                              "bitrate": str(prof.bitrate)})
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
) -> "CanBench":
    """A CanBench and the in-process bench emulator on a fresh python-can ``virtual`` channel.

    Lock-step (``realtime=False``): the emulator is stepped right after each set of command
    frames; real time: the emulator runs in its own thread on its own clock. ``injections``
    (:class:`edtest.bench.emulator.Injection`) make the emulator misbehave, for tests and dry runs.
    """
    from edtest.bench.can import CanBench
    from edtest.bench.emulator import BenchEmulator

    prof = profile or load_profile()
    channel = f"edtest-{uuid.uuid4().hex[:12]}"
    emulator = BenchEmulator(setup, open_bus(f"virtual:{channel}"), prof, injections=injections)
    bus = open_bus(f"virtual:{channel}")
    how = "real time" if realtime else "lock-step, as fast as the frames go"
    identity = BenchIdentity("virtual", f"CAN bench emulator on python-can's virtual interface ({how})",
                             {**_details(prof), "interface": "virtual", "channel": channel})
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
    return datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%S%fZ")


def _details(prof: BenchProfile) -> dict[str, str]:
    return {"dbc": prof.dbc_path.name, "dbc_sha256": prof.dbc_sha256, "profile": prof.name}
