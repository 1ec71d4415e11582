"""Plan a launch before Hydra runs it: expand the sweep, validate every job, report.

``plan`` reproduces Hydra's BasicSweeper expansion (``hydra.sweeper.params`` from the
config, then the command line) with Hydra's own parser, composes each distinct job
config and validates it, so a bad value fails in one line before any job starts, not
three days into a SLURM array. It also names each job's folder exactly as Hydra will,
which lets a relaunch say how many runs are done, partial, failed or new.
"""

from __future__ import annotations

import dataclasses
import os
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import yaml
from hydra import compose, initialize_config_dir
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

import ablate_rl.launch.slurm  # noqa: F401  (registers ${slurm_minutes:} for hydra/launcher=slurm)
from ablate_rl.algos import registry as algos
from ablate_rl.analysis.factors import normalize_value
from ablate_rl.config import catalog
from ablate_rl.config import contract as C
from ablate_rl.config.catalog import CONF_DIR, conf_dirs, group_dir  # where the configs are (used here, and by many)
from ablate_rl.config.hydra_compat import expand_sweep, overrides_dirname
from ablate_rl.launch import design as designs
from ablate_rl.launch.results import restore
from ablate_rl.launch.share import share
from ablate_rl.logger import atomic_write_text, number, read_json, write_json
from ablate_rl.run.config import ConfigError, check_seed, cores, validate
from ablate_rl.run.record import DAMAGED, NEW, Record, inspect
from ablate_rl.techniques import registry

if TYPE_CHECKING:
    from ablate_rl.run.config import RunConfig


#: the config groups whose options are registered in code (Hydra's ConfigStore), not files
STORED: dict[str, Callable[[], Mapping[str, Any]]] = {
    **{group: partial(registry.options, group) for group in registry.GROUPS},
    algos.GROUP: algos.load,
}


def load_stored() -> None:
    """Store every registered option in Hydra's ConfigStore (before anything composes; the run
    settings are stored by importing ``run.config``)."""
    for load in STORED.values():
        load()


def load_or_exit() -> None:
    """Every plugin (``ablate_rl.config.plugins``: its techniques, algorithms and study folders) at the start
    of a command-line entry point, and the config folders' names checked (``catalog.shadows``): a
    broken plugin or a file shadowing another ends it in one line (exit status 2), before any work."""
    try:
        load_stored()
        catalog.check_shadows()
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)


OmegaConf.register_new_resolver("job_dir", C.folder_name, replace=True)


def task_key(job: list[str]) -> tuple[str, ...]:
    """A job's task overrides (Hydra's sweeper leaves the ``hydra*`` ones out of each job's list)."""
    return tuple(o for o in job if not o.lstrip("+~").startswith("hydra"))


@dataclass
class Job:
    overrides: list[str]
    dir: Path
    run: RunConfig | None = None  # the job's validated config (for costs and identity)

    @property
    def identity(self) -> str:
        """What this job computes (``contract.config_hash`` of its config): equal across studies."""
        assert self.run is not None, "a planned job has its config"
        return C.config_hash(self.run)

    def record(self) -> Record:
        return inspect(self.dir, root=self.dir.parent.parent)  # the run root: shares link inside it

    def write_hydra_files(self) -> None:
        """Its ``.hydra/`` as Hydra would write it, for a job that is not launched (``write_hydra_files``)."""
        write_hydra_files(self)

    @property
    def state(self) -> str:
        """``new``, a recorded state, ``damaged`` or ``mismatch`` (``record.Record.state``), read now."""
        return self.record().state(self.identity if self.run is not None else None)


