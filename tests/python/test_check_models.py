"""scripts/check_models.py on small repositories made here: it passes a
model file that matches its note, and fails each way the note can lie."""
import hashlib
import os
import shutil
import subprocess
import sys

import pytest

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
CHECK = os.path.join(ROOT, "scripts", "check_models.py")


def git(repo, *args):
    subprocess.run(["git", "-C", repo, *args], check=True, capture_output=True)


def digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def write_note(repo, versions):
    model = os.path.join(repo, "models", "demo_policy.pt")
    recipe = os.path.join(repo, "scripts", "train_demo_policy.sh")
    with open(os.path.join(repo, "models", "README.md"), "w") as f:
        f.write("# The demo policy\n\n| what | value |\n|---|---|\n"
                f"| model bytes | {os.path.getsize(model):,} |\n"
                f"| model sha256 | `{digest(model)}` |\n"
                f"| recipe sha256 | `{digest(recipe)}` |\n"
                f"| versions | {versions} |\n")


def commit(repo, message):
    git(repo, "add", "-A")
    git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q",
        "-m", message)


def retrain(repo):
    """A new version of the model file in the tree."""
    with open(os.path.join(repo, "models", "demo_policy.pt"), "ab") as f:
        f.write(b"retrained")


def check(repo):
    return subprocess.run([sys.executable, CHECK, f"--repo={repo}"],
                          capture_output=True, text=True)


@pytest.fixture
def repo(tmp_path):
    r = str(tmp_path / "repo")
    os.makedirs(os.path.join(r, "models"))
    os.makedirs(os.path.join(r, "scripts"))
    git(str(tmp_path), "init", "-q", r)
    with open(os.path.join(r, "models", "demo_policy.pt"), "wb") as f:
        f.write(b"weights v1" * 100)
    shutil.copy(os.path.join(ROOT, "scripts", "train_demo_policy.sh"),
                os.path.join(r, "scripts"))
    write_note(r, 1)
    commit(r, "first")
    return r


def test_a_file_that_matches_its_note_passes(repo):
    r = check(repo)
    assert r.returncode == 0, r.stderr
    assert "matches its note" in r.stdout


def test_a_new_file_without_its_note_fails(repo):
    retrain(repo)
    commit(repo, "second version, note untouched")
    r = check(repo)
    assert r.returncode == 1
    assert "'model bytes'" in r.stderr and "'model sha256'" in r.stderr
    assert "'versions' is 1, the tree has 2" in r.stderr


def test_a_new_file_with_its_note_passes(repo):
    retrain(repo)
    write_note(repo, 2)
    commit(repo, "second version with its note")
    r = check(repo)
    assert r.returncode == 0, r.stderr


def test_a_changed_recipe_fails(repo):
    with open(os.path.join(repo, "scripts", "train_demo_policy.sh"), "a") as f:
        f.write("# another stage\n")
    r = check(repo)
    assert r.returncode == 1
    assert "'recipe sha256'" in r.stderr


def test_another_committed_model_file_fails(repo):
    with open(os.path.join(repo, "models", "mine.pt"), "wb") as f:
        f.write(b"x")
    commit(repo, "a second model")
    r = check(repo)
    assert r.returncode == 1
    assert "models/mine.pt" in r.stderr
