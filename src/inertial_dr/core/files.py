"""Atomic file output: a save that is interrupted never leaves a half-written file
under the final name (write to a temporary file in the same folder, fsync, rename).

Interrupted means an exception, Ctrl-C (SIGINT) or SIGTERM: while [`atomic_write`][inertial_dr.core.files.atomic_write] runs
in the main thread it turns SIGTERM into ``SystemExit(143)`` (or calls the handler that was
installed before), so the temporary file is removed on the way out. SIGKILL cannot be caught;
it may leave a ``.NAME.*.tmp`` file, never a half file under ``NAME``.

Errors name the target file, not the temporary one. [`check_writable`][inertial_dr.core.files.check_writable] finds an
unwritable target before the work that produces it. [`exclusive_lock`][inertial_dr.core.files.exclusive_lock] keeps a second
command from writing the same outputs at the same time. [`write_manifest`][inertial_dr.core.files.write_manifest] and
[`manifest_matches`][inertial_dr.core.files.manifest_matches] record and check which inputs a folder of results was computed from.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import signal
import tempfile
import threading
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import BinaryIO

MANIFEST_FORMAT = 1


def atomic_write(path: str | Path, write: Callable[[BinaryIO], None]) -> Path:
    """Call ``write(f)`` on a temporary file next to ``path``, then rename it into place.

    Parameters
    ----------
    path : str or pathlib.Path
        The final file name; parent folders are created.
    write : callable
        ``write(f)`` writes the content to the binary file object ``f``.

    Returns
    -------
    pathlib.Path
        ``path``. On any error (including in ``write``) the temporary file is removed and
        an existing file at ``path`` is left as it was.

    Raises
    ------
    OSError
        The folder or file cannot be written (a full disk, no permission); ``filename`` is
        ``path``, never the temporary file.
    """
    path = Path(path)
    with _naming(path):
        _make_folder(path)
        with _sigterm_raises():
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
            try:
                os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a saved file gets the usual mode
                with os.fdopen(fd, "wb") as f:
                    write(f)
                    f.flush()
                    os.fsync(f.fileno())
                os.replace(tmp, path)
            except BaseException:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(tmp)
                raise
    return path


def _make_folder(path: Path) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except FileExistsError:  # with exist_ok, only when a folder on the way is a file
        raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(path)) from None


@contextlib.contextmanager
def _naming(path: Path):
    """Re-raise an OSError with ``path`` as its file name (the user's name for the output)."""
    try:
        yield
    except OSError as exc:
        if exc.errno is None or exc.filename == str(path):
            raise
        raise OSError(exc.errno, exc.strerror, str(path)) from None


@contextlib.contextmanager
def _sigterm_raises():
    """For the duration of a write, SIGTERM unwinds the stack (so ``finally`` cleans up)."""
    if threading.current_thread() is not threading.main_thread():
        yield  # handlers can only be installed from the main thread
        return
    previous = signal.getsignal(signal.SIGTERM)
    if previous is not signal.SIG_DFL:
        yield  # ignored, or a handler installed before already decides what SIGTERM does
        return

    def on_sigterm(signum, frame):
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, on_sigterm)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (see [`atomic_write`][inertial_dr.core.files.atomic_write]).

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    text : str
        Its content.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return atomic_write(path, lambda f: f.write(text.encode()))


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (see [`atomic_write`][inertial_dr.core.files.atomic_write]).

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    data : bytes
        Its content.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return atomic_write(path, lambda f: f.write(data))


def check_writable(path: str | Path) -> Path:
    """Check, before the work, that [`atomic_write`][inertial_dr.core.files.atomic_write] will be able to write ``path``.

    Creates the folder if needed (as the save would) and a temporary file in it, removed at
    once; nothing is written under ``path`` itself.

    Parameters
    ----------
    path : str or Path
        The output file to be written later.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    IsADirectoryError
        ``path`` is an existing folder.
    OSError
        The folder cannot be created or written; ``filename`` is ``path``.
    """
    path = Path(path)
    with _naming(path):
        if path.is_dir():
            raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
        _make_folder(path)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
        os.unlink(tmp)
    return path


