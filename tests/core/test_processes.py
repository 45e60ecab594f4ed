"""Where the segment workers' interpreter comes from (core.interpolation.processes)."""
import sys

from core.interpolation import processes


def _exe(path):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("#!/bin/sh\n")
    path.chmod(0o755)
    return str(path)


def test_find_python_inside_blender_and_outside(tmp_path, monkeypatch):
    """A Python sys.executable is used as it is; Blender's binary is not a Python, so the
    bundled python3.X under sys.prefix/bin is found; CWF_PYTHON overrides; none: None."""
    monkeypatch.delenv("CWF_PYTHON", raising=False)
    v = sys.version_info
    venv = _exe(tmp_path / "venv" / "bin" / f"python{v.major}.{v.minor}")
    monkeypatch.setattr(sys, "executable", venv)
    assert processes.find_python() == venv
    blender = _exe(tmp_path / "blender-5.3" / "blender")
    bundled = _exe(tmp_path / "blender-5.3" / "5.3" / "python" / "bin"
                   / f"python{v.major}.{v.minor}")
    monkeypatch.setattr(sys, "executable", blender)
    for name in ("prefix", "exec_prefix", "base_prefix"):
        monkeypatch.setattr(sys, name, str(tmp_path / "blender-5.3" / "5.3" / "python"))
    assert processes.find_python() == bundled
    monkeypatch.setenv("CWF_PYTHON", venv)
    assert processes.find_python() == venv
    monkeypatch.setenv("CWF_PYTHON", str(tmp_path / "nowhere"))
    assert processes.find_python() is None
    monkeypatch.delenv("CWF_PYTHON")
    for name in ("prefix", "exec_prefix", "base_prefix"):
        monkeypatch.setattr(sys, name, str(tmp_path / "empty"))
    assert processes.find_python() is None
