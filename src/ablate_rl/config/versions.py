"""The library versions a run computes with, and the simulator pairs known not to work.

The versions, those of the plugins' packages among them (``config.plugins``), are part of a run's
identity: ``status.json`` records them, a resume under other versions is refused
(``runfolder.refuse_other_versions``) and the analysis flags arms that mix them. They are read
from the installed packages' metadata, so this module imports none of them.
"""

from __future__ import annotations

import platform
from importlib import metadata

from packaging.version import Version

from ablate_rl.config import plugins

#: Distribution name -> the key it is recorded under in ``status.json``.
TRACKED = {"torch": "torch", "numpy": "numpy", "mujoco": "mujoco", "dm-control": "dm_control"}

#: Simulator pairs that install but do not run: (dm-control up to and including, mujoco from,
#: what breaks). Each was seen on a fresh install; keep this list in step with the ranges in
#: pyproject.toml, which exclude them for ``pip install``.
BROKEN = [
    ("1.0.52", "4.1", "every env load fails: 'MjModel' object has no attribute 'flex_solmix'"),
]
FIX = "reinstall from the lock: make install (or pip install -r requirements.lock)"


class BrokenInstall(RuntimeError):
    pass


def _release(version: str) -> tuple[int, ...]:
    """``'1.0.52'`` -> ``(1, 0, 52)``; local labels and pre-release tails are ignored."""
    return Version(version).release


def installed(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def plugin_versions() -> dict[str, str]:
    """``{'plugin:my-pkg': '0.3.1'}`` for every installed package that adds techniques, algorithms or
    studies, from its metadata (nothing is imported)."""
    found = (getattr(ep, "dist", None) for group in plugins.PLUGIN_GROUPS for ep in plugins.found(group))
    dists = {dist.name: dist.version for dist in found if dist is not None}
    return {f"plugin:{name}": dists[name] for name in sorted(dists)}


def library_versions() -> dict[str, str | None]:
    """python, torch, numpy, mujoco and dm_control as installed (``None`` where absent), then the
    plugins' packages (``plugin_versions``)."""
    return {
        "python": platform.python_version(),
        **{key: installed(d) for d, key in TRACKED.items()},
        **plugin_versions(),
    }


def cpu_info() -> dict:
    """The CPU model and whether it multiplies bfloat16 natively (AVX512-BF16 or AMX), from /proc/cpuinfo."""
    model, flags = platform.processor() or platform.machine(), set()
    try:
        for line in open("/proc/cpuinfo"):
            key, _, value = line.partition(":")
            if key.strip() == "model name":
                model = value.strip()
            elif key.strip() == "flags":
                flags = set(value.split())
                break
    except OSError:
        pass
    return {"model": model, "native_bf16": bool(flags & {"avx512_bf16", "amx_bf16"})}


def check_simulator(dm_control: str | None = None, mujoco: str | None = None) -> None:
    """Raise ``BrokenInstall`` (one line: both versions and the fix) for a known-broken pair."""
    dm_control = dm_control or installed("dm-control")
    mujoco = mujoco or installed("mujoco")
    if not dm_control or not mujoco:
        missing = "dm-control" if not dm_control else "mujoco"
        raise BrokenInstall(f"{missing} is not installed; {FIX}")
    for dmc_max, mujoco_min, what in BROKEN:
        if _release(dm_control) <= _release(dmc_max) and _release(mujoco) >= _release(mujoco_min):
            raise BrokenInstall(f"dm-control {dm_control} does not work with mujoco {mujoco} ({what}); {FIX}")


def differences(recorded: dict | None, current: dict) -> list[str]:
    """``['mujoco 4.0.1 -> 4.1.0', ...]`` for every tracked library whose version changed."""
    if not recorded:
        return []
    return [f"{k} {recorded.get(k)} -> {v}" for k, v in current.items() if k in recorded and recorded.get(k) != v]


def lock_mismatches(lock_text: str) -> list[str]:
    """``['numpy: lock 2.4.6, installed 2.3.0', ...]`` for each pin of a lock file not installed as pinned."""
    out = []
    for line in lock_text.splitlines():
        line = line.split("#")[0].strip()
        if "==" not in line or line.startswith("-"):
            continue
        name, pinned = (part.strip() for part in line.split("==", 1))
        have = installed(name)
        if have != pinned:
            out.append(f"{name}: lock {pinned}, installed {have or 'nothing'}")
    return out


def main(argv: list[str] | None = None) -> int:
    import argparse
    import sys
    from pathlib import Path

    from ablate_rl.cli import prog_name

    p = argparse.ArgumentParser(
        prog=prog_name("config.versions"),
        description="The library versions runs record; --check verifies the install.",
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="fail (exit 1) on a known-broken simulator pair or a package not as the lock pins it",
    )
    p.add_argument(
        "--lock", type=Path, default=Path("requirements.lock"), help="lock file (default ./requirements.lock)"
    )
    args = p.parse_args(argv)
    print(" ".join(f"{k}={v}" for k, v in library_versions().items()))
    if not args.check:
        return 0
    problems = []
    try:
        check_simulator()
    except BrokenInstall as e:
        problems.append(str(e))
    if args.lock.is_file():
        problems += [f"{m} ({FIX})" for m in lock_mismatches(args.lock.read_text())]
    for line in problems:
        print(f"error: {line}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
