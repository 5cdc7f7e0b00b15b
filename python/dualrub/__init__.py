"""dualrub: nonlinear steady states of the rub-impact dual rotor and their
interval uncertainty (Fu et al., MSSP 170 (2022) 108827), from Python.

Every function runs the Rust library that the ``dualrub`` command-line tool
runs (same numbers, bit for bit), with the GIL released while it computes;
arrays come back as numpy arrays.

>>> import dualrub
>>> rotor = dualrub.Rotor.reference()
>>> s = dualrub.solve(rotor, 1100.0)
>>> s.converged
True

Functions: :func:`solve`, :func:`sweep`, :func:`campbell`, :func:`uq`,
:func:`ism`; classes :class:`Rotor`, :class:`Envelope`. Distributed runs on a
Dask cluster: :mod:`dualrub.distributed`.
"""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core
from ._core import Rotor
from .errors import DualrubError, InvalidInput, RunError

__all__ = [
    "Rotor",
    "Solution",
    "Sweep",
    "Campbell",
    "UqResult",
    "IsmResult",
    "Envelope",
    "solve",
    "sweep",
    "campbell",
    "uq",
    "ism",
    "DualrubError",
    "InvalidInput",
    "RunError",
]

__version__ = "0.1.0"

PathLike = Union[str, "os.PathLike[str]"]
Uncertain = Union[Mapping[str, Union[float, str]], Sequence[str], None]


# ------------------------------------------------------------------ solve


@dataclass(frozen=True)
class Solution:
    """The steady state at one LP speed (``dualrub solve --json``).

    ``harmonics`` is the harmonic set as an (m, 2) integer array of
    (k1, k2), frequency k1 ω1 + k2 ω2, the constant term (0, 0) first;
    ``coefficients`` is an (8, 2m − 1) array: per DOF (x_l, y_l, θx_l, θy_l,
    x_h, y_h, θx_h, θy_h) the constant term, then a_j, b_j (cos, sin) of
    harmonic j = 1 … m − 1 [m or rad]. Both are empty when Newton did not
    converge (``converged`` False, ``error`` the message)."""

    omega1: float
    omega2: float
    r_l: Optional[float]
    r_h: Optional[float]
    converged: bool
    iterations: Optional[int]
    residual_norm: Optional[float]
    error: Optional[str]
    harmonics: np.ndarray
    coefficients: np.ndarray
    record: Dict[str, Any] = field(repr=False)


def solve(rotor: Rotor, omega1: float, *, max_iterations: int = 50) -> Solution:
    """Newton solve at LP speed ``omega1`` [rad/s] from the linear solution.

    Raises :class:`InvalidInput` for a speed outside [0, 1e5] rad/s or an
    iteration cap outside 1..=1000 (the CLI's messages). A solver failure is
    not an exception: the result has ``converged`` False."""
    text, harmonics, coefs = _core.solve(rotor, float(omega1), int(max_iterations))
    rec = json.loads(text)
    return Solution(
        omega1=rec["omega1"],
        omega2=rec["omega2"],
        r_l=rec["r_l"],
        r_h=rec["r_h"],
        converged=rec["converged"],
        iterations=rec["iterations"],
        residual_norm=rec["residual_norm"],
        error=rec.get("error"),
        harmonics=np.asarray(harmonics, dtype=np.int64).reshape(-1, 2),
        coefficients=np.asarray(coefs, dtype=np.float64).reshape(len(coefs), -1)
        if coefs
        else np.zeros((0, 0)),
        record=rec,
    )


# ------------------------------------------------------------------ sweep


