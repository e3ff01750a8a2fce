"""Check .ci/min-versions.txt against pyproject.toml, or against what a venv has installed.

python .ci/check_min_versions.py bounds     every ">=" bound of the runtime and [test]
                                            dependencies is pinned at exactly that version
python .ci/check_min_versions.py installed  run inside the venv: each pin is what is installed
"""

from __future__ import annotations

import re
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PINS_FILE = ROOT / ".ci" / "min-versions.txt"


def pins() -> dict[str, tuple[str, str]]:
    """name -> (version, environment marker or "")."""
    out = {}
    for raw in PINS_FILE.read_text().splitlines():
        line = raw.split("#")[0].strip()
        if not line:
            continue
        req, _, marker = line.partition(";")
        name, ver = req.split("==")
        out[name.strip().lower()] = (ver.strip(), marker.strip())
    return out


def key(v: str) -> list[int]:
    parts = [int(p) for p in v.split(".")]
    return parts + [0] * (4 - len(parts))


def check_bounds() -> list[str]:
    import tomllib

    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = meta["dependencies"] + meta["optional-dependencies"]["test"]
    have = pins()
    bad = []
    for req in reqs:
        m = re.match(r"\s*([A-Za-z0-9_.-]+)\s*>=\s*([0-9.]+)", req)
        if not m:
            bad.append(f"{req!r}: no lower bound")
            continue
        name, low = m.group(1).lower(), m.group(2)
        if name not in have:
            bad.append(f"{name}: no pin in {PINS_FILE.name}")
        elif key(have[name][0]) != key(low):
            bad.append(f"{name}: pinned {have[name][0]}, declared >={low}")
    return bad


def check_installed() -> list[str]:
    bad = []
    for name, (want, marker) in pins().items():
        if marker:  # e.g. tomli for python < 3.11 only
            continue
        try:
            got = version(name)
        except PackageNotFoundError:
            bad.append(f"{name}: not installed")
            continue
        if got != want:
            bad.append(f"{name}: {got} installed, {want} pinned")
    return bad


if __name__ == "__main__":
    mode = sys.argv[1] if len(sys.argv) > 1 else ""
    if mode not in ("bounds", "installed"):
        sys.exit(__doc__)
    problems = check_bounds() if mode == "bounds" else check_installed()
    if problems:
        sys.exit(f"{PINS_FILE.name} ({mode}): " + "; ".join(problems))
    print(f"{PINS_FILE.name}: {mode} check passed ({len(pins())} pins)")
