"""Type stubs of the extension module ``dualrub._core`` (PyO3). Use the
wrappers in :mod:`dualrub` and :mod:`dualrub.distributed`; these are the
raw bindings (plain lists and JSON text)."""

from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

class Rotor:
    """A validated rotor model; parameters keyed as in the ``[rotor]``
    table of ``host/data/rotor.toml`` (``e1``, ``C3``, ``Kc``, ``delta``,
    ``lam``, …). ``Rotor(**params)`` is the reference rotor with ``params``
    replaced; invalid values raise :class:`dualrub.InvalidInput` with the
    parameter-file parser's message."""

    def __init__(self, **params: Any) -> None: ...
    @staticmethod
    def reference() -> "Rotor":
        """The built-in reference rotor."""
    @staticmethod
    def from_toml(path: str) -> "Rotor":
        """Reads a parameter file (every key required)."""
    @staticmethod
    def from_toml_str(text: str) -> "Rotor":
        """Parses parameter-file text."""
    def params(self) -> Dict[str, float]:
        """The parameters."""
    def to_toml(self) -> str:
        """Parameter-file text (exact round trip)."""
    def __eq__(self, other: object) -> bool: ...

class UqRun:
    """A finished surrogate UQ run."""

    def bounds_csv(self) -> str: ...
    def uq_json(self) -> str: ...
    def report(self) -> str: ...
    def save(self, out: str, plots: bool = True) -> List[str]: ...
    def nominal_rho(self) -> Tuple[List[float], List[float]]: ...
    def points(self) -> List[List[float]]: ...
    def auto_origins(self) -> bool: ...

class IsmCheckpoint:
    """The CLI's checkpoint file, appended by the client only,
    deduplicated by sample index."""

    path: str
    def __init__(self, path: str, key: str) -> None: ...
    def done(self) -> List[int]: ...
    def append(self, index: int, payload: Sequence[float]) -> bool: ...
    def close(self) -> None: ...

class Envelope:
    """An envelope file (see :class:`dualrub.Envelope`)."""

    @staticmethod
    def from_uq(uq: UqRun, rotors: str = "both", samples: int = 256, precision: str = "f64") -> "Envelope": ...
    @staticmethod
    def load(path: str) -> "Envelope": ...
    def save(self, path: str) -> int: ...
    def to_bytes(self) -> List[int]: ...
    def check(self, rotor: str, omega: float, amp: float, delta: Optional[float] = None) -> str: ...

def solve(rotor: Rotor, omega1: float, max_iterations: int = 50) -> Tuple[str, List[Tuple[int, int]], List[List[float]]]: ...
def sweep(
    rotor: Rotor,
    start: float = 0.0,
    stop: float = 1500.0,
    out: Optional[str] = None,
    plots: bool = True,
    stability: bool = True,
) -> Tuple[
    str,
    Tuple[
        List[List[float]],
        List[int],
        List[bool],
        List[int],
        List[float],
        Optional[Tuple[List[bool], List[float]]],
    ],
]: ...
def campbell(rotor: Rotor, to: float = 3500.0) -> str: ...
def uq(
    rotor: Rotor,
    case: Optional[int] = None,
    uncertain: Sequence[str] = ...,
    order: Optional[int] = None,
    seed: int = 0,
    origins: Optional[str] = None,
    include_unstable: bool = False,
    tol: Optional[float] = None,
    budget: Optional[int] = None,
) -> UqRun: ...
def uq_with(
    rotor: Rotor,
    sweeper: Callable[[bool, str, List[List[float]], bytes], List[List[float]]],
    case: Optional[int] = None,
    uncertain: Sequence[str] = ...,
    order: Optional[int] = None,
    seed: int = 0,
    origins: Optional[str] = None,
    include_unstable: bool = False,
    tol: Optional[float] = None,
    budget: Optional[int] = None,
) -> UqRun: ...
def sample_payloads(
    rotor: Rotor,
    auto: bool,
    gammas: Sequence[Sequence[float]],
    nominal: Optional[bytes] = None,
    case: Optional[int] = None,
    uncertain: Sequence[str] = ...,
    order: Optional[int] = None,
    seed: int = 0,
    origins: Optional[str] = None,
) -> Tuple[str, List[List[float]]]: ...
def ism_key(uq: UqRun, samples: int) -> Tuple[str, int]: ...
def nominal_bytes(uq: UqRun) -> bytes: ...
def ism_records(
    rotor: Rotor,
    auto: bool,
    samples: int,
    indices: Sequence[int],
    nominal: Optional[bytes] = None,
    case: Optional[int] = None,
    uncertain: Sequence[str] = ...,
    order: Optional[int] = None,
    seed: int = 0,
    origins: Optional[str] = None,
) -> Tuple[str, List[Tuple[int, List[float]]]]: ...
def ism_run(
    uq: UqRun,
    samples: int = 21,
    checkpoint: Optional[str] = None,
    out: Optional[str] = None,
    plots: bool = True,
    max_new: Optional[int] = None,
    counts: Optional[Tuple[int, int, float]] = None,
) -> str: ...
