"""
SIGINT and SIGTERM as the node's stop requests (seating_planner/ros/stop_signals.py).

``signal.raise_signal`` runs the Python handler before it returns, so these
tests are synchronous.  The last one runs ``main`` in this process, in this
module's ROS domain, with its spin loop (the main thread's; the action's
thread spins as ever) replaced by one that checks which handlers are in force
and signals itself.
"""

import signal
import threading

import pytest
import ros_helpers as rh
from seating_planner.ros import node as node_module
from seating_planner.ros.stop_signals import STOP_SIGNALS, StopSignals

DOMAIN = rh.isolate_domain()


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


@pytest.mark.ros
def test_main_runs_on_its_own_handlers_and_exits_0_on_sigint(monkeypatch):
    """
    The node's main installs no rclpy signal handlers: SIGINT only asks its loop to stop.

    With rclpy's (the default of ``rclpy.init``), SIGINT raised
    KeyboardInterrupt in the main thread while rclpy's own thread triggered
    the executors' guard conditions, which that KeyboardInterrupt then had
    destroyed: SIGSEGV in ``rcl_trigger_guard_condition``.
    """
    from rclpy.signals import get_current_signal_handlers_options, SignalHandlerOptions
    seen = {}
    spin = node_module.spin

    def one_signal(executor, context, stop):
        if threading.current_thread() is not threading.main_thread():
            return spin(executor, context, stop)  # the action's thread
        seen['rclpy handlers'] = get_current_signal_handlers_options()
        seen['ours'] = signal.getsignal(signal.SIGINT)
        seen['before'] = stop()
        signal.raise_signal(signal.SIGINT)
        seen['after'] = stop()
        seen['context up'] = context.ok()
    monkeypatch.setattr(node_module, 'spin', one_signal)
    monkeypatch.setenv('ROS_DOMAIN_ID', str(DOMAIN))
    previous = signal.getsignal(signal.SIGINT)
    code = node_module.main(['seating_planner_node', '--ros-args', '--params-file',
                             str(rh.PARAMS_FILE)])
    assert code == 0
    assert seen['rclpy handlers'] == SignalHandlerOptions.NO
    assert getattr(seen['ours'], '__self__', None).__class__ is StopSignals
    assert not seen['before'] and seen['after'] and seen['context up']
    assert signal.getsignal(signal.SIGINT) is previous
