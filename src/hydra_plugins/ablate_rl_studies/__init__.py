"""Hydra's hooks for ablate_rl's config folders (Hydra scans the ``hydra_plugins`` package for
``SearchPathPlugin`` and ``ConfigSource`` classes, its idiom for a library's configs).

When ablate_rl's shipped configs (``ablate_rl.config.layout.CONF_DIR``) are the primary config folder,
the search path gets, after them, the shipped study files (``sweeps/``, as group ``sweep``), then
the other folders of ``ablate_rl.config.catalog.conf_dirs`` that exist, in its order: the study plugins'
(``ablate_rl.config.plugins``), the user's (``user_conf/``). Any other Hydra application's search path is
left as it is.

Why a ``ConfigSource``: the study files live in a folder of their own, ``sweeps/``, while users
select them as Hydra's group ``sweep`` (``sweep=td3_init``; ``optional budget_study:
${budget}_${sweep}``). A ``file://`` entry can only name a folder holding ``sweep/``; a ConfigStore
entry per study would parse every study file whenever anything composes (one malformed file would
stop every command) and lose the file's path. This source is Hydra 1.3's ``file://`` source
serving one folder as that one group, read lazily, with the file's own ``# @package`` header.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from hydra._internal.core_plugins.file_config_source import FileConfigSource
from hydra.core.config_search_path import ConfigSearchPath
from hydra.core.object_type import ObjectType
from hydra.plugins.config_source import ConfigLoadError, ConfigResult
from hydra.plugins.search_path_plugin import SearchPathPlugin

GROUP = "sweep"  # ablate_rl.config.layout.SWEEP (this module imports no ablate_rl: Hydra scans it in every app)


class StudyFiles(FileConfigSource):
    """``ablate-rl-sweeps://<folder>``: the ``.yaml`` files of ``<folder>`` as the options of group
    ``sweep`` (``sweep/td3_init`` is ``<folder>/td3_init.yaml``); nothing else."""

    @staticmethod
    def scheme() -> str:
        return "ablate-rl-sweeps"

    @staticmethod
    def _inside(config_path: str) -> str | None:
        """The path in the folder of an option of group ``sweep``; None for anything else."""
        group, slash, name = config_path.partition("/")
        return name if group == GROUP and slash and "/" not in name else None

    def load_config(self, config_path: str) -> ConfigResult:
        inside = self._inside(config_path)
        if inside is None:
            raise ConfigLoadError(f"Config not found : {config_path} (the study files are group {GROUP})")
        return super().load_config(inside)

    def available(self) -> bool:
        return os.path.isdir(self.path)

    def is_group(self, config_path: str) -> bool:
        return config_path in ("", GROUP) and self.available()

    def is_config(self, config_path: str) -> bool:
        inside = self._inside(config_path)
        return inside is not None and super().is_config(inside)

    def list(self, config_path: str, results_filter: ObjectType | None) -> list[str]:
        if not self.available():
            return []
        if config_path == "":
            return [GROUP] if results_filter in (None, ObjectType.GROUP) else []
        if config_path != GROUP or results_filter == ObjectType.GROUP:
            return []
        return sorted(f.removesuffix(".yaml") for f in os.listdir(self.path) if f.endswith(".yaml"))


class AblateRLStudies(SearchPathPlugin):
    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        layout = sys.modules.get("ablate_rl.config.layout")  # imported by whatever composes ablate_rl's configs
        main = [e.path for e in search_path.get_path() if e.provider == "main"]
        if layout is None or not main or Path(main[0].removeprefix("file://")).resolve() != layout.CONF_DIR:
            return
        from ablate_rl.config import catalog

        for folder in catalog.conf_dirs():
            if folder == layout.CONF_DIR:  # on the path already (provider main): its study files next
                search_path.append(provider="ablate_rl studies", path=f"{StudyFiles.scheme()}://{layout.SWEEPS_DIR}")
            elif folder.is_dir():  # a plugin's; the user's, where the working directory has one
                who = "user" if folder == catalog.USER_CONF else "plugin"
                search_path.append(provider=f"ablate_rl {who}", path=f"file://{folder}")
