#!/usr/bin/env bash
# Single-node Slurm cluster on 127.0.0.1, for nrlab's Slurm executor tests and for trying it out.
#
# Usage: scripts/slurm-local.sh start|stop|status
#   start   write a private slurm.conf, start munged (only if no munge daemon answers yet),
#           slurmctld and slurmd, and wait until the node `localhost` is idle. Idempotent: if
#           the daemons it started are still alive it says so. The last stdout line is
#             export SLURM_CONF=<dir>/slurm.conf
#           (the same line is in <dir>/env: `source <dir>/env` to use sbatch, squeue, sacct -c).
#   stop    cancel the jobs still queued or running in this cluster, then stop the daemons this
#           script started (SIGTERM, then SIGKILL after 10 s). Exit 0 if none runs.
#   status  say which daemons run and print `sinfo`; exit 0 if the cluster is up, 3 if not.
#
# Environment:
#   NRLAB_SLURM_DIR        state directory (default /tmp/nrlab-slurm)
#   NRLAB_SLURM_CTLD_PORT  slurmctld port on 127.0.0.1 (default 6817)
#   NRLAB_SLURMD_PORT      slurmd port on 127.0.0.1 (default 6818)
#   NRLAB_SLURM_TIMEOUT    seconds `start` waits for the node to become idle (default 30)
#
# What it touches: everything Slurm writes lives under NRLAB_SLURM_DIR (slurm.conf, env,
# state/, spool/, log/, run/ with PID files, jobcomp.txt). Only when no munge daemon answers,
# it creates /run/munge (owned by munge) and runs munged as the munge user with the system key
# /etc/munge/munge.key (created with mungekey if missing) and munge's default log and seed files.
# It stops only the PIDs it recorded itself in <dir>/run/*.pid, after checking that each one
# still is the program it started; it never stops processes by name. Needs root (no systemd).
set -euo pipefail
PATH=$PATH:/usr/sbin:/sbin # the daemons live in /usr/sbin

DIR=${NRLAB_SLURM_DIR:-/tmp/nrlab-slurm}
CTLD_PORT=${NRLAB_SLURM_CTLD_PORT:-6817}
SLURMD_PORT=${NRLAB_SLURMD_PORT:-6818}
TIMEOUT=${NRLAB_SLURM_TIMEOUT:-30}
CONF=$DIR/slurm.conf
RUN=$DIR/run
LOG=$DIR/log
DAEMONS=(munged slurmctld slurmd) # start order; stop goes the other way

die() { echo "slurm-local: error: $*" >&2; exit 1; }
say() { echo "slurm-local: $*" >&2; }

usage() {
  echo "usage: $0 start|stop|status" >&2
  exit 2
}

need() {
  local cmd
  for cmd in "$@"; do
    command -v "$cmd" >/dev/null 2>&1 ||
      die "'$cmd' is not installed; run scripts/install-deps.sh --with-optional (Debian packages slurmctld slurmd slurm-client munge)"
  done
}

# PID recorded for daemon $1 when it is alive and still the program we started, else empty.
live_pid() {
  local name=$1 file=$RUN/$1.pid pid cmdline
  [[ -f $file ]] || return 0
  pid=$(<"$file")
  [[ $pid =~ ^[0-9]+$ ]] || return 0
  kill -0 "$pid" 2>/dev/null || return 0
  cmdline=$(tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null) || return 0
  case $name in
    munged) [[ $cmdline == *munged* ]] || return 0 ;;
    *) [[ $cmdline == *"$name"* && $cmdline == *"$CONF"* ]] || return 0 ;;
  esac
  echo "$pid"
}

munge_answers() { munge -n 2>/dev/null | unmunge >/dev/null 2>&1; }

