"""The two parts of Hydra 1.3 that have no public API, in one place.

``plan`` must name each job's folder and expand a sweep exactly as Hydra's launch will, so it
calls the very functions Hydra calls: the override-dirname formatting of its config loader and
the grid expansion of its BasicSweeper. ``tests/test_hydra_compat.py`` pins their signatures and
outputs, so a Hydra release that changes them fails there, not in a renamed run folder.
"""

from __future__ import annotations

from hydra._internal.config_loader_impl import get_overrides_dirname as _get_overrides_dirname
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper as _BasicSweeper
from hydra.core.override_parser.types import Override


def overrides_dirname(task_overrides: list[Override], exclude_keys: list[str]) -> str:
    """``hydra.job.override_dirname`` of these task overrides (Hydra's defaults: ``,`` and ``=``)."""
    return _get_overrides_dirname(task_overrides, exclude_keys, ",", "=")


def expand_sweep(overrides: list[Override]) -> list[list[str]]:
    """Every job of the grid, as BasicSweeper launches them (one batch, in its order)."""
    return _BasicSweeper.split_arguments(overrides, None)[0]
