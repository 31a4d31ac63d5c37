#!/usr/bin/env bash
# Sourced by the farm's Slurm tests: installs Slurm if it is missing (Debian packages, as root) and
# starts a one-node cluster on 127.0.0.1 under a temporary folder (munged, slurmctld, slurmd),
# stopped by PID on exit. Expects skip(), now() and since() and SCRATCH; SLURM_CONF_EXTRA holds
# more slurm.conf lines (e.g. MaxArraySize=10). Sets node (the node's name), W (the cluster's
# folder) and SLURM_CONF. Skips (exit 77) when Slurm cannot be installed or started here.
# Requeue: JobRequeue=1 makes batch jobs requeueable by default (deepfarm asks with --requeue
# anyway); ReturnToService=2 lets a node that was DOWN come back when its slurmd registers again.
# One cluster at a time on this machine (two would share the ports and apt).
exec 9> /tmp/deepfarm-slurm-test.lock
flock -w 600 9 || skip "another run of this test holds /tmp/deepfarm-slurm-test.lock"

# --- Slurm, installed if missing --------------------------------------------------------------
if ! command -v slurmctld > /dev/null || ! command -v slurmd > /dev/null ||
   ! command -v sbatch > /dev/null || ! command -v munged > /dev/null; then
  [ "${DEEP_SLURM_INSTALL:-1}" != 0 ] || skip "Slurm is not installed (DEEP_SLURM_INSTALL=0: not installing it)"
  [ "$(id -u)" = 0 ] || skip "Slurm is not installed and installing it needs root"
  command -v apt-get > /dev/null || skip "Slurm is not installed and there is no apt-get"
  echo "installing Slurm (slurmctld slurmd slurm-client munge)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y --no-install-recommends slurmctld slurmd slurm-client munge > "$SCRATCH/apt.log" 2>&1 ||
    { apt-get update > /dev/null 2>&1 &&
      apt-get install -y --no-install-recommends slurmctld slurmd slurm-client munge > "$SCRATCH/apt.log" 2>&1; } ||
    { tail -n 3 "$SCRATCH/apt.log"; skip "apt-get could not install Slurm"; }
  echo "installed Slurm in $(since "$t_start") s"
fi
[ "$(id -u)" = 0 ] || skip "this single-node cluster runs its daemons as root"

for port in 6817 6818; do
  if (exec 3<> "/dev/tcp/127.0.0.1/$port") 2> /dev/null; then skip "port $port on 127.0.0.1 is in use"; fi
done

# --- a one-node cluster under a short temporary folder (munge's socket path has a length limit) -
W=$(mktemp -d /tmp/slurm-farm.XXXXXX)
pids=()
stop_cluster() {
  local pid
  for pid in "${pids[@]}"; do kill "$pid" 2> /dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2> /dev/null || true
    wait "$pid" 2> /dev/null || true
  done
  pids=()
  rm -rf "$W"
}
trap stop_cluster EXIT
t_cluster=$(now)
mkdir -p "$W/munge" "$W/state" "$W/spool" "$W/log"
chmod 700 "$W/munge"
mungekey -c -k "$W/munge/key" 2> /dev/null || dd if=/dev/urandom of="$W/munge/key" bs=1024 count=1 2> /dev/null
chmod 600 "$W/munge/key"
munged -F --force --socket="$W/munge/sock" --key-file="$W/munge/key" --pid-file="$W/munge/pid" \
  --seed-file="$W/munge/seed" --log-file="$W/munge/log" > "$W/log/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do [ -S "$W/munge/sock" ] && break; sleep 0.05; done
munge -S "$W/munge/sock" -n | unmunge -S "$W/munge/sock" > /dev/null 2>&1 ||
  { cat "$W/log/munged.out"; skip "munged did not start"; }

node=$(hostname -s)
memory=$(( $(awk '/MemTotal/ {print int($2 / 1024)}' /proc/meminfo) * 9 / 10 ))
cat > "$W/slurm.conf" << EOF
ClusterName=deepfarmtest
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$W/munge/sock
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
JobRequeue=1
ReturnToService=2
MailProg=/bin/true
StateSaveLocation=$W/state
SlurmdSpoolDir=$W/spool
SlurmctldPidFile=$W/slurmctld.pid
SlurmdPidFile=$W/slurmd.pid
SlurmctldLogFile=$W/log/slurmctld.log
SlurmdLogFile=$W/log/slurmd.log
DependencyParameters=kill_invalid_depend
SchedulerParameters=batch_sched_delay=0
${SLURM_CONF_EXTRA:-}
NodeName=$node NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$memory State=UNKNOWN
PartitionName=farm Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$W/slurm.conf
slurmctld -D -i > "$W/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D > "$W/log/slurmd.out" 2>&1 &
pids+=($!)
idle=0
for _ in $(seq 200); do
  if sinfo -h -o %t 2> /dev/null | grep -q idle; then idle=1; break; fi
  sleep 0.1
done
if [ "$idle" = 0 ]; then tail -n 5 "$W/log/slurmctld.log" "$W/log/slurmd.log" 2> /dev/null; skip "the node did not become idle in 20 s"; fi
echo "cluster up in $(since "$t_cluster") s: $(sinfo -h -o '%P %D %c CPUs %m MB %t')"
