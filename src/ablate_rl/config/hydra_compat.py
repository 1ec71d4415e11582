"""The parts of Hydra 1.3 that have no public API, in one place.

``plan`` must name each job's folder and expand a sweep exactly as Hydra's launch will, so it
calls the very functions Hydra calls: the override-dirname formatting of its config loader and
the grid expansion of its BasicSweeper. ``tests/test_hydra_compat.py`` pins their signatures and
outputs, so a Hydra release that changes them fails there, not in a renamed run folder.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from hydra._internal.config_loader_impl import get_overrides_dirname as _get_overrides_dirname
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper as _BasicSweeper
from hydra.core.override_parser.types import Override


def overrides_dirname(task_overrides: list[Override], exclude_keys: list[str]) -> str:
    """``hydra.job.override_dirname`` of these task overrides (Hydra's defaults: ``,`` and ``=``)."""
    return _get_overrides_dirname(task_overrides, exclude_keys, ",", "=")


def expand_sweep(overrides: list[Override]) -> list[list[str]]:
    """Every job of the grid, as BasicSweeper launches them (one batch, in its order)."""
    return _BasicSweeper.split_arguments(overrides, None)[0]


@contextmanager
def launching_only(keep: Callable[[list[str]], bool], jobs: list[list[str]] | None = None) -> Iterator[None]:
    """While inside, BasicSweeper hands its launcher only the jobs (lists of task overrides) that
    ``keep`` accepts; with ``jobs`` (a random design's), those jobs in place of its own grid. Hydra
    loads sweepers only from its ``hydra_plugins`` package, so the planner filters the stock one
    instead of shipping its own."""
    from hydra.core.plugins import Plugins

    # the class Hydra instantiates: its plugin scan imports the module anew, so not _BasicSweeper
    name = f"{_BasicSweeper.__module__}.{_BasicSweeper.__name__}"
    sweeper: Any = Plugins.instance().class_name_to_class.get(name, _BasicSweeper)
    original = sweeper.setup

    def setup(self, *args, **kwargs) -> None:
        original(self, *args, **kwargs)
        launch = self.launcher.launch
        if jobs is not None:  # sweep() batches its grid with split_arguments: the design's jobs instead
            self.split_arguments = lambda overrides, max_batch_size: list(
                _BasicSweeper.split_overrides_to_chunks([list(j) for j in jobs], max_batch_size)
            )

        def launch_kept(job_overrides, initial_job_idx):
            kept = [o for o in job_overrides if keep(list(o))]
            return launch(kept, initial_job_idx=initial_job_idx) if kept else []

        self.launcher.launch = launch_kept

    sweeper.setup = setup
    try:
        yield
    finally:
        sweeper.setup = original


def hydra_flags_help() -> str:
    """Hydra's own list of its command-line flags (the "== Flags ==" part of ``--hydra-help``),
    without composing any config."""
    from hydra._internal.hydra import Hydra
    from hydra._internal.utils import get_args_parser

    return Hydra.format_args_help(get_args_parser())
