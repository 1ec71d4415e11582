"""The command-line tools on top of the launch: cost, evaluate, archive, tune, the initialisation
distributions and the launcher's help text."""
