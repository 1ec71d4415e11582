#!/usr/bin/env bash
# Canary for the next upstream release (make test-latest; not in CI): resolve the newest versions
# pyproject.toml allows (torch stays the CPU wheel of constraints.txt), say which packages differ
# from requirements.lock, install them into a throwaway venv and run the fast suite there.
# Usage: .ci/test-latest.sh UV FIND_LINKS "--extra a --extra b ..."
set -euo pipefail
uv=$(realpath "$1"); find_links=$2; extras=$3
cd "$(dirname "$0")/.."
tmp=$(mktemp -d -t ablate_rl_latest.XXXX)
trap 'rm -rf "$tmp"' EXIT
"$uv" pip compile -q pyproject.toml $extras -c constraints.txt --find-links "$find_links" \
  --python-version 3.11 --python-platform x86_64-manylinux_2_28 --no-annotate --no-header -o "$tmp/latest.txt"
pins() { grep -E '^[A-Za-z0-9_.-]+==' "$1" | tr 'A-Z_' 'a-z-' | sort; }
changed=$(join -t= -a1 -a2 -e '(none)' -o '0,1.2,2.2' <(pins requirements.lock | sed 's/==/=/') \
  <(pins "$tmp/latest.txt" | sed 's/==/=/') | awk -F= '$2 != $3 {print "  " $1 ": " $2 " -> " $3}')
if [ -z "$changed" ]; then
  echo "test-latest: the newest allowed releases are the lock's; nothing to try"
else
  echo "test-latest: packages newer than requirements.lock:"; echo "$changed"
fi
python3 -m venv "$tmp/venv"
"$uv" pip sync -q --compile-bytecode --python "$tmp/venv/bin/python" --find-links "$find_links" "$tmp/latest.txt"
"$uv" pip install -q --python "$tmp/venv/bin/python" --no-deps -e .
"$tmp/venv/bin/python" -m ablate_rl.config.versions --lock "$tmp/latest.txt" --check
ABLATE_RL_LOCK="$tmp/latest.txt" MUJOCO_GL=disable "$tmp/venv/bin/python" -m pytest -q -x -m "not slurm" -p no:cacheprovider
echo "test-latest: passed with the newest allowed releases; to adopt them: make lock, then the steps in CONTRIBUTING.md"
