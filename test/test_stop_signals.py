"""
SIGINT and SIGTERM as the node's stop requests (seating_planner/ros/stop_signals.py).

``signal.raise_signal`` runs the Python handler before it returns, so these
tests are synchronous.  ``main`` on these handlers: test_ros_node.py.
"""

import signal

import pytest
from seating_planner.ros.stop_signals import STOP_SIGNALS, StopSignals


@pytest.mark.parametrize('first', STOP_SIGNALS)
def test_the_first_signal_asks_to_stop_and_a_second_to_hurry(first):
    with StopSignals() as signals:
        assert not signals.stop_requested() and not signals.hurried()
        signal.raise_signal(first)           # no KeyboardInterrupt, no exit
        assert signals.stop_requested() and not signals.hurried()
        for second in STOP_SIGNALS:
            signal.raise_signal(second)
            assert signals.stop_requested() and signals.hurried()


def test_leaving_the_block_restores_the_handlers_found_on_entry():
    seen = []

    def mine(signum, frame):
        seen.append(signum)
    before = {sig: signal.signal(sig, mine) for sig in STOP_SIGNALS}
    try:
        with StopSignals() as signals:
            for sig in STOP_SIGNALS:
                assert signal.getsignal(sig) == signals._handle
        for sig in STOP_SIGNALS:
            assert signal.getsignal(sig) is mine
            signal.raise_signal(sig)
        assert seen == list(STOP_SIGNALS)
    finally:
        for sig, handler in before.items():
            signal.signal(sig, handler)
