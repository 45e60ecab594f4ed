"""Atomic output: one file or one whole folder, replaced in a single rename.

The visible target is always the complete old or the complete new output:

* a file is written to ``.<name>.cwf-tmp.<pid>.<random>`` beside it and renamed over it;
* a folder is written under the same kind of temporary name beside it and swapped in by
  one ``renameat2(RENAME_EXCHANGE)`` (Linux) — elsewhere by two renames, the old folder
  parked as ``.<name>.cwf-old.<pid>.<random>`` and put back by the next run if a crash
  came between them.

Temporary names are unique per run and recognisably ours (``.cwf-tmp.`` / ``.cwf-old.``
plus the writer's process id): :func:`clean_leftovers`, called before every write,
removes those of processes that are no longer running, and nothing else. An output
folder carries the marker file :data:`MARKER`; an existing non-empty folder without it
was not written by us and is refused (:func:`check_output_folder`), never emptied.
"""
from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import os
import secrets
import shutil
import sys
import time
from pathlib import Path

from .errors import CWFError

__all__ = ["atomic_write", "atomic_path", "atomic_folder", "check_output_folder", "clean_leftovers",
           "marker_command", "MARKER", "TMP_TAG", "OLD_TAG"]

MARKER = ".cwf-output"
TMP_TAG = ".cwf-tmp."
OLD_TAG = ".cwf-old."
_STALE_SECONDS = 24 * 3600     # where process ids cannot be checked (Windows)

_UMASK = os.umask(0)
os.umask(_UMASK)


def _temp_name(path, tag):
    return path.parent / f".{path.name}{tag}{os.getpid()}.{secrets.token_hex(4)}"


def _alive(pid, entry):
    if pid == os.getpid():
        return True
    if os.name != "posix":         # os.kill(pid, 0) would terminate the process on Windows
        try:
            return time.time() - entry.lstat().st_mtime < _STALE_SECONDS
        except OSError:
            return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:                # EPERM: someone else's live process
        return True
    return True


def _remove(entry):
    if entry.is_dir() and not entry.is_symlink():
        shutil.rmtree(entry, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            entry.unlink()


def clean_leftovers(path):
    """Remove the temporaries of interrupted writes of ``path`` (ours only); restore a
    parked old folder if a crash between two renames left ``path`` missing.

    Returns the number of entries removed or restored."""
    path = Path(path)
    try:
        names = os.listdir(path.parent)
    except OSError:
        return 0
    count = 0
    for name in names:
        for tag in (TMP_TAG, OLD_TAG):
            prefix = f".{path.name}{tag}"
            if not name.startswith(prefix):
                continue
            pid_text = name[len(prefix):].split(".", 1)[0]
            entry = path.parent / name
            if not pid_text.isdigit() or _alive(int(pid_text), entry):
                continue
            if tag == OLD_TAG and not os.path.lexists(path):
                with contextlib.suppress(OSError):
                    os.rename(entry, path)
                    count += 1
                    continue
            _remove(entry)
            count += 1
    return count


@contextlib.contextmanager
def atomic_write(path, mode="w"):
    """Open a temporary file beside ``path``; rename it over ``path`` on success only.

    Parameters
    ----------
    path : str or Path   target file (its folder is created)
    mode : 'w' or 'wb'
    """
    path = Path(path)
    if path.is_dir():
        raise CWFError(f"{path}: is a folder, expected a file name")
    path.parent.mkdir(parents=True, exist_ok=True)
    clean_leftovers(path)
    tmp = _temp_name(path, TMP_TAG)
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666 & ~_UMASK)
    try:
        kwargs = {} if "b" in mode else {"encoding": "utf-8", "newline": "\n"}
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_path(path, suffix=""):
    """A unique temporary path beside ``path`` for a writer that opens files itself
    (Blender's ``save_as_mainfile``); renamed over ``path`` on success only.

    Parameters
    ----------
    path : str or Path   target file (its folder must exist)
    suffix : str         appended to the temporary name (".blend" for Blender)

    Yields the temporary Path (not created). If the body returns without creating it,
    CWFError. On any exception the temporary file and what a writer leaves beside it
    (``<tmp>@``, ``<tmp>1``) are removed and ``path`` is untouched.
    """
    path = Path(path)
    if path.is_dir():
        raise CWFError(f"{path}: is a folder, expected a file name")
    clean_leftovers(path)
    tmp = _temp_name(path, TMP_TAG)
    tmp = tmp.with_name(tmp.name + suffix)
    try:
        yield tmp
        if not tmp.is_file():
            raise CWFError(f"{path}: the writer did not create it")
        os.replace(tmp, path)
    except BaseException:
        for p in (tmp, Path(f"{tmp}@"), Path(f"{tmp}1")):
            with contextlib.suppress(OSError):
                p.unlink()
        raise


