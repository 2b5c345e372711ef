"""Tests of ``catapult derive [--latex] [--check]`` (exit codes: 0 ok, 1 physics says no, 2 bad input)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from catapult import cli

#: Start of the success line of ``derive --check``.
CHECK_OK = "derive --check: every discrepancy with the paper is a documented erratum"


def test_derive_check_passes_and_lists_discrepancies(capsys: pytest.CaptureFixture[str]) -> None:
    # Exit 0 needs both the paper check and an up-to-date generated/: stderr says which failed.
    rc = cli.main(["derive", "--check"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert "Discrepancies with the paper as printed:" in out
    assert "(0 unexplained)" in out
    assert "(6.4) M [2,6]: printed S_z" in out
    assert "(5.5) R_m/f [1,1]: printed cos(theta)" in out
    assert CHECK_OK in out


def test_derive_latex(capsys: pytest.CaptureFixture[str]) -> None:
    # With --check, so that the test writes nothing into generated/.
    rc = cli.main(["derive", "--latex", "--check"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert r"\left[" in out or r"\begin{matrix}" in out
    assert r"\cos{\left(\theta \right)}" in out


def test_derive_check_fails_on_unexplained(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    # Exit 1 with the problems on stderr when paper.unexplained() reports any.
    from derivation import paper

    monkeypatch.setattr(paper, "unexplained", lambda: ["(6.5) K[1,2]: invented"])
    assert cli.main(["derive", "--check"]) == 1
    err = capsys.readouterr().err
    assert "derive --check FAILED" in err and "(6.5) K[1,2]: invented" in err


@pytest.mark.parametrize("argv", [["derive", "--no-such-option"], ["no-such-command"], []])
def test_bad_option_exits_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and err.startswith("catapult") and "--help`)" in err


def test_help_exits_0(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["derive", "--help"]) == 0
    assert "--check" in capsys.readouterr().out


@pytest.mark.slow
def test_console_script_in_fresh_process(tmp_path: Path) -> None:
    # A fresh interpreter, started from another directory: the installed entry point works on its own.
    script = Path(sys.executable).with_name("catapult")
    cmd = [str(script)] if script.exists() else [sys.executable, "-m", "catapult.cli"]
    proc = subprocess.run([*cmd, "derive", "--check"], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "MPLBACKEND": "Agg"}, check=False)
    assert proc.returncode == 0, proc.stderr
    assert CHECK_OK in proc.stdout
