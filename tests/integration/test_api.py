"""The top-level Python API (r2m2_pin.simulate, ...): what the docs list, typed, and
each function doing what its CLI command does."""

from __future__ import annotations

import inspect
import re

import numpy as np
import pytest

import r2m2_pin as r2

from ..conftest import ROOT


def test_the_public_api_is_exactly_what_the_docs_list():
    text = (ROOT / "docs" / "python-api.md").read_text()
    para = text[text.index("The public names, exactly") :].split("\n\n")[0]
    listed = set(re.findall(r"`(\w+)`", para)) - {"__all__"}
    assert listed == set(r2.__all__)
    for name in r2.__all__:
        assert getattr(r2, name) is not None


def _callables(obj):
    """A public function, or a public class's own public methods (and __init__)."""
    if inspect.isfunction(obj):
        yield obj.__name__, obj
    elif inspect.isclass(obj):
        for name, m in vars(obj).items():
            if name.startswith("_") and name != "__init__":
                continue
            f = m.__func__ if isinstance(m, (classmethod, staticmethod)) else m
            f = f.fget if isinstance(f, property) else f
            if inspect.isfunction(f):
                yield f"{obj.__name__}.{name}", f


def test_everything_public_is_typed():
    for public in r2.__all__:
        for name, f in _callables(getattr(r2, public)):
            sig = inspect.signature(f)
            if not name.endswith("__init__"):
                assert sig.return_annotation is not inspect.Signature.empty, name
            for p in sig.parameters.values():
                if p.name not in ("self", "cls"):
                    assert p.annotation is not inspect.Parameter.empty, f"{name}({p.name})"


@pytest.fixture(scope="module")
def fallen():
    return r2.simulate("dropped-sphere", {"end.time": 3.0})


def test_simulate_returns_a_result_with_its_channels(fallen, tmp_path):
    assert isinstance(fallen, r2.Result) and fallen.status == "ok"
    assert fallen.t[-1] == pytest.approx(3.0)
    assert "altitude" in fallen and fallen["altitude"].shape == fallen.t.shape
    with pytest.raises(r2.ChannelError) as err:
        fallen["altitud"]
    assert "close: altitude" in str(err.value)
    assert isinstance(err.value, KeyError)
    fallen.save(tmp_path / "out")
    back = r2.Result.load(tmp_path / "out")
    np.testing.assert_array_equal(back["altitude"], fallen["altitude"])
    assert fallen.plot(tmp_path / "figs")


def test_a_result_as_a_dataframe(fallen):
    df = fallen.to_dataframe()
    assert df.index.name == "t" and len(df) == len(fallen.t)
    np.testing.assert_array_equal(df["altitude"].to_numpy(), fallen["altitude"])
    r = fallen["r_I"]
    np.testing.assert_array_equal(df["r_I[2]"].to_numpy(), r[:, 2])


def test_linearize_returns_the_models_of_the_cli(tmp_path):
    models = r2.linearize("benchmark-ascent", [5.0], {"end.time": 6.0}, out=tmp_path)
    assert len(models) == 1 and models[0].time == pytest.approx(5.0, abs=0.05)
    data = np.load(tmp_path / "linear_models.npz")
    np.testing.assert_allclose(data["A"][0], models[0].A)
