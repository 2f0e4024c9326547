"""Start-up: what importing the packages and running ``finsler --help`` cost, side by side.

Run: ``.venv/bin/python benchmarks/bench_startup.py [rounds]`` (about 20 s). Each round runs
every command once in a fresh interpreter, interleaved, so that the machine's load falls on all
of them alike; the table gives the median of the rounds and the ratio to the reference
``python -c "import numpy, scipy"``.
"""

import statistics
import subprocess
import sys
import time

COMMANDS = {
    "python -c 'import numpy, scipy'  (reference)": ["-c", "import numpy, scipy"],
    "python -c 'import finsler'": ["-c", "import finsler"],
    "python -c 'import finsler, systems, analysis'": ["-c", "import finsler, systems, analysis"],
    "finsler --help": ["-m", "analysis.app.cli", "--help"],
    "python -c 'import analysis.optimal' (cvxpy not loaded)": ["-c", "import analysis.optimal"],
    "python -c 'import cvxpy'  (for scale)": ["-c", "import cvxpy"],
}


def _once(args):
    start = time.perf_counter()
    subprocess.run([sys.executable, *args], check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main(rounds=15):
    """Print the median start-up time of each command and its ratio to the reference."""
    times = {name: [] for name in COMMANDS}
    for _ in range(rounds):
        for name, args in COMMANDS.items():
            times[name].append(_once(args))
    reference = statistics.median(next(iter(times.values())))
    print(f"{rounds} interleaved rounds, median wall time of a fresh interpreter")
    print("| command | median [s] | ratio to reference |\n|---|---:|---:|")
    for name, values in times.items():
        median = statistics.median(values)
        print(f"| `{name}` | {median:.3f} | {median / reference:.2f} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 15)
