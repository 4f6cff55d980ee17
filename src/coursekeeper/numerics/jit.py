"""Optional numba compilation of the package's kernels, imported lazily.

A *kernel* is a module-level function written with plain arithmetic and numpy
ufuncs (``np.tanh``, ``np.abs``, ``np.floor``, ``np.minimum`` ...), so that one and
the same source runs

* in numpy, on scalars or on arrays of ships (the autopilot classes, the post-hoc
  signals and the numpy fallback of the batch engine), and
* inside numba nopython code, on scalars (the compiled batch loop).

:func:`kernel` only records the function: nothing here imports numba until
:func:`register_kernels` or :func:`njit` is called, so ``import coursekeeper`` stays
light. :func:`register_kernels` hands every recorded kernel to
``numba.extending.register_jitable``, which leaves the Python function untouched
and teaches numba to compile it wherever compiled code calls it.

:func:`minimum`, :func:`maximum`, :func:`sign` and :func:`select` are primitives whose
compiled form differs from numba's own: a plain select instead of NaN-checking
branches (same value for every non-NaN input). :func:`compiled_form` records such
forms; :mod:`coursekeeper.numerics.elementary` adds ``tanh`` (inline arithmetic instead
of a call into the C library, within 2 ulp, so that loops vectorise) the same way.

Vector width. LLVM targets 256-bit vectors on AVX-512 processors unless told
otherwise (its ``prefer-256-bit`` tuning); the batch loop runs about 1.5 times
faster with 512-bit ones. :func:`import_numba`, through which the package loads
numba, therefore sets ``NUMBA_CPU_FEATURES`` to the host's features without that
tuning, on AVX-512 hosts only and only if neither ``NUMBA_CPU_FEATURES`` nor
``NUMBA_CPU_NAME`` is set already (set ``COURSEKEEPER_VECTOR_WIDTH=256`` to keep
LLVM's choice). numba reads it when it builds its code generator, at the first
compilation in the process: if other numba code compiled first, LLVM's default
stays. It changes instruction selection only, never results.

Compiled code is cached on disk (``cache=True``). numba validates a cache entry
only against the file of the compiled function, not against the kernels it calls
from other modules, so the cache lives in a folder named by a fingerprint of every
kernel's source file, this file and the numba version: editing a kernel cannot
resurrect a stale binary.

First runs. Compiling takes tens of seconds per entry point; a cache hit under a second.
:func:`set_compile_notice` installs a callback told, once a process, that the engine is
being compiled (with the expected time), and of each entry point compiled and how long
it took (numba's ``numba:compile`` event, which fires only on a cache miss). The
measured times are kept beside the cache (:data:`COMPILE_TIMES_FILE`) for the next
estimate, and :func:`compile_times` returns those of this process. Processes that share
the cache folder (pytest-xdist workers, Dask workers on one machine) compile each entry
point once: each compilation holds a lock file beside the cache, and a process that finds
it taken waits, then loads what the other saved (:func:`njit`).
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import re
import shutil
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np

_KERNELS: list = []
_STATE = {"registered": 0}

NO_NUMBA_ENV = "COURSEKEEPER_NO_NUMBA"
"""Environment variable: set to a non-empty value to never use numba."""

VECTOR_WIDTH_ENV = "COURSEKEEPER_VECTOR_WIDTH"
"""Environment variable: ``256`` keeps LLVM's preferred vector width (see above)."""

CACHE_ENV = "COURSEKEEPER_CACHE_DIR"
"""Environment variable: base folder of the compiled-code cache."""

KERNEL_OPTIONS = {"error_model": "numpy", "fastmath": {"contract"}}
"""numba options of every kernel: IEEE division (x/0 -> inf, as numpy) instead of
Python's ZeroDivisionError checks, which would also block vectorisation."""

INLINE = "never"
"""numba-IR inlining of kernels: off. ``"always"`` makes the batch loop take minutes
to compile and run slower; LLVM inlines them instead (:data:`INLINE_THRESHOLD`)."""

INLINE_THRESHOLD = 5000
"""LLVM inlining threshold while the batch loop compiles. At LLVM's default the
closed-loop kernels stay out-of-line calls (several per RK4 stage, each passing its
arguments through memory), about 25 % slower. :class:`inline_threshold` sets it for
the duration of a compilation only."""

DEFAULT_INLINE_THRESHOLD = 225
"""LLVM's default ``-inline-threshold``, restored after a compilation."""


