#!/usr/bin/env python3
"""Training curve of a phasesync-train run as SVG (python3 standard library only).

Usage: plot_log.py runs/wfc/log.csv runs/wfc/training_curve.svg

Four panels against environment samples: mean reward per step (with the tracking terms),
mean episode length, how episodes end (fall, tracking-error termination, time-out),
and the PPO losses.
"""
import csv
import math
import sys

COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
          "#7f7f7f", "#bcbd22", "#17becf"]


def smooth(values, k=10):
    out, acc = [], []
    for v in values:
        acc.append(v)
        if len(acc) > k:
            acc.pop(0)
        finite = [a for a in acc if math.isfinite(a)]
        out.append(sum(finite) / len(finite) if finite else float("nan"))
    return out


def nice_ticks(lo, hi, n=5):
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi <= lo:
        return [lo]
    raw = (hi - lo) / max(n, 1)
    mag = 10 ** math.floor(math.log10(raw))
    step = min((m * mag for m in (1, 2, 5, 10) if m * mag >= raw), default=raw)
    t = math.ceil(lo / step) * step
    ticks = []
    while t <= hi + 1e-12 * abs(hi):
        ticks.append(t)
        t += step
    return ticks


def panel(x0, y0, w, h, xs, series, title, ylabel):
    parts = []
    ys_all = [v for _, ys, _ in series for v in ys if math.isfinite(v)]
    if not xs or not ys_all:
        return ""
    xlo, xhi = min(xs), max(xs)
    if xhi <= xlo:
        xhi = xlo + 1
    ylo, yhi = min(ys_all), max(ys_all)
    if yhi <= ylo:
        yhi = ylo + 1
    pad = 0.05 * (yhi - ylo)
    ylo, yhi = ylo - pad, yhi + pad

    def px(x):
        return x0 + (x - xlo) / (xhi - xlo) * w

    def py(y):
        return y0 + h - (y - ylo) / (yhi - ylo) * h

    parts.append(f'<rect x="{x0}" y="{y0}" width="{w}" height="{h}" fill="none" stroke="#000"/>')
    for t in nice_ticks(ylo, yhi):
        parts.append(f'<line x1="{x0}" y1="{py(t):.1f}" x2="{x0 + w}" y2="{py(t):.1f}" '
                     f'stroke="#e5e5e5"/>')
        parts.append(f'<text x="{x0 - 4}" y="{py(t) + 4:.1f}" font-size="10" '
                     f'text-anchor="end">{t:.4g}</text>')
    for t in nice_ticks(xlo, xhi):
        parts.append(f'<text x="{px(t):.1f}" y="{y0 + h + 14}" font-size="10" '
                     f'text-anchor="middle">{t / 1e6:.3g}M</text>')
    parts.append(f'<text x="{x0 + w / 2}" y="{y0 - 6}" font-size="12" text-anchor="middle" '
                 f'font-weight="bold">{title}</text>')
    parts.append(f'<text x="{x0 - 44}" y="{y0 + h / 2}" font-size="10" text-anchor="middle" '
                 f'transform="rotate(-90 {x0 - 44} {y0 + h / 2})">{ylabel}</text>')
    for i, (name, ys, color) in enumerate(series):
        pts = " ".join(f"{px(x):.1f},{py(y):.1f}" for x, y in zip(xs, ys) if math.isfinite(y))
        parts.append(f'<polyline points="{pts}" fill="none" stroke="{color}" stroke-width="1.5"/>')
        parts.append(f'<text x="{x0 + 6}" y="{y0 + 14 + 12 * i}" font-size="10" '
                     f'fill="{color}">{name}</text>')
    return "\n".join(parts)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    with open(sys.argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit("empty log")

    def col(name):
        out = []
        for r in rows:
            try:
                out.append(float(r[name]))
            except (KeyError, ValueError):
                out.append(float("nan"))
        return out

    xs = col("samples")
    tracking = [k for k in rows[0] if k.startswith("r_body") or k == "r_joint_tracking"]
    reward_series = [("mean reward / step", smooth(col("mean_reward")), COLORS[0])]
    reward_series += [(k[2:], smooth(col(k)), COLORS[1 + i]) for i, k in enumerate(tracking)]
    eplen = [v / 60.0 for v in col("episode_length")]
    panels = [
        (reward_series, "Reward", "per step"),
        ([("episode length (s)", smooth(eplen), COLORS[0])], "Episode length", "s"),
        ([("fall", smooth(col("fall_rate")), COLORS[3]),
          ("tracking-error termination", smooth(col("tracking_rate")), COLORS[1]),
          ("time-out (10 s)", smooth(col("timeout_rate")), COLORS[2])],
         "How episodes end (fraction)", ""),
        ([("policy loss", smooth(col("policy_loss")), COLORS[0]),
          ("value loss", smooth(col("value_loss")), COLORS[1])], "Losses", ""),
    ]
    w, h, W, H = 420, 220, 1060, 620
    body = []
    for i, (series, title, ylabel) in enumerate(panels):
        x0 = 70 + (i % 2) * (w + 90)
        y0 = 40 + (i // 2) * (h + 70)
        body.append(panel(x0, y0, w, h, xs, series, title, ylabel))
    last = rows[-1]
    body.append(f'<text x="{W / 2}" y="{H - 8}" font-size="11" text-anchor="middle">'
                f'environment samples; iteration {last["iteration"]}, '
                f'{float(last["wall_s"]) / 3600:.2f} h; curves smoothed over 10 iterations</text>')
    svg = (f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" '
           f'font-family="sans-serif"><rect width="100%" height="100%" fill="#fff"/>\n'
           + "\n".join(body) + "\n</svg>\n")
    with open(sys.argv[2], "w") as f:
        f.write(svg)


if __name__ == "__main__":
    main()
