"""Shared helpers of the cosim package's tests: the repository, the `cosim` executable
the command line's side of each comparison runs, and checks that a test left nothing
behind (no worker process, no shared memory of its run)."""

import os
import subprocess
import uuid
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def cosim_exe() -> Path:
    """The `cosim` executable (`COSIM_EXE`, else the debug build in cargo's target
    directory, which `.ci/run` builds)."""
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    exe = Path(os.environ.get("COSIM_EXE", target / "debug" / "cosim"))
    if not exe.is_file():
        pytest.fail(f"{exe}: no cosim executable; build it with `cargo build --bin cosim` or set COSIM_EXE")
    return exe


def cli(*args, cwd=None, check=True):
    """Runs the cosim executable with `args`; its completed process."""
    env = dict(os.environ, IOX2_LOG_LEVEL="Error")
    done = subprocess.run(
        [str(cosim_exe()), *map(str, args)], cwd=cwd, env=env, capture_output=True, text=True, timeout=600
    )
    if check and done.returncode != 0:
        raise AssertionError(f"cosim {' '.join(map(str, args))} failed:\n{done.stderr}")
    return done


def run_id(name: str) -> str:
    """A run id of its own for each test (its shared memory's prefix)."""
    return f"py-{name}-{uuid.uuid4().hex[:8]}"


def leftovers(rid: str):
    """Shared-memory files and worker processes of run `rid` still present."""
    files = [p.name for p in Path("/dev/shm").iterdir() if rid in p.name]
    ps = subprocess.run(["ps", "-eo", "pid,args"], capture_output=True, text=True).stdout
    procs = [line for line in ps.splitlines() if "cosim._worker" in line and rid in line]
    # The run id reaches a worker through its environment, not its arguments: look there.
    for pid_dir in Path("/proc").iterdir():
        if not pid_dir.name.isdigit():
            continue
        try:
            env = (pid_dir / "environ").read_bytes()
        except OSError:
            continue
        if f"COSIM_RUN={rid}".encode() in env:
            procs.append(pid_dir.name)
    return files, procs


# The small study the tests run: the quick preset's arm and fuzzy PID, briefly.
SMALL = {
    "seed": 7,
    "study": {"duration": 0.3},
    "swarm": {"population": 6, "iterations": 2, "dynamic": {"min_population": 3, "max_population": 12}},
    "ensemble": {"workers": 2, "lanes": 4},
}
