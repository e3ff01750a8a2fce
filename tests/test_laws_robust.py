"""User laws that must not crash, leak a foreign exception or give a silently wrong result
(issue 25): the owner of a compiled law's code is kept alive, addresses no process can have
mapped are refused, empty ``params`` and ``z`` are valid pointers, a disturbance estimate is
given at every call or at none, a Python law's outputs are real numbers, numba's compile
errors become usvcore errors. Crashes are run in a subprocess (a segfault is a signal, never a
test failure of this process)."""

from __future__ import annotations

import ctypes
import decimal
import fractions
import gc
import math
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import usvcore
from usvcore import laws
from usvcore.errors import ConfigurationError


def _subprocess(code: str, timeout: float = 240.0) -> subprocess.CompletedProcess[str]:
    """Run ``code`` in a fresh interpreter; a signal (a crash) fails the test here."""
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert done.returncode >= 0, f"killed by signal {-done.returncode}: {done.stderr[-2000:]}"
    return done


def _run(law, **kw):
    return usvcore.simulate("SET1", law, t_final=kw.pop("t_final", 0.5), **kw)


# --- 1. the owner of a compiled law's code lives as long as the law and its runs -----------

_CTYPES_LAW = """
import ctypes, gc
import numpy as np
import usvcore
from usvcore import _core, _run, simulation

P = ctypes.POINTER(ctypes.c_double)
PROTO = ctypes.CFUNCTYPE(None, ctypes.c_double, *[P] * 8)


def make(name="cb"):
    def cb(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
        for i in range(3):
            tau[i] = 10.0 * (ref[i] - eta[i]) - 5.0 * nu[i]

    return usvcore.CompiledLaw(PROTO(cb), name=name)  # nothing else holds the ctypes object


def run_core(make_core_law):
    # The _core.Law alone (its CompiledLaw gone), then the core's run alone (the _core.Law gone).
    core_law = make_core_law()
    gc.collect()
    prep = simulation._prepare("SET1", "pid", t_final=0.2)
    settings = prep.settings()
    settings["controller"] = {"kind": "open_loop", "tau": [0.0, 0.0, 0.0]}
    settings["law"] = core_law
    del core_law
    run = _core.Run(settings)
    settings["law"] = None
    gc.collect()
    _run.feed(run, prep)
    return _run.result(run.finish(), prep)
"""

_OWNER_CASES = {
    "the law": """
        law = make()
        gc.collect()
        res = usvcore.simulate("SET1", law, t_final=0.2)
    """,
    "a with_params copy": """
        law = make().with_params([1.0, 2.0])
        gc.collect()
        res = usvcore.simulate("SET1", law, t_final=0.2)
    """,
    "the _core.Law and the core's run": """
        res = run_core(lambda: make().core_law(np.zeros(6)))
    """,
    "a batch on 2 threads": """
        scenarios = [usvcore.Scenario("SET1", make(f"cb{i}"), t_final=0.2) for i in range(4)]
        gc.collect()
        batch = usvcore.simulate_batch(scenarios, threads=2, metrics_only=False)
        assert list(batch.status) == ["ok"] * 4, batch.messages
        res = batch.results[3]
        assert all(np.array_equal(r.eta, res.eta) for r in batch.results)
    """,
}


@pytest.mark.parametrize("case", list(_OWNER_CASES))
def test_a_ctypes_callback_lives_as_long_as_the_law_and_its_runs(case: str) -> None:
    code = _CTYPES_LAW + textwrap.dedent(_OWNER_CASES[case]) + "print(res.status, res.eta[-1, 0])"
    done = _subprocess(code)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.startswith("ok "), done.stdout


def test_a_numba_cfunc_lives_as_long_as_the_core_law() -> None:
    pytest.importorskip("numba")
    code = _CTYPES_LAW + textwrap.dedent("""
        import numba

        def make_cfunc():
            @numba.cfunc(usvcore.LAW_SIGNATURE)
            def pd(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
                for i in range(3):
                    tau[i] = 10.0 * (ref[i] - eta[i]) - 5.0 * nu[i]

            return usvcore.CompiledLaw(pd).core_law(np.zeros(6))

        res = run_core(make_cfunc)
        print(res.status, res.eta[-1, 0])
    """)
    done = _subprocess(code)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.startswith("ok "), done.stdout


