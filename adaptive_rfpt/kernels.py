"""Compilation of the package's numerical laws (layer 0: imports only :mod:`.atomic`).

Every law of the control cycle is written once, as a function over explicit
arrays and scalar records in the subset of Python that numba compiles.
:func:`kernel` compiles such a function with ``numba.njit(cache=True)``: each
law is typed and compiled once for the types it is called with, and a law
called from another kernel is linked into it, where LLVM inlines the small
ones. (numba's own inlining, ``inline="always"``, types a law anew inside each
caller: it made the first compile of the cycle about 2.4 times longer, 188 s
against 79 s for ``adaptive-rfpt run ur5``, for no gain per cycle that
benchmarks/cycle.py could measure.) The machine code goes to numba's on-disk
cache, so only the first run of an installation pays for compiling. With the environment
variable ``ADAPTIVE_RFPT_NO_NUMBA=1`` (or numba's ``NUMBA_DISABLE_JIT=1``) numba
is not imported and the same functions run as plain Python: slow, for
debugging, and bit for bit the same numbers.

The cache lives in a directory named after a digest of every source file of
the package that defines a kernel (:func:`kernel_cache_dir`): numba itself
notices a change of a function's own file only, not of the laws compiled
into it, so an edited law would otherwise leave stale machine code in the
cache of its callers. Inside it, a module's kernels are found by the module's
path within the package, not by its absolute path as numba's own locators do
(:class:`PackageCacheLocator`): an installed copy and a checkout of the same
sources (the test suite and the ``adaptive-rfpt`` script it starts) share one
cache, and compile once.

Scalar settings and state live in *records*: NumPy structured arrays of shape
(1,) with a fixed dtype (:func:`record`), read and written as ``rec[0]['name']``
in both modes. Arrays of any shape are passed as they are, so one compilation
serves every robot size.

:func:`specialise` returns the compiled entry point of a kernel for the types
of given arguments: calling it skips numba's per-call type dispatch (about
0.05 µs per argument), which matters in a loop that calls a few kernels per
control cycle with the same buffers every time. It compiles with Ctrl-C,
SIGTERM and SIGHUP held back (:func:`~.atomic.deferred_signals`): an interrupt
raised inside numba's C callbacks would be swallowed and leave the compiler
broken; held back, it arrives as soon as the compilation ends.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from .atomic import deferred_signals

#: Environment variable that runs every kernel as plain Python.
NO_NUMBA_ENV = "ADAPTIVE_RFPT_NO_NUMBA"
#: The package's source tree (whose kernels the cache digest covers).
PACKAGE_DIR = Path(__file__).resolve().parent


def kernel_sources_digest(root: Path = PACKAGE_DIR) -> str:
    """A digest of the ``.py`` files below ``root`` that define kernels (their paths
    and contents), 16 hex digits."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        text = path.read_bytes()
        if b"@kernel" in text:
            digest.update(str(path.relative_to(root)).encode() + b"\0" + text + b"\0")
    return digest.hexdigest()[:16]


def kernel_cache_dir(root: Path = PACKAGE_DIR) -> Path:
    """Where the compiled kernels are cached: ``$NUMBA_CACHE_DIR`` (default
    ``$XDG_CACHE_HOME/adaptive_rfpt``, i.e. ``~/.cache/adaptive_rfpt``) plus a
    subdirectory per :func:`kernel_sources_digest`."""
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
        "adaptive_rfpt",
    )
    return Path(base) / f"kernels-{kernel_sources_digest(root)}"


#: numba's own switch: its "disabled" dispatchers recurse through the compiled
#: entry points, so it means plain Python here too.
NUMBA_DISABLE_ENV = "NUMBA_DISABLE_JIT"


if any(os.environ.get(name, "") not in ("", "0") for name in (NO_NUMBA_ENV, NUMBA_DISABLE_ENV)):
    _numba = None
    _CACHE_DIR = ""
else:
    import numba as _numba
    from numba.core import caching as _caching

    _CACHE_DIR = str(kernel_cache_dir())

    _LOCATOR_BASES = tuple(getattr(_caching, name, None)
                           for name in ("_SourceFileBackedLocatorMixin", "_CacheLocator"))
    _CACHE_IMPL = getattr(_caching, "CacheImpl", None)

if _numba is not None and None not in _LOCATOR_BASES and _CACHE_IMPL is not None:

    class PackageCacheLocator(*_LOCATOR_BASES):
        """numba's cache locator for the kernels of this package: the directory of a
        module's cache is named after the module's folder *within the package*
        (``controllers``, ``dynamics``, ``.`` for the top level), under
        :func:`kernel_cache_dir`. numba's own locators name it after a hash of the
        absolute path, so that two copies of the same sources compile twice.

        numba still checks each file's stamp before it uses a cached entry (numba
        0.68: a SHA-256 of the source; 0.60: its size and time), so a copy that
        differs is compiled anew. (numba's locator classes are internal: without
        them, :func:`kernel` points numba's own locator at the same directory.)"""

        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = os.path.join(_CACHE_DIR, self.get_suitable_cache_subpath(py_file))

        def get_cache_path(self) -> str:
            return self._cache_path

        @classmethod
        def from_function(cls, py_func, py_file):
            if Path(py_file).resolve().is_relative_to(PACKAGE_DIR):
                return super().from_function(py_func, py_file)
            return None  # not ours: numba's own locators

        @classmethod
        def get_suitable_cache_subpath(cls, py_file) -> str:
            folder = Path(py_file).resolve().parent.relative_to(PACKAGE_DIR)
            return "_".join(folder.parts) or "."

    if PackageCacheLocator not in _CACHE_IMPL._locator_classes:
        _CACHE_IMPL._locator_classes.insert(0, PackageCacheLocator)
    _OWN_LOCATOR = True
