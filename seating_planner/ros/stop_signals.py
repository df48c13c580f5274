"""
SIGINT and SIGTERM as stop requests, handled in the main thread (doc/ros_interface.md).

The node process installs these handlers instead of rclpy's
(``rclpy.init(signal_handler_options=SignalHandlerOptions.NO)``).  rclpy's
handlers trigger every executor's guard condition from a thread of their own,
while SIGINT also raises KeyboardInterrupt in the main thread, which then
shuts those executors down; when that thread ran late (two busy cores), the
node died of SIGSEGV in ``rcl_trigger_guard_condition``.  Here a signal is
only recorded, and the spin loop polls for it: nothing runs in another thread.
"""

import signal
from typing import Callable, Dict, List

#: The signals that stop the node.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopSignals:
    """
    Turn SIGINT and SIGTERM into stop requests while installed (a ``with`` block).

    The first signal asks to stop (:meth:`stop_requested`); a later one to
    hurry (:meth:`hurried`: stop waiting for running work).  The handler only
    appends to :attr:`received` (one C call: no lock a nested handler could
    wait for) and never raises, so no exception lands at an arbitrary point of
    the main thread.  Python calls the handler once for signals that arrive
    before it runs (while the main thread waits in C, up to the spin loop's
    poll): they count as one.  Leaving the block restores the handlers found
    on entry; one installed outside Python (:func:`signal.getsignal` gives
    None) comes back as the default.  Python runs signal handlers in the main
    thread only, so entering the block elsewhere raises ValueError (from
    :func:`signal.signal`).
    """

    def __init__(self) -> None:
        """Start with no signal received; nothing is installed before ``__enter__``."""
        #: The signals received, in order.
        self.received: List[int] = []
        self._previous: Dict[int, Callable] = {}

    def stop_requested(self) -> bool:
        """Return True once a signal has arrived."""
        return len(self.received) >= 1

    def hurried(self) -> bool:
        """Return True once a second signal has arrived."""
        return len(self.received) >= 2

    def _handle(self, signum, frame) -> None:
        self.received.append(signum)

    def __enter__(self) -> 'StopSignals':
        """Install the handlers; return self."""
        for sig in STOP_SIGNALS:
            previous = signal.signal(sig, self._handle)
            # None: a handler not installed from Python; the default is what it restores.
            self._previous[sig] = signal.SIG_DFL if previous is None else previous
        return self

    def __exit__(self, *exc) -> None:
        """Restore the handlers found on entry."""
        while self._previous:
            sig, previous = self._previous.popitem()
            signal.signal(sig, previous)