@dataclass
class Plan:
    study: str
    root: Path
    jobs: list[Job]
    baseline: dict = field(default_factory=dict)
    sweep: str | None = None
    launcher: str = "basic"  # basic (one job after another), local (joblib workers) or slurm
    workers: int = 1
    warnings: list[str] = field(default_factory=list)  # printed before the launch
    hydra_overrides: list[str] = field(default_factory=list)  # appended to the launch (a capped n_jobs)
    budget: str = "paper"  # the Hydra budget choice: results/<budget>/ of the results store
    results: Path = Path("results")  # the results root (``results_root``)
    design: dict = field(default_factory=dict)  # a random design's record (``design.Design.as_json``)

    def launched_jobs(self) -> list[list[str]] | None:
        """The task overrides Hydra's sweeper launches in place of its own grid (a random design's
        jobs), or None: the sweeper expands the study's grid itself."""
        return [list(task_key(j.overrides)) for j in self.jobs] if self.design else None

    def check_folders(self) -> None:
        """Refuse, in one line, a launch that would write into a folder recording another run."""
        bad = [m for job in self.jobs if job.run is not None and (m := job.record().mismatch(job.identity))]
        if bad:
            raise ConfigError(
                f"{len(bad)} of the {len(self.jobs)} run folders of study {self.study} hold a run of another "
                f"configuration, and nothing is written over a run: {bad[0]}; launch it under another study= "
                f"(or run_root=), or move those folders away"
            )

    def damaged(self) -> list[tuple[Job, str]]:
        return [(j, r.why) for j in self.jobs if (r := j.record()).state() == DAMAGED]

    def set_aside(self, job: Job) -> Path:
        """Move a damaged run folder to ``<study>/.damaged/`` (the analysis does not read it), so the
        job trains anew; returns where it went."""
        aside = self.root / ".damaged"
        aside.mkdir(exist_ok=True)
        n = 0
        while (target := aside / f"{job.dir.name}.{n}").exists():
            n += 1
        os.replace(job.dir, target)
        return target

    def steps_done(self, job: Job) -> int:
        return number((read_json(job.dir / C.STATUS) or {}).get("checkpoint_step"), int) or 0

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for job in self.jobs:
            out[job.state] = out.get(job.state, 0) + 1
        return out

    def summary(self) -> str:
        c = self.counts()
        done = sum(c.get(s, 0) for s in C.FINAL_STATES)
        resume = c.get(C.INTERRUPTED, 0) + c.get(C.RUNNING, 0)
        damaged = c.get(DAMAGED, 0)
        return (
            f"study {self.study}: {len(self.jobs)} runs — {done} done (skipped: "
            f"{c.get('completed', 0)} completed, {c.get('diverged', 0)} diverged), "
            f"{resume} to resume, {c.get('failed', 0)} failed to re-run, {c.get(NEW, 0)} new"
            + (f", {damaged} damaged (not trained: see above)" if damaged else "")
            + (designs.summary(self.design) if self.design else "")
        )

    def write_study_json(self, shared: dict[str, str] | None = None, restored: dict[str, str] | None = None) -> Path:
        """Record the expected grid for the analysis (merged with earlier launches), which jobs are
        shared with another study's finished run (``share.share``) and which were restored from the
        results store (``results.restore``)."""
        path = self.root / C.STUDY
        self.root.mkdir(parents=True, exist_ok=True)
        previous = read_json(path) or {}
        earlier = previous.get("jobs")
        jobs = (
            {j["dir"]: j for j in earlier if isinstance(j, dict) and isinstance(j.get("dir"), str)}
            if isinstance(earlier, list)
            else {}
        )
        for job in self.jobs:
            jobs[job.dir.name] = {
                "dir": job.dir.name,
                "overrides": dict(o.split("=", 1) for o in job.overrides if "=" in o and not o.startswith("hydra")),
            }
        factors: dict[str, list] = {}
        for j in jobs.values():
            for k, v in _mapping(j.get("overrides")).items():
                k = k.lstrip("+~")
                if k != "sweep" and v not in factors.setdefault(k, []):
                    factors[k].append(v)
        shared = {**_mapping(previous.get("shared")), **(shared or {})}
        restored = {**_mapping(previous.get("restored")), **(restored or {})}
        write_json(
            path,
            {
                "study": self.study,
                "sweep": self.sweep or previous.get("sweep"),
                "shared": shared,
                **({"restored": restored} if restored else {}),
                "baseline": self.baseline or previous.get("baseline", {}),
                **({"design": self.design} if self.design else {}),
                "factors": factors,
                "jobs": list(jobs.values()),
            },
        )
        return path


