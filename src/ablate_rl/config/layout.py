"""Where the shipped configs, studies and analysis files are: the one place that says so.

In a checkout (and an editable install of it) they are the repository's top-level ``conf/`` (the
Hydra groups), ``sweeps/`` (one file per study) and ``analysis/`` (the figure recipes and the
paper's claims). A wheel ships the same three folders inside the package, as
``ablate_rl/shipped/<folder>/`` (setup.py's ``package_dir``; tests/test_package.py checks the
wheel). This module imports nothing.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parents[1]  # ablate_rl/ (this module is ablate_rl/config/layout.py)
#: the folder that holds conf/, sweeps/ and analysis/: the wheel's copy, else the checkout's top level
ROOT = _PACKAGE / "shipped" if (_PACKAGE / "shipped").is_dir() else _PACKAGE.parents[1]
CONF_DIR = ROOT / "conf"  # Hydra's primary config folder
SWEEPS_DIR = ROOT / "sweeps"  # the study files: the options of Hydra's group SWEEP
SWEEP = "sweep"  # sweep=td3_init (hydra_plugins/ablate_rl_studies serves SWEEPS_DIR as this group)
ANALYSIS_DIR = ROOT / "analysis"
SHIPPED = (CONF_DIR, SWEEPS_DIR, ANALYSIS_DIR)  # the folders a wheel ships (setup.py)
RECIPES = ANALYSIS_DIR / "recipes.yaml"
CLAIMS = ANALYSIS_DIR / "claims.yaml"


def group_dir(conf_dir: Path, group: str) -> Path:
    """The folder of a config group's option files in a config folder: ``<conf_dir>/<group>``, but the
    shipped study files (group ``sweep``) are ``sweeps/`` (``hydra_plugins/ablate_rl_studies`` serves
    them to Hydra as that group)."""
    return SWEEPS_DIR if group == SWEEP and conf_dir == CONF_DIR else conf_dir / group
