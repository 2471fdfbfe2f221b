#!/usr/bin/env bash
# regenopt's Slurm path on a real single-node Slurm cluster on this machine
# (README "Running on a cluster"). Installs Debian's slurmctld, slurmd,
# slurm-client and munge if they are missing, starts munged, slurmctld and
# slurmd with a configuration in a temporary directory, then:
#   1. `regenopt slurm --submit` without sbatch on PATH fails with one line;
#   2. the bundled studies/pareto-quickstart.toml as a 4-task array plus the
#      merge job: points.csv and pareto.csv byte-identical to a
#      single-machine `regenopt run`;
#   3. a denser copy of that study, one array task killed mid-run with
#      scancel, re-submitted (only that shard runs, and it resumes): again
#      byte-identical.
# The daemons it started are stopped by their PIDs on exit, also on failure.
# Runs as root (CI, the project machines). Usage: scripts/slurm-local.sh
# (REGENOPT=path/to/regenopt to test a given debug build: a release build
# finishes a shard before it can be killed; KEEP=1 keeps the
# temporary directory).
set -euo pipefail
cd "$(dirname "$0")/.."
export LC_ALL=C

say() { echo "slurm-local: $*"; }
fail() {
    echo "slurm-local: FAIL: $*" >&2
    exit 1
}

[ "$(id -u)" = 0 ] || fail "must run as root (installs packages, starts munged as the munge user)"

work=$(mktemp -d /tmp/regenopt-slurm.XXXXXX)
own_policy=
daemons=()      # "name:pid" of the daemons this script started
cluster_up=

