"""The controller as a real-time object: state, one ``step`` per sample, ``reset``.

This is what runs on the target: x⁺ = A x + B e, u = C x + D e, evaluated once per sample
with no look-ahead. The matrices are the cascade realization of the discrete
:class:`~waveabsorb.controllers.zpk.Zpk` (first- and second-order real sections, so the
clustered roots of a √s approximation survive), which is also what code export and the
compiled experiment emulator use.

Sign: the object computes u = C(z)·e; the loop applies M = −u for e = θ.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from waveabsorb.controllers.zpk import Zpk


@dataclass
class DiscreteController:
    """A discrete single-input single-output controller with persistent state.

    Parameters
    ----------
    a, b, c, d
        State-space matrices, shapes ``(n, n)``, ``(n, 1)``, ``(1, n)``, ``(1, 1)``.
    dt
        Sampling period (s).
    name
        A label (the law it implements).

    Examples
    --------
    >>> from waveabsorb.controllers.zpk import Zpk
    >>> ctrl = DiscreteController.from_zpk(Zpk([0.5], [0.2], 2.0, dt=0.01))
    >>> ctrl.step(1.0), ctrl.step(0.0)
    (2.0, -0.6)
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    dt: float
    name: str = ""
    _state: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.a = np.array(self.a, dtype=float, ndmin=2)
        n = self.a.shape[0]
        self.b = np.array(self.b, dtype=float).reshape(n, 1)
        self.c = np.array(self.c, dtype=float).reshape(1, n)
        self.d = np.array(self.d, dtype=float).reshape(1, 1)
        if self.a.shape != (n, n):
            raise ValueError(f"a must be square (got shape {self.a.shape})")
        for name in ("a", "b", "c", "d"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"{name} must be finite")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt must be a positive sampling period in s (got {self.dt!r})")
        self._state = np.zeros(n)

    @classmethod
    def from_zpk(cls, controller: Zpk) -> DiscreteController:
        """Realize a discrete :class:`Zpk` (raises ``ValueError`` for a continuous one)."""
        if not controller.is_discrete:
            raise ValueError("controller must be discrete (give the Zpk a dt)")
        a, b, c, d = controller.state_space()
        return cls(a, b, c, d, float(controller.dt), controller.name)

    @property
    def order(self) -> int:
        return int(self.a.shape[0])

    @property
    def state(self) -> np.ndarray:
        """A copy of the current state vector."""
        return self._state.copy()

    @state.setter
    def state(self, value: np.ndarray) -> None:
        value = np.asarray(value, dtype=float)
        if value.shape != (self.order,) or not np.all(np.isfinite(value)):
            raise ValueError(f"state must be {self.order} finite values (got {value!r})")
        self._state = value.copy()

    def reset(self) -> None:
        """Zero the state (controller at rest)."""
        self._state = np.zeros(self.order)

    def step(self, e: float) -> float:
        """One sample: output u = C x + D e, then advance x ← A x + B e."""
        x = self._state
        u = float(self.c[0] @ x + self.d[0, 0] * e)
        self._state = self.a @ x + self.b[:, 0] * e
        return u

    def run(self, inputs: np.ndarray) -> np.ndarray:
        """Feed a sequence of inputs through :meth:`step`; returns the outputs (state kept)."""
        return np.array([self.step(float(e)) for e in np.asarray(inputs, dtype=float).ravel()])

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` copies (what code generation and the emulator consume)."""
        return self.a.copy(), self.b.copy(), self.c.copy(), self.d.copy()
