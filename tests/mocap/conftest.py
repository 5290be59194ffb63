"""Fixtures for the readers' tests: a C3D file with chosen header words and parameters."""

from __future__ import annotations

import struct
from collections.abc import Callable
from pathlib import Path

import pytest

from gaitfsr.mocap.io.c3d_format import _inspect

#: Fields :func:`edit_c3d` can set: header words (1-based frame range, frame rate) and the
#: parameters that say the same things.
C3D_FIELDS = (
    "first",
    "last",
    "header_rate",
    "frames",
    "point_rate",
    "trial_start",
    "trial_end",
)

EditC3D = Callable[..., Path]


def edited_c3d(data: bytes, *, no_trial: bool = False, **fields: float) -> bytes:
    """``data`` with the given :data:`C3D_FIELDS` overwritten in the file's own number
    format (Intel, DEC or MIPS); ``no_trial`` renames the TRIAL group so that it is not read."""
    layout, r, entries = _inspect(data, "edit")
    buf = bytearray(data)

    def u16(offset: int, value: float) -> None:
        struct.pack_into(r.end + "H", buf, offset, int(value) & 0xFFFF)

    def f32(offset: int, value: float) -> None:
        raw = struct.pack(r.end + "f", value * 4.0 if r.dec else value)
        buf[offset : offset + 4] = raw[2:4] + raw[0:2] if r.dec else raw  # DEC: swapped words

    def param(group: str, name: str) -> tuple[int, int]:
        ptype, _, offset = entries[group][name]
        return ptype, offset

    for key, value in fields.items():
        if key == "first":
            u16(6, value)
        elif key == "last":
            u16(8, value)
        elif key == "header_rate":
            f32(20, value)
        elif key in ("frames", "point_rate"):
            ptype, offset = param("POINT", "FRAMES" if key == "frames" else "RATE")
            (u16 if ptype == 2 else f32)(offset, value)
        elif key in ("trial_start", "trial_end"):
            name = "ACTUAL_START_FIELD" if key == "trial_start" else "ACTUAL_END_FIELD"
            u16(param("TRIAL", name)[1], value)  # the low word; the high word stays 0
        else:
            raise KeyError(key)
    if no_trial:
        section = (layout.data_start_block - 1) * 512
        at = bytes(buf[:section]).find(b"TRIAL")
        assert at > 0, "the file has no TRIAL group"
        buf[at : at + 5] = b"TRIAX"
    return bytes(buf)


@pytest.fixture
def edit_c3d(shared_data: Path, tmp_path: Path) -> EditC3D:
    """``edit_c3d(name, no_trial=False, **fields) -> path``: a shared recording with its
    frame range, rates or TRIAL fields overwritten, written under tmp_path."""

    def make(name: str, *, no_trial: bool = False, **fields: float) -> Path:
        data = (shared_data / name).read_bytes()
        tag = "_".join(f"{k}{v:g}" for k, v in fields.items()) + ("_notrial" if no_trial else "")
        out = tmp_path / f"{Path(name).stem}_{tag or 'same'}.c3d"
        out.write_bytes(edited_c3d(data, no_trial=no_trial, **fields))
        return out

    return make
