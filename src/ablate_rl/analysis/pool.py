"""Build a report's recipes in worker processes while the caller computes the claims.

Each recipe writes its own files, so recipes are independent; drawing figures is most of a report's
time, and it is single-threaded. Workers are spawned (no fork of a process holding pyarrow's and
matplotlib's state) and get the context once. Artefacts come back in recipe order, and every
file is the one a serial build writes (``tests/analysis/test_analysis_report.py``).
"""

from __future__ import annotations

import os
import sys
import traceback
from concurrent.futures import Future, ProcessPoolExecutor
from multiprocessing import get_context

from .artefacts import Artefact, Context, build
from .recipes import Recipe

_CTX: Context | None = None  # a worker's context, set once by its initializer


def default_jobs() -> int:
    """Worker processes for a report: the cores this process may use, at most 4 (more rarely pay
    for their start-up)."""
    return max(1, min(4, len(os.sched_getaffinity(0))))


def build_safely(ctx: Context, recipe: Recipe) -> Artefact:
    """``build``, with a failure turned into a failed artefact (one broken figure must not cost the
    others and the claims)."""
    try:
        return build(ctx, recipe)
    except Exception as error:
        print(f"error: recipe {recipe.name} failed:", file=sys.stderr)
        traceback.print_exc()
        return Artefact(recipe, notes=[f"failed: {type(error).__name__}: {error}"], failed=True)


def _init(ctx: Context) -> None:
    global _CTX
    _CTX = ctx
    os.environ.setdefault("MPLBACKEND", "Agg")


def _build_in_worker(recipe: Recipe) -> Artefact:
    assert _CTX is not None, "worker started without its context"
    return build_safely(_CTX, recipe)


class RecipeBuilds:
    """``with RecipeBuilds(ctx, recipes, jobs) as builds: ...; builds.results()``: with ``jobs > 1``
    the recipes start building on entry; with 1 they are built in-process by ``results``."""

    def __init__(self, ctx: Context, recipes: list[Recipe], jobs: int = 1):
        self.ctx, self.recipes = ctx, recipes
        self.jobs = max(1, min(jobs, len(recipes)))
        self.executor: ProcessPoolExecutor | None = None
        self.futures: list[Future] = []

    def __enter__(self) -> RecipeBuilds:
        if self.jobs > 1:
            self.executor = ProcessPoolExecutor(
                self.jobs, mp_context=get_context("spawn"), initializer=_init, initargs=(self.ctx,)
            )
            self.futures = [self.executor.submit(_build_in_worker, r) for r in self.recipes]
        return self

    def results(self, verbose: bool = False) -> list[Artefact]:
        """Every recipe's artefact, in recipe order (``verbose``: one line each on stderr)."""
        out = []
        for i, recipe in enumerate(self.recipes):
            try:
                artefact = self.futures[i].result() if self.futures else build_safely(self.ctx, recipe)
            except Exception as error:  # the worker itself died (killed, out of memory)
                artefact = Artefact(recipe, notes=[f"failed: worker: {type(error).__name__}: {error}"], failed=True)
            if verbose:
                built = f"{len(artefact.files)} file(s)"
                status = built if artefact.files else "not built: " + "; ".join(artefact.notes)
                print(f"  {recipe.name}: {status}", file=sys.stderr)
            out.append(artefact)
        return out

    def __exit__(self, *exc) -> None:
        if self.executor is not None:
            self.executor.shutdown(wait=True, cancel_futures=exc[0] is not None)
