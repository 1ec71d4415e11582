"""Techniques, algorithms and studies of other installed packages, found through entry points.

A package declares them in its ``pyproject.toml`` (docs/extending.md)::

    [project.entry-points."ablate_rl.techniques"]
    reward_center = "my_pkg.reward_center"   # a module that registers technique ``reward_center``
    [project.entry-points."ablate_rl.algos"]
    td3_no_delay = "my_pkg.td3_no_delay"     # a module that registers algorithm ``td3_no_delay``
    [project.entry-points."ablate_rl.studies"]
    my_studies = "my_pkg.conf"               # a package whose folder is a config folder

A technique or algorithm entry point names a module that calls ``register`` on import, as the
package's own modules do, under the entry point's name. The registries' ``load()`` loads their
group here (once per process, in the order of the entry points' names), so every process that asks
a registry has the plugins: a run, a study's planner, ``evaluate``, a local or SLURM worker
(which unpickles ``ablate_rl.launch.app``, whose import loads the registries). A study entry point names
a package whose folder is laid out as a config folder (``sweep/``, ``budget_study/``, ``env/``...):
Hydra searches it after the shipped configs and before the user's ``user_conf/``
(``hydra_plugins/ablate_rl_studies``), and the planner's option check knows its files
(``catalog.conf_dirs``). A plugin that does not load raises ``PluginError``: one line naming the
entry point, its package and the cause. This module imports nothing heavy (no torch).
"""

from __future__ import annotations

from importlib.metadata import EntryPoint, entry_points
from pathlib import Path
from types import ModuleType

from ablate_rl.config.checks import ConfigError

TECHNIQUES = "ablate_rl.techniques"
ALGOS = "ablate_rl.algos"
STUDIES = "ablate_rl.studies"
PLUGIN_GROUPS = (TECHNIQUES, ALGOS, STUDIES)


class PluginError(ConfigError):
    """A plugin that does not load; the message is the one line the user sees."""


_loaded: dict[str, list[str]] = {}  # group -> the entry points' names, once loaded
_loading: set[str] = set()  # groups being loaded (a plugin's module may ask its registry again)
_folders: list[Path] | None = None


def found(group: str) -> list[EntryPoint]:
    """The installed entry points of ``group``, sorted by name (one order on every machine)."""
    return sorted(entry_points(group=group), key=lambda ep: (ep.name, ep.value))


def describe(ep: EntryPoint) -> str:
    dist = getattr(ep, "dist", None)
    package = f" of package {dist.name} {dist.version}" if dist is not None else ""
    return f"plugin {ep.group}:{ep.name} = {ep.value!r}{package}"


def _first_line(e: BaseException) -> str:
    text = str(e).strip().splitlines()
    return f"{type(e).__name__}: {text[0]}" if text else type(e).__name__


def _import(ep: EntryPoint) -> object:
    try:
        return ep.load()
    except Exception as e:  # an ImportError, an error in its module, a name registered twice
        raise PluginError(f"{describe(ep)} does not load: {_first_line(e)}") from None


def load(group: str, registered: dict) -> list[str]:
    """Import every entry point of a code group (``TECHNIQUES`` or ``ALGOS``) once; each must have
    registered its own name in ``registered`` (that group's registry). Returns their names."""
    if group in _loaded or group in _loading:
        return _loaded.get(group, [])
    _loading.add(group)
    try:
        names = []
        for ep in found(group):
            _import(ep)
            if ep.name not in registered:
                raise PluginError(
                    f"{describe(ep)} loads, but registers no {group.split('.')[1][:-1]} named {ep.name!r} "
                    f"(the entry point's name must be the one its module registers)"
                )
            names.append(ep.name)
    finally:
        _loading.discard(group)
    _loaded[group] = names
    return names


def _folder(ep: EntryPoint) -> Path:
    module = _import(ep)
    where = getattr(module, "__path__", None) if isinstance(module, ModuleType) else None
    folder = Path(next(iter(where))) if where else None
    if folder is None or not folder.is_dir():
        raise PluginError(f"{describe(ep)} is not a package with a folder of configs (sweep/, ...)")
    return folder


def conf_dirs() -> list[Path]:
    """The study plugins' config folders, in the order of their entry points' names."""
    global _folders
    if _folders is None:
        _folders = [_folder(ep) for ep in found(STUDIES)]
    return _folders
