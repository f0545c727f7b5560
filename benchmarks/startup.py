"""Start-up time of the command line and of `import shoulder_mj` beside `import numpy`
(issue 23): each command in a fresh interpreter, interleaved, wall time (best, median) and
CPU time (user + system, median: steadier than wall time on a shared machine) of --runs.

    python benchmarks/startup.py [--runs 7]
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import time

CLI = [sys.executable, "-m", "shoulder_mj.cli.main"]
CASES = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "python -c 'import numpy'": [sys.executable, "-c", "import numpy"],
    "python -c 'import shoulder_mj'": [sys.executable, "-c", "import shoulder_mj"],
    "shoulder-mj --help": [*CLI, "--help"],
    "shoulder-mj analyze --help": [*CLI, "analyze", "--help"],
    "shoulder-mj simulate --help": [*CLI, "simulate", "--help"],
}


def cpu_seconds() -> float:
    """User + system time of the finished child processes so far [s]."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7)
    runs = parser.parse_args().runs
    wall: dict[str, list[float]] = {name: [] for name in CASES}
    cpu: dict[str, list[float]] = {name: [] for name in CASES}
    for _ in range(runs):
        for name, command in CASES.items():
            start, start_cpu = time.perf_counter(), cpu_seconds()
            subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
            wall[name].append(time.perf_counter() - start)
            cpu[name].append(cpu_seconds() - start_cpu)
    numpy = "python -c 'import numpy'"
    print("| command | wall best [s] | wall median [s] | CPU median [s] | wall best / numpy | "
          "CPU / numpy |\n|---|---|---|---|---|---|")
    for name in CASES:
        print(f"| `{name}` | {min(wall[name]):.3f} | {statistics.median(wall[name]):.3f} | "
              f"{statistics.median(cpu[name]):.3f} | {min(wall[name]) / min(wall[numpy]):.2f} | "
              f"{statistics.median(cpu[name]) / statistics.median(cpu[numpy]):.2f} |")

if __name__ == "__main__":
    main()