cleanup() {
    local rc=$?
    set +e
    if [ -n "$cluster_up" ]; then
        # Jobs of this private cluster only: its controller is ours.
        scancel --quiet --user=root 2>/dev/null
        for _ in $(seq 50); do
            [ -z "$(squeue --noheader 2>/dev/null)" ] && break
            sleep 0.2
        done
    fi
    local i entry pid
    for ((i = ${#daemons[@]} - 1; i >= 0; i--)); do
        entry=${daemons[i]}
        pid=${entry#*:}
        kill "$pid" 2>/dev/null
        for _ in $(seq 50); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        kill -9 "$pid" 2>/dev/null
        say "stopped ${entry%%:*} (pid $pid)"
    done
    [ -n "$own_policy" ] && rm -f /usr/sbin/policy-rc.d
    if [ $rc -ne 0 ]; then
        for log in "$work"/*.log; do
            [ -f "$log" ] && { echo "--- $log (last lines)"; tail -n 15 "$log"; }
        done
    fi
    if [ -n "${KEEP:-}" ]; then say "kept $work"; else rm -rf "$work"; fi
    exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM

install_slurm() {
    local need=
    for f in /usr/sbin/slurmctld /usr/sbin/slurmd /usr/bin/sbatch /usr/sbin/munged; do
        [ -x "$f" ] || need=1
    done
    [ -z "$need" ] && return
    # No init system: package scripts must not try to start the services.
    if [ ! -e /usr/sbin/policy-rc.d ]; then
        printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d
        chmod 755 /usr/sbin/policy-rc.d
        own_policy=1
    fi
    say "installing slurmctld slurmd slurm-client munge"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        slurmctld slurmd slurm-client munge >"$work/apt.log" 2>&1 ||
        { tail -n 20 "$work/apt.log"; fail "apt-get install failed"; }
    if [ -n "$own_policy" ]; then
        rm -f /usr/sbin/policy-rc.d
        own_policy=
    fi
}

start_munge() {
    if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
        say "munged already running"
        return
    fi
    if [ ! -s /etc/munge/munge.key ]; then
        mungekey --create --keyfile=/etc/munge/munge.key
    fi
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
    mkdir -p /run/munge /var/lib/munge /var/log/munge
    chown munge:munge /run/munge /var/lib/munge /var/log/munge
    chmod 0755 /run/munge
    start-stop-daemon --start --quiet --chuid munge --background \
        --make-pidfile --pidfile "$work/munged.pid" \
        --exec /usr/sbin/munged -- --foreground --force
    daemons+=("munged:$(cat "$work/munged.pid")")
    for _ in $(seq 50); do
        munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && return
        sleep 0.1
    done
    fail "munged did not answer"
}

write_config() {
    mkdir -p "$work/state" "$work/spool"
    cat >"$work/slurm.conf" <<EOF
ClusterName=regenopt-local
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
SlurmctldPort=${SLURMCTLD_PORT:-6817}
SlurmdPort=${SLURMD_PORT:-6818}
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/builtin
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
ReturnToService=2
KillWait=5
MinJobAge=600
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
    export SLURM_CONF="$work/slurm.conf"
}

start_slurm() {
    /usr/sbin/slurmctld -D -i -f "$SLURM_CONF" >"$work/slurmctld.out" 2>&1 &
    daemons+=("slurmctld:$!")
    /usr/sbin/slurmd -D -N localhost -f "$SLURM_CONF" >"$work/slurmd.out" 2>&1 &
    daemons+=("slurmd:$!")
    cluster_up=1
    for _ in $(seq 150); do
        case "$(sinfo --noheader --format=%T 2>/dev/null)" in
        idle*) return ;;
        esac
        sleep 0.2
    done
    sinfo 2>&1 || true
    fail "the node did not become idle within 30 s"
}

# Polls squeue until job $1 (with all its array tasks) has left the queue.
wait_gone() {
    local deadline=$((SECONDS + 300))
    while [ -n "$(squeue --noheader --format=%i --jobs="$1" 2>/dev/null)" ]; do
        [ $SECONDS -lt $deadline ] || fail "job $1 still queued after 300 s"
        sleep 0.2
    done
}

# "K=STATE" for every task of array job $1, or "STATE" of a plain job.
job_states() {
    scontrol --oneliner show job "$1" | sed -E 's/.*ArrayTaskId=([0-9]+) .*JobState=([A-Z_]+).*/\1=\2/; s/^JobId=.*JobState=([A-Z_]+).*/\1/' | sort -n
}

# Submits study $1 in 4 shards into $2; prints "ARRAY MERGE" job ids.
submit() {
    "$bin" slurm "$1" --shards 4 --out "$2" --submit 2>>"$work/submit.log"
    tail -n 1 "$work/submit.log" >&2
    paste -s -d " " "$2/slurm/jobs"
}

same_results() {
    local single=$1 merged=$2 f
    for f in points.csv pareto.csv; do
        [ -f "$merged/$f" ] || fail "$merged/$f was not written"
        cmp "$single/$f" "$merged/$f" || fail "$merged/$f differs from the single-machine run"
    done
    say "$(($(wc -l <"$merged/points.csv") - 1)) rows, $(($(wc -l <"$merged/pareto.csv") - 1)) front points: points.csv and pareto.csv byte-identical to the single-machine run"
}

check_no_sbatch() {
    local err rc=0
    err=$(env PATH=/nonexistent "$bin" slurm studies/pareto-quickstart.toml --shards 4 \
        --out "$work/no-sbatch" --submit 2>&1) || rc=$?
    [ $rc -eq 2 ] || fail "without sbatch: exit $rc, expected 2"
    [ "$(printf '%s\n' "$err" | wc -l)" -eq 1 ] || fail "without sbatch: more than one line: $err"
    case "$err" in "error: --submit needs Slurm's sbatch"*) ;; *) fail "without sbatch: $err" ;; esac
    [ ! -e "$work/no-sbatch" ] || fail "without sbatch: $work/no-sbatch was written"
    say "without sbatch on PATH: exit 2, one line: $err"
}

bundled_study() {
    local study=studies/pareto-quickstart.toml out="$work/bundled" ids
    "$bin" run "$study" --out "$work/bundled-single" --quiet 2>>"$work/single.log"
    read -r -a ids < <(submit "$study" "$out")
    wait_gone "${ids[0]}"
    wait_gone "${ids[1]}"
    [ "$(job_states "${ids[0]}" | tr '\n' ' ')" = "1=COMPLETED 2=COMPLETED 3=COMPLETED 4=COMPLETED " ] ||
        fail "array job ${ids[0]}: $(job_states "${ids[0]}" | tr '\n' ' ')"
    [ "$(job_states "${ids[1]}")" = COMPLETED ] || fail "merge job ${ids[1]}: $(job_states "${ids[1]}")"
    same_results "$work/bundled-single" "$out"
    local again
    again=$("$bin" slurm "$study" --shards 4 --out "$out" --submit 2>&1)
    case "$again" in *"nothing to do"*) ;; *) fail "re-submitting a merged run: $again" ;; esac
}

