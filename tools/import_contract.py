"""The package's import contract, checked over the source's syntax trees (no imports run).

Rules (``docs/conventions.md``, "Import contract"):

1. layers, each importing only itself and the layers below it::

       ground (units, errors, jsonio, types, choices, interrupts)
       -> model -> {fsr, mocap} -> measures -> report -> pipeline -> live -> cli
       -> the package facade (gaitfsr/__init__.py)

2. fsr and mocap are siblings: neither imports the other;
3. no import cycle between modules, function-level imports included;
4. a function-level import of the package's own code carries a comment (on its lines, the
   line above, or above the block of imports it belongs to) saying why it is lazy: CLI
   start-up time, a heavy optional dependency;
5. ``scipy.signal`` is imported in ``mocap/filtering.py`` alone (one signal path).

Imports under ``if TYPE_CHECKING:`` count too: they still tie the modules together.

Usage: ``python tools/import_contract.py [PACKAGE_DIR]`` (default ``src/gaitfsr``);
prints one line per violation and exits 1 when there is any.
"""

from __future__ import annotations

import ast
import io
import sys
import tokenize
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

#: Layer of each top-level module or subpackage, lowest first; a module may import its
#: own layer and the ones below. fsr and mocap share a rank (siblings).
LAYERS: Mapping[str, int] = {
    "units": 0,
    "errors": 0,
    "jsonio": 0,
    "types": 0,
    "choices": 0,
    "interrupts": 0,
    "model": 1,
    "fsr": 2,
    "mocap": 2,
    "measures": 3,
    "report": 4,
    "pipeline": 5,
    "live": 6,
    "cli": 7,
}
#: The package's own ``__init__``: the public facade, above every layer.
FACADE_RANK = 8
#: Same-rank rooms that must not import each other.
SIBLINGS: tuple[frozenset[str], ...] = (frozenset({"fsr", "mocap"}),)
#: External modules confined to one module of the package (relative to the package).
CONFINED: Mapping[str, str] = {"scipy.signal": "mocap.filtering"}


@dataclass(frozen=True, slots=True)
class Import:
    """One import statement's target as the checker sees it."""

    importer: str  # dotted module name of the importing file
    target: str  # dotted module name imported (resolved to a module where possible)
    line: int
    lazy: bool  # inside a function body
    commented: bool  # a comment on its lines or on the line above


@dataclass(frozen=True, slots=True, order=True)
class Violation:
    """One broken rule, where, and what to do about it."""

    module: str
    line: int
    rule: str
    message: str

    def __str__(self) -> str:
        return f"{self.module}:{self.line}: [{self.rule}] {self.message}"


def module_names(package_dir: Path) -> dict[str, Path]:
    """Dotted name -> file for every module of the package (``__init__`` is the package)."""
    root = package_dir.name
    out: dict[str, Path] = {}
    for path in sorted(package_dir.rglob("*.py")):
        parts = list(path.relative_to(package_dir).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join([root, *parts])] = path
    return out


def _comment_lines(source: str) -> tuple[set[int], set[int]]:
    """Lines with a comment that says something (not a bare ``noqa``/``type:`` pragma),
    and those of them where the comment is the whole line."""
    lines: set[int] = set()
    whole: set[int] = set()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            text = tok.string.lstrip("#").strip()
            if text and not text.startswith(("noqa", "type:")):
                lines.add(tok.start[0])
                if not tok.line[: tok.start[1]].strip():
                    whole.add(tok.start[0])
    return lines, whole


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    if not is_package:
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, node.module] if node.module else base)


def _walk(node: ast.AST, in_function: bool = False) -> Iterator[tuple[ast.AST, bool]]:
    for child in ast.iter_child_nodes(node):
        inside = in_function or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef)
        yield child, in_function
        yield from _walk(child, inside)