def kernel(fn=None, **options):
    """Record ``fn`` as a kernel (see the module docstring) and return it unchanged.

    Used bare (``@kernel``) or with numba options for its compiled form
    (``@kernel(fastmath={"reassoc"})``), which are added to :data:`KERNEL_OPTIONS`.

    Parameters
    ----------
    fn : callable, optional
        The kernel; None when used with options (then a decorator is returned).
    **options
        numba options for the compiled form of this kernel only.
    """
    def record(f):
        _KERNELS.append((f, {**KERNEL_OPTIONS, **options}))
        return f

    return record if fn is None else record(fn)


def minimum(a, b):
    """Elementwise minimum for kernels: :func:`numpy.minimum` in numpy.

    Compiled, it is the select ``a if a < b else b`` (one ``minsd``): numba's own
    scalar ``np.minimum`` checks for NaN with branches and costs several times more
    in the inner loop. The two agree on every non-NaN input.

    Parameters
    ----------
    a, b : float or ndarray
        Operands, of one unit.
    """
    return np.minimum(a, b)


def maximum(a, b):
    """Elementwise maximum for kernels (see :func:`minimum`): :func:`numpy.maximum`.

    Parameters
    ----------
    a, b : float or ndarray
        Operands, of one unit.
    """
    return np.maximum(a, b)


def sign(x):
    """Sign for kernels: :func:`numpy.sign` in numpy; a select when compiled.

    Parameters
    ----------
    x : float or ndarray
        Argument.
    """
    return np.sign(x)


def select(cond, a, b):
    """``a`` where ``cond``, else ``b``, for kernels: :func:`numpy.where` in numpy.

    A 0-d result comes back as a numpy scalar. Compiled, it is ``a if cond else b``
    (one select or blend instruction, no branch): both operands are computed, so
    each must be harmless (finite) even where it is not chosen.

    Parameters
    ----------
    cond : bool or ndarray of bool
        Condition.
    a, b : float or ndarray
        Values taken where ``cond`` is true and where it is false.
    """
    out = np.where(cond, a, b)
    return out[()] if out.ndim == 0 else out


def compiled_form(fn):
    """Record the decorated typing function as ``fn``'s form in compiled code.

    ``@compiled_form(select)`` over ``def _select(cond, a, b): return lambda cond, a, b:
    ...`` makes numba compile calls of :func:`select` to the returned function
    (``numba.extending.overload``, registered by :func:`register_kernels`); the numpy
    form is ``fn`` itself. Lower modules register their own primitives this way (as
    :mod:`coursekeeper.numerics.elementary` does for ``tanh``), so this module imports
    none of them.

    Parameters
    ----------
    fn : callable
        The numpy primitive whose compiled form the decorated function gives.
    """
    def record(typing_function):
        _COMPILED_FORMS.append((fn, typing_function))
        return typing_function

    return record


_COMPILED_FORMS: list = []


@compiled_form(select)
def _select(cond, a, b):
    return lambda cond, a, b: a if cond else b


@compiled_form(sign)
def _sign(x):
    return lambda x: 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@compiled_form(minimum)
def _minimum(a, b):
    return lambda a, b: a if a < b else b


@compiled_form(maximum)
def _maximum(a, b):
    return lambda a, b: a if a > b else b


def _register_primitives() -> None:
    from numba.extending import overload

    for fn, typing_function in _COMPILED_FORMS:
        overload(fn, jit_options=KERNEL_OPTIONS)(typing_function)


def prefer_wide_vectors() -> bool:
    """Ask numba for 512-bit vectors on an AVX-512 host (module docstring); True if set.

    Sets ``NUMBA_CPU_FEATURES`` to the host's features plus ``-prefer-256-bit``
    unless the user set it, or ``NUMBA_CPU_NAME``, or ``COURSEKEEPER_VECTOR_WIDTH=256``.
    """
    if os.environ.get(VECTOR_WIDTH_ENV, "").strip() == "256":
        return False
    current = os.environ.get("NUMBA_CPU_FEATURES")
    if current is not None:
        return current.endswith(",-prefer-256-bit")
    if os.environ.get("NUMBA_CPU_NAME"):
        return False
    try:
        import llvmlite.binding as ll

        features = ll.get_host_cpu_features()
    except (ImportError, RuntimeError):  # pragma: no cover - no host feature detection
        return False
    if not features.get("avx512f", False):
        return False
    os.environ["NUMBA_CPU_FEATURES"] = features.flatten() + ",-prefer-256-bit"
    return True


