"""What a run is and how it is named: the run contract and its identity, the one-line checks, the
shipped config folders and the study catalog, the plugins, the machine's library versions."""
