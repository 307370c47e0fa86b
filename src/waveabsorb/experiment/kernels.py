"""The lab emulator's compiled per-sample loop and the flat arrays it reads (importing this
module loads Numba).

Layout: structures of arrays, one contiguous row per field, so each pass over the modes is
a run of independent element-wise products that the compiler vectorizes.

* Plant (:func:`plant_layout`): rows ``phi`` = Φᵢ entries (00, 01, 10, 11), ``h`` = Φᵢγᵢ
  (γᵢ: the moment's input column), ``gamma[r, j]`` = Γᵢ[r, j] and ``cout[r, o]`` =
  C[o, 2i + r], padded with zero modes to a multiple of :data:`LANES` (a zero mode adds
  exact zeros). The loop carries the free motion p_k = Φ x_k + Γ d_k (the state one
  sample on, less the moment's share): x_{k+1} = p_k + γ m_k,
  p_{k+1} = Φ p_k + h m_k + Γ d_{k+1}, so the next output y_{k+1} = C p_k + (Cγ) m_k is
  one product away from the moment: C p_k is summed while the rest of the sample runs.
  With a computation delay τ = dT + τ′ the moment reaches the structure later
  (:mod:`waveabsorb.plant.delay`): γ is the hold's share after its switch τ′ into the
  sample (Γ₀; zero when d ≥ 1) and ``past[j − 1]`` the share of the moment of j samples
  before (Γ₁ at j = d + 1, Γ₀ at j = d ≥ 1), added to the free motion from a ring of the
  last moments; the disturbances are not delayed.
* Controller (:func:`cascade_layout`): the cascade of first- and second-order sections of
  :meth:`Zpk.state_space <waveabsorb.controllers.zpk.Zpk.state_space>`, read back from
  its block lower-triangular A. Section s (states from ``start[s]``, one or two) is
  driven, through its first state, by the output of the sections before it,
  w_s·x + b_s e, where w_s (that row of A, left of the block) is λ_{s−1} w_{s−1} followed
  by the previous section's output row v_{s−1}. So the drive's free part (its e = 0 part)
  obeys F_s = λ_{s−1} F_{s−1} + v_{s−1}·x_{s−1}: O(n) per sample instead of the dense
  O(n²) product, and the controller output u = F_S + D e is known before e but for D e.
  A controller that is not such a cascade is stepped densely (:func:`dense_advance`).

The critical path of a sample (θ → A/D code → amplifier volts → next θ) is a dozen
floating-point operations with the gains folded into constants; everything else (the
plant's and the controller's states, the records, the counts) is off it.

The loop and the helpers it inlines live in this one file because Numba's cache checks
the defining file only: a helper edited elsewhere would leave a stale cached loop.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Mode rows are padded to a multiple of this many (zero) modes: the output's sum runs in
#: this many partial sums, whatever the machine's vector width.
LANES = 8
#: Largest relative mismatch (in float64 epsilons) between a row of A and its section
#: reading; beyond it the dense controller step is used.
ULPS = 4.0


def plant_layout(blocks, input_blocks, output, moment_blocks=None):
    """``(phi, h, gamma, cout, g_out, now, past)``: the modal plant as rows (see the
    module).

    ``moment_blocks`` ``(q + 1, n_modes, 2)``: the moment's column now and j = 1 … q samples
    late (``None``: the undelayed input 0). ``now`` ``(2, n_pad)`` is γ, ``past``
    ``(q, 2, n_pad)``; ``g_out[o]`` = Σᵢ C_o,i γᵢ, the output o one sample after a unit
    moment.
    """
    n_modes, _, n_in = input_blocks.shape
    n_out = output.shape[0]
    n_pad = -(-n_modes // LANES) * LANES
    phi = np.zeros((4, n_pad))
    phi[:, :n_modes] = blocks.reshape(n_modes, 4).T
    gamma = np.zeros((2, n_in, n_pad))
    gamma[:, :, :n_modes] = np.transpose(input_blocks, (1, 2, 0))
    if moment_blocks is None:
        now, past = gamma[:, 0].copy(), np.zeros((0, 2, n_pad))
    else:
        columns = np.zeros((moment_blocks.shape[0], 2, n_pad))
        columns[:, :, :n_modes] = np.transpose(moment_blocks, (0, 2, 1))
        now, past = columns[0], np.ascontiguousarray(columns[1:])
    h = np.array([phi[0] * now[0] + phi[1] * now[1],
                  phi[2] * now[0] + phi[3] * now[1]])  # fmt: skip
    cout = np.zeros((2, n_out, n_pad))
    cout[:, :, :n_modes] = np.transpose(output.reshape(n_out, n_modes, 2), (2, 0, 1))
    g_out = cout[0] @ now[0] + cout[1] @ now[1]
    return phi, h, gamma, cout, g_out, now, past


def cascade_layout(a, b, c):
    """The section reading of a controller's ``A`` (n×n), ``b`` and ``c`` (n-vectors).

    Returns ``(start, size, coef)``, ``coef[s]`` = (a₀₀, a₀₁, a₁₀, a₁₁, b_s, λ_s, v₀, v₁) of
    section s (zeros where a first-order section has no such entry), or ``None`` when A
    is not such a cascade to within :data:`ULPS` (the caller then steps it densely).
    """
    n = a.shape[0]
    sections = []
    i = 0
    while i < n:
        # A second state joins the first if nothing but the first state drives it.
        size = 2 if i + 1 < n and b[i + 1] == 0.0 and not np.any(a[i + 1, :i]) else 1
        if np.any(a[i : i + size, i + size :]):
            return None
        sections.append((i, size))
        i += size
    rows = [a[o, :o] for o, _ in sections] + [c]
    coef = np.zeros((len(sections), 8))
    for s, (o, k) in enumerate(sections):
        w, after = rows[s], rows[s + 1]
        lam = 0.0
        if o:
            ref = int(np.argmax(np.abs(w)))
            lam = after[ref] / w[ref] if w[ref] != 0.0 else 0.0
        if np.any(np.abs(after[:o] - lam * w) > ULPS * np.finfo(float).eps * np.abs(after[:o])):
            return None
        block = np.zeros((2, 2))
        block[:k, :k] = a[o : o + k, o : o + k]
        coef[s, :4] = block.ravel()
        coef[s, 4:6] = b[o], lam
        coef[s, 6 : 6 + k] = after[o : o + k]
    start = np.array([o for o, _ in sections], dtype=np.int64)
    return start, np.array([k for _, k in sections], dtype=np.int64), coef


@njit(cache=True)
def run_loop(  # pragma: no cover - compiled
    phi, h, gamma, cout, g_out, now, past, active, start, size, coef, ac, bc, cc, dc, p0, p1, xc0,
    dist, noise, sensor_gain, actuator_gain, amp_gain, adc_range, lsb, quantize, dac_limit,
    amp_limit, control_from, y_out, v_meas, v_amp, moment, counts,
):  # fmt: skip
    """The lab loop over ``dist.shape[0]`` samples (see :mod:`.emulator`).

    ``p0, p1`` hold the initial plant state (rows as :func:`plant_layout`) and are left
    holding the final one; ``start`` is empty for a dense controller (``ac``, ``bc``,
    ``cc``). Fills the records and ``counts`` (A/D, D/A, amplifier clips); returns the
    largest amplifier-voltage step and the final controller state.
    """
    n_steps = dist.shape[0]
    n_out = cout.shape[1]
    cascade = start.size > 0 or ac.shape[0] == 0
    xc = xc0.copy()
    xc_new = np.empty(xc.size)
    free = np.empty(start.size)
    q = np.empty(p0.size)
    y = np.empty(n_out)  # the outputs at the current sample
    s = np.empty(n_out)  # C p: the outputs one sample on, less the moment's share
    for o in range(n_out):
        y[o] = output_of(cout, o, p0, p1, q)
    # p holds x_0; a pass with m = 0 (h·0 adds exact zeros) makes it Φ x_0 + Γ d_0 (the
    # moments before the start, which a delay would bring in, are zero).
    advance_free_motion(phi, h, gamma, active, dist, 0, 0.0, p0, p1)
    lags = past.shape[0]
    ring = np.zeros(max(lags, 1))  # ring[k % lags]: the moment of sample k
    for o in range(n_out):
        s[o] = output_of(cout, o, p0, p1, q)
    if cascade:
        f_out = cascade_free(start, size, coef, xc, free)
    else:
        f_out = dense_output(cc, xc, xc_new)
    # The critical path folded: amplifier volts (before the clips) =
    # −(F + D e)/(k_act k_amp)·k_amp with e = reading·(lsb)·k_sensor, and θ_{k+1} from volts.
    volts_per_u = -(1.0 / (actuator_gain * amp_gain)) * amp_gain
    volts_per_reading = dc * (sensor_gain * lsb if quantize else sensor_gain) * volts_per_u
    dac_volts = dac_limit * amp_gain  # the D/A limit seen after the amplifier
    limit = min(dac_volts, amp_limit)
    theta_per_volt = g_out[0] * actuator_gain
    inv_sensor = 1.0 / sensor_gain
    inv_lsb = 1.0 / lsb if quantize else 0.0
    code_lo = -adc_range / lsb if quantize else 0.0
    code_hi = adc_range / lsb - 1.0 if quantize else 0.0
    n_adc = n_dac = n_amp = 0
    previous = 0.0
    max_step = 0.0
    theta = y[0]
    for k in range(n_steps):
        y_out[k, 0] = theta
        for o in range(1, n_out):
            y_out[k, o] = y[o]
        v = theta * inv_sensor + noise[k]
        n_adc += (v > adc_range) | (v < -adc_range)
        if quantize:  # mid-tread codes; their clamp implies the range clip
            reading = min(max(np.floor(v * inv_lsb + 0.5), code_lo), code_hi)
            v = reading * lsb
        else:
            v = adc_range if v > adc_range else (-adc_range if v < -adc_range else v)
            reading = v
        v_meas[k] = v
        raw = 0.0
        if k >= control_from:
            raw = f_out * volts_per_u + volts_per_reading * reading
            e = v * sensor_gain
            if cascade:
                f_out = cascade_advance(start, size, coef, xc, free, e)
            else:
                f_out = dense_advance(ac, bc, cc, xc, xc_new, e)
        # Rounding is monotone, so clip(x, D/A)·k_amp = clip(x·k_amp, D/A·k_amp).
        n_dac += (raw > dac_volts) | (raw < -dac_volts)
        held = dac_volts if raw > dac_volts else (-dac_volts if raw < -dac_volts else raw)
        n_amp += (held > amp_limit) | (held < -amp_limit)
        volts = limit if raw > limit else (-limit if raw < -limit else raw)
        v_amp[k] = volts
        if k == 0:
            previous = volts
        max_step = max(max_step, abs(volts - previous))
        previous = volts
        m = volts * actuator_gain
        moment[k] = m
        theta = s[0] + theta_per_volt * volts
        for o in range(1, n_out):
            y[o] = s[o] + g_out[o] * m
        if k + 1 == n_steps:
            add_column(now, m, p0, p1)  # the final state x_n = p + γ m
            break
        advance_free_motion(phi, h, gamma, active, dist, k + 1, m, p0, p1)
        if lags:  # the delayed moments' shares: m_{k+1−j} for j = 1 … lags
            ring[k % lags] = m
            for j in range(1, min(lags, k + 1) + 1):
                add_column(past[j - 1], ring[(k + 1 - j) % lags], p0, p1)
        for o in range(n_out):
            s[o] = output_of(cout, o, p0, p1, q)
    counts[0], counts[1], counts[2] = n_adc, n_dac, n_amp
    return max_step, xc


@njit(inline="always")
def lane_sum(q):  # pragma: no cover - compiled
    """Σ q in :data:`LANES` partial sums (``q.size`` a multiple of them), then a tree."""
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    for i in range(0, q.size, LANES):
        s0 += q[i]
        s1 += q[i + 1]
        s2 += q[i + 2]
        s3 += q[i + 3]
        s4 += q[i + 4]
        s5 += q[i + 5]
        s6 += q[i + 6]
        s7 += q[i + 7]
    return ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7))


@njit(inline="always")
def output_of(cout, o, p0, p1, q):  # pragma: no cover - compiled
    """C_o p (``q`` is scratch)."""
    for i in range(q.size):
        q[i] = cout[0, o, i] * p0[i] + cout[1, o, i] * p1[i]
    return lane_sum(q)


@njit(inline="always")
def advance_free_motion(phi, h, gamma, active, dist, k, m, p0, p1):  # pragma: no cover
    """p ← Φ p + h m + Σ_j Γ_j d_{k, j} over the inputs ``active`` (those disturbed)."""
    for i in range(p0.size):
        a0 = phi[0, i] * p0[i] + phi[1, i] * p1[i] + h[0, i] * m
        a1 = phi[2, i] * p0[i] + phi[3, i] * p1[i] + h[1, i] * m
        p0[i] = a0
        p1[i] = a1
    for j in active:
        add_input(gamma, j, dist[k, j], p0, p1)


@njit(inline="always")
def add_column(column, value, p0, p1):  # pragma: no cover - compiled
    """p += column · value (``column`` ``(2, n_pad)``)."""
    for i in range(p0.size):
        p0[i] += column[0, i] * value
        p1[i] += column[1, i] * value


@njit(inline="always")
def add_input(gamma, j, value, p0, p1):  # pragma: no cover - compiled
    """p += Γ_j · value."""
    for i in range(p0.size):
        p0[i] += gamma[0, j, i] * value
        p1[i] += gamma[1, j, i] * value


@njit(inline="always")
def cascade_free(start, size, coef, xc, free):  # pragma: no cover - compiled
    """``free[s]`` ← F_s for every section; returns F_S (the output's free part)."""
    f = 0.0
    for s in range(start.size):
        free[s] = f
        i = start[s]
        f = coef[s, 5] * f + coef[s, 6] * xc[i]
        if size[s] == 2:
            f += coef[s, 7] * xc[i + 1]
    return f


@njit(inline="always")
def cascade_advance(start, size, coef, xc, free, e):  # pragma: no cover - compiled
    """x_s ← A_s x_s + e₁ (F_s + b_s e) for every section, and ``free`` for the new
    state; returns its F_S."""
    f = 0.0
    for s in range(start.size):
        drive = free[s] + coef[s, 4] * e
        free[s] = f
        i = start[s]
        if size[s] == 2:
            x0, x1 = xc[i], xc[i + 1]
            n0 = coef[s, 0] * x0 + coef[s, 1] * x1 + drive
            n1 = coef[s, 2] * x0 + coef[s, 3] * x1
            xc[i] = n0
            xc[i + 1] = n1
            f = coef[s, 5] * f + coef[s, 6] * n0 + coef[s, 7] * n1
        else:
            n0 = coef[s, 0] * xc[i] + drive
            xc[i] = n0
            f = coef[s, 5] * f + coef[s, 6] * n0
    return f


@njit(inline="always")
def dense_output(cc, xc, copy_to):  # pragma: no cover - compiled
    """C_c x_c, copying x_c into ``copy_to``."""
    f = 0.0
    for i in range(xc.size):
        copy_to[i] = xc[i]
        f += cc[i] * xc[i]
    return f


@njit(cache=True)
def dense_advance(ac, bc, cc, xc, xc_new, e):  # pragma: no cover - compiled
    """x_c ← A_c x_c + B_c e (``xc_new`` is scratch); returns C_c x_c of the new state.

    The fallback for a controller that is not a cascade. It is called, not inlined: its
    loops inside the sample loop would slow the cascade's path too.
    """
    n_c = ac.shape[0]
    for i in range(n_c):
        acc = 0.0
        for j in range(n_c):
            acc += ac[i, j] * xc[j]
        xc_new[i] = acc + bc[i] * e
    return dense_output(cc, xc_new, xc)
