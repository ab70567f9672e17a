#!/usr/bin/env bash
# A tour of the two services: installs dependencies, builds, starts cache_service on
# 127.0.0.1, runs a scripted fleet session against it over gRPC (lookups,
# staging, commit on success, abort on failure), restarts the service to
# show that committed entries survive, then serves a TorchScript flow
# policy with policy_server on that cache and runs two episodes through
# it, printing each call's cache decision and timing breakdown.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh >/dev/null
scripts/build.sh cache_service actioncache_cli policy_server bench_policy
BUILD_DIR=${BUILD_DIR:-build}
BIN=$BUILD_DIR/cache_service/cache_service
CLI=$BUILD_DIR/client/actioncache_cli
WORK=$BUILD_DIR/demo
rm -rf "$WORK" && mkdir -p "$WORK"

PID=""
start_service() {
  rm -f "$WORK/port"
  "$BIN" --listen=127.0.0.1:0 --port_file="$WORK/port" \
    --db_path="$WORK/cache.db" >>"$WORK/cache_service.log" 2>&1 &
  PID=$!
  for _ in $(seq 100); do [ -s "$WORK/port" ] && break; sleep 0.1; done
  TARGET=127.0.0.1:$(cat "$WORK/port")
  "$CLI" --target="$TARGET" health >/dev/null
}
stop_service() { kill -TERM "$PID" && wait "$PID"; }
trap '[ -n "$PID" ] && kill "$PID" 2>/dev/null || true' EXIT

start_service
echo "== cache_service on $TARGET (database $WORK/cache.db)"
echo "== scripted fleet session: 3 tasks x 6 layouts, 80% of episodes succeed"
"$CLI" --target="$TARGET" session --session_episodes=80
echo
echo "== restart (SIGTERM, then recovery from SQLite)"
stop_service
start_service
"$CLI" --target="$TARGET" stats session

echo
echo "== policy_server: a TorchScript flow policy (H=50, A=6, N=10) using this cache"
"$BUILD_DIR/server/policy_server" --model="$BUILD_DIR/bench/bench_policy.pt" \
  --cache="$TARGET" --cache_namespace=demo --listen=127.0.0.1:0 \
  --port_file="$WORK/policy_port" >>"$WORK/policy_server.log" 2>&1 &
PPID_=$!
for _ in $(seq 300); do [ -s "$WORK/policy_port" ] && break; sleep 0.1; done
P="--policy_target=127.0.0.1:$(cat "$WORK/policy_port")"
"$CLI" $P policy-info
echo "-- two episodes over the same scenes: episode 1 misses and succeeds, so"
echo "   its chunks are committed and episode 2 hits, running 1 of 10 steps"
for ep in 1 2; do
  echo "-- episode $ep"
  "$CLI" $P start-episode "demo-$ep" arm-1 demo >/dev/null
  staged=()  # the steps whose answer said "staged": exactly these commit
  for step in 0 1 2; do
    out=$("$CLI" $P --robot=arm-1 --seed=$step predict "demo-$ep" $step)
    echo "$out"
    case "$out" in *staged*) staged+=("$step") ;; esac
  done
  "$CLI" $P end-episode "demo-$ep" arm-1 success "$(IFS=,; echo "${staged[*]}")"
done
kill -TERM "$PPID_" && wait "$PPID_"
stop_service
PID=""
echo "== done; logs in $WORK"

