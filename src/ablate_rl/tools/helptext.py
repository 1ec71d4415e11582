"""``ablate-rl --help`` (``python -m ablate_rl --help``): the config groups with their options, the
studies found, the tools, then Hydra's own flags.

Everything is read from the config folders Hydra searches (``catalog.conf_dirs``: the shipped ones,
the study plugins', the working directory's ``user_conf/``) and from the source of the registries'
modules, so ``--help`` imports neither torch nor dm_control. The algorithms and techniques register
themselves in code (``algos/registry.py``, ``techniques/registry.py``) by a literal call in their
module, ``register(Algorithm(Spec, overrides={...}))`` with the declared class's ``name = "..."``, or
``register(Technique("name", ..., group="init"))`` (group ``adaptive`` without ``group=``); their names
are read from those calls, and a plugin's from its entry point's name (which ``plugins.load``
requires to be the name it registers).
"""

from __future__ import annotations

import ast
import importlib.util
from dataclasses import dataclass, field
from pathlib import Path

import yaml

#: the packages whose modules register the options of a group registered in code
REGISTERING = {
    "algo": "ablate_rl.algos",
    **dict.fromkeys(("adaptive", "init", "normalization"), "ablate_rl.techniques"),
}
#: how the options and studies of the working directory's ``user_conf/`` are marked
YOURS = "yours"
#: config folders outside this package's own tree listed with their groups (Hydra's other groups: --hydra-help)
HYDRA_GROUPS = ("hydra/launcher",)


@dataclass(frozen=True)
class Declared:
    """An option registered in code, as its module's source declares it."""

    name: str
    selects: dict[str, object] = field(default_factory=dict)  # Algorithm(overrides=...): group -> option(s)
    where: str = ""  # "" for this package's own, else the plugin that adds it
    group: str = "algo"  # the group it is an option of


def _class_names(tree: ast.Module) -> dict[str, str]:
    """Class name -> its literal ``name = "..."`` class attribute."""
    out = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            for stmt in node.body:
                if (
                    isinstance(stmt, ast.Assign)
                    and [getattr(t, "id", None) for t in stmt.targets] == ["name"]
                    and isinstance(stmt.value, ast.Constant)
                    and isinstance(stmt.value.value, str)
                ):
                    out[node.name] = stmt.value.value
    return out


def _declared_in(source: str) -> list[Declared]:
    """The options a module registers at its top level: ``register(Technique("x", ...))`` or
    ``register(Algorithm(Agent, overrides={...}))``."""
    tree = ast.parse(source)
    classes, found = _class_names(tree), []
    for node in tree.body:
        call = node.value if isinstance(node, ast.Expr) else None
        if not (isinstance(call, ast.Call) and getattr(call.func, "id", None) == "register" and call.args):
            continue
        inner = call.args[0]
        if not isinstance(inner, ast.Call) or not inner.args:
            continue
        kind, first = getattr(inner.func, "id", None), inner.args[0]
        if kind == "Technique" and isinstance(first, ast.Constant) and isinstance(first.value, str):
            group = next((k.value for k in inner.keywords if k.arg == "group"), None)
            found.append(Declared(first.value, group=ast.literal_eval(group) if group is not None else "adaptive"))
        elif kind == "Algorithm" and isinstance(first, ast.Name) and first.id in classes:
            overrides = next((k.value for k in inner.keywords if k.arg == "overrides"), None)
            selects = ast.literal_eval(overrides) if overrides is not None else {}
            found.append(Declared(classes[first.id], dict(selects)))
    return found


def plugin_mark(ep) -> str:
    """How an option or study of a plugin (an entry point) is marked: ``plugin <its package>``."""
    dist = getattr(ep, "dist", None)
    return f"plugin {dist.name if dist is not None else ep.name}"


def declared(group: str) -> list[Declared]:
    """The options of a group registered in code: those of this package's modules (read, not
    imported), then those of the installed plugins (their entry points' names)."""
    from ablate_rl.config import plugins

    spec = importlib.util.find_spec(REGISTERING[group])
    assert spec is not None and spec.submodule_search_locations is not None
    folder = Path(next(iter(spec.submodule_search_locations)))
    options = [d for path in sorted(folder.glob("*.py")) for d in _declared_in(path.read_text()) if d.group == group]
    group_of_plugins = {"algo": plugins.ALGOS, "adaptive": plugins.TECHNIQUES}.get(group)
    found = plugins.found(group_of_plugins) if group_of_plugins else []
    return options + [Declared(ep.name, where=plugin_mark(ep), group=group) for ep in found]


def defaults_list(conf_dir: Path) -> dict[str, object]:
    """``config.yaml``'s defaults list as ``{group: option}`` (``_self_`` left out)."""
    data = yaml.safe_load((conf_dir / "config.yaml").read_text())
    return {k: v for entry in data.get("defaults", []) if isinstance(entry, dict) for k, v in entry.items()}


def derived_groups(defaults: dict[str, object]) -> set[str]:
    """Groups the defaults list selects from other choices (``optional smoke: ${debug}_${algo}``):
    not chosen on the command line."""
    return {k.split()[-1] for k, v in defaults.items() if isinstance(v, str) and "${" in v}


@dataclass
class Option:
    name: str
    where: str  # "" for the shipped configs, else who adds it ("yours", "plugin my_pkg")