def write_hydra_files(job: Job) -> None:
    """The job's ``.hydra/`` (config, hydra, overrides) as Hydra writes it at launch, for a job that
    is not launched (shared or restored): the analysis reads this study's factors from it."""
    with initialize_config_dir(str(CONF_DIR), version_base="1.3", job_name="ablate_rl"):
        cfg = _compose(job.overrides)
    out = job.dir / ".hydra"
    out.mkdir(parents=True, exist_ok=True)
    task = OmegaConf.masked_copy(cfg, [k for k in cfg if k != "hydra"])
    atomic_write_text(out / "config.yaml", OmegaConf.to_yaml(task))
    atomic_write_text(out / "hydra.yaml", OmegaConf.to_yaml(OmegaConf.masked_copy(cfg, ["hydra"])))
    atomic_write_text(out / "overrides.yaml", OmegaConf.to_yaml(cfg.hydra.overrides.task))


@dataclass
class Prepared:
    """What ``prepare`` did (or, in a dry run, would do) before the launch."""

    shared: dict[str, str] = field(default_factory=dict)  # job -> source, relative to the run root
    restored: dict[str, str] = field(default_factory=dict)  # job -> source, relative to the results root
    damaged: list[tuple[Job, str]] = field(default_factory=list)  # left as they are: not trained
    set_aside: list[tuple[Job, Path | None]] = field(default_factory=list)  # damaged, moved away to train anew
    skip: set[tuple[str, ...]] = field(default_factory=set)  # ``task_key`` of each job not to launch

    @property
    def not_trained(self) -> set[str]:
        return set(self.shared) | set(self.restored)

    def launches(self, job: list[str]) -> bool:
        """Whether Hydra should launch this job (``hydra_compat.launching_only``): not when it is done,
        shared, restored or damaged; launching it would let Hydra rewrite its ``.hydra/`` and ``run.log``."""
        return task_key(job) not in self.skip


def prepare(launch: Plan, dry_run: bool = False, retrain_damaged: bool = False) -> Prepared:
    """Before a multirun: set damaged runs aside to train anew (on request; a share whose source
    is gone always), share new jobs with finished runs of other studies, restore new jobs from
    the results store, and tell the sweeper which jobs not to launch."""
    out = Prepared()
    for job, why in launch.damaged():
        rec = job.record()
        dangling_share = bool((rec.status or {}).get("shared_from")) and bool(rec.lost_logs)
        if retrain_damaged or dangling_share:
            out.set_aside.append((job, None if dry_run else launch.set_aside(job)))
        else:
            out.damaged.append((job, why))
    aside = {j.dir.name for j, _ in out.set_aside}
    out.shared = share(launch.jobs, launch.root.parent, launch.study, dry_run=dry_run, also_new=aside)
    pending = [j for j in launch.jobs if j.dir.name not in out.shared]
    out.restored = restore(pending, launch, dry_run=dry_run, also_new=aside)
    out.skip = {
        task_key(j.overrides)
        for j in launch.jobs
        if j.dir.name in out.not_trained or (j.dir.name not in aside and j.state in (*C.FINAL_STATES, DAMAGED))
    }
    return out


def _mapping(value) -> dict:
    return value if isinstance(value, dict) else {}


def _one_line(e: Exception) -> str:
    text = str(e).strip().splitlines()
    return text[0] if text else type(e).__name__


