# Sourced by the reproduce scripts, with WORK set: MPAO, a built mpao binary (default: this
# checkout's, built first), and PY, a Python that has train/requirements.txt (default: a venv
# made in WORK); stage prints what starts, with the time.
if [ -z "${MPAO:-}" ]; then MPAO=$PWD/target/release/mpao; cargo build --release --bin mpao; fi
mkdir -p "$WORK"
if [ -z "${PY:-}" ]; then
  [ -d "$WORK/venv" ] || { python3 -m venv "$WORK/venv" && "$WORK/venv/bin/pip" install -r train/requirements.txt; }
  PY=$WORK/venv/bin/python
fi
stage() { echo "[$(date -u +%H:%M:%S)] $*"; }
