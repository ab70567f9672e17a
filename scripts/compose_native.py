#!/usr/bin/env python3
"""Runs docker-compose.yml's services natively on 127.0.0.1, with the
commands, flags and ports the compose file gives them, read from
`docker-compose config` so the two cannot drift.

Each service's entrypoint + command becomes a process:
  - its binary comes from the build folder (cache_service, policy_server,
    fleet, actioncache_cli) or PATH (prometheus);
  - "SERVICE:PORT" (another service) and "0.0.0.0:PORT" (its own) become
    127.0.0.1 and the port the compose file publishes for it;
  - the container paths become local ones (/var/lib/actioncache -> a work
    folder, /opt/actioncache -> the repository, the Prometheus config ->
    a copy with the targets rewritten).
Services start in depends_on order, each waited for through its
healthcheck; the `fleet` service runs in the foreground (extra arguments
go to it). Where Prometheus runs (Debian's `prometheus`), the launcher
then asks it whether it scraped every cache_service target and at least
one policy_server target ("up" = 1) and fails if not; then everything
stops. Services whose binary is missing are skipped with a note.

  scripts/compose_native.py [--build_dir=build] [--work_dir=DIR]
      [--profile=replicas] [-- FLEET_ARGS...]
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
import urllib.request

import yaml

from project_binaries import binary

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def compose_config(profiles):
    args = ["docker-compose", "-f", os.path.join(ROOT, "docker-compose.yml")]
    for p in profiles:
        args += ["--profile", p]
    return yaml.safe_load(subprocess.run(args + ["config"], check=True,
                                         capture_output=True, text=True).stdout)


def published(services):
    """(service, container port) -> host port, from the `ports` entries."""
    out = {}
    for name, s in services.items():
        for p in s.get("ports", []):
            text = p if isinstance(p, str) else \
                f"{p.get('host_ip', '')}:{p['published']}:{p['target']}"
            parts = text.split("/")[0].split(":")
            out[(name, parts[-1])] = parts[-2]
    return out


def rewrite(arg, name, ports, paths):
    def other(m):
        key = (m.group(1), m.group(2))
        return f"127.0.0.1:{ports[key]}" if key in ports else m.group(0)

    arg = re.sub(r"0\.0\.0\.0:(\d+)",
                 lambda m: f"127.0.0.1:{ports.get((name, m.group(1)), m.group(1))}",
                 arg)
    arg = re.sub(r"\b([a-z][a-z0-9-]*):(\d+)\b", other, arg)
    # One pass, longest path first: a replacement is never rewritten again.
    pattern = "|".join(re.escape(p) for p in sorted(paths, key=len, reverse=True))
    return re.sub(pattern, lambda m: paths[m.group(0)], arg)


def order(services):
    """depends_on order, with `fleet` (the foreground job) last."""
    done, out = set(), []

    def visit(n):
        if n in done:
            return
        done.add(n)
        for d in services[n].get("depends_on", {}):
            visit(d)
        out.append(n)
    for n in services:
        visit(n)
    return [n for n in out if n != "fleet"] + [n for n in out if n == "fleet"]


def wait_healthy(s, name, ports, paths, build_dir, proc, limit_s=120):
    test = s.get("healthcheck", {}).get("test")
    if not test:
        return True
    cmd = [rewrite(a, name, ports, paths) for a in test[1:]]
    cmd[0] = binary(cmd[0], build_dir)
    for _ in range(int(limit_s)):
        if proc.poll() is not None:
            return False
        if subprocess.run(cmd, capture_output=True).returncode == 0:
            return True
        time.sleep(1)
    return False


def scraped(prometheus_port, limit_s=30):
    """Whether Prometheus has scraped the services: every cache_service
    target and one policy_server target up. Polls for up to limit_s."""
    url = f"http://127.0.0.1:{prometheus_port}/api/v1/query?query=up"
    for _ in range(int(limit_s)):
        try:
            with urllib.request.urlopen(url, timeout=5) as r:
                result = json.load(r)["data"]["result"]
        except (OSError, ValueError, KeyError):
            result = []
        up = {}
        for sample in result:
            job = sample["metric"].get("job")
            up.setdefault(job, []).append(sample["value"][1] == "1")
        if up.get("cache_service") and all(up["cache_service"]) and \
                any(up.get("policy_server", [])):
            print(f"compose_native: prometheus scraped {up}")
            return True
        time.sleep(1)
    return False


def prometheus_config(work, ports):
    with open(os.path.join(ROOT, "docker", "prometheus.yml")) as f:
        text = f.read()
    text = re.sub(r'"([a-z][a-z0-9-]*):(\d+)"',
                  lambda m: f'"127.0.0.1:{ports.get((m.group(1), m.group(2)), m.group(2))}"',
                  text)
    path = os.path.join(work, "prometheus.yml")
    with open(path, "w") as f:
        f.write(text)
    return path


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build_dir", default=os.path.join(ROOT, "build"))
    ap.add_argument("--work_dir", default="")
    ap.add_argument("--profile", action="append", default=[])
    ap.add_argument("fleet_args", nargs="*")
    args = ap.parse_args()
    services = {n: s for n, s in compose_config(args.profile)["services"].items()
                if not s.get("profiles")
                or set(s["profiles"]) & set(args.profile)}
    ports = published(services)
    work = args.work_dir or tempfile.mkdtemp(prefix="compose_native_")
    os.makedirs(os.path.join(work, "prometheus"), exist_ok=True)
    paths = {"/var/lib/actioncache": work, "/opt/actioncache": ROOT,
             "/etc/prometheus/prometheus.yml": prometheus_config(work, ports),
             "/prometheus": os.path.join(work, "prometheus")}
    procs, fleet_rc = [], 1
    try:
        for name in order(services):
            s = services[name]
            argv = list(s.get("entrypoint") or []) + list(s.get("command") or [])
            argv = [rewrite(a, name, ports, paths) for a in argv]
            exe = binary(argv[0], args.build_dir)
            if exe is None:
                print(f"compose_native: {name}: no '{argv[0]}' here, skipped")
                continue
            argv[0] = exe
            if name == "fleet":
                print("compose_native: fleet:", " ".join(argv + args.fleet_args))
                fleet_rc = subprocess.run(argv + args.fleet_args).returncode
                continue
            log = open(os.path.join(work, f"{name}.log"), "w")
            print(f"compose_native: {name}: {' '.join(argv)} (log {log.name})")
            proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                    cwd=work)
            procs.append((name, proc))
            if not wait_healthy(s, name, ports, paths, args.build_dir, proc):
                sys.exit(f"compose_native: {name} did not become healthy")
        if any(n == "prometheus" for n, _ in procs) and fleet_rc == 0:
            if not scraped(ports.get(("prometheus", "9090"), "9090")):
                print("compose_native: prometheus did not scrape the services")
                fleet_rc = 1
    finally:
        for name, proc in reversed(procs):
            proc.terminate()
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
    sys.exit(fleet_rc)


if __name__ == "__main__":
    main()
