"""actioncache_cli against a real cache_service on 127.0.0.1: namespace
verbs, and ns-update changing only the settings its command line names.
Needs AC_BUILD_DIR (ctest sets it)."""
import os
import subprocess

import pytest

from local_services import free_port, start_cache_service

BUILD = os.environ.get("AC_BUILD_DIR", "")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
pytestmark = pytest.mark.skipif(not BUILD, reason="AC_BUILD_DIR not set")


@pytest.fixture(scope="module")
def cli(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    cache, port = start_cache_service(BUILD, d)
    try:
        target = f"--target=127.0.0.1:{port}"

        def run(*args):
            out = subprocess.run([f"{BUILD}/client/actioncache_cli", target, *args],
                                 capture_output=True, text=True, timeout=30)
            return out.returncode, out.stdout + out.stderr
        assert run("--wait_ms=10000", "health")[0] == 0
        yield run
    finally:
        cache.terminate()
        cache.wait(timeout=20)


def settings(run, name):
    code, out = run("ns-get", name)
    assert code == 0, out
    return out


def test_ns_update_changes_only_what_it_names(cli):
    assert cli("ns-create", "cli-ns", "--fingerprint=fp", "--key_dim=4",
               "--value_shape=2,3", "--capacity=50", "--t_hit=0.9",
               "--read_only")[0] == 0
    before = settings(cli, "cli-ns")
    assert "capacity=50 " in before and "t_hit=0.900 read_only=true" in before
    # Only the capacity, and to the flag's default value: read-only and
    # T_hit stay as they were.
    assert cli("ns-update", "cli-ns", "--capacity=3000")[0] == 0
    after = settings(cli, "cli-ns")
    assert after == before.replace("capacity=50 ", "capacity=3000 "), after
    assert cli("ns-update", "cli-ns", "--noread_only", "--t_hit=0.85")[0] == 0
    last = settings(cli, "cli-ns")
    assert last == after.replace("t_hit=0.900 read_only=true",
                                 "t_hit=0.850 read_only=false"), last


def test_a_bad_verb_fails_with_usage(cli):
    code, out = cli("no-such-verb")
    assert code == 1
    assert "INVALID_ARGUMENT: unknown command 'no-such-verb'" in out


def test_the_health_port_answers_without_tls_and_serves_nothing_else(tmp_path):
    certs = tmp_path / "certs"
    subprocess.run([os.path.join(ROOT, "scripts", "make_dev_certs.sh"), str(certs)],
                   check=True, capture_output=True)
    health = free_port()
    cache, port = start_cache_service(
        BUILD, tmp_path, f"--tls_cert={certs}/server.pem",
        f"--tls_key={certs}/server.key", f"--health_listen=127.0.0.1:{health}")
    try:

        def cli(target, *args):
            return subprocess.run(
                [f"{BUILD}/client/actioncache_cli", f"--target=127.0.0.1:{target}",
                 "--wait_ms=5000", "--timeout_ms=2000", *args],
                capture_output=True, text=True, timeout=30)
        # Plaintext on the health port: SERVING, for the named service too.
        ok = cli(health, "health", "actioncache.v1.CacheService")
        assert ok.returncode == 0 and "SERVING" in ok.stdout, ok.stderr
        # The main port speaks TLS only; the health port serves nothing else.
        assert cli(port, "--wait_ms=1000", "health").returncode != 0
        assert cli(port, f"--tls_ca={certs}/ca.pem", "health").returncode == 0
        other = cli(health, "ns-list")
        assert other.returncode == 1 and "UNIMPLEMENTED" in other.stderr, other.stderr
    finally:
        cache.terminate()
        cache.wait(timeout=20)
