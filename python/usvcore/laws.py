"""Your own control law in the loop: :class:`PythonLaw` (a plain Python function) and
:class:`CompiledLaw` (a C function: a numba ``cfunc`` or a raw address), run by the same core
loop, on the same plant, disturbance, trajectory and metrics as the built-in C1-C3.

A law gives ``tau`` from the time, the measured state and the reference, and the derivative of
its own states ``z`` (an integral, an observer, a filter: at most :data:`MAX_STATES`), which
the core integrates with RK4 together with the plant. It is called at every RK4 stage, as the
built-in laws are (and at the control instants under ``sampling=SampledControl(T)``)::

    def pd(t, eta, nu, ref, z):              # eta, nu: (3,); ref: (3, 3) eta_d, -dot, -ddot
        return 50.0 * (ref[0] - eta) - 20.0 * nu          # tau; or (tau, z_dot[, d_hat])

    usvcore.simulate("SET1", usvcore.PythonLaw(pd))

A compiled law has the C signature (:data:`LAW_SIGNATURE` in numba's notation)::

    void law(double t, const double *eta, const double *nu, const double *ref /* 9 */,
             const double *z, const double *params, double *tau, double *z_dot, double *d_hat);

``eta`` is followed by ``cos psi`` and ``sin psi`` (``eta[3]``, ``eta[4]``): the rotation
``R(psi)`` of (2) that the core computes for the plant anyway, so a law need not call ``cos``
and ``sin`` itself (one that ignores them reads three values, as the signature says).
It runs with the interpreter released, so batches of it use every thread. ``d_hat`` (3
values) is optional: a law that leaves it untouched has no disturbance estimate. ``tau``,
``z_dot`` and ``d_hat`` arrive filled with NaN, so an output the law forgets is reported.
``params`` has ``len(params)`` entries (followed by one NaN, so that it is a valid pointer
when empty); ``z`` has ``n_states`` (a valid pointer when 0).

A disturbance estimate is given at every call or at none: a law that returns ``d_hat`` at
some calls and not at others (a :class:`PythonLaw` returning ``(tau, z_dot, d_hat)`` at some
calls and ``(tau, z_dot)`` at others, a compiled law writing ``d_hat`` at some calls), or
writes it only in part, stops its run with :class:`LawError`: the recorded estimate and the
observer error computed from it would otherwise hold zeros where it gave none.

The object that owns a compiled law's code (a ctypes callback, a numba ``cfunc``) is kept
alive by the law, by its :meth:`CompiledLaw.with_params` copies and by every run made from
it. A raw address (an ``int``, a ``ctypes.c_void_p``) keeps nothing alive, and is checked as
far as can be known: not null, not in the low pages, within the user-space address range,
and (on Linux) inside an executable mapping of the process; that it is a function of the
right signature cannot be checked.

Errors: bad parameters raise :class:`ConfigurationError` (or ``TypeError``) naming the
parameter; a law that raises, or returns the wrong shape, type or a non-finite value, stops
its run with :class:`LawError`, naming the law and the time (the user's exception is its
``__cause__``, with its traceback). A :class:`PythonLaw`'s outputs must be real numbers: a
complex, boolean or text value is refused, not converted (numpy would drop an imaginary part,
read ``True`` as 1, parse ``"1.0"``), and so is a masked array; entries of other types go
through ``float()`` (an exception it raises is the ``__cause__``, as is one ``numpy.asarray``
raises on an output, e.g. a ragged list or a failing ``__array__``). The same values are
refused as ``params`` and ``initial_state`` (:class:`ConfigurationError`); an
``initial_state`` callable that raises stops its run with :class:`LawError` (the exception its
``__cause__``), as a law that raises during the run does. In a batch, only that run is marked
``"failed"``.

Neither kind of law can be written to a TOML scenario; a result file records the law's name.
numba is optional: ``pip install numba`` (or, from a checkout of usvcore, ``pip install
'.[jit]'``, its ``jit`` extra).

A law's ``params`` may be given by name with :class:`usvcore.LawParams`: named blocks (the
vessel's matrices, the gains) packed into one array, with offsets that a numba law uses as
compile-time constants instead of hand-counted indices.
"""

