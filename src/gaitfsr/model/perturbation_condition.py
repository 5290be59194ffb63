"""The FSR condition of a step or a trial: a perturbation named by (kind, f, A).

The thesis indexes its FSR tables by such a condition (Table 2, Eq. 3.6): a kind
(vertical, rotation, or both), the dominant frequency f and the half-amplitude A (metres
for vertical, radians for rotation). A recording's platform motion is characterized into
one (``mocap/platform.py``), a study names one (a cohort manifest's ``perturbation``
column, :meth:`PerturbationCondition.parse`; a command's flags,
:meth:`PerturbationCondition.from_values`), and :meth:`PerturbationCondition.perturbation`
gives the model's BOS motion for it through the one (kind, f, A) builder,
:func:`~gaitfsr.model.perturbation.perturbation_of`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass

from gaitfsr.errors import InputError
from gaitfsr.model.perturbation import (
    Perturbation,
    PerturbationKind,
    lacks_motion,
    perturbation_of,
    require_amplitude_deg,
    require_amplitude_m,
    require_frequency_hz,
)


@dataclass(frozen=True, slots=True)
class PerturbationCondition:
    """The FSR condition a step is assessed against (kind, dominant f and A).

    ``amplitude`` is metres for vertical, radians for rotation; for ``combined`` both
    ``amplitude_m`` and ``amplitude_rad`` are set.
    """

    kind: PerturbationKind = PerturbationKind.NONE
    frequency_hz: float = 0.0
    amplitude_m: float = 0.0
    amplitude_rad: float = 0.0

    def perturbation(self, phase_rad: float = 0.0) -> Perturbation:
        """The sinusoidal BOS motion of this condition (zero phase by default, as in
        Table 1; thesis §3.3.1), built by :func:`~gaitfsr.model.perturbation.perturbation_of`."""
        return perturbation_of(
            self.kind, self.frequency_hz, self.amplitude_m, self.amplitude_rad, phase_rad
        )

    @classmethod
    def from_values(
        cls,
        kind: PerturbationKind | str,
        frequency_hz: float | None = None,
        amplitude_m: float | None = None,
        amplitude_deg: float | None = None,
        *,
        amplitude_rad: float | None = None,
        names: Mapping[str, str] | None = None,
    ) -> PerturbationCondition:
        """A condition from its values given one by one (a command's flags), each checked
        once against the model's perturbation ranges (:mod:`gaitfsr.model.perturbation`).

        ``vertical`` needs ``frequency_hz`` and ``amplitude_m``; ``rotation`` needs
        ``frequency_hz`` and the angle, as ``amplitude_deg`` or ``amplitude_rad`` (kept
        as given: no round trip through degrees); ``combined`` needs all three; ``none``
        takes no value (any given is not used). A value that the kind does not need is
        not used. ``names`` says how the messages name each value: keys ``kind``,
        ``frequency_hz``, ``amplitude_m``, ``amplitude_deg``, ``amplitude_rad`` (default:
        the keys themselves), so that a command's message names the flag its user typed.
        """
        label = {k: k for k in _VALUE_NAMES} | dict(names or {})
        k = PerturbationKind.parse(kind)
        if k is PerturbationKind.RECORDED:
            raise InputError(
                f"{label['kind']} {k.value}: a recorded track has no (kind, f, A); name its "
                "dominant sinusoid instead"
            )
        if k is PerturbationKind.NONE:
            return cls()
        wants_m = k in (PerturbationKind.VERTICAL, PerturbationKind.COMBINED)
        wants_angle = k in (PerturbationKind.ROTATION, PerturbationKind.COMBINED)
        angle_key = "amplitude_rad" if amplitude_rad is not None else "amplitude_deg"
        angle = amplitude_rad if amplitude_rad is not None else amplitude_deg
        missing = [
            label[key]
            for key, value, wanted in (
                ("frequency_hz", frequency_hz, True),
                ("amplitude_m", amplitude_m, wants_m),
                (angle_key, angle, wants_angle),
            )
            if wanted and value is None
        ]
        if missing:
            needed = " and ".join(dict.fromkeys(missing))  # one name once (a shared flag)
            raise InputError(f"{label['kind']} {k.value} needs {needed}")
        # every value the kind wants is given here (None only where not wanted)
        assert frequency_hz is not None
        f = require_frequency_hz(frequency_hz, label["frequency_hz"])
        a_m = 0.0
        if wants_m and amplitude_m is not None:
            a_m = require_amplitude_m(amplitude_m, label["amplitude_m"])
        a_rad = 0.0
        if wants_angle and amplitude_rad is not None:
            require_amplitude_deg(math.degrees(amplitude_rad), label["amplitude_rad"])
            a_rad = float(amplitude_rad)
        elif wants_angle and amplitude_deg is not None:
            a_rad = math.radians(require_amplitude_deg(amplitude_deg, label["amplitude_deg"]))
        return cls(k, f, a_m, a_rad)

    def to_dict(self) -> dict[str, object]:
        return {
            "kind": self.kind.value,
            "frequency_hz": self.frequency_hz,
            "amplitude_m": self.amplitude_m,
            "amplitude_rad": self.amplitude_rad,
        }

    @classmethod
    def parse(cls, text: str) -> PerturbationCondition:
        """A condition from its text form, each number with its unit (:data:`CONDITION_TEXT`):
        ``none``, ``vertical 1Hz 5cm``, ``rotation 3 Hz 10 deg``, ``combined 1Hz 2cm 2deg``.

        Units: Hz; m, cm or mm for vertical; deg or rad for rotation. Values are checked
        against the model's perturbation ranges (:mod:`gaitfsr.model.perturbation`).
        """
        words = str(text).strip().lower()
        kind_text, _, rest = words.partition(" ")
        try:
            kind = PerturbationKind.parse(kind_text)
        except InputError:
            raise InputError(f"perturbation {text!r}: {CONDITION_TEXT}") from None
        if kind is PerturbationKind.RECORDED:
            raise InputError(
                f"perturbation {text!r}: a recorded track has no (kind, f, A); name its "
                "dominant sinusoid instead, e.g. 'vertical 1Hz 5cm'"
            )
        values: dict[str, list[float]] = {"hz": [], "m": [], "deg": []}
        position = 0
        for match in _VALUE_WITH_UNIT.finditer(rest):
            if rest[position : match.start()].strip():
                break
            number, unit = float(match.group(1)), match.group(2)
            scale = {"mm": 1e-3, "cm": 1e-2, "rad": 180 / math.pi}
            values[_UNIT_AXIS[unit]].append(number * scale.get(unit, 1.0))
            position = match.end()
        if rest[position:].strip():
            raise InputError(
                f"perturbation {text!r}: cannot read {rest[position:].strip()!r}; {CONDITION_TEXT}"
            )
        wants_m = kind in (PerturbationKind.VERTICAL, PerturbationKind.COMBINED)
        wants_rad = kind in (PerturbationKind.ROTATION, PerturbationKind.COMBINED)
        if kind is PerturbationKind.NONE:
            if any(values.values()):
                raise InputError(f"perturbation {text!r}: 'none' takes no frequency or amplitude")
            return cls()
        expected = {"hz": 1, "m": int(wants_m), "deg": int(wants_rad)}
        if any(len(values[k]) != n for k, n in expected.items()):
            raise InputError(
                f"perturbation {text!r}: {kind.value} needs one frequency (Hz)"
                + (" and one vertical amplitude (m, cm or mm)" if wants_m else "")
                + (" and one rotation amplitude (deg or rad)" if wants_rad else "")
                + f"; {CONDITION_TEXT}"
            )
        try:
            condition = cls.from_values(
                kind,
                values["hz"][0],
                values["m"][0] if wants_m else None,
                values["deg"][0] if wants_rad else None,
                names=_TEXT_NAMES,
            )
        except InputError as exc:
            raise InputError(f"perturbation {text!r}: {exc}") from None
        if lacks_motion(
            kind, condition.frequency_hz, condition.amplitude_m, condition.amplitude_rad
        ):
            raise InputError(
                f"perturbation {text!r}: frequency and amplitude must be > 0; write 'none' "
                "for unperturbed walking"
            )
        return condition


#: The values :meth:`PerturbationCondition.from_values` names in its messages.
_VALUE_NAMES = ("kind", "frequency_hz", "amplitude_m", "amplitude_deg", "amplitude_rad")
#: How :meth:`PerturbationCondition.parse`'s messages name them (its text has no keys).
_TEXT_NAMES = {
    "frequency_hz": "frequency",
    "amplitude_m": "amplitude",
    "amplitude_deg": "amplitude",
}

#: How a condition is written (:meth:`PerturbationCondition.parse`), for messages and docs.
CONDITION_TEXT = (
    "write 'none', or KIND FREQUENCY AMPLITUDE with units, e.g. 'vertical 1Hz 5cm', "
    "'rotation 3Hz 10deg', 'combined 1Hz 2cm 2deg'"
)
_VALUE_WITH_UNIT = re.compile(
    r"([-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?)\s*(hz|mm|cm|m|deg|°|rad)(?![a-z])"
)
_UNIT_AXIS = {"hz": "hz", "mm": "m", "cm": "m", "m": "m", "deg": "deg", "°": "deg", "rad": "deg"}
