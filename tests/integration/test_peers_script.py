"""benchmarks/peers.py keeps working: its r2m2-pin case (the peers themselves are an optional
extra, never needed here) flies the 138 t vertical ascent to 112 s."""

from __future__ import annotations

import importlib.util

import pytest

from ..conftest import ROOT


def test_the_peer_benchmarks_r2m2_case_flies():
    spec = importlib.util.spec_from_file_location("peers", ROOT / "benchmarks" / "peers.py")
    peers = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(peers)
    for method in ("adaptive", "rk4"):  # DOP853 against the peers, and the fixed step
        build, gained = peers.r2m2_case(method)
        prepared = build()
        assert prepared.config.method == method
        mass = prepared.plant.vm.centroidal(prepared.plant.vm.neutral()).mass
        assert mass == pytest.approx(138000.0)
        wall, height = peers.run_r2m2(build, gained)
        # RocketPy 1.13.0 and JSBSim 1.3.3 give 110.310 and 110.276 km (benchmarks/peers.py)
        assert height == pytest.approx(110.31e3, abs=50.0)
        assert wall > 0.0
