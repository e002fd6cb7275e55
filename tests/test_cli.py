"""The `seedsim` command as a user meets it: real subprocesses, real files, exit codes, one-line errors."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "samples"


def seedsim(*args, cwd=None, timeout=600):
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "seedsim.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout, env=env)


def test_version_and_help_do_not_import_heavy_modules():
    code = ("import sys; from typer.testing import CliRunner; from seedsim.cli import app; "
            "r = CliRunner().invoke(app, ['--version']); assert r.exit_code == 0, r.output; "
            "print(r.output.strip()); "
            "r = CliRunner().invoke(app, ['--help']); assert r.exit_code == 0; "
            "print(sorted(m for m in ('numba', 'matplotlib', 'ezdxf', 'h5py', 'shapely') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    lines = out.stdout.strip().splitlines()
    assert lines[0].startswith("seedsim ")
    assert lines[-1] == "[]"


def test_help_lists_every_command():
    r = seedsim("--help")
    assert r.returncode == 0
    for cmd in ("inspect", "run", "report", "sweep", "bench", "compare", "export"):
        assert cmd in r.stdout


@pytest.mark.parametrize("args, needle", [
    (["inspect", "no/such/file.dxf"], "no/such/file.dxf"),
    (["run", "no/such/scene.toml"], "no/such/scene.toml"),
    (["report", "no/such/rundir"], "no/such/rundir"),
])
def test_missing_inputs_give_one_line_and_exit_2(args, needle):
    r = seedsim(*args)
    assert r.returncode == 2, r.stderr
    err = r.stderr.strip().splitlines()
    assert len(err) == 1, r.stderr
    assert err[0].startswith("seedsim: error:") and needle in err[0]
    assert "Traceback" not in r.stderr


def test_set_needs_key_value(tmp_path):
    r = seedsim("run", SAMPLES / "inner_cell_soybean.toml", "--set", "oops")
    assert r.returncode == 2
    assert "KEY=VALUE" in r.stderr
