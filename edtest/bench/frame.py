"""The frames edtest sends: python-can messages that python-can's virtual bus copies cheaply.

``can.interfaces.virtual.VirtualBus.send`` gives every receiver a ``copy.deepcopy`` of the sent
message; ``can.Message.__deepcopy__`` copies its data through the generic ``copy`` machinery
(``bytearray.__reduce_ex__``), the larger part of a virtual frame's cost. :class:`Frame` is a
``can.Message`` whose deep copy is a plain ``can.Message`` with the same fields and its own copy
of the data, built directly. Every interface carries it as it carries any message.
"""

from __future__ import annotations

from copy import deepcopy
from typing import Any

import can


class Frame(can.Message):
    """A ``can.Message`` with a direct deep copy (the same fields, the data copied)."""

    __slots__ = ()

    def __deepcopy__(self, memo: dict[int, Any] | None) -> can.Message:
        channel = self.channel
        if not isinstance(channel, (str, int, type(None))):
            channel = deepcopy(channel, memo)
        return can.Message(
            timestamp=self.timestamp,
            arbitration_id=self.arbitration_id,
            is_extended_id=self.is_extended_id,
            is_remote_frame=self.is_remote_frame,
            is_error_frame=self.is_error_frame,
            channel=channel,
            dlc=self.dlc,
            data=bytearray(self.data),
            is_fd=self.is_fd,
            is_rx=self.is_rx,
            bitrate_switch=self.bitrate_switch,
            error_state_indicator=self.error_state_indicator,
        )
