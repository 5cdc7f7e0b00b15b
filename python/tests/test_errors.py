"""Bad input from Python raises the CLI's errors (same message), as
dualrub.InvalidInput, and never crashes the interpreter."""

import json
import math
import random

import pytest

import dualrub
from conftest import run_cli

FIELDS = list(dualrub.Rotor.reference().params().keys())


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(v)


def _random_params(rng):
    ref = dualrub.Rotor.reference().params()
    d = {}
    for _ in range(rng.randint(1, 3)):
        roll = rng.random()
        if roll < 0.08:
            key = rng.choice(FIELDS).upper() if rng.random() < 0.5 else rng.choice(["foo", "omega", "Lambda", "e3"])
        else:
            key = rng.choice(FIELDS)
        kind = rng.random()
        if kind < 0.45:
            v = ref.get(key, 1.0) * rng.choice([-1.0, 0.0, 0.5, 1.0, 1.01, 2.0, 1e3, 1e-3, 1e300])
        elif kind < 0.6:
            v = rng.choice([math.nan, math.inf, -math.inf, -0.0, 5e-324])
        elif kind < 0.72:
            v = rng.choice([0, 1, -3, 7, 10**6])
        elif kind < 0.84:
            v = rng.choice(["1.0", "x", "", "1e-3"])
        elif kind < 0.92:
            v = rng.choice([True, False])
        else:
            v = rng.choice([[1.0], []])
        d[key] = v
    return d


def _toml_file(path, params):
    ref = dualrub.Rotor.reference().params()
    lines = ["[rotor]"]
    for k, v in ref.items():
        if k not in params:
            lines.append(f"{k} = {_toml_value(v)}")
    for k, v in params.items():
        lines.append(f"{k} = {_toml_value(v)}")
    path.write_text("\n".join(lines) + "\n")


def test_fuzz_rotor_params_match_cli(tmp_path):
    """300 random parameter dicts: Rotor(**d) and a parameter file with the
    same values must agree: both valid (equal parameters), or both rejected
    with the same message (the CLI adds the file name in front)."""
    rng = random.Random(16)
    f = tmp_path / "p.toml"
    rejected = accepted = 0
    for _ in range(300):
        d = _random_params(rng)
        _toml_file(f, d)
        r = run_cli("solve", "--omega", "100", "--params", f, "--json", check=False)
        try:
            rotor = dualrub.Rotor(**d)
        except dualrub.InvalidInput as e:
            rejected += 1
            assert r.returncode != 0, (d, str(e))
            assert str(e) in r.stderr, (d, str(e), r.stderr)
            continue
        accepted += 1
        # Valid parameters: the solve itself may still fail (e.g. a
        # singular linear part): as a RunError with the CLI's message, or as
        # a non-converged record equal to the CLI's JSON (exit 1 there).
        try:
            s = dualrub.solve(rotor, 100.0)
        except dualrub.RunError as e:
            assert r.returncode != 0 and str(e) in r.stderr, (d, str(e), r.stderr)
            continue
        assert s.record == json.loads(r.stdout), (d, r.stdout)
        assert (r.returncode == 0) == s.converged
    assert rejected > 50 and accepted > 20, (rejected, accepted)


def test_unrepresentable_values_raise_not_crash():
    for v in [None, object(), {"a": 1}, (1, 2), 10**400, complex(1, 1)]:
        with pytest.raises(dualrub.InvalidInput, match="e1"):
            dualrub.Rotor(e1=v)


@pytest.mark.parametrize(
    "call, argv, msg",
    [
        (lambda: dualrub.solve(dualrub.Rotor.reference(), -1.0), ["solve", "--omega", "-1"], "omega must be finite and in [0, 100000] rad/s, got -1"),
        (lambda: dualrub.solve(dualrub.Rotor.reference(), float("nan")), ["solve", "--omega", "NaN"], "the speed must be finite"),
        (lambda: dualrub.sweep(dualrub.Rotor.reference(), 100.0, 50.0), ["sweep", "--from", "100", "--to", "50", "--no-plots", "--out", "/nonexistent-dir/x"], None),
        (lambda: dualrub.campbell(dualrub.Rotor.reference(), -5.0), ["campbell", "--to", "-5"], None),
        (lambda: dualrub.uq(dualrub.Rotor.reference(), case=10), ["uq", "--case", "10", "--no-plots", "--out", "/nonexistent-dir/x"], "the cases are numbered 1 to 9, got 10"),
        (lambda: dualrub.uq(dualrub.Rotor.reference(), uncertain={"e1": "200%"}), ["uq", "--uncertain", "e1=200%", "--out", "/nonexistent-dir/x"], "relative half-width"),
        (lambda: dualrub.uq(dualrub.Rotor.reference(), uncertain={"E1": 0.1}), ["uq", "--uncertain", "E1=0.1", "--out", "/nonexistent-dir/x"], "did you mean `e1`"),
        (lambda: dualrub.uq(dualrub.Rotor.reference(), uncertain={"Jdl": 0.1}), ["uq", "--uncertain", "Jdl=0.1", "--out", "/nonexistent-dir/x"], "cannot be uncertain"),
        (lambda: dualrub.uq(dualrub.Rotor.reference(), case=2, order=0), ["uq", "--case", "2", "--order", "0", "--out", "/nonexistent-dir/x"], "order must be in 1..=8"),
        (lambda: dualrub.uq(dualrub.Rotor.reference(), case=2, origins="zzz"), ["uq", "--case", "2", "--origins", "zzz", "--out", "/nonexistent-dir/x"], "expected paper, auto"),
        (lambda: dualrub.ism(dualrub.Rotor.reference(), case=2, samples=1), ["ism", "--case", "2", "--samples", "1", "--out", "/nonexistent-dir/x"], "samples per variable must be in 2..=1001, got 1"),
        (lambda: dualrub.Rotor.from_toml("/nonexistent/rotor.toml"), ["solve", "--omega", "1", "--params", "/nonexistent/rotor.toml"], "cannot read `/nonexistent/rotor.toml`"),
    ],
)
def test_option_errors_match_cli(call, argv, msg):
    with pytest.raises(dualrub.InvalidInput) as e:
        call()
    text = str(e.value)
    r = run_cli(*argv, check=False)
    assert r.returncode != 0
    # The CLI (clap or the library) prints the same core message.
    core = text.split(": ", 1)[1] if text.startswith("invalid ") else text
    assert core in r.stderr, (text, r.stderr)
    if msg is not None:
        assert msg in text
