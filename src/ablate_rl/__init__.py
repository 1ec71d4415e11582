"""ablate_rl: honest ablation studies of deep-RL implementation details.

Importing the package is cheap and never imports torch (the analysis relies on that).
"""

import os as _os

# State-only runs never render: keep MuJoCo from probing for a display.
_os.environ.setdefault("MUJOCO_GL", "disable")

__version__ = "0.1.0"
