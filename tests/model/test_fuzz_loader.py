"""Fuzzing the problem-file loader: any bytes give a Problem or a ProblemError, nothing else.

The default run is bounded (a few hundred examples); ``HYPOTHESIS_PROFILE=long``
runs thousands (see docs/testing.md).
"""

from __future__ import annotations

import json

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hexdesign
from hexdesign.model.errors import ProblemError

VALID = (
    b"legs:\n  - {alpha: 0, beta: 10, rho_min: 1, rho_max: 2}\n"
    b"trajectories:\n  - path: [[0, 0, 1.5]]\n"
)


def _load_bytes(tmp_path, data: bytes) -> None:
    path = tmp_path / "fuzz.yaml"
    path.write_bytes(data)
    try:
        problem = hexdesign.load_problem(path)
    except ProblemError as exc:
        text = str(exc)
        assert ("fuzz.yaml" in text and "\n" not in text.strip()[:200]) or len(text) < 2000
    else:
        assert len(problem.legs) >= 1 and len(problem.trajectories) >= 1


@settings(max_examples=300, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.binary(max_size=400))
def test_random_bytes(tmp_path, data):
    _load_bytes(tmp_path, data)


@settings(max_examples=300, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.binary(max_size=60), st.integers(0, len(VALID)))
def test_mutated_valid_file(tmp_path, junk, at):
    _load_bytes(tmp_path, VALID[:at] + junk + VALID[at:])


json_values = st.recursive(
    st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=20,
)
keys = st.sampled_from(
    ["legs", "trajectories", "joints", "window", "euler", "interference", "name", "alpha", "path"]
)


@settings(max_examples=300, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.dictionaries(keys, json_values, max_size=6), st.booleans())
def test_random_structures(tmp_path, data, as_json):
    text = json.dumps(data, allow_nan=True) if as_json else yaml.safe_dump(data)
    _load_bytes(tmp_path, text.encode())
