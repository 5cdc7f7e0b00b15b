"""UQ and ISM on a Dask cluster (``dask.distributed``).

The per-sample sweeps — the collocation sweeps of the surrogate and the
samples^n sweeps of the ISM grid — run as batched tasks on the workers of
any :class:`distributed.Client` (a ``LocalCluster`` on a laptop, Slurm/PBS
through dask-jobqueue, Kubernetes, …); the client does the rest (fit,
bounds, η) and writes the same files as the CLI.

Fault tolerance:

* a worker that dies has its tasks rerun by Dask (its results are just
  data: a sample computed twice is identical);
* only the client writes the checkpoint (the CLI's format and run key),
  one record per sample index: a record whose index is already there is
  dropped, so no sample is counted twice;
* a client that dies loses at most the batches in flight; rerun with the
  same arguments, it reads the checkpoint back and submits only the samples
  without a record (none lost).

The client computes the nominal response once and ships it to the
workers (as bytes, through one small recomputable task that every batch
depends on, so a worker that joins later or replaces a dead one fetches
it like any other input): no worker sweeps the nominal again. Every
batch returns the run key of the nominal it used; the client checks the
key against its own, so workers on other machines cannot silently mix
different runs.

Batches are "guided": each holds a quarter of the remaining samples per
worker thread (at most 16), down to single samples at the end, so that
no worker idles while another finishes a long last batch.
"""

from __future__ import annotations

import math
import os
import time
import uuid
from typing import Any, Dict, List, Optional, Sequence, Tuple

from . import IsmResult, PathLike, Rotor, Uncertain, UqResult, _core, _spec
from .errors import RunError

__all__ = ["ism", "uq"]


def _client(client):
    if client is not None:
        return client
    from distributed import get_client

    return get_client()


def _threads(client) -> int:
    try:
        n = sum(client.nthreads().values())
    except Exception:  # pragma: no cover - a client without workers yet
        n = 0
    return max(1, n)


# Largest automatic batch (samples per task): bounds the work lost when
# the client dies and the tail of the run.
MAX_BATCH = 16


def _batches(items: Sequence[Any], threads: int, batch_size: Optional[int]) -> List[List[Any]]:
    """`items` cut into batches: of `batch_size` each when given, else
    guided (each batch a quarter of the remaining items per worker thread,
    at most MAX_BATCH, at least one): few tasks while there is much to do,
    single samples at the end, where the last batches decide the wall
    time."""
    if batch_size is not None:
        if int(batch_size) < 1:
            raise _core_invalid("batch_size", f"must be >= 1, got {batch_size}")
        size = int(batch_size)
        return [list(items[i : i + size]) for i in range(0, len(items), size)]
    out: List[List[Any]] = []
    i = 0
    while i < len(items):
        size = max(1, min(MAX_BATCH, math.ceil((len(items) - i) / (4 * threads))))
        out.append(list(items[i : i + size]))
        i += size
    return out


def _core_invalid(option: str, message: str):
    from .errors import InvalidInput

    return InvalidInput(f"invalid {option}: {message}")


# Worker-side task functions (module level, so that they pickle by name).


def _nominal(nominal: bytes) -> bytes:
    return nominal


async def _warm() -> None:
    """Loads the extension module in a worker process (a coroutine:
    ``client.run(..., wait=False)`` takes only those)."""
    from . import _core  # noqa: F401


def _uq_batch(rotor: Rotor, auto: bool, gammas: List[List[float]], nominal: bytes, spec: Dict[str, Any]) -> Tuple[str, List[List[float]]]:
    return _core.sample_payloads(rotor, auto, gammas, nominal, **spec)


def _ism_batch(rotor: Rotor, auto: bool, samples: int, indices: List[int], nominal: bytes, spec: Dict[str, Any]) -> Tuple[str, List[Tuple[int, List[float]]]]:
    return _core.ism_records(rotor, auto, samples, indices, nominal, **spec)


def _ship(client, nominal: bytes, tag: str):
    """The nominal bytes as the future every batch depends on: a task (not
    scattered data), so that Dask recomputes it from its spec if every
    worker holding it dies."""
    return client.submit(_nominal, nominal, pure=False, key=f"dualrub-nominal-{tag}")


