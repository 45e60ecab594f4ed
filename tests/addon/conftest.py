"""bpy-module test recipe (DESIGN.md "Blender facts").

* ``BLENDER_USER_RESOURCES`` points at a temporary folder before ``import bpy``, so the
  user's preferences and extensions are never touched.
* The source tree is registered as a local extension repository ``cwf_test``: a folder that
  holds a symlink ``complex_wrinkle_fields`` -> the repository root, enabled as
  ``bl_ext.cwf_test.complex_wrinkle_fields`` once per session.
* Every test starts from ``wm.read_homefile(use_empty=True)`` (never
  ``read_factory_settings``, which unloads extensions).

Tests reach the add-on through the ``ext`` fixture (the extension's root module), so they
use the extension's own ``core`` (``ext.core``): its exception classes are not those of the
top-level ``core`` package. Fixtures live here; the helper functions (objects, fields,
operator context) in :mod:`tests.addon.helpers`.
"""
import os
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
REPO_MODULE = "cwf_test"
EXT_ID = "complex_wrinkle_fields"
MODULE = f"bl_ext.{REPO_MODULE}.{EXT_ID}"

_TMP = tempfile.mkdtemp(prefix="cwf-bpy-")
os.environ["BLENDER_USER_RESOURCES"] = os.path.join(_TMP, "user")

try:
    import bpy  # noqa: E402
except ImportError as err:  # pragma: no cover - the suite cannot pass without its subject
    raise ImportError(f"tests/addon needs the bpy module ({err}); install it with "
                      "tools/venv.sh (requirements/) — the add-on suite never skips") from err


def _enable():
    import addon_utils
    repo_dir = Path(_TMP) / "repo"
    repo_dir.mkdir(exist_ok=True)
    link = repo_dir / EXT_ID
    if not link.exists():
        link.symlink_to(ROOT, target_is_directory=True)
    repos = bpy.context.preferences.extensions.repos
    if REPO_MODULE not in [r.module for r in repos]:
        repos.new(name=REPO_MODULE, module=REPO_MODULE, custom_directory=str(repo_dir),
                  source='USER')
    addon_utils.enable(MODULE, default_set=True, handle_error=_raise)
    return sys.modules[MODULE]


def _raise(err):
    raise err


@pytest.fixture(scope="session")
def ext():
    """The enabled extension's root module (``bl_ext.cwf_test.complex_wrinkle_fields``)."""
    mod = _enable()
    yield mod


@pytest.fixture(autouse=True)
def empty_file(request):
    if "ext" in request.fixturenames:
        bpy.ops.wm.read_homefile(use_empty=True)
    yield


@pytest.fixture
def tmp_blend(tmp_path):
    return tmp_path / "scene.blend"

