"""The algorithms of the study, declared torch-free in ``algos.configs`` (``algos.registry``):
``registry.load()`` maps ``algo.name`` to its ``Algorithm``, ``registry.agent_class(name)`` gives
the agent class (importing its module). ``Agent`` and ``Techniques`` load on first use, so
importing the registry, or composing a config, stays torch-free."""

__all__ = ["Agent", "Techniques"]


def __getattr__(name: str):
    if name in __all__:
        from ablate_rl.algos import base

        return getattr(base, name)
    raise AttributeError(name)