def plan(overrides: list[str], multirun: bool) -> Plan:
    """Expand and validate; raises ``ConfigError`` with one line on the first bad job."""
    parser = OverridesParser.create()
    try:
        parsed = parser.parse_overrides(overrides)
    except HydraException as e:
        raise ConfigError(f"cannot parse overrides: {_one_line(e)}") from None
    catalog.check_shadows()  # a file of user_conf/ (or a plugin's) that Hydra would never load
    check_group_choices(parsed)
    warnings = given_twice(parsed)
    check_one_folder(parsed)
    fixed = [str(o.input_line) for o in parsed if not o.is_sweep_override()]  # parsed from strings: never None
    if not multirun and len(fixed) != len(parsed):
        raise ConfigError("a sweep override (a,b or range()) needs -m/--multirun")
    with initialize_config_dir(str(CONF_DIR), version_base="1.3", job_name="ablate_rl"):
        base = _compose(fixed)
        sweeper_params = base.hydra.sweeper.get("params")
        params = cast(dict, OmegaConf.to_container(sweeper_params)) if multirun and sweeper_params else {}
        design = _design(base, params, parsed, multirun)
        lines = [f"{k}={v}" for k, v in params.items()] + list(overrides) + design_seeds(design, parsed)
        for line in lines[: len(params)]:
            try:
                parser.parse_overrides([line])
            except HydraException as e:
                raise ConfigError(
                    f"hydra.sweeper.params of the study file: cannot parse {line!r}: {_one_line(e)}"
                ) from None
        try:
            expanded = parser.parse_overrides(lines)
            check_group_choices(expanded)
            grid = expand_sweep(expanded)
        except HydraException as e:
            raise ConfigError(f"cannot expand the sweep: {_one_line(e)}") from None
        job_overrides = grid if multirun else [fixed]
        if not job_overrides:
            raise ConfigError(f"the sweep {' '.join(overrides)!r} expands to no job (an empty range() or list?)")
        root = Path(str(base.hydra.sweep.dir)) if multirun else Path(base.run_root) / str(base.study)
        exclude = list(base.hydra.job.config.override_dirname.exclude_keys)
        drawn = None
        if design is not None:
            validate_job = lambda job: _validate(_compose(job))  # noqa: E731
            drawn = designs.expand(design, job_overrides, validate_job, lambda job: _seed_of(job, base.get("seed")))
            job_overrides, arms = drawn.jobs, drawn.runs
            warnings += drawn.dropped
        else:
            arms = _check_jobs(job_overrides, base)
        jobs = [Job(job, root / _job_dir(parser, job, exclude, root), run) for job, run in zip(job_overrides, arms)]
        check_paths(root, jobs)
        launcher, workers = _launcher(base.hydra.launcher)
        hydra_overrides = []
        if launcher == "local" and workers > cores():
            warnings.append(
                f"hydra.launcher.n_jobs={workers} is more than the {cores()} cores this process may use: "
                f"capped at {cores()} workers"
            )
            workers = cores()
            hydra_overrides.append(f"hydra.launcher.n_jobs={workers}")
        info = base.get("sweep_info") or {}
        baseline = cast(dict, OmegaConf.to_container(info["baseline"])) if info and info.get("baseline") else {}
        check_baseline(baseline, expanded)
        sweep = next((o.split("=", 1)[1] for o in fixed if o.lstrip("+").startswith("sweep=")), None)
        budget = str(base.hydra.runtime.choices.get("budget") or "paper")
    return Plan(
        str(base.study),
        root,
        jobs,
        baseline,
        sweep,
        launcher=launcher,
        workers=workers,
        warnings=warnings,
        hydra_overrides=hydra_overrides,
        budget=budget,
        results=results_root(base.get("results_root"), base.run_root),
        design=drawn.record if drawn is not None else {},
    )


def _design(base, params: dict, parsed, multirun: bool) -> designs.Design | None:
    """A study file's random design (``design:`` and ``choices:``), checked against the overrides
    that fix or sweep a key: none may set a choice, and its seeds are ``design.seeds``."""
    if base.get("design") is None:
        if base.get("choices") is not None:
            raise ConfigError("choices is not allowed without design: add design: {kind: random, ...}")
        return None
    if not multirun:
        raise ConfigError(f"study {base.study} has a design: launch it with -m/--multirun")
    design = designs.load(base, lambda name: group_options(name) if is_group(name) else None)
    given = {f"{k}": "hydra.sweeper.params" for k in params} | {
        o.key_or_group.lstrip("+~"): "the command line" for o in parsed
    }
    for choice in design.choices:
        key = choice.key.split(".", 1)[0] if choice.kind == "switch" else choice.key
        if key in given:
            raise ConfigError(
                f"choices.{choice.key} is not allowed: {given[key]} also sets {key}; a key is a design choice "
                f"or a fixed or swept value, not both"
            )
    if given.get("seed") == "hydra.sweeper.params":
        raise ConfigError("hydra.sweeper.params.seed is not allowed in a study with a design: set design.seeds")
    return design