from __future__ import annotations

import ctypes
import importlib
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from .errors import ConfigurationError
from .law_params import LawParams, _unreal, real_floats

#: The numba signature of a compiled law (``numba.cfunc(LAW_SIGNATURE)``).
LAW_SIGNATURE = "void(float64, " + ", ".join(["CPointer(float64)"] * 8) + ")"

#: The most states a law may have (the core's loop state reserves this many).
MAX_STATES: int = _core.MAX_LAW_STATES

LawError = _core.LawError

#: How to install numba: from a package index, or as the ``jit`` extra of a checkout of usvcore.
JIT_EXTRA = "pip install numba (the jit extra: pip install '.[jit]' from a checkout of usvcore)"

# Placeholder controller of a run driven by a law: the core runs the law in its place.
_PLACEHOLDER = {"kind": "open_loop", "tau": [0.0, 0.0, 0.0]}

#: The lowest function address of a compiled law (below: the null page region no process
#: maps; 64 KiB, 4 GiB on 64-bit macOS) and the end of the user-space address range.
MIN_ADDRESS: int = _core.Law.MIN_ADDRESS
MAX_ADDRESS: int = _core.Law.MAX_ADDRESS

# The ctypes argument types of LAW_SIGNATURE: a double, then eight pointers.
_N_POINTERS = 8


def _n_states(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"n_states: law {name!r}: expected an int, got {type(value).__name__}")
    n = int(value)
    if not 0 <= n <= MAX_STATES:
        raise ConfigurationError(
            f"n_states: law {name!r}: expected 0 to {MAX_STATES} states (the core's cap), got {n}"
        )
    return n


def _state(value: Any, n: int, name: str, what: str) -> NDArray[np.float64]:
    unreal = _unreal(value)
    if unreal is not None:
        raise ConfigurationError(
            f"initial_state: law {name!r}: {what} is not an array of floats: {unreal}"
        )
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ConfigurationError(
            f"initial_state: law {name!r}: {what} is not an array of floats: {exc}"
        ) from None
    if arr.shape != (n,):
        raise ConfigurationError(
            f"initial_state: law {name!r}: {what} has shape {arr.shape}, expected ({n},) "
            f"(n_states = {n})"
        )
    if not np.all(np.isfinite(arr)):
        raise ConfigurationError(f"initial_state: law {name!r}: {what} is not finite: {arr}")
    arr = arr.copy()
    arr.setflags(write=False)
    return arr


