"""One picture of joint trajectories per motion kind (``m2l data synth --plot``)."""

from __future__ import annotations

from pathlib import Path

from m2l_l2m.data.kitml import iter_release

PLOTTED_JOINTS = ("LHx", "RHx", "LKx", "RKx", "LSx", "RSx", "LSy", "RSy", "LEx", "REx", "BTx", "BTz")


def plot_kinds(release: str | Path, out_dir: str | Path) -> list[Path]:
    """For the first motion of each kind in a synthetic release, plot key joints over time.

    :return: the PNG files written, one per kind (``<kind>.png``).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    seen: set[str] = set()
    written = []
    for record in iter_release(release):
        info = record.meta.get("synthetic", {})
        kind = info.get("kind")
        if kind is None or kind in seen:
            continue
        seen.add(kind)
        m = record.motion
        fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True, height_ratios=(3, 1))
        for name in PLOTTED_JOINTS:
            axes[0].plot(m.timesteps, m.joint_angles[:, m.joint_index(name)], label=name, lw=1.2)
        axes[0].set_ylabel("joint angle [rad]")
        axes[0].legend(ncol=6, fontsize=7, loc="upper right")
        if m.root_position is not None:
            axes[1].plot(m.timesteps, m.root_position - m.root_position[0], lw=1.2)
            axes[1].legend(["x", "y", "z"], fontsize=7, loc="upper right")
        axes[1].set_ylabel("root [mm]")
        axes[1].set_xlabel("time [s]")
        params = ", ".join(f"{k}={info[k]}" for k in ("side", "direction", "speed", "count") if info.get(k))
        caption = record.annotations[0] if record.annotations else "(no annotation)"
        fig.suptitle(f'{kind} ({params}) - motion {record.id}\n"{caption.strip()}"', fontsize=10)
        fig.tight_layout()
        path = out_dir / f"{kind}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        written.append(path)
    return sorted(written)