def import_numba():
    """``import numba``, after :func:`prefer_wide_vectors`; the package's one way in."""
    prefer_wide_vectors()
    import numba

    _listen_for_compiles(numba)
    return numba


COMPILE_TIMES_FILE = "compile_times.json"
"""File, in the cache folder, of the last measured compile time of each entry point, s."""

DEFAULT_COMPILE_SECONDS = 10.0
"""Compile time expected of the first entry point a process compiles that was never
compiled here before, s (measured on the project's shared 2-core machine: 6 to 15 s for
the first batch-loop controller kind, which compiles the kernels they share)."""

DEFAULT_LATER_COMPILE_SECONDS = 4.0
"""Compile time expected of a later entry point in the same process, never compiled here
before, s (the second to fourth laws of a first ``paper`` run took about 4 s each: the
shared kernels are compiled once)."""

_NOTICE = {"callback": None, "told": False, "depth": 0, "start": 0.0, "label": "",
           "times": {}, "installed": False}


def set_compile_notice(callback) -> None:
    """Tell ``callback(text)`` when the engine compiles (not when it loads the cache).

    The first compilation in the process is announced as ``compiling the simulation
    engine (once, about N s for LABEL; cached in FOLDER for later runs)``, each later one
    as ``compiling LABEL (about N s)``, and each end as ``compiled LABEL in T s``;
    ``N`` is the time measured at the last compilation here, else
    :data:`DEFAULT_COMPILE_SECONDS`.

    Parameters
    ----------
    callback : callable or None
        Called with one line of text; None: silent (the default).
    """
    _NOTICE["callback"] = callback


def compile_times() -> dict:
    """Compile time of each entry point compiled in this process, s, by label."""
    return dict(_NOTICE["times"])


_KIND_LABELS: dict = {}


def label_kinds(labels: dict) -> None:
    """Names of the integer kinds compiled in as literals, for the compile notices.

    The engines register the autopilots' labels (``{3: "ASMC+NDO", ...}``), so a notice
    reads ``batch._lane_loop[ASMC+NDO]`` rather than ``[kind 3]`` (this module knows no
    autopilot).

    Parameters
    ----------
    labels : dict of int to str
        Kind -> label.
    """
    _KIND_LABELS.update({int(k): str(v) for k, v in labels.items()})


def _label(data) -> str:
    fn = data["dispatcher"].py_func
    literal = [a for a in data["args"] if type(a).__name__.startswith("IntegerLiteral")]
    value = literal[0].literal_value if literal else None
    kind = f"[{_KIND_LABELS.get(value, f'kind {value}')}]" if literal else ""
    return f"{fn.__module__.rsplit('.', 1)[-1]}.{fn.__name__}{kind}"


def _times_file(data) -> Path:
    """The compile-times file beside the dispatcher's own cache (a temporary folder if
    it has none)."""
    folder = getattr(getattr(data["dispatcher"], "_cache", None), "_cache_path", None)
    return Path(folder or tempfile.gettempdir()) / COMPILE_TIMES_FILE


def _read_times(path: Path) -> dict:
    import json

    try:
        data = json.loads(path.read_text())
        return {str(k): float(v) for k, v in data.items()} if isinstance(data, dict) else {}
    except (OSError, ValueError, TypeError):
        return {}


def _on_compile_start(data) -> None:
    import time

    _NOTICE["depth"] += 1
    if _NOTICE["depth"] != 1:  # a kernel compiled inside an entry point: part of it
        return
    label = _label(data)
    _NOTICE["label"], _NOTICE["start"] = label, time.perf_counter()
    say = _NOTICE["callback"]
    if say is None:
        return
    path = _times_file(data)
    est = _read_times(path).get(
        label, DEFAULT_LATER_COMPILE_SECONDS if _NOTICE["told"] else DEFAULT_COMPILE_SECONDS)
    if not _NOTICE["told"]:
        _NOTICE["told"] = True
        say(f"compiling the simulation engine (once, about {est:.0f} s for {label}; "
            f"cached in {path.parent} for later runs)")
    else:
        say(f"compiling {label} (about {est:.0f} s)")


def _on_compile_end(data) -> None:
    import json
    import time

    _NOTICE["depth"] -= 1
    if _NOTICE["depth"] != 0:
        return
    label, took = _NOTICE["label"], time.perf_counter() - _NOTICE["start"]
    _NOTICE["times"][label] = took
    path = _times_file(data)
    try:
        path.write_text(json.dumps({**_read_times(path), label: round(took, 2)}, indent=1))
    except OSError:
        pass
    if _NOTICE["callback"] is not None:
        _NOTICE["callback"](f"compiled {label} in {took:.1f} s")