def test_the_law_and_its_core_law_hold_the_ctypes_object() -> None:
    proto = ctypes.CFUNCTYPE(None, ctypes.c_double, *[ctypes.POINTER(ctypes.c_double)] * 8)
    cb = proto(lambda *a: None)

    def refs() -> int:
        gc.collect()
        return sys.getrefcount(cb)

    before = refs()
    law = usvcore.CompiledLaw(cb)
    copy = law.with_params([1.0])
    core = copy.core_law(np.zeros(6))
    assert refs() == before + 3  # the law, its copy, the _core.Law
    del law, copy
    assert refs() == before + 1
    del core
    assert refs() == before


# --- 2. addresses no process can have mapped ------------------------------------------------


def _c_void_p(address: int) -> ctypes.c_void_p:
    return ctypes.c_void_p(address)


_LOW = f"(below {laws.MIN_ADDRESS:#x}), which no process maps"
_HIGH = f"address range (below {laws.MAX_ADDRESS:#x})"


@pytest.mark.parametrize(
    ("fn", "message"),
    [
        (
            12345,
            f"fn: law 'law at 0x3039': the function address 0x3039 is in the null page region {_LOW}",
        ),
        (1, f"fn: law 'law at 0x1': the function address 0x1 is in the null page region {_LOW}"),
        (
            laws.MIN_ADDRESS - 1,
            f"fn: law 'law at {laws.MIN_ADDRESS - 1:#x}': the function address "
            f"{laws.MIN_ADDRESS - 1:#x} is in the null page region {_LOW}",
        ),
        (
            np.uint16(4096),
            f"fn: law 'law at 0x1000': the function address 0x1000 is in the null page region {_LOW}",
        ),
        (-5, "fn: law 'law at -0x5': the function address is negative, got -5"),
        (np.int64(-1), "fn: law 'law at -0x1': the function address is negative, got -1"),
        (0, "fn: law 'law at 0x0': the function address is 0 (a null pointer)"),
        (
            2**64,
            "fn: law 'law at 0x10000000000000000': the function address 0x10000000000000000 is "
            f"beyond the user-space {_HIGH}",
        ),
        (
            laws.MAX_ADDRESS,
            f"fn: law 'law at {laws.MAX_ADDRESS:#x}': the function address {laws.MAX_ADDRESS:#x} "
            f"is beyond the user-space {_HIGH}",
        ),
        (
            _c_void_p(12345),
            f"fn: law 'law at 0x3039': the function address 0x3039 is in the null page region {_LOW}",
        ),
        (ctypes.c_void_p(None), "fn: law 'law at 0x0': the function address is 0 (a null pointer)"),
    ],
    ids=lambda v: repr(v)[:40],
)
def test_an_address_no_process_can_have_mapped_is_refused(fn, message: str) -> None:
    with pytest.raises(ConfigurationError, match=f"^{re.escape(message)}$"):
        usvcore.CompiledLaw(fn)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc/self/maps is Linux's")
def test_an_address_in_no_executable_mapping_is_refused_on_linux() -> None:
    data = np.zeros(4)  # mapped, but not code
    for address in (data.ctypes.data, laws.MIN_ADDRESS, laws.MAX_ADDRESS - 4096):
        message = (
            f"fn: law 'law at {address:#x}': the function address {address:#x} is in no "
            "executable mapping of this process (/proc/self/maps): calling it would crash"
        )
        with pytest.raises(ConfigurationError, match=f"^{re.escape(message)}$"):
            usvcore.CompiledLaw(address)
        with pytest.raises(ConfigurationError, match=f"^{re.escape(message)}$"):
            usvcore.CompiledLaw(ctypes.c_void_p(address))


def test_the_core_law_refuses_the_same_addresses() -> None:
    kw = {"name": "x", "n_states": 0, "initial_state": []}
    low = (
        f'fn: law "x": the function address 0x3039 is in the null page region (below '
        f"{laws.MIN_ADDRESS:#x}), which no process maps"
    )
    with pytest.raises(ConfigurationError, match=f"^{re.escape(low)}$"):
        usvcore._core.Law(address=12345, **kw)
    high = (
        f'fn: law "x": the function address {laws.MAX_ADDRESS:#x} is beyond the user-space '
        f"address range (below {laws.MAX_ADDRESS:#x})"
    )
    with pytest.raises(ConfigurationError, match=f"^{re.escape(high)}$"):
        usvcore._core.Law(address=laws.MAX_ADDRESS, **kw)


