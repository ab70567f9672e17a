#!/usr/bin/env bash
# The main job: installs dependencies, builds, starts cache_service on
# 127.0.0.1, runs a scripted fleet session against it over gRPC (lookups,
# staging, commit on success, abort on failure), restarts the service to
# show that committed entries survive, and prints the results.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh >/dev/null
scripts/build.sh cache_service actioncache_cli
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
stop_service
PID=""
echo "== done; service log in $WORK/cache_service.log"
