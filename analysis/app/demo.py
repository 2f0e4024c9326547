"""``make demo``: reproduce the seed paper end to end.

Runs ``papers/scales_and_locomotion/run.py``: its figures (``papers/scales_and_locomotion/out``),
its checked claims (``papers/scales_and_locomotion/CLAIMS.md``) and a rerun recording of the
two example gaits, ``out/scales_and_locomotion.rrd`` (open it with
``rerun out/scales_and_locomotion.rrd``).
"""

import importlib.util
import sys
from pathlib import Path

__all__ = ["load_paper", "main"]

ROOT = Path(__file__).resolve().parents[2]


def load_paper(name):
    """Load ``papers/<name>/run.py`` as a module (the papers are scripts, not a package)."""
    path = ROOT / "papers" / name / "run.py"
    spec = importlib.util.spec_from_file_location(f"papers.{name}.run", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while executing
    spec.loader.exec_module(module)
    return module


def main():
    """Run the paper reproductions; returns a process exit code."""
    out = ROOT / "out"
    out.mkdir(exist_ok=True)
    seed = load_paper("scales_and_locomotion").main(
        ["--recording", str(out / "scales_and_locomotion.rrd")]
    )
    # The three-link study, coarse (out/three_link_scales/; `make paper` runs the full one).
    three = load_paper("three_link_scales").main(["--quick"])
    return max(seed, three)


if __name__ == "__main__":
    sys.exit(main())
