"""The exported C controller compiled with the system C compiler and loaded with ctypes:
for the tests that check it against the reference, and for the lab emulator, which can run
it in place of the Python controller."""

from __future__ import annotations

import ctypes
import math
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from waveabsorb.export.c_code import CSources

WARNINGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
"""The flags every exported source must compile cleanly with."""


def find_compiler() -> str:
    """The C compiler: ``$CC``, else ``cc``.

    Raises
    ------
    ValueError
        When none is found (the message says how to name one).
    """
    name = os.environ.get("CC", "cc")
    path = shutil.which(name)
    if path is None:
        raise ValueError(f"no C compiler found (looked for {name!r} on PATH; set CC to name one)")
    return path


def compile_shared(sources: CSources, folder: str | Path, extra: tuple[str, ...] = ()) -> Path:
    """Compile the C target into a shared library in ``folder``; returns its path.

    Raises
    ------
    ValueError
        No compiler, or the compiler's error (its first line).
    """
    folder = Path(folder)
    for name, text in sources.files.items():
        (folder / name).write_text(text, encoding="utf-8")
    library = folder / f"lib{sources.name}.so"
    command = [find_compiler(), *WARNINGS, "-O2", "-shared", "-fPIC", *extra,
               str(folder / f"{sources.name}.c"), "-o", str(library)]  # fmt: skip
    result = subprocess.run(command, capture_output=True, text=True, check=False)
    if result.returncode != 0:
        first = (result.stderr.strip().splitlines() or ["(no message)"])[0]
        raise ValueError(f"the C compiler refused the exported controller: {first}")
    return library


class CompiledController:
    """A compiled exported controller: ``step``, ``reset``, like the reference.

    The library is compiled into a private temporary folder, removed with the object
    (or by :meth:`close`).
    """

    def __init__(self, sources: CSources, precision: str) -> None:
        self._folder = tempfile.mkdtemp(prefix="waveabsorb-c-")
        try:
            self._library = ctypes.CDLL(str(compile_shared(sources, self._folder)))
        except BaseException:
            shutil.rmtree(self._folder, ignore_errors=True)
            raise
        # q31's physical-units step is float32, its states int32.
        real = ctypes.c_double if precision == "float64" else ctypes.c_float
        cell = ctypes.c_int32 if precision == "q31" else real
        sections = int(_macro(sources.header, f"{sources.name.upper()}_SECTIONS"))
        self._state = state_struct(cell, sections, precision == "q31")()
        self._step = getattr(self._library, f"{sources.name}_step")
        self._step.restype = real
        self._step.argtypes = [ctypes.c_void_p, real]
        self._reset = getattr(self._library, f"{sources.name}_reset")
        self._reset.argtypes = [ctypes.c_void_p]
        self._reset.restype = None
        self._reset(ctypes.byref(self._state))

    def reset(self) -> None:
        """Back to rest."""
        self._reset(ctypes.byref(self._state))

    def step(self, value: float) -> float:
        """One sample through the compiled code."""
        return float(self._step(ctypes.byref(self._state), value))

    def close(self) -> None:
        """Remove the compiled library's folder."""
        shutil.rmtree(self._folder, ignore_errors=True)

    def __del__(self) -> None:
        self.close()


def state_struct(cell, sections: int, q31: bool) -> type[ctypes.Structure]:
    """The C target's ``{name}_state`` as a ctypes structure (the C ABI's layout): the
    states, q31's kept bits, the three fault counts. The whole struct must be allocated:
    the step writes every field."""
    fields = [("s", cell * 2 * sections)]
    if q31:
        fields.append(("r", ctypes.c_int32 * 3 * sections))
    fields += [(name, ctypes.c_uint32)
               for name in ("nonfinite_inputs", "clipped_inputs", "saturated_outputs")]  # fmt: skip
    return type("State", (ctypes.Structure,), {"_fields_": fields})


def _macro(header: str, name: str) -> str:
    for line in header.splitlines():
        if line.startswith(f"#define {name} "):
            return line.split()[2]
    raise ValueError(f"the header defines no {name}")


class CompiledLoopController:
    """A compiled controller as the emulator steps it: u = C(z)·e (``dt`` in s)."""

    def __init__(self, compiled: CompiledController, dt: float) -> None:
        self.compiled = compiled
        self.dt = dt

    def reset(self) -> None:
        """Back to rest."""
        self.compiled.reset()

    def step(self, e: float) -> float:
        """One sample of C(z)·e."""
        return self.compiled.step(e)


def compiled_loop_controller(controller, name: str = "controller") -> CompiledLoopController:
    """Export a discrete controller C(z) (a :class:`~waveabsorb.controllers.zpk.Zpk`) as
    float64 C, compile it and load it: for running the exported code in the loop.

    Raises
    ------
    ValueError
        No C compiler (or it refuses the code).
    """
    from waveabsorb.export.c_code import c_sources
    from waveabsorb.export.quantize import StoredController
    from waveabsorb.export.sections import ControllerSections, Provenance, to_sections

    sos = to_sections(controller, 1.0)  # +C: the emulator applies M = −u itself
    provenance = Provenance(
        beam="(in the loop)", law=controller.name or "controller", gain=1.0,
        dt_s=float(controller.dt), approximation="-", convention="-", cutoff_rad_s=math.nan,
        input_unit="rad", output_unit="N·m",
    )  # fmt: skip
    sections = ControllerSections(sos, float(controller.dt), None, provenance, 1.0)
    stored = StoredController("float64", sections, sos)
    compiled = CompiledController(c_sources(stored, name, []), "float64")
    return CompiledLoopController(compiled, float(controller.dt))
