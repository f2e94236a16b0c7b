#!/bin/bash
# One dancerl fine-tuning run as a Slurm batch job, written by `dancerl launch slurm`
# (deploy/slurm/README.md). Submit it again by hand with `sbatch /shared/dancerl/runs/rl-1/job.sbatch`.
# This copy is `dancerl launch slurm --dry-run --run rl-1 --workdir /shared/dancerl --nodes 4
# --actors-per-node 16 --time 8:00:00 --partition cpu --iterations 200 --domain 42`; edit
# its #SBATCH lines and settings to submit it by hand.
#
# Its name in squeue and sacct.
#SBATCH --job-name=dancerl-rl-1
# The partition (queue) it runs in.
#SBATCH --partition=cpu
# Nodes: the first runs the learner, the evaluator and the discovery server, every one actors.
#SBATCH --nodes=4
# One task per actor on every node (the srun step below starts them).
#SBATCH --ntasks-per-node=16
# CPUs of each actor, one per sampler thread.
#SBATCH --cpus-per-task=1
# The time limit of one start; before it the job saves the run and requeues itself.
#SBATCH --time=8:00:00
# SIGTERM to this script 120 s before the time limit (Slurm may send it up to 60 s earlier):
# the learner checkpoints, and the job is requeued.
#SBATCH --signal=B:TERM@120
# The job may be requeued (by itself, on preemption, after a node failure); every start
# resumes the run from RUN_DIR/learner.state.
#SBATCH --requeue
# This script's own lines (one per start and stop), on the shared file system; a requeued
# start appends to them instead of truncating them.
#SBATCH --output=/shared/dancerl/runs/rl-1/slurm-%j.out
#SBATCH --open-mode=append

# ---- settings (`dancerl launch slurm` writes them from its options) ----
DANCERL=/shared/dancerl/dancerl  # the binary, where every node finds it
RUN=rl-1
RUN_DIR=/shared/dancerl/runs/rl-1  # state and logs, on the shared file system
DB=/shared/dancerl/runs/rl-1/metrics.db  # the evaluator's database
BASE=/shared/dancerl/models/base-small.ckpt  # the base model of a new run
CORPUS=/shared/dancerl/corpus
ITERATIONS=200  # versions in all; a requeued start goes on to the same
DOMAIN=42  # the DDS domain
DISCOVERY_PORT=0  # the discovery server's UDP port (0: 20000 + job id % 10000)
DISCOVERY_ADDRESS=''  # its address ("": the first of `hostname -I`)
ACTOR_THREADS=1
SECURE=''  # a deploy/security/make-certs.sh folder for every role ("": none)
ACTOR_OPTIONS=(--job finetune)  # the actors' job
LEARNER=learner  # the learner's command
STATE=learner.state  # its state in RUN_DIR: a start that finds it resumes from it
LEARNER_UNTIL=--until-version  # its flag for ITERATIONS
NEW_RUN_OPTIONS=(--base "$BASE")  # what the first start passes instead of --resume
LEARNER_OPTIONS=(--samples-per-iter 16 --samples-per-track 4 --ddim-steps 50 --lr 1e-05 --seed 1 --threads 2 --checkpoint-every 1)
EVALUATOR_OPTIONS=(--eval-every 5 --windows-per-track 4)

# ---- the job (the same for every run; `dancerl launch slurm` writes only what is above) ----
# On the first node of the allocation: a Fast DDS discovery server, the evaluator and the
# learner; on every node, through one `srun` step, the actors (one per task: --ntasks-per-node
# of them, --cpus-per-task CPUs each). Every role is a client of the discovery server
# (ROS_DISCOVERY_SERVER), so nothing needs multicast (but with SECURE, see below). State,
# logs and the database are in RUN_DIR, on the shared file system, where a requeued job (on
# any node) finds them.
#
# Preemption and the time limit: Slurm sends SIGTERM (to every process on preemption or
# `scontrol requeue`; to this shell alone, --signal=B:TERM@WARN s before the time limit).
# The learner saves its state and exits; this script stops the other roles and requeues the
# job (--requeue), whose next start resumes the run from that state (LEARNER --resume) at
# the version it was collecting. A run that has reached ITERATIONS is not requeued.
set -u
restart=${SLURM_RESTART_COUNT:-0}
say() { echo "dancerl slurm: $(date -u +%H:%M:%S) job ${SLURM_JOB_ID:-?} start $((restart + 1)): $*"; }
mkdir -p "$RUN_DIR" || exit 1
cd "$RUN_DIR" || exit 1
secure=()
[ -n "$SECURE" ] && secure=(--secure "$SECURE")

# SIGTERM (or Ctrl-C in an interactive test): the learner and the evaluator stop (the
# learner saving its state); set before anything starts, so that none is missed.
stopping=0
learner=
evaluator=
on_term() {
  stopping=1
  say "SIGTERM: the learner saves its state"
  kill -TERM ${learner:+"$learner"} ${evaluator:+"$evaluator"} 2>/dev/null
}
trap on_term TERM INT

