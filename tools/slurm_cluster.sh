#!/usr/bin/env bash
# A single-node SLURM cluster on this machine, for the SLURM test tier: MUNGE authentication, a MariaDB
# accounting database behind slurmdbd (sacct, which submitit reads job states from), slurmctld and one
# slurmd with this machine's CPUs, addressed on loopback (127.0.0.1), all state under DIR.  Needs root and Debian's packages
# slurm-wlm, slurmdbd, mariadb-server and munge (`tools/slurm_cluster.sh install`).
#
#   tools/slurm_cluster.sh install     Debian's packages (apt-get)
#   tools/slurm_cluster.sh start DIR   start the daemons; prints SLURM_CONF=DIR/slurm.conf
#   tools/slurm_cluster.sh stop DIR    stop them (DIR is left for the logs)
#
# Clients (sbatch, squeue, sacct, scancel) find the cluster through SLURM_CONF and MUNGE's default socket.
set -euo pipefail

PACKAGES=(slurm-wlm slurmdbd mariadb-server munge)
# ports on loopback, away from SLURM's defaults so that a real installation is left alone
CTLD_PORT=16817
SLURMD_PORT=16818
DBD_PORT=16819
DB_PORT=16306
CLUSTER=gaitci

die() {
    echo "slurm_cluster: $*" >&2
    exit 1
}

wait_for() { # wait_for SECONDS DESCRIPTION COMMAND...
    local seconds=$1 what=$2
    shift 2
    for _ in $(seq $((seconds * 4))); do
        if "$@" >/dev/null 2>&1; then return 0; fi
        sleep 0.25
    done
    die "$what did not come up within ${seconds} s (logs in $DIR)"
}

install() {
    [ "$(id -u)" = 0 ] || die "installing needs root"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq "${PACKAGES[@]}" >/dev/null
}

start() {
    [ "$(id -u)" = 0 ] || die "a cluster needs root (its daemons run as root here)"
    for cmd in munged mariadbd mariadb-install-db slurmdbd slurmctld slurmd sacctmgr; do
        command -v "$cmd" >/dev/null || die "$cmd is not installed (tools/slurm_cluster.sh install)"
    done
    for port in $CTLD_PORT $SLURMD_PORT $DBD_PORT $DB_PORT; do
        if (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then
            die "port $port is in use (another cluster of this script? tools/slurm_cluster.sh stop ITS_DIR)"
        fi
    done
    mkdir -p "$DIR"/{state,spool,db,run}
    # whatever ends the start early (a failed command, a daemon that does not come up) stops what it started
    trap 'if [ "${started:-0}" != 1 ]; then echo "slurm_cluster: start failed; stopping what it started" >&2; stop; fi' EXIT
    local host
    host=$(hostname -s)

    # MUNGE with the default socket, a fresh key
    if ! pgrep -x munged >/dev/null; then
        mkdir -p /run/munge /etc/munge /var/lib/munge /var/log/munge
        [ -s /etc/munge/munge.key ] || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
        chown -R munge:munge /run/munge /etc/munge /var/lib/munge /var/log/munge
        chmod 0400 /etc/munge/munge.key
        runuser -u munge -- munged
        touch "$DIR/run/munge.started"  # stopped with the cluster
    fi
    wait_for 10 munged munge -n

    # the accounting database
    if [ ! -d "$DIR/db/mysql" ]; then
        mariadb-install-db --user=root --datadir="$DIR/db" --auth-root-authentication-method=normal \
            >"$DIR/db-install.log" 2>&1 || die "the database could not be made (see $DIR/db-install.log)"
    fi
    mariadbd --user=root --datadir="$DIR/db" --socket="$DIR/run/db.sock" --port=$DB_PORT \
        --bind-address=127.0.0.1 --pid-file="$DIR/run/db.pid" --log-error="$DIR/db.log" \
        </dev/null >>"$DIR/db.out" 2>&1 &
    wait_for 30 mariadb mariadb --socket="$DIR/run/db.sock" -e "select 1"
    mariadb --socket="$DIR/run/db.sock" -e "CREATE USER IF NOT EXISTS 'slurm'@'127.0.0.1' IDENTIFIED BY 'slurm';
        GRANT ALL ON slurm_acct_db.* TO 'slurm'@'127.0.0.1'; FLUSH PRIVILEGES;"

    cat >"$DIR/slurmdbd.conf" <<EOF
AuthType=auth/munge
DbdHost=localhost
DbdAddr=127.0.0.1
DbdPort=$DBD_PORT
SlurmUser=root
StorageType=accounting_storage/mysql
StorageHost=127.0.0.1
StoragePort=$DB_PORT
StorageUser=slurm
StoragePass=slurm
StorageLoc=slurm_acct_db
PidFile=$DIR/run/slurmdbd.pid
LogFile=$DIR/slurmdbd.log
EOF
    chmod 600 "$DIR/slurmdbd.conf"

    # the node as slurmd sees it (CPUs, sockets, memory)
    local node
    node=$(slurmd -C | head -1) || die "slurmd -C could not describe this node"
    node="$node NodeAddr=127.0.0.1"
    cat >"$DIR/slurm.conf" <<EOF
ClusterName=$CLUSTER
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
AuthType=auth/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/slurmctld.log
SlurmdLogFile=$DIR/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
ReturnToService=2
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=localhost
AccountingStoragePort=$DBD_PORT
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=2
MinJobAge=300
KillWait=2
$node State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
    export SLURM_CONF="$DIR/slurm.conf"
    slurmdbd
    wait_for 30 slurmdbd sacctmgr -n list cluster
    sacctmgr -i add cluster "$CLUSTER" >/dev/null 2>&1 || true
    slurmctld
    wait_for 30 slurmctld scontrol ping
    slurmd
    wait_for 30 "the node" bash -c "sinfo -h -o %T | grep -qx idle"
    started=1
    echo "SLURM_CONF=$SLURM_CONF"
}

stop() { # each daemon asked to end, then waited for (killed after 20 s)
    export SLURM_CONF="$DIR/slurm.conf"
    local pids=()
    for file in "$DIR"/run/slurmd.pid "$DIR"/run/slurmctld.pid "$DIR"/run/slurmdbd.pid "$DIR"/run/db.pid; do
        if [ -s "$file" ]; then
            pids+=("$(cat "$file")")
            kill "${pids[-1]}" 2>/dev/null || true
        fi
    done
    for pid in "${pids[@]}"; do
        for _ in $(seq 80); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.25
        done
        kill -9 "$pid" 2>/dev/null || true
    done
    if [ -e "$DIR/run/munge.started" ] && [ -s /run/munge/munged.pid ]; then
        kill "$(cat /run/munge/munged.pid)" 2>/dev/null || true
        rm -f "$DIR/run/munge.started"
    fi
    sleep 1
}

case "${1:-}" in
install) install ;;
start)
    DIR=$(realpath -m "${2:?start DIR}")
    start
    ;;
stop)
    DIR=$(realpath -m "${2:?stop DIR}")
    stop
    ;;
*) die "usage: tools/slurm_cluster.sh install | start DIR | stop DIR" ;;
esac
