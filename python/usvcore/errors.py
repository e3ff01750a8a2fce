"""Exceptions of usvcore.

Every usvcore error derives from :class:`UsvcoreError`, itself a :class:`ValueError`:

- :class:`ConfigurationError`: bad input; the message names the parameter, the value and what
  was expected.
- :class:`MemoryLimitError`: a run whose records would not fit; the message says what would.
- :class:`DesignError`: the observer-gain design (LMI (29)-(31)) failed, and why.
- :class:`DivergenceError`: a quantity asked of a diverged run (its MIAC) does not exist.
- :class:`LawError`: a user's control law (:class:`usvcore.PythonLaw`, ...) failed in a run.

One warning: :class:`PythonLawSerialWarning` (a :class:`UserWarning`), when runs of Python laws
are asked to go in parallel on threads, where they take turns at the interpreter.

The first three and :class:`LawError` are declared once in the compiled core so that core
errors map to them directly; an argument of the wrong type is a :class:`TypeError`.

Fields of an error
------------------
An error raised by the core carries its fields as attributes besides the message, so that a
caller need not read the message to tell errors apart (the names are :data:`ATTRIBUTES`):

============== =========================================================================
``kind``       the core's name of the kind of error (``'NotPositive'``, ``'NotMultiple'``,
               ``'WrongType'``, ``'TooLarge'``, ``'Law'``, ...), stable where the wording
               of the message is not
``parameter``  the setting or argument the error is about, as the message names it at its
               head (``'dt'``, ``'sampling.period'``, ``'tau[2, 1]'``); for a user law's
               failure the output at fault (``'tau'``, ``'z_dot'``, ``'d_hat'``)
``got``        the value the parameter was given (a float, an int, a str such as a type's
               name, a tuple such as a shape)
``expected``   what it had to be: a bound or a unit (``dt`` for a period that is not a
               whole multiple of it), a count, a type, a shape, the choices; for
               :class:`MemoryLimitError` the ``record_every`` that would fit
``reason``     the message without the parameter's name in front of it (the whole message
               when it does not start with it)
============== =========================================================================

Each is ``None`` where it does not apply. They are set on every usvcore exception the core
raises, the :class:`TypeError` of a wrong type included, and are ``None`` on the classes, so
an error raised by the Python layer has them too, all ``None``. For example::

    try:
        usvcore.simulate("SET1", "dobsmc", sampling=usvcore.SampledControl(period=0.0025))
    except usvcore.ConfigurationError as err:
        err.kind, err.parameter, err.got, err.expected
        # ('NotMultiple', 'sampling.period', 0.0025, 0.001)
"""

from __future__ import annotations

from typing import TypeVar

from ._core import ERROR_ATTRIBUTES, ConfigurationError, LawError, MemoryLimitError, UsvcoreError

#: The fields every usvcore exception carries as attributes (see the module docs).
ATTRIBUTES: tuple[str, ...] = tuple(ERROR_ATTRIBUTES)

_E = TypeVar("_E", bound=Exception)


class DesignError(UsvcoreError):
    """The observer design problem is ill-posed, infeasible, or its solver failed."""


class DivergenceError(UsvcoreError):
    """A metric of a run that diverged: over ``[0, t_final]`` it does not exist."""


def renamed(err: _E, parameter: str) -> _E:
    """The error ``err`` of the core about ``parameter`` instead of ``err.parameter``.

    For a front end whose setting reaches the core under another name (an environment's
    ``control_period`` is the ``duration`` of a plant's step): the same class and fields, the
    message naming ``parameter`` where the core's named its own.

    Parameters
    ----------
    err : Exception
        An error raised by the core (with the attributes of :data:`ATTRIBUTES`).
    parameter : str
        The name to give the parameter.

    Returns
    -------
    Exception
        A new exception of ``err``'s class: its message is ``parameter`` and the reason, as
        the core joins them (``"control_period: must be > 0, got 0"`` for ``"duration: must
        be > 0, got 0"``), or ``parameter`` before the whole message when that did not start
        with the parameter's name; its attributes are ``err``'s, with ``parameter``.
    """
    message = str(err)
    own = getattr(err, "parameter", None)
    reason = getattr(err, "reason", None)
    if own is not None and reason is not None and message.startswith(own) and reason != message:
        text = parameter + message[len(own) : len(message) - len(reason)] + reason
    else:
        text = f"{parameter}: {message}"
    new = type(err)(text)
    for name in ATTRIBUTES:
        setattr(new, name, getattr(err, name, None))
    setattr(new, "parameter", parameter)  # noqa: B010 (a TypeError's attribute, to mypy)
    return new


class PythonLawSerialWarning(UserWarning):
    """Runs of :class:`usvcore.PythonLaw` asked to go in parallel on threads of one process.

    A Python law is called with the interpreter held, so runs of Python laws on several
    threads take turns at it: they run one at a time in effect, and slower than on one thread
    (the threads wait on each other at every call). Raised by :func:`usvcore.simulate_batch`
    and :func:`usvcore.sweep` when ``threads`` > 1 (or a thread pool of more than one worker)
    is asked for a batch of two or more runs of Python laws, and by :func:`usvcore.sweep` when
    it cannot start worker processes for them. A :class:`usvcore.CompiledLaw` releases the
    interpreter and runs on every thread.

    To run Python laws in parallel, use :func:`usvcore.sweep` (its default runs them on worker
    processes), or write the law as a :class:`usvcore.CompiledLaw`. To silence it, pass
    ``threads=1`` (or filter it with :func:`warnings.filterwarnings`).
    """


__all__ = [
    "ATTRIBUTES",
    "ConfigurationError",
    "DesignError",
    "DivergenceError",
    "LawError",
    "MemoryLimitError",
    "UsvcoreError",
    "renamed",
    "PythonLawSerialWarning",
]
