#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for testing docs/cluster/*.sbatch under a real
# scheduler (docs/cluster.md, "Tested under Slurm").
#
#   docs/cluster/local-slurm.sh start   # install (Debian, as root), configure, start; prints SLURM_CONF=...
#   docs/cluster/local-slurm.sh test    # start, run `cargo test --release --test it slurm`, stop
#   docs/cluster/local-slurm.sh stop    # cancel every job, stop the daemons
#
# Everything it writes (config, state, logs, pid files) lives in $MPAO_SLURM_DIR (default
# /tmp/mpao-slurm); nothing under /etc is changed. Needs root and apt-get for the install
# (Debian's slurm-wlm and munge) and to run munged as the munge user; without them `start`
# says why and exits 1 (and `test` exits 0 after saying the test was skipped).
set -euo pipefail
DIR=${MPAO_SLURM_DIR:-/tmp/mpao-slurm}
CONF=$DIR/slurm.conf
HOST=$(hostname -s)

say() { echo "local-slurm: $*" >&2; }

install() {
  if command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null; then
    return 0
  fi
  if [[ $(id -u) != 0 ]] || ! command -v apt-get >/dev/null; then
    say "slurm-wlm and munge are not installed and cannot be (needs root and apt-get)"
    return 1
  fi
  say "installing slurm-wlm and munge (apt-get)"
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge >"$DIR/apt.log" 2>&1 || {
    say "apt-get install slurm-wlm munge failed (see $DIR/apt.log)"
    return 1
  }
}

write_conf() {
  local cpus mem
  cpus=$(nproc)
  # Memory Slurm may hand out: what the machine has, less 1 GiB for everything else.
  mem=$(($(awk '/MemTotal/ {print int($2 / 1024)}' /proc/meminfo) - 1024))
  mkdir -p "$DIR/state" "$DIR/spool" "$DIR/log"
  # No cgroups, no accounting database: what a container or a CI machine allows. Cores and
  # memory are consumable, so array tasks run side by side as far as the node has room.
  cat >"$CONF" <<EOF
ClusterName=mpao-local
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
SlurmctldPort=${MPAO_SLURM_PORT:-6817}
SlurmdPort=$((${MPAO_SLURM_PORT:-6817} + 1))
AuthType=auth/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
ReturnToService=2
MinJobAge=600
SlurmdTimeout=60
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
}

start() {
  mkdir -p "$DIR"
  install || return 1
  if [[ $(id -u) != 0 ]]; then
    say "starting munged and slurmd needs root"
    return 1
  fi
  stop_daemons
  write_conf
  export SLURM_CONF=$CONF
  # munge: the key Debian's package made, else a new one; munged runs as its own user.
  mkdir -p /run/munge && chown munge:munge /run/munge && chmod 755 /run/munge
  if [[ ! -s /etc/munge/munge.key ]]; then
    mungekey --create --keyfile=/etc/munge/munge.key >/dev/null 2>&1 ||
      dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null
    chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
  fi
  if ! pgrep -x munged >/dev/null; then
    runuser -u munge -- /usr/sbin/munged || { say "munged did not start"; return 1; }
  fi
  slurmctld -f "$CONF" || { say "slurmctld did not start (see $DIR/log/slurmctld.log)"; return 1; }
  slurmd -f "$CONF" -N "$HOST" || { say "slurmd did not start (see $DIR/log/slurmd.log)"; return 1; }
  # Wait for the node to come up idle.
  for _ in $(seq 1 60); do
    if [[ $(sinfo -h -n "$HOST" -o %t 2>/dev/null) == idle* ]]; then
      say "cluster up: node $HOST ($(nproc) CPUs) in partition 'local'; config $CONF"
      echo "SLURM_CONF=$CONF"
      return 0
    fi
    sleep 1
  done
  say "the node did not become idle in 60 s: $(sinfo -h 2>&1 | head -3)"
  tail -5 "$DIR/log/slurmctld.log" "$DIR/log/slurmd.log" >&2 || true
  return 1
}

stop_daemons() {
  for d in slurmd slurmctld; do
    if [[ -s $DIR/$d.pid ]]; then
      kill "$(cat "$DIR/$d.pid")" 2>/dev/null || true
    fi
  done
  for _ in $(seq 1 20); do
    pgrep -x slurmd >/dev/null || pgrep -x slurmctld >/dev/null || break
    sleep 0.5
  done
  rm -f "$DIR/slurmd.pid" "$DIR/slurmctld.pid"
}

stop() {
  if [[ -f $CONF ]]; then
    SLURM_CONF=$CONF scancel --full --user="$(id -un)" 2>/dev/null || true
  fi
  stop_daemons
  say "cluster stopped"
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  test)
    cd "$(dirname "$0")/../.."
    if ! start >/dev/null; then
      say "skipped the Slurm test: no local cluster (see above)"
      exit 0
    fi
    trap stop EXIT
    SLURM_CONF=$CONF MPAO_REQUIRE_SLURM=1 cargo test --release --test it slurm -- --nocapture
    ;;
  *)
    echo "usage: $0 start|stop|test" >&2
    exit 2
    ;;
esac
