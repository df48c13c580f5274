"""
Fixels: ``seating_planner_interfaces/Fixel`` <-> :class:`seating_planner.dynamics.model.Fixel`.

A fixel message carries a 3-D point and normal in the fixture frame; the part
moves in the plane z = 0, so the normal's z component must vanish (within
:data:`seating_planner.dynamics.model.UNIT_TOLERANCE`) and the position's z is checked
for finiteness and otherwise ignored.  The library validates the rest (unit
normal within tolerance, friction >= 0) and names the field at fault.

A friction of NaN means "not given": it is replaced by ``default_friction``
when the caller passes one (the node passes its ``default_fixel_friction``
parameter), and rejected otherwise.  The fixture seldom changes between plans,
so :func:`fixels_from_msgs` memoises its fixels on the messages' numbers.
"""

import functools
import math
import struct
from typing import Optional, Sequence, Tuple

from seating_planner.dynamics.model import Fixel, UNIT_TOLERANCE
from seating_planner.errors import InvalidInputError
from seating_planner_interfaces.msg import Fixel as FixelMsg
from seating_planner_interfaces.msg import FixelArray


def fixel_from_msg(msg: FixelMsg, name: str = 'fixel',
                   default_friction: Optional[float] = None) -> Fixel:
    """
    Return the library fixel of a ``Fixel`` message.

    Parameters
    ----------
    msg : seating_planner_interfaces.msg.Fixel
        Position [m] and unit inward normal in the fixture frame, friction.
    name : str
        Field name used in error messages (``'fixels[2]'``).
    default_friction : float, optional
        Used when ``msg.friction`` is NaN.

    Returns
    -------
    seating_planner.dynamics.model.Fixel

    Raises
    ------
    InvalidInputError
        Non-finite values, a normal out of the plane or not of unit length,
        negative or missing friction.

    """
    p, n = msg.position, msg.normal
    return _fixel(p.x, p.y, p.z, n.x, n.y, n.z, msg.friction, name, default_friction)


def _fixel(px, py, pz, nx, ny, nz, friction, name: str,
           default_friction: Optional[float]) -> Fixel:
    """Return the library fixel of a fixel message's seven numbers (:func:`fixel_from_msg`)."""
    if not math.isfinite(pz):
        raise InvalidInputError(f'must be finite, got z = {pz}', field=f'{name}.position')
    if not math.isfinite(nz) or abs(nz) > UNIT_TOLERANCE:
        raise InvalidInputError(
            f'must lie in the fixture plane (z = 0), got z = {nz:.6g}', field=f'{name}.normal')
    if math.isnan(friction) and default_friction is not None:
        friction = default_friction
    return Fixel(position=(px, py), normal=(nx, ny), friction=friction, name=name)


def fixels_from_msgs(msgs: Sequence[FixelMsg], prefix: str = 'fixels',
                     default_friction: Optional[float] = None) -> Tuple[Fixel, ...]:
    """
    Return the library fixels of a sequence of ``Fixel`` messages (names ``prefix[i]``).

    Memoised on the bytes of the messages' numbers, the prefix and the default
    friction (fixels are immutable, so a repeated fixture gives the same
    objects); a message holding anything but floats (possible in one filled by
    hand) is converted without the memo, with the errors of :func:`fixel_from_msg`.
    """
    msgs = tuple(msgs)
    values = []
    for msg in msgs:
        p, n = msg.position, msg.normal
        values += (p.x, p.y, p.z, n.x, n.y, n.z, msg.friction)
    if set(map(type, values)) <= {float} and isinstance(prefix, str) \
            and (default_friction is None or type(default_friction) is float):
        return _cached_fixels(struct.pack(f'{len(values)}d', *values), prefix, default_friction)
    return tuple(fixel_from_msg(m, f'{prefix}[{i}]', default_friction)
                 for i, m in enumerate(msgs))


@functools.lru_cache(maxsize=8)
def _cached_fixels(values: bytes, prefix: str,
                   default_friction: Optional[float]) -> Tuple[Fixel, ...]:
    """Return the fixels of the packed numbers of :func:`fixels_from_msgs` (7 a fixel)."""
    numbers = struct.unpack(f'{len(values) // 8}d', values)
    return tuple(_fixel(*numbers[7 * i:7 * i + 7], f'{prefix}[{i}]', default_friction)
                 for i in range(len(numbers) // 7))


def fixel_to_msg(fixel: Fixel, msg: Optional[FixelMsg] = None) -> FixelMsg:
    """Return a ``Fixel`` message for a library fixel (z = 0)."""
    msg = FixelMsg() if msg is None else msg
    msg.position.x, msg.position.y = float(fixel.position[0]), float(fixel.position[1])
    msg.position.z = 0.0
    msg.normal.x, msg.normal.y = float(fixel.normal[0]), float(fixel.normal[1])
    msg.normal.z = 0.0
    msg.friction = float(fixel.friction)
    return msg


def fixel_array_to_msg(fixels: Sequence[Fixel], frame_id: str, stamp=None) -> FixelArray:
    """Return a ``FixelArray`` of library fixels in frame ``frame_id`` (stamp optional)."""
    msg = FixelArray()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.fixels = [fixel_to_msg(f) for f in fixels]
    return msg
