"""The exported controller on a Cortex-M4F: code size and instructions per step, beside the
same cascade in CMSIS-DSP (``arm_biquad_cascade_df2T_f32``, whose layout the export
claims).

Instructions are counted, not timed: the Cortex-M4 machine code (``arm-linux-gnueabihf-gcc
-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16``, its profile attribute stripped so that it links
into a Linux harness) is executed by ``qemu-arm`` one instruction per translation block,
and every executed instruction whose address lies in the controller's (or CMSIS's) code is
counted. Thumb-2 and FPv4 instructions are the M4's own; qemu does not model the M4's
cycles, so cycles per step are not claimed. Code size is from ``arm-none-eabi-gcc -O2
-ffunction-sections`` (Cortex-M4F, and Cortex-M0 for q31's integer step).

CMSIS-DSP's source is PyPI's ``cmsisdsp`` source distribution, downloaded once and checked
against its published SHA-256 (nothing of it is committed), compiled with the same flags
and ``ARM_MATH_LOOPUNROLL``. A control loop needs each output before the next input, so the
comparable call is one sample per call; CMSIS's 16-sample block is printed too.

Run: ``python benchmarks/bench_export.py`` (needs the toolchains ``.ci/run`` installs).
"""

from __future__ import annotations

import hashlib
import re
import shutil
import subprocess
import tarfile
import tempfile
import urllib.request
from pathlib import Path

import numpy as np

import waveabsorb as wa
from waveabsorb.controllers.designed import load_controller
from waveabsorb.export.targets import export_controller
from waveabsorb.loop.setup import LoopSettings

CROSS = "arm-linux-gnueabihf-"
M4 = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]
M0 = ["-mcpu=cortex-m0", "-mthumb", "-mfloat-abi=soft"]
CMSIS_URL = (
    "https://files.pythonhosted.org/packages/2c/ec/"
    "0decbb48985d2eb98739a9bbf4ba090278cc492a7c1a5d5b907e8baf67b5/cmsisdsp-1.10.3.tar.gz"
)
CMSIS_SHA256 = "307d32298faa7c58db912851027fce35f886fec7eb1a27c4b309ce1a97f47519"
CACHE = Path.home() / ".cache" / "waveabsorb-bench"
STEPS = 2000

HARNESS = r"""
#include <stdlib.h>
#include "ctrl.h"
#ifdef WITH_CMSIS
#include "dsp/filtering_functions.h"
#endif
int main(int argc, char **argv) {
    int n = atoi(argv[1]), which = atoi(argv[2]), k;
    volatile float sink = 0.0f;
    ctrl_state state;
    ctrl_init(&state);
#ifdef WITH_CMSIS
    float cs[2 * CTRL_SECTIONS], in[16], out[16];
    arm_biquad_cascade_df2T_instance_f32 cmsis;
    arm_biquad_cascade_df2T_init_f32(&cmsis, CTRL_SECTIONS, ctrl_cmsis_coefficients, cs);
#endif
    for (k = 0; k < n; ++k) {
        float x = (float)((k * 37) % 19) * 0.3f - 2.7f;
        if (which == 0) {
            sink = (float)ctrl_step(&state, x);
#ifdef Q31
        } else if (which == 1) {
            sink = (float)ctrl_step_q31(&state, (int32_t)(x * 2.147e8f));
#endif
#ifdef WITH_CMSIS
        } else if (which == 2) {
            in[0] = x;
            arm_biquad_cascade_df2T_f32(&cmsis, in, out, 1);
            sink = out[0];
        } else if (which == 3 && k % 16 == 0) {
            int j;
            for (j = 0; j < 16; ++j) in[j] = x + (float)j;
            arm_biquad_cascade_df2T_f32(&cmsis, in, out, 16);
            sink = out[15];
#endif
        }
    }
    (void)sink;
    return 0;
}
"""


def _run(command, cwd, **kwargs) -> str:
    result = subprocess.run(command, cwd=cwd, capture_output=True, text=True, **kwargs)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, command))}: {result.stderr.strip()[:400]}")
    return result.stdout