@pytest.mark.parametrize(
    "case",
    [
        "usvcore.simulate('SET1', usvcore.CompiledLaw(12345), t_final=0.1)",
        "usvcore.simulate_batch([usvcore.Scenario('SET1', usvcore.CompiledLaw(2**64))] * 2)",
        "usvcore.simulate('SET1', usvcore.CompiledLaw(ctypes.c_void_p(0x7f0000001000)), t_final=0.1)",
    ],
)
def test_a_bad_address_is_an_error_not_a_crash(case: str) -> None:
    done = _subprocess(f"import ctypes, usvcore\n{case}\n")
    assert done.returncode == 1
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("usvcore.ConfigurationError: fn: law 'law at 0x"), last


# --- 3. empty params and z are valid pointers -----------------------------------------------

_READS_PARAMS = """
import numba, usvcore

@numba.cfunc(usvcore.LAW_SIGNATURE)
def reads(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
    for i in range(3):
        tau[i] = p[{index}] + 0.0 * z[0]

res = usvcore.simulate("SET1", usvcore.CompiledLaw(reads, params={params}), t_final=0.1)
print(res.status)
"""


@pytest.mark.parametrize(("index", "params"), [(0, "()"), (1, "(2.0,)"), (2, "[1.0, 2.0]")])
def test_a_law_reading_past_its_params_gets_nan_not_a_crash(index: int, params: str) -> None:
    pytest.importorskip("numba")
    done = _subprocess(_READS_PARAMS.format(index=index, params=params))
    assert done.returncode == 1, done.stderr[-2000:]
    last = done.stderr.strip().splitlines()[-1]
    assert (
        last == 'usvcore.LawError: law "reads" returned a non-finite tau [NaN, NaN, NaN] at t = 0'
    )