class _Law:
    """What both kinds of law share: name, states, initial state, and the core's view."""

    kind = "law"
    model = None
    name: str
    n_states: int
    initial_state: NDArray[np.float64] | Callable[..., Any] | None

    def _init_states(self, n_states: Any, initial_state: Any) -> None:
        self.n_states = _n_states(n_states, self.name)
        if initial_state is None or callable(initial_state):
            self.initial_state = initial_state
        else:
            self.initial_state = _state(initial_state, self.n_states, self.name, "the array")

    def initial_state_at(self, eta0: ArrayLike, nu0: ArrayLike) -> NDArray[np.float64]:
        """The law's states at ``t = 0`` for the initial pose ``eta0`` and velocity ``nu0``."""
        init = self.initial_state
        if init is None:
            return np.zeros(self.n_states)
        if callable(init):
            try:
                value = init(np.array(eta0, dtype=np.float64), np.array(nu0, dtype=np.float64))
            except Exception as exc:  # the run's LawError, as a law raising during the run
                raise LawError(
                    f"initial_state: law {self.name!r}: initial_state(eta0, nu0) raised {exc!r}"
                ) from exc
            return _state(
                value,
                self.n_states,
                self.name,
                "the value of initial_state(eta0, nu0)",
            )
        return init

    def to_core(self) -> dict[str, Any]:
        """The controller argument of a core run (a placeholder: the law runs in its place)."""
        return dict(_PLACEHOLDER)

    def core_law(self, x0: ArrayLike) -> _core.Law:
        """The law as the core takes it, for a run starting at ``x0 = [eta0, nu0]``."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, n_states={self.n_states})"


class PythonLaw(_Law):
    """A control law written as a plain Python function.

    Parameters
    ----------
    fn : callable ``fn(t, eta, nu, ref, z)``
        Returns ``tau`` (3 values), or ``(tau, z_dot)``, or ``(tau, z_dot, d_hat)``. ``eta``
        and ``nu`` have shape (3,), ``ref`` (3, 3) (rows ``eta_d``, ``eta_d``-dot,
        ``eta_d``-ddot at ``t``), ``z`` (n_states,). A ``d_hat`` is recorded in
        ``res.disturbance_estimate``; it must be given at every call or at none. The values
        must be real numbers (complex, boolean, text and masked values are refused, see the
        module docstring).
    n_states : int
        Number of the law's own states, 0 to :data:`MAX_STATES`.
    initial_state : array (n_states,) or callable ``(eta0, nu0) -> array``, optional
        The states at ``t = 0``; zeros by default.
    name : str, optional
        Default: ``fn.__name__``. Results (and result files) carry it.
    """

    def __init__(
        self,
        fn: Callable[..., Any],
        n_states: int = 0,
        initial_state: ArrayLike | Callable[..., Any] | None = None,
        name: str | None = None,
    ) -> None:
        if not callable(fn):
            raise TypeError(
                f"fn: expected a callable fn(t, eta, nu, ref, z), got {type(fn).__name__}"
            )
        self.fn = fn
        self.name = _law_name(name, getattr(fn, "__name__", "law"))
        self._init_states(n_states, initial_state)

    def core_law(self, x0: ArrayLike) -> _core.Law:
        x = np.asarray(x0, dtype=np.float64)
        return _core.Law(
            name=self.name,
            n_states=self.n_states,
            initial_state=self.initial_state_at(x[:3], x[3:]).tolist(),
            function=self.fn,
        )


def _law_name(name: Any, default: str) -> str:
    if name is None:
        return default
    if not isinstance(name, str) or not name:
        raise TypeError(f"name: expected a non-empty str, got {name!r}")
    return name


def _numba() -> Any:
    try:
        return importlib.import_module("numba")
    except ImportError:
        raise ImportError(
            "CompiledLaw: compiling a Python function needs numba, which could not be imported: "
            f"{JIT_EXTRA}; or pass a C function (a ctypes function object or its address)"
        ) from None


def _is_cfunc(fn: Any) -> bool:
    return type(fn).__name__ == "CFunc" and hasattr(fn, "_sig") and hasattr(fn, "address")


def _law_types() -> tuple[tuple[Any, ...], Any]:
    sigutils = importlib.import_module("numba.core.sigutils")
    args, ret = sigutils.normalize_signature(LAW_SIGNATURE)
    return tuple(args), ret


class CompiledLaw(_Law):
    """A control law compiled to native code, called by the core with the interpreter released.

    Parameters
    ----------
    fn : numba cfunc, Python function, ctypes function object, int or ctypes.c_void_p
        A ``numba.cfunc`` compiled with :data:`LAW_SIGNATURE`; a Python function of that
        signature (compiled here with numba; what numba cannot compile raises
        :class:`ConfigurationError`, numba's error its ``__cause__``); a ctypes function object
        (its ``argtypes``, if declared, checked against the signature); or the address of a C
        function of that signature (an ``int`` or a ``ctypes.c_void_p``). It must be safe to
        call from several threads at once. The cfunc or ctypes object is kept alive by the law
        and its runs; a raw address owns nothing, and is refused where no process can have
        mapped code (negative, null, below :data:`MIN_ADDRESS`, from :data:`MAX_ADDRESS` on,
        and on Linux outside every executable mapping of the process).
    n_states : int
        Number of the law's own states, 0 to :data:`MAX_STATES`.
    params : array of floats or LawParams
        Passed as ``params`` at every call: one compiled function serves a sweep over gains. The
        law sees ``len(params)`` entries followed by one NaN (a valid pointer when empty). A
        :class:`usvcore.LawParams` (named blocks) is passed as its packed array, and kept as
        :attr:`layout`.
    initial_state : array (n_states,) or callable ``(eta0, nu0) -> array``, optional
        The states at ``t = 0``; zeros by default.
    name : str, optional
        Default: the function's name.

    Attributes
    ----------
    params : ndarray of float64, read-only
        The packed params the function receives.
    layout : LawParams or None
        The named blocks ``params`` was given as (their values are :attr:`params`), or
        ``None`` for a plain array. :meth:`with_params` keeps it: params of another layout
        are refused.

    Notes
    -----
    A law made from a numba cfunc (or a Python function) pickles as its Python function and
    signature and is compiled again where it is unpickled (``sweep`` on processes or Dask);
    one made from a raw address does not pickle.
    """

    def __init__(
        self,
        fn: Any,
        n_states: int = 0,
        params: ArrayLike = (),
        initial_state: ArrayLike | Callable[..., Any] | None = None,
        name: str | None = None,
    ) -> None:
        self.pyfunc: Callable[..., Any] | None = None
        self._cfunc: Any = None
        # What owns the code at the address (a ctypes callback, a numba cfunc), kept alive with
        # the law and handed to every run (None: a raw address, which owns nothing).
        self._owner: Any = None
        checked = False  # whether the address is known to be code (a cfunc numba compiled)
        if isinstance(fn, bool):
            raise TypeError("fn: expected a numba cfunc, a Python function or an address, got bool")
        if isinstance(fn, int | np.integer):
            address, default = int(fn), f"law at {int(fn):#x}"
        elif isinstance(fn, ctypes.c_void_p):
            address = fn.value or 0
            default = f"law at {address:#x}"
        elif isinstance(fn, ctypes._CFuncPtr):  # type: ignore[attr-defined]
            # The pointer the object holds (ctypes.cast would store fn in its own _objects).
            address = ctypes.c_void_p.from_buffer(fn).value or 0
            default = getattr(fn, "__name__", f"law at {address:#x}")
            _check_ctypes_signature(fn, _law_name(name, default))
            self._owner = fn
        elif _is_cfunc(fn):
            self._check_signature(fn, _law_name(name, fn.__name__))
            self._cfunc, self.pyfunc = fn, fn._pyfunc
            address, default = int(fn.address), fn.__name__
            self._owner, checked = fn, True
        elif callable(fn):
            numba = _numba()
            self.pyfunc = fn
            default = getattr(fn, "__name__", "law")
            self._cfunc = _compile(numba, fn, _law_name(name, default))
            address = int(self._cfunc.address)
            self._owner, checked = self._cfunc, True
        else:
            raise TypeError(
                "fn: expected a numba cfunc compiled with usvcore.LAW_SIGNATURE, a Python "
                "function, or a C function: a ctypes function object, or its address (an int "
                f"or a ctypes.c_void_p), got {type(fn).__name__}"
            )
        self.name = _law_name(name, default)
        _check_address(address, self.name, checked)
        self.address = address
        self.layout: LawParams | None = params if isinstance(params, LawParams) else None
        self.params = _params(params, self.name)
        self._init_states(n_states, initial_state)

    @staticmethod
    def _check_signature(fn: Any, name: str) -> None:
        args, ret = _law_types()
        got = fn._sig
        if tuple(got.args) != args or got.return_type != ret:
            raise ConfigurationError(
                f"fn: law {name!r}: the cfunc was compiled with signature {got}, expected "
                f"{LAW_SIGNATURE} (usvcore.LAW_SIGNATURE)"
            )

    def with_params(self, params: ArrayLike | LawParams) -> CompiledLaw:
        """The same compiled function with other ``params`` (no compilation, no new check of
        the function); the copy keeps the function's owner alive as this law does.

        Parameters
        ----------
        params : array of floats or LawParams
            The new params. For a law made with a :class:`usvcore.LawParams`, they must have
            its layout: a ``LawParams`` with the same names, offsets and shapes
            (:meth:`LawParams.replace` makes one), or a plain array of as many floats (read in
            that layout).

        Returns
        -------
        CompiledLaw
            The copy, with :attr:`params` (and :attr:`layout`) replaced.

        Raises
        ------
        ConfigurationError
            If ``params`` is not finite floats, or not of the law's layout.
        """
        new = object.__new__(CompiledLaw)
        new.__dict__.update(self.__dict__)
        new.params = _params(params, self.name)
        if self.layout is not None:
            new.layout = _same_layout(self.layout, params, new.params, self.name)
        elif isinstance(params, LawParams):
            new.layout = params
        return new

    def core_law(self, x0: ArrayLike) -> _core.Law:
        x = np.asarray(x0, dtype=np.float64)
        return _core.Law(
            name=self.name,
            n_states=self.n_states,
            initial_state=self.initial_state_at(x[:3], x[3:]).tolist(),
            address=self.address,
            params=self.params.tolist(),
            owner=self._owner,
        )

    def __reduce__(self) -> Any:
        if self.pyfunc is None:
            raise TypeError(
                f"CompiledLaw {self.name!r} was made from a function address, which does not "
                "travel to another process; make it from a numba cfunc (or a Python function)"
            )
        return (
            _rebuild,
            (
                _by_name(self.pyfunc, self._cfunc),
                LAW_SIGNATURE,
                self.n_states,
                self.params if self.layout is None else self.layout,
                self.initial_state,
                self.name,
            ),
        )


def _compile(numba: Any, fn: Any, name: str) -> Any:
    """``fn`` compiled by numba as a cfunc of :data:`LAW_SIGNATURE`; what numba refuses as a
    :class:`ConfigurationError` naming ``fn`` and the law, numba's error its ``__cause__``."""
    try:
        return numba.cfunc(LAW_SIGNATURE, nopython=True)(fn)
    except Exception as exc:
        lines = [line.strip().rstrip(":") for line in str(exc).splitlines() if line.strip()]
        # numba's first line is often the pipeline stage only ("Failed in nopython mode
        # pipeline (step: ...)"): the next says what failed.
        first = "; ".join(lines[:2] if lines and lines[0].startswith("Failed in") else lines[:1])
        raise ConfigurationError(
            f"fn: law {name!r}: numba could not compile it with usvcore.LAW_SIGNATURE: "
            f"{type(exc).__name__}: {first} (numba's full message is the __cause__)"
        ) from exc


def _same_layout(
    layout: LawParams, params: Any, packed: NDArray[np.float64], name: str
) -> LawParams:
    """The params of a law made with ``layout``: ``params`` if it is a :class:`LawParams` of
    the same layout, ``layout`` holding ``packed`` for a plain array of its size; otherwise
    a :class:`ConfigurationError` saying what differs."""
    if isinstance(params, LawParams):
        if params.layout == layout.layout:
            return params
        mine, theirs = layout.layout, params.layout
        for a, b in zip(mine, theirs, strict=False):
            if a != b:
                differ = (
                    f"block {a[0]!r} at {a[1]} of shape {a[2]}, got block {b[0]!r} at {b[1]} "
                    f"of shape {b[2]}"
                )
                break
        else:
            differ = f"{len(mine)} blocks, got {len(theirs)}"
        raise ConfigurationError(
            f"params: law {name!r} was made with params of another layout: expected {differ} "
            "(LawParams.replace keeps the layout)"
        )
    if packed.size != layout.size:
        raise ConfigurationError(
            f"params: law {name!r} was made with a LawParams of {layout.size} floats, got "
            f"{packed.size}"
        )
    return layout.with_array(packed)


def _params(params: Any, name: str) -> NDArray[np.float64]:
    """``params`` as a read-only 1-D array of finite floats (a :class:`LawParams`: its packed
    array)."""
    if isinstance(params, LawParams):
        return params.array
    p = real_floats(params, f"params: law {name!r}:")
    if p.ndim != 1:
        raise ConfigurationError(f"params: law {name!r}: expected a 1-D array, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ConfigurationError(f"params: law {name!r}: not finite: {p}")
    p = p.copy()
    p.setflags(write=False)
    return p


def _check_ctypes_signature(fn: Any, name: str) -> None:
    """Refuse a ctypes function whose declared argument types are not those of
    :data:`LAW_SIGNATURE` (a double and eight pointers); one that declares none (a function of a
    ``ctypes.CDLL`` without ``argtypes``) cannot be checked."""
    argtypes = getattr(fn, "argtypes", None)
    if argtypes is None:
        return

    def pointer(t: Any) -> bool:
        return isinstance(t, type) and issubclass(t, ctypes._Pointer | ctypes.c_void_p)

    argtypes = tuple(argtypes)
    if (
        len(argtypes) != 1 + _N_POINTERS
        or argtypes[0] is not ctypes.c_double
        or not all(pointer(t) for t in argtypes[1:])
    ):
        got = ", ".join(getattr(t, "__name__", repr(t)) for t in argtypes)
        raise ConfigurationError(
            f"fn: law {name!r}: the ctypes function takes ({got}), expected (c_double, "
            f"{_N_POINTERS} pointers) (usvcore.LAW_SIGNATURE)"
        )


def _check_address(address: int, name: str, compiled: bool) -> None:
    """Refuse a function address no process can have mapped (negative, null, in the low pages,
    beyond the user-space range) and, on Linux, one in no executable mapping of this process
    (unless ``compiled``: numba just made the code)."""
    if address < 0:
        raise ConfigurationError(
            f"fn: law {name!r}: the function address is negative, got {address}"
        )
    if address == 0:
        raise ConfigurationError(f"fn: law {name!r}: the function address is 0 (a null pointer)")
    if address < MIN_ADDRESS:
        raise ConfigurationError(
            f"fn: law {name!r}: the function address {address:#x} is in the null page region "
            f"(below {MIN_ADDRESS:#x}), which no process maps"
        )
    if address >= MAX_ADDRESS:
        raise ConfigurationError(
            f"fn: law {name!r}: the function address {address:#x} is beyond the user-space "
            f"address range (below {MAX_ADDRESS:#x})"
        )
    if not compiled and _executable(address) is False:
        raise ConfigurationError(
            f"fn: law {name!r}: the function address {address:#x} is in no executable mapping "
            "of this process (/proc/self/maps): calling it would crash"
        )


def _executable(address: int) -> bool | None:
    """Whether ``address`` lies in an executable mapping of this process, from Linux's
    ``/proc/self/maps`` (``None`` where that cannot be read)."""
    try:
        with open("/proc/self/maps", encoding="ascii", errors="replace") as maps:
            for line in maps:
                span, perms = line.split(maxsplit=2)[:2]
                lo, hi = span.split("-")
                if int(lo, 16) <= address < int(hi, 16):
                    return "x" in perms
    except (OSError, ValueError):
        return None
    return False


def _by_name(pyfunc: Any, cfunc: Any) -> Any:
    """What travels for the function: ``(module, qualname)`` when the module holds the cfunc
    under the function's name (``@numba.cfunc`` shadows the Python function there, so pickle
    could not find it by name), else the Python function itself."""
    module, qualname = getattr(pyfunc, "__module__", None), getattr(pyfunc, "__qualname__", "")
    if module and "<" not in qualname:
        try:
            obj: Any = importlib.import_module(module)
            for part in qualname.split("."):
                obj = getattr(obj, part)
        except (ImportError, AttributeError):
            return pyfunc
        if obj is cfunc and cfunc is not None:
            return (module, qualname)
    return pyfunc


def _rebuild(
    pyfunc: Any, signature: str, n_states: int, params: Any, initial_state: Any, name: str
) -> CompiledLaw:
    """Unpickle a :class:`CompiledLaw`: compile its Python function again (or import the
    module that compiles it)."""
    if isinstance(pyfunc, tuple):
        module, qualname = pyfunc
        obj: Any = importlib.import_module(module)
        for part in qualname.split("."):
            obj = getattr(obj, part)
        pyfunc = obj
    if signature != LAW_SIGNATURE:
        raise ConfigurationError(
            f"fn: law {name!r} was pickled with signature {signature}, this usvcore expects "
            f"{LAW_SIGNATURE}"
        )
    return CompiledLaw(pyfunc, n_states, params, initial_state, name)


Law = PythonLaw | CompiledLaw


def is_law(obj: Any) -> bool:
    """Whether ``obj`` is a user law (:class:`PythonLaw` or :class:`CompiledLaw`)."""
    return isinstance(obj, _Law)


__all__ = [
    "JIT_EXTRA",
    "LAW_SIGNATURE",
    "MAX_ADDRESS",
    "MAX_STATES",
    "MIN_ADDRESS",
    "CompiledLaw",
    "Law",
    "LawError",
    "PythonLaw",
    "is_law",
]
