"""The ``usvcore`` command line.

``usvcore simulate SET1 --controller dobsmc`` runs one closed loop and prints its MIAC table;
``usvcore simulate --scenario FILE [--out RESULT.npz]`` runs the scenario of a TOML file;
``usvcore reproduce [--out DIR]`` runs the paper's comparison with its settings (Tables 2, 3,
Figs. 3-8 beside the paper's).
Exit status: 0 ok, 2 bad input, 3 the run diverged.
``usvcore robustness --n 1000 --out DIR`` runs the Monte Carlo robustness study
(:mod:`usvcore.paper.robustness`) and writes its report to DIR.
``usvcore pathfollow --out DIR`` runs the path-following study (:mod:`usvcore.pathfollow`) and
writes its report to DIR.
``usvcore --version`` prints the version. Every command takes ``-q``/``--quiet`` (nothing on
stdout and no progress bar; files are still written, errors still go to stderr). Progress bars
are drawn only when stderr is a terminal, unless ``--progress`` asks for one.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ._version import __version__
from .controllers import get_controller
from .disturbance import get_disturbance
from .errors import ConfigurationError, UsvcoreError
from .scenario import Scenario
from .trajectory import get_trajectory
from .vessel import get_vessel


def _scenario_from_args(args: argparse.Namespace) -> Scenario:
    if args.scenario is not None:
        given = [f"--{k.replace('_', '-')}" for k in _RUN_OPTIONS if getattr(args, k) is not None]
        if args.trajectory is not None:
            given.insert(0, "TRAJECTORY")
        if given:
            raise ConfigurationError(
                f"simulate: --scenario describes the whole run; drop {', '.join(given)}"
            )
        return Scenario.load(args.scenario)
    if args.trajectory is None:
        raise ConfigurationError("simulate: give a TRAJECTORY (SET1 or SET2) or --scenario FILE")
    # Names resolved here, in the order Scenario resolves them (so the same error comes first).
    return Scenario(
        trajectory=_by_name("TRAJECTORY", args.trajectory),
        controller=_by_name("--controller", args.controller or "dobsmc"),
        vessel=_by_name("--vessel", args.vessel or "paper"),
        disturbance=_by_name("--disturbance", args.disturbance or "paper"),
        dt=1e-3 if args.dt is None else args.dt,
        t_final=args.t_final,
        record_every=1 if args.record_every is None else args.record_every,
    )


def _cli_names() -> dict[str, tuple[str, Any, list[str]]]:
    """For each option that takes a name: what it names, its resolver and the names a shell
    user can type (those the resolver knows)."""
    from . import controllers, disturbance, trajectory, vessel

    traj = ("trajectory", get_trajectory, sorted(trajectory._NAMED))
    return {
        "TRAJECTORY": traj,
        "--trajectory": traj,
        "--controller": ("controller", get_controller, sorted(controllers._NAMES)),
        "--vessel": ("vessel", get_vessel, sorted(vessel._PRESETS)),
        "--disturbance": ("disturbance", get_disturbance, sorted(disturbance._PRESETS)),
    }


def _by_name(option: str, name: str) -> Any:
    """What ``name`` names for ``option``; an unknown name is refused in the command line's
    words (the names a shell user can type), not in the Python API's (which also takes
    objects)."""
    what, resolver, names = _cli_names()[option]
    try:
        return resolver(name)
    except ConfigurationError:
        raise ConfigurationError(
            f"{option}: unknown {what} {name!r}; expected one of {', '.join(names)} "
            "(case-insensitive)"
        ) from None


def _check_writable(path: str, option: str) -> None:
    """Refuse an output file that cannot be written, before the run (not after it).

    Opens ``path`` for appending (creating it if needed; a file made here is removed again).
    """
    if os.path.isdir(path):
        raise ConfigurationError(f"{option}: {path!r} is a directory, not a file")
    existed = os.path.exists(path)
    try:
        with open(path, "ab"):
            pass
    except OSError as exc:
        raise ConfigurationError(
            f"{option}: cannot write {path!r} ({exc.strerror or exc})"
        ) from None
    if not existed:
        os.remove(path)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from ._run import prepare, run

    scenario = _scenario_from_args(args)
    # What only a run checks (the span, the memory budget), before any file is written: the
    # core run built here is the one that runs.
    prep = prepare(scenario)
    core_run = prep.new_run()
    for path, option in ((args.out, "--out"), (args.save_scenario, "--save-scenario")):
        if path is not None:
            _check_writable(path, option)
    if args.save_scenario is not None:
        try:
            scenario.save(args.save_scenario)
        except OSError as exc:
            raise ConfigurationError(
                f"--save-scenario: cannot write {args.save_scenario!r} ({exc.strerror or exc})"
            ) from None
    start = time.perf_counter()
    res = run(prep, core_run)
    elapsed = time.perf_counter() - start
    say = _printer(args)
    say(
        f"trajectory {res.trajectory.name}, controller {res.controller.kind}, "
        f"vessel {res.vessel.name}, disturbance {res.disturbance_model.name}"
    )
    say(
        f"dt = {res.dt:g} s, t_final = {res.t_final:.6g} s, {res.steps} RK4 steps, "
        f"status {res.status}, {elapsed * 1e3:.1f} ms"
    )
    if args.out is not None:
        try:
            res.save(args.out)
        except ConfigurationError as exc:
            raise ConfigurationError(f"--out: {exc}") from None
        say(f"result written to {args.out}")
    if res.status != "ok":
        print(
            f"\nrun {res.status} at t = {res.status_time}: {res.status_reason}; no MIAC over "
            f"[0, t_final] (valid part ends at t = {res.last_valid_time})",
            file=sys.stderr,
        )
        return 3
    say()
    say("| MIAC (44) | value |")
    say("|---|---|")
    for name, value in res.miac().items():
        say(f"| {name}_e | {value:.6g} |")
    return 0


def _printer(args: argparse.Namespace) -> Any:
    """``print``, or a function that prints nothing under ``--quiet``."""
    if getattr(args, "quiet", False):
        return lambda *a, **k: None
    return print


def _show_progress(args: argparse.Namespace) -> bool:
    """A progress bar when asked (``--progress``), never under ``--quiet`` or
    ``--no-progress``, else only when stderr is a terminal (a pipe or a log gets none)."""
    if getattr(args, "quiet", False) or getattr(args, "progress", None) is False:
        return False
    if getattr(args, "progress", None) is True:
        return True
    return sys.stderr.isatty()


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from . import _core
    from .paper._miac import CONTROLLERS, PAPER_MIAC_PRINTED, SETS, fmt
    from .paper.reproduce import reproduce  # loads matplotlib
    from .paper.reproduce_report import diverged_runs

    _core.check_setting("run", {"dt": args.dt})  # as reproduce() checks it, before --out is made
    _out_dir(args.out)
    start = time.perf_counter()
    rep = reproduce(args.out, dt=args.dt, fit=args.fit)
    elapsed = time.perf_counter() - start
    res = rep.results
    say = _printer(args)
    say(
        "| SET | controller | MIAC x_e | MIAC y_e | MIAC psi_e "
        "| paper x_e | paper y_e | paper psi_e |"
    )
    say("|---|---|---|---|---|---|---|---|")
    for s in SETS:
        for c in CONTROLLERS:
            ours = " | ".join(fmt(res["miac"][s][c][ch]) for ch in ("x", "y", "psi"))
            paper = " | ".join(PAPER_MIAC_PRINTED[s][c])
            say(f"| {s} | {c} | {ours} | {paper} |")
    if args.fit:
        from .paper.fit import worst_factor

        srch = res["fit"]["search"]
        for c in ("C2", "C3"):
            f = res["fit"][c]
            say(
                f"fit {c}: worst entry off by a factor {fmt(worst_factor(f['log_residual']))} "
                f"(default reading: {fmt(worst_factor(f['default']['log_residual']))}) with "
                f"{f['description']}"
            )
        say(f"fit: {srch['runs']} runs in {rep.fit_seconds:.1f} s")
    say(
        f"\nwrote {rep.report}, {rep.results_json} and {len(rep.figures)} figures "
        f"in {elapsed:.2f} s"
    )
    bad = diverged_runs(res)
    if bad:
        print(
            f"note: at dt = {args.dt:g} s these runs diverged (their numbers are n/a): "
            f"{', '.join(bad)}",
            file=sys.stderr,
        )
    return 0


#: What ``usvcore --help`` prints above the commands (plain text: a terminal renders no markup).
DESCRIPTION = (
    "Simulate and control unmanned surface vessels: the closed loops of the DOB-SMC paper\n"
    "(C1, C2, C3 on SET1 and SET2), its comparison, a Monte Carlo robustness study and a\n"
    "path-following study."
)

#: What ``usvcore --help`` prints below the commands.
EPILOG = """examples:
  usvcore simulate SET1 --controller dobsmc     one closed loop and its MIAC table
  usvcore simulate --scenario run.toml          the run described by a TOML scenario file
  usvcore reproduce --out reproduction          the paper's comparison: report.md and figures
  usvcore robustness --n 1000 --out robustness  the Monte Carlo robustness study
  usvcore pathfollow --out pathfollow           the path-following study

