"""CasADi functions compiled to C once per machine, cached on disk, the interpreter as fallback.

:func:`compile_functions` generates the C source of a set of functions (CasADi's code
generator), names the shared library after the SHA-256 of that source and of the compiler
command, and compiles it only when the cache does not hold it yet:

    <cache>/<name>-<hash 16 hex>.so,   <cache> = $XDG_CACHE_HOME/uvms-opt or ~/.cache/uvms-opt

(created on first use; the compiler is ``$CC`` or ``cc``, at ``-O1``: the generated code is long
straight-line arithmetic, which ``-O2`` takes about 4× longer to compile for a 10 % faster
evaluation). The library is written under a temporary name and renamed into place, so
concurrent processes that compile the same code never load a partial file. When the compiler is
missing or fails, or the library does not load, the functions are returned uncompiled (CasADi's
virtual machine, same results, about 10× slower), ``compiled`` is False and ``message`` says
why; a :class:`RuntimeWarning` says so too.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import shlex
import subprocess
import tempfile
import warnings
from collections.abc import Sequence
from pathlib import Path

import casadi as ca

OPTIMISATION_FLAGS = ("-O1",)
COMPILE_TIMEOUT_S = 300.0


@dataclasses.dataclass(frozen=True)
class CompiledFunctions:
    """Result of :func:`compile_functions`.

    Attributes:
        functions: By name: the loaded compiled function, or the original one (fallback).
        compiled: Whether ``functions`` run compiled C.
        message: Where the library is, or why compilation was not possible.
    """

    functions: dict[str, ca.Function]
    compiled: bool
    message: str


def cache_dir() -> Path:
    """The user cache directory of uvms-opt (module docstring); not created here."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "uvms-opt"


def _compiler() -> list[str]:
    return shlex.split(os.environ.get("CC", "cc"))


def compile_functions(functions: Sequence[ca.Function], name: str) -> CompiledFunctions:
    """Compile ``functions`` into one cached shared library (module docstring).

    Args:
        functions: CasADi functions with distinct names.
        name: Stem of the library's file name.
    """
    originals = {f.name(): f for f in functions}
    try:
        gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        for f in functions:
            gen.add(f)
        source = gen.dump()
    except RuntimeError as exc:
        return _fallback(originals, f"code generation failed: {exc}")
    command = [*_compiler(), *OPTIMISATION_FLAGS, "-fPIC", "-shared"]
    digest = hashlib.sha256((source + "\0" + " ".join(command)).encode()).hexdigest()[:16]
    folder = cache_dir()
    library = folder / f"{name}-{digest}.so"
    if not library.exists():
        error = _build(source, command, folder, library)
        if error:
            return _fallback(originals, error)
    try:
        loaded = {n: ca.external(n, str(library)) for n in originals}
    except RuntimeError as exc:
        return _fallback(originals, f"cannot load {library}: {exc}")
    return CompiledFunctions(loaded, True, f"compiled: {library}")


def _build(source: str, command: list[str], folder: Path, library: Path) -> str:
    """Compile ``source`` into ``library`` atomically; the error in words, or ''."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=folder) as tmp:
            c_file = Path(tmp) / "source.c"
            c_file.write_text(source)
            out = Path(tmp) / library.name
            run = subprocess.run(
                [*command, str(c_file), "-o", str(out), "-lm"],
                capture_output=True,
                text=True,
                timeout=COMPILE_TIMEOUT_S,
                check=False,
            )
            if run.returncode != 0:
                return f"{' '.join(command)} failed ({run.returncode}): {run.stderr.strip()[-300:]}"
            os.replace(out, library)
    except (OSError, subprocess.SubprocessError) as exc:
        return f"cannot compile with {' '.join(command)}: {exc}"
    return ""


def _fallback(functions: dict[str, ca.Function], reason: str) -> CompiledFunctions:
    message = f"not compiled ({reason}); using CasADi's interpreter (about 10x slower)"
    warnings.warn(message, RuntimeWarning, stacklevel=3)
    return CompiledFunctions(dict(functions), False, message)
