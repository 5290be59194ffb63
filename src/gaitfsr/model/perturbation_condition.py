"""The FSR condition of a step or a trial: a perturbation named by (kind, f, A).

The thesis indexes its FSR tables by such a condition (Table 2, Eq. 3.6): a kind
(vertical, rotation, or both), the dominant frequency f and the half-amplitude A (metres
for vertical, radians for rotation). A recording's platform motion is characterized into
one (``mocap/platform.py``), a study names one (a cohort manifest's ``perturbation``
column, :meth:`PerturbationCondition.parse`), and :meth:`PerturbationCondition.perturbation`
gives the model's BOS motion for it through the one (kind, f, A) builder,
:func:`~gaitfsr.model.perturbation.perturbation_of`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from gaitfsr.errors import InputError
from gaitfsr.model.perturbation import (
    Perturbation,
    PerturbationKind,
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

    def perturbation(self) -> Perturbation:
        """The sinusoidal BOS motion of this condition (zero phase, as in Table 1; thesis
        §3.3.1), built by :func:`~gaitfsr.model.perturbation.perturbation_of`."""
        return perturbation_of(self.kind, self.frequency_hz, self.amplitude_m, self.amplitude_rad)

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
            f = require_frequency_hz(values["hz"][0], "frequency")
            a_m = require_amplitude_m(values["m"][0], "amplitude") if wants_m else 0.0
            a_deg = require_amplitude_deg(values["deg"][0], "amplitude") if wants_rad else 0.0
        except InputError as exc:
            raise InputError(f"perturbation {text!r}: {exc}") from None
        if f <= 0 or (wants_m and a_m <= 0) or (wants_rad and a_deg <= 0):
            raise InputError(
                f"perturbation {text!r}: frequency and amplitude must be > 0; write 'none' "
                "for unperturbed walking"
            )
        return cls(kind, f, a_m, math.radians(a_deg))


#: How a condition is written (:meth:`PerturbationCondition.parse`), for messages and docs.
CONDITION_TEXT = (
    "write 'none', or KIND FREQUENCY AMPLITUDE with units, e.g. 'vertical 1Hz 5cm', "
    "'rotation 3Hz 10deg', 'combined 1Hz 2cm 2deg'"
)
_VALUE_WITH_UNIT = re.compile(
    r"([-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?)\s*(hz|mm|cm|m|deg|°|rad)(?![a-z])"
)
_UNIT_AXIS = {"hz": "hz", "mm": "m", "cm": "m", "m": "m", "deg": "deg", "°": "deg", "rad": "deg"}
