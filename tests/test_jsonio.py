from __future__ import annotations

import json
import math
import os
import stat
from enum import Enum
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitfsr.errors import InputError
from gaitfsr.jsonio import atomic_open, atomic_write_text, require_writable, to_json, to_plain


class Colour(Enum):
    RED = "red"


def test_plain_values() -> None:
    data = {"a": np.arange(3), "b": np.float64(1.5), "c": (Colour.RED, math.nan), 4: math.inf}
    assert to_plain(data) == {"a": [0, 1, 2], "b": 1.5, "c": ["red", None], "4": None}
    assert json.loads(to_json(data))["c"] == ["red", None]


@given(st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=20))
def test_json_is_always_strict(values: list[float]) -> None:
    parsed = json.loads(to_json(values))
    assert [v is None for v in parsed] == [not math.isfinite(v) for v in values]


def test_atomic_write_replaces_whole_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "record.json"
    atomic_write_text(target, "old")
    atomic_write_text(target, "new")
    assert target.read_text() == "new"
    assert sorted(p.name for p in target.parent.iterdir()) == ["record.json"]


def test_atomic_write_failure_keeps_the_old_file(tmp_path: Path) -> None:
    target = tmp_path / "record.json"
    atomic_write_text(target, "old")

    with pytest.raises(TypeError):
        atomic_write_text(target, 123)  # type: ignore[arg-type]
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["record.json"]


@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_atomic_writes_follow_the_umask_as_open_does(tmp_path: Path, umask: int, mode: int) -> None:
    old = os.umask(umask)
    try:
        atomic_write_text(tmp_path / "new.json", "{}")
        atomic_write_text(tmp_path / "new.json", "{}")  # a replaced file too
        with atomic_open(tmp_path / "arrays.npz") as handle:
            handle.write(b"x")
        with open(tmp_path / "by-open.txt", "w") as handle:
            handle.write("x")
    finally:
        os.umask(old)
    for name in ("new.json", "arrays.npz", "by-open.txt"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == mode, name


def test_require_writable_refuses_paths_that_cannot_be_created(tmp_path: Path) -> None:
    afile = tmp_path / "AFILE"
    afile.write_text("", encoding="utf-8")
    with pytest.raises(InputError, match=r"--out .*AFILE/x\.json: .*AFILE is a file"):
        require_writable(afile / "x.json")
    with pytest.raises(InputError, match=r"AFILE is a file, so no folder"):
        require_writable(afile / "deeper" / "sub", folder=True)
    with pytest.raises(InputError, match="exists and is a file, not a folder"):
        require_writable(afile, folder=True)
    with pytest.raises(InputError, match="exists and is a folder, not a file"):
        require_writable(tmp_path, "--report")
    assert require_writable(tmp_path / "new" / "deeper" / "x.json") == (
        tmp_path / "new" / "deeper" / "x.json"
    )
    assert require_writable(tmp_path, folder=True) == tmp_path
    assert require_writable(afile) == afile  # an existing file is replaced
