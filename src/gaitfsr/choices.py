"""One way to read a string-valued choice (an Enum of strings) from a user's text.

:class:`Choice` is the base of every enum that a command, a condition file or a cache row
names by its value (``Limit``, ``PointStatus``, ``EventMethod``, ...). Its members answer to
their value, case and surrounding blanks ignored; anything else is an
:class:`~gaitfsr.errors.InputError` whose message says what was asked for and what may be
given. Ground layer: every room may import it.
"""

from __future__ import annotations

from enum import Enum
from typing import ClassVar, Self

from gaitfsr.errors import InputError


class Choice(Enum):
    """An Enum whose members are picked by their value (``Limit.parse(" Lower")``).

    A subclass names what it is with the class keyword ``what`` (``class Limit(Choice,
    what="limit")``), which the error message uses: ``unknown limit 'x'; ...``. Hooks, for a
    message that must read otherwise: :meth:`aliases` (other spellings of a member),
    :meth:`describe` (how a member is listed), :meth:`choices_text` (the clause after the
    semicolon) and :meth:`unknown` (the whole message). Members stay plain Enum members:
    ``Limit("lower")`` and pickling work as for any Enum.
    """

    # An annotation only: a value here would make it a member (and forbid subclassing).
    _what: ClassVar[str]

    def __init_subclass__(cls, *, what: str, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        cls._what = what

    @classmethod
    def aliases(cls, member: Self) -> tuple[str, ...]:
        """Other spellings ``member`` answers to besides its value (compared lower-case)."""
        return ()

    @classmethod
    def describe(cls, member: Self) -> str:
        """How ``member`` is listed among the choices."""
        return str(member.value)

    @classmethod
    def listing(cls) -> str:
        """Every member, described, comma-separated."""
        return ", ".join(cls.describe(member) for member in cls)

    @classmethod
    def choices_text(cls) -> str:
        """What the message offers instead of an unknown text."""
        return f"choose one of: {cls.listing()}"

    @classmethod
    def unknown(cls, text: object) -> str:
        """The message for a text that names no member."""
        return f"unknown {cls._what} {text!r}; {cls.choices_text()}"

    @classmethod
    def recognize(cls, text: str) -> Self | None:
        """The member ``text`` names (its value or an alias, any case), else ``None``."""
        wanted = str(text).strip().lower()
        for member in cls:
            if wanted == member.value or wanted in (a.lower() for a in cls.aliases(member)):
                return member
        return None

    @classmethod
    def parse(cls, text: str | Self) -> Self:
        """``text`` as a member (a member is returned as it is); InputError otherwise."""
        if isinstance(text, cls):
            return text
        found = cls.recognize(str(text))
        if found is None:
            raise InputError(cls.unknown(text))
        return found
