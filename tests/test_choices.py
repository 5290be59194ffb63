"""The one parse of string-valued enums (``gaitfsr.choices.Choice``): members answer to
their value in any case, hooks shape the message, and members stay plain Enum members."""

from __future__ import annotations

import pickle
from collections.abc import Callable
from enum import StrEnum

import pytest

from gaitfsr.choices import Choice
from gaitfsr.errors import InputError
from gaitfsr.fsr.ocp.limit import Limit
from gaitfsr.fsr.points.status import PointStatus
from gaitfsr.measures.cohort import Condition
from gaitfsr.model.contact import FrictionModel


class Colour(Choice, what="colour"):
    RED = "red"
    DARK_BLUE = "dark-blue"


class Size(Choice, StrEnum, what="size"):
    SMALL = "small"
    LARGE = "large"

    @classmethod
    def aliases(cls, member: Size) -> tuple[str, ...]:
        return (member.value[0].upper(),)

    @classmethod
    def describe(cls, member: Size) -> str:
        return f"{member.value} or {member.value[0].upper()}"


def test_value_in_any_case_and_blanks_names_the_member() -> None:
    assert Colour.parse("  Dark-Blue ") is Colour.DARK_BLUE
    assert Colour.parse(Colour.RED) is Colour.RED


def test_unknown_text_names_the_thing_and_lists_the_values() -> None:
    with pytest.raises(InputError) as info:
        Colour.parse("green")
    assert str(info.value) == "unknown colour 'green'; choose one of: red, dark-blue"


def test_aliases_and_descriptions_are_hooks() -> None:
    assert Size.parse("l") is Size.LARGE
    assert Size.recognize("medium") is None
    with pytest.raises(InputError) as info:
        Size.parse("medium")
    assert str(info.value) == "unknown size 'medium'; choose one of: small or S, large or L"


def test_members_stay_enum_members() -> None:
    assert Colour("red") is Colour.RED
    assert [m.name for m in Colour] == ["RED", "DARK_BLUE"]
    assert str(Size.SMALL) == "small"  # StrEnum's str survives the base
    for member in (Colour.DARK_BLUE, Size.LARGE, Limit.UPPER, PointStatus.FAILED):
        assert pickle.loads(pickle.dumps(member)) is member


@pytest.mark.parametrize(
    ("parse", "text", "message"),
    [
        (Limit.parse, "sideways", "unknown limit 'sideways'; choose 'lower' or 'upper'"),
        (
            PointStatus.parse,
            "done",
            "unknown point status 'done'; expected one of: solved, infeasible, failed",
        ),
        (
            Condition.parse,
            "mid",
            "unknown condition 'mid'; choose one of: low (Lp), high (Hp)",
        ),
        (
            FrictionModel.parse,
            "coulomb",
            "unknown friction 'coulomb'; choose one of: brown-mcphee, none",
        ),
    ],
)
def test_each_enum_keeps_its_message(
    parse: Callable[[str], object], text: str, message: str
) -> None:
    with pytest.raises(InputError) as info:
        parse(text)
    assert str(info.value) == message


def test_condition_answers_to_its_table_label() -> None:
    assert Condition.parse("Hp") is Condition.HIGH
    assert Condition.parse("lp") is Condition.LOW
