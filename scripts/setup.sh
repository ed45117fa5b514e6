#!/usr/bin/env bash
# Creates .venv (Python 3.12) with the pinned dependency set. Idempotent: re-runs only when
# setup.cfg or this script changed. Resolves the three known conflicts (see README, "Set-up"):
#   robosuite 1.5.2 is installed --no-deps (its mink==0.0.5 pin wants numpy<2; lerobot needs numpy>=2),
#   mujoco is pinned to 3.8.1 (robosuite 1.5.2 breaks on mujoco>=3.12),
#   rl-zoo3 2.9.2 and huggingface_sb3 3.0 are installed --no-deps (their huggingface-hub pins, >=2 through
#   sb3-team-hf-integration and ~=0.8, exclude lerobot 0.6.1's <2; rl-zoo3 uses the Hub only to push/load
#   from the Hub). Their real needs (optuna, pytablewriter, shimmy, wasabi) are in setup.cfg.
set -euo pipefail
cd "$(dirname "$0")/.."

find_python312() {
  for cand in python3.12 "${PYENV_ROOT:-$HOME/.pyenv}"/versions/3.12*/bin/python3.12 /usr/bin/python3.12 /usr/local/bin/python3.12; do
    if command -v "$cand" >/dev/null 2>&1 && "$cand" -c 'import sys; assert sys.version_info[:2] == (3, 12)' 2>/dev/null; then
      command -v "$cand"; return 0
    fi
  done
  echo "setup: Python 3.12 not found (LeRobot 0.6 needs it). Install it, e.g. 'pyenv install 3.12'." >&2
  return 1
}

# Software rendering for MuJoCo (EGL, surfaceless); installs the Debian packages when missing.
need=()
for p in libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6; do
  dpkg -s "$p" >/dev/null 2>&1 || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    echo "setup: installing ${need[*]}"
    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}") >/dev/null
  else
    echo "setup: missing ${need[*]}; install them with apt-get (as root)" >&2
  fi
fi

stamp=.venv/.pacact-setup-stamp
want=$(cat setup.cfg scripts/setup.sh | sha256sum | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi
# A fresh .venv takes 7.1 GB (PyPI's CUDA build of torch); pip also holds the downloads while it runs.
need_gib=10
if [ ! -d .venv/lib/python3.12/site-packages/torch ]; then
  free_gib=$(df -Pk . | awk 'NR==2 {print int($4 / 1048576)}')
  if [ "$free_gib" -lt "$need_gib" ]; then
    echo "setup: $free_gib GiB free on $(df -P . | awk 'NR==2 {print $6}'); installing .venv needs about $need_gib GiB" \
      "(7.1 GB installed, most of it torch, plus pip's downloads). Free some space and rerun." >&2
    exit 1
  fi
fi
[ -x .venv/bin/python ] || "$(find_python312)" -m venv .venv
# No wheel cache: the CUDA build of torch and its libraries would be stored twice (a CI run once stopped
# on "No space left on device" during this install).
export PIP_NO_CACHE_DIR=1
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e ".[test,dev]"
.venv/bin/python -m pip install -q --no-deps robosuite==1.5.2 rl_zoo3==2.9.2 huggingface_sb3==3.0
echo "$want" > "$stamp"
echo "setup: .venv ready ($(.venv/bin/python --version))"