def _listen_for_compiles(numba) -> None:
    """Register the ``numba:compile`` listener of :func:`set_compile_notice` (once)."""
    if _NOTICE["installed"]:
        return
    from numba.core import event

    class _Listener(event.Listener):
        def on_start(self, ev):
            _on_compile_start(ev.data)

        def on_end(self, ev):
            _on_compile_end(ev.data)

    event.register("numba:compile", _Listener())
    _NOTICE["installed"] = True


def numba_available() -> bool:
    """True if numba can be imported (checked without importing it) and is not disabled."""
    if os.environ.get(NO_NUMBA_ENV):
        return False
    return importlib.util.find_spec("numba") is not None


def register_kernels() -> None:
    """Make every recorded kernel callable from numba-compiled code (idempotent).

    Kernels recorded since the last call (a module imported later: the package imports
    its modules lazily) are registered too, each once.
    """
    done = int(_STATE["registered"])
    if done == len(_KERNELS):
        return
    import_numba()
    from numba.extending import register_jitable

    if done == 0:
        _register_primitives()
    for fn, options in _KERNELS[done:]:
        register_jitable(inline=INLINE, **options)(fn)
    _STATE["registered"] = len(_KERNELS)


def _package_kernel_sources() -> set:
    """Every module of this package that defines a kernel, found by reading the sources:
    the same set whatever has been imported yet (the package imports lazily), so the
    cache folder does not depend on the order in which a command imported its modules."""
    if "sources" not in _STATE:
        package = Path(__file__).resolve().parents[1]
        decorated = re.compile(r"^@(?:_jit\.)?kernel\b", re.M)
        _STATE["sources"] = {str(f) for f in sorted(package.rglob("*.py"))
                             if decorated.search(f.read_text(encoding="utf-8"))}
    return _STATE["sources"]


def _fingerprint(extra_files=()) -> str:
    numba = import_numba()

    files = ({inspect.getsourcefile(fn) for fn, _ in _KERNELS} | _package_kernel_sources()
             | {str(f) for f in extra_files})
    files.add(__file__)
    digest = hashlib.sha256(numba.__version__.encode())
    digest.update(sys.version.encode())
    for name in sorted(f for f in files if f):
        digest.update(name.encode())
        digest.update(Path(name).read_bytes())
    return digest.hexdigest()[:16]


KEEP_CACHES = 8
"""Fingerprinted cache folders kept side by side (the most recently used); older
ones, left by earlier versions of the kernels, are removed."""