Every command takes -q/--quiet (nothing on stdout and no progress bar; files are still
written, errors still go to stderr). 'usvcore COMMAND --help' lists a command's options.

exit status: 0 ok, 2 bad input, 3 the run diverged, 130 interrupted (Ctrl-C)."""

_RUN_OPTIONS = ("controller", "vessel", "disturbance", "dt", "t_final", "record_every")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="usvcore",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"usvcore {__version__}")
    quiet = argparse.ArgumentParser(add_help=False)
    quiet.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="print nothing on stdout and draw no progress bar (errors still go to stderr)",
    )
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser(
        "simulate",
        parents=[quiet],
        help="run one closed loop and print its MIAC table",
        description="Run one closed loop (a trajectory, a controller, a vessel and a "
        "disturbance, or the run of a TOML scenario file) and print its MIAC table. Exit "
        "status 3 when the run diverged.",
    )
    s.add_argument("trajectory", nargs="?", default=None, help="SET1 or SET2 (or use --scenario)")
    s.add_argument(
        "--scenario",
        metavar="FILE",
        default=None,
        help="run the scenario in this TOML file (as --save-scenario writes it)",
    )
    s.add_argument(
        "--controller", default=None, help="dobsmc or c3 (default), pid or c2, adsc or c1"
    )
    s.add_argument("--vessel", default=None, help="paper (default) or cybership2")
    s.add_argument("--disturbance", default=None, help="paper (default) or none")
    s.add_argument("--dt", type=float, default=None, help="RK4 step in seconds (default 1e-3)")
    s.add_argument(
        "--t-final", type=float, default=None, help="end time (default: the trajectory's)"
    )
    s.add_argument(
        "--record-every", type=_ascii_int, default=None, help="record every k-th step (default 1)"
    )
    s.add_argument(
        "--save-scenario",
        metavar="FILE",
        default=None,
        help="also write the run's scenario to this TOML file",
    )
    s.add_argument(
        "--out",
        metavar="FILE.npz",
        default=None,
        help="write the result, with its scenario, to this NPZ file",
    )
    s.set_defaults(func=_cmd_simulate)
    r = sub.add_parser(
        "reproduce",
        parents=[quiet],
        help="run the paper's comparison with its settings: report.md, results.json and "
        "Figs. 3-8 in --out",
        description="Run C1, C2 and C3 on SET1 and SET2 with the paper's settings and write "
        "report.md (Tables 2 and 3 beside the paper's, where and why the numbers differ, and "
        "which reading of the paper's open settings comes closest), results.json and the "
        "figures to --out.",
    )
    r.add_argument("--out", default="reproduction", help="output directory (default: reproduction)")
    r.add_argument("--dt", type=float, default=1e-3, help="RK4 step in seconds (default 1e-3)")
    r.add_argument(
        "--fit",
        action="store_true",
        help="search which reading of the paper's open settings comes closest to Tables 2 and 3 "
        "(default: reuse the committed search)",
    )
    r.set_defaults(func=_cmd_reproduce)
    _add_robustness(sub, quiet)
    _add_pathfollow(sub, quiet)
    return p


def _add_pathfollow(
    sub: argparse._SubParsersAction[argparse.ArgumentParser], quiet: argparse.ArgumentParser
) -> None:
    r = sub.add_parser(
        "pathfollow",
        parents=[quiet],
        help="path following on CyberShip II: LOS/ILOS/ALOS x PID/DOB-SMC under a current, "
        "wind and waves; report.md, results.json and figures in --out",
        description="Path following on CyberShip II: LOS, ILOS and ALOS guidance with the "
        "surge/heading PID and DOB-SMC under a current, wind and waves; writes report.md, "
        "results.json and the figures to --out.",
    )
    r.add_argument("--out", default="pathfollow", help="output directory (default ./pathfollow)")
    r.add_argument(
        "--quick", action="store_true", help="a reduced set: 4 cases on the lawn-mower path"
    )
    r.add_argument("--dt", type=float, default=0.01, help="RK4 step in seconds (default 0.01)")
    r.add_argument(
        "--threads", type=_ascii_int, default=None, help="worker threads (default: all cores)"
    )
    r.set_defaults(func=_cmd_pathfollow)


def _cmd_pathfollow(args: argparse.Namespace) -> int:
    from .batch import _threads
    from .pathfollow import check, fmt, run, settings_for

    # What the run would refuse, before --out is made.
    settings = settings_for(quick=args.quick, dt=args.dt, threads=args.threads)
    _threads(args.threads)
    try:
        check(settings)
    except ConfigurationError as exc:
        if not str(exc).startswith("sampling.period"):
            raise
        # The control period is the study's own; what the user gave is the step.
        raise ConfigurationError(
            f"--dt: must divide the study's control period of {settings.control_period:g} s "
            f"into a whole number of steps, got {args.dt:g}"
        ) from None
    _out_dir(args.out)
    study = run(args.out, settings=settings)
    say = _printer(args)
    say("| path | guidance | law | status | RMS e (m) | integral abs(e) (m s) |")
    say("|---|---|---|---|---|---|")
    for r in study.cases:
        m = r["metrics"] or {}
        say(
            f"| {r['path']} | {r['guidance']} | {r['law']} | {r['status']} | "
            f"{fmt(m.get('rms_cross_track'))} | {fmt(m.get('iae_cross_track'))} |"
        )
    say(f"best under the current: {study.findings['best']}")
    say(
        f"\n{len(study.cases) + len(study.sensitivity)} runs and {len(study.files) - 2} figures "
        f"in {study.seconds:.2f} s; report: {Path(args.out) / 'report.md'}"
    )
    return 0


def _add_robustness(
    sub: argparse._SubParsersAction[argparse.ArgumentParser], quiet: argparse.ArgumentParser
) -> None:
    r = sub.add_parser(
        "robustness",
        parents=[quiet],
        help="Monte Carlo over model uncertainty, sea state and noise for C1, C2, C3",
        description="A Monte Carlo study of C1, C2 and C3: each case draws a plant, a sea "
        "state and a measurement-noise level shared by the controllers; writes report.md, "
        "cases.csv, results.json and the figures to --out.",
    )
    r.add_argument("--n", type=_ascii_int, default=1000, help="number of cases (default 1000)")
    r.add_argument("--out", default="robustness", help="output directory (default ./robustness)")
    r.add_argument("--seed", type=_ascii_int, default=0, help="seed of the whole study (default 0)")
    r.add_argument("--trajectory", default="SET1", help="SET1 or SET2 (default SET1)")
    r.add_argument(
        "--threads", type=_ascii_int, default=None, help="worker threads (default: all cores)"
    )
    r.add_argument(
        "--paper-disturbance", action="store_true", help="add the lumped disturbance (43) too"
    )
    r.add_argument(
        "--control-period",
        type=float,
        default=2e-3,
        help="control period T_c in s, a whole multiple of the 1 ms step (default 0.002)",
    )
    r.add_argument(
        "--rate-limits",
        type=float,
        nargs=3,
        default=None,
        metavar=("X", "Y", "N"),
        help="actuator rate limits (N/s, N/s, N m/s); default none",
    )
    bar = r.add_mutually_exclusive_group()
    bar.add_argument(
        "--progress",
        dest="progress",
        action="store_const",
        const=True,
        default=None,
        help="draw the progress bar even when stderr is not a terminal",
    )
    bar.add_argument(
        "--no-progress",
        dest="progress",
        action="store_const",
        const=False,
        help="no progress bar (default: a bar only when stderr is a terminal)",
    )
    r.set_defaults(func=_cmd_robustness)


def _out_dir(path: str) -> None:
    """Create the output directory before the run; an existing file or an unwritable place is
    refused (as ``--out``)."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ConfigurationError(f"--out: {path!r} is a file, not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigurationError(
            f"--out: cannot create the directory {path!r} ({exc.strerror or exc})"
        ) from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise ConfigurationError(f"--out: the directory {path!r} is not writable")


