"""The import contract (``tools/import_contract.py``): it catches each kind of violation
in a small fake package, passes a clean one, and holds on the real package."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

TOOL = Path(__file__).parents[1] / "tools" / "import_contract.py"
PACKAGE = Path(__file__).parents[1] / "src" / "gaitfsr"


def _tool() -> ModuleType:
    spec = importlib.util.spec_from_file_location("import_contract", TOOL)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


contract = _tool()


def _package(root: Path, files: dict[str, str]) -> Path:
    """A package ``fake`` under ``root`` with the given modules (path -> source)."""
    pkg = root / "fake"
    for name in ("", "model", "fsr", "mocap", "measures", "report", "pipeline", "cli"):
        folder = pkg / name
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "__init__.py").touch()
    for rel, text in files.items():
        (pkg / rel).write_text(text, encoding="utf-8")
    return pkg


CLEAN = {
    "units.py": "G = 9.81\n",
    "model/body.py": "from fake.units import G\n",
    "fsr/region.py": "from fake.model.body import G\n",
    "mocap/filtering.py": "from scipy.signal import butter\n",
    "mocap/steps.py": "from fake.model import body\nfrom fake.mocap.filtering import butter\n",
    "measures/exfsr.py": "from fake.fsr.region import G\nfrom fake.mocap import steps\n",
    "report/figures.py": "from fake.measures.exfsr import G\n",
    "pipeline/assess.py": "from fake.report.figures import G\n",
    "cli/main.py": (
        "def run():\n"
        "    # lazy: keeps --help fast\n"
        "    from fake.pipeline.assess import G\n"
        "    from fake.pipeline import assess\n"
        "    return G, assess\n"
    ),
}


def _rules(violations: list[object]) -> list[tuple[str, str]]:
    return [(v.rule, v.module) for v in violations]  # type: ignore[attr-defined]


def test_a_package_that_keeps_the_contract_passes(tmp_path: Path) -> None:
    assert contract.check(_package(tmp_path, CLEAN)) == []


def test_a_back_arrow_is_caught(tmp_path: Path) -> None:
    back = "from fake.units import G\nfrom fake.report import figures\n"
    files = {**CLEAN, "model/body.py": back}
    found = contract.check(_package(tmp_path, files))
    assert ("layer", "fake.model.body") in _rules(found)
    (v,) = [v for v in found if v.rule == "layer"]
    assert v.line == 2 and "fake.report.figures" in v.message


def test_siblings_fsr_and_mocap_do_not_import_each_other(tmp_path: Path) -> None:
    files = {**CLEAN, "fsr/region.py": "from fake.model.body import G\nimport fake.mocap.steps\n"}
    assert _rules(contract.check(_package(tmp_path, files))) == [("siblings", "fake.fsr.region")]


def test_a_cycle_hidden_behind_a_function_level_import_is_caught(tmp_path: Path) -> None:
    files = {
        **CLEAN,
        "fsr/tables.py": "from fake.fsr.source import S\nT = 1\n",
        "fsr/source.py": (
            "S = 2\n\ndef load():\n    # lazy: a comment does not excuse a cycle\n"
            "    from fake.fsr.tables import T\n    return T\n"
        ),
    }
    found = contract.check(_package(tmp_path, files))
    assert _rules(found) == [("cycle", "fake.fsr.source")]
    assert "fake.fsr.source -> fake.fsr.tables" in found[0].message
    assert "fake.fsr.tables -> fake.fsr.source" in found[0].message


def test_a_relative_import_cycle_is_caught(tmp_path: Path) -> None:
    files = {
        **CLEAN,
        "mocap/a.py": "from . import b\n",
        "mocap/b.py": "from .a import x\n",
    }
    found = contract.check(_package(tmp_path, files))
    assert _rules(found) == [("cycle", "fake.mocap.a")]


def test_a_function_level_import_without_a_reason_is_caught(tmp_path: Path) -> None:
    files = {
        **CLEAN,
        "cli/other.py": "def run():\n    from fake.pipeline.assess import G\n    return G\n",
    }
    found = contract.check(_package(tmp_path, files))
    assert _rules(found) == [("lazy", "fake.cli.other")]
    assert found[0].line == 2
    # a comment ending the statement above is not a reason for this import
    files["cli/other.py"] = (
        "def run():\n    x = 1  # a number\n    from fake.pipeline.assess import G\n"
        "    return G + x\n"
    )
    assert _rules(contract.check(_package(tmp_path, files))) == [("lazy", "fake.cli.other")]
    files["cli/other.py"] = (
        "def run():\n    from fake.pipeline.assess import G  # lazy: --help stays fast\n"
        "    return G\n"
    )
    assert contract.check(_package(tmp_path, files)) == []


def test_scipy_signal_is_confined_to_the_filtering_module(tmp_path: Path) -> None:
    files = {**CLEAN, "mocap/events.py": "from scipy import signal\n"}
    assert _rules(contract.check(_package(tmp_path, files))) == [("confined", "fake.mocap.events")]
    files = {**CLEAN, "mocap/events.py": "import scipy.signal as sg\n"}
    assert _rules(contract.check(_package(tmp_path, files))) == [("confined", "fake.mocap.events")]


def test_a_room_without_a_layer_is_refused(tmp_path: Path) -> None:
    files = {**CLEAN, "extras.py": "X = 1\n"}
    assert _rules(contract.check(_package(tmp_path, files))) == [("layer", "fake.extras")]


def test_the_command_exits_1_and_names_each_violation(tmp_path: Path) -> None:
    files = {**CLEAN, "model/body.py": "from fake.pipeline import assess\n"}
    pkg = _package(tmp_path, files)
    done = subprocess.run(
        [sys.executable, str(TOOL), str(pkg)], capture_output=True, text=True, check=False
    )
    assert done.returncode == 1
    lines = done.stdout.splitlines()
    # the back-arrow closes a cycle too (pipeline imports down to model): both are named
    assert [line.split(" ")[:2] for line in lines] == [
        ["fake.fsr.region:1:", "[cycle]"],
        ["fake.model.body:1:", "[layer]"],
    ]
    assert "2 violations" in done.stderr


def test_the_package_keeps_its_import_contract() -> None:
    violations = contract.check(PACKAGE)
    assert violations == [], "\n".join(str(v) for v in violations)
