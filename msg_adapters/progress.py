"""
Verification progress: :class:`~seating_planner.execution.verification.VerifyProgress` -> feedback.

The library reports after every batch of rollouts; the node publishes each
report as a ``PlanVerifiedPushes`` feedback message (``elapsed`` is the
node's to fill).  The best push so far is read as a push point
(:func:`msg_adapters.push.push_point_to_msg`).
"""

from typing import Any

from seating_planner_interfaces.action import PlanVerifiedPushes

from .push import push_point_to_msg


def progress_to_feedback(progress: Any, msg=None):
    """
    Return (or fill) a ``PlanVerifiedPushes.Feedback`` for a progress report.

    Parameters
    ----------
    progress : object
        With ``candidates_checked``, ``candidates_total``, ``rollouts_done``,
        ``rollouts_total`` (int) and ``best`` (a push point, or None before the
        first candidate is done).
    msg : PlanVerifiedPushes.Feedback, optional
        Filled in place when given.

    Returns
    -------
    PlanVerifiedPushes.Feedback
        ``has_best`` false and ``best`` left at its message defaults when
        there is no best push yet.

    """
    msg = PlanVerifiedPushes.Feedback() if msg is None else msg
    msg.candidates_checked = int(progress.candidates_checked)
    msg.candidates_total = int(progress.candidates_total)
    msg.rollouts_done = int(progress.rollouts_done)
    msg.rollouts_total = int(progress.rollouts_total)
    msg.has_best = progress.best is not None
    if msg.has_best:
        push_point_to_msg(progress.best, msg.best)
    return msg