@dataclass(frozen=True)
class Sweep:
    """A continuation sweep: the columns of ``sweep.csv`` as arrays (path
    order) and the contents of ``sweep.json`` (``summary``)."""

    omega1: np.ndarray
    omega2: np.ndarray
    r_l: np.ndarray
    r_h: np.ndarray
    arc_length: np.ndarray
    newton_iterations: np.ndarray
    in_contact: np.ndarray
    contact_points: np.ndarray
    d_omega_ds: np.ndarray
    stable: Optional[np.ndarray]
    max_exponent: Optional[np.ndarray]
    stability_changes: Optional[List[Dict[str, Any]]]
    folds: List[Dict[str, Any]]
    rub_bands: List[Dict[str, Any]]
    termination: str
    complete: bool
    summary: Dict[str, Any] = field(repr=False)


def sweep(
    rotor: Rotor,
    start: float = 0.0,
    stop: float = 1500.0,
    *,
    out: Optional[PathLike] = None,
    plots: bool = True,
    stability: bool = True,
) -> Sweep:
    """Arc-length continuation over ω1 from ``start`` to ``stop`` [rad/s]
    (``dualrub sweep --from start --to stop``). With ``out``, also writes the
    CLI's ``sweep.csv``, ``sweep.json`` (and with ``plots`` the SVG/PNG)
    there, all-or-nothing. An incomplete sweep is returned with ``complete``
    False (the CLI exits 1 then) and nothing is written. With ``stability``
    (default, like the CLI; ``stability=False`` is ``--no-stability``) the
    stability of every point is computed by Hill's method: ``stable`` and
    ``max_exponent`` [1/s] are arrays, ``stability_changes`` a list (else
    None)."""
    text, (real, its, contact, cpts, dwds, st) = _core.sweep(
        rotor,
        float(start),
        float(stop),
        None if out is None else os.fspath(out),
        plots,
        bool(stability),
    )
    summary = json.loads(text)
    r = np.asarray(real, dtype=np.float64).reshape(-1, 5)
    return Sweep(
        omega1=r[:, 0].copy(),
        omega2=r[:, 1].copy(),
        r_l=r[:, 2].copy(),
        r_h=r[:, 3].copy(),
        arc_length=r[:, 4].copy(),
        newton_iterations=np.asarray(its, dtype=np.int64),
        in_contact=np.asarray(contact, dtype=bool),
        contact_points=np.asarray(cpts, dtype=np.int64),
        d_omega_ds=np.asarray(dwds, dtype=np.float64),
        stable=None if st is None else np.asarray(st[0], dtype=bool),
        max_exponent=None if st is None else np.asarray(st[1], dtype=np.float64),
        stability_changes=summary.get("stability_changes"),
        folds=summary["folds"],
        rub_bands=summary["rub_bands"],
        termination=summary["termination"],
        complete=summary["complete"],
        summary=summary,
    )


# ------------------------------------------------------------------ campbell


@dataclass(frozen=True)
class Campbell:
    """The damped Campbell diagram: forward-whirl critical speeds [rad/s]
    excited by the LP (ω = ω1) and the HP unbalance (ω = λ ω1), and the
    full ``campbell.json`` document (``data``: details and mode tracks)."""

    lp_excited: np.ndarray
    hp_excited: np.ndarray
    data: Dict[str, Any] = field(repr=False)


def campbell(rotor: Rotor, to: float = 3500.0) -> Campbell:
    """Campbell diagram for ω1 in [0, ``to``] rad/s (``dualrub campbell``)."""
    data = json.loads(_core.campbell(rotor, float(to)))
    cs = data["critical_speeds"]
    return Campbell(
        lp_excited=np.asarray(cs["lp_excited"], dtype=np.float64),
        hp_excited=np.asarray(cs["hp_excited"], dtype=np.float64),
        data=data,
    )


# ------------------------------------------------------------------ uq / ism

BOUNDS_COLUMNS = (
    "rotor",
    "sample",
    "origin",
    "omega0",
    "alpha",
    "rho_lo",
    "rho_hi",
    "omega_lo",
    "r_lo",
    "omega_hi",
    "r_hi",
    "rho_nominal",
)