# The discovery server, on this node; its address goes to RUN_DIR/discovery-server for
# `dancerl monitor` on the login node: ROS_DISCOVERY_SERVER=$(cat RUN_DIR/discovery-server).
# fast-discovery-server is the program `fastdds discovery` runs; started directly, so that
# $! is the server itself (the Python wrapper's child would outlive a SIGTERM to it).
# With SECURE there is none: Fast DDS 2.9 (Debian 12) cannot secure a discovery server
# (2.10 can), so secured roles find each other by SIMPLE discovery, over multicast.
server=
rm -f discovery-server
if [ -z "$SECURE" ]; then
  address=${DISCOVERY_ADDRESS:-$(hostname -I | awk '{print $1}')}
  port=$DISCOVERY_PORT
  [ "$port" -gt 0 ] || port=$((20000 + ${SLURM_JOB_ID:-0} % 10000))
  fast-discovery-server -i 0 -l "$address" -p "$port" >> discovery-server.log 2>&1 &
  server=$!
  sleep 1  # a port in use ends it at once: better a failed job than one nobody can find
  if ! kill -0 "$server" 2>/dev/null; then
    say "the discovery server did not start on $address:$port (see $RUN_DIR/discovery-server.log)"
    exit 1
  fi
  export ROS_DISCOVERY_SERVER="$address:$port"
  echo "$ROS_DISCOVERY_SERVER" > discovery-server
fi
say "run $RUN on ${SLURM_JOB_NODELIST:-this node}, domain $DOMAIN, discovery ${ROS_DISCOVERY_SERVER:-by multicast (secured)}, ${SLURM_NTASKS:-1} actors"

# The actors first: they wait for the learner's catalog and weights, however long it takes
# to start. %t in the log name is the task's number (0 .. ntasks-1).
srun --ntasks="${SLURM_NTASKS:-1}" --cpus-per-task="$ACTOR_THREADS" --kill-on-bad-exit=0 \
  --open-mode=append --output="actor-%t.log" \
  "$DANCERL" actor "${ACTOR_OPTIONS[@]}" --run "$RUN" --domain "$DOMAIN" --threads "$ACTOR_THREADS" \
  "${secure[@]}" &
actors=$!

"$DANCERL" evaluator --db "$DB" --run "$RUN" --corpus "$CORPUS" --domain "$DOMAIN" \
  --exit-after-version "$ITERATIONS" "${EVALUATOR_OPTIONS[@]}" "${secure[@]}" >> evaluator.log 2>&1 &
evaluator=$!

# A requeued job finds the state file and resumes; the first start begins a new run (the
# fine-tuning from the base model).
if [ -f "$STATE" ]; then from=(--resume); else from=("${NEW_RUN_OPTIONS[@]}"); fi
"$DANCERL" "$LEARNER" --run "$RUN" --state "$STATE" --corpus "$CORPUS" --domain "$DOMAIN" \
  "$LEARNER_UNTIL" "$ITERATIONS" "${from[@]}" "${LEARNER_OPTIONS[@]}" "${secure[@]}" >> learner.log 2>&1 &
learner=$!
[ "$stopping" -eq 1 ] && kill -TERM "$learner" "$evaluator" 2>/dev/null

# `wait` returns early when a trapped signal arrives: wait again while the process lives.
wait_for() {
  while kill -0 "$1" 2>/dev/null; do wait "$1"; done
  wait "$1"
}
wait_for "$learner"
learner_code=$?
[ "$learner_code" -ne 0 ] && say "the learner failed (exit code $learner_code; see $RUN_DIR/learner.log)"
evaluator_done=0
if [ "$learner_code" -eq 0 ] && [ "$stopping" -eq 0 ]; then
  # The run is complete: the evaluator archives and evaluates the last version, then exits.
  say "the learner reached version $ITERATIONS; waiting for the evaluator"
  wait_for "$evaluator"
  evaluator_code=$?
  if [ "$stopping" -eq 0 ] && [ "$evaluator_code" -ne 0 ]; then
    say "the evaluator failed (exit code $evaluator_code; see $RUN_DIR/evaluator.log)"
    learner_code=$evaluator_code
  fi
  [ "$stopping" -eq 0 ] && evaluator_done=1
fi
# SIGTERM to the actors through Slurm (the srun step is the job's first, step 0): a SIGTERM
# to srun itself kills its tasks (SIGKILL). After 15 s srun ends what is left.
scancel --signal=TERM "${SLURM_JOB_ID:-0}.0" 2>/dev/null
kill -TERM "$evaluator" 2>/dev/null
for _ in $(seq 30); do kill -0 "$actors" 2>/dev/null || break; sleep 0.5; done
kill -TERM "$actors" 2>/dev/null
wait_for "$actors"
wait_for "$evaluator"
if [ -n "$server" ]; then
  kill -TERM "$server" 2>/dev/null
  wait_for "$server"
fi
if [ "$learner_code" -ne 0 ]; then
  say "a role failed (exit code $learner_code; see its log in $RUN_DIR): not requeued"
  exit "$learner_code"
fi
if [ "$evaluator_done" -eq 0 ]; then
  say "stopped before the run's end: requeueing the job; its next start resumes from $STATE"
  # On preemption Slurm requeues the job itself, and this call is refused: either way it is
  # requeued.
  scontrol requeue "$SLURM_JOB_ID" || true
  exit 0
fi
say "run $RUN done: $ITERATIONS versions"
