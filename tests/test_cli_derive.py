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


def _fake_derivation(monkeypatch: pytest.MonkeyPatch, artifacts: dict[str, str]) -> list[Path]:
    """Replace the derivation and the export (seconds of SymPy and CasADi) by one writing ``artifacts`` and a
    ``MANIFEST.json`` listing them, as export.export does; returns the folders it was asked to write."""
    import json

    from derivation import command, export, paper

    asked: list[Path] = []

    def fake_export(out_dir: Path) -> export.ExportResult:
        asked.append(Path(out_dir))
        for rel, text in artifacts.items():
            (out_dir / rel).parent.mkdir(parents=True, exist_ok=True)
            (out_dir / rel).write_text(text)
        (out_dir / "MANIFEST.json").write_text(json.dumps({"files": dict.fromkeys(artifacts, "0")}))
        return export.ExportResult(out_dir, "0" * 12, dict.fromkeys(artifacts, "0"), sorted(artifacts))

    monkeypatch.setattr(command, "derivation_report", lambda latex=False: "report\n")
    monkeypatch.setattr(paper, "unexplained", lambda: [])
    monkeypatch.setattr(export, "export", fake_export)
    return asked


def test_derive_out_refuses_a_folder_of_user_files_before_deriving(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    # Issue 21, item 1: `derive --out DIR` overwrote a user's DIR/c/main.c and DIR/c/Makefile, and `--out /`
    # wrote 19 files there. A folder holding files no catapult run wrote is refused, exit 2, before deriving.
    from derivation import command

    monkeypatch.setattr(command, "derivation_report", lambda latex=False: pytest.fail("derived before the check"))
    user = tmp_path / "mine"
    (user / "c").mkdir(parents=True)
    (user / "c" / "main.c").write_text("int main(void) { return 0; }\n")
    (user / "c" / "Makefile").write_text("all:\n")
    assert cli.main(["derive", "--out", str(user)]) == 2
    assert capsys.readouterr().err == (f"catapult derive: --out {user} holds files that no catapult run wrote (no "
                                       ".catapult-run.json): expected a new or empty folder, or the folder of an "
                                       "earlier run\n")
    assert cli.main(["derive", "--out", "/"]) == 2  # it holds the current folder, and files of others
    assert "--out /: the run replaces its folder as a whole" in capsys.readouterr().err
    assert (user / "c" / "main.c").read_text() == "int main(void) { return 0; }\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]  # no staging folder either


def test_derive_out_is_a_run_folder_replaced_whole(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from catapult.cli.outputs import MARKER

    out = tmp_path / "artifacts"
    _fake_derivation(monkeypatch, {"cart_ode.casadi": "new", "c/catapult_model.c": "/* C */"})
    assert cli.main(["derive", "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    assert f"Exported 3 files to {out.resolve()} " in stdout and ".tmp" not in stdout  # the target, not the stage
    assert json.loads((out / MARKER).read_text()) == {
        "command": "catapult derive", "files": ["MANIFEST.json", "c/catapult_model.c", "cart_ode.casadi"]}
    # An artifact the new export no longer writes goes (the folder is exactly the new run), the others stay.
    _fake_derivation(monkeypatch, {"cart_ode.casadi": "newer"})
    assert cli.main(["derive", "--out", str(out)]) == 0
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()) == [
        MARKER, "MANIFEST.json", "cart_ode.casadi"]
    assert (out / "cart_ode.casadi").read_text() == "newer"
    (out / "cart_ode.casadi").unlink()  # an artifact removed by hand: the next derive writes it again
    assert cli.main(["derive", "--out", str(out)]) == 0
    assert (out / "cart_ode.casadi").read_text() == "newer"
    capsys.readouterr()
    (out / "c").mkdir()
    (out / "c" / "main.c").write_text("mine")  # a user's file in the run folder: refused, kept
    assert cli.main(["derive", "--out", str(out)]) == 2
    assert "c/main.c was not written by the catapult run there" in capsys.readouterr().err
    assert (out / "c" / "main.c").read_text() == "mine"
    simulated = tmp_path / "simulated"  # another command's run folder
    simulated.mkdir()
    (simulated / MARKER).write_text(json.dumps({"command": "catapult simulate", "files": []}))
    assert cli.main(["derive", "--out", str(simulated)]) == 2
    assert "holds a run of `catapult simulate`" in capsys.readouterr().err


def test_derive_into_the_checkouts_generated_folder_writes_in_place_without_a_marker(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    # generated/ of the checkout is the project's own artifact folder (tracked, compared by derive --check):
    # the default target, written in place, with no run marker, also when named with --out.
    from catapult.cli import derive as derive_command
    from catapult.cli.outputs import MARKER
    from derivation import command

    generated = tmp_path / "generated"
    generated.mkdir()
    (generated / "README").write_text("the project's own file")
    monkeypatch.setattr(command, "checkout_generated_dir", lambda: generated)
    monkeypatch.setattr(derive_command, "prebuild_model_library", lambda: None)
    asked = _fake_derivation(monkeypatch, {"cart_ode.casadi": "x"})
    assert cli.main(["derive"]) == 0
    assert cli.main(["derive", "--out", str(generated)]) == 0
    assert asked == [generated, generated]
    assert not (generated / MARKER).exists() and (generated / "README").is_file()
    capsys.readouterr()
