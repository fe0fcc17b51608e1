"""Render the report as one self-contained HTML file (matplotlib plots inlined as PNG).

No scripts, no external fonts, styles or images: the file opens offline, prints, and can
be attached to a paper's supplementary material as it is.
"""

from __future__ import annotations

import base64
import html
import io
import logging
from typing import Any

import numpy as np

from factory.report.types import ReportData
from factory.sim.statistics import roc_curve

logger = logging.getLogger(__name__)

_STYLE = """
body{font-family:DejaVu Sans,Helvetica,Arial,sans-serif;margin:2em auto;max-width:1100px;
color:#222;background:#fff}
h1{font-size:1.6em;margin-bottom:.2em}h2{font-size:1.2em;border-bottom:1px solid #ccc;
padding-bottom:.2em;margin-top:1.6em}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ddd;padding:.25em .6em;
text-align:right}th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}
.grid{display:flex;flex-wrap:wrap;gap:1em}.grid img{max-width:520px;width:100%}
.meta{color:#666}
"""


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.2, 3.4), dpi=100)
    return plt, fig, ax


def _png(plt, fig) -> str:
    buffer = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buffer, format="png", metadata={"Software": None})
    plt.close(fig)
    data = base64.b64encode(buffer.getvalue()).decode()
    return f'<img alt="plot" src="data:image/png;base64,{data}">'


def _empty(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="#888")
    ax.set_xticks([])
    ax.set_yticks([])


def _fmt(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.4g}"
    return html.escape(str(value))


def _table(rows: list[dict[str, Any]], columns: list[str]) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join(
        "<tr>" + "".join(f"<td>{_fmt(r.get(c))}</td>" for c in columns) + "</tr>" for r in rows
    )
    return f"<table><tr>{head}</tr>{body}</table>"


def _pairs(record: dict[str, Any]) -> str:
    rows = "".join(
        f"<tr><td>{html.escape(k)}</td><td>{_fmt(v)}</td></tr>"
        for k, v in record.items()
        if not isinstance(v, dict | list)
    )
    return f"<table>{rows}</table>"


def _bars(rows: list[dict[str, Any]], key: str, title: str) -> str:
    plt, fig, ax = _figure()
    if not rows:
        _empty(ax, "no data")
    else:
        labels = [str(r[key]) for r in rows]
        x = np.arange(len(rows))
        ssr = [r["ssr"] or 0.0 for r in rows]
        eps = [r["episode_success_rate"] or 0.0 for r in rows]
        ax.bar(x - 0.2, ssr, 0.4, label="grasp SSR")
        ax.bar(x + 0.2, eps, 0.4, label="episode success")
        crowded = len(rows) > 3  # long object names overlap unless slanted
        ax.set_xticks(x, labels, rotation=30 if crowded else 0, ha="right" if crowded else "center")
        ax.set_ylim(0, 1.05)
        ax.legend(fontsize=8)
    ax.set_title(title)
    return _png(plt, fig)


def _hist(values: list[tuple[np.ndarray, str]], xlabel: str, title: str) -> str:
    plt, fig, ax = _figure()
    shown = [(v, label) for v, label in values if v.size]
    if not shown:
        _empty(ax, "no data")
    for v, label in shown:
        ax.hist(v, bins=30, alpha=0.6, label=label)
    if shown:
        ax.set_xlabel(xlabel)
        ax.set_ylabel("grasps")
        ax.legend(fontsize=8)
    ax.set_title(title)
    return _png(plt, fig)


def _roc(data: ReportData) -> str:
    plt, fig, ax = _figure()
    auc = data.report["quality"]["energy_auc"]
    drawn = False
    for term, energy in data.energies.items():
        if len(energy) != len(data.success) or auc.get(term) is None:
            continue
        fpr, tpr = roc_curve(-energy, data.success)
        ax.plot(fpr, tpr, label=f"{term} (AUC {auc[term]:.2f})")
        drawn = True
    if drawn:
        ax.plot([0, 1], [0, 1], "--", color="#999", lw=1)
        ax.set_xlabel("false positive rate")
        ax.set_ylabel("true positive rate")
        ax.legend(fontsize=8)
    else:
        _empty(ax, "needs energies and both outcomes")
    ax.set_title("energy as a predictor of simulated success")
    return _png(plt, fig)


