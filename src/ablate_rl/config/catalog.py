"""The study catalogue: what each study file says about itself, read as plain YAML (no Hydra compose).

A study file (``sweeps/<name>.yaml``; a plugin's or the user's: ``sweep/<name>.yaml`` of its config
folder) states its grid under ``hydra.sweeper.params`` and, under ``sweep_info``, what is said
about it (none of it is part of a run's config)::

    sweep_info:
      section: "4.1"      # the paper's section it reproduces; null: beyond the paper
      title: TD3 under LeCun, Kaiming and Orthogonal initialisation (Fig. TD3Init)
      baseline: {init: orthogonal}   # the arm every other arm is compared with
      reproduce: 5        # its place in `make reproduce` (1 runs first); null: not in the reproduction

Derived, not stated: its factors and arms (every factor but ``env`` and ``seed``), and its budgets
(``paper``, the file's own grid, and each ``budget_study/<budget>_<name>.yaml`` of the config folders). The
figure recipes (``analysis/recipes.yaml``) take its title and baseline unless they state their own;
``python -m ablate_rl.launch.study --list`` prints the catalogue, ``--list --reproduce`` the reproduction.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ablate_rl.config import plugins
from ablate_rl.config.checks import ConfigError
from ablate_rl.config.layout import CONF_DIR, SWEEP, group_dir  # where the shipped configs are

#: The user's own config folder: ``user_conf/`` of the working directory, or the folder that
#: ``ABLATE_RL_USER_CONF`` names; last on Hydra's search path (``hydra_plugins/ablate_rl_studies``).
#: Its files add options to the shipped groups, e.g. ``user_conf/tuned/NAME.yaml`` from
#: ``python -m ablate_rl.tools.tune`` or a study of one's own in ``user_conf/sweep/``. A file named like an
#: option found before it is refused (``shadows``).
USER_CONF = Path(os.environ.get("ABLATE_RL_USER_CONF") or "user_conf")
BUDGET, BUDGET_STUDY = "budget", "budget_study"
PAPER_BUDGET = "paper"  # the study file's own grid (conf/budget/paper.yaml changes nothing)
NOT_ARMS = ("env", "seed")  # the factors every arm is run over
#: the keys of ``sweep_info`` and what each may hold
KEYS = {
    "section": "the paper's section as a string, e.g. '4.1', or null (beyond the paper)",
    "title": "a non-empty string",
    "description": "a string (prose, for readers; the title is what tools print)",
    "baseline": "a mapping {factor: value}",
    "reproduce": "a whole number >= 1 (its place in `make reproduce`) or null",
}


@dataclass(frozen=True)
class Study:
    name: str
    path: Path
    title: str | None = None
    description: str | None = None
    section: str | None = None
    baseline: dict = field(default_factory=dict)
    reproduce: int | None = None
    factors: dict[str, str] = field(default_factory=dict)  # hydra.sweeper.params, as written
    design: dict | None = None  # a study whose arms are drawn, not listed (ablate_rl.launch.design): its `design:`
    budgets: tuple[str, ...] = (PAPER_BUDGET,)

    @property
    def arm_factors(self) -> dict[str, list[str]]:
        """Each factor that tells the arms apart, and its values (Hydra's own parser)."""
        return {k: values(k, v) for k, v in self.factors.items() if k.lstrip("+~") not in NOT_ARMS}

    @property
    def arms(self) -> int:
        return math.prod(len(v) for v in self.arm_factors.values())

    @property
    def runs(self) -> int:
        """The jobs of its grid at the paper budget: the product of every factor's values."""
        return math.prod(len(values(k, v)) for k, v in self.factors.items())


def values(key: str, value: str) -> list[str]:
    """The values a sweeper parameter ``key: value`` expands to, as Hydra's parser reads it."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    try:
        (o,) = OverridesParser.create().parse_overrides([f"{key}={value}"])
    except HydraException as e:
        raise ConfigError(f"hydra.sweeper.params.{key}={value!r} cannot be parsed: {str(e).splitlines()[0]}") from None
    return list(o.sweep_string_iterator()) if o.is_sweep_override() else [o.get_value_element_as_str()]


def conf_dirs() -> list[Path]:
    """The config folders Hydra searches, in its order: the shipped ones (with sweeps/: ``group_dir``),
    the study plugins' (``plugins.conf_dirs``; ``hydra_plugins/ablate_rl_studies`` puts them on
    Hydra's path), the user's."""
    return [CONF_DIR, *plugins.conf_dirs(), USER_CONF]


def option_files(conf_dir: Path) -> dict[tuple[str, str], Path]:
    """Each option file of a config folder, by (group, option): ``env/dmc.yaml`` is ("env", "dmc"),
    the primary ``config.yaml`` is ("", "config")."""
    folders = [(conf_dir, "")] + ([(group_dir(conf_dir, SWEEP), SWEEP)] if conf_dir == CONF_DIR else [])
    out = {}
    for folder, group in folders:
        for p in sorted(folder.rglob("*.yaml")) if folder.is_dir() else []:
            rel = p.relative_to(folder).parent.as_posix()
            out[("/".join(g for g in (group, rel) if g not in ("", ".")), p.stem)] = p
    return out


def shadows(dirs: Sequence[Path] | None = None) -> list[str]:
    """One line for each option file named like one an earlier config folder has: Hydra would load
    the earlier one and never this one, so it is refused rather than silently ignored."""
    dirs = conf_dirs() if dirs is None else list(dirs)
    seen: dict[tuple[str, str], Path] = {}
    lines = []
    for d in dirs:
        for (group, name), path in option_files(d).items():
            if (group, name) in seen:
                what = f"option {name} of group {group}" if group else "primary config"
                lines.append(f"{path} is refused: {seen[(group, name)]} is the {what}; give yours another name")
            seen.setdefault((group, name), path)
    return lines


def check_shadows(dirs: Sequence[Path] | None = None) -> None:
    """Raise ``ConfigError`` (the first of ``shadows``) when a config folder shadows another's option."""
    refused = shadows(dirs)
    if refused:
        raise ConfigError(refused[0])


def _read(path: Path) -> dict:
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as e:
        raise ConfigError(f"{path}: cannot be read: {e.strerror or e}") from None
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: invalid YAML: {getattr(e, 'problem', None) or str(e).splitlines()[0]}") from None
    if data is not None and not isinstance(data, dict):
        raise ConfigError(f"{path}: a study file is a mapping, not a {type(data).__name__}")
    return data or {}


def _check(path: Path, info: object) -> dict:
    """``sweep_info``, each of its keys checked (one line naming the file, the key and the value)."""
    if info is None:
        return {}
    if not isinstance(info, dict):
        raise ConfigError(f"{path}: sweep_info={info!r} is not allowed: a mapping of {', '.join(KEYS)}")
    unknown = sorted(set(info) - set(KEYS))
    if unknown:
        raise ConfigError(f"{path}: sweep_info.{unknown[0]} is not a key of sweep_info: one of {', '.join(KEYS)}")
    ok = {
        "section": lambda v: v is None or (isinstance(v, str) and v.strip() != ""),
        "title": lambda v: isinstance(v, str) and v.strip() != "",
        "description": lambda v: isinstance(v, str),
        "baseline": lambda v: isinstance(v, dict),
        "reproduce": lambda v: v is None or (isinstance(v, int) and not isinstance(v, bool) and v >= 1),
    }
    for key, value in info.items():
        if not ok[key](value):
            raise ConfigError(f"{path}: sweep_info.{key}={value!r} is not allowed: {KEYS[key]}")
    return info


def read(path: Path, dirs: Sequence[Path]) -> Study:
    """The study of one study file; its budgets are the ``budget_study`` files of ``dirs``."""
    data = _read(path)
    info = _check(path, data.get("sweep_info"))
    params = ((data.get("hydra") or {}).get("sweeper") or {}).get("params") or {}
    if not isinstance(params, dict):
        raise ConfigError(f"{path}: hydra.sweeper.params={params!r} is not allowed: a mapping {{factor: values}}")
    name = path.stem
    budgets = sorted({p.stem for d in dirs for p in (d / BUDGET).glob("*.yaml")} - {PAPER_BUDGET})
    budgets = [b for b in budgets if any((d / BUDGET_STUDY / f"{b}_{name}.yaml").is_file() for d in dirs)]
    return Study(
        name=name,
        path=path,
        title=info.get("title"),
        description=info.get("description"),
        section=info.get("section"),
        baseline=dict(info.get("baseline") or {}),
        reproduce=info.get("reproduce"),
        factors={str(k): str(v) for k, v in params.items()},
        design=data["design"] if isinstance(data.get("design"), dict) else None,
        budgets=(PAPER_BUDGET, *budgets),
    )


def files(dirs: Iterable[Path]) -> dict[str, Path]:
    """Each study's file: the first of ``dirs`` that has it wins, as in Hydra's search path."""
    out: dict[str, Path] = {}
    for d in dirs:
        for p in sorted(group_dir(d, SWEEP).glob("*.yaml")):
            out.setdefault(p.stem, p)
    return out


def studies(dirs: Sequence[Path] | None = None) -> list[Study]:
    """Every study, by name; a malformed file raises ``ConfigError`` (one line naming it)."""
    dirs = conf_dirs() if dirs is None else list(dirs)
    return [read(p, dirs) for _, p in sorted(files(dirs).items())]


def survey(dirs: Sequence[Path] | None = None) -> tuple[list[Study], list[str]]:
    """Every study that reads, by name, and one line for each study file that does not."""
    dirs = conf_dirs() if dirs is None else list(dirs)
    good, bad = [], []
    for _, path in sorted(files(dirs).items()):
        try:
            study = read(path, dirs)
            study.arms  # noqa: B018  (its factors parse)
            good.append(study)
        except ConfigError as e:
            bad.append(str(e))
    return good, bad


def find(name: str, dirs: Sequence[Path] | None = None) -> Study | None:
    """One study by name (its file alone is read), or None when no study file has that name."""
    dirs = conf_dirs() if dirs is None else list(dirs)
    path = files(dirs).get(name)
    return read(path, dirs) if path is not None else None


def reproduction(catalogue: Iterable[Study]) -> list[Study]:
    """The studies of ``make reproduce``, in its order; two studies at one place are refused."""
    chosen = sorted((s for s in catalogue if s.reproduce is not None), key=lambda s: (s.reproduce, s.name))
    for a, b in zip(chosen, chosen[1:]):
        if a.reproduce == b.reproduce:
            raise ConfigError(
                f"{b.path}: sweep_info.reproduce={b.reproduce} is not allowed: {a.name} has that place already"
            )
    return chosen


def paper(catalogue: Iterable[Study]) -> list[Study]:
    """The studies of the paper (a ``section``), in the reproduction's order, then by name."""
    catalogue = list(catalogue)
    order = {s.name: i for i, s in enumerate(reproduction(catalogue))}
    return sorted((s for s in catalogue if s.section), key=lambda s: (order.get(s.name, len(order)), s.name))


def table(catalogue: Iterable[Study]) -> str:
    """Markdown: each study's place in the reproduction, paper section, title, arms and budgets."""
    lines = ["| study | reproduce | section | title | arms | budgets |", "|---|---:|---|---|---|---|"]
    for s in catalogue:
        arms = (
            "drawn: " + ", ".join(f"{k}={v}" for k, v in s.design.items())
            if s.design
            else f"{s.arms} (" + "; ".join(f"{k}: {', '.join(v)}" for k, v in s.arm_factors.items()) + ")"
        )
        title = s.title or s.description or "-"
        lines.append(
            f"| {s.name} | {s.reproduce or '-'} | {s.section or 'beyond the paper'} | {title} | {arms} "
            f"| {', '.join(s.budgets)} |"
        )
    return "\n".join(lines)
