"""Runs are independent: different scenarios flown at once in threads of one process
give exactly (bit for bit) what each gives flown alone. Each path that keeps scratch is flown:
the flexible vehicle's RK4 substeps, the Python step (a plant without its one-call RHS) and the
one-call native step."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from r2m2_pin.run import prepare

pytestmark = pytest.mark.slow  # end-to-end: pytest -m "not slow" skips it

CASES = {
    "flex": ("benchmark-ascent-flex", {"end.time": 3.0}, False),
    "sphere-python": ("dropped-sphere", {"end.time": 12.0}, True),
    "brick": ("tumbling-brick", {"end.time": 8.0}, False),
}


def _fly(name: str):
    scenario, overrides, python_step = CASES[name]
    prepared = prepare(scenario, overrides)
    if python_step:  # the separate calls and integrator.rkmk4_step, as without the extension
        prepared.plant._fast = None
    return prepared.run()


def _same(a, b, name: str) -> None:
    assert a.status == b.status, name
    assert set(a.channels) == set(b.channels), name
    for key, values in a.channels.items():
        np.testing.assert_array_equal(values, b.channels[key], err_msg=f"{name}: {key}")


def test_runs_in_threads_fly_bit_identical_to_serial():
    pair = tuple(CASES)  # the sphere and the brick step the same state size
    serial = {name: _fly(name) for name in pair}
    results: dict = {}
    errors: list = []
    barrier = threading.Barrier(len(pair))

    def worker(name: str) -> None:
        try:
            barrier.wait(timeout=60)
            for _ in range(2):  # twice over, so the two runs overlap whatever their start-up
                results.setdefault(name, []).append(_fly(name))
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(f"{name}: {exc!r}")

    threads = [threading.Thread(target=worker, args=(name,)) for name in pair]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=300)
    assert not any(th.is_alive() for th in threads), "a flight thread hung"
    assert not errors, errors
    for name in pair:
        for result in results[name]:
            _same(serial[name], result, name)
