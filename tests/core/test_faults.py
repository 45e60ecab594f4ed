"""Faults during writes (issue 11 §6): SIGKILL mid-write, a crash between the two renames
of the fallback swap, two concurrent writers, and the cleanup of leftovers by a later run.
The visible target is always the complete old or the complete new output."""
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from core.atomic import MARKER, clean_leftovers
from core.cli import main
from tests.core.hostile import make_dataset, tree_hash

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(os.name != "posix", reason="SIGKILL is POSIX")

KILLER = """
import os, signal, sys
import core.io, core.atomic
calls = {{"n": 0}}
def kill_on(mod, name, nth):
    orig = getattr(mod, name)
    def wrapper(*a, **k):
        calls["n"] += 1
        if calls["n"] == nth:
            os.kill(os.getpid(), signal.SIGKILL)
        return orig(*a, **k)
    setattr(mod, name, wrapper)
{setup}
from core.cli import main
sys.exit(main({argv!r}))
"""


def run_killed(argv, setup):
    code = KILLER.format(setup=textwrap.dedent(setup), argv=[str(a) for a in argv])
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=300)


def leftovers(folder):
    return sorted(p.name for p in Path(folder).iterdir() if ".cwf-" in p.name
                  and p.name != MARKER)


@pytest.fixture()
def ds(tmp_path):
    return make_dataset(tmp_path / "ds", num_frame=4)


@pytest.mark.parametrize("command,writer,nth", [("interpolate", "write_zvals", 3),
                                                 ("edit", "write_amp", 1)])
def test_sigkill_mid_write_keeps_old_output(tmp_path, ds, capsys, command, writer, nth):
    out = tmp_path / "out"
    argv = [command, ds, "--out", out] + (["--method", "linear", "--quiet"]
                                          if command == "interpolate" else [])
    assert main([str(a) for a in argv]) == 0
    capsys.readouterr()
    old = tree_hash(out)
    p = run_killed(argv, f"kill_on(core.io, {writer!r}, {nth})")
    assert p.returncode == -signal.SIGKILL, p.stderr
    assert tree_hash(out) == old                       # complete old output
    assert len(leftovers(tmp_path)) == 1               # the dead run's temporary folder
    assert main([str(a) for a in argv]) == 0           # a later run cleans it up
    assert leftovers(tmp_path) == []
    assert (out / MARKER).exists()


def test_crash_between_fallback_renames_is_repaired(tmp_path, ds, capsys):
    out = tmp_path / "out"
    argv = ["interpolate", ds, "--out", out, "--method", "linear", "--quiet"]
    assert main([str(a) for a in argv]) == 0
    old = tree_hash(out)
    # no RENAME_EXCHANGE: target -> parked old, then killed before tmp -> target
    p = run_killed(argv, "core.atomic._exchange = lambda a, b: False\n"
                         "kill_on(core.atomic.os, 'rename', 3)")
    assert p.returncode == -signal.SIGKILL, p.stderr
    assert not out.exists()
    assert clean_leftovers(out) == 2                    # old restored, tmp removed
    assert tree_hash(out) == old and leftovers(tmp_path) == []


def test_concurrent_writers(tmp_path, ds):
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    argv = [sys.executable, "-m", "core", "interpolate", str(ds), "--out", str(out),
            "--method", "linear", "--quiet"]
    procs = [subprocess.Popen(argv, env=env, stderr=subprocess.PIPE, text=True)
             for _ in range(3)]
    errs = [p.communicate(timeout=300)[1] for p in procs]
    assert [p.returncode for p in procs] == [0, 0, 0], errs
    names = sorted(p.name for p in out.iterdir())
    assert names == [MARKER, "optOmega", "optZvals", "refAmp", "refOmega", "summary.json"]
    assert len(list((out / "optZvals").iterdir())) == 4
    assert leftovers(tmp_path) == []


def test_cleanup_touches_only_our_dead_leftovers(tmp_path):
    target = tmp_path / "out"
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    ours_dead = tmp_path / f".out.cwf-tmp.{dead}.abcd1234"
    ours_dead.mkdir()
    alive = tmp_path / f".out.cwf-tmp.{os.getppid()}.abcd1234"
    alive.mkdir()
    foreign = [tmp_path / ".out.tmp", tmp_path / f".other.cwf-tmp.{dead}.x",
               tmp_path / ".out.cwf-tmp.notapid.x"]
    for f in foreign:
        f.write_text("not ours")
    assert clean_leftovers(target) == 1
    assert not ours_dead.exists() and alive.exists() and all(f.exists() for f in foreign)
