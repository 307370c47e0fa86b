"""A batch of perturbed designs through to their closed loops: what one task computes.

For each sample the parameters are written into the beam description (validated as any
config is), or into the modal model (:func:`~waveabsorb.robust.modal_parameters.perturbed`),
and the loop settings; a beam gets its own modal analysis; the sampled loop is
built, its poles matched to the modes, its gain margin found. A computation delay
``delay_s`` (the controller's output reaches the D/A ``delay_s`` after its sample) is
exact at any fraction of a period: the sampled plant's hold interval is split at it
(:mod:`waveabsorb.plant.delay`, the modified z-transform), so 0.5 ms at T = 10 ms is
0.5 ms, not rounded to none; a whole number of periods is z^{−d} exactly. Every row states
the delay it ran with (``delay_s``). A sample whose design is refused (e.g. a sampling
period that puts the filter above Nyquist, a delay beyond 100 periods) is recorded with
``valid = False`` and its reason, never dropped. A reason is the library's one-line
message, a refused beam field named by its config path (``youngs_modulus_pa: ...``),
numbers as plain numbers.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

_PATH = re.compile(r"^(lumped_masses)\[(\d+)\]\.(\w+)$")


@dataclass(frozen=True)
class Campaign:
    """What every task needs: the nominal design and which parameters vary.

    Attributes
    ----------
    beam_data
        The beam as a config dict (``Beam.model_dump()``).
    settings
        The nominal :class:`~waveabsorb.loop.setup.LoopSettings` (its ``delay_s`` the
        nominal computation delay).
    names
        The varying parameters, in column order.
    modes
        Retained modes of every loop.
    modal
        The nominal modal model, when the plant is one (then ``beam_data`` is empty).
    """

    beam_data: dict
    settings: object
    names: tuple[str, ...]
    modes: int
    modal: object = None


def result_columns(names: tuple[str, ...], modes: int) -> list[str]:
    """The columns :func:`evaluate_chunk` returns, in order."""
    columns = ["sample", *names, "valid", "reason", "stable", "spectral_radius",
               "gain_margin_db"]  # fmt: skip
    if "delay_s" not in names:  # the delay each design ran with, varied or not
        columns.append("delay_s")
    for k in range(modes):
        columns += [f"damping_ratio_mode_{k + 1}", f"frequency_hz_mode_{k + 1}"]
    return columns


def _reason(exc: ValueError) -> str:
    """One line saying why a design was refused (a beam's field by its config path)."""
    from pydantic import ValidationError

    from waveabsorb.robust.uncertainty import plain_numbers

    text = str(exc).strip()
    if isinstance(exc, ValidationError) and exc.errors():
        first = exc.errors(include_url=False)[0]
        location = ".".join(str(part) for part in first["loc"])
        message = first["msg"].removeprefix("Value error, ")
        text = f"{location}: {message}" if location else message
    return plain_numbers(text.splitlines()[0] if text else "refused")[:200]


def _design(campaign: Campaign, values: np.ndarray):
    """The sample's model (a beam, or a modal model), loop settings and clock factor."""
    from waveabsorb.beam.description import Beam

    if campaign.modal is not None:
        from waveabsorb.robust.modal_parameters import perturbed

        model = perturbed(campaign.modal, *_model_columns(campaign.names, values))
        return model, *_loop_of(campaign, campaign.names, values)
    data = {**campaign.beam_data}
    data["lumped_masses"] = [dict(m) for m in data.get("lumped_masses", ())]
    if data.get("patch") is not None:
        data["patch"] = dict(data["patch"])
    for name, value in zip(*_model_columns(campaign.names, values), strict=True):
        if (match := _PATH.match(name)) is not None:
            data["lumped_masses"][int(match.group(2))][match.group(3)] = float(value)
        elif name.startswith("patch."):
            data["patch"][name.removeprefix("patch.")] = float(value)
        else:
            data[name] = float(value)
    return Beam.model_validate(data), *_loop_of(campaign, campaign.names, values)


_LOOP = ("gain", "cutoff_rad_s", "ts_s", "delay_s", "clock_factor")


def _model_columns(names, values) -> tuple[list[str], list[float]]:
    """The columns that set the model (the loop settings' apart)."""
    pairs = [(n, float(v)) for n, v in zip(names, values, strict=True) if n not in _LOOP]
    return [n for n, _ in pairs], [v for _, v in pairs]


def _loop_of(campaign: Campaign, names, values):
    """The sample's loop settings and clock factor."""
    loop = {n: float(v) for n, v in zip(names, values, strict=True) if n in _LOOP}
    changes = {k: v for k, v in (("gain", loop.get("gain")), ("cutoff_rad_s",
               loop.get("cutoff_rad_s")), ("dt", loop.get("ts_s"))) if v is not None}  # fmt: skip
    if "delay_s" in loop:
        changes["delay_s"] = loop["delay_s"]
    settings = campaign.settings.with_(**changes, modes=None)
    return settings, loop.get("clock_factor", 1.0)


def evaluate_chunk(campaign: Campaign, first: int, values: np.ndarray) -> dict[str, np.ndarray]:
    """Evaluate the designs of one chunk.

    Parameters
    ----------
    campaign
        The nominal design and the varying parameters.
    first
        The global index of the chunk's first sample.
    values
        ``(n, n_parameters)``: each row one design's parameter values.

    Returns
    -------
    dict of numpy.ndarray
        Columns (one entry per sample): ``sample``, each parameter, ``valid``, ``reason``,
        ``stable``, ``spectral_radius``, ``gain_margin_db``, ``delay_s`` (s, the delay the
        design ran with; once, when it is a parameter), ``damping_ratio_mode_k`` and
        ``frequency_hz_mode_k`` for k = 1 … modes (NaN for a refused design).
    """
    from waveabsorb.beam.fe import assemble
    from waveabsorb.beam.modal import modal_analysis
    from waveabsorb.controllers.zpk import Zpk
    from waveabsorb.loop.frequency import margins_of, search_grid
    from waveabsorb.loop.poles import analyse
    from waveabsorb.loop.setup import build_loop
    from waveabsorb.robust.kernels import loop_gain_function

    n = values.shape[0]
    modes = campaign.modes
    out: dict[str, np.ndarray] = {"sample": np.arange(first, first + n, dtype=np.int64)}
    for j, name in enumerate(campaign.names):
        out[name] = values[:, j].astype(float)
    valid = np.zeros(n, dtype=bool)
    reason = np.full(n, "", dtype=object)
    stable = np.zeros(n, dtype=bool)
    radius = np.full(n, np.nan)
    margin_db = np.full(n, np.nan)
    delays = np.full(n, np.nan)
    damping = np.full((n, modes), np.nan)
    frequency = np.full((n, modes), np.nan)
    for i in range(n):
        try:
            beam, settings, clock = _design(campaign, values[i])
            delays[i] = settings.delay_s
            modal = None if campaign.modal is not None else modal_analysis(assemble(beam))
            settings = settings.with_(modes=min(modes, (modal or beam).n_modes))
            setup = build_loop(beam, settings, modal)
            plant, controller = setup.plant, setup.controller
            if clock != 1.0:  # the plant on the rig's clock, the controller's own coefficients
                plant = build_loop(beam, settings.with_(dt=settings.dt * clock), modal).plant
                controller = Zpk(controller.zeros, controller.poles, controller.gain, plant.dt)
            analysis = analyse(plant, controller)
            gain = loop_gain_function(plant, controller)
            margin = margins_of(gain, search_grid(plant))
        except ValueError as exc:
            reason[i] = _reason(exc)
            continue
        valid[i] = True
        stable[i] = analysis.stable
        radius[i] = analysis.spectral_radius
        margin_db[i] = margin.gain_margin_db
        # Mode k is the k-th elastic mode: a hub's rigid rotation (ζ 0, f 0) is no mode to damp.
        elastic = analysis.modes[analysis.first_elastic_mode - 1 :]
        k = min(modes, len(elastic))
        damping[i, :k] = [m.damping_ratio for m in elastic[:k]]
        frequency[i, :k] = [m.frequency_hz for m in elastic[:k]]
    out |= {
        "valid": valid,
        "reason": reason.astype(str),
        "stable": stable,
        "spectral_radius": radius,
        "gain_margin_db": margin_db,
    }
    if "delay_s" not in campaign.names:
        out["delay_s"] = delays
    for k in range(modes):
        out[f"damping_ratio_mode_{k + 1}"] = damping[:, k]
        out[f"frequency_hz_mode_{k + 1}"] = frequency[:, k]
    return out