@contextlib.contextmanager
def exclusive_lock(path: str | Path, holder: str, output: str | Path | None = None):
    """Hold the lock file ``path`` while the block runs; a second holder is refused at once.

    The lock is the kernel's (``flock``): it goes with its process, even on SIGKILL, so a
    killed run never leaves a stale lock. The file holds the holder's pid and is removed at the
    end (while still locked; a waiting opener that got the removed file takes the new one).
    Where ``fcntl`` does not exist (Windows) nothing is locked.

    Parameters
    ----------
    path : str or pathlib.Path
        The lock file; its folder is created.
    holder : str
        What holds it, for the message (e.g. ``"inertial-dr seastate"``).
    output : str or pathlib.Path, optional
        What the lock protects, for the message (default: the lock's folder).

    Yields
    ------
    pathlib.Path
        ``path``.

    Raises
    ------
    ConfigurationError
        Another process holds the lock.
    """
    from inertial_dr.core.errors import ConfigurationError

    try:
        import fcntl
    except ImportError:  # pragma: no cover - not on Linux or macOS
        yield Path(path)
        return
    path = Path(path)
    with _naming(path):
        _make_folder(path)
        while True:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                pid = os.read(fd, 32).decode(errors="replace").strip() or "unknown"
                os.close(fd)
                raise ConfigurationError(f"{output or path.parent} is in use by another {holder} (pid {pid}, lock "
                                         f"{path}); wait for it to finish, or write elsewhere") from None
            try:
                if os.stat(path).st_ino == os.fstat(fd).st_ino:
                    break
            except FileNotFoundError:
                pass
            os.close(fd)  # its last holder removed this file meanwhile: lock the one now there
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield path
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)
        os.close(fd)


# ------------------------------------------------------------------ manifests


def file_digest(path: str | Path) -> str:
    """SHA-256 of a file's bytes.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.

    Returns
    -------
    str
        The digest, as hex.
    """
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def inputs_digest(inputs: dict) -> str:
    """SHA-256 of a JSON-safe description of what a computation depends on (key order aside).

    Parameters
    ----------
    inputs : dict
        JSON-safe description.

    Returns
    -------
    str
        The digest, as hex.
    """
    return hashlib.sha256(json.dumps(inputs, sort_keys=True, allow_nan=True).encode()).hexdigest()


def write_manifest(path: str | Path, inputs: dict, outputs: Iterable[str | Path]) -> Path:
    """Record (atomically; write it after the outputs) what the files in a folder were made from.

    The manifest holds ``inputs`` (e.g. the package version and the options), their digest and
    the SHA-256 of every output, named relative to the manifest's folder.

    Parameters
    ----------
    path : str or Path
        The manifest file, e.g. ``OUT/stability_manifest.json``.
    inputs : dict
        JSON-safe description of everything the outputs depend on.
    outputs : iterable of str or Path
        The files written, all inside the manifest's folder.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    files = {Path(p).resolve().relative_to(path.parent.resolve()).as_posix(): file_digest(p) for p in outputs}
    doc = {"format": MANIFEST_FORMAT, "inputs": inputs, "inputs_sha256": inputs_digest(inputs), "outputs": files}
    return atomic_write_text(path, json.dumps(doc, indent=1, sort_keys=True, allow_nan=True) + "\n")


def manifest_matches(path: str | Path, inputs: dict) -> bool:
    """Whether the manifest at ``path`` proves its folder's outputs came from ``inputs``.

    Parameters
    ----------
    path : str or pathlib.Path
        The manifest (see [`write_manifest`][inertial_dr.core.files.write_manifest]).
    inputs : dict
        What this run's outputs would depend on.

    Returns
    -------
    bool
        True only if the manifest was written for these ``inputs`` and every output it lists
        is still there with the same content. A missing, unreadable, truncated or other-format
        manifest, other inputs, or a changed or missing output all give False.
    """
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
        if doc.get("format") != MANIFEST_FORMAT or doc.get("inputs_sha256") != inputs_digest(inputs):
            return False
        files = doc["outputs"]
        return bool(files) and all(file_digest(path.parent / name) == digest for name, digest in files.items())
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return False
