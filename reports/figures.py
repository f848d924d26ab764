"""Figures (PNG or SVG by the file suffix) with labelled axes and units."""

from __future__ import annotations


import numpy as np

from mmg.fileio import atomic_write


def pyplot():
    """matplotlib's pyplot on the file-only Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


_pyplot = pyplot


def save_figure(fig, path) -> None:
    """Save atomically: to a temporary file beside ``path``, then rename."""
    try:
        with atomic_write(path) as tmp:
            fig.savefig(tmp, dpi=120, bbox_inches="tight")
    finally:
        pyplot().close(fig)


def plot_trajectory(traj, path, measured=None, max_samples: int = 50) -> None:
    """Track (x/Lpp against y/Lpp) and heading against time; ``measured`` overlays a measured run.

    One turning run is drawn by :func:`reports.manoeuvre_plots.plot_turning` (approach frame, a measured run
    clipped at the end of the simulated turn); several samples as they are."""
    if traj.sizes["sample"] == 1 and traj.attrs.get("manoeuvre") == "turning":
        from reports.manoeuvre_plots import plot_turning

        plot_turning(traj, path, measured=measured)
        return
    plt = pyplot()
    L = float(traj.attrs["Lpp"])
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for i in range(min(traj.sizes["sample"], max_samples)):
        s = traj.isel(sample=i)
        ax1.plot(s.y / L, s.x / L, color="C0", lw=1.0, alpha=1.0 if traj.sizes["sample"] == 1 else 0.3)
        ax2.plot(s.time, np.rad2deg(s.psi), color="C0", lw=1.0, alpha=1.0 if traj.sizes["sample"] == 1 else 0.3)
    if measured is not None:
        Lm = float(measured.attrs["Lpp"])
        m = measured.isel(sample=0)
        ax1.plot(m.y / Lm, m.x / Lm, "k--", lw=1.2, label="measured")
        ax2.plot(m.time, np.rad2deg(m.psi), "k--", lw=1.2, label="measured")
        ax1.legend()
    ax1.set_xlabel("y / Lpp [-]")
    ax1.set_ylabel("x / Lpp [-]")
    ax1.set_aspect("equal", adjustable="datalim")
    ax1.grid(True, alpha=0.3)
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("heading psi [deg]")
    ax2.grid(True, alpha=0.3)
    fig.suptitle(f"{traj.attrs.get('ship', '')} {traj.attrs.get('manoeuvre', '')}")
    save_figure(fig, path)


def approach_frame(traj, sample: int = 0) -> dict[str, np.ndarray]:
    """One run in its approach frame, for overlays: time since execute [s], x/Lpp along and y/Lpp across
    the approach course from the execute position, heading change from the approach heading [deg].

    Simulated runs start there already; measured ones (MARIN) start before execute on a course of their own.
    """
    from mmg.indices import execute_time

    s = traj.isel(sample=sample)
    t = np.asarray(s["time"].values, dtype=float)
    t0 = float(execute_time(traj)[sample])
    x, y, psi = (np.asarray(s[k].values, dtype=float) for k in ("x", "y", "psi"))
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(psi)
    x0, y0, psi0 = (float(np.interp(t0, t[ok], v[ok])) for v in (x, y, psi))
    c, sn = np.cos(psi0), np.sin(psi0)
    L = float(traj.attrs["Lpp"])
    along = ((x - x0) * c + (y - y0) * sn) / L
    across = (-(x - x0) * sn + (y - y0) * c) / L
    keep = t >= t0
    return {"time_s": t[keep] - t0, "x_lpp": along[keep], "y_lpp": across[keep], "psi_deg": np.degrees(psi[keep] - psi0)}