# True once shard dir $1 has committed rows but is not complete.
mid_run() {
    [ -f "$1/run.toml" ] && grep -q '^complete = false' "$1/run.toml" &&
        ! grep -q '^rows_done = 0$' "$1/run.toml"
}

killed_task() {
    local study="$work/dense.toml" out="$work/dense" ids
    # The bundled study with a 80x denser skyhook axis (208 000 points), so
    # that a task runs for seconds.
    sed -e 's/^name = .*/name = "pareto-quickstart-dense"/' \
        -e '/^"actuator.skyhook_gain"/s/count = 13/count = 1040/' \
        studies/pareto-quickstart.toml >"$study"
    grep -q 'count = 1040' "$study" || fail "could not derive the dense study"
    "$bin" run "$study" --out "$work/dense-single" --quiet 2>>"$work/single.log"
    read -r -a ids < <(submit "$study" "$out")
    local deadline=$((SECONDS + 120))
    until mid_run "$out/shard-2"; do
        [ -f "$out/shard-2/points.csv" ] && fail "shard 2 finished before it could be killed"
        [ $SECONDS -lt $deadline ] || fail "shard 2 did not start within 120 s"
        sleep 0.05
    done
    scancel "${ids[0]}_2"
    say "scancel ${ids[0]}_2 at $(grep '^rows_done' "$out/shard-2/run.toml")"
    wait_gone "${ids[0]}"
    wait_gone "${ids[1]}"
    [ "$(job_states "${ids[0]}" | grep '^2=')" = 2=CANCELLED ] ||
        fail "task 2 of ${ids[0]}: $(job_states "${ids[0]}" | tr '\n' ' ')"
    [ "$(job_states "${ids[1]}")" != COMPLETED ] || fail "the merge ran although task 2 was cancelled"
    [ ! -e "$out/points.csv" ] || fail "$out/points.csv written although task 2 was cancelled"
    mid_run "$out/shard-2" || fail "shard 2 is not left unfinished"
    read -r -a ids < <(submit "$study" "$out")
    grep -q 'shards 2 of 4; 3 already complete' <(tail -n 1 "$work/submit.log") ||
        fail "re-submission did not run only shard 2: $(tail -n 1 "$work/submit.log")"
    wait_gone "${ids[0]}"
    wait_gone "${ids[1]}"
    [ "$(job_states "${ids[0]}")" = 2=COMPLETED ] || fail "re-run of shard 2: $(job_states "${ids[0]}")"
    [ "$(job_states "${ids[1]}")" = COMPLETED ] || fail "merge job ${ids[1]}: $(job_states "${ids[1]}")"
    local log="$out/slurm/logs/shard-2.${ids[0]}.log"
    grep -q ' resumed' "$log" || fail "shard 2 did not resume: $(cat "$log")"
    say "re-run of shard 2: $(grep -o '[0-9]* points evaluated, [0-9]* resumed' "$log")"
    same_results "$work/dense-single" "$out"
}

install_slurm
if [ -n "${REGENOPT:-}" ]; then
    bin=$(realpath "$REGENOPT")
else
    # The debug build: slow enough that a task runs for seconds.
    cargo build --quiet
    bin=$(pwd)/target/debug/regenopt
fi
started=$SECONDS
check_no_sbatch
start_munge
write_config
start_slurm
say "cluster up ($(sinfo --noheader --format='%P %D node(s) %c CPUs %T'))"
bundled_study
killed_task
say "passed in $((SECONDS - started)) s (after the install and the build)"
