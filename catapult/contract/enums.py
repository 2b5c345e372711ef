"""One way to turn a user's value into an enum member, with a message naming the field and the choices."""

from __future__ import annotations

import enum
from typing import TypeVar

__all__ = ["coerce"]

E = TypeVar("E", bound=enum.Enum)


def coerce(kind: type[E], value: object, *, field: str, error: type[Exception] = ValueError) -> E:
    """``value`` as a member of ``kind``: a member itself, or the value of one (``"speed"``).

    Parameters
    ----------
    kind : type of enum.Enum
        The enumeration.
    value : object
        A member of ``kind`` or one of its values.
    field : str
        Name of the field or option, for the message (``"launch.release"``, ``"--integrator"``).
    error : type of Exception
        Raised when ``value`` is not a choice; called as ``error(message)``, or as
        ``error(message, field=field)`` when it accepts a ``field`` keyword.

    Returns
    -------
    enum.Enum
        The member.

    Raises
    ------
    Exception
        ``error`` with the message ``"FIELD = VALUE: expected one of 'a', 'b'"``.

    Examples
    --------
    >>> import enum
    >>> class Side(enum.Enum):
    ...     LOWER = "lower"
    >>> coerce(Side, "lower", field="side")
    <Side.LOWER: 'lower'>
    """
    if isinstance(value, kind):
        return value
    try:
        return kind(value)
    except (ValueError, TypeError):
        allowed = ", ".join(repr(member.value) for member in kind)
        message = f"{field} = {value!r}: expected one of {allowed}"
    try:
        exc = error(message, field=field)  # type: ignore[call-arg]
    except TypeError:
        exc = error(message)
    raise exc from None
