"""Where the project's binaries are in a build folder (for the scripts
that run them: compose_native.py, check_flags.py)."""
import os
import shutil
from typing import Optional

BINARIES = {"cache_service": "cache_service/cache_service",
            "policy_server": "server/policy_server",
            "fleet": "sim/fleet/fleet",
            "actioncache_cli": "client/actioncache_cli"}


def binary(program: str, build_dir: str) -> Optional[str]:
    """The project's binary `program` under build_dir, or `program` on
    PATH for anything else; None when missing."""
    program = os.path.basename(program)
    if program in BINARIES:
        path = os.path.join(build_dir, BINARIES[program])
        return path if os.path.exists(path) else None
    return shutil.which(program)
