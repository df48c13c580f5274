"""
Impulse sets: ``ImpulseSet`` messages <-> :class:`seating_planner.sets.polyhedra.ImpulseSet`.

Matrices travel as flat row-major ``float64[]`` arrays with 3 columns
(impulse x [N s], impulse y [N s], angular impulse [N m s]).  ``apex`` is
written from the library's ``apex`` (the first vertex; NaN for an empty set,
whose fields carry no meaning) and ignored on the way back, where the library
derives it from the vertices again.
"""

import math
from typing import Optional

import numpy as np
from seating_planner.errors import InvalidInputError
from seating_planner.sets.polyhedra import ImpulseSet
from seating_planner_interfaces.msg import ImpulseSet as ImpulseSetMsg

from ._arrays import from_array, to_double_array

NAN3 = (math.nan, math.nan, math.nan)


def impulse_set_to_msg(impulse_set: Optional[ImpulseSet],
                       msg: Optional[ImpulseSetMsg] = None) -> ImpulseSetMsg:
    """
    Return (or fill) an ``ImpulseSet`` message for a library impulse set.

    Parameters
    ----------
    impulse_set : seating_planner.sets.polyhedra.ImpulseSet or None
        A set in 3-D impulse space; None (not computed) is sent as an empty set.
    msg : seating_planner_interfaces.msg.ImpulseSet, optional
        Filled in place when given.

    Returns
    -------
    seating_planner_interfaces.msg.ImpulseSet

    Raises
    ------
    InvalidInputError
        The set is not three-dimensional (a point part).

    """
    msg = ImpulseSetMsg() if msg is None else msg
    if impulse_set is None:
        return empty_impulse_set_msg(msg)
    if impulse_set.A.shape[1] != 3:
        raise InvalidInputError(
            f'the message carries 3-D impulse sets, got dimension {impulse_set.A.shape[1]}',
            field='impulse_set')
    msg.a = to_double_array(impulse_set.A)
    msg.b = to_double_array(impulse_set.b)
    msg.vertices = to_double_array(impulse_set.vertices)
    msg.generators = to_double_array(impulse_set.generators)
    apex = impulse_set.apex
    msg.apex = np.array(NAN3 if apex is None else apex, dtype=np.float64)
    msg.empty = bool(impulse_set.empty)
    return msg


def empty_impulse_set_msg(msg: Optional[ImpulseSetMsg] = None) -> ImpulseSetMsg:
    """Return (or fill) an empty ``ImpulseSet`` message (no rows, apex NaN, ``empty`` true)."""
    msg = ImpulseSetMsg() if msg is None else msg
    msg.a = to_double_array(())
    msg.b = to_double_array(())
    msg.vertices = to_double_array(())
    msg.generators = to_double_array(())
    msg.apex = np.array(NAN3, dtype=np.float64)
    msg.empty = True
    return msg


def impulse_set_from_msg(msg: ImpulseSetMsg, name: str = 'impulse_set') -> ImpulseSet:
    """
    Return the library impulse set of an ``ImpulseSet`` message.

    Parameters
    ----------
    msg : seating_planner_interfaces.msg.ImpulseSet
        The message.
    name : str
        Field name used in error messages.

    Returns
    -------
    seating_planner.sets.polyhedra.ImpulseSet
        With read-only copies of the arrays.

    Raises
    ------
    InvalidInputError
        An array whose length is not a multiple of 3, or ``b`` not matching ``a``.

    """
    a_mat = from_array(msg.a, np.float64, f'{name}.a', columns=3)
    b_vec = from_array(msg.b, np.float64, f'{name}.b')
    if len(b_vec) != len(a_mat):
        raise InvalidInputError(
            f'has {len(b_vec)} entries for {len(a_mat)} rows of a', field=f'{name}.b')
    return ImpulseSet(
        A=a_mat, b=b_vec,
        vertices=from_array(msg.vertices, np.float64, f'{name}.vertices', columns=3),
        generators=from_array(msg.generators, np.float64, f'{name}.generators', columns=3),
        empty=bool(msg.empty))
