"""Starting the project's binaries on 127.0.0.1 for the Python tests."""
import os
import socket
import subprocess
import time


def start(args, log):
    """Starts a binary with its output in the file `log`."""
    return subprocess.Popen(args, stdout=open(log, "w"), stderr=subprocess.STDOUT)


def wait_for_port(path, proc, limit_s=30.0):
    """The port a server wrote to its --port_file, within limit_s."""
    for _ in range(int(limit_s / 0.05)):
        if os.path.exists(path) and open(path).read().strip():
            return int(open(path).read())
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    raise RuntimeError(f"no port in {path}")


def free_port():
    """A loopback port free now (for flags that take no port 0)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until_answering(client, limit_s=10.0):
    """Until a policy_server's GetPolicyInfo answers (its model is loaded)."""
    from actioncache.client import ActionCacheError
    for _ in range(int(limit_s / 0.1)):
        try:
            return client.policy_info()
        except ActionCacheError:
            time.sleep(0.1)
    raise RuntimeError("the policy server never answered")


def start_cache_service(build, d, *flags, name="cache"):
    """cache_service on a free loopback port with its SQLite file in `d`;
    returns (process, port)."""
    proc = start([f"{build}/cache_service/cache_service", "--listen=127.0.0.1:0",
                  f"--port_file={d}/{name}.port", f"--db_path={d}/{name}.db",
                  *flags], f"{d}/{name}.log")
    return proc, wait_for_port(f"{d}/{name}.port", proc)


def start_policy_server(build, d, *flags, name="policy"):
    """policy_server serving the Python test policy (tests/models) with a
    small key (d = 32, p = 0.25) on a free loopback port; `flags` add to
    or override those. Returns (process, "127.0.0.1:PORT")."""
    proc = start([f"{build}/server/policy_server",
                  f"--model={build}/tests/models/python_policy.pt",
                  "--key_dim=32", "--density=0.25", "--listen=127.0.0.1:0",
                  f"--port_file={d}/{name}.port", *flags], f"{d}/{name}.log")
    return proc, f"127.0.0.1:{wait_for_port(f'{d}/{name}.port', proc)}"
