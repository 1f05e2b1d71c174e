"""Messages: the file-level error without a field, close-name suggestions, spec kinds, event
lines."""

from __future__ import annotations

from r2m2_pin.cli import event_text
from r2m2_pin.errors import FILE, MISSING, SpecError, did_you_mean
from r2m2_pin.paths import VEHICLES_DIR, shipped_names, spec_kind


def test_a_file_level_error_names_the_file_and_no_field():
    assert str(SpecError("a.toml", FILE, MISSING, "not valid TOML")) == "a.toml: not valid TOML"
    assert str(SpecError("a.toml", "x", 3, "too big")) == "a.toml: x = 3: too big"


def test_a_close_name_is_suggested_and_a_far_one_not():
    names = ("booster-return", "booster-return-convex", "benchmark-ascent")
    assert did_you_mean("booster_return", names) == " (did you mean booster-return?)"
    assert did_you_mean("zzz", names) == ""


def test_every_shipped_spec_has_its_kind():
    """Vehicles, scenarios and campaigns are told apart by their contents (a spec that
    extends another is of its parent's kind), and every shipped file is one of them."""
    kinds = {k: set(shipped_names(k)) for k in ("vehicle", "scenario", "campaign")}
    assert {"benchmark", "benchmark_flex", "ring9_booster"} <= kinds["vehicle"]
    assert {"benchmark-ascent", "booster-return-convex", "dropped-sphere"} <= kinds["scenario"]
    assert {"booster-return-dispersions", "benchmark-engine-out"} <= kinds["campaign"]
    every = {p.stem for p in VEHICLES_DIR.glob("*.toml")}
    assert set().union(*kinds.values()) == every
    assert spec_kind(VEHICLES_DIR / "benchmark-ascent-flex.toml") == "scenario"


def test_an_event_line_has_no_blank_field():
    assert event_text({"time": 1.0, "event": "touchdown"}) == "t = 1.000 s: touchdown"
    assert (
        event_text({"time": 2.5, "event": "burnout", "tank": "lox"}) == "t = 2.500 s: burnout lox"
    )
    assert event_text({"time": 0.0, "event": "liftoff", "name": "x"}) == "t = 0.000 s: liftoff"


def test_help_and_argument_errors_load_no_heavy_library():
    """``r2m2 --help``, an argument error and an unknown name come back without importing
    Pinocchio, the URDF parser, matplotlib, Dask, python-control or numba (their imports
    take seconds): checked in a fresh interpreter."""
    import subprocess
    import sys

    code = (
        "import sys, contextlib, io\n"
        "from r2m2_pin.cli import main\n"
        "for argv in (['--help'], ['simulate'], ['simulate', 'no-such-scenario'],"
        " ['linearize', 'no-such', '--times', '3']):\n"
        "    out, err = io.StringIO(), io.StringIO()\n"
        "    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):\n"
        "        try:\n"
        "            main(argv)\n"
        "        except SystemExit:\n"
        "            pass\n"
        "heavy = ('pinocchio', 'yourdfpy', 'matplotlib', 'dask', 'control', 'numba', 'cvxpy')\n"
        "print(sorted(m for m in heavy if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]", out.stdout
