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

from . import reuse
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
    """``with RecipeBuilds(ctx, recipes, jobs) as builds: ...; builds.results()``: recipes whose
    artefact is still valid (``reuse``) are taken as they are; with ``jobs > 1`` the others start
    building on entry, with 1 they are built in-process by ``results``."""

    def __init__(self, ctx: Context, recipes: list[Recipe], jobs: int = 1):
        self.ctx, self.recipes = ctx, recipes
        self.jobs = max(1, jobs)
        self.executor: ProcessPoolExecutor | None = None
        studies: dict[str, bytes] = {}  # each study's digest, computed once
        self.keys = [reuse.key(ctx, r, studies) for r in recipes]
        self.reused = [reuse.lookup(ctx, r, k) for r, k in zip(recipes, self.keys)]
        self.futures: dict[int, Future] = {}

    def __enter__(self) -> RecipeBuilds:
        todo = [i for i, artefact in enumerate(self.reused) if artefact is None]
        jobs = min(self.jobs, len(todo))
        if jobs > 1:
            self.executor = ProcessPoolExecutor(
                jobs, mp_context=get_context("spawn"), initializer=_init, initargs=(self.ctx,)
            )
            self.futures = {i: self.executor.submit(_build_in_worker, self.recipes[i]) for i in todo}
        return self

    def results(self, verbose: bool = False) -> list[Artefact]:
        """Every recipe's artefact, in recipe order (``verbose``: one line each on stderr)."""
        out = []
        for i, recipe in enumerate(self.recipes):
            artefact = self.reused[i]
            if artefact is None:
                artefact = self._built(i)
                reuse.store(self.ctx, recipe, self.keys[i], artefact)
            if verbose:
                built = f"{len(artefact.files)} file(s)"
                status = built if artefact.files else "not built: " + "; ".join(artefact.notes)
                print(f"  {recipe.name}: {status}", file=sys.stderr)
            out.append(artefact)
        return out

    def _built(self, i: int) -> Artefact:
        if i not in self.futures:
            return build_safely(self.ctx, self.recipes[i])
        try:
            return self.futures[i].result()
        except Exception as error:  # the worker itself died (killed, out of memory)
            return Artefact(self.recipes[i], notes=[f"failed: worker: {type(error).__name__}: {error}"], failed=True)

    def __exit__(self, *exc) -> None:
        if self.executor is not None:
            self.executor.shutdown(wait=True, cancel_futures=exc[0] is not None)
