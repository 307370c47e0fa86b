"""The loop, simulate, approximation and run commands: keys, errors, files."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from waveabsorb.config import default_beam
from waveabsorb.loop.poles import analyse
from waveabsorb.loop.setup import LoopSettings, build_loop


def test_loop_json_keys_and_values(run_json):
    payload = run_json("loop", "--law", "sqrt-filter", "--gain", "2", "--ts", "0.01")
    assert payload["stable"] is True
    assert len(payload["modes"]) == 16
    assert set(payload["modes"][0]) >= {"frequency_hz", "damping_ratio", "open_loop_damping_ratio"}
    assert payload["modes_above_nyquist"] == 13
    assert np.isfinite(payload["gain_margin_db"]) and np.isfinite(payload["phase_margin_deg"])
    # Same numbers as the library.
    analysis = analyse(*_plant_controller(gain=2.0))
    assert payload["modes"][0]["damping_ratio"] == pytest.approx(analysis.modes[0].damping_ratio)


def _plant_controller(**changes):
    setup = build_loop(default_beam(), LoopSettings(**changes))
    return setup.plant, setup.controller


def test_loop_sweep(run_json):
    payload = run_json("loop", "--gain-sweep", "0:20:11")
    assert len(payload["sweep"]) == 11
    assert 0 < payload["max_stable_gain"] < 20
    assert payload["max_stable_mode1_damping"] > payload["sweep"][0]["damping_ratios"][0]


def test_loop_thesis_convention(run_json):
    """BEAM.M literally, against a 30-digit rebuild: Tustin plant, eq. 2.67 mapped
    s + a → z − e^{−aT} with the DC gain matched, × kh × gain."""
    from tests.references.mp_loop import closed_loop_poles
    from waveabsorb.beam.fe import assemble
    from waveabsorb.beam.modal import modal_analysis
    from waveabsorb.plant.modal import modal_plant

    dt, gain, kh = 0.01, 40.0, 0.182926
    payload = run_json(
        "loop", "--convention", "thesis", "--law", "sqrt", "--gain", str(gain), "--modes", "4"
    )
    assert payload["plant_discretization"] == "tustin"
    a_zeros, a_poles = np.array([1e-4, 1e-2, 1.0, 1e2]), np.array([1e-3, 1e-1, 1e1, 1e3])
    zd, pd = np.exp(-a_zeros * dt), np.exp(-a_poles * dt)
    k = gain * kh * np.prod(a_zeros) / np.prod(a_poles) * np.prod(1 - pd) / np.prod(1 - zd)
    plant = modal_plant(modal_analysis(assemble(default_beam())), 4)
    poles = closed_loop_poles(plant, (list(zd), list(pd), k), dt, method="tustin")
    s = np.log(poles[poles.imag > 1e-9]) / dt
    mode1 = s[np.argmin(np.abs(np.abs(s) - 2 * np.pi * 1.0133))]
    expected = -mode1.real / abs(mode1)
    assert payload["modes"][0]["damping_ratio"] == pytest.approx(expected, rel=1e-8)
    # The loop adds damping to mode 1 (open loop 0.0036).
    assert expected > 0.0036


def test_unstable_loop_is_reported_not_garbage(run_json):
    payload = run_json("loop", "--law", "derivative-filter", "--gain", "3")
    assert payload["stable"] is False
    assert "mode 2" in payload["unstable"]


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["loop", "--ts", "0"], "--ts"),
        (["loop", "--ts", "-0.01"], "--ts"),
        (["loop", "--cutoff", "400"], "Nyquist"),
        (["loop", "--modes", "17"], "modes"),
        (["loop", "--band", "10:10"], "band"),
        (["loop", "--gain-sweep", "5:1:3"], "gain-sweep"),
        (["approximation", "--alpha", "1.5"], "alpha"),
        (["approximation", "--band", "100:1"], "band"),
        (["simulate", "--disturbance-hz", "70"], "Nyquist"),
    ],
)
def test_bad_input_is_one_line(run_cli, args, fragment):
    status, out, err = run_cli(*args)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and fragment in err


def test_simulate_writes_csv_atomically_and_refuses_to_overwrite(run_cli, tmp_path):
    target = tmp_path / "forced.csv"
    status, out, err = run_cli("simulate", "--csv", str(target), "--json")
    assert status == 0, err
    payload = json.loads(out)
    assert {"amplitude_open_rad", "amplitude_closed_rad", "reduction_db"} <= set(payload)
    assert payload["reduction_db"] == pytest.approx(
        20 * np.log10(payload["amplitude_open_rad"] / payload["amplitude_closed_rad"])
    )
    assert target.read_text().startswith("time_s,")
    status, _, err = run_cli("simulate", "--csv", str(target))
    assert status == 2 and "--force" in err
    assert run_cli("simulate", "--csv", str(target), "--force", "--json")[0] == 0


def test_approximation_command(run_json, tmp_path):
    payload = run_json("approximation", "--out", str(tmp_path))
    names = [row["approximation"] for row in payload["approximations"]]
    assert names == ["oustaloup", "refined-oustaloup", "thesis-eq-2.67-scaled"]
    assert (tmp_path / "approximation.png").read_bytes()[:4] == b"\x89PNG"

    # Eq. 2.67 scaled to √ω at the centre of its own band [1e-4, 1e3] rad/s, against √s
    # over the default band [0.1, 1000] rad/s, computed here from the printed factors.
    def eq_2_67(s):
        return np.prod([s + a for a in (1e-4, 1e-2, 1.0, 1e2)], axis=0) / np.prod(
            [s + b for b in (1e-3, 1e-1, 1e1, 1e3)], axis=0
        )

    centre = np.sqrt(1e-4 * 1e3)
    scale = np.sqrt(centre) / abs(eq_2_67(1j * centre))
    w = np.logspace(-1, 3, 400)
    ratio = scale * eq_2_67(1j * w) / np.sqrt(1j * w)
    thesis = payload["approximations"][2]
    assert thesis["max_magnitude_error_db"] == pytest.approx(
        np.max(np.abs(20 * np.log10(np.abs(ratio)))), rel=1e-9
    )
    assert thesis["max_phase_error_deg"] == pytest.approx(
        np.max(np.abs(np.degrees(np.angle(ratio)))), rel=1e-9
    )


def test_run_main_job(run_cli, tmp_path):
    out_dir = tmp_path / "out"
    status, out, err = run_cli("run", "--out", str(out_dir), "--json")
    assert status == 0, err
    payload = json.loads(out)
    report = (out_dir / "report.html").read_text(encoding="utf-8")
    for name in ("bode", "forced_response", "gain_sweep", "approximation"):
        svg = (out_dir / f"{name}.svg").read_text(encoding="utf-8")
        assert svg.startswith("<?xml") and 'xmlns="http://www.w3.org/2000/svg"' in svg
        # One rendering serves both: the file is the report's inline figure, with the
        # namespace declarations a standalone file needs.
        inline = svg[svg.index("<svg") :].replace(' xmlns="http://www.w3.org/2000/svg"', "")
        assert inline.replace(' xmlns:xlink="http://www.w3.org/1999/xlink"', "") in report
    assert payload["figures"] == [
        str(out_dir / f"{n}.svg")
        for n in ("bode", "forced_response", "gain_sweep", "approximation")
    ]
    assert payload["sqrt-filter"]["stable"] is True
    assert payload["modes_above_nyquist"] == 13
    # Its own output folder is refreshed without --force (the quick start runs twice) ...
    status, out, err = run_cli("run", "--out", str(out_dir))
    assert status == 0 and "sqrt-filter" in out, err
    # ... but a figure the user changed since is theirs: only --force replaces it.
    (out_dir / "bode.svg").write_bytes(b"edited by hand")
    status, _, err = run_cli("run", "--out", str(out_dir))
    assert status == 2 and "--force" in err and "bode.svg" in err
    assert (out_dir / "bode.svg").read_bytes() == b"edited by hand"
    status, out, _ = run_cli("run", "--out", str(out_dir), "--force")
    assert status == 0 and (out_dir / "bode.svg").read_bytes()[:5] == b"<?xml"


def test_loop_writes_its_bode_figure(run_cli, tmp_path):
    status, out, err = run_cli("loop", "--out", str(tmp_path), "--json")
    assert status == 0, err
    assert (tmp_path / "bode.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads(out)["figures"] == [str(tmp_path / "bode.png")]
    # A file of that name that waveabsorb did not write is never replaced without --force.
    foreign = tmp_path / "theirs"
    foreign.mkdir()
    (foreign / "bode.png").write_bytes(b"not ours")
    status, _, err = run_cli("loop", "--out", str(foreign))
    assert status == 2 and "--force" in err
    assert (foreign / "bode.png").read_bytes() == b"not ours"


def test_unstable_simulation_has_no_steady_amplitude(run_json):
    # The rational law C = (s − 1)/(s − 2) has an unstable pole: the loop diverges.
    payload = run_json("simulate", "--law", "rational", "--zeros", "1", "--poles", "2")
    assert payload["stable"] is False and payload["spectral_radius"] > 1
    assert payload["amplitude_closed_rad"] is None and payload["reduction_db"] is None


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["simulate", "--disturbance-hz", "1e-6"], "samples"),
        (["loop", "--gain", "1e300"], "gain"),
        (["loop", "--gain-sweep", "0:1:100000000"], "COUNT"),
        (["run", "--ts", "0"], "--ts"),
        (["design", "--points", "100000"], "--points"),
        (["experiment", "--seed", "-1"], "--seed"),
    ],
)
def test_oversized_or_invalid_requests_are_refused_in_one_line(run_cli, args, fragment):
    status, out, err = run_cli(*args)
    assert status == 2 and out == "" and err.count("\n") == 1 and fragment in err, err


def test_output_paths_are_checked(run_cli, tmp_path):
    status, _, err = run_cli("simulate", "--csv", str(tmp_path), "--force")
    assert status == 2 and "is a folder" in err
    blocker = tmp_path / "file"
    blocker.write_text("x")
    status, _, err = run_cli("run", "--out", str(blocker))
    assert status == 2 and "not a folder" in err
    target = tmp_path / "new" / "series.csv"
    assert run_cli("simulate", "--csv", str(target))[0] == 0
    umask = os.umask(0)
    os.umask(umask)
    # The mode any plain open() would give (mkstemp alone would leave 0600).
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask


def test_sampling_too_fast_for_the_controller_and_thesis_options(run_cli):
    # At 1 GHz the slowest Oustaloup pole (≈ 0.12 rad/s) maps within 1e-10 of z = 1:
    # rounding, not physics, would decide the verdict.
    status, _, err = run_cli("loop", "--ts", "1e-9")
    assert status == 2 and "too short" in err
    assert run_cli("loop", "--ts", "1e-8", "--json")[0] == 0
    status, _, err = run_cli("loop", "--convention", "thesis", "--order", "9")
    assert status == 2 and "would be ignored: --order" in err
    from waveabsorb.loop.setup import LoopSettings

    with pytest.raises(ValueError, match="order does not apply"):
        LoopSettings(convention="thesis", order=9)


def test_run_on_a_hub_beam_reports_the_first_elastic_mode(run_json, tmp_path):
    status_text = run_json("preset", "fss")  # JSON of the preset, edited into a hub beam
    beam = status_text["beam"] | {"root": "hub", "hub_inertia_kg_m2": 10.0, "hub_radius_m": 0.3}
    lines = [f"{k} = {json.dumps(v)}" for k, v in beam.items() if not isinstance(v, dict | list)]
    lines.append(f"element_lengths_m = {json.dumps(beam['element_lengths_m'])}")
    patch = "\n".join(f"{k} = {json.dumps(v)}" for k, v in beam["patch"].items())
    masses = "\n".join(
        "[[beam.lumped_masses]]\n" + "\n".join(f"{k} = {json.dumps(v)}" for k, v in m.items())
        for m in beam["lumped_masses"]
    )
    config = tmp_path / "hub.toml"
    config.write_text("[beam]\n" + "\n".join(lines) + f"\n{masses}\n[beam.patch]\n{patch}\n")
    payload = run_json("run", str(config), "--out", str(tmp_path / "out"))
    sqrt = payload["sqrt-filter"]
    assert sqrt["rigid_modes"] == [1] and sqrt["stable"] is True
    first = sqrt["modes"][0]
    assert 1.0 < first["open_loop_frequency_hz"] < 1.1  # not the 0-Hz rigid rotation
    assert first["damping_ratio"] > first["open_loop_damping_ratio"]
    assert sqrt["max_stable_mode1_damping"] > first["open_loop_damping_ratio"]
