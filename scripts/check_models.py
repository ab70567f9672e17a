#!/usr/bin/env python3
"""Checks the committed model file against its note in models/README.md.

    /usr/bin/python3 scripts/check_models.py [--repo=.]

The repository keeps one model file, models/demo_policy.pt. Every version
of it stays in git's history, so a new one is committed only with the
recipe that makes it and a note saying so. This check fails unless:

  - git tracks no model file (.pt, .pt2, .onnx, .safetensors, .ckpt,
    .pth) other than models/demo_policy.pt;
  - the note in models/README.md ("Committed file" table) gives the
    file's size and SHA-256, and the SHA-256 of the recipe that made it
    (scripts/train_demo_policy.sh), as they are in the tree;
  - the note's count of the file's versions in the history is the
    history's (checked only in a clone with full history).
"""
import argparse
import hashlib
import os
import re
import subprocess
import sys

MODEL = "models/demo_policy.pt"
RECIPE = "scripts/train_demo_policy.sh"
README = "models/README.md"
MODEL_SUFFIXES = (".pt", ".pt2", ".onnx", ".safetensors", ".ckpt", ".pth")


def git(repo, *args):
    return subprocess.run(["git", "-C", repo, *args], check=True,
                          capture_output=True, text=True).stdout


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def note(readme_text):
    """The note's fields: {"model bytes", "model sha256", "recipe sha256",
    "versions"} as strings, from lines of the form `| key | value |`."""
    fields = {}
    for key in ("model bytes", "model sha256", "recipe sha256", "versions"):
        m = re.search(r"^\|\s*" + key + r"\s*\|\s*`?([0-9a-f,]+)`?\s*\|",
                      readme_text, re.MULTILINE)
        if m:
            fields[key] = m.group(1).replace(",", "")
    return fields


def problems(repo):
    out = []
    tracked = [p for p in git(repo, "ls-files").splitlines()
               if p.endswith(MODEL_SUFFIXES)]
    extra = sorted(set(tracked) - {MODEL})
    if extra:
        out.append(f"model files other than {MODEL} are committed: "
                   + ", ".join(extra))
    with open(os.path.join(repo, README), encoding="utf-8") as f:
        fields = note(f.read())
    model = os.path.join(repo, MODEL)
    want = {
        "model bytes": str(os.path.getsize(model)),
        "model sha256": sha256(model),
        "recipe sha256": sha256(os.path.join(repo, RECIPE)),
    }
    shallow = git(repo, "rev-parse", "--is-shallow-repository").strip()
    if shallow == "false":
        want["versions"] = git(repo, "rev-list", "--count", "HEAD", "--",
                               MODEL).strip()
    for key, value in want.items():
        if fields.get(key) != value:
            out.append(f"{README}: '{key}' is {fields.get(key, 'missing')}, "
                       f"the tree has {value}")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repo", default=os.path.join(os.path.dirname(__file__), ".."))
    found = problems(os.path.abspath(ap.parse_args().repo))
    for p in found:
        print("check_models:", p, file=sys.stderr)
    if found:
        print(f"check_models: a new {MODEL} needs its recipe ({RECIPE}) and "
              f"the note in {README} updated with it", file=sys.stderr)
        return 1
    print(f"check_models: {MODEL} matches its note and recipe")
    return 0


if __name__ == "__main__":
    sys.exit(main())