def design_seeds(design: designs.Design | None, parsed) -> list[str]:
    """``seed=range(design.seeds)``, unless the command line gives the seeds."""
    if design is None or any(o.key_or_group.lstrip("+~") == "seed" for o in parsed):
        return []
    return [f"seed=range({design.seeds})"]


def results_root(value: str | None, run_root: str) -> Path:
    """The results store: ``results_root``, or ``results/`` beside the runs root."""
    return Path(value) if value else Path(run_root).parent / "results"


def name_max(path: Path) -> int:
    """The longest file name the filesystem of ``path`` (its nearest existing folder) allows."""
    existing = next((p for p in [path, *path.parents] if p.is_dir()), Path("."))
    try:
        return os.pathconf(existing, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def check_paths(root: Path, jobs: list[Job]) -> None:
    """Every folder the launch makes can be made: names within the filesystem's length, no file
    in the way, a writable parent; checked before study.json is written (and with --dry-run)."""
    limit = name_max(root)
    for part in root.parts:
        if len(part.encode()) > limit:
            raise ConfigError(
                f"the study folder name {part[:40]!r}... is {len(part.encode())} bytes: at most {limit} "
                f"(the filesystem's limit); choose a shorter study="
            )
    for job in jobs:
        n = len(job.dir.name.encode())
        if n > limit:
            raise ConfigError(
                f"the run folder name of job [{' '.join(job.overrides)[:80]}...] is {n} bytes: at most "
                f"{limit} (the filesystem's limit); override fewer keys on the command line, or put them in a "
                f"study file whose values are not named in the folder"
            )
    for path in [root, *(j.dir for j in jobs)]:
        if os.path.lexists(path) and not path.is_dir():
            raise ConfigError(f"{path} is in the way: a file where a run folder goes; move it away")
    existing = next((p for p in [root, *root.parents] if os.path.lexists(p)), Path("."))
    if not existing.is_dir():
        raise ConfigError(f"{existing} is in the way: a file where the folder of {root} goes; move it away")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ConfigError(f"{existing} is not writable: the runs of {root} cannot be made there; set run_root=")


def _job_dir(parser, job: list[str], exclude: list[str], root: Path) -> str:
    """The job's folder name exactly as Hydra will make it; refused when it would leave ``root``."""
    task_overrides = [o for o in parser.parse_overrides(job) if not o.is_hydra_override()]
    name = C.folder_name(overrides_dirname(task_overrides, exclude))
    if "/" in name or name in (".", "..") or "\0" in name:
        raise ConfigError(
            f"the run folder name {name!r} would leave {root}: override values that become "
            f"folder names may not hold '/'"
        )
    return name


def _seed_of(job: list[str], default) -> int | None:
    """The job's seed when it is a whole-number literal (else ``None``: validated with the job)."""
    value = next((o.split("=", 1)[1] for o in reversed(job) if o.lstrip("+").startswith("seed=")), default)
    try:
        return int(str(value))
    except ValueError:
        return None


def _check_jobs(job_overrides: list[list[str]], base) -> list:
    """Validate each distinct config once (the seed never changes it), each seed, and that no two
    jobs compute the same run; returns each job's validated ``RunConfig``."""
    validated: dict[tuple, RunConfig] = {}
    computes: dict[tuple, list[str]] = {}
    runs = []
    for job in job_overrides:
        seed = _seed_of(job, base.get("seed"))
        key = tuple(o for o in job if not o.lstrip("+").startswith("seed=")) if seed is not None else tuple(job)
        if key not in validated:
            composed = base if job == list(base.hydra.overrides.task) else _compose(job)  # a single run: once
            validated[key] = _validate(composed)
        if seed is None:
            seed = validated[key].seed
        check_seed(seed)
        identity = (C.config_hash(dataclasses.replace(validated[key], seed=0)), seed)
        if identity in computes:
            raise ConfigError(
                f"jobs [{' '.join(computes[identity])}] and [{' '.join(job)}] compute the same run "
                f"(same configuration and seed): list each value once"
            )
        computes[identity] = job
        runs.append(dataclasses.replace(validated[key], seed=seed))
    return runs


def given_twice(overrides) -> list[str]:
    """A warning for each key given twice on the command line (Hydra keeps the last one)."""
    seen: dict[str, str] = {}
    warnings = []
    for o in overrides:
        key = ("~" if o.is_delete() else "") + o.get_key_element()
        if key in seen and seen[key] != o.input_line:
            warnings.append(
                f"{key.lstrip('~+')} is given twice ({seen[key]}, then {o.input_line}): "
                f"the last one, {o.input_line}, is used"
            )
        seen[key] = o.input_line
    return warnings


ONE_FOLDER = ("study", "run_root", "hydra.sweep.dir", "hydra.sweep.subdir", "hydra.run.dir")


def check_one_folder(overrides) -> None:
    """One folder holds a study: its runs and its study.json (so a relaunch finds both)."""
    for o in overrides:
        key = o.key_or_group
        if key in ONE_FOLDER[:2] and o.is_sweep_override():
            raise ConfigError(
                f"{key} cannot be swept ({o.input_line}): one study lives in one folder; launch each {key} on its own"
            )
        if key == "hydra.sweep.subdir" or key == "hydra.run.dir":
            raise ConfigError(
                f"{key} cannot be changed ({o.input_line}): run folders are named "
                f"<run_root>/<study>/<overrides>; set run_root= and study= instead"
            )


def check_baseline(baseline: dict, expanded) -> None:
    """``sweep_info.baseline`` names a factor of the study and one of its values."""
    if not baseline:
        return
    values: dict[str, set] = {}
    for o in expanded:
        key = o.key_or_group.lstrip("+~")
        items = list(o.sweep_string_iterator()) if o.is_sweep_override() else [o.get_value_element_as_str()]
        values.setdefault(key, set()).update(normalize_value(key, v) for v in items)
    if not isinstance(baseline, dict):
        raise ConfigError(f"sweep_info.baseline={baseline!r} is not allowed: a mapping {{factor: value}}")
    for key, value in baseline.items():
        if key not in values:
            raise ConfigError(
                f"sweep_info.baseline.{key} is not allowed: not a factor of the study "
                f"(factors: {', '.join(sorted(values))})"
            )
        if normalize_value(key, value) not in values[key]:
            raise ConfigError(
                f"sweep_info.baseline.{key}={value!r} is not allowed: one of {', '.join(sorted(values[key]))}"
            )


def _launcher(launcher) -> tuple[str, int]:
    """(kind, parallel local workers) of the composed ``hydra.launcher``."""
    target = str(launcher.get("_target_", ""))
    if "submitit" in target and "Slurm" in target:
        return "slurm", 1
    if "joblib" in target.lower():
        n = int(launcher.get("n_jobs") or 1)
        return "local", n if n > 0 else max(1, (os.cpu_count() or 1) + 1 + n)
    return "basic", 1


def compose_run(overrides: list[str]):
    """Compose and validate one run's config exactly as the CLI does (for tools and tests)."""
    try:
        check_group_choices(OverridesParser.create().parse_overrides(list(overrides)))
    except HydraException as e:
        raise ConfigError(f"cannot parse overrides: {_one_line(e)}") from None
    with initialize_config_dir(str(CONF_DIR), version_base="1.3", job_name="ablate_rl"):
        cfg = _compose(list(overrides))
    return _validate(cfg)


def _compose(overrides: list[str]):
    load_stored()
    try:
        return compose("config", overrides=overrides, return_hydra_config=True)
    except (HydraException, OmegaConfBaseException) as e:
        raise ConfigError(_hydra_message(e)) from None
    except yaml.YAMLError as e:  # a malformed config or study file
        mark = getattr(e, "problem_mark", None)
        where = f"{mark.name}:{mark.line + 1}" if mark else "a config file"
        raise ConfigError(f"{where}: invalid YAML: {getattr(e, 'problem', None) or _one_line(e)}") from None
    except ConfigError:
        raise
    except ValueError as e:  # Hydra's own, e.g. a study file whose `defaults:` is empty
        raise ConfigError(_one_line(e)) from None


def _validate(cfg) -> RunConfig:
    cfg = OmegaConf.masked_copy(cfg, [k for k in cfg if k != "hydra"])
    return validate(cfg)


def group_options(group: str) -> list[str]:
    """The options of a config group: its files, and for algorithms and techniques the registered ones."""
    stored = STORED[group]() if group in STORED else {}
    return sorted({p.stem for d in conf_dirs() for p in group_dir(d, group).glob("*.yaml")} | set(stored))


def is_group(name: str) -> bool:
    """Whether ``name`` is a config group (a folder of options, or one registered in code)."""
    return "." not in name and (any(group_dir(d, name).is_dir() for d in conf_dirs()) or name in STORED)


def check_group_choices(overrides) -> None:
    """``group=option`` names an existing option file (Hydra's own error spans many lines)."""
    for o in overrides:
        group = o.key_or_group
        is_group = any(group_dir(d, group).is_dir() for d in conf_dirs()) or group in STORED
        if "." in group or not is_group or o.is_delete():
            continue
        values = list(o.sweep_string_iterator()) if o.is_sweep_override() else [o.get_value_element_as_str()]
        allowed = group_options(group)
        for value in values:
            choices = [c.strip() for c in value.strip("[]").split(",") if c.strip()]
            for choice in choices:
                if choice not in allowed:
                    raise ConfigError(f"{group}={choice!r} is not allowed: one of {', '.join(allowed)}")
            twice = sorted({c for c in choices if choices.count(c) > 1})
            if twice:
                raise ConfigError(f"{group}={value} is not allowed: it lists {', '.join(twice)} twice")


def _hydra_message(e: Exception) -> str:
    """Hydra's multi-line errors, folded into one line."""
    lines = [ln.strip() for ln in str(e).strip().splitlines() if ln.strip()]
    if lines and lines[0].startswith("In ") and len(lines) > 1:  # "In 'config': ..."
        lines = lines[1:]
    if lines and lines[0].startswith("Could not override"):
        key = lines[0].split("'")[1]
        return f"{key} is not a key of the config (to add a new key, prefix it with +)"
    cause = str(e.__cause__ or "").strip()
    if lines and lines[0].startswith("Error merging override") and cause:  # a typed option's field
        return f"{lines[0]}: {cause.splitlines()[0]}"
    return "; ".join(lines[:2]) if lines else type(e).__name__


def main(argv: list[str] | None = None) -> int:
    """``python -m ablate_rl.launch.study --list [--reproduce]``: the study catalogue (``ablate_rl.config.catalog``)."""
    import argparse

    from ablate_rl.cli import prog_name, quiet_on_closed_pipe

    p = argparse.ArgumentParser(
        prog=prog_name("launch.study"), description="The studies: sweeps/, plugins', user_conf/sweep/"
    )
    p.add_argument(
        "--list",
        action="store_true",
        required=True,
        help="a Markdown table: each study's place in the reproduction, paper section, title, arms and budgets",
    )
    p.add_argument(
        "--reproduce",
        action="store_true",
        help="with --list: the reproduction's studies in its order, one name a line (what `make reproduce` runs)",
    )
    args = p.parse_args(argv)

    @quiet_on_closed_pipe
    def show() -> int:
        found, bad = catalog.survey()
        bad = [*catalog.shadows(), *bad]
        try:
            chosen = catalog.reproduction(found) if args.reproduce else found
        except ConfigError as e:
            chosen, bad = [], [*bad, str(e)]
        print("\n".join(s.name for s in chosen) if args.reproduce else catalog.table(chosen))
        for line in bad:
            print(f"error: {line}", file=sys.stderr)
        return 1 if bad else 0

    return show()


if __name__ == "__main__":
    raise SystemExit(main())