def test_z_is_a_valid_pointer_without_states() -> None:
    numba = pytest.importorskip("numba")

    @numba.cfunc(usvcore.LAW_SIGNATURE)
    def reads_z(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
        for i in range(3):
            tau[i] = p[0] * (ref[i] - eta[i]) + z[0]  # z[0] of n_states = 0: the loop's zeros

    law = usvcore.CompiledLaw(reads_z, params=[10.0])
    res = _run(law)
    assert res.status == "ok"

    @numba.cfunc(usvcore.LAW_SIGNATURE)
    def plain(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
        for i in range(3):
            tau[i] = p[0] * (ref[i] - eta[i])

    np.testing.assert_array_equal(res.eta, _run(usvcore.CompiledLaw(plain, params=[10.0])).eta)


def test_the_empty_params_case_in_process_has_the_exact_message() -> None:
    numba = pytest.importorskip("numba")

    @numba.cfunc(usvcore.LAW_SIGNATURE)
    def gains(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
        for i in range(3):
            tau[i] = p[0] * (ref[i] - eta[i])

    with pytest.raises(
        usvcore.LawError,
        match="^"
        + re.escape('law "gains" returned a non-finite tau [NaN, NaN, NaN] at t = 0')
        + "$",
    ):
        _run(usvcore.CompiledLaw(gains))
    assert _run(usvcore.CompiledLaw(gains, params=[5.0])).status == "ok"


# --- 4. a disturbance estimate at every call or at none -------------------------------------

_NO_MORE = (
    'law "{name}" returned no d_hat (it returned one at every call from t = 0 on; a law '
    "returns d_hat at every call or at none) at t = 0.25"
)
_NOW_ONE = (
    'law "{name}" returned a d_hat (it returned none at every call from t = 0 on; a law '
    "returns d_hat at every call or at none) at t = 0.25"
)


def _switching(first: bool):
    def switching(t, eta, nu, ref, z):
        gives = (t < 0.25) == first
        return (np.zeros(3), [], np.ones(3)) if gives else (np.zeros(3), [])

    return switching


@pytest.mark.parametrize(("first", "message"), [(True, _NO_MORE), (False, _NOW_ONE)])
def test_a_python_law_giving_d_hat_at_some_calls_only_is_an_error(first, message) -> None:
    with pytest.raises(usvcore.LawError) as info:
        _run(usvcore.PythonLaw(_switching(first)))
    assert str(info.value) == message.format(name="switching")


def test_a_python_law_giving_tau_alone_then_an_estimate_is_an_error() -> None:
    def late(t, eta, nu, ref, z):
        return (np.zeros(3), [], np.ones(3)) if t >= 0.25 else np.zeros(3)

    with pytest.raises(usvcore.LawError) as info:
        _run(usvcore.PythonLaw(late))
    assert str(info.value) == _NOW_ONE.format(name="late")


def test_under_sampled_control_too() -> None:
    law = usvcore.PythonLaw(_switching(True))
    with pytest.raises(usvcore.LawError) as info:
        _run(law, sampling=usvcore.SampledControl(0.05))
    assert str(info.value) == _NO_MORE.format(name="switching")


def test_in_a_batch_only_that_run_fails() -> None:
    base = usvcore.Scenario("SET1", "dobsmc", t_final=0.5)
    scenarios = [base, base.replace(controller=usvcore.PythonLaw(_switching(True))), base]
    batch = usvcore.simulate_batch(scenarios, threads=2, metrics_only=False)
    assert list(batch.status) == ["ok", "failed", "ok"]
    assert batch.messages[1] == "scenarios[1]: " + _NO_MORE.format(name="switching")
    np.testing.assert_array_equal(batch.results[2].eta, base.run().eta)


@pytest.mark.parametrize(
    ("d_hat", "message"),
    [
        ([math.nan] * 3, "returned a non-finite d_hat [NaN, NaN, NaN]"),
        ([1.0, math.nan, 0.0], "returned a non-finite d_hat [1.0, NaN, 0.0]"),
    ],
)
def test_a_python_law_returning_nan_as_d_hat_is_not_no_estimate(d_hat, message) -> None:
    def f(t, eta, nu, ref, z):
        return np.zeros(3), [], d_hat

    with pytest.raises(usvcore.LawError) as info:
        _run(usvcore.PythonLaw(f))
    assert str(info.value) == f'law "f" {message} at t = 0'


def test_a_law_giving_d_hat_at_every_call_records_it_everywhere() -> None:
    def f(t, eta, nu, ref, z):
        return np.zeros(3), [], np.array([1.0, 2.0, 3.0])

    res = _run(usvcore.PythonLaw(f))
    np.testing.assert_array_equal(
        res.disturbance_estimate, np.tile([1.0, 2.0, 3.0], (len(res.t), 1))
    )


def _compiled_d_hat(numba, which: str):
    if which == "first":

        def law(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
            for i in range(3):
                tau[i] = 0.0
            if t < 0.25:
                for i in range(3):
                    d_hat[i] = 1.0

    elif which == "later":

        def law(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
            for i in range(3):
                tau[i] = 0.0
            if t >= 0.25:
                for i in range(3):
                    d_hat[i] = 1.0

    else:

        def law(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
            for i in range(3):
                tau[i] = 0.0
            d_hat[0] = 1.0

    return usvcore.CompiledLaw(numba.cfunc(usvcore.LAW_SIGNATURE)(law), name=which)


@pytest.mark.parametrize(
    ("which", "message"),
    [
        ("first", _NO_MORE.format(name="first")),
        ("later", _NOW_ONE.format(name="later")),
        (
            "part",
            'law "part" returned a d_hat with NaN in part [1.0, NaN, NaN] (an entry left '
            "unwritten or not finite; a law writes all 3 entries of d_hat at every call, or "
            "none at any) at t = 0",
        ),
    ],
)
def test_a_compiled_law_writing_d_hat_at_some_calls_or_in_part_is_an_error(which, message) -> None:
    numba = pytest.importorskip("numba")
    with pytest.raises(usvcore.LawError) as info:
        _run(_compiled_d_hat(numba, which))
    assert str(info.value) == message


# --- 5. a Python law's outputs are real numbers -------------------------------------------

_REAL = "expected {n} real floats (refused, not converted)"


class _RaisingFloat:
    def __float__(self) -> float:
        raise ValueError("no float here")


_BAD_OUTPUTS = [
    (np.array([1.0, 0.0, 0.5j]), "returned a complex {v} (dtype complex128), " + _REAL),
    ([1.0, 2j, 0.0], "returned a complex {v} (dtype complex128), " + _REAL),
    (np.array([1, 0, 0], dtype=np.complex64), "returned a complex {v} (dtype complex64), " + _REAL),
    (np.array([True, False, True]), "returned a boolean {v} (dtype bool), " + _REAL),
    ([True, False, True], "returned {v} whose entry 0 is of type bool, " + _REAL),
    (["1.0", "2", "3"], "returned a text {v} (dtype <U3), " + _REAL),
    ([b"1", b"2", b"3"], "returned a text {v} (dtype |S1), " + _REAL),
    ([1.0, "2.0", 3.0], "returned a text {v} (dtype <U32), " + _REAL),
    (
        np.array([1, 2, 3], dtype="datetime64[s]"),
        "returned a date/time {v} (dtype datetime64[s]), " + _REAL,
    ),
    (
        np.array([1.0, 2j, 0.0], dtype=object),
        "returned {v} whose entry 1 is of type complex, " + _REAL,
    ),
    ([1.0, True, _RaisingFloat()], "returned {v} whose entry 1 is of type bool, " + _REAL),
    ([1.0, True, 0.0], "returned {v} whose entry 1 is of type bool, " + _REAL),
    ((0.0, 1.0, np.bool_(False)), "returned {v} whose entry 2 is of type bool, " + _REAL),
    (
        [1.0, np.bool_(True), _RaisingFloat()],
        "returned {v} whose entry 1 is of type bool, " + _REAL,
    ),
    ([0.0, None, _RaisingFloat()], "returned {v} whose entry 1 is of type NoneType, " + _REAL),
    (
        np.array([0.0, "1", 2.0], dtype=object),
        "returned {v} whose entry 1 is of type str, " + _REAL,
    ),
    (
        np.ma.masked_array([1.0, 2.0, 3.0], mask=[0, 1, 0]),
        "returned {v} as a masked array, expected {n} real floats (its mask would be lost)",
    ),
]


@pytest.mark.parametrize("value", ["tau", "z_dot", "d_hat"])
@pytest.mark.parametrize(("ret", "message"), _BAD_OUTPUTS, ids=lambda v: repr(v)[:30])
def test_a_lossy_output_is_refused(value: str, ret, message: str) -> None:
    good = np.zeros(3)

    def lossy(t, eta, nu, ref, z):
        out = {"tau": good, "z_dot": good, "d_hat": good}
        if t >= 0.25:
            out[value] = ret
        return out["tau"], out["z_dot"], out["d_hat"]

    with pytest.raises(usvcore.LawError) as info:
        _run(usvcore.PythonLaw(lossy, n_states=3))
    assert str(info.value) == f'law "lossy" {message.format(v=value, n=3)} at t = 0.25'
    assert info.value.__cause__ is None


def test_an_entry_whose_float_raises_keeps_the_exception() -> None:
    def f(t, eta, nu, ref, z):
        return [0.0, _RaisingFloat(), 0.0]

    with pytest.raises(usvcore.LawError) as info:
        _run(usvcore.PythonLaw(f))
    assert str(info.value) == (
        'law "f" returned tau whose entry 1 (of type _RaisingFloat) raised '
        "ValueError('no float here') in float() at t = 0"
    )
    cause = info.value.__cause__
    assert isinstance(cause, ValueError) and str(cause) == "no float here"


def test_a_keyboard_interrupt_in_float_passes_as_it_is() -> None:
    class Stop:
        def __float__(self) -> float:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _run(usvcore.PythonLaw(lambda t, eta, nu, ref, z: [0.0, Stop(), 0.0]))


@pytest.mark.parametrize(
    "tau",
    [
        [0.0, 0.0, 1.0],
        (0.0, 0.0, 1.0),
        np.array([0, 0, 1]),
        np.array([0, 0, 1], dtype=np.uint8),
        np.array([0.0, 0.0, 1.0], dtype=np.float32),
        [0, np.float64(0.0), np.int32(1)],
        [fractions.Fraction(0), decimal.Decimal(0), 1.0],
        np.array([0.0, 0.0, 1.0], dtype=object),
        np.ma.masked_array([0.0, 0.0, 1.0]).data,
    ],
    ids=lambda v: repr(v)[:30],
)
def test_real_numbers_of_any_kind_are_taken(tau) -> None:
    ref = _run(usvcore.PythonLaw(lambda t, eta, nu, ref, z: np.array([0.0, 0.0, 1.0])))
    res = _run(usvcore.PythonLaw(lambda t, eta, nu, ref, z: tau))
    np.testing.assert_array_equal(res.eta, ref.eta)


# --- 6. numba's compile errors become usvcore errors -----------------------------------------


def test_a_function_numba_cannot_compile_is_a_configuration_error() -> None:
    numba = pytest.importorskip("numba")

    def untyped(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
        tau[0] = "x" + eta

    with pytest.raises(ConfigurationError) as info:
        usvcore.CompiledLaw(untyped)
    cause = info.value.__cause__
    assert isinstance(cause, numba.core.errors.TypingError)
    lines = [line.strip().rstrip(":") for line in str(cause).splitlines() if line.strip()]
    assert lines[0].startswith("Failed in nopython mode pipeline")
    assert str(info.value) == (
        "fn: law 'untyped': numba could not compile it with usvcore.LAW_SIGNATURE: "
        f"TypingError: {lines[0]}; {lines[1]} (numba's full message is the __cause__)"
    )


def test_a_function_of_the_wrong_arity_is_a_configuration_error() -> None:
    pytest.importorskip("numba")

    def two(t, eta):
        pass

    with pytest.raises(ConfigurationError) as info:
        usvcore.CompiledLaw(two, name="short")
    assert str(info.value) == (
        "fn: law 'short': numba could not compile it with usvcore.LAW_SIGNATURE: TypeError: "
        "Signature mismatch: 9 argument types given, but function takes 2 arguments (numba's "
        "full message is the __cause__)"
    )
    assert isinstance(info.value.__cause__, TypeError)


# --- 7. ctypes addresses and signatures ------------------------------------------------------


def test_a_c_void_p_is_an_address() -> None:
    numba = pytest.importorskip("numba")

    @numba.cfunc(usvcore.LAW_SIGNATURE)
    def pd(t, eta, nu, ref, z, p, tau, z_dot, d_hat):
        for i in range(3):
            tau[i] = p[0] * (ref[i] - eta[i]) - p[1] * nu[i]

    raw = usvcore.CompiledLaw(ctypes.c_void_p(pd.address), params=[50.0, 20.0])
    assert raw.name == f"law at {pd.address:#x}"
    np.testing.assert_array_equal(
        _run(raw).eta, _run(usvcore.CompiledLaw(pd, params=[50.0, 20.0])).eta
    )


def test_a_ctypes_function_of_another_signature_is_refused() -> None:
    proto = ctypes.CFUNCTYPE(None, ctypes.c_double, ctypes.c_double)
    with pytest.raises(ConfigurationError) as info:
        usvcore.CompiledLaw(proto(lambda t, x: None), name="two")
    assert str(info.value) == (
        "fn: law 'two': the ctypes function takes (c_double, c_double), expected (c_double, 8 "
        "pointers) (usvcore.LAW_SIGNATURE)"
    )
    # Any pointer type is the same in the C call; c_void_p too.
    ok = ctypes.CFUNCTYPE(None, ctypes.c_double, *[ctypes.c_void_p] * 8)(lambda *a: None)
    assert usvcore.CompiledLaw(ok).address == ctypes.cast(ok, ctypes.c_void_p).value


def test_what_fn_may_be_is_said_right() -> None:
    with pytest.raises(TypeError) as info:
        usvcore.CompiledLaw(ctypes.c_int(5))
    assert str(info.value) == (
        "fn: expected a numba cfunc compiled with usvcore.LAW_SIGNATURE, a Python function, or "
        "a C function: a ctypes function object, or its address (an int or a ctypes.c_void_p), "
        "got c_int"
    )


# --- siblings: the law's parameters, its initial state, tiny times ---------------------------

_NOT_CONVERTED = "refused, not converted"


@pytest.mark.parametrize(
    ("value", "what"),
    [
        ([1.0, 2j], f"a complex array (dtype complex128), {_NOT_CONVERTED}"),
        (np.array([True, False]), f"a boolean array (dtype bool), {_NOT_CONVERTED}"),
        (["1.0", "2.0"], f"a text array (dtype <U3), {_NOT_CONVERTED}"),
        ([1.0, True], f"entry 1 is of type bool, {_NOT_CONVERTED}"),
        (np.array([1.0, "2"], dtype=object), f"entry 1 is of type str, {_NOT_CONVERTED}"),
        (np.ma.masked_array([1.0, 2.0], mask=[0, 1]), "a masked array (its mask would be lost)"),
    ],
    ids=lambda v: repr(v)[:30],
)
def test_lossy_params_and_initial_states_are_refused(value, what: str) -> None:
    with pytest.raises(ConfigurationError) as info:
        usvcore.PythonLaw(_zero, n_states=2, initial_state=value)
    assert (
        str(info.value)
        == f"initial_state: law '_zero': the array is not an array of floats: {what}"
    )
    law = usvcore.PythonLaw(_zero, n_states=2, initial_state=lambda eta0, nu0: value)
    with pytest.raises(ConfigurationError) as info:
        _run(law)
    assert str(info.value) == (
        "initial_state: law '_zero': the value of initial_state(eta0, nu0) is not an array of "
        f"floats: {what}"
    )
    with pytest.raises(ConfigurationError) as info:
        usvcore.CompiledLaw(_address_of_a_function(), params=value, name="c")
    assert str(info.value) == f"params: law 'c': not floats: {what}"


def _zero(t, eta, nu, ref, z):
    return np.zeros(3), np.zeros(2)


def _address_of_a_function() -> int:
    return ctypes.cast(ctypes.pythonapi.Py_IsInitialized, ctypes.c_void_p).value


def test_an_initial_state_callable_that_raises_is_a_law_error() -> None:
    def init(eta0, nu0):
        raise RuntimeError("no state yet")

    law = usvcore.PythonLaw(_zero, n_states=2, initial_state=init)
    with pytest.raises(usvcore.LawError) as info:
        _run(law)
    assert str(info.value) == (
        "initial_state: law '_zero': initial_state(eta0, nu0) raised RuntimeError('no state yet')"
    )
    assert isinstance(info.value.__cause__, RuntimeError)
    # In a batch, only its scenario fails (the raw exception lost the whole batch).
    base = usvcore.Scenario("SET1", "pid", t_final=0.2)
    batch = usvcore.simulate_batch([base, base.replace(controller=law), base], threads=2)
    assert list(batch.status) == ["ok", "failed", "ok"]
    assert batch.messages[1] == "scenarios[1]: " + str(info.value)


def test_a_tiny_time_is_in_the_short_number_format() -> None:
    def late(t, eta, nu, ref, z):
        if t > 0:
            raise RuntimeError("late")
        return np.zeros(3)

    with pytest.raises(usvcore.LawError) as info:
        usvcore.simulate("SET1", usvcore.PythonLaw(late), dt=1e-5, t_final=1e-4)
    assert str(info.value) == "law \"late\" raised RuntimeError('late') at t = 5e-6"


class _NoArray:
    def __array__(self, dtype=None, copy=None):
        raise RuntimeError("no array today")


def test_an_output_numpy_cannot_convert_keeps_the_exception() -> None:
    with pytest.raises(usvcore.LawError) as info:
        _run(usvcore.PythonLaw(lambda t, eta, nu, ref, z: _NoArray(), name="f"))
    assert str(info.value) == (
        'law "f" returned tau of type _NoArray, which numpy.asarray could not convert: '
        "RuntimeError('no array today') at t = 0"
    )
    cause = info.value.__cause__
    assert isinstance(cause, RuntimeError) and str(cause) == "no array today"


def test_a_ragged_output_says_what_numpy_said() -> None:
    with pytest.raises(usvcore.LawError) as info:
        _run(usvcore.PythonLaw(lambda t, eta, nu, ref, z: [[1.0, 2.0], [3.0]], name="f"))
    cause = info.value.__cause__
    assert isinstance(cause, ValueError)
    assert str(info.value) == (
        f'law "f" returned tau of type list, which numpy.asarray could not convert: {cause!r} '
        "at t = 0"
    )