def _cmd_robustness(args: argparse.Namespace) -> int:
    from .paper.robustness import StudySettings, run_study
    from .paper.robustness_report import write_report

    _by_name("--trajectory", args.trajectory)  # in the command line's words
    settings = StudySettings(
        n=args.n,
        seed=args.seed,
        trajectory=args.trajectory,
        paper_disturbance=args.paper_disturbance,
        control_period=args.control_period,
        rate_limits=None if args.rate_limits is None else tuple(args.rate_limits),
        threads=args.threads,
    )
    try:
        _check_study(settings)
    except ConfigurationError as exc:
        raise _as_option(exc) from None
    _out_dir(args.out)
    study = run_study(settings, progress=_show_progress(args))
    out = write_report(study, args.out)
    failed = len(study.failures())
    say = _printer(args)
    say(
        f"{len(study.outcomes)} runs in {study.seconds:.1f} s, {failed} failed; "
        f"report: {out / 'report.md'}"
    )
    if study.missing:
        say(f"not in this build: {', '.join(study.missing)}")
    return 0


#: The settings of the robustness study that its options set, as the core's messages name them.
_STUDY_SETTINGS = {"sampling.period": "--control-period", "actuator.rate": "--rate-limits"}


def _as_option(exc: ConfigurationError) -> ConfigurationError:
    """A message that names a setting (``sampling.period must be > 0, got -1``) as naming the
    option that sets it (``--control-period: must be > 0, got -1``); others unchanged."""
    text = str(exc)
    for setting, option in _STUDY_SETTINGS.items():
        if not text.startswith(setting):
            continue
        rest = text[len(setting) :]
        label = ""
        if rest[:1] == "[" and rest[2:3] == "]" and rest[1:2] in "012":
            label = "XYN"[int(rest[1])] + " "  # the metavars of --rate-limits
            rest = rest[3:]
        return ConfigurationError(f"{option}: {label}{rest.lstrip(': ')}")
    return exc


def _check_study(settings: Any) -> None:
    """What :func:`usvcore.paper.robustness.run_study` checks only when it builds the runs (the
    trajectory, the control period, the rate limits, the threads): checked on the first case,
    so that a bad argument is refused before ``--out`` is created."""
    import numpy as np

    from ._run import prepare
    from .batch import _threads
    from .paper.robustness import _scenario, draw_case

    case = draw_case(settings, 0, np.random.SeedSequence(settings.seed).spawn(1)[0])
    for name in settings.controllers or ():
        prepare(Scenario(**_scenario(settings, case, name))).new_run()
    _threads(settings.threads)


def _ascii_int(text: str) -> int:
    """An integer written in ASCII digits (``int`` also reads other scripts' digits)."""
    body = text[1:] if text[:1] in "+-" else text
    if not (body.isascii() and body.isdigit()):
        raise argparse.ArgumentTypeError(f"expected an integer in ASCII digits, got {text!r}")
    return int(text)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split("\n"))


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 ok, 2 bad input (every usvcore error, with a one-line message and no traceback),
        3 the run diverged, 130 interrupted (Ctrl-C).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except (UsvcoreError, TypeError) as exc:
        print(f"usvcore: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"usvcore: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("usvcore: interrupted (Ctrl-C)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
