"""The command line describes itself: every option has a help text, the top-level help says
what the tool is, and the first run says it compiles the kernels before it does."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys

from r2m2_pin.cli import build_parser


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
    cmd = [sys.executable, "-m", "r2m2_pin.cli", "simulate", "dropped-sphere"]
    cmd += ["--set", "end.time=2", "--out", str(tmp_path / "out"), "--no-plots"]
    first = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert first.returncode == 0, first.stderr
    assert first.stderr.splitlines()[0].startswith("r2m2: compiling the kernels (once")
    assert "compiling the kernels" in first.stdout  # and how long it took
    second = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert second.returncode == 0 and second.stderr == "", second.stderr
