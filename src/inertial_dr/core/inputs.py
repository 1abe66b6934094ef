"""Reading the files a user names: one gate every loader passes before it parses anything.

[`read_input_text`][inertial_dr.core.inputs.read_input_text] and [`read_input_bytes`][inertial_dr.core.inputs.read_input_bytes] check that the path is a regular file,
that it is no larger than the loader's limit and (for text) that it is UTF-8, and give the
content; [`npz_headers`][inertial_dr.core.inputs.npz_headers] reads the array headers of an ``.npz`` archive (shapes, dtypes,
the memory the arrays would take) without inflating any data, so a small file that unpacks to
gigabytes is refused before it costs anything. Each problem is one line naming the file.
"""

from __future__ import annotations

import errno
import os
import stat
import zipfile
import zlib
from pathlib import Path

import numpy as np

from inertial_dr.core.errors import ConfigurationError, ResultFileNotFoundError

#: A text input (scenario file, CSV table, URDF, SRDF) larger than this is refused (bytes).
MAX_TEXT_BYTES = 64 << 20
#: An ``.npz`` whose arrays would take more memory than this is refused (bytes).
MAX_ARCHIVE_BYTES = 1 << 30


def input_path(path, what: str, *, missing: type[Exception] = ResultFileNotFoundError) -> Path:
    """``path`` as a `Path` to an existing regular file.

    Parameters
    ----------
    path : str or os.PathLike
        The file the user named.
    what : str
        What the file is, for the messages (``"scenario file"``).
    missing : type, optional
        The error raised when there is no such file (a FileNotFoundError subclass of the toolkit).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ConfigurationError
        An empty path, a path that is not a file (a folder, a device), or one that cannot be read.
    missing
        No file at ``path``.
    """
    if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
        raise ConfigurationError(f"{what}: expected a file path, got {path!r}")
    p = Path(path)
    try:
        mode = p.stat().st_mode
    except ValueError:  # an embedded NUL byte
        raise ConfigurationError(f"{what}: not a usable file path: {str(path)!r}") from None
    except OSError as exc:
        if exc.errno in (errno.ENOENT, errno.ENOTDIR):
            raise missing(f"no {what} at {p}") from None
        raise ConfigurationError(f"cannot read {what} {p}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(mode):
        raise ConfigurationError(f"{what} {p} is not a regular file")
    return p


def read_input_bytes(path, what: str, *, max_bytes: int | None = None,
                     missing: type[Exception] = ResultFileNotFoundError,
                     error: type[Exception] = ConfigurationError) -> bytes:
    """The content of a file the user named, at most ``max_bytes`` of it.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    what : str
        What the file is, for the messages.
    max_bytes : int, optional
        Largest size accepted (None: [`MAX_TEXT_BYTES`][inertial_dr.core.inputs.MAX_TEXT_BYTES]).
    missing : type, optional
        The error for a missing file.
    error : type, optional
        The error for a file too large (the loader's own, e.g. ``URDFError``).

    Returns
    -------
    bytes

    Raises
    ------
    ConfigurationError
        See [`input_path`][inertial_dr.core.inputs.input_path].
    missing
        No such file.
    error
        The file is larger than ``max_bytes``.
    """
    p = input_path(path, what, missing=missing)
    max_bytes = MAX_TEXT_BYTES if max_bytes is None else max_bytes
    try:
        with open(p, "rb") as f:
            too_large = os.fstat(f.fileno()).st_size > max_bytes
            data = b"" if too_large else f.read(max_bytes + 1)  # never more, even if the file grows meanwhile
    except OSError as exc:
        raise ConfigurationError(f"cannot read {what} {p}: {exc.strerror or exc}") from None
    if too_large or len(data) > max_bytes:
        raise error(f"{what} {p} is larger than {_size(max_bytes)}, the most a {what} may be")
    return data


def read_input_text(path, what: str, *, max_bytes: int | None = None,
                    missing: type[Exception] = ResultFileNotFoundError,
                    error: type[Exception] = ConfigurationError) -> str:
    """The UTF-8 text of a file the user named (see [`read_input_bytes`][inertial_dr.core.inputs.read_input_bytes]).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    what : str
        What the file is, for the messages.
    max_bytes : int, optional
        Largest size accepted (None: [`MAX_TEXT_BYTES`][inertial_dr.core.inputs.MAX_TEXT_BYTES]).
    missing : type, optional
        The error for a missing file.
    error : type, optional
        The error for a file too large or not UTF-8.

    Returns
    -------
    str

    Raises
    ------
    ConfigurationError
        See [`input_path`][inertial_dr.core.inputs.input_path].
    missing
        No such file.
    error
        Too large, or not UTF-8 text (the message gives the first bad byte and its offset).
    """
    data = read_input_bytes(path, what, max_bytes=max_bytes, missing=missing, error=error)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{what} {Path(path)} is not UTF-8 text: byte 0x{data[exc.start]:02x} at offset "
                    f"{exc.start}") from None


def npz_headers(path, what: str, *, max_bytes: int | None = None,
                missing: type[Exception] = ResultFileNotFoundError) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """The arrays an ``.npz`` archive holds, from their headers alone (no data is inflated).

    Parameters
    ----------
    path : str or os.PathLike
        The archive.
    what : str
        What the file is, for the messages (``"saved run"``).
    max_bytes : int, optional
        Most memory the arrays together may take once loaded (None: [`MAX_ARCHIVE_BYTES`][inertial_dr.core.inputs.MAX_ARCHIVE_BYTES]).
    missing : type, optional
        The error for a missing file.

    Returns
    -------
    dict
        Array name → (shape, dtype).

    Raises
    ------
    ConfigurationError
        Not a zip archive of ``.npy`` arrays, a damaged header, an array of Python objects
        (pickles are never loaded), or arrays larger than ``max_bytes`` together.
    missing
        No such file.
    """
    p = input_path(path, what, missing=missing)
    max_bytes = MAX_ARCHIVE_BYTES if max_bytes is None else max_bytes
    out, total = {}, 0
    try:
        with zipfile.ZipFile(p) as z:
            for info in z.infolist():
                name = info.filename.removesuffix(".npy")
                with z.open(info) as f:
                    version = np.lib.format.read_magic(f)
                    read_header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                                   else np.lib.format.read_array_header_2_0)
                    shape, _, dtype = read_header(f)
                if dtype.hasobject:
                    raise ConfigurationError(f"{what} {p}: array {name!r} holds Python objects, which are not loaded")
                total += int(np.prod(shape, dtype=object)) * dtype.itemsize
                out[name] = (tuple(shape), dtype)
    except ConfigurationError:
        raise
    except (OSError, ValueError, EOFError, RuntimeError, NotImplementedError, zipfile.BadZipFile, zlib.error) as exc:
        raise ConfigurationError(f"{what} {p} is not a readable .npz archive: {exc}") from None
    if total > max_bytes:
        raise ConfigurationError(f"{what} {p}: its arrays would take {_size(total)} in memory, more than "
                                 f"the {_size(max_bytes)} allowed")
    return out


def _size(n: int) -> str:
    for unit, scale in (("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n} bytes"


__all__ = ["MAX_ARCHIVE_BYTES", "MAX_TEXT_BYTES", "input_path", "npz_headers", "read_input_bytes", "read_input_text"]
