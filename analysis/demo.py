"""``make demo``: a short tour of the seed swimmer (replaced by the paper reproduction)."""

import numpy as np

from systems import scaled_two_link


def main():
    """Print the seed swimmer's A+/A- table and drag patterns."""
    system = scaled_two_link()
    alpha = np.linspace(-1.5, 1.5, 7)[:, None]
    plus = system.body_velocity(alpha, np.ones_like(alpha))
    minus = -system.body_velocity(alpha, -np.ones_like(alpha))
    print("alpha    A+_x      A+_y      A+_th     A-_x      A-_y      A-_th    pattern(+) pattern(-)")
    for a, p, m in zip(alpha[:, 0], plus, minus, strict=True):
        sp = system.drag_pattern([a], [1.0])
        sm = system.drag_pattern([a], [-1.0])
        fmt = lambda s: "".join("R" if b else "S" for b in s)  # noqa: E731
        print(f"{a:+.2f} " + " ".join(f"{v:+.5f}" for v in (*p, *m)) + f"   {fmt(sp)}         {fmt(sm)}")


if __name__ == "__main__":
    main()
