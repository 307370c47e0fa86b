"""Toolchains and drivers for the tests of the exported controller on its targets: the
system C compiler, Debian's armhf cross compiler run under qemu-arm, the bare-metal
arm-none-eabi compiler, a C++ compiler and cppcheck.

A tool that is missing skips its test with the command that installs it, except in CI
(``CI`` set), where ``.ci/run`` installs every one of them and a missing tool fails."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from waveabsorb.export.c_code import c_sources
from waveabsorb.export.compiled import WARNINGS

APT = "apt-get install crossbuild-essential-armhf qemu-user gcc-arm-none-eabi cppcheck"
ARMHF = ("-mcpu=cortex-a7", "-mfpu=neon-vfpv4", "-mfloat-abi=hard")
"""Cortex-A7 with NEON-VFPv4: the FPU that has fused multiply-add."""
CORTEX_M4F = ("-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard")
CORTEX_M0 = ("-mcpu=cortex-m0", "-mthumb", "-mfloat-abi=soft")

DRIVER = r"""
#include <stdio.h>
#include "{name}.h"
int main(void) {{
    {name}_state state;
    double x;
    {name}_init(&state);
    while (fread(&x, sizeof x, 1, stdin) == 1) {{
        double y = (double){name}_step(&state, x);
        fwrite(&y, sizeof y, 1, stdout);
    }}
    fprintf(stderr, "%lu %lu %lu\n", (unsigned long)state.nonfinite_inputs,
            (unsigned long)state.clipped_inputs, (unsigned long)state.saturated_outputs);
    return 0;
}}
"""
"""Doubles in on stdin, doubles out on stdout, the three fault counts on stderr."""

CODES_DRIVER = r"""
#include <stdio.h>
#include "{name}.h"
int main(void) {{
    {name}_state state;
    int32_t x;
    {name}_init(&state);
    while (fread(&x, sizeof x, 1, stdin) == 1) {{
        int32_t y = {name}_step_q31(&state, x);
        fwrite(&y, sizeof y, 1, stdout);
    }}
    return 0;
}}
"""
"""q31: int32 codes in, int32 codes out (the integer step alone)."""


def tool(name: str) -> str:
    """The path of ``name``; skip (fail in CI) without it."""
    path = shutil.which(name)
    if path is None:
        message = f"{name} is not installed ({APT})"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return path


def write_sources(folder: Path, stored, name: str, vector=()) -> None:
    """The C target's files in ``folder``."""
    for file, text in c_sources(stored, name, list(vector)).files.items():
        (folder / file).write_text(text, encoding="utf-8")


def build(folder: Path, stored, *, compiler: str = "cc", flags=(), driver: str = DRIVER,
          name: str = "ctrl", strip_pragmas: bool = False) -> Path:  # fmt: skip
    """Compile the exported ``stored`` controller with ``driver`` into a program."""
    folder.mkdir(parents=True, exist_ok=True)
    write_sources(folder, stored, name)
    if strip_pragmas:
        source = folder / f"{name}.c"
        text = source.read_text().replace('#pragma GCC optimize ("fp-contract=off")', "")
        source.write_text(text)
    (folder / "driver.c").write_text(driver.format(name=name))
    program = folder / "driver"
    command = [tool(compiler), *WARNINGS, "-O2", *flags, f"{name}.c", "driver.c", "-o",
               str(program)]  # fmt: skip
    result = subprocess.run(command, cwd=folder, capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    return program


def run(program: Path, inputs: np.ndarray, *, qemu: bool = False, dtype=float):
    """Feed ``inputs`` through a driver; returns (outputs, the stderr line)."""
    command = [tool("qemu-arm"), str(program)] if qemu else [str(program)]
    result = subprocess.run(
        command, input=np.ascontiguousarray(inputs, dtype=dtype).tobytes(),
        capture_output=True, check=True, timeout=600,
    )  # fmt: skip
    return np.frombuffer(result.stdout, dtype=dtype), result.stderr.decode().strip()


def hostile_record(input_range: float, samples: int = 100_000, seed: int = 7) -> np.ndarray:
    """Random, steps, a saturating sinusoid, then hostile values: random bit patterns,
    NaN, ±Inf, ±1e30, denormals, −0 — ``samples`` doubles."""
    rng = np.random.default_rng(seed)
    quarter = samples // 4
    k = np.arange(quarter)
    specials = np.array([np.nan, np.inf, -np.inf, 1e30, -1e30, 5e-324, -5e-324, 1e-310,
                         1.4e-45, -0.0, 0.0, 3.5e38, -3.5e38, 1e300])  # fmt: skip
    bits = rng.integers(0, 2**63, quarter, dtype=np.int64).view(np.float64)
    hostile = np.where(rng.random(quarter) < 0.5, bits, rng.choice(specials, quarter))
    hostile[rng.random(quarter) < 0.3] = 0.0
    return np.concatenate([
        rng.standard_normal(quarter) * input_range / 3,
        np.repeat(rng.uniform(-1.2, 1.2, quarter // 500 + 1) * input_range, 500)[:quarter],
        1.5 * input_range * np.sin(2 * np.pi * 1.0 * k * 0.01),
        hostile,
        np.zeros(samples - 4 * quarter),
    ])  # fmt: skip


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal bit for bit (NaN payloads included)."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.shape == b.shape and a.tobytes() == b.tobytes()