def file_groups(dirs: list[tuple[Path, str]]) -> dict[str, list[Option]]:
    """Each config group of these folders and its options; the first folder with a name wins, as in
    Hydra's search path."""
    groups: dict[str, dict[str, Option]] = {}
    for folder, where in dirs:
        if not folder.is_dir():
            continue
        for sub in sorted(p for p in folder.iterdir() if p.is_dir()):
            names = [sub.name] if sub.name != "hydra" else [g for g in HYDRA_GROUPS if (folder / g).is_dir()]
            for name in names:
                for path in sorted((folder / name).glob("*.yaml")):
                    groups.setdefault(name, {}).setdefault(path.stem, Option(path.stem, where))
    return {g: list(options.values()) for g, options in sorted(groups.items())}


def sources() -> list[tuple[Path, str]]:
    """The config folders, each with how its options are marked."""
    from ablate_rl.config import plugins
    from ablate_rl.config.catalog import CONF_DIR, USER_CONF, conf_dirs

    plugin = {d: plugin_mark(ep) for ep, d in zip(plugins.found(plugins.STUDIES), plugins.conf_dirs())}
    marks = {CONF_DIR: "", USER_CONF: YOURS, **plugin}
    return [(d, marks.get(d, str(d))) for d in conf_dirs()]


def _mark(option: Option, default: object) -> str:
    return option.name + ("*" if option.name == default else "") + (f" ({option.where})" if option.where else "")


def groups_text() -> str:
    from ablate_rl.config.catalog import CONF_DIR

    defaults = defaults_list(CONF_DIR)
    groups = file_groups(sources())
    for name in REGISTERING:  # the registered options, and any file of a config folder beside them
        registered = [Option(d.name, d.where) for d in declared(name)]
        known = {o.name for o in registered}
        groups[name] = registered + [o for o in groups.get(name, []) if o.name not in known]
    lines = ["== Config groups: GROUP=OPTION (* the default; +GROUP=OPTION for a group not in the defaults) =="]
    hidden = derived_groups(defaults) | {"sweep"}  # the studies: below
    width = max(len(g) for g in groups)
    for name in sorted(set(groups) - hidden):
        default = defaults.get(name)
        names = sorted(groups[name], key=lambda o: o.name)
        lines.append(f"{name:<{width}}  {', '.join(_mark(o, default) for o in names)}")
        if name == "adaptive":
            lines.append(f"{'':<{width}}  a list: adaptive=[lrs,an]; adaptive=[] selects none")
        if name == "algo":
            for d in declared("algo"):
                for group, option in d.selects.items():
                    how = f"{group}=[] for none" if isinstance(option, list) else f"{group}=... for another"
                    chosen = f"[{','.join(option)}]" if isinstance(option, list) else option
                    lines.append(f"{'':<{width}}  algo={d.name} selects {group}={chosen} ({how})")
    return "\n".join(lines)


def studies_text() -> str:
    from ablate_rl.config import catalog
    from ablate_rl.config.layout import group_dir

    found, bad = catalog.survey([d for d, _ in sources()])
    lines = [
        "== Studies: -m sweep=NAME (narrowed by more overrides: -m sweep=NAME seed=0,1; ablate-rl-study --list) =="
    ]
    width = max((len(s.name) for s in found), default=0)
    for folder, mark in sources():
        mine = [s for s in found if s.path.parent == group_dir(folder, catalog.SWEEP)]
        if mine:
            lines.append(f"{mark or 'shipped'} ({group_dir(folder, catalog.SWEEP)}):")
            lines += [f"  {s.name:<{width}}  {s.title or s.description or ''}".rstrip() for s in mine]
    if not found:
        lines.append("(none found)")
    lines += [f"unreadable: {line}" for line in bad]
    lines += [f"error: {line}" for line in catalog.shadows([d for d, _ in sources()])]
    return "\n".join(lines)


def tools_text() -> str:
    from importlib.metadata import entry_points

    scripts = sorted(ep.name for ep in entry_points(group="console_scripts") if ep.name.startswith("ablate-rl-"))
    return "== Tools (each takes --help) ==\n" + ", ".join(scripts) if scripts else ""


USAGE = """\
usage: ablate-rl [OVERRIDE ...] [-m] [--dry-run] [--retrain-damaged]   (the same: python -m ablate_rl ...)

  ablate-rl algo=td3 env=walker_run seed=1          one run, into runs/adhoc/<its overrides>/
  ablate-rl -m sweep=td3_init                        a study; budget=reduced or debug=smoke shrink it
  ablate-rl -m sweep=td3_init --dry-run              its plan and cost, nothing started
  ablate-rl --cfg job algo=ppo                       the composed config (Hydra's --cfg)"""


def text() -> str:
    from ablate_rl.config.checks import ConfigError
    from ablate_rl.config.hydra_compat import hydra_flags_help

    parts = [USAGE]
    for section in (groups_text, studies_text, tools_text):
        try:
            parts.append(section())
        except ConfigError as e:  # a plugin that does not load: said, and the rest still listed
            parts.append(f"error: {e}")
    parts.append("== Hydra's flags ==\n" + hydra_flags_help())
    return "\n\n".join(p for p in parts if p) + "\n"