def _cmsis_source() -> Path | None:
    """CMSIS-DSP's source tree from PyPI's sdist (cached, hash-checked), or None."""
    folder = CACHE / "cmsisdsp-1.10.3"
    if folder.exists():
        return folder
    CACHE.mkdir(parents=True, exist_ok=True)
    archive = CACHE / "cmsisdsp-1.10.3.tar.gz"
    try:
        if not archive.exists():
            urllib.request.urlretrieve(CMSIS_URL, archive)
        if hashlib.sha256(archive.read_bytes()).hexdigest() != CMSIS_SHA256:
            archive.unlink()
            print("CMSIS-DSP: the download's SHA-256 differs from PyPI's; not measured")
            return None
        with tarfile.open(archive) as tar:
            tar.extractall(CACHE, filter="data")
    except OSError as exc:
        print(f"CMSIS-DSP: not measured ({exc})")
        return None
    return folder


def _symbols(objects: list[Path], program: Path) -> list[tuple[int, int]]:
    """Address ranges of every function defined in ``objects``, in the linked program."""
    names = set()
    for obj in objects:
        for line in _run([f"{CROSS}nm", "--defined-only", str(obj)], obj.parent).splitlines():
            parts = line.split()
            if len(parts) == 3 and parts[1] in "tT":
                names.add(parts[2])
    ranges = []
    for line in _run(
        [f"{CROSS}nm", "-S", "--defined-only", str(program)], program.parent
    ).splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "tT" and parts[3] in names:
            start = int(parts[0], 16) & ~1
            ranges.append((start, start + int(parts[1], 16)))
    return ranges


def _count(program: Path, which: int, ranges, steps: int) -> float:
    """Executed instructions inside ``ranges`` per step (qemu, one instruction per block)."""
    log = program.parent / f"trace{which}.log"
    _run(["qemu-arm", "-singlestep", "-d", "nochain,exec", "-D", str(log), str(program),
          str(steps), str(which)], program.parent)  # fmt: skip
    pcs = np.array([int(m, 16) for m in re.findall(r"\[[0-9a-f]+/([0-9a-f]+)/", log.read_text())])
    log.unlink()
    inside = np.zeros(pcs.size, dtype=bool)
    for start, end in ranges:
        inside |= (pcs >= start) & (pcs < end)
    return float(np.sum(inside)) / steps


def _build(folder: Path, exported, cmsis: Path | None, q31: bool) -> tuple[Path, list, list]:
    for name, text in exported.files.items():
        (folder / name).write_text(text)
    (folder / "harness.c").write_text(HARNESS)
    ctrl = folder / "ctrl.o"
    _run([f"{CROSS}gcc", "-std=c99", "-O2", *M4, "-c", "ctrl.c", "-o", str(ctrl)], folder)
    objects, cmsis_objects = [ctrl], []
    defines = ["-DQ31"] if q31 else []
    includes = []
    if cmsis is not None and not q31:
        defines += ["-DWITH_CMSIS", "-D__GNUC_PYTHON__"]
        includes = [f"-I{cmsis / 'Include'}", f"-I{cmsis / 'PrivateInclude'}"]
        for source in ("arm_biquad_cascade_df2T_f32.c", "arm_biquad_cascade_df2T_init_f32.c"):
            obj = folder / source.replace(".c", ".o")
            path = cmsis / "Source" / "FilteringFunctions" / source
            _run([f"{CROSS}gcc", "-std=c99", "-O2", *M4, "-D__GNUC_PYTHON__",
                  "-DARM_MATH_LOOPUNROLL", *includes, "-c", str(path), "-o", str(obj)],
                 folder)  # fmt: skip
            cmsis_objects.append(obj)
    for obj in objects + cmsis_objects:  # M-profile code in an A-profile (Linux) program
        _run([f"{CROSS}objcopy", "--remove-section", ".ARM.attributes", str(obj)], folder)
    _run([f"{CROSS}gcc", "-O2", "-mthumb", *defines, *includes, "-c", "harness.c"], folder)
    program = folder / "harness"
    _run([f"{CROSS}gcc", "-static", "harness.o", *map(str, objects + cmsis_objects), "-o",
          str(program)], folder)  # fmt: skip
    return program, objects, cmsis_objects