def _uncertain_specs(uncertain: Uncertain) -> List[str]:
    if uncertain is None:
        return []
    if isinstance(uncertain, str):
        return [uncertain]
    if isinstance(uncertain, Mapping):
        out = []
        for k, v in uncertain.items():
            out.append(f"{k}={v if isinstance(v, str) else repr(float(v))}")
        return out
    return [str(s) for s in uncertain]


def _spec(case, uncertain, order, seed, origins) -> Dict[str, Any]:
    """Keyword arguments of the _core UQ functions."""
    return dict(
        case=None if case is None else int(case),
        uncertain=_uncertain_specs(uncertain),
        order=None if order is None else int(order),
        seed=int(seed),
        origins=None if origins is None else str(origins),
    )


def _parse_bounds(text: str) -> Dict[str, Dict[str, np.ndarray]]:
    rows = list(csv.reader(io.StringIO(text)))
    header, rows = rows[0], rows[1:]
    out: Dict[str, Dict[str, np.ndarray]] = {}
    for rotor in ("r_h", "r_l"):
        sel = [r for r in rows if r[0] == rotor]
        cols: Dict[str, np.ndarray] = {}
        for j, name in enumerate(header[1:], start=1):
            dtype = np.int64 if name in ("sample", "origin") else np.float64
            cols[name] = np.asarray([(int if dtype is np.int64 else float)(r[j]) for r in sel], dtype=dtype)
        out[rotor] = cols
    return out


class UqResult:
    """Interval bounds of the response curves (``dualrub uq``).

    ``bounds["r_h"]`` / ``bounds["r_l"]``: the columns of ``bounds.csv`` as
    arrays (``sample, origin, omega0, alpha, rho_lo, rho_hi, omega_lo,
    r_lo, omega_hi, r_hi, rho_nominal``); ``info``: ``uq.json``."""

    def __init__(self, run: "_core.UqRun"):
        self._run = run
        self.bounds_csv: str = run.bounds_csv()
        self.bounds: Dict[str, Dict[str, np.ndarray]] = _parse_bounds(self.bounds_csv)
        self.info: Dict[str, Any] = json.loads(run.uq_json())

    def save(self, out: PathLike, plots: bool = True) -> List[str]:
        """Writes ``bounds.csv``, ``uq.json`` (and the plots) into ``out``
        exactly as the CLI does; returns the paths."""
        return self._run.save(os.fspath(out), plots)

    def report(self) -> str:
        """The CLI's text summary."""
        return self._run.report()

    def __repr__(self) -> str:
        return f"UqResult({self.info.get('uncertain')}, order={self.info.get('order')})"


def uq(
    rotor: Rotor,
    case: Optional[int] = None,
    uncertain: Uncertain = None,
    order: Optional[int] = None,
    *,
    seed: int = 0,
    origins: Optional[str] = None,
    out: Optional[PathLike] = None,
    plots: bool = True,
    tol: Optional[float] = 0.1,
    budget: Optional[int] = None,
) -> UqResult:
    """Interval UQ (``dualrub uq``): one of the paper's cases (``case`` 1..9)
    or ``uncertain={"e1": 0.1, "C3": "5%"}`` (β as a fraction or a
    percentage), Chebyshev surrogate of ``order`` (default 4 for ≤ 3
    variables, 3 for more), polar ``origins`` ("paper", "auto" or
    "w0,w1,…"). Adaptive rounds as the CLI's ``--tol`` (percent, default
    0.1) and ``--budget`` (sweeps, default 4x the first round, at least 120); ``tol=None``
    runs one round. With ``out``, writes the CLI's files there."""
    run = _core.uq(rotor, tol=tol, budget=budget, **_spec(case, uncertain, order, seed, origins))
    res = UqResult(run)
    if out is not None:
        res.save(out, plots)
    return res


