"""Where the project's binaries are in a build folder, and what their
--helpfull says (for the scripts that run them: compose_native.py,
check_flags.py, flag_docs.py)."""
import os
import re
import shutil
import subprocess
from typing import List, NamedTuple, Optional

BINARIES = {"cache_service": "cache_service/cache_service",
            "policy_server": "server/policy_server",
            "fleet": "sim/fleet/fleet",
            "actioncache_cli": "client/actioncache_cli",
            "evaluate": "sim/experiment/evaluate",
            "trace_replay": "sim/eval/trace_replay",
            "train_policy": "sim/train/train_policy",
            "between_modes": "sim/train/between_modes"}


def binary(program: str, build_dir: str) -> Optional[str]:
    """The project's binary `program` under build_dir, or `program` on
    PATH for anything else; None when missing."""
    program = os.path.basename(program)
    if program in BINARIES:
        path = os.path.join(build_dir, BINARIES[program])
        return path if os.path.exists(path) else None
    return shutil.which(program)


class Flag(NamedTuple):
    name: str
    default: str  # as --helpfull prints it: strings in double quotes
    help: str
    source: str   # the "Flags from FILE:" heading it is listed under


_HEADING = re.compile(r"^  Flags from (.+):$")
_FLAG = re.compile(r"^--([A-Za-z0-9_]+) \((.*)\); default: (.*);$", re.DOTALL)


def parse_helpfull(text: str) -> List[Flag]:
    """The flags of an Abseil --helpfull text, in its order.

    Abseil prints each flag as `    --NAME (HELP); default: VALUE;`,
    wrapped at 80 columns with 6-space continuation lines (a continuation
    may itself start with `--`, so indentation decides), under
    `  Flags from FILE:` headings."""
    flags, source, current = [], None, None

    def finish():
        if current is None:
            return
        joined = " ".join(current)
        m = _FLAG.match(joined)
        if not m:
            raise ValueError(f"unparsed --helpfull entry: {joined!r}")
        default = m.group(3)
        # A flag changed from its default also shows "; currently: VALUE".
        default = re.sub(r"; currently: .*$", "", default, flags=re.DOTALL)
        flags.append(Flag(m.group(1), default, m.group(2), source))

    for line in text.splitlines():
        heading = _HEADING.match(line)
        if heading:
            finish()
            current, source = None, heading.group(1)
        elif source is not None and line.startswith("    --"):
            finish()
            current = [line.strip()]
        elif current is not None and line.startswith("      "):
            current.append(line.strip())
        else:
            finish()
            current = None
    finish()
    return flags


def helpfull(path: str) -> List[Flag]:
    """Runs `path --helpfull` (it exits non-zero by design) and parses it."""
    out = subprocess.run([path, "--helpfull"], capture_output=True, text=True)
    flags = parse_helpfull(out.stdout + "\n" + out.stderr)
    if not flags:
        raise RuntimeError(f"{path} --helpfull listed no flags "
                           f"(exit {out.returncode}): {out.stderr[-500:]}")
    return flags
