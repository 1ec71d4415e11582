"""Analyse a runs folder: completeness report, figures, effect tables and report.md.

`python -m ablate_rl.analysis {load,curves,effects,report} RUNS_DIR [--out DIR] [--study S] [--recipes FILE]`;
`python -m ablate_rl.analysis contrast RUNS_DIR --study S --a ARM --b ARM [--metric M]`: any pair of arms.
Exit status 0 also when studies or data files are missing (they are reported); 1 when a study
named with ``--study`` has no usable run; 2 for bad arguments or an unusable recipes file.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from dataclasses import replace
from pathlib import Path

import pandas as pd

from ablate_rl.cli import positive_int, prog_name, quiet_on_closed_pipe
from ablate_rl.config import layout
from ablate_rl.logger import atomic_write_bytes, atomic_write_text

from . import completeness
from .claims import METRICS, ClaimError, evaluate, load_claims, parse_claims
from .contrast import EXPECTATIONS
from .load import RunSet, load_runs
from .pool import default_jobs
from .recipes import FIGURE_KINDS, KINDS, TABLE_KINDS, RecipeError, load_recipes
from .report import build_all, write_completeness
from .tables import to_markdown
from .verdicts import display

# the paper's recipes and claims, shipped with the package
DEFAULT_RECIPES = layout.RECIPES
DEFAULT_CLAIMS = layout.CLAIMS
COMMAND_KINDS = {"curves": FIGURE_KINDS, "effects": TABLE_KINDS, "report": KINDS}


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog_name("analysis"), description=__doc__.splitlines()[0])
    p.add_argument(
        "command",
        choices=["load", *COMMAND_KINDS, "contrast"],
        help="load: completeness report; curves: figures; effects: tables; report: all + report.md "
        "and claims.md; contrast: one contrast of two arms (--study, --a, --b)",
    )
    p.add_argument("runs_dir", type=Path, help="runs folder (runs/ or any folder of Hydra outputs)")
    p.add_argument("--out", type=Path, default=None, help="output folder (default figures/; load: none)")
    p.add_argument("--recipes", type=Path, default=None, help=f"recipes file (default {DEFAULT_RECIPES} if present)")
    p.add_argument("--study", action="append", default=None, help="only this study (repeatable)")
    p.add_argument(
        "--include-running",
        action="store_true",
        help="also analyse running and interrupted runs (default: completed runs only)",
    )
    p.add_argument("--no-auto", action="store_true", help="no automatic recipes for studies without one")
    p.add_argument("--no-cache", action="store_true", help="neither read nor write the Parquet cache")
    p.add_argument("--resamples", type=int, default=2000, help="bootstrap resamples (default 2000)")
    p.add_argument("--quiet", action="store_true", help="do not print the completeness report")
    p.add_argument(
        "--jobs",
        type=positive_int,
        default=None,
        help="worker processes drawing the figures and tables (default: the usable cores, at most 4; "
        "1: in this process); the files are the same for any value",
    )
    p.add_argument("--claims", type=Path, default=None, help=f"claims file (default {DEFAULT_CLAIMS} if present)")
    p.add_argument("--no-claims", action="store_true", help="report: no claims.md / claims.csv")
    g = p.add_argument_group("contrast (any pair of arms)")
    g.add_argument("--a", help="arm label, e.g. lecun or 'init=lecun, algo.warmup_steps=10000'")
    g.add_argument("--b", help="arm label, or a number (one-sample contrast)")
    g.add_argument(
        "--metric", default="final", choices=[m for m in METRICS if m not in ("action_sd", "mass_at_limits")]
    )
    g.add_argument("--expect", default="greater", choices=EXPECTATIONS)
    g.add_argument("--tasks", default=None, help="comma-separated tasks (default: every task both arms have)")
    g.add_argument("--min-effect", type=float, default=None, help="minimum effect of interest (default per metric)")
    return p


def _claims(args, p: argparse.ArgumentParser):
    if args.no_claims:
        return None
    path = args.claims or (DEFAULT_CLAIMS if DEFAULT_CLAIMS.is_file() else None)
    if path is None:
        return None
    if not path.is_file():
        p.error(f"--claims {path}: no such file")
    try:
        return load_claims(path)
    except ClaimError as error:
        p.error(str(error))


def _contrast(args, p: argparse.ArgumentParser, runset) -> int:
    if not (args.study and len(args.study) == 1 and args.a and args.b):
        p.error("contrast needs one --study, --a and --b")
    try:
        b = float(args.b)
    except ValueError:
        b = args.b
    entry = {
        "id": f"{args.study[0]}: {args.a} vs {args.b}",
        "quote": "(command line)",
        "section": "-",
        "study": args.study[0],
        "a": args.a,
        "b": b,
        "metric": args.metric,
        "expect": args.expect,
        "tasks": args.tasks.split(",") if args.tasks else None,
        "min_effect": args.min_effect,
    }
    try:
        claims, settings = parse_claims({"claims": [entry]})
    except ClaimError as error:
        p.error(str(error))
    frame = evaluate(runset, claims, settings, use_cache=not args.no_cache)
    print(to_markdown(display(frame, {c.id: c for c in claims}, Path("."))))
    row = frame.iloc[0]
    if row["verdict"] == "not run":
        print(f"not run: {row['reason']}")
    return 0


def _recipes(args, p: argparse.ArgumentParser):
    path = args.recipes
    if path is None:
        if not DEFAULT_RECIPES.is_file():
            return [], Path(".")
        path = DEFAULT_RECIPES
    if not path.is_file():
        p.error(f"--recipes {path}: no such file")
    try:
        return load_recipes(path), path.resolve().parent.parent
    except RecipeError as error:
        p.error(str(error))


#: the free space below which the analysis writes nothing (a margin over the few MB a report,
#: its figures and tables take)
SPACE_MIN = 32 * 2**20


def out_problem(out: Path) -> str | None:
    """Why ``--out`` cannot take the outputs (checked before anything is read or written), or ``None``."""
    if os.path.lexists(out) and not out.is_dir():
        return f"--out {out} is not a folder"
    folder = out.absolute()
    while not os.path.lexists(folder):  # the folders to be made are made inside the nearest existing one
        folder = folder.parent
    if not folder.is_dir():
        return f"--out {out}: {folder} is in the way (not a folder)"
    if not os.access(folder, os.W_OK | os.X_OK):
        return f"--out {out}: cannot write into {folder} (permission denied)"
    free = shutil.disk_usage(folder).free
    if free < SPACE_MIN:
        return f"--out {out}: {free / 2**20:.1f} MB free on its disk; a report may take {SPACE_MIN // 2**20} MB"
    return None


@quiet_on_closed_pipe
def main(argv=None) -> int:
    p = parser()
    args = p.parse_args(argv)
    try:
        return analyse(p, args)
    except BrokenPipeError:  # stdout's reader is gone, not a disk: quiet_on_closed_pipe ends it
        raise
    except OSError as error:  # a disk that fills while writing: the files written whole so far stay
        where = error.filename or args.out or args.runs_dir
        print(f"error: cannot write {where}: {error.strerror or error}", file=sys.stderr)
        return 1


def analyse(p: argparse.ArgumentParser, args) -> int:
    if not args.runs_dir.is_dir():
        p.error(f"RUNS_DIR {args.runs_dir}: no such folder")
    out_dir = args.out or (Path("figures") if args.command in COMMAND_KINDS else None)
    problem = out_problem(out_dir) if out_dir is not None else None
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        return 1
    if args.resamples < 100:
        p.error(f"--resamples {args.resamples}: use at least 100")
    recipes, base_dir = _recipes(args, p) if args.command not in ("load", "contrast") else ([], Path("."))
    claims = _claims(args, p) if args.command == "report" else None
    runset = load_runs(args.runs_dir, use_cache=not args.no_cache, progress=not args.quiet)
    if args.command == "load" and args.study:
        runset = only_studies(runset, args.study)
    if not args.quiet:
        print(completeness.report_text(runset, limit=50))
    if args.command == "contrast":
        return _contrast(args, p, runset)
    states = ("completed", "running", "interrupted") if args.include_running else ("completed",)
    if args.command == "load":
        if args.out:
            args.out.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(args.out / "evals.parquet", runset.evals.to_parquet(index=False))
            atomic_write_text(args.out / "runs.csv", runset.runs.to_csv(index=False))
            write_completeness(runset, args.out)
            print(f"wrote {args.out}/evals.parquet, runs.csv, completeness.csv, missing.csv, issues.csv")
        return 1 if unusable_studies(runset, args.study or [], states) else 0
    out = args.out or Path("figures")
    report = build_all(
        runset,
        recipes,
        out,
        kinds=COMMAND_KINDS[args.command],
        studies=args.study,
        states=states,
        auto=not args.no_auto,
        base_dir=base_dir,
        write_md=args.command == "report",
        use_cache=not args.no_cache,
        n_resamples=args.resamples,
        verbose=not args.quiet,
        claims=claims,
        jobs=args.jobs or default_jobs(),
    )
    print(
        f"built {len(report.built)} of {len(report.artefacts)} recipes into {out}/"
        + (
            f" ({len(report.not_built)} not built, reasons above" + (" and in report.md)" if report.path else ")")
            if report.not_built
            else ""
        )
        + (f"; report: {report.path}" if report.path else "")
    )
    if report.failed:
        names = ", ".join(a.recipe.name for a in report.failed)
        print(f"error: {len(report.failed)} recipe(s) failed ({names}); tracebacks above", file=sys.stderr)
    return 1 if unusable_studies(runset, args.study or [], states) or report.failed else 0


def only_studies(runset: RunSet, studies: list[str]) -> RunSet:
    """``runset`` narrowed to ``studies``: its runs, evaluations, expected jobs, issues and study.json."""
    return replace(
        runset,
        runs=_rows_of(runset.runs, studies),
        evals=_rows_of(runset.evals, studies),
        issues=_rows_of(runset.issues, studies),
        expected=_rows_of(runset.expected, studies),
        studies={name: data for name, data in runset.studies.items() if name in studies},
        arm_keys={name: keys for name, keys in runset.arm_keys.items() if name in studies},
    )


def _rows_of(frame: pd.DataFrame, studies: list[str]) -> pd.DataFrame:
    rows = frame[frame["study"].astype(str).isin(studies)].reset_index(drop=True)
    for column in rows.select_dtypes("category"):  # no other study's name left in a column's categories
        rows[column] = rows[column].cat.remove_unused_categories()
    return rows


def unusable_studies(runset, studies: list[str], states) -> list[str]:
    """Named studies without one usable run in ``states``; each gets one line on stderr."""
    runs = runset.runs
    bad = []
    for study in studies:
        mine = runs[runs["study"] == study] if len(runs) else runs
        # a diverged run is a result (it enters the statistics by the survivorship rule)
        usable = (
            mine[(mine["usable"] & mine["state"].isin(states)) | (mine["state"] == "diverged")] if len(mine) else mine
        )
        if len(usable) == 0:
            counts = ", ".join(f"{n} {s}" for s, n in mine["state"].value_counts().items()) if len(mine) else "no runs"
            print(
                f"error: study {study} has no usable run ({counts}); see the completeness report above", file=sys.stderr
            )
            bad.append(study)
    return bad


if __name__ == "__main__":
    sys.exit(main())
