#!/usr/bin/env python3
"""Checks every flag the shipped configuration passes to the project's
binaries against the binary's own --helpfull: the Kubernetes overlays
(rendered with `kubectl kustomize`) and docker-compose.yml (through
`docker-compose config`), so a renamed or removed flag fails here rather
than in a cluster.

  scripts/check_flags.py --build_dir=build
"""
import argparse
import os
import re
import shutil
import subprocess
import sys

import yaml

from project_binaries import BINARIES, binary, helpfull

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def known_flags(path):
    return {f.name for f in helpfull(path)}


def containers(docs):
    for d in docs:
        spec = (d or {}).get("spec", {}).get("template", {}).get("spec", {})
        for c in spec.get("containers", []):
            yield d["metadata"]["name"], c.get("command", []) + c.get("args", [])


def compose_commands():
    cfg = yaml.safe_load(subprocess.run(
        ["docker-compose", "-f", os.path.join(ROOT, "docker-compose.yml"),
         "-f", os.path.join(ROOT, "docker-compose.gpu.yml"), "config"],
        check=True, capture_output=True, text=True).stdout)
    for name, s in cfg["services"].items():
        yield f"compose:{name}", (s.get("entrypoint") or []) + (s.get("command") or [])
        test = (s.get("healthcheck") or {}).get("test") or []
        if test[:1] == ["CMD"]:
            yield f"compose:{name}:healthcheck", test[1:]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build_dir", default=os.path.join(ROOT, "build"))
    args = ap.parse_args()
    cache, argvs = {}, []
    if shutil.which("kubectl"):
        for overlay in ("cpu", "gpu"):
            text = subprocess.run(
                ["kubectl", "kustomize", os.path.join(ROOT, "deploy", "overlays",
                                                      overlay)],
                check=True, capture_output=True, text=True).stdout
            argvs += [(f"{overlay}:{n}", a)
                      for n, a in containers(yaml.safe_load_all(text))]
    if shutil.which("docker-compose"):
        argvs += list(compose_commands())
    errors, checked = [], 0
    for where, argv in argvs:
        if not argv:
            continue
        program = os.path.basename(argv[0])
        if program not in BINARIES:
            continue
        if program not in cache:
            cache[program] = known_flags(binary(program, args.build_dir))
        for a in argv[1:]:
            m = re.match(r"--([a-z0-9_]+)(=|$)", a)
            if not m:
                continue
            checked += 1
            if m.group(1) not in cache[program]:
                errors.append(f"{where}: {program} has no flag --{m.group(1)}")
    print(f"check_flags: {checked} flags in {len(argvs)} commands checked")
    if errors or checked == 0:
        sys.exit("\n".join(errors) or "check_flags: nothing to check")


if __name__ == "__main__":
    main()
