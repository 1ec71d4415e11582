"""Config folder of the plugin, laid out as ablate_rl's ``conf/``: its entry point names this package."""