def _surrogate(
    client,
    rotor: Rotor,
    spec: Dict[str, Any],
    batch_size: Optional[int],
    include_unstable: bool = False,
    tol: Optional[float] = None,
    budget: Optional[int] = None,
) -> "_core.UqRun":
    tag = uuid.uuid4().hex[:8]
    # The workers load the extension while the client sweeps the nominal.
    client.run(_warm, wait=False)

    def sweeper(auto: bool, key: str, gammas: List[List[float]], nominal: bytes) -> List[List[float]]:
        nom = _ship(client, nominal, f"uq-{tag}")
        futures = [
            client.submit(_uq_batch, rotor, auto, b, nom, spec, pure=False, key=f"dualrub-uq-{tag}-{i}")
            for i, b in enumerate(_batches(gammas, _threads(client), batch_size))
        ]
        payloads: List[List[float]] = []
        for wkey, part in client.gather(futures):
            if wkey != key:
                raise RunError("a worker computed a different nominal response (run key mismatch): are all workers on the same dualrub version?")
            payloads.extend(part)
        return payloads

    return _core.uq_with(rotor, sweeper, include_unstable=include_unstable, tol=tol, budget=budget, **spec)


def uq(
    rotor: Rotor,
    case: Optional[int] = None,
    uncertain: Uncertain = None,
    order: Optional[int] = None,
    *,
    client=None,
    out: Optional[PathLike] = None,
    seed: int = 0,
    origins: Optional[str] = None,
    plots: bool = True,
    batch_size: Optional[int] = None,
    tol: Optional[float] = 0.1,
    budget: Optional[int] = None,
) -> UqResult:
    """Interval UQ (as :func:`dualrub.uq` and ``dualrub uq``, adaptive
    rounds with ``tol`` and ``budget`` as there) with the
    collocation sweeps on the Dask ``client``'s workers (default: the
    current client). With ``out``, writes ``bounds.csv``, ``uq.json`` (and
    the plots) there, identical to the CLI's."""
    client = _client(client)
    spec = _spec(case, uncertain, order, seed, origins)
    res = UqResult(_surrogate(client, rotor, spec, batch_size, tol=tol, budget=budget))
    if out is not None:
        res.save(out, plots)
    return res


def ism(
    rotor: Rotor,
    case: Optional[int] = None,
    uncertain: Uncertain = None,
    samples: int = 21,
    order: Optional[int] = None,
    *,
    client=None,
    out: PathLike = "out",
    checkpoint: Optional[PathLike] = None,
    seed: int = 0,
    origins: Optional[str] = None,
    plots: bool = True,
    batch_size: Optional[int] = None,
    include_unstable: bool = False,
) -> IsmResult:
    """ISM on the tensor grid of ``samples`` per variable (as ``dualrub
    ism``) with the sample sweeps as batched tasks on the Dask ``client``'s
    workers (the surrogate's collocation sweeps too).

    Writes ``ism.json`` (and the plots) into ``out`` and the checkpoint to
    ``checkpoint`` (default ``out/ism.checkpoint``, the CLI's format: a CLI
    run can resume a distributed one and vice versa). ``ism.json`` equals the
    CLI's except for the counts and timings (``computed``, ``resumed``,
    ``ism_elapsed_s``, ``surrogate_elapsed_s``) and ``checkpoint``. Over
    stable solutions, or over all with ``include_unstable`` (``dualrub ism
    --include-unstable``)."""
    t0 = time.perf_counter()
    client = _client(client)
    spec = _spec(case, uncertain, order, seed, origins)
    # The ISM follows its surrogate run (the library's `ism::over_stable`;
    # the workers learn it from the shipped nominal).
    run = _surrogate(client, rotor, spec, batch_size, include_unstable=include_unstable)
    res = UqResult(run)
    key, total = _core.ism_key(run, int(samples))
    auto = run.auto_origins()
    out = os.fspath(out)
    os.makedirs(out, exist_ok=True)
    path = os.fspath(checkpoint) if checkpoint is not None else os.path.join(out, "ism.checkpoint")
    ck = _core.IsmCheckpoint(path, key)
    computed = 0
    try:
        done = set(ck.done())
        resumed = len(done)
        todo = [i for i in range(total) if i not in done]
        tag = uuid.uuid4().hex[:8]
        nom = _ship(client, _core.nominal_bytes(run), f"ism-{tag}")
        futures = [
            client.submit(_ism_batch, rotor, auto, int(samples), b, nom, spec, pure=False, key=f"dualrub-ism-{tag}-{b[0]}")
            for b in _batches(todo, _threads(client), batch_size)
        ]
        from distributed import as_completed

        for fut in as_completed(futures):
            wkey, records = fut.result()
            if wkey != key:
                raise RunError("a worker computed a different ISM run (run key mismatch): are all workers on the same dualrub version?")
            for index, payload in records:
                if ck.append(index, payload):
                    computed += 1
            fut.release()
    finally:
        ck.close()
    text = _core.ism_run(
        run,
        int(samples),
        path,
        out,
        plots,
        0,
        (computed, resumed, time.perf_counter() - t0),
    )
    if not text:
        raise RunError(f"checkpoint `{path}`: the grid is incomplete after the run")
    return IsmResult(text, res)
