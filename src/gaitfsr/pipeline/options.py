"""The choices ``assess`` and ``cohort`` take: where the FSR comes from (``--fsr``) and
where the subject FSR's toe-off state comes from (``--toe-off``), each parsed once."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from pathlib import Path

from gaitfsr.choices import Choice
from gaitfsr.errors import InputError


class FSRChoice(Enum):
    """Where the FSR limits come from (``--fsr``)."""

    THESIS = "thesis"
    SUBJECT = "subject"
    DIRECTORY = "directory"


@dataclass(frozen=True, slots=True)
class FSRSpec:
    """``--fsr thesis|subject|DIR`` parsed: the choice and, for a folder, its path."""

    choice: FSRChoice
    directory: Path | None = None

    @classmethod
    def parse(cls, value: str | Path | FSRSpec) -> FSRSpec:
        if isinstance(value, FSRSpec):
            return value
        text = str(value).strip()
        if text.lower() == FSRChoice.THESIS.value:
            return cls(FSRChoice.THESIS)
        if text.lower() == FSRChoice.SUBJECT.value:
            return cls(FSRChoice.SUBJECT)
        folder = Path(text).expanduser()
        if folder.is_dir():
            return cls(FSRChoice.DIRECTORY, folder.resolve())
        raise InputError(
            f"--fsr {text!r}: give 'thesis' (the thesis's Table 2 limits), 'subject' (the "
            "subject's own FSR, computed and cached) or an existing folder of FSR results "
            "(from `gaitfsr fsr sweep --out DIR`)"
        )

    @property
    def label(self) -> str:
        if self.choice is FSRChoice.DIRECTORY:
            return f"folder {self.directory}"
        return str(self.choice.value)


class ToeOffChoice(Choice, what="--toe-off"):
    """Where the subject FSR's toe-off state comes from (``--toe-off``)."""

    #: measured in the assessed trial(s) (``mocap/toe_off_state.py``); the formulation's
    #: default box when it cannot be (no leg markers, fewer than 3 toe-offs)
    MEASURED = "measured"
    #: the formulation's own default box
    DEFAULT = "default"

    @classmethod
    def unknown(cls, text: object) -> str:
        return (
            f"--toe-off {text!r}: choose 'measured' (from the assessed trials) or 'default' "
            "(the formulation's own toe-off box)"
        )
