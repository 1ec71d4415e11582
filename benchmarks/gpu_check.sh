#!/usr/bin/env bash
# The CUDA path (device=cuda) on a GPU machine, in under 5 minutes:
#   1. tests/test_device.py with its CUDA tests, none of them skipped;
#   2. a short run of every algorithm with device=cuda (debug=smoke's settings, 2048 steps), each
#      of which must complete and record a CUDA device in its status.json;
#   3. benchmarks/device_speed.py: TD3's and CGP's update speed on the GPU against the CPU, side by
#      side in one process, with the GPU's name and the CPU's model.
# It needs a CUDA build of torch in the Python it runs (PYTHON, default python): requirements.lock
# pins the CPU build; `pip install torch==<the lock's version>` from PyPI brings the CUDA one.
#
#   bash benchmarks/gpu_check.sh [OUT]    # OUT (default: a temporary folder) keeps the log and the runs
#
# Exit status: 0 every step passed; 1 a step failed (the log says which); 77 skipped: torch sees no
# CUDA device here (one line on stderr).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python}
OUT=${1:-$(mktemp -d -t gpu_check.XXXXXX)}
mkdir -p "$OUT"

if ! $PY -c "import sys, torch; sys.exit(0 if torch.cuda.is_available() else 1)" 2>/dev/null; then
  echo "gpu_check: skipped: $($PY -c 'import torch; print(f"torch {torch.__version__} (CUDA {torch.version.cuda})")' 2>&1 | tail -1) sees no CUDA device here" >&2
  exit 77
fi

export MUJOCO_GL=disable PYTHONUNBUFFERED=1
exec > >(tee "$OUT/gpu_check.log") 2>&1
step() { echo; echo "== $* ($(date -u +%H:%M:%S))"; }

step "1/3 tests/test_device.py"
$PY -m pytest -q -rs tests/test_device.py -p no:cacheprovider | tee "$OUT/pytest.txt"
if grep -q "SKIPPED" "$OUT/pytest.txt"; then
  echo "gpu_check: a test of test_device.py was skipped on a machine with a GPU" >&2
  exit 1
fi

step "2/3 a short run of every algorithm with device=cuda"
ABLATE_RL_WORKERS=5 $PY -m ablate_rl -m algo=ppo,trpo,td3,sac,cgp device=cuda debug=smoke steps=2048 \
  eval.every=1024 run_root="$OUT/runs" study=gpu_check hydra/launcher=local
$PY - "$OUT/runs/gpu_check" <<'EOF'
import json, sys
from pathlib import Path

runs = sorted(Path(sys.argv[1]).glob("*/status.json"))
bad = []
for path in runs:
    s = json.loads(path.read_text())
    print(f"{path.parent.name}: {s['state']} on {s.get('device')} ({s.get('gpu')}), {s['wall_time']:.1f} s")
    if s["state"] != "completed" or not str(s.get("device")).startswith("cuda"):
        bad.append(path.parent.name)
if len(runs) != 5 or bad:
    sys.exit(f"gpu_check: {len(runs)} of 5 runs found; not completed on a GPU: {', '.join(bad) or 'none'}")
EOF

step "3/3 TD3's and CGP's update speed, GPU against CPU"
$PY benchmarks/device_speed.py --algos td3 cgp --rounds 3 --updates 3

step "gpu_check: passed; log in $OUT/gpu_check.log"
