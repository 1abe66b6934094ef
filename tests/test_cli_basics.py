"""`inertial-dr --version` and `inertial-dr completion bash|zsh`."""

from __future__ import annotations

import argparse
import shutil
import subprocess

import pytest

import inertial_dr
from inertial_dr.cli import build_parser, main
from inertial_dr.inverses.fast import numba_available


def _subcommands() -> list[str]:
    (action,) = [a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)]
    return list(action.choices)


def test_version_prints_the_version_and_the_kernels(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"inertial-dr {inertial_dr.__version__};")
    assert ("compiled J‡ kernels: yes" in out) == numba_available()


@pytest.mark.parametrize("shell", ["bash", "zsh"])
def test_completion_script_names_every_subcommand(shell, capsys):
    assert main(["completion", shell]) == 0
    script = capsys.readouterr().out
    names = _subcommands()
    assert {"summary", "reproduce", "simulate", "completion"} <= set(names)
    for name in names:
        assert name in script


def _complete_in_bash(script_path, words: list[str]) -> list[str]:
    """COMPREPLY of the sourced script for the command line ``words`` (cursor on the last word)."""
    line = " ".join(words)
    code = (f"source {script_path}\n"
            f"COMP_WORDS=({line}''); COMP_CWORD={len(words) - 1}; COMP_LINE='{line}'; COMP_POINT={len(line)}\n"
            f"_shtab_inertial_dr inertial-dr '{words[-1]}' '{words[-2]}'\n"
            'printf "%s\\n" "${COMPREPLY[@]}"\n')
    out = subprocess.run(["bash", "--norc", "-c", code], capture_output=True, text=True, timeout=30, check=True)
    return out.stdout.split()


@pytest.mark.skipif(shutil.which("bash") is None, reason="no bash")
def test_bash_completes_subcommands_and_choices(tmp_path, capsys):
    main(["completion", "bash"])
    script = tmp_path / "inertial-dr.bash"
    script.write_text(capsys.readouterr().out)
    subprocess.run(["bash", "-n", str(script)], check=True, timeout=30)  # parses
    assert set(_complete_in_bash(script, ["inertial-dr", "s"])) == {n for n in _subcommands() if n.startswith("s")}
    assert _complete_in_bash(script, ["inertial-dr", "completion", "z"]) == ["zsh"]
