"""Hydra's hook for ablate_rl's study plugins (``ablate_rl.plugins``): when ablate_rl's shipped
configs are the primary config folder, the study plugins' config folders follow them on the search
path (Hydra scans the ``hydra_plugins`` package for ``SearchPathPlugin`` classes, its idiom for a
library's configs). Any other Hydra application's search path is left as it is."""

from __future__ import annotations

import sys
from pathlib import Path

from hydra.core.config_search_path import ConfigSearchPath
from hydra.plugins.search_path_plugin import SearchPathPlugin


class AblateRLStudies(SearchPathPlugin):
    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        study = sys.modules.get("ablate_rl.study")  # imported by whatever composes ablate_rl's configs
        main = [e.path for e in search_path.get_path() if e.provider == "main"]
        if study is None or not main or Path(main[0].removeprefix("file://")).resolve() != study.CONF_DIR:
            return
        try:
            from ablate_rl.plugins import conf_dirs
        except ImportError:  # an ablate_rl without plugins (an older tree before this one on sys.path)
            return
        for folder in conf_dirs():
            search_path.append(provider="ablate_rl plugin", path=f"file://{folder}")
