"""The batch peers of ``benches/batch_peers.py`` against ``simulate_batch``: an independent
check of usvcore's batch (the peers share no code with the core; numba and JAX only when
installed) on a few runs that differ in initial pose and gains, over half a second ending in a
shorter last step. No timing here: the bench times them."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

BENCHES = Path(__file__).resolve().parents[1] / "benches"
if not (BENCHES / "batch_peers.py").is_file():  # a test run without the source tree's benches/
    pytest.skip("benches/batch_peers.py is not beside tests/", allow_module_level=True)
sys.path.insert(0, str(BENCHES))

import batch_peers  # noqa: E402

T_FINAL = 0.5004  # 500 steps of 1 ms and a last one of 0.4 ms


@pytest.fixture(scope="module")
def batch() -> batch_peers.Batch:
    return batch_peers.make_batch(4, t_final=T_FINAL, seed=7)


@pytest.fixture(scope="module")
def reference(batch: batch_peers.Batch) -> np.ndarray:
    return batch_peers.usvcore_batch(batch_peers.scenarios(batch), threads=2)


def test_the_runs_differ(batch: batch_peers.Batch, reference: np.ndarray) -> None:
    assert batch.n_steps == 501
    assert len({tuple(row) for row in batch.x0}) == batch.n_runs
    assert len({tuple(row) for row in batch.k}) == batch.n_runs
    assert np.all(np.isfinite(reference)) and np.all(reference > 0.0)
    assert len({tuple(row) for row in reference}) == batch.n_runs


def test_the_numpy_peer_agrees_with_simulate_batch(
    batch: batch_peers.Batch, reference: np.ndarray
) -> None:
    assert batch_peers.rel_diff(batch_peers.numpy_batch(batch), reference) <= batch_peers.RTOL


@pytest.mark.parametrize("inline", [False, True], ids=["sampled-once", "per-run-and-stage"])
def test_the_numba_prange_peer_agrees_with_simulate_batch(
    batch: batch_peers.Batch, reference: np.ndarray, inline: bool
) -> None:
    pytest.importorskip("numba")
    miac = batch_peers.numba_batch(batch, inline=inline)  # numba's default threads
    assert batch_peers.rel_diff(miac, reference) <= batch_peers.RTOL


def test_the_jax_peer_agrees_with_simulate_batch(
    batch: batch_peers.Batch, reference: np.ndarray
) -> None:
    pytest.importorskip("jax")
    assert batch_peers.rel_diff(batch_peers.jax_batch(batch), reference) <= batch_peers.RTOL
