"""Two landing campaigns compared (r2m2_pin.campaign.compare), on hand-made campaign folders
whose statistics are known."""

from __future__ import annotations

import json

import numpy as np
import pytest

from r2m2_pin.campaign.compare import compare_campaigns, comparison_lines


def _campaign(root, seed, rows):
    """A campaign folder of ``rows`` (status, landing-burn propellant kg, miss m)."""
    (root / "runs").mkdir(parents=True)
    (root / "campaign.json").write_text(json.dumps({"campaign": {"seed": seed, "runs": len(rows)}}))
    for k, (status, fuel, miss) in enumerate(rows):
        row = {"run": k, "status": status, "propellant_landing_burn": fuel,
               "touchdown_miss_distance": miss, "touchdown_vertical_speed": 1.5,
               "touchdown_horizontal_speed": 0.5}  # fmt: skip
        folder = root / "runs" / f"run_{k:05d}"
        folder.mkdir()
        (folder / "params.json").write_text(json.dumps({"run": k, "draws": {}, "row": row}))
    return root


def test_the_same_seed_compares_run_for_run(tmp_path):
    """Landed runs only; the difference A - B over the runs both landed."""
    a = _campaign(tmp_path / "a", 7, [("landed", 4800.0, 0.5), ("crashed", 3000.0, 20.0),
                                      ("landed", 4600.0, 1.0)])  # fmt: skip
    b = _campaign(tmp_path / "b", 7, [("landed", 5500.0, 0.7), ("landed", 5600.0, 0.9),
                                      ("landed", 5400.0, 0.4)])  # fmt: skip
    cmp = compare_campaigns(a, b)
    assert cmp["paired"] and cmp["both_landed"] == 2
    assert (cmp["a"]["landed"], cmp["b"]["landed"]) == (2, 3)
    fuel = cmp["outputs"]["propellant_landing_burn"]
    assert fuel["a"]["mean"] == pytest.approx(4700.0)  # the crashed run left out
    assert fuel["b"]["mean"] == pytest.approx(5500.0)
    assert fuel["difference"]["mean"] == pytest.approx(-750.0)  # (-700 - 800) / 2
    assert fuel["difference"]["max"] == pytest.approx(-700.0)
    miss = cmp["outputs"]["touchdown_miss_distance"]["difference"]
    assert miss["mean"] == pytest.approx(np.mean([0.5 - 0.7, 1.0 - 0.4]))
    text = "\n".join(comparison_lines(cmp))
    assert "2 runs landed in both" in text and "landing-burn propellant" in text


def test_different_seeds_are_not_paired(tmp_path):
    a = _campaign(tmp_path / "a", 1, [("landed", 4800.0, 0.5)])
    b = _campaign(tmp_path / "b", 2, [("landed", 5500.0, 0.7)])
    cmp = compare_campaigns(a, b)
    assert not cmp["paired"] and "difference" not in cmp["outputs"]["propellant_landing_burn"]
    assert "not paired" in "\n".join(comparison_lines(cmp))
