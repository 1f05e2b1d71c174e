"""The command line describes itself: every option has a help text, the top-level help says
what the tool is, and the first run says it compiles the kernels before it does."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

from r2m2_pin import native
from r2m2_pin.cli import build_parser
from tests.helpers import stand_in_compiler


def test_every_option_and_argument_has_a_help_text():
    parser = build_parser()
    missing = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                missing += [
                    f"{name} {a.dest}"
                    for a in sub._actions
                    if not a.help and not isinstance(a, argparse._HelpAction)
                ]
    assert not missing, f"options without help: {missing}"


def test_top_level_help_describes_the_tool():
    text = build_parser().format_help()
    assert "VTVL" in text and "Pinocchio" in text and "exit status" in text


def test_first_run_says_it_compiles_before_compiling_even_without_a_terminal(tmp_path):
    """With an empty kernel cache (NUMBA_CACHE_DIR) the run announces the compilation on
    stderr before doing it (stderr is a pipe here, not a terminal); the next run is silent."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    if native.load() is not None:  # and an empty extension cache, built by a stand-in
        cc = stand_in_compiler(tmp_path, Path(native.load().__file__))
        env.update(CXX=str(cc), R2M2_NATIVE_CACHE=str(tmp_path / "native"))
    cmd = [sys.executable, "-m", "r2m2_pin.cli", "simulate", "dropped-sphere"]
    cmd += ["--set", "end.time=2", "--out", str(tmp_path / "out"), "--no-plots"]
    first = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert first.returncode == 0, first.stderr
    notes = first.stderr.splitlines()
    if native.load() is not None:
        assert notes[0].startswith("r2m2: building the native extension (once"), notes
        notes = notes[1:]
    assert notes[0].startswith("r2m2: compiling the kernels (once"), notes
    assert "first-run builds" in first.stdout  # and how long they took
    assert "dynamics path" in first.stdout
    second = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert second.returncode == 0 and second.stderr == "", second.stderr


def test_a_failed_native_build_says_so_once_and_the_run_records_its_path(tmp_path):
    """Without a working compiler the run flies on the Python path: one line on stderr says so
    and why, and the summary records the path and the reason."""
    cc = stand_in_compiler(tmp_path, None, fail=True)
    env = dict(os.environ, CXX=str(cc), R2M2_NATIVE_CACHE=str(tmp_path / "native"))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "r2m2_pin.cli", "simulate", "dropped-sphere", "--set",
           "end.time=2", "--out", str(out), "--no-plots"]  # fmt: skip
    run = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert run.returncode == 0, run.stderr
    fallback = [line for line in run.stderr.splitlines() if "Python path" in line]
    assert len(fallback) == 1 and "stand-in failure" in fallback[0], run.stderr
    import json

    summary = json.loads((out / "summary.json").read_text())
    assert summary["native"]["path"] == "python"
    assert "stand-in failure" in summary["native"]["reason"]
    assert summary["native"]["one_call_steps"] == 0 and summary["native"]["steps"] > 0