def prune_caches(base: Path, current: Path, keep: int = KEEP_CACHES) -> list[Path]:
    """Remove all but the ``keep`` most recently used ``numba-*`` folders under ``base``.

    ``current`` (the folder in use) is always kept and counts as the newest. Errors
    (a folder another process is removing, no permission) are ignored.

    Parameters
    ----------
    base : Path
        Folder holding the ``numba-<fingerprint>`` cache folders.
    current : Path
        Cache folder in use.
    keep : int, optional
        Number of folders kept (default :data:`KEEP_CACHES`).

    Returns
    -------
    list of Path
        The folders removed.
    """
    try:
        others = [p for p in base.glob("numba-*") if p.is_dir() and p != current]
        others.sort(key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return []
    removed = others[max(keep - 1, 0):]
    for folder in removed:
        shutil.rmtree(folder, ignore_errors=True)
    return removed


def cache_dir(extra_files=()) -> Path:
    """Folder of the compiled-code cache for the current kernel sources.

    ``$COURSEKEEPER_CACHE_DIR``, else ``$NUMBA_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/coursekeeper`` (``~/.cache/coursekeeper``), with a
    ``numba-<fingerprint>`` subfolder; a temporary folder if none is writable.
    The folder's time stamp is renewed on each use, and once per process the
    folders of older kernel versions beyond :data:`KEEP_CACHES` are removed
    (:func:`prune_caches`), so that edits and upgrades do not pile up binaries.

    Parameters
    ----------
    extra_files : iterable of str or Path, optional
        Source files hashed into the fingerprint besides the kernels' modules (the
        module of the function being compiled).
    """
    base = os.environ.get(CACHE_ENV) or os.environ.get("NUMBA_CACHE_DIR")
    if not base:
        xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        base = os.path.join(xdg, "coursekeeper")
    path = Path(base) / f"numba-{_fingerprint(extra_files)}"
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".write-test-{os.getpid()}"  # one per process: workers race
        probe.write_text("")
        probe.unlink()
        os.utime(path)
        if not _STATE.get("pruned"):
            _STATE["pruned"] = True
            prune_caches(path.parent, path)
    except OSError:
        path = Path(tempfile.gettempdir()) / "coursekeeper-numba" / path.name
        path.mkdir(parents=True, exist_ok=True)
    return path


class inline_threshold:
    """Context manager: LLVM's ``-inline-threshold`` set to ``value`` for its duration.

    Parameters
    ----------
    value : int, optional
        Inline threshold while the context is active (default :data:`INLINE_THRESHOLD`);
        on exit it returns to :data:`DEFAULT_INLINE_THRESHOLD`.
    """

    def __init__(self, value: int = INLINE_THRESHOLD):
        self.value = value

    def __enter__(self):
        import llvmlite.binding

        llvmlite.binding.set_option("coursekeeper", f"-inline-threshold={self.value}")
        return self

    def __exit__(self, *exc):
        import llvmlite.binding

        llvmlite.binding.set_option("coursekeeper",
                                    f"-inline-threshold={DEFAULT_INLINE_THRESHOLD}")
        return False


def njit(fn, **options):
    """``numba.njit(fn, cache=True, **options)`` with the fingerprinted cache folder.

    The kernels are registered first, so ``fn`` may call any of them; its compilations
    are locked across processes (:func:`_compile_once_across_processes`).

    Parameters
    ----------
    fn : callable
        Function to compile.
    **options
        Further options of ``numba.njit``.
    """
    numba = import_numba()
    from numba.core import config

    register_kernels()
    options = {**KERNEL_OPTIONS, "cache": True, **options}
    old = config.CACHE_DIR
    folder = cache_dir([inspect.getsourcefile(fn)])
    config.CACHE_DIR = str(folder)
    try:
        dispatcher = numba.njit(**options)(fn)
    finally:
        config.CACHE_DIR = old
    _compile_once_across_processes(dispatcher, folder, f"{fn.__module__}.{fn.__qualname__}")
    return dispatcher


_COMPILING = threading.local()  # this thread's depth of locked compilations


def _compile_once_across_processes(dispatcher, folder: Path, name: str) -> None:
    """Make processes sharing the cache folder compile ``dispatcher``'s entry points once.

    Its ``compile`` (what numba calls on a signature it has not got in memory: it loads
    the disk cache, or compiles and saves) runs under an exclusive lock on a file in
    ``folder`` named by ``name`` and the signature (other signatures, e.g. another
    autopilot's loop, compile meanwhile), so a second process (a pytest-xdist worker, a
    Dask worker on the same machine) waits for the first and then loads what it saved
    instead of compiling the same code again (it is told, when a notice callback is set).
    Compilations nested in a locked one (callees) take no lock: a process never waits
    while it holds a lock, so no two can wait for each other. Where ``fcntl`` is missing
    (Windows) or the lock file cannot be opened, processes compile independently, as
    numba alone does.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        return
    unlocked = dispatcher.compile

    def compile(sig):
        if getattr(_COMPILING, "depth", 0):
            return unlocked(sig)
        key = hashlib.sha1(str(sig).encode()).hexdigest()[:12]
        lock_path = folder / f"{name}-{key}.lock"
        try:
            handle = open(lock_path, "a")  # noqa: SIM115 - held for the compilation
        except OSError:
            return unlocked(sig)
        with handle:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                say = _NOTICE["callback"]
                if say is not None:
                    say(f"waiting for another process compiling {name}")
                fcntl.flock(handle, fcntl.LOCK_EX)
            _COMPILING.depth = 1
            try:
                return unlocked(sig)
            finally:
                _COMPILING.depth = 0  # the lock goes with the file's closing

    dispatcher.compile = compile


__all__ = ["CACHE_ENV", "COMPILE_TIMES_FILE", "DEFAULT_COMPILE_SECONDS",
           "DEFAULT_INLINE_THRESHOLD", "DEFAULT_LATER_COMPILE_SECONDS",
           "INLINE", "INLINE_THRESHOLD", "KEEP_CACHES",
           "KERNEL_OPTIONS", "NO_NUMBA_ENV", "VECTOR_WIDTH_ENV", "cache_dir", "compiled_form",
           "compile_times", "import_numba", "inline_threshold", "kernel", "label_kinds", "maximum",
           "minimum",
           "njit", "set_compile_notice",
           "numba_available", "prefer_wide_vectors", "prune_caches", "register_kernels", "select",
           "sign"]
