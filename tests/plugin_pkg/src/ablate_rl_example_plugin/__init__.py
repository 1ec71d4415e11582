"""An example plugin of ablate_rl: a technique, an algorithm and a study, in a package of its own."""
