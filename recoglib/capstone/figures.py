"""The capstone's figures (chapter 10): a look with its segmentation and labels, the wrist
sensor's force trace, the step rates, V4's answers with and without exploration, and the
segmented scene cloud in 3D."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from recoglib.capstone.episodes import LOSS_STAGES
from recoglib.capstone.reject_scores import REJECT_SCORES, best_category_ceiling, reject_score_curves
from recoglib.capstone.robot import operating_point
from recoglib.evaluation import UNKNOWN

__all__ = [
    "CATEGORY_COLOURS",
    "draw_accepted_intervals",
    "draw_best_by_object",
    "draw_force_trace",
    "draw_losses",
    "draw_reject_curves",
    "draw_reject_score_curves",
    "draw_threshold_spread",
    "draw_v4_elongation",
    "draw_v4_outcomes",
    "draw_view",
    "scene_cloud_figure",
]

#: One colour per category the chapter shows (taught and untaught), and grey for "unknown".
CATEGORY_COLOURS = {
    "ball": "#e41a1c",
    "bottle": "#377eb8",
    "box": "#4daf4a",
    "car": "#984ea3",
    "mug": "#ff7f00",
    "screwdriver": "#a65628",
    "toilet_paper": "#f781bf",
    "can": "#17becf",
    "citrus": "#bcbd22",
    UNKNOWN: "#7f7f7f",
}


def _colour(label: str) -> str:
    return CATEGORY_COLOURS.get(label, "#000000")


def draw_view(view, ax=None, what: str = "label", title: str = ""):
    """The look's camera image with every candidate's mask tinted by its category and a label:
    ``what="answer"`` the categoriser's best category and confidence (unknown if rejected),
    ``"label"`` what the robot believes after the look and who said so."""
    ax = ax or plt.subplots(figsize=(7, 5.2))[1]
    rgb = view.image.rgb.astype(float) / 255.0
    out = 0.55 * rgb
    for c in view.candidates:
        name = (UNKNOWN if c.answer.rejected else c.answer.best) if what == "answer" else c.label
        col = np.array([int(_colour(name)[i : i + 2], 16) / 255.0 for i in (1, 3, 5)])
        out[c.mask] = 0.45 * rgb[c.mask] + 0.55 * col
    ax.imshow(np.clip(out, 0, 1))
    for c in view.candidates:
        ys, xs = np.nonzero(c.mask)
        if what == "answer":
            text = f"{c.answer.best} {c.answer.confidence:.0f}" + (" (rejected)" if c.answer.rejected else "")
        else:
            text = f"{c.label} ({c.source})"
        ax.text(
            xs.mean(),
            ys.min() - 6,
            text,
            ha="center",
            va="bottom",
            fontsize=7,
            color="white",
            bbox={"facecolor": "black", "alpha": 0.6, "pad": 1.5, "edgecolor": "none"},
        )
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("image x (pixels)")
    ax.set_ylabel("image y (pixels)")
    return ax


def draw_force_trace(weighing, ax=None, title: str = ""):
    """The wrist sensor's load over the weighing grasp (tared, N), with its phases, the measuring
    window shaded red, the weight read and the true weight (``weighing``: a
    :class:`recoglib.sim.grasp.WeighResult`).

    The load is the magnitude of the tared force (N): the sensor turns with the hand, so the
    weight falls on whichever of its axes points down (the rig reads it along gravity in the
    sensor frame, which the trace does not store), and the magnitude shows it in every pose, with
    the hand's own contact forces beside it. The force axis spans the held part of the trace (from the lift to the
    end of the measuring window), with a margin: the contact spikes of the close, the lift and the
    placing back run off it, marked where they leave it."""
    ax = ax or plt.subplots(figsize=(7, 3))[1]
    tr = weighing.trace
    t = np.asarray(tr.time, dtype=float)
    f = np.linalg.norm(np.asarray(tr.wrench, dtype=float)[:, :3], axis=1)
    starts = dict(tr.phases)
    names = [n for n, _ in tr.phases]
    m0 = starts.get("measure", t[0])
    m1 = starts[names[names.index("measure") + 1]] if "measure" in names[:-1] else t[-1]
    ax.plot(t, f, lw=0.8, color="0.2", label="load on the wrist sensor (|tared force|)")
    ax.axvspan(m0, m1, color="tab:red", alpha=0.12, lw=0, label="measuring window")
    ref = [weighing.true_mass * 9.81] + ([weighing.mass * 9.81] if weighing.mass is not None else [])
    settled = f[(t >= starts.get("lift", t[0])) & (t <= m1)]
    lo = min(0.0, float(np.percentile(settled, 5)) if settled.size else 0.0, *ref)
    hi = max(float(np.percentile(settled, 95)) if settled.size else 0.0, *ref)
    pad = 0.25 * (hi - lo) + 0.5
    ax.set_ylim(lo - pad, hi + pad)
    off = (f > hi + pad) | (f < lo - pad)
    if off.any():
        ax.plot(t[off], np.clip(f[off], lo - pad, hi + pad), "v", ms=3, color="0.4", label="spike off the scale")
    for name, t0 in tr.phases:
        ax.axvline(t0, color="0.7", lw=0.6)
        ax.text(t0, hi + 0.9 * pad, name, rotation=90, va="top", fontsize=7, color="0.4")
    if weighing.mass is not None:
        ax.axhline(weighing.mass * 9.81, color="tab:red", lw=1, label=f"weight read: {1000 * weighing.mass:.0f} g")
    ax.axhline(
        weighing.true_mass * 9.81,
        color="tab:blue",
        lw=1,
        ls="--",
        label=f"true weight: {1000 * weighing.true_mass:.0f} g",
    )
    ax.set(xlabel="time from the tare (s)", ylabel="load, tared (N)", title=title)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return ax


def draw_reject_curves(curves: dict, points, target: float, ax=None):
    """The reject rule's trade-off (chapter 10): for every validation seed (``curves``: seed ->
    :func:`recoglib.capstone.reject_curve`), the share of taught candidates accepted and named
    right and of untaught candidates accepted, over the threshold (nats); the operating point of
    each seed (``points``: rows of ``RobotKnowledge.operating_points``) marked, and the ``target``
    (% of untaught accepted) dotted."""
    ax = ax or plt.subplots(figsize=(7, 3.6))[1]
    styles = ["-", "--", ":", "-."]
    for k, (seed, c) in enumerate(curves.items()):
        ls = styles[k % len(styles)]
        x = c["threshold (nats)"]
        ax.step(
            x,
            c["taught named right %"],
            where="post",
            color="tab:green",
            ls=ls,
            label=f"taught named right, seed {seed}",
        )
        ax.step(
            x, c["untaught accepted %"], where="post", color="tab:red", ls=ls, label=f"untaught accepted, seed {seed}"
        )
    for _, p in points.iterrows():
        ax.axvline(p["threshold (nats)"], color="0.3", lw=0.8)
        ax.annotate(
            f"seed {int(p['validation seed'])}: {p['threshold (nats)']:.1f} nats",
            (p["threshold (nats)"], 50),
            rotation=90,
            fontsize=7,
            ha="right",
            va="center",
        )
    ax.axhline(target, color="tab:red", lw=0.8, ls=":", label=f"target: at most {target:g} % untaught accepted")
    ax.set(xlabel="reject threshold on the integrated confidence C(x) (nats)", ylabel="validation candidates (%)")
    ax.set_ylim(-3, 103)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return ax


def draw_accepted_intervals(table, target: float, ax=None):
    """Untaught candidates accepted at the robot's threshold, one row of ``table`` each
    (:func:`recoglib.capstone.untaught_accepted`, with any rows added of the same columns): the
    rate (dot) and its exact interval (bar), its count beside it, and the ``target`` (% of
    untaught accepted at most) dotted."""
    ax = ax or plt.subplots(figsize=(7, 2.6))[1]
    y = np.arange(len(table))
    rate = table["accepted %"].to_numpy(float)
    err = np.vstack([rate - table["low %"].to_numpy(float), table["high %"].to_numpy(float) - rate])
    ax.errorbar(rate, y, xerr=err, fmt="o", color="tab:red", ecolor="0.35", capsize=3, label="accepted (95 % interval)")
    for yy, (k, n, hi) in enumerate(table[["accepted", "untaught candidates", "high %"]].to_numpy()):
        at = (float(hi), yy)
        ax.annotate(f"{int(k)} of {int(n)}", at, xytext=(4, 0), textcoords="offset points", va="center", fontsize=8)
    ax.axvline(target, color="tab:red", lw=0.8, ls=":", label=f"target: at most {target:g} %")
    ax.set_yticks(y, table["validation"])
    ax.invert_yaxis()
    ax.set_xlim(0, 100)
    ax.set(xlabel="untaught candidates accepted (%)")
    ax.legend(fontsize=7, loc="lower right")
    return ax


def draw_threshold_spread(table, target: float, axes=None):
    """The reject rule drawn anew (:func:`recoglib.capstone.threshold_spread`, one row per
    validation seed and one for all pooled): left, the threshold each chooses (nats), the robot's
    own (the first row's) dashed; right, at the robot's threshold, the taught candidates named
    right and the untaught ones accepted, with the ``target`` (% of untaught accepted at most)
    dotted. Two axes (``axes``, or a new figure)."""
    if axes is None:
        axes = plt.subplots(1, 2, figsize=(6.8, 3.0), layout="constrained")[1]
    left, right = axes
    x = np.arange(len(table))
    labels = [v.replace("seed ", "").replace("all seeds", "all") for v in table["validation"]]
    robot = float(table["threshold (nats)"].iloc[0])
    left.plot(x, table["threshold (nats)"], "o", color="tab:blue", label="chosen on the tables")
    left.axhline(robot, color="tab:blue", lw=0.8, ls="--", label=f"the robot's: {robot:.1f} nats")
    left.set(xlabel="validation seed", ylabel="threshold (nats)", ylim=(0, None))
    left.set_xticks(x, labels)
    left.legend(fontsize=7, loc="lower right")
    at = "at the robot's threshold: "
    right.plot(x, table[at + "taught named right %"], "s", color="tab:green", label="taught named right")
    right.plot(x, table[at + "untaught accepted %"], "o", color="tab:red", label="untaught accepted")
    right.axhline(target, color="tab:red", lw=0.8, ls=":", label=f"target: at most {target:g} % untaught")
    right.set(xlabel="validation seed", ylabel="at the robot's threshold (%)", ylim=(0, 100))
    right.set_xticks(x, labels)
    right.legend(fontsize=7, loc="upper right")
    return axes


def draw_reject_score_curves(scores_by_seed: dict, target: float, axes=None):
    """The reject scores compared (chapter 10, :mod:`recoglib.capstone.reject_scores`): one panel
    per validation seed (``scores_by_seed``: seed -> :func:`recoglib.capstone.candidate_scores`),
    the share of taught candidates named right over the share of untaught candidates accepted as
    the threshold falls, one line per score of :data:`~recoglib.capstone.REJECT_SCORES`, its
    operating point marked (at most ``target`` % of the untaught accepted, dotted); the ceiling of
    one look (the best category right) and of two looks dashed."""
    if axes is None:
        axes = plt.subplots(1, len(scores_by_seed), figsize=(6.8, 3.2), sharey=True, layout="constrained")[1]
    axes = np.atleast_1d(axes)
    if len(axes) != len(scores_by_seed):
        raise ValueError(f"axes must hold one panel per seed ({len(scores_by_seed)}), got {len(axes)}")
    styles = dict(zip(REJECT_SCORES, [("tab:blue", "-", 2.4), ("tab:orange", "--", 1.2), ("tab:green", "-", 1.2)]))
    styles["two looks summed"] = ("tab:purple", "-", 1.2)
    for ax, (seed, scores) in zip(axes, scores_by_seed.items()):
        for name, curve in reject_score_curves(scores).items():
            colour, ls, lw = styles[name]
            c = curve.iloc[::-1]  # threshold falling: both shares rise
            ax.plot(c["untaught accepted %"], c["taught named right %"], color=colour, ls=ls, lw=lw, label=name)
            p = operating_point(curve, target)
            ax.plot(p["untaught accepted %"], p["taught named right %"], "o", color=colour, ms=5 if lw > 2 else 3.5)
        one, two = best_category_ceiling(scores, "eq. 1 margin"), best_category_ceiling(scores, "two looks summed")
        ax.axhline(one, color="0.3", lw=0.8, ls="--", label="ceiling, one look")
        ax.axhline(two, color=styles["two looks summed"][0], lw=0.8, ls="--", label="ceiling, two looks")
        ax.axvline(target, color="black", lw=0.8, ls=":", label=f"target: {target:g} % untaught accepted")
        ax.set(
            title=f"validation seed {seed}",
            xlabel="untaught candidates accepted (%)",
            xlim=(-2, 102),
            ylim=(-2, 102),
        )
    axes[0].set_ylabel("taught candidates named right (%)")
    axes[-1].legend(fontsize=6.5, loc="lower right")
    return axes


def draw_best_by_object(on_tables, on_validation, ax=None):
    """Per taught category, each object's share of looks whose best category is right: the
    episodes' table objects (``on_tables``, filled dots) beside the validation objects the
    reject threshold is chosen on (``on_validation``, open squares, left of the tick), both tables
    of :func:`recoglib.capstone.best_category_by_object`, side by side in each category; a marker's
    area grows with its looks."""
    ax = ax or plt.subplots(figsize=(8, 3.6))[1]
    categories = sorted(set(on_tables["category"]) | set(on_validation["category"]))
    for table, dx, marker in ((on_tables, 0.06, "o"), (on_validation, -0.3, "s")):
        # the k-th object of a category 0.08 to the right of the one before, so none hides another
        k = table.groupby("category").cumcount().to_numpy()
        x = np.array([categories.index(c) for c in table["category"]], dtype=float) + dx + 0.08 * k
        colours = [CATEGORY_COLOURS.get(c, "grey") for c in table["category"]]
        filled = marker == "o"
        ax.scatter(
            x,
            table["best right %"],
            s=12 * table["looks"],
            marker=marker,
            facecolors=colours if filled else "none",
            edgecolors=colours,
            linewidths=1.2,
            alpha=0.8,
        )
    ax.set_xticks(range(len(categories)), categories)
    ax.set(xlabel="taught category", ylabel="looks with the best category right (%)", ylim=(-5, 105))
    handles = [
        plt.Line2D([], [], marker="o", ls="", color="0.4", label="table objects (the episodes')"),
        plt.Line2D([], [], marker="s", ls="", mfc="none", color="0.4", label="validation objects"),
    ]
    ax.legend(handles=handles, fontsize=8, loc="lower left")
    return ax


def draw_losses(losses, ax=None):
    """The requests by the stage at which they were lost (``losses``: :func:`recoglib.capstone.request_losses`),
    in the order of :data:`recoglib.capstone.LOSS_STAGES`, each bar split by failure code (a lost
    lift by the failed weighing grasp's own code too, ``losses["detail"]``), the requests served,
    and those no object on the table could serve."""
    ax = ax or plt.subplots(figsize=(7, 3.4))[1]
    order = ["served", *LOSS_STAGES, "none on the table"]
    details = losses["detail"] if "detail" in losses else [""] * len(losses)
    labels = [
        (c if isinstance(c, str) and c else "(none)") + (f": {d}" if isinstance(d, str) and d else "")
        for c, d in zip(losses["failure"], details)
    ]
    codes = sorted(set(labels))
    table = (
        losses.assign(code=labels)
        .groupby(["stage", "code"])
        .size()
        .unstack(fill_value=0)
        .reindex(index=order, columns=codes, fill_value=0)
    )
    left = np.zeros(len(order))
    for k, code in enumerate(codes):
        ax.barh(range(len(order)), table[code], left=left, color=f"C{k}", label=code)
        left += table[code].to_numpy()
    for y, n in enumerate(left):
        ax.text(n + 0.3, y, str(int(n)), va="center", fontsize=8)
    ax.set_yticks(range(len(order)), order)
    ax.invert_yaxis()
    ax.set(xlabel=f"requests (of {len(losses)})", ylabel="lost at")
    ax.legend(title="failure code", fontsize=7, title_fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    return ax


def draw_v4_outcomes(outcomes, ax=None):
    """V4's answers on the primitive-shaped object-looks (``outcomes``:
    :func:`recoglib.capstone.v4_outcomes`), per true shape: a pair of stacked bars, from the look
    alone and with the exploratory looks, each split into right, refused and wrong."""
    ax = ax or plt.subplots(figsize=(7, 3.2))[1]
    shapes = [s for s in dict.fromkeys(outcomes["shape"]) if s != "all"]
    colours = {"right": "#1b9e77", "refused": "#bdbdbd", "wrong": "#d95f02"}
    width = 0.38
    for k, (answer, hatch) in enumerate((("look alone", ""), ("with exploration", "//"))):
        rows = outcomes[outcomes["answer"] == answer].set_index("shape").reindex(shapes)
        x = np.arange(len(shapes)) + (k - 0.5) * width
        bottom = np.zeros(len(shapes))
        for part, col in colours.items():
            ax.bar(
                x,
                rows[part],
                width,
                bottom=bottom,
                color=col,
                hatch=hatch,
                edgecolor="white",
                label=f"{part}" if k == 0 else None,
            )
            bottom += rows[part].to_numpy()
        for xi, n, r in zip(x, bottom, rows["right"]):
            ax.text(xi, n + 0.5, f"{int(r)}/{int(n)}", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(np.arange(len(shapes)), shapes)
    ax.set(xlabel="true shape (left bar: the look alone; right, hatched: with exploration)", ylabel="object-looks")
    ax.legend(title="V4's answer", fontsize=7, title_fontsize=7, loc="upper left")
    top = outcomes.loc[outcomes["shape"] != "all", "object-looks"].max()
    ax.set_ylim(0, 1.18 * top)
    return ax


def draw_v4_elongation(sweep, by_object, axes, threshold: float = 0.7):
    """Two panels on ``axes``: left, V4's posteriors on the ideal ellipses of ``sweep``
    (:func:`recoglib.capstone.elongation_sweep`) over their elongation, with V4's decision
    ``threshold`` and the elongations of the citrus fruit of ``by_object`` shaded; right, the share of each
    primitive-shaped object's looks V4 named right (``by_object``: :func:`recoglib.capstone.v4_by_object`)
    over the object's elongation D1 / D2, one marker per object, by true shape, sized by its looks."""
    left, right = axes
    citrus = by_object.loc[by_object["category"] == "citrus", "elongation"]
    if len(citrus):
        left.axvspan(citrus.min(), citrus.max(), color="#fdd49e", alpha=0.6, label="the citrus fruit's D1 / D2")
    for shape, col in (("box", "#7570b3"), ("cylinder", "#1b9e77"), ("sphere", "#d95f02")):
        left.plot(sweep["elongation"], sweep[f"P({shape})"], "o-", color=col, ms=3, label=f"P({shape})")
    left.axhline(threshold, color="0.4", ls="--", lw=1, label=f"decision threshold {threshold:.0%}")
    left.set(xlabel="ellipse elongation (major / minor axis)", ylabel="V4 posterior", ylim=(-0.02, 1.02))
    left.set_title("ideal outlines", fontsize=9)
    left.legend(fontsize=7, loc="center left")
    markers = {"box": "s", "cylinder": "D", "sphere": "o"}
    colours = {"box": "#7570b3", "cylinder": "#1b9e77", "sphere": "#d95f02"}
    for shape, rows in by_object.groupby("shape"):
        citrus_rows = rows["category"] == "citrus"
        for part, face in ((rows[~citrus_rows], colours[shape]), (rows[citrus_rows], "white")):
            if part.empty:
                continue
            name = shape if face != "white" else "sphere (citrus)"
            right.scatter(
                part["elongation"],
                part["right %"],
                s=12 * part["object-looks"],
                marker=markers[shape],
                facecolor=face,
                edgecolor=colours[shape],
                label=name,
            )
    right.set(xlabel="object elongation D1 / D2", ylabel="object-looks named right (%)", ylim=(-5, 110))
    right.set_title("the episodes' objects (size: looks)", fontsize=9)
    right.legend(fontsize=7, loc="lower right")
    return axes


def scene_cloud_figure(view, title: str = ""):
    """A plotly 3D figure of the look's segmented clouds, one trace per candidate, coloured by
    what the robot believes it is (:func:`recoglib.plotting3d.cloud_figure`)."""
    from recoglib.plotting3d import cloud_figure

    clouds, colours = {}, {}
    for c in view.candidates:
        name = f"{c.index}: {c.label}"
        clouds[name] = c.points
        colours[name] = _colour(c.label)
    return cloud_figure(clouds, colours, title=title, max_points=400, marker_size=3.0)
