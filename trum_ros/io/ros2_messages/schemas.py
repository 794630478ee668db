"""The ROS 2 message types the package logs: names, ``ros2msg`` schemas and type hashes.

rosbag2 takes a type's ``.msg`` text and its RIHS01 type-description hash from an installed
ROS 2; this package writes the same logs without one. Both come from the ROS 2 Jazzy type
store of `rosbags <https://gitlab.com/ternaris/rosbags>`_, which carries the Jazzy
definitions of the common interface packages. Its ``.msg`` texts hold the fields and
constants of the installed files without their comments and field default values (of the
logged types only ``geometry_msgs/Quaternion`` has defaults), neither of which changes the
CDR layout or the hash; the tests compare them with the installed ``.msg`` files and hashes.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore

_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_SEPARATOR = "=" * 80

STAMPED_FLOAT64_COUNTS: dict[str, int] = {
    "geometry_msgs/msg/PoseStamped": 7,
    "geometry_msgs/msg/TwistStamped": 6,
    "geometry_msgs/msg/PointStamped": 3,
    "geometry_msgs/msg/Vector3Stamped": 3,
    "geometry_msgs/msg/WrenchStamped": 6,
}
"""Message types made of a ``std_msgs/Header`` and a fixed number of ``float64`` values."""

JOINT_STATE = "sensor_msgs/msg/JointState"
FLOAT64_MULTI_ARRAY = "std_msgs/msg/Float64MultiArray"
CLOCK = "rosgraph_msgs/msg/Clock"
DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"

LOGGED_TYPES: tuple[str, ...] = (
    *STAMPED_FLOAT64_COUNTS, JOINT_STATE, FLOAT64_MULTI_ARRAY, CLOCK, DIAGNOSTIC_ARRAY)
"""The message types the package encodes, as ``pkg/msg/Type``."""


def full_name(msgtype: str) -> str:
    """Return the ``pkg/msg/Type`` form of a message type name.

    Parameters
    ----------
    msgtype : str
        ``pkg/Type`` or ``pkg/msg/Type``.

    Returns
    -------
    str
        ``pkg/msg/Type``.

    Raises
    ------
    ValueError
        If the name has neither form.
    """
    parts = msgtype.split("/")
    if len(parts) == 2 and all(parts):
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3 and parts[1] == "msg" and parts[0] and parts[2]:
        return msgtype
    raise ValueError(f"not a ROS 2 message type name: {msgtype!r}")


def _dependencies(msgtype: str, fielddefs: dict | None = None) -> list[str]:
    """The message types a type's fields use, sorted as rosbag2 orders them (from
    ``fielddefs``, default the type store's)."""
    found = set()
    for _, (node, args) in (fielddefs or _TYPESTORE.fielddefs)[msgtype][1]:
        if node in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            node, args = args[0]
        if node == Nodetype.NAME:
            found.add(args)
    return sorted(found)


def _closure(msgtypes: tuple[str, ...]) -> list[str]:
    """The types and, after each, the types it depends on, every one once."""
    names: list[str] = []
    pending = list(msgtypes)
    while pending:
        name = pending.pop(0)
        if name not in names:
            names.append(name)
            pending += _dependencies(name)
    return names


@cache
def _definition(msgtype: str) -> str:
    """The ``.msg`` text of one type, without its dependencies."""
    return _TYPESTORE.generate_msgdef(msgtype, ros_version=2)[0].split(_SEPARATOR)[0]


MSG_DEFINITIONS: dict[str, str] = {name: _definition(name) for name in _closure(LOGGED_TYPES)}
"""``.msg`` texts (ROS 2 Jazzy) of the logged types and their dependencies, by
``pkg/msg/Type``."""

TYPE_HASHES: dict[str, str] = {name: _TYPESTORE.hash_rihs01(name) for name in MSG_DEFINITIONS}
"""RIHS01 type-description hashes (ROS 2 Jazzy), by ``pkg/msg/Type``."""


def _short_name(msgtype: str) -> str:
    package, _, name = msgtype.split("/")
    return f"{package}/{name}"


def register_missing(msgtype: str, read_definition: Callable[[str], str]) -> None:
    """Add a type that the Jazzy type store lacks (a message package of one's own), and each
    dependency it lacks, to the store, from their ``.msg`` texts.

    Parameters
    ----------
    msgtype : str
        ``pkg/msg/Type`` or ``pkg/Type``; nothing happens if the store has it.
    read_definition : callable
        Returns the ``.msg`` text of a ``pkg/msg/Type`` (e.g. from the installed package).

    Raises
    ------
    ValueError
        A ``.msg`` text does not parse.
    OSError, LookupError
        From ``read_definition``: a definition cannot be found.
    """
    found: dict = {}
    pending = [full_name(msgtype)]
    while pending:
        name = pending.pop()
        if name in found or name in _TYPESTORE.fielddefs:
            continue
        try:
            found.update(get_types_from_msg(read_definition(name), name))
        except TypesysError as exc:
            raise ValueError(f"the .msg text of {name} does not parse: {exc}") from None
        pending += _dependencies(name, found)
    if found:
        _TYPESTORE.register(found)


@cache
def schema_text(msgtype: str) -> str:
    """Return the complete ``ros2msg`` definition of a message type, as rosbag2 lays it out.

    The type's ``.msg`` text comes first; every dependency not yet included follows, depth
    first in sorted order, after a newline, a line of 80 ``=`` and a line ``MSG: pkg/Type``
    (rosbag2's ``LocalMessageDefinitionSource``).

    Parameters
    ----------
    msgtype : str
        ``pkg/msg/Type`` or ``pkg/Type``: a type of the Jazzy type store, or one added by
        :func:`register_missing`.

    Returns
    -------
    str
        The MCAP schema data (UTF-8 text).

    Raises
    ------
    KeyError
        If the type store does not hold that type.
    """
    msgtype = full_name(msgtype)
    if msgtype not in _TYPESTORE.fielddefs:
        raise KeyError(f"no message definition for {msgtype!r}: not a ROS 2 Jazzy type of the type store")
    seen: set[str] = set()

    def expand(name: str) -> str:
        text = _definition(name)
        for dependency in _dependencies(name):
            if dependency not in seen:
                seen.add(dependency)
                text += f"\n{_SEPARATOR}\nMSG: {_short_name(dependency)}\n" + expand(dependency)
        return text

    return expand(msgtype)
