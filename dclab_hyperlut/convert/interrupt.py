"""A stop request that cannot be lost

A signal handler that raises (KeyboardInterrupt) inside a weakref
callback or a ``__del__`` (h5py has many) is printed and dropped by
Python, and the conversion would then complete. The handler therefore
also sets a flag, which :func:`.file.convert_file` checks before it
renames its output.
"""
from __future__ import annotations

import signal


class StopRequest:
    """Set by a signal handler; checked before an output is published"""

    def __init__(self) -> None:
        self.signum: int | None = None

    def handler(self, signum, frame) -> None:
        self.signum = signum
        raise KeyboardInterrupt(signal.Signals(signum).name)

    def install(self, signums=(signal.SIGTERM,)) -> None:
        """Raise and remember on each of `signums` (main thread only)"""
        self.signum = None
        for signum in signums:
            signal.signal(signum, self.handler)

    @property
    def requested(self) -> bool:
        return self.signum is not None

    def check(self) -> None:
        """Raise KeyboardInterrupt if a stop was requested"""
        if self.signum is not None:
            raise KeyboardInterrupt(signal.Signals(self.signum).name)


#: The stop request of this process
STOP = StopRequest()
