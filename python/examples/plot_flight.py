"""Fly the paper scenario and plot the paths, the speeds and the modes with matplotlib.

    pip install matplotlib
    python python/examples/plot_flight.py [--controller iapf-optimal] [--out flight.png]
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import swarmfield as sf  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="iapf-optimal", choices=sf.PRESETS)
    ap.add_argument("--out", default="flight.png")
    a = ap.parse_args()
    sc = sf.Scenario.paper()
    fl = sf.fly(sc, controller=a.controller)
    fig, (ax, ax_v) = plt.subplots(1, 2, figsize=(12, 5.5))
    for x, y, r in sc.obstacles:
        ax.add_patch(plt.Circle((x, y), r, color="0.3"))
        ax.add_patch(plt.Circle((x, y), sc.settings()["params"]["d0"], fill=False, ls=":",
                                color="0.6"))
    for i in range(sc.n):
        (line,) = ax.plot(fl.x[:, i, 0], fl.x[:, i, 1], label=f"UAV{i + 1}")
        escape = fl.mode[:, i] == sf.MODE_NAMES.index("escape")
        ax.plot(fl.x[escape, i, 0], fl.x[escape, i, 1], ".", ms=3, color=line.get_color())
        ax.plot(*sc.starts[i], "o", color=line.get_color())
        ax.plot(*sc.targets[i], "*", ms=12, color=line.get_color())
        ax_v.plot(fl.t, np.linalg.norm(fl.v[:, i], axis=1), color=line.get_color(),
                  label=f"UAV{i + 1}")
    ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal",
           title=f"{sc.name}: {a.controller}, {fl.metrics['outcome']}"
           + (f" in {fl.metrics['mission_time_s']:.2f} s" if fl.metrics["mission_time_s"] else ""))
    ax.legend(loc="upper left")
    ax_v.set(xlabel="t (s)", ylabel="speed (m/s)", title="speed (dots on the map: ESCAPE)")
    ax_v.legend()
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