class IsmResult:
    """The interval scanning method against the surrogate bounds
    (``dualrub ism``): ``info`` is ``ism.json`` (``max_eta_percent``,
    ``max_outside_percent``, counts, timings); ``uq`` the surrogate run."""

    def __init__(self, text: str, uq_result: UqResult):
        self.info: Dict[str, Any] = json.loads(text)
        self.uq = uq_result

    @property
    def max_eta_percent(self) -> Dict[str, Dict[str, float]]:
        """max η (Eq. 53) [%] per rotor (``r_h``, ``r_l``) and bound."""
        return self.info["max_eta_percent"]

    def __repr__(self) -> str:
        return f"IsmResult(samples={self.info['total_samples']}, max_eta_percent={self.max_eta_percent})"


def ism(
    rotor: Rotor,
    case: Optional[int] = None,
    uncertain: Uncertain = None,
    samples: int = 21,
    order: Optional[int] = None,
    *,
    seed: int = 0,
    origins: Optional[str] = None,
    out: Optional[PathLike] = None,
    checkpoint: Optional[PathLike] = None,
    plots: bool = True,
    include_unstable: bool = False,
) -> IsmResult:
    """ISM on the tensor grid of ``samples`` per variable (``dualrub
    ism``), in this process on all cores. Resumable through ``checkpoint``
    (default ``out/ism.checkpoint`` when ``out`` is given, else none).
    With ``out`` writes ``ism.json`` (and the plots) there. The envelope
    and the surrogate bounds are over stable solutions, or over all with
    ``include_unstable`` (``dualrub ism --include-unstable``)."""
    # The ISM follows its surrogate run (the library's `ism::over_stable`).
    res = UqResult(_core.uq(rotor, include_unstable=include_unstable, **_spec(case, uncertain, order, seed, origins)))
    if checkpoint is None and out is not None:
        checkpoint = os.path.join(os.fspath(out), "ism.checkpoint")
    if out is not None:
        os.makedirs(out, exist_ok=True)
    text = _core.ism_run(
        res._run,
        int(samples),
        None if checkpoint is None else os.fspath(checkpoint),
        None if out is None else os.fspath(out),
        plots,
    )
    return IsmResult(text, res)


# ------------------------------------------------------------------ envelope


class Envelope:
    """An interval envelope file for condition monitoring (the firmware's
    format; ``dualrub envelope``)."""

    def __init__(self, inner: "_core.Envelope"):
        self._inner = inner

    @classmethod
    def from_uq(
        cls,
        result: UqResult,
        rotors: str = "both",
        samples: int = 256,
        precision: str = "f64",
    ) -> "Envelope":
        """Rub envelope from the surrogate bounds and healthy band of a UQ
        result (``dualrub envelope export --case N`` for a case run)."""
        return cls(_core.Envelope.from_uq(result._run, rotors, int(samples), precision))

    @classmethod
    def load(cls, path: PathLike) -> "Envelope":
        """Reads an envelope file."""
        return cls(_core.Envelope.load(os.fspath(path)))

    def save(self, path: PathLike) -> int:
        """Writes the file (atomically); returns its size in bytes."""
        return self._inner.save(os.fspath(path))

    def to_bytes(self) -> bytes:
        """The file's bytes."""
        return bytes(self._inner.to_bytes())

    def check(
        self, rotor: str, omega: float, amp: float, delta: Optional[float] = None
    ) -> Dict[str, Any]:
        """Verdict of a measured LP speed ``omega`` [rad/s] and amplitude
        ``amp`` [m] of ``rotor`` ("hp" or "lp"): the CLI's ``envelope check
        --json`` object (``condition``, ``rub``, ``healthy``, …). The HP
        healthy band is clipped at the clearance ``delta`` [m] (default: the
        reference rotor's), so an HP amplitude above it is never healthy."""
        return json.loads(
            self._inner.check(
                rotor, float(omega), float(amp), None if delta is None else float(delta)
            )
        )