port_in_use() { (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }

node_state() { sinfo -h -n localhost -o %T 2>/dev/null | head -n 1; }

export_line() { echo "export SLURM_CONF=$CONF"; }

# Start "$@" in its own session, output to log file $1, record its PID under name $2.
launch() {
  local log=$1 name=$2
  shift 2
  echo "=== $(date '+%F %T') $*" >>"$log"
  # 9>&-: the daemons must not inherit the lock on $DIR/.lock.
  setsid "$@" </dev/null >>"$log" 2>&1 9>&- &
  echo $! >"$RUN/$name.pid"
}

stop_pid() {
  local name=$1 pid=$2 i
  kill -TERM "$pid" 2>/dev/null || true
  for ((i = 0; i < 100; i++)); do
    kill -0 "$pid" 2>/dev/null || break
    # A zombie (e.g. our own child, not yet reaped) counts as stopped.
    [[ $(awk '{print $3}' "/proc/$pid/stat" 2>/dev/null) == Z ]] && break
    sleep 0.1
  done
  if kill -0 "$pid" 2>/dev/null && [[ $(awk '{print $3}' "/proc/$pid/stat" 2>/dev/null) != Z ]]; then
    say "$name (pid $pid) ignored SIGTERM; sending SIGKILL"
    kill -KILL "$pid" 2>/dev/null || true
    for ((i = 0; i < 30; i++)); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
  fi
  say "stopped $name (pid $pid)"
}

cancel_jobs() {
  [[ -n $(live_pid slurmctld) && -f $CONF ]] || return 0
  local ids i
  ids=$(SLURM_CONF=$CONF squeue -h -o %A -t PENDING,RUNNING,SUSPENDED,CONFIGURING,COMPLETING 2>/dev/null || true)
  [[ -n $ids ]] || return 0
  say "cancelling jobs still in the queue: $(echo "$ids" | tr '\n' ' ')"
  # shellcheck disable=SC2086 # one job ID per word
  SLURM_CONF=$CONF scancel $ids 2>/dev/null || true
  for ((i = 0; i < 100; i++)); do
    [[ -z $(SLURM_CONF=$CONF squeue -h -o %A -t RUNNING,COMPLETING,CONFIGURING 2>/dev/null || true) ]] && break
    sleep 0.1
  done
}

# Stop every daemon we recorded (slurmd, slurmctld, then munged); remove the PID files.
stop_all() {
  local i name pid stopped=0
  cancel_jobs
  for ((i = ${#DAEMONS[@]} - 1; i >= 0; i--)); do
    name=${DAEMONS[i]}
    pid=$(live_pid "$name")
    if [[ -n $pid ]]; then
      stop_pid "$name" "$pid"
      stopped=1
    elif [[ -f $RUN/$name.pid ]]; then
      say "removing stale PID file $RUN/$name.pid"
    fi
    rm -f "$RUN/$name.pid"
  done
  return $stopped
}

write_conf() {
  local layout cpus boards sockets cores threads mem
  layout=$(slurmd -C 2>/dev/null | head -n 1) || true
  [[ $layout == NodeName=* ]] || die "'slurmd -C' printed no node layout: $layout"
  field() { sed -n "s/.*[[:space:]]$1=\([0-9]*\).*/\1/p" <<<"$layout"; }
  cpus=$(field CPUs) boards=$(field Boards) sockets=$(field SocketsPerBoard)
  cores=$(field CoresPerSocket) threads=$(field ThreadsPerCore) mem=$(field RealMemory)
  [[ -n $cpus && -n $boards && -n $sockets && -n $cores && -n $threads && -n $mem ]] ||
    die "cannot parse 'slurmd -C' output: $layout"
  # A little below what slurmd measures, so the node is never drained for low memory.
  mem=$((mem * 95 / 100))
  cat >"$CONF" <<EOF
# Written by scripts/slurm-local.sh: a single-node cluster on 127.0.0.1 only.
ClusterName=nrlab-local
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$DIR/jobcomp.txt
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
DefMemPerCPU=$((mem / cpus))
MaxArraySize=10001
MaxJobCount=100000
ReturnToService=2
MinJobAge=300
SlurmctldTimeout=10
SlurmdTimeout=10
MessageTimeout=10
InactiveLimit=0
KillWait=5
Waittime=0
MailProg=/bin/true
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$RUN/slurmctld.slurm.pid
SlurmdPidFile=$RUN/slurmd.slurm.pid
SlurmctldLogFile=$LOG/slurmctld.log
SlurmdLogFile=$LOG/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
NodeName=localhost NodeHostname=localhost NodeAddr=127.0.0.1 CPUs=$cpus Boards=$boards SocketsPerBoard=$sockets CoresPerSocket=$cores ThreadsPerCore=$threads RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
  export_line >"$DIR/env"
}

start_munge() {
  if munge_answers; then
    [[ -n $(live_pid munged) ]] || rm -f "$RUN/munged.pid"
    return 0
  fi
  need munged setpriv
  id munge >/dev/null 2>&1 || die "user 'munge' does not exist; reinstall the munge package"
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge
  chmod 0755 /run/munge
  if [[ ! -s /etc/munge/munge.key ]]; then
    need mungekey
    say "creating /etc/munge/munge.key"
    mkdir -p /etc/munge
    mungekey -c -f -k /etc/munge/munge.key
    chown munge:munge /etc/munge /etc/munge/munge.key
    chmod 0700 /etc/munge
    chmod 0600 /etc/munge/munge.key
  fi
  # -F keeps munged in the foreground so that the PID we record is munged's own.
  launch "$LOG/munged.log" munged setpriv --reuid=munge --regid=munge --init-groups munged -F
  local i
  for ((i = 0; i < 50; i++)); do
    munge_answers && return 0
    sleep 0.1
  done
  tail -n 20 "$LOG/munged.log" /var/log/munge/munged.log >&2 2>/dev/null || true
  stop_all || true
  die "munged did not answer within 5 s (log above)"
}

cmd_start() {
  need slurmctld slurmd sinfo squeue scontrol scancel munge unmunge
  [[ $(id -u) == 0 ]] || die "must run as root (the daemons run as SlurmUser=root)"
  # slurmstepd makes Unix sockets named spool/localhost_JOBID.STEP (up to ~30 characters) in
  # the state folder; a socket path may have 107 characters at most, or jobs fail to launch.
  local abs_dir
  abs_dir=$(realpath -m "$DIR")
  if ((${#abs_dir} > 70)); then
    die "the state folder $abs_dir has ${#abs_dir} characters; Slurm's job sockets inside it need a path of at most 70 (set NRLAB_SLURM_DIR to a shorter one, e.g. /tmp/nrlab-slurm)"
  fi
  mkdir -p "$DIR" "$RUN" "$LOG" "$DIR/state" "$DIR/spool"
  exec 9>"$DIR/.lock"
  flock -w 60 9 || die "another slurm-local.sh holds $DIR/.lock"

  if [[ -n $(live_pid slurmctld) && -n $(live_pid slurmd) ]] &&
    { [[ ! -f $RUN/munged.pid ]] || [[ -n $(live_pid munged) ]]; }; then
    say "already running (slurmctld pid $(live_pid slurmctld), slurmd pid $(live_pid slurmd)); node $(SLURM_CONF=$CONF node_state || true)"
    export_line
    return 0
  fi
  # Partly running or stale PID files: clean up, then start fresh.
  stop_all || true

  local port
  for port in "$CTLD_PORT" "$SLURMD_PORT"; do
    if port_in_use "$port"; then
      die "port $port on 127.0.0.1 is in use by another program; set NRLAB_SLURM_CTLD_PORT / NRLAB_SLURMD_PORT"
    fi
  done
  write_conf
  export SLURM_CONF=$CONF
  start_munge

  local t0 t1
  t0=$(date +%s.%N)
  launch "$LOG/slurmctld.out" slurmctld "$(command -v slurmctld)" -D -i -f "$CONF"
  launch "$LOG/slurmd.out" slurmd "$(command -v slurmd)" -D -N localhost -f "$CONF"

  local state="" deadline=$((SECONDS + TIMEOUT))
  while ((SECONDS < deadline)); do
    state=$(node_state || true)
    [[ $state == idle ]] && break
    if [[ -z $(live_pid slurmctld) || -z $(live_pid slurmd) ]]; then
      state="(a daemon exited)"
      break
    fi
    sleep 0.2
  done
  if [[ $state != idle ]]; then
    say "node not idle after waiting (state: ${state:-unknown}); last log lines:"
    local f
    for f in "$LOG/slurmctld.log" "$LOG/slurmctld.out" "$LOG/slurmd.log" "$LOG/slurmd.out" "$LOG/munged.log"; do
      [[ -s $f ]] || continue
      echo "--- $f" >&2
      tail -n 15 "$f" >&2
    done
    stop_all || true
    die "cluster did not come up within ${TIMEOUT} s"
  fi
  t1=$(date +%s.%N)
  local munge_note="munged: already running"
  [[ -n $(live_pid munged) ]] && munge_note="munged pid $(live_pid munged)"
  say "up in $(awk -v a="$t0" -v b="$t1" 'BEGIN{printf "%.1f", b-a}') s: partition local, node localhost idle, slurmctld 127.0.0.1:$CTLD_PORT pid $(live_pid slurmctld), slurmd 127.0.0.1:$SLURMD_PORT pid $(live_pid slurmd), $munge_note; state in $DIR"
  export_line
}

cmd_stop() {
  [[ -d $RUN ]] || { say "not running (no $RUN)"; return 0; }
  exec 9>"$DIR/.lock"
  flock -w 60 9 || die "another slurm-local.sh holds $DIR/.lock"
  if stop_all; then say "not running"; fi
  return 0
}

cmd_status() {
  local name pid up=0
  for name in "${DAEMONS[@]}"; do
    pid=$(live_pid "$name")
    if [[ -n $pid ]]; then
      echo "$name: running (pid $pid)"
    elif [[ $name == munged ]]; then
      if munge_answers; then echo "munged: running (not started by this script)"; else echo "munged: not running"; fi
    else
      echo "$name: not running"
      up=3
    fi
  done
  if [[ -z $(live_pid slurmctld) ]]; then
    return 3
  fi
  if ! SLURM_CONF=$CONF sinfo; then
    return 3
  fi
  [[ $up == 0 ]] && export_line
  return $up
}

[[ $# == 1 ]] || usage
case $1 in
  start) cmd_start ;;
  stop) cmd_stop ;;
  status) cmd_status ;;
  *) usage ;;
esac
