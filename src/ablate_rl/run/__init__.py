"""What a run needs besides the loop: its typed config, its folder, stop requests, checkpoints,
progress, its record and status, its provenance and metric sinks."""