else:
    _OWN_LOCATOR = False

#: Whether kernels are compiled (numba imported and not switched off).
NUMBA_ENABLED = _numba is not None


def kernel(func: Callable) -> Callable:
    """``numba.njit(cache=True)(func)``, or ``func`` itself without numba. Use as
    ``@kernel``."""
    if _numba is None:
        return func
    if _OWN_LOCATOR:
        return _numba.njit(cache=True)(func)
    config = _numba.config  # numba's locator, at our directory while the cache is made
    previous, config.CACHE_DIR = config.CACHE_DIR, _CACHE_DIR
    try:
        return _numba.njit(cache=True)(func)
    finally:
        config.CACHE_DIR = previous


def record(dtype: np.dtype) -> np.ndarray:
    """A zeroed scalar record of ``dtype``: a structured array of shape (1,)."""
    return np.zeros(1, dtype=dtype)


def as_array(x) -> np.ndarray:
    """``x`` as a C-contiguous float64 array (the type kernels are compiled for; no
    copy when it already is one)."""
    return np.ascontiguousarray(x, dtype=np.float64)


def specialise(func: Callable, args: Sequence) -> Callable:
    """``func`` compiled for the types of ``args``, as a callable that skips type dispatch.

    The result must only be called with arguments of exactly those types (the
    same buffers, or arrays of the same dtype, dimension and layout): it does
    not check them. Without numba (or for a function that is not a kernel)
    it is ``func`` itself.
    """
    if _numba is None or not hasattr(func, "typeof_pyval"):
        return func
    signature = tuple(func.typeof_pyval(a) for a in args)
    try:
        with deferred_signals():
            return func.compile(signature)
    except Exception:  # pragma: no cover - numba internals changed: dispatch as usual
        return func


def named_struct(name: str, fields: Sequence[str], module: str) -> type:
    """The class of structs named ``name`` with the attributes ``fields``, defined in
    the module named ``module`` (the caller: its globals get ``name``, and with numba
    ``name + "Type"``, so that pickling and numba's cache find them).

    A struct holds arrays (and other structs) by name and crosses into a kernel
    as one argument (about 0.2 µs): kernels read ``struct.field``. With numba it
    is a ``numba.experimental.structref`` proxy (its fields typed by the values
    it is made with), built in a kernel of the caller (``cls(*values)`` in the
    order of ``fields``, cached like every kernel); without, a plain object
    with ``__slots__``. It refers to the values, it copies nothing. Build one
    with :func:`struct_values`.
    """
    import sys

    fields = tuple(fields)
    namespace = vars(sys.modules[module])
    doc = f"A struct of the fields {', '.join(fields)}."
    if _numba is None:
        def __init__(self, *values):
            for key, value in zip(fields, values, strict=True):
                setattr(self, key, value)

        cls = type(name, (), {"__slots__": fields, "__init__": __init__,
                              "__module__": module, "__doc__": doc})
    else:
        from numba.core import types
        from numba.experimental import structref

        def preprocess_fields(self, members):
            return tuple((key, types.unliteral(typ)) for key, typ in members)

        struct_type = type(f"{name}Type", (types.StructRef,),
                           {"preprocess_fields": preprocess_fields, "__module__": module})
        structref.register(struct_type)
        namespace[f"{name}Type"] = struct_type
        cls = type(name, (structref.StructRefProxy,), {"__module__": module, "__doc__": doc})
        structref.define_proxy(cls, struct_type, list(fields))
    cls.fields = fields
    namespace[name] = cls
    return cls


def struct_values(cls: type, values: dict) -> tuple:
    """The values of a struct of ``cls`` (:func:`named_struct`) in its fields' order,
    from keywords naming every field (``TypeError`` naming a missing or unknown one)."""
    fields = cls.fields
    missing = sorted(set(fields) - set(values))
    unknown = sorted(set(values) - set(fields))
    if missing or unknown:
        raise TypeError(f"{cls.__name__}: missing {missing}, unknown {unknown}")
    return tuple(values[key] for key in fields)


__all__ = [
    "NO_NUMBA_ENV",
    "NUMBA_ENABLED",
    "as_array",
    "kernel",
    "kernel_cache_dir",
    "kernel_sources_digest",
    "named_struct",
    "record",
    "specialise",
    "struct_values",
]