def marker_command(path):
    """The command named in the marker file of folder ``path`` (None: no marker, or one
    that names no command)."""
    try:
        note = json.loads((Path(path) / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return note.get("command") if isinstance(note, dict) else None


def check_output_folder(path, what="--out", command=None):
    """Refuse a target that is not a folder, a symlink, a non-empty folder not ours, or
    (given ``command``) one whose marker names another command: a folder is replaced only
    by a run of the command that wrote it."""
    path = Path(path)
    if path.is_symlink():
        raise CWFError(f"{path}: {what} is a symbolic link; give the real folder")
    if not path.exists():
        return
    if not path.is_dir():
        raise CWFError(f"{path}: {what} exists and is not a folder")
    try:
        names = os.listdir(path)
    except OSError as err:
        raise CWFError(f"{path}: {what} cannot be listed ({err.strerror})") from None
    if names and MARKER not in names:
        raise CWFError(f"{path}: {what} is a non-empty folder this program did not write; "
                       f"choose a new folder or empty it")
    other = marker_command(path) if names else None
    if command is not None and other is not None and other != command:
        raise CWFError(f"{path}: {what} holds the output of '{other}', not of '{command}'; "
                       f"choose a new folder")


def _exchange(a, b):
    """Swap two paths atomically (Linux renameat2 RENAME_EXCHANGE); False if unsupported."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                   ctypes.c_uint]
    at_fdcwd, rename_exchange = -100, 2
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _install(tmp, target, what, command=None):
    try:
        os.rename(tmp, target)          # target absent (or an empty folder on POSIX)
        return
    except OSError as err:
        if err.errno not in (errno.EEXIST, errno.ENOTEMPTY):
            raise
    check_output_folder(target, what, command)   # another run may have filled it meanwhile
    if _exchange(tmp, target):
        shutil.rmtree(tmp, ignore_errors=True)      # tmp now holds the old output
        return
    old = _temp_name(target, OLD_TAG)
    os.rename(target, old)
    os.rename(tmp, target)              # a crash just before this: the next run restores old
    shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def atomic_folder(path, what="--out", note=None):
    """Build a whole output folder under a temporary name; swap it in on success only.

    Parameters
    ----------
    path : str or Path   target folder; refused by :func:`check_output_folder` first
    what : str           how messages name the target (the option)
    note : dict or None  JSON written to the marker file (command, inputs); a target whose
                         marker names another ``command`` is refused

    Yields the temporary folder (a Path) to write into. On any exception, including
    KeyboardInterrupt, the temporary folder is removed and the target is untouched.
    """
    path = Path(path)
    command = (note or {}).get("command") if isinstance(note, dict) else None
    check_output_folder(path, what, command)
    path.parent.mkdir(parents=True, exist_ok=True)
    clean_leftovers(path)
    tmp = _temp_name(path, TMP_TAG)
    tmp.mkdir()
    try:
        yield tmp
        (tmp / MARKER).write_text(json.dumps(note or {}, default=str) + "\n", encoding="utf-8")
        _install(tmp, path, what, command)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
