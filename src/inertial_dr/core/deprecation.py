"""Renamed arguments, still accepted under their old name for one deprecation period."""

from __future__ import annotations

import functools
import warnings

from inertial_dr.core.errors import ConfigurationError


def renamed_fields(**renames: str):
    """A class decorator: each ``old=new`` keyword of ``renames`` lets the constructor take
    ``old`` for ``new`` (with a ``DeprecationWarning``), and reading ``obj.old`` gives ``obj.new`` (with the same warning).

    Parameters
    ----------
    **renames : str
        Old argument name → new argument name.

    Returns
    -------
    callable
        The decorator; the class gains ``renamed_fields`` (old → new), which readers of files
        use to map old keys.
    """

    def decorate(cls):
        init = cls.__init__

        @functools.wraps(init)
        def __init__(self, *args, **kwargs):
            for old, new in renames.items():
                if old in kwargs:
                    if new in kwargs:
                        raise ConfigurationError(f"{cls.__name__}: give {new}, not both {new} and {old}")
                    warnings.warn(f"{cls.__name__}({old}=) is deprecated: call it {new}", DeprecationWarning,
                                  stacklevel=2)
                    kwargs[new] = kwargs.pop(old)
            init(self, *args, **kwargs)

        cls.__init__ = __init__
        for old, new in renames.items():
            setattr(cls, old, property(functools.partial(_read_renamed, old=old, new=new), doc=f"Deprecated: ``{new}``."))
        cls.renamed_fields = {**getattr(cls, "renamed_fields", {}), **renames}
        return cls

    return decorate


def _read_renamed(obj, old: str, new: str):
    warnings.warn(f"{type(obj).__name__}.{old} is deprecated: read {new}", DeprecationWarning, stacklevel=3)
    return getattr(obj, new)


__all__ = ["renamed_fields"]
