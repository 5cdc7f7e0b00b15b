"""Packaging properties: abi3 extension, the GIL released while Rust
computes, Rotor round trips (pickle, TOML) used to ship rotors to Dask
workers."""

import pickle
import threading
import time

import dualrub
from conftest import REPO


def test_extension_is_abi3():
    assert dualrub._core.__file__.endswith(".abi3.so"), dualrub._core.__file__


def test_gil_released_during_computation():
    # While a UQ run (~1 s of Rust) runs in another thread, this thread
    # keeps executing Python bytecode: impossible if the call held the GIL.
    done = threading.Event()
    t = threading.Thread(target=lambda: (dualrub.uq(dualrub.Rotor.reference(), case=2, budget=40), done.set()))
    count = 0
    t.start()
    time.sleep(0.05)
    t0 = time.perf_counter()
    while not done.is_set():
        count += 1
    elapsed = time.perf_counter() - t0
    t.join()
    # ~1e6 iterations per second of a free GIL on this machine; the bound
    # only needs to exclude "blocked for the whole call".
    assert elapsed > 0.2 and count > 10_000, (elapsed, count)


def test_rotor_round_trips():
    r = dualrub.Rotor(e1=4.4e-5, lam=1.25)
    assert pickle.loads(pickle.dumps(r)) == r
    assert dualrub.Rotor.from_toml_str(r.to_toml()) == r
    assert r.params()["e1"] == 4.4e-5 and r.params()["lam"] == 1.25
    ref = dualrub.Rotor.from_toml(REPO / "host" / "data" / "rotor.toml")
    assert ref == dualrub.Rotor.reference() == dualrub.Rotor()
    assert repr(ref) == "Rotor.reference()"
