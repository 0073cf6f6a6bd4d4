#!/usr/bin/env bash
# Starts a single-node Slurm cluster on localhost (Debian's slurm-wlm and munge; state, spool,
# logs and the munge socket under WORK_DIR/cluster; non-default ports), runs a small sweep through
# experiments/slurm/submit.sh (a job array of shards plus a dependent merge job), runs the same
# config locally, and stops the daemons it started by their pid files. Leaves WORK_DIR/slurm_out
# and WORK_DIR/local for the caller (slurm_cluster_test.cc) to compare.
#
#   slurm_cluster_test.sh TOOLS_DIR WORK_DIR
# Exit status: 0 ok; 77 skipped (slurmctld not installed); anything else a failure.
set -euo pipefail
tools="$(realpath "$1")"
work="$(realpath "$2")"
source_dir="$(cd "$(dirname "$0")/../.." && pwd)"

if ! command -v slurmctld >/dev/null 2>&1 && [ ! -x /usr/sbin/slurmctld ]; then
  echo "SKIP: slurmctld is not installed (scripts/install_deps.sh installs slurm-wlm and munge)"
  exit 77
fi
export PATH="/usr/sbin:/sbin:$PATH"
for command in slurmctld slurmd munged sbatch squeue sinfo; do
  command -v "$command" >/dev/null || { echo "FAIL: $command not found (install slurm-wlm and munge)"; exit 1; }
done
if [ "$(id -u)" -ne 0 ]; then
  echo "FAIL: the cluster test runs munged --force and slurmd as root; run it as root"
  exit 1
fi

cluster="$work/cluster"
rm -rf "$cluster"
mkdir -p "$cluster"/{state,spool,log,munge_key}
mkdir -p -m 0755 "$cluster/munge_run"
chmod 0700 "$cluster/munge_key"

stop_daemons() {
  local pidfile pid
  for pidfile in "$cluster/slurmd.pid" "$cluster/slurmctld.pid" "$cluster/munge_run/munged.pid"; do
    [ -s "$pidfile" ] || continue
    pid="$(cat "$pidfile")"
    kill "$pid" 2>/dev/null || continue
    for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
}
on_exit() {
  local status=$?
  if [ "$status" -ne 0 ] && [ "$status" -ne 77 ]; then
    for log in "$cluster"/log/*.log "$work"/slurm_out/slurm/logs/*.log; do
      [ -e "$log" ] && { echo "---- $log"; tail -n 25 "$log"; }
    done
  fi
  stop_daemons
}
trap on_exit EXIT

# A free TCP port pair on localhost.
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
ctld_port=""
for _ in $(seq 1 50); do
  candidate=$((20000 + RANDOM % 20000))
  if port_free "$candidate" && port_free $((candidate + 1)); then ctld_port=$candidate; break; fi
done
[ -n "$ctld_port" ] || { echo "FAIL: no free port pair"; exit 1; }
slurmd_port=$((ctld_port + 1))

dd if=/dev/urandom of="$cluster/munge_key/munge.key" bs=1024 count=1 status=none
chmod 0600 "$cluster/munge_key/munge.key"
munged --force --key-file="$cluster/munge_key/munge.key" --socket="$cluster/munge_run/munge.socket" \
  --pid-file="$cluster/munge_run/munged.pid" --log-file="$cluster/log/munged.log" \
  --seed-file="$cluster/munge_run/munged.seed"

host="$(hostname -s)"
cat > "$cluster/slurm.conf" <<CONF
ClusterName=mergebenchtest
SlurmctldHost=${host}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=${ctld_port}
SlurmdPort=${slurmd_port}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=${cluster}/munge_run/munge.socket
StateSaveLocation=${cluster}/state
SlurmdSpoolDir=${cluster}/spool
SlurmctldPidFile=${cluster}/slurmctld.pid
SlurmdPidFile=${cluster}/slurmd.pid
SlurmctldLogFile=${cluster}/log/slurmctld.log
SlurmdLogFile=${cluster}/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
JobContainerType=job_container/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=${host} NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=${host} Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$cluster/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"

# Wait for the node to be idle.
state=""
for _ in $(seq 1 120); do
  state="$(sinfo -h -o %T 2>/dev/null || true)"
  [ "$state" = "idle" ] && break
  sleep 0.5
done
[ "$state" = "idle" ] || { echo "FAIL: the node did not become idle (state '$state')"; exit 1; }
echo "cluster up: slurmctld port ${ctld_port}, node ${host} idle"

# A small sweep: human + idm_mobil + two keep_min_gap_m variants, 2 runs, one scenario: 8 runs.
cat > "$work/config.yaml" <<YAML
name: slurm_sweep
seed: 21
runs: 2
write_traces: false
scenarios: [${source_dir}/configs/scenarios/scenario1.yaml]
planners:
  - {name: human, type: human}
  - {name: idm_mobil, type: idm_mobil, control_period_s: 0.2}
sweep:
  mode: one_at_a_time
  parameters:
    - {planner: idm_mobil, param: keep_min_gap_m, values: [0.1, 0.5]}
YAML

rm -rf "$work/slurm_out" "$work/local"
timeout 300 bash "$source_dir/experiments/slurm/submit.sh" "$work/config.yaml" --out "$work/slurm_out" \
  --shards 3 --cpus-per-task 1 --bin-dir "$tools" --poll 1
"$tools/run_experiment" "$work/config.yaml" --out "$work/local" --jobs 2 --quiet > /dev/null
echo "slurm and local runs done"
