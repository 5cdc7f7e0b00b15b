"""dualrub.distributed on a real LocalCluster (2 worker processes, TCP on
loopback) against the CLI: equal results, worker death, client death."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")

import dualrub
import dualrub.distributed as dd
from ckpt import record_indices
from conftest import ISM_SAMPLES, run_cli, strip

REF = dualrub.Rotor.reference()
HERE = Path(__file__).resolve().parent
# Counts, timings and the checkpoint path differ between runs by design.
DROP = ("checkpoint", "computed", "resumed")


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as cluster, Client(cluster) as c:
        assert c.scheduler.address.startswith("tcp://127.0.0.1:")
        assert len(c.scheduler_info()["workers"]) == 2
        yield c


def _once_each(path, total):
    idx = record_indices(path)
    c = Counter(idx)
    assert sorted(c) == list(range(total)), "a sample is missing"
    assert max(c.values()) == 1, "a sample is recorded twice"


def test_distributed_uq_case2_equals_cli(client, tmp_path, cli_uq_case2):
    u = dd.uq(REF, case=2, budget=40, client=client, out=tmp_path, plots=False)
    assert (tmp_path / "bounds.csv").read_text() == (cli_uq_case2 / "bounds.csv").read_text()
    assert strip(u.info) == strip(json.loads((cli_uq_case2 / "uq.json").read_text()))


def test_distributed_ism_case2_equals_cli(client, tmp_path, cli_ism_case2):
    r = dd.ism(REF, case=2, samples=ISM_SAMPLES, client=client, out=tmp_path, plots=False)
    on_disk = json.loads((tmp_path / "ism.json").read_text())
    assert on_disk == r.info
    assert strip(r.info, DROP) == strip(cli_ism_case2, DROP)
    assert r.info["computed"] == ISM_SAMPLES and r.info["resumed"] == 0
    _once_each(tmp_path / "ism.checkpoint", ISM_SAMPLES)


def test_worker_killed_mid_run(client, tmp_path, cli_ism_case2):
    """SIGKILL one worker process while it runs ISM tasks: Dask reruns
    them (the nanny restarts the worker), the result equals the CLI's and
    the checkpoint holds every sample exactly once."""
    pids = client.run(os.getpid)
    result = {}

    def run():
        try:
            result["r"] = dd.ism(REF, case=2, samples=ISM_SAMPLES, client=client, out=tmp_path, plots=False, batch_size=1)
        except BaseException as e:  # reported below
            result["e"] = e

    t = threading.Thread(target=run)
    t.start()
    ck = tmp_path / "ism.checkpoint"
    victim = None
    deadline = time.time() + 120
    while victim is None and time.time() < deadline and t.is_alive():
        if ck.exists() and len(record_indices(ck)) >= 2:
            busy = [w for w, keys in client.processing().items() if any("dualrub-ism" in k for k in keys)]
            if busy:
                victim = busy[0]
                os.kill(pids[victim], signal.SIGKILL)
        time.sleep(0.01)
    t.join(300)
    assert victim is not None, "the run ended before a worker could be killed"
    assert "e" not in result, result.get("e")
    done_at_kill = result["r"].info
    assert strip(done_at_kill, DROP) == strip(cli_ism_case2, DROP)
    assert done_at_kill["computed"] == ISM_SAMPLES
    _once_each(ck, ISM_SAMPLES)
    # The killed worker was replaced by its nanny.
    deadline = time.time() + 60
    while len(client.scheduler_info()["workers"]) < 2 and time.time() < deadline:
        time.sleep(0.2)
    assert victim not in client.scheduler_info()["workers"]


def test_client_killed_and_rerun_resumes(tmp_path, cli_ism_case2):
    """SIGKILL the client process (and its cluster) mid-run, rerun it: it
    resumes from the checkpoint (only the missing samples are computed) and
    the result equals the CLI's, every sample recorded once."""
    out = tmp_path / "out"
    ck = out / "ism.checkpoint"
    cmd = [sys.executable, str(HERE / "dist_driver.py"), str(out)]
    p = subprocess.Popen(cmd, cwd=HERE, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.time() + 180
        while time.time() < deadline and p.poll() is None:
            if ck.exists() and len(record_indices(ck)) >= 4:
                break
            time.sleep(0.01)
        assert p.poll() is None, "the run ended before it could be killed"
        os.killpg(p.pid, signal.SIGKILL)
    finally:
        p.wait(60)
    before = record_indices(ck)
    assert 4 <= len(before) < ISM_SAMPLES, len(before)
    assert not (out / "ism.json").exists()
    r = subprocess.run(cmd, cwd=HERE, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    info = json.loads((out / "ism.json").read_text())
    assert info["resumed"] == len(before)
    assert info["computed"] == ISM_SAMPLES - len(before)
    assert strip(info, DROP) == strip(cli_ism_case2, DROP)
    _once_each(ck, ISM_SAMPLES)


def test_guided_batches_cover_every_sample_once():
    """The automatic batches hold every sample exactly once, in order, never
    more than MAX_BATCH, shrinking to single samples at the end (the tail
    of the run); a fixed batch_size cuts equal batches; batch_size < 1 is
    the caller's error."""
    for n in (0, 1, 7, 10, 21, 343, 5000):
        for threads in (1, 2, 256):
            b = dd._batches(list(range(n)), threads, None)
            assert [i for x in b for i in x] == list(range(n))
            sizes = [len(x) for x in b]
            assert all(1 <= s <= dd.MAX_BATCH for s in sizes)
            assert sizes == sorted(sizes, reverse=True)
            if n:
                assert sizes[-1] == 1
    assert [len(x) for x in dd._batches(list(range(10)), 2, 3)] == [3, 3, 3, 1]
    with pytest.raises(dualrub.errors.InvalidInput, match="batch_size"):
        dd._batches([0], 1, 0)


def test_malformed_nominal_bytes_raise_not_crash():
    """Nominal bytes that are not the client's encoding (a version mismatch,
    a truncated transfer) raise RunError naming them, before any sweep."""
    import struct

    from dualrub import _core, _spec

    spec = _spec(2, None, None, 0, None)
    tag = struct.pack("<d", float(0x5D0A0001))
    for junk in (b"", b"\x00" * 7, b"\x00" * 8, tag, tag + struct.pack("<d", 7.0), tag + b"\xff" * 800):
        with pytest.raises(dualrub.errors.RunError, match="malformed nominal bytes"):
            _core.ism_records(REF, False, 21, [0], junk, **spec)
        with pytest.raises(dualrub.errors.RunError, match="malformed nominal bytes"):
            _core.sample_payloads(REF, False, [[0.0]], junk, **spec)