def _fvr(fvr: list[float]) -> str:
    plt, fig, ax = _figure()
    if fvr:
        ax.plot(np.arange(1, len(fvr) + 1), fvr, "o-")
        ax.set_xlabel("principal components")
        ax.set_ylabel("cumulative explained variance")
        ax.set_ylim(0, 1.05)
    else:
        _empty(ax, "needs two validated grasps")
    ax.set_title("diversity (FVR: lower first value = more diverse)")
    return _png(plt, fig)


def _joints(data: ReportData) -> str:
    plt, fig, ax = _figure()
    if data.joints.size:
        ax.boxplot(data.joints, showfliers=False)
        labels = list(data.joint_names) or [str(i) for i in range(data.joints.shape[1])]
        ax.set_xticks(np.arange(1, len(labels) + 1), labels, rotation=90, fontsize=7)
        ax.set_ylabel("rad")
    else:
        _empty(ax, "no validated grasps")
    ax.set_title("joint-angle spread of validated grasps")
    return _png(plt, fig)


def _episode_lengths(data: ReportData) -> str:
    plt, fig, ax = _figure()
    if data.episode_length_s.size:
        ok = data.episode_success
        ax.hist(
            [data.episode_length_s[ok], data.episode_length_s[~ok]],
            bins=20,
            stacked=True,
            label=["success", "failure"],
            color=["#3a8", "#d54"],
        )
        ax.set_xlabel("episode length (s)")
        ax.set_ylabel("episodes")
        ax.legend(fontsize=8)
    else:
        _empty(ax, "no episodes")
    ax.set_title("episode lengths")
    return _png(plt, fig)


def _timing(timing: dict[str, dict[str, Any]]) -> str:
    plt, fig, ax = _figure()
    if timing:
        stages = list(timing)
        ax.barh(stages, [timing[s]["wall_s"] or 0 for s in stages], color="#58c")
        ax.set_xlabel("wall time (s)")
        ax.invert_yaxis()
    else:
        _empty(ax, "no timing")
    ax.set_title("time per stage")
    return _png(plt, fig)


def render(data: ReportData) -> str:
    """Return the report as a complete HTML document."""
    r = data.report
    quality = {k: v for k, v in r["quality"].items() if not isinstance(v, dict | list)}
    quality["fvr (first component)"] = r["quality"]["fvr"][0] if r["quality"]["fvr"] else None
    timing_rows = [{"stage": s, **t} for s, t in r["timing"].items()]
    fail_rows = [
        {"reason": k or "(none)", "episodes": v} for k, v in r["episodes"]["fail_reasons"].items()
    ]
    dist_mm = data.contact_dist.mean(axis=1) * 1e3 if data.contact_dist.size else np.zeros(0)
    sections = [
        f"<h1>dexfactory report: {html.escape(r['pipeline'])}</h1>",
        f"<p class=meta>schema {html.escape(r['schema'])} · device {html.escape(r['device'])}</p>",
        "<h2>Counts</h2>",
        _pairs(r["counts"]),
        "<h2>Grasp quality</h2>",
        _pairs(quality),
        "<div class=grid>",
        _bars(r["per_object"], "object", "success per object"),
        _bars(r["per_scale"], "scale", "success per scale (m)"),
        _hist(
            [(data.penetration * 1e3, "hand-object"), (data.self_penetration * 1e3, "self")],
            "penetration (mm)",
            "penetration depth",
        ),
        _hist([(dist_mm, "mean over fingers")], "contact distance (mm)", "contact distance"),
        _roc(data),
        _fvr(r["quality"]["fvr"]),
        _joints(data),
        "</div>",
        "<h2>Per object</h2>",
        _table(
            r["per_object"],
            ["object", "grasps", "validated", "ssr", "episodes", "episode_success_rate"],
        ),
        "<h2>Per scale</h2>",
        _table(
            r["per_scale"],
            ["scale", "grasps", "validated", "ssr", "episodes", "episode_success_rate"],
        ),
        "<h2>Episodes</h2>",
        _pairs(r["episodes"]),
        _table(fail_rows, ["reason", "episodes"]) if fail_rows else "",
        "<div class=grid>",
        _episode_lengths(data),
        _timing(r["timing"]),
        "</div>",
        "<h2>Throughput</h2>",
        _table(timing_rows, ["stage", "wall_s", "items", "items_per_s"]),
        "<h2>Dataset</h2>",
        _pairs(r["dataset"]) if r["dataset"] else "<p>no export in this run</p>",
    ]
    body = "\n".join(sections)
    title = html.escape(f"dexfactory report: {r['pipeline']}")
    return (
        "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8>"
        f"<title>{title}</title><style>{_STYLE}</style></head>\n<body>\n{body}\n</body></html>\n"
    )
