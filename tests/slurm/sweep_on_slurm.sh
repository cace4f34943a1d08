#!/usr/bin/env bash
# nco-sweep --emit slurm on a real single-node Slurm cluster: starts slurmctld and slurmd here
# (auth/none, private ports and state under a temporary folder), submits the emitted submit.sh
# (the job array of points, then the report job), waits for them, and checks that the report
# equals the one of the same sweep run locally. Stops the daemons on exit.
# Exit 77 (SKIPPED to ctest) where Slurm is not installed or this is not root.
#
#   tests/slurm/sweep_on_slurm.sh BIN_DIR SOURCE_DIR TEST_DATA_DIR
set -euo pipefail
bin=$(cd "$1" && pwd) src=$(cd "$2" && pwd) data=$(cd "$3" && pwd)
for tool in slurmctld slurmd sbatch squeue sinfo; do
  command -v "$tool" > /dev/null || { echo "SKIPPED: $tool is not installed (Debian: slurmctld slurmd slurm-client)"; exit 77; }
done
[ "$(id -u)" -eq 0 ] || { echo "SKIPPED: slurmd must run as root"; exit 77; }

work=$(mktemp -d /tmp/nco_slurm_XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null || true; done
  wait 2> /dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

# A free port pair for this cluster.
port=$(( 20000 + RANDOM % 20000 ))
node=$(hostname -s)
mkdir -p "$work/state" "$work/spool"
export SLURM_CONF=$work/slurm.conf
cat > "$SLURM_CONF" <<CONF
ClusterName=nco-test
SlurmctldHost=$node(127.0.0.1)
AuthType=auth/none
CredType=cred/none
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$(( port + 1 ))
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=4000 State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -D -f "$SLURM_CONF" > "$work/slurmctld.out" 2>&1 & pids+=($!)
slurmd -D -f "$SLURM_CONF" > "$work/slurmd.out" 2>&1 & pids+=($!)
for _ in $(seq 60); do
  [ "$(sinfo -h -o %T 2> /dev/null | head -n 1)" = idle ] && break
  sleep 0.5
done
[ "$(sinfo -h -o %T | head -n 1)" = idle ] || { echo "FAIL: the Slurm node did not come up"; cat "$work"/*.log; exit 1; }

# Two points, a few training steps each, evaluated on two bundled slices.
sweep() {
  cat <<YAML
name: slurmtest
dir: out
base: $src/configs/cpu/smoke.yaml
set:
  env.size: 10
  train: {epochs: 1, instances_per_epoch: 32, batch_size: 16, validate_every: 0}
axes:
  - model.strategy: [pre, carm]
stages:
  train: true
  eval:
    data: [$data/mvmoe/CVRP/cvrp50_uniform.pkl, $data/mvmoe/VRPB/vrpb50_uniform.pkl]
    reference: [$data/mvmoe/CVRP/hgs_cvrp50_uniform.pkl, $data/mvmoe/VRPB/or_tools_200s_vrpb50_uniform.pkl]
    num: 3
resources: {cpus_per_task: 1, mem: 1G, time: "00:10:00"}
YAML
}
mkdir -p "$work/cluster" "$work/local"
sweep > "$work/cluster/sweep.yaml"
sweep > "$work/local/sweep.yaml"
(cd "$work/cluster" && "$bin/nco-sweep" --config sweep.yaml --emit slurm slurm && ./slurm/submit.sh)
for _ in $(seq 240); do
  [ -z "$(squeue -h -o %i)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h -o %i)" ] || { echo "FAIL: jobs still queued after 120 s"; squeue; exit 1; }
cat "$work"/cluster/out/slurm/*.out
(cd "$work/local" && "$bin/nco-sweep" --config sweep.yaml --threads 1 > /dev/null)
if ! cmp "$work/cluster/out/results.csv" "$work/local/out/results.csv"; then
  echo "FAIL: the cluster's results.csv differs from the local run's"
  diff "$work/cluster/out/results.csv" "$work/local/out/results.csv" || true
  exit 1
fi
grep -q "2 done, 0 failed" "$work/cluster/out/table.md" || { echo "FAIL: report"; cat "$work/cluster/out/table.md"; exit 1; }
echo "ok: 2 points ran as a Slurm job array; the report job's results.csv equals the local run's"
