"""A boundary point's NLP functions compiled to C once, cached on disk, reused by nlpsol.

CasADi evaluates the NLP's functions (objective, constraints, their Jacobian and the
Hessian of the Lagrangian) in its SX virtual machine unless they are compiled.
:func:`compiled_nlpsol` builds the solver as usual, writes C for every function it
uses (``Function.generate_dependencies``), compiles that with the system's C compiler
into ``cache_dir()/nlp/<hash>.so`` and returns a solver of the same plugin and options
that loads its functions from the library. The hash is that of the NLP's expressions,
the plugin, its options, the flags and CasADi's version: one library per problem (body,
perturbation, formulation, mesh and solver options), reused by every later solver of the
same problem, in this process or another, without building or deriving anything again.

Nothing is downloaded. Without a compiler, or when compiling fails, it warns once with
the reason and returns the solver it built (the same NLP in the virtual machine: the
same numbers, slower).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path
from typing import Any

import casadi as ca

from gaitfsr.model.dynamics import cache_dir

#: Flags of the compiled NLP functions (``SolverOptions.jit_flags`` passes its own): gcc
#: -O1 compiled an unexpanded boundary-point NLP (7.5 MB of C) in 31 s of CPU, -O0 in 10 s
#: (docs/fsr.md, "FATROP and the speed levers").
DEFAULT_FLAGS = ("-O1",)

_warned: set[str] = set()


def compiler() -> str | None:
    """The system's C compiler (``$CC``, else ``cc``, else ``gcc``), or None."""
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name and (path := shutil.which(name)):
            return path
    return None


def _warn_once(reason: str) -> None:
    if reason not in _warned:
        _warned.add(reason)
        warnings.warn(
            f"{reason}: the NLP's functions run in CasADi's interpreter (same results, slower)",
            RuntimeWarning,
            stacklevel=4,
        )


def _key(plugin: str, nlp: dict[str, Any], options: dict[str, Any], flags: tuple[str, ...]) -> str:
    """What the compiled functions depend on: the NLP's expressions (serialized), the
    plugin and its interface options (they decide which functions the solver builds;
    the algorithm's own options, ``options[plugin]``, do not), the flags and CasADi's
    version. So the cold and warm solvers of one problem share one library."""
    fn = ca.Function("nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
    kept = {k: v for k, v in options.items() if k not in (plugin, "cache", "print_time")}
    text = "\n".join(
        [plugin, repr(sorted(kept.items())), " ".join(flags), str(getattr(ca, "__version__", ""))]
    )
    return hashlib.sha256(fn.serialize().encode() + text.encode()).hexdigest()[:24]


def _generate(solver: ca.Function) -> str:
    """The C source of every function ``solver`` uses."""
    here = Path.cwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)  # generate_dependencies writes into the working directory
        try:
            solver.generate_dependencies("nlp.c", {"with_header": False})
            return (Path(tmp) / "nlp.c").read_text()
        finally:
            os.chdir(here)


def _compile(source: str, lib: Path, flags: tuple[str, ...], cc: str) -> str | None:
    """Compile ``source`` into ``lib`` (atomically); the compiler's complaint on failure."""
    with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
        c_file, out = Path(tmp) / "nlp.c", Path(tmp) / "nlp.so"
        c_file.write_text(source)
        result = subprocess.run(
            [cc, *flags, "-fPIC", "-shared", str(c_file), "-o", str(out), "-lm"],
            capture_output=True,
            text=True,
            check=False,
        )
        if result.returncode != 0:
            return result.stderr.strip()[:200] or f"exit {result.returncode}"
        os.replace(out, lib)  # another process sees the whole library or none
    return None


def compiled_nlpsol(
    name: str,
    plugin: str,
    nlp: dict[str, Any],
    options: dict[str, Any],
    flags: tuple[str, ...] = DEFAULT_FLAGS,
) -> ca.Function:
    """``ca.nlpsol(name, plugin, nlp, options)`` with its functions compiled (module
    docstring); the interpreted solver where no compiler is available or compiling
    fails (with a warning saying why)."""
    cc = compiler()
    if cc is None:
        _warn_once("no C compiler (cc/gcc) found")
        return ca.nlpsol(name, plugin, nlp, options)
    directory = cache_dir() / "nlp"
    lib = directory / f"{_key(plugin, nlp, options, flags)}.so"
    if not lib.exists():
        solver = ca.nlpsol(name, plugin, nlp, options)
        directory.mkdir(parents=True, exist_ok=True)
        failure = _compile(_generate(solver), lib, flags, cc)
        if failure is not None:
            _warn_once(f"compiling the NLP failed ({failure})")
            return solver
    compiled_opts = {k: v for k, v in options.items() if k not in ("expand", "cache")}
    return ca.nlpsol(name, plugin, str(lib), compiled_opts)
