"""A sweep cache written before the fsr/ restructuring serves the code after it.

``data/sweep_keys.json`` holds keys computed by ``make_sweep_keys.py`` against commit
1bd5de5 (the layout before the restructuring); the same script's keys from this code must
be byte-identical.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType

HERE = Path(__file__).resolve().parent


def _generator() -> ModuleType:
    spec = importlib.util.spec_from_file_location("make_sweep_keys", HERE / "make_sweep_keys.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_sweep_keys_match_the_stored_keys() -> None:
    stored = json.loads((HERE / "data" / "sweep_keys.json").read_text(encoding="utf-8"))
    now = _generator().sweep_keys()
    assert set(now["sweeps"]) == set(stored["sweeps"])
    for label, rows in stored["sweeps"].items():
        assert now["sweeps"][label] == rows, label
    assert now["refinements"] == stored["refinements"]
    assert now["problem_keys"] == stored["problem_keys"]
    assert len(stored["sweeps"]["default"]) == 320  # 16 condition variants x 2 limits x 10