def imports_of(module: str, path: Path, known: Iterable[str]) -> list[Import]:
    """Every import in ``path`` (module ``module``), the package's own and external ones.

    ``from a.b import c`` targets ``a.b.c`` when that is a module of the package, else
    ``a.b``; ``import a.b`` targets ``a.b``.
    """
    source = path.read_text(encoding="utf-8")
    tree = ast.parse(source, filename=str(path))
    comments, whole_line = _comment_lines(source)
    names = set(known)
    is_package = path.name == "__init__.py"
    found: list[Import] = []
    # a comment above a block of consecutive imports covers the whole block
    commented_until: dict[int, bool] = {}
    for node, lazy in _walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(module, is_package, node)
            for alias in node.names:
                full = f"{base}.{alias.name}"
                targets.append(full if full in names or full == "scipy.signal" else base)
        else:
            continue
        end = getattr(node, "end_lineno", None) or node.lineno
        commented = (node.lineno - 1 in whole_line) or any(
            n in comments for n in range(node.lineno, end + 1)
        )
        commented = commented or commented_until.get(node.lineno - 1, False)
        commented_until[end] = commented
        for target in dict.fromkeys(targets):
            found.append(Import(module, target, node.lineno, lazy, commented))
    return found


def _room(module: str, root: str) -> str | None:
    parts = module.split(".")
    if parts[0] != root:
        return None
    return parts[1] if len(parts) > 1 else ""


def _rank(room: str) -> int | None:
    return FACADE_RANK if room == "" else LAYERS.get(room)


def _cycles(edges: Mapping[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan), or a self-import."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = 0
    sys.setrecursionlimit(max(10_000, sys.getrecursionlimit()))

    def visit(v: str) -> None:
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1 or v in edges.get(v, ()):
                out.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return sorted(out)


def check(package_dir: Path) -> list[Violation]:
    """Every violation of the contract in the package at ``package_dir``, sorted."""
    package_dir = Path(package_dir)
    root = package_dir.name
    modules = module_names(package_dir)
    violations: list[Violation] = []
    edges: dict[str, set[str]] = {m: set() for m in modules}
    first_line: dict[tuple[str, str], int] = {}
    for module, path in modules.items():
        room = _room(module, root)
        assert room is not None
        rank = _rank(room)
        if rank is None:
            violations.append(
                Violation(module, 1, "layer", f"'{room}' is in no layer; add it to LAYERS")
            )
        for imp in imports_of(module, path, modules):
            for confined, home in CONFINED.items():
                allowed = f"{root}.{home}"
                if (imp.target == confined or imp.target.startswith(confined + ".")) and (
                    module != allowed
                ):
                    violations.append(
                        Violation(
                            module,
                            imp.line,
                            "confined",
                            f"imports {confined}, which only {allowed} may import",
                        )
                    )
            target_room = _room(imp.target, root)
            if target_room is None:
                continue  # an external module
            if imp.target not in modules:
                continue  # a name the checker cannot place (e.g. a typo: Python will say)
            if imp.target != module:
                edges[module].add(imp.target)
                first_line.setdefault((module, imp.target), imp.line)
            if imp.lazy and not imp.commented:
                violations.append(
                    Violation(
                        module,
                        imp.line,
                        "lazy",
                        f"function-level import of {imp.target} without a comment saying "
                        "why it is lazy (import it at the top, or say why not)",
                    )
                )
            target_rank = _rank(target_room)
            if rank is None or target_rank is None or room == target_room:
                continue
            if target_rank > rank:
                violations.append(
                    Violation(
                        module,
                        imp.line,
                        "layer",
                        f"{room or 'facade'} imports {imp.target} from the higher layer "
                        f"{target_room or 'facade'}",
                    )
                )
            elif any({room, target_room} == pair for pair in SIBLINGS):
                violations.append(
                    Violation(
                        module,
                        imp.line,
                        "siblings",
                        f"{room} imports {imp.target}: {room} and {target_room} are siblings",
                    )
                )
    for component in _cycles(edges):
        members = set(component)
        links = sorted(
            (a, b, first_line[(a, b)]) for a in component for b in edges[a] if b in members
        )
        text = ", ".join(f"{a} -> {b} (line {n})" for a, b, n in links)
        violations.append(Violation(component[0], links[0][2], "cycle", f"import cycle: {text}"))
    return sorted(violations)


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    package_dir = Path(args[0]) if args else Path(__file__).parents[1] / "src" / "gaitfsr"
    violations = check(package_dir)
    for v in violations:
        print(v)
    if violations:
        print(f"import contract: {len(violations)} violations in {package_dir}", file=sys.stderr)
        return 1
    print(f"import contract: {package_dir} keeps it")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
