"""Python results equal the CLI's outputs for the same input.

The CLI is a separate process reading the same Rust library, so the
comparison checks the bindings (argument passing, conversions, numpy
arrays, file writing). Tolerance: exact (bitwise) equality everywhere: both
run the same code on the same inputs and every float crosses the boundary
either as a binary f64 or as shortest round-trip text, so any difference
is a bug (the issue allows 1e-12 relative; we do not need it)."""

import csv
import io
import json

import numpy as np
import pytest

import dualrub
from conftest import ISM_SAMPLES, run_cli, strip

REF = dualrub.Rotor.reference()


@pytest.mark.parametrize("omega", [0.0, 500.0, 880.0, 1100.0, 1500.0])
def test_solve_equals_cli_json(omega):
    cli = json.loads(run_cli("solve", "--omega", omega, "--json").stdout)
    s = dualrub.solve(REF, omega)
    assert s.record == cli
    assert (s.r_h, s.r_l, s.converged, s.iterations) == (cli["r_h"], cli["r_l"], cli["converged"], cli["iterations"])
    # The harmonic set: 31 harmonics |k1| + |k2| <= 5, constant first.
    assert s.harmonics.shape == (31, 2) and tuple(s.harmonics[0]) == (0, 0)
    assert np.all(np.abs(s.harmonics).sum(axis=1) <= 5)
    assert s.coefficients.shape == (8, 61)


def test_solve_coefficients_reproduce_amplitude():
    # Independent check of the coefficient layout: r_h = max over the torus
    # of |x_h + i y_h| (Eq. 26), evaluated here from the returned
    # coefficients on a fine torus grid. The library refines its maximum by
    # Newton, the grid max here is below it by O(h^2): 128 x 128 grid,
    # tolerance 1e-4 relative.
    s = dualrub.solve(REF, 1100.0)
    k = s.harmonics[1:]
    t1, t2 = np.meshgrid(np.linspace(0, 2 * np.pi, 128, endpoint=False), np.linspace(0, 2 * np.pi, 128, endpoint=False))
    def dof(d):
        c = s.coefficients[d]
        ph = k[:, 0, None, None] * t1 + k[:, 1, None, None] * t2
        return c[0] + np.sum(c[1::2, None, None] * np.cos(ph) + c[2::2, None, None] * np.sin(ph), axis=0)
    r = np.hypot(dof(4), dof(5)).max()
    assert r == pytest.approx(s.r_h, rel=1e-4)
    assert r <= s.r_h * (1 + 1e-12)


def _csv_columns(text):
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], rows[1:]


def test_sweep_equals_cli_csv_and_json(tmp_path):
    run_cli("sweep", "--out", tmp_path / "cli", "--no-plots")
    s = dualrub.sweep(REF, 0.0, 1500.0, out=tmp_path / "py", plots=False)
    header, rows = _csv_columns((tmp_path / "cli" / "sweep.csv").read_text())
    assert len(rows) == len(s.omega1)
    for j, name in enumerate(header):
        col = getattr(s, name)
        if name in ("in_contact", "stable"):
            want = np.array([r[j] == "true" for r in rows])
        elif name in ("newton_iterations", "contact_points"):
            want = np.array([int(r[j]) for r in rows])
        else:
            want = np.array([float(r[j]) for r in rows])
        assert np.array_equal(col, want), name
    cli = json.loads((tmp_path / "cli" / "sweep.json").read_text())
    assert strip(s.summary) == strip(cli)
    assert s.folds == cli["folds"] and s.rub_bands == cli["rub_bands"]
    # The files written from Python are the CLI's.
    assert (tmp_path / "py" / "sweep.csv").read_text() == (tmp_path / "cli" / "sweep.csv").read_text()
    assert strip(json.loads((tmp_path / "py" / "sweep.json").read_text())) == strip(cli)


def test_campbell_equals_cli(tmp_path):
    run_cli("campbell", "--to", "3500", "--out", tmp_path)
    cli = json.loads((tmp_path / "campbell.json").read_text())
    c = dualrub.campbell(REF, 3500.0)
    assert c.data == cli
    assert list(c.lp_excited) == cli["critical_speeds"]["lp_excited"]
    assert list(c.hp_excited) == cli["critical_speeds"]["hp_excited"]


def test_uq_case2_equals_cli(tmp_path, cli_uq_case2):
    u = dualrub.uq(REF, case=2, budget=40, out=tmp_path, plots=False)
    cli_csv = (cli_uq_case2 / "bounds.csv").read_text()
    assert u.bounds_csv == cli_csv
    assert (tmp_path / "bounds.csv").read_text() == cli_csv
    header, rows = _csv_columns(cli_csv)
    rh = [r for r in rows if r[0] == "r_h"]
    for j, name in enumerate(header[1:], start=1):
        assert np.array_equal(u.bounds["r_h"][name], np.array([float(r[j]) for r in rh])), name
    assert strip(u.info) == strip(json.loads((cli_uq_case2 / "uq.json").read_text()))


def test_uq_uncertain_dict_equals_cli(tmp_path):
    run_cli("uq", "--uncertain", "e2=10%", "--order", "3", "--budget", "32", "--out", tmp_path, "--no-plots")
    u = dualrub.uq(REF, uncertain={"e2": "10%"}, order=3, budget=32)
    assert u.bounds_csv == (tmp_path / "bounds.csv").read_text()


def test_ism_case2_equals_cli(tmp_path, cli_ism_case2):
    r = dualrub.ism(REF, case=2, samples=ISM_SAMPLES, out=tmp_path, plots=False)
    drop = ("checkpoint",)
    assert strip(r.info, drop) == strip(cli_ism_case2, drop)
    assert r.info["computed"] == ISM_SAMPLES and r.info["resumed"] == 0


def test_envelope_from_uq_equals_cli_export_and_check(tmp_path):
    f = tmp_path / "cli.bin"
    run_cli("envelope", "export", "--case", "2", "-o", f)
    # `envelope export --case` runs one UQ round (no --tol), as tol=None.
    env = dualrub.Envelope.from_uq(dualrub.uq(REF, case=2, tol=None))
    n = env.save(tmp_path / "py.bin")
    assert (tmp_path / "py.bin").read_bytes() == f.read_bytes() == env.to_bytes()
    assert n == f.stat().st_size
    back = dualrub.Envelope.load(f)
    for rotor, omega, amp in [("hp", 1080.0, 3.0e-4), ("hp", 300.0, 1e-5), ("lp", 1080.0, 3.5e-4), ("hp", 1e4, 1e-4)]:
        cli = json.loads(run_cli("envelope", "check", f, "--rotor", rotor, "--omega", omega, "--amp", amp, "--json").stdout)
        assert env.check(rotor, omega, amp) == cli == back.check(rotor, omega, amp)
