"""docs/_static/ros2_bag_view.png: a run's ROS 2 bag drawn as a Foxglove layout of four Plot panels would show it.

Reads only the bag, with the MCAP project's own reader and ROS 2 decoder (as
Foxglove does), never the run's CSV logs or its Python objects:

    python docs/_scripts/ros2_view.py                      # a short simulate run, then its bag
    python docs/_scripts/ros2_view.py out/simulate/ros2_bag  # an existing run's bag

The panels and their message paths (what to type into Foxglove's or
PlotJuggler's plot):

1. /spft/wrench/operator.wrench.force.{x,y,z} (N): the push at the operator point;
2. /spft/pose.pose.position.{x,y,z} and /spft/pose/true.pose.position.z (m);
3. /spft/limbs.effort[0..5] (N): the six load cells;
4. /spft/intention.twist.linear.{x,y,z} (N): the push the intention holds.
"""

import argparse
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "docs" / "_static" / "ros2_bag_view.png"
# Foxglove's default series colours, in order.
COLOURS = ["#4e98e2", "#f5774d", "#f7df71", "#61cbff", "#b35ae1", "#7fc561"]


def read_bag(mcap_file: Path) -> dict:
    """topic -> (stamps (s), messages)."""
    topics: dict = {}
    with open(mcap_file, "rb") as f:
        for _, channel, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            if hasattr(msg, "header"):
                stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                topics.setdefault(channel.topic, ([], []))
                topics[channel.topic][0].append(stamp)
                topics[channel.topic][1].append(msg)
    return {k: (np.array(t), m) for k, (t, m) in topics.items()}


def _panel(ax, title, t, series, unit):
    for k, (label, values) in enumerate(series):
        ax.plot(t, values, lw=1.1, color=COLOURS[k % len(COLOURS)], label=label)
    ax.set_title(title, loc="left", fontsize=9, color="#e0e0e0")
    ax.set_ylabel(unit, color="#c0c0c0")
    ax.legend(loc="lower left", fontsize=7, ncol=3, facecolor="#2a2a33", labelcolor="#e0e0e0", edgecolor="none")
    ax.set_facecolor("#1f1f27")
    ax.grid(True, color="#3a3a46", lw=0.6)
    ax.tick_params(colors="#c0c0c0", labelsize=8)


def render(topics: dict, out: Path) -> Path:
    fig, axes = plt.subplots(2, 2, figsize=(12, 6.5), sharex=True, facecolor="#15151b")
    t, msgs = topics["/spft/wrench/operator"]
    force = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] for m in msgs])
    _panel(
        axes[0, 0], "/spft/wrench/operator.wrench.force", t, [(f".{c}", force[:, k]) for k, c in enumerate("xyz")], "N"
    )
    t, msgs = topics["/spft/pose"]
    pos = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in msgs])
    series = [(f".{c}", pos[:, k] - pos[0, k]) for k, c in enumerate("xyz")]
    _panel(axes[0, 1], "/spft/pose.pose.position (minus its first value)", t, series, "m")
    t, msgs = topics["/spft/limbs"]
    effort = np.array([m.effort for m in msgs])
    _panel(axes[1, 0], "/spft/limbs.effort", t, [(f"[{k}] {msgs[0].name[k]}", effort[:, k]) for k in range(6)], "N")
    t, msgs = topics["/spft/intention"]
    lin = np.array([[m.twist.linear.x, m.twist.linear.y, m.twist.linear.z] for m in msgs])
    _panel(axes[1, 1], "/spft/intention.twist.linear", t, [(f".{c}", lin[:, k]) for k, c in enumerate("xyz")], "N")
    for ax in axes[1]:
        ax.set_xlabel("stamp (s, simulation time)", color="#c0c0c0")
    fig.suptitle("a simulate run's ROS 2 bag, as Foxglove's Plot panels show it", color="#e0e0e0", fontsize=11)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90, facecolor=fig.get_facecolor())
    plt.close(fig)
    return out


def simulated_bag(folder: Path) -> Path:
    """A short run on the simulated station (design-data calibration): its bag folder."""
    sys.path.insert(0, str(ROOT))
    from spft_drake.alignment.calibration_first import design_calibrated
    from spft_drake.alignment.resolved_run import load_alignment_scenario
    from spft_drake.alignment.simulate import simulate

    scenario = design_calibrated(load_alignment_scenario(overrides="{max_alignment_time: 4.0}"), folder)
    return simulate(scenario, output_dir=folder / "out", record=False, progress=None).outputs["ros2_bag"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bag", nargs="?", help="a run's ros2_bag folder (default: run a short simulation)")
    parser.add_argument("-o", "--output", default=str(OUT), help="the PNG (default: %(default)s)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(args.bag) if args.bag else simulated_bag(Path(tmp))
        mcap_file = bag if bag.suffix == ".mcap" else bag / f"{bag.name}.mcap"
        print(f"wrote {render(read_bag(mcap_file), Path(args.output))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
