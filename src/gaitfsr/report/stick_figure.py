"""Stick figures of a simulated swing, drawn from points computed by the model.

Input is the time-first point dictionary of :func:`gaitfsr.model.simulate.evaluate_points`
(lab frame); nothing is computed here beyond choosing which frames to draw. The figure
is a :class:`matplotlib.figure.Figure` made without pyplot's global state (Agg canvas).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import numpy.typing as npt
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from gaitfsr.errors import InputError
from gaitfsr.model.indices import Joint
from gaitfsr.types import FloatArray

_REQUIRED = ("joint_centres_lab", "heel_toe_lab", "shoulder_lab", "com_lab")
#: Colours: stance (right) leg, swing (left) leg, trunk, COM.
STANCE_COLOUR, SWING_COLOUR, TRUNK_COLOUR, COM_COLOUR = "#d62728", "#1f77b4", "#444444", "k"


def _chains(points: Mapping[str, FloatArray], k: int) -> dict[str, FloatArray]:
    """The polylines of frame ``k``, each (m, 2) in the lab."""
    joints = points["joint_centres_lab"][k]  # (2, 6)
    heel_toe = points["heel_toe_lab"][k]  # (2, 4)
    shoulder = points["shoulder_lab"][k]  # (2,)
    stance = np.column_stack(
        [
            heel_toe[:, 1],
            heel_toe[:, 0],
            joints[:, Joint.RIGHT_ANKLE],
            heel_toe[:, 1],
            joints[:, Joint.RIGHT_ANKLE],
            joints[:, Joint.RIGHT_KNEE],
            joints[:, Joint.RIGHT_HIP],
        ]
    ).T
    swing = np.column_stack(
        [
            joints[:, Joint.LEFT_HIP],
            joints[:, Joint.LEFT_KNEE],
            joints[:, Joint.LEFT_ANKLE],
            heel_toe[:, 3],
            heel_toe[:, 2],
            joints[:, Joint.LEFT_ANKLE],
        ]
    ).T
    trunk = np.column_stack([joints[:, Joint.RIGHT_HIP], shoulder]).T
    return {"stance": stance, "swing": swing, "trunk": trunk}


def stick_figure(
    t_s: npt.ArrayLike,
    points: Mapping[str, FloatArray],
    n_frames: int = 8,
    surface_lab: FloatArray | None = None,
    title: str = "",
) -> Figure:
    """Overlay ``n_frames`` evenly spaced poses (faint to solid) and the COM path.

    ``points`` holds lab-frame arrays (time first) with at least
    ``joint_centres_lab`` (n, 2, 6), ``heel_toe_lab`` (n, 2, 4), ``shoulder_lab`` (n, 2)
    and ``com_lab`` (n, 2). ``surface_lab`` (n, 2, 2), optional: two points of the BOS
    surface per frame, drawn under each pose.
    """
    t = np.asarray(t_s, dtype=float)
    missing = [k for k in _REQUIRED if k not in points]
    if missing:
        raise InputError(f"stick_figure: points lack {', '.join(missing)}")
    n = t.size
    if n < 1 or any(points[k].shape[0] != n for k in _REQUIRED):
        raise InputError("stick_figure: every point array needs one entry per time sample")
    fig = Figure(figsize=(8.0, 5.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    frames = np.unique(np.linspace(0, n - 1, max(1, n_frames)).round().astype(int))
    for rank, k in enumerate(frames):
        alpha = 0.25 + 0.75 * (rank + 1) / len(frames)
        chains = _chains(points, int(k))
        ax.plot(*chains["stance"].T, color=STANCE_COLOUR, lw=2, alpha=alpha)
        ax.plot(*chains["swing"].T, color=SWING_COLOUR, lw=2, alpha=alpha)
        ax.plot(*chains["trunk"].T, color=TRUNK_COLOUR, lw=4, alpha=alpha)
        if surface_lab is not None:
            ax.plot(*surface_lab[k], color="#8c564b", lw=1, alpha=alpha)
    com = points["com_lab"]
    ax.plot(com[:, 0], com[:, 1], color=COM_COLOUR, lw=1, ls="--", label="whole-body COM")
    ax.plot(com[frames, 0], com[frames, 1], "o", color=COM_COLOUR, ms=3)
    ax.plot([], [], color=STANCE_COLOUR, label="stance (right) leg")
    ax.plot([], [], color=SWING_COLOUR, label="swing (left) leg")
    ax.set_aspect("equal")
    ax.set_xlabel("lab x (m), walking direction")
    ax.set_ylabel("lab y (m)")
    ax.set_title(title or f"{len(frames)} poses, t = {t[0]:.2f} ... {t[-1]:.2f} s")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(True, lw=0.3)
    return fig


def save_png(fig: Figure, path: Path | str, dpi: int = 120) -> Path:
    """Write the figure as PNG (creating the directory) and return the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi, format="png")
    return out
