"""BEAM.M's kh belongs to the FSS beam: the comparison is made (and worded by its sign) for
that beam alone, recognized by its properties rather than its name."""

from __future__ import annotations

import dataclasses
import types

import pytest

import waveabsorb as wa
from waveabsorb.beam.description import Beam
from waveabsorb.beam.reference import is_fss_beam
from waveabsorb.config import preset_text


def _fss(**changes) -> Beam:
    data = wa.fss().model_dump(exclude_none=True) | changes
    return Beam.model_validate(data)


def test_the_fss_beam_is_recognized_whatever_its_name_or_spelling():
    assert is_fss_beam(wa.fss())
    assert is_fss_beam(_fss(name="renamed"))
    # The same beam typed another way: ρA as density × area, E·I regrouped, the damping
    # as a list of the one value, the lumped mass listed the same.
    rewritten = wa.fss().model_dump(exclude_none=True)
    rewritten.pop("mass_per_length_kg_m")
    rewritten |= {"density_kg_m3": 2800.0, "area_m2": 0.112014 / 2800.0,
                  "youngs_modulus_pa": 71e9 * 2, "second_moment_m4": 8.46825e-12 / 2,
                  "damping_ratio": [0.0036] * 16}  # fmt: skip
    assert is_fss_beam(Beam.model_validate(rewritten))


@pytest.mark.parametrize(
    "changes",
    [
        {"youngs_modulus_pa": 70e9},
        {"mass_per_length_kg_m": 0.112015},
        {"damping_ratio": 0.004},
        {"tip": "pinned"},
        {"lumped_masses": [{"node": 6, "mass_kg": 0.4672, "rotary_inertia_kg_m2": 2.0436e-4}]},
        {"lumped_masses": []},
        {"patch": None},
        {"element_lengths_m": [0.0635] * 7 + [0.145]},
        {"root_rotational_stiffness_nm_per_rad": 1e6},
    ],
)
def test_another_beam_is_not_the_fss_beam_even_if_called_fss(changes):
    beam = _fss(**changes)
    assert beam.name == "fss"
    assert not is_fss_beam(beam)


def test_the_design_compares_with_kh_only_for_the_fss_beam():
    fss = wa.design(wa.fss(), points=3)
    assert fss.kh_beam_m == 0.182926
    assert fss.kh_relative_difference == pytest.approx(fss.kappa_hinf / 0.182926 - 1, rel=1e-12)
    assert fss.kh_relative_difference > 0  # κ = 0.186209 lies above kh
    assert fss.kh_comparison == "κ is 1.79 % above BEAM.M's kh = 0.182926"
    other = wa.design(_fss(youngs_modulus_pa=70e9), points=3)
    assert other.kh_beam_m is None and other.kh_relative_difference is None
    assert other.kh_comparison is None and "BEAM.M" not in repr(other)
    # A κ below kh says "below" (the sign decides the word).
    low = dataclasses.replace(fss, kappa_hinf=0.18, kh_relative_difference=0.18 / 0.182926 - 1)
    assert low.kh_comparison == "κ is 1.60 % below BEAM.M's kh = 0.182926"


@pytest.fixture
def mybeam(tmp_path):
    """The FSS preset with E = 70 GPa, still called "fss"."""
    path = tmp_path / "mybeam.toml"
    path.write_text(preset_text("fss").replace("71e9", "70e9"), "utf-8")
    return path


def test_design_command_nulls_kh_for_another_beam(run_json, run_cli, mybeam):
    payload = run_json("design", str(mybeam), "--points", "3")
    assert payload["kh_beam_m"] is None and payload["kh_relative_difference"] is None
    status, out, _ = run_cli("design", str(mybeam), "--points", "3")
    assert status == 0 and "kh_" not in out and "BEAM.M" not in out
    status, out, _ = run_cli("design", "--points", "3")
    assert status == 0 and "kh_relative_difference" in out
    assert "κ is 1.79 % above BEAM.M's kh = 0.182926" in out


def test_the_report_shows_kh_only_for_the_fss_beam():
    from waveabsorb.report.html import _design

    def html(beam: Beam) -> str:
        job = types.SimpleNamespace(design=wa.design(beam, points=3))
        report = types.SimpleNamespace(job=job, figures={"absorbed_power": "<svg></svg>"})
        return _design(report)

    assert "BEAM.M" in html(wa.fss()) and "1.79 %" in html(wa.fss())
    assert "BEAM.M" not in html(_fss(youngs_modulus_pa=70e9))


def test_run_leaves_kh_out_for_another_beam(run_cli, mybeam, tmp_path):
    status, out, err = run_cli("run", str(mybeam), "--out", str(tmp_path / "out"))
    assert status == 0, err
    summary = out.split("figures:")[0]  # not the paths (they hold the test's name)
    assert "BEAM.M" not in summary and "kh" not in summary and "lower" not in summary
    assert "wave design: κ = 0.184239 N·m·s^½/rad" in out