def _text_sizes(folder: Path, flags: list[str], functions: list[str]) -> dict[str, int]:
    obj = folder / "bare.o"
    _run(["arm-none-eabi-gcc", "-std=c99", "-O2", *flags, "-ffunction-sections", "-c",
          "ctrl.c", "-o", str(obj)], folder)  # fmt: skip
    sizes = {}
    for line in _run(["arm-none-eabi-objdump", "-h", str(obj)], folder).splitlines():
        parts = line.split()
        if len(parts) > 2 and parts[1].startswith(".text"):
            sizes[parts[1]] = int(parts[2], 16)
    total = sum(v for k, v in sizes.items())
    return {"total": total} | {f: sizes.get(f".text.{f}", 0) for f in functions}


def main() -> None:
    for tool in (f"{CROSS}gcc", "qemu-arm", "arm-none-eabi-gcc"):
        if shutil.which(tool) is None:
            raise SystemExit(f"{tool} is missing (apt-get install crossbuild-essential-armhf "
                             "qemu-user gcc-arm-none-eabi)")  # fmt: skip
    cmsis = _cmsis_source()
    design = load_controller("docs/controllers/fss_order10_max_damping.json")
    designs = {
        "sqrt-filter (default)": LoopSettings(),
        "designed (shipped, order 10)": LoopSettings(
            law="designed", zeros_rad_s=design.zeros_rad_s, poles_rad_s=design.poles_rad_s,
            rational_gain=design.gain,
        ),
    }  # fmt: skip
    print("Cortex-M4F, per step (executed instructions under qemu-arm; .text bytes from "
          "arm-none-eabi-gcc -O2):")  # fmt: skip
    for label, settings in designs.items():
        for precision in ("float32", "q31"):
            # No output limit: the cascade alone, as CMSIS-DSP computes it (a saturated sample
            # adds the anti-windup's 2 multiply-adds per section).
            exported = export_controller(
                wa.fss(), settings, precision=precision, transducers=True, name="ctrl"
            )
            sections = exported.stored.sections.n_sections
            with tempfile.TemporaryDirectory() as tmp:
                folder = Path(tmp)
                q31 = precision == "q31"
                program, objects, cmsis_objects = _build(folder, exported, cmsis, q31)
                ranges = _symbols(objects, program)
                ours = _count(program, 0, ranges, STEPS)
                row = f"  {label}, {sections} sections, {precision}: step {ours:.0f} instructions"
                if q31:
                    row += f", integer step_q31 {_count(program, 1, ranges, STEPS):.0f}"
                sizes = _text_sizes(folder, M4, ["ctrl_step", "ctrl_step_q31"])
                row += f"; .text {sizes['total']} B (step {sizes['ctrl_step']} B"
                row += f", step_q31 {sizes['ctrl_step_q31']} B)" if q31 else ")"
                print(row)
                if q31:
                    m0 = _text_sizes(folder, M0, ["ctrl_step_q31"])
                    print(f"    Cortex-M0 (no FPU): step_q31 .text {m0['ctrl_step_q31']} B, "
                          f"all .text {m0['total']} B")  # fmt: skip
                if cmsis_objects:
                    cranges = _symbols(cmsis_objects, program)
                    one = _count(program, 2, cranges, STEPS)
                    block = _count(program, 3, cranges, STEPS)
                    print(f"    CMSIS-DSP arm_biquad_cascade_df2T_f32, same coefficients: "
                          f"{one:.0f} per sample at 1 sample per call (ratio ours/CMSIS "
                          f"{ours / one:.2f}); {block:.0f} per sample in blocks of 16 (not "
                          "usable in a loop that needs each output at once)")  # fmt: skip


if __name__ == "__main__":
    main()
