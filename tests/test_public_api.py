"""Every name the package exports resolves, and importing it stays light."""

from __future__ import annotations

import subprocess
import sys

import gaitfsr


def test_every_exported_name_resolves() -> None:
    for name in gaitfsr.__all__:
        assert getattr(gaitfsr, name) is not None, name


def test_import_does_not_load_casadi() -> None:
    code = "import sys, gaitfsr; print('casadi' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_lazy_table_matches_all() -> None:
    eager = {"G", "ComputationError", "GaitfsrError", "InputError", "Normalization"}
    eager |= {"Interrupted", "SolverError", "__version__"}
    assert set(gaitfsr.__all__) == eager | set(gaitfsr._LAZY)
