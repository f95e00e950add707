"""The report's figures: Figure 7 as stacked bars (ours beside the paper's, the success rate's
95 % Wilson interval as an error bar) and Figure 8 (open-loop L2 error per waypoint, clean and
perturbed, beside constant velocity)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # after use("Agg"): no display here
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from chauffeurnet.training.plots import save_figure
from experiments.paper_ablation.paper import (
    EPISODES_PER_SCENARIO,
    FIGURE7_LABELS,
    MODELS,
    PAPER_SCENARIOS,
    model_title,
)
from experiments.paper_ablation.tables import Figure7Entry

# One colour per kind of outcome; the success label differs per scenario (pass, recover, slow).
OUTCOME_COLOURS = {"success": "#4caf50", "collide": "#e53935", "stuck": "#fb8c00",
                   "other": "#9e9e9e"}
# Fixed per model, so that M2 looks the same in every report whichever models are in it; the
# markers tell apart lines that lie on top of each other.
MODEL_COLOURS = dict(zip(MODELS, ("tab:blue", "tab:orange", "tab:green", "tab:red",
                                  "tab:purple"), strict=True))
MODEL_MARKERS = dict(zip(MODELS, ("o", "^", "v", "D", "P"), strict=True))
WAYPOINTS = 10


def _stack(entry: Figure7Entry, ours: bool) -> list[tuple[str, float]]:
    """(outcome kind, percent) from the bottom of the bar up."""
    labels = FIGURE7_LABELS[entry.scenario]
    pct = entry.ours_pct if ours else entry.paper_pct
    kinds = [("success" if k == 0 else label, value)
             for k, (label, value) in enumerate(zip(labels, pct, strict=True))]
    if ours:
        kinds.append(("other", sum(entry.other_pct.values())))
    return kinds


def figure7_chart(entries: list[Figure7Entry], out_png: Path) -> Path:
    """One panel per scenario; per model a solid bar (ours) beside a hatched one (the paper),
    with the 95 % Wilson interval of the success rate at the top of its segment."""
    fig, axes = plt.subplots(1, len(PAPER_SCENARIOS), figsize=(15, 5), sharey=True)
    width = 0.4
    for ax, scenario in zip(axes, PAPER_SCENARIOS, strict=True):
        mine = [e for e in entries if e.scenario == scenario]
        for i, entry in enumerate(mine):
            for ours, x in ((True, i - width / 2), (False, i + width / 2)):
                if ours and entry.ours_pct is None:
                    ax.bar(x, 100, width, fill=False, edgecolor="lightgray", linestyle="--")
                    ax.text(x, 50, "no results", rotation=90, ha="center", va="center",
                            fontsize=8, color="dimgray")
                    continue
                stack = _stack(entry, ours)
                bottom = 0.0
                for kind, value in stack:
                    ax.bar(x, value, width, bottom=bottom, color=OUTCOME_COLOURS[kind],
                           hatch=None if ours else "//", edgecolor="white" if ours else "black",
                           alpha=1.0 if ours else 0.6, linewidth=0.6)
                    if value >= 10:  # smaller segments have no room for their number
                        ax.text(x, bottom + value / 2, f"{value:.0f}", ha="center",
                                va="center", fontsize=7,
                                bbox={"facecolor": "white", "alpha": 0.75, "lw": 0, "pad": 1})
                    bottom += value
                # The success segment is at the bottom, so its top is the success rate; the
                # other segments' edges are sums of rates, which have no interval of their own.
                success = stack[0][1]
                low, high = (entry.ours_ci_pct if ours else entry.paper_ci_pct)[0]
                ax.errorbar(x, success, yerr=[[success - low], [high - success]], fmt="none",
                            ecolor="black", elinewidth=1.2, capsize=4, capthick=1.2, zorder=5)
        ax.set_xticks(range(len(mine)), [model_title(e.model) for e in mine], fontsize=11)
        ax.set_xticks([i + s * width / 2 for i in range(len(mine)) for s in (-1, 1)],
                      [text for e in mine for text in (f"ours\nn={e.episodes}",
                                                       f"paper\nn={EPISODES_PER_SCENARIO}")],
                      minor=True, fontsize=7)
        ax.tick_params(axis="x", which="major", length=0, pad=22)
        ax.set_xlim(-0.6, len(mine) - 0.4)
        ax.set_title(f"{scenario} ({' / '.join(FIGURE7_LABELS[scenario])})")
        ax.set_ylim(0, 100)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("percent of episodes")
    names = {"success": "success (pass / recover / slow)", "collide": "collide",
             "stuck": "stuck", "other": "other (ours only: offroad, error)"}
    handles = [Patch(color=c, label=names[k]) for k, c in OUTCOME_COLOURS.items()]
    handles.append(Patch(facecolor="white", edgecolor="black", hatch="//",
                         label="hatched: the paper's Figure 7"))
    handles.append(Line2D([], [], color="black", marker="_", markersize=8, linewidth=1.2,
                          label="95 % Wilson interval of success"))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=9,
               frameon=False)
    fig.suptitle("Closed loop (Figure 7): ours beside the paper's, percent of the n episodes "
                 "of each scenario (the paper: 20 variations)")
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return save_figure(fig, out_png, dpi=120)


def figure8_plot(open_loop: Mapping[str, Mapping[str, Mapping[str, float]]],
                 out_png: Path) -> Path:
    """Mean L2 error of each waypoint in input pixels (metres on the right axis), one line per
    model, constant velocity dashed; clean validation data left, perturbed right."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    steps = list(range(WAYPOINTS))
    first = next(iter(open_loop.values()))
    # The raster's pixel size, from the same error in both units (0.4 m at the cpu preset).
    pixel_m = first["clean"]["model_l2_m_mean"] / first["clean"]["model_l2_px_mean"]
    for ax, split in zip(axes, ("clean", "perturbed"), strict=True):
        for model, metrics in open_loop.items():
            ax.plot(steps, [metrics[split][f"model_l2_px_w{w}"] for w in steps],
                    marker=MODEL_MARKERS[model], ms=4, color=MODEL_COLOURS[model],
                    label=model_title(model))
        # Constant velocity does not depend on the model: any run's validation split gives it.
        ax.plot(steps, [first[split][f"cv_l2_px_w{w}"] for w in steps], "--", color="black",
                marker="s", ms=3, label="constant velocity")
        ax.set_xticks(steps, [f"w{w}" for w in steps])
        ax.set_xlabel("waypoint (0.2 s apart; w9 is 2 s ahead)")
        ax.set_ylabel("mean L2 error [input pixels]")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        right = ax.secondary_yaxis("right", functions=(lambda px: px * pixel_m,
                                                       lambda m: m / pixel_m))
        right.set_ylabel("mean L2 error [m]")
        samples = first[split]["samples"]
        ax.set_title(f"{split} validation data ({samples} samples)")
        ax.legend(fontsize=9)
    fig.suptitle("Open loop (Figure 8): error of each predicted waypoint")
    fig.tight_layout()
    return save_figure(fig, out_png, dpi=120)
