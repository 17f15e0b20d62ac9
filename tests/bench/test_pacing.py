"""The real-time loop's guard against the garbage collector's long passes (edtest.bench.pacing)."""

from __future__ import annotations

import gc

from edtest.bench.pacing import freeze_heap, frozen_heap, unfreeze_heap


def test_the_heap_is_frozen_while_a_loop_runs_and_given_back_after() -> None:
    alive = [object() for _ in range(1000)]  # noqa: F841 - tracked objects to freeze
    assert gc.get_freeze_count() == 0
    freeze_heap()
    freeze_heap()  # nested (a bench inside a conformance run): one freeze
    assert gc.get_freeze_count() > 0
    unfreeze_heap()
    assert gc.get_freeze_count() > 0  # the outer one still runs
    unfreeze_heap()
    assert gc.get_freeze_count() == 0
    unfreeze_heap()  # one too many: harmless


def test_a_timed_sequence_runs_without_collector_passes() -> None:
    assert gc.isenabled()
    with frozen_heap(collect=False):
        assert not gc.isenabled() and gc.get_freeze_count() > 0
    assert gc.isenabled() and gc.get_freeze_count() == 0
    with frozen_heap():
        assert gc.isenabled()
