"""Outputs of a calibration: ``calibrated.toml``, ``report.md``, the model-vs-target plot and the
JSON summary."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .calibrate import CalibrationResult, Evaluation, TargetOutcome
from .calibrate_targets import Target
from .config import DEFAULT_PRESET, config_to_dict, key_unit, load_config, toml_value

__all__ = ["plot_calibration", "summary", "write_config", "write_report"]


def _num(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)


def _shown(t: Target, o: TargetOutcome) -> Any:
    """What a person compares with the target: the number, or the verdict of a stable target."""
    if o.model is None:
        return None
    return bool(o.model <= 0.0) if t.is_stable else _num(o.model)


#: Largest log-space 1-σ whose factor e^σ is shown as a number (e^709 is near the float maximum).
_MAX_LOG_SIGMA = 700.0


def _factor(sigma_log: float) -> str:
    """" (×/÷ e^σ)" of a key fitted in log space ("" where there is none): a key the targets do
    not determine has a σ of thousands, whose e^σ overflowed (the report was a traceback)."""
    if not math.isfinite(sigma_log):
        return ""
    if sigma_log > _MAX_LOG_SIGMA:
        return f" (×/÷ > e^{_MAX_LOG_SIGMA:g}: undetermined)"
    return f" (×/÷ {math.exp(sigma_log):.3g})"


def _quantity_unit(quantity: str) -> str:
    """The unit of a target's quantity (``k[0][1]`` is k's; ``stable`` a verdict: "-")."""
    from .point import POINT_UNITS

    return POINT_UNITS.get(quantity.partition("[")[0], "-")


def summary(result: CalibrationResult, config_path: str | Path | None = None,
            extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``--json`` object: parameters, targets (source, quantity, value, before, after, met),
    cost before and after, the calibrated configuration's path, convergence, uncertainties."""
    targets = []
    for t, b, a in zip(result.targets, result.before.outcomes, result.after.outcomes, strict=True):
        entry = {
            "index": t.index, "source": t.source, "quantity": t.quantity, "value": t.value,
            "before": _shown(t, b), "after": _shown(t, a), "met": a.met, "met_before": b.met,
            "residual_before": b.residual, "residual_after": a.residual,
            "tolerance": t.tolerance, "load": t.load, "speed_rpm": t.speed, "mu": t.mu,
            "set": dict(t.overrides), "note": a.note, "note_before": b.note,
            "unit": _quantity_unit(t.quantity),
        }
        if t.is_stable:
            entry["lambda_max_before"] = _num(b.model)
            entry["lambda_max_after"] = _num(a.model)
        targets.append(entry)
    out = {
        "parameters": result.fitted,
        "start": result.start,
        "uncertainty": {k: _num(v) for k, v in result.sigma.items()},
        "uncertainty_log": {k: _num(v) for k, v in result.sigma_log.items()},
        "correlations": [[_num(v) for v in row] for row in np.asarray(result.correlations)],
        "at_bound": result.at_bound,
        "derived_before": result.derived_before,
        "derived_after": result.derived_after,
        "bounds": {f.key: [_num(f.lo), _num(f.hi)] for f in result.free},
        "targets": targets,
        "met_before": sum(o.met for o in result.before.outcomes),
        "met_after": sum(o.met for o in result.after.outcomes),
        "cost_before": result.before.cost,
        "cost_after": result.after.cost,
        "converged": result.converged,
        "message": result.message,
        "evaluations": result.evaluations,
        "point_solves": result.point_solves,
        "seconds": result.seconds,
        "config": None if config_path is None else str(config_path),
    }
    keys = {k: key_unit(k) for k in result.fitted}
    out["units"] = {"parameters": keys, "start": keys, "uncertainty": keys, "bounds": keys,
                    "uncertainty_log": "-", "targets": "SI: each target's own unit (targets[].unit)",
                    "lambda_max": "1/s", "cost_before": "-", "cost_after": "-", "seconds": "s"}
    if extra:
        out.update(extra)
    return out


def write_config(result: CalibrationResult, path: str | Path, preset: str | None = None,
                 config: str | None = None, overrides: tuple[str, ...] | list[str] = ()) -> Path:
    """Write ``calibrated.toml``: the base preset, every key that differs from it (the base
    ``--config`` and ``--set`` values and the fitted keys), loadable by ``--config``.

    The per-target ``set`` overrides of the targets file are observations' settings and are not
    written.
    """
    base_name = preset or _file_preset(config) or DEFAULT_PRESET
    base = config_to_dict(load_config(base_name))
    fitted = [f"{k}={v!r}" for k, v in result.fitted.items()]
    final = config_to_dict(load_config(preset, config, [*overrides, *fitted]))
    sections: dict[str, list[str]] = {}
    for key, value in final.items():
        if key in result.fitted or value != base[key]:
            section, _, name = key.partition(".")
            note = ""
            if key in result.fitted:
                unit = key_unit(key)
                note = (f"  # fitted; start {result.start[key]:.6g}, 1-sigma {result.sigma[key]:.3g} {unit}"
                        .rstrip())
                if result.at_bound.get(key):
                    note += f" (at the {result.at_bound[key]} bound)"
            sections.setdefault(section, []).append(f"{name} = {toml_value(value)}{note}")
    lines = ["# Calibrated configuration written by `wlbfmu calibrate`; load with --config.",
             f"# Fit: cost {result.before.cost:.4g} -> {result.after.cost:.4g}, "
             f"{'converged' if result.converged else 'NOT converged'} ({result.message}).",
             f'preset = "{base_name}"', ""]
    for section, rows in sections.items():
        lines += [f"[{section}]", *rows, ""]
    path = Path(path)
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


def _file_preset(config: str | None) -> str | None:
    if config is None:
        return None
    import tomllib

    with open(config, "rb") as fh:
        value = tomllib.load(fh).get("preset")
    return value if isinstance(value, str) else None


def _fmt(x: Any, spec: str = ".4g") -> str:
    if x is None:
        return "n/a"
    if isinstance(x, bool):
        return "stable" if x else "unstable"
    if isinstance(x, float) and not math.isfinite(x):
        return "n/a"
    return format(x, spec)


def _model_text(t: Target, o: TargetOutcome) -> str:
    if o.model is None:
        return f"— ({o.note})"
    if t.is_stable:
        return f"{_fmt(o.model <= 0.0)} (λ_max {o.model:.4g} 1/s)"
    return _fmt(o.model) + (f" ({o.note})" if o.note else "")


def write_report(result: CalibrationResult, path: str | Path, title: str = "Calibration",
                 command: str = "") -> Path:
    """Write ``report.md``: before/after per target, fitted values with uncertainty,
    correlations, cost and the optimiser's message."""
    lines = [f"# {title}", ""]
    if command:
        lines += ["Command:", "", f"    {command}", ""]
    lines += [
        f"- cost (½ Σ r²): {result.before.cost:.4g} before, {result.after.cost:.4g} after",
        f"- targets met: {sum(o.met for o in result.before.outcomes)} before, "
        f"{sum(o.met for o in result.after.outcomes)} after, of {len(result.targets)}",
        f"- optimiser: {'converged' if result.converged else 'NOT converged'} ({result.message}); "
        f"{result.nfev} trial points, {result.evaluations} parameter vectors, "
        f"{result.point_solves} point solves, {result.seconds:.0f} s",
        "",
        "Residual: ln(model/value)/ln(1 + tolerance) (met when |r| ≤ 1); for a stable target",
        "asinh(x/tolerance)/asinh(1) with x the part of λ_max [1/s] on the wrong side of zero (met",
        "when the sign of λ_max agrees). A point that did not converge scores 10 and is marked.",
        "",
        "## Fitted values",
        "",
        "| key | start | fitted | 1-σ | bounds | note |",
        "|---|---|---|---|---|---|",
    ]
    for f in result.free:
        unit = key_unit(f.key)
        sig = result.sigma[f.key]
        extra = _factor(result.sigma_log.get(f.key, math.nan))
        lines.append(f"| `{f.key}` [{unit}] | {result.start[f.key]:.4g} | {result.fitted[f.key]:.4g} | "
                     f"{_fmt(sig, '.3g')}{extra} | {_fmt(f.lo)} – {_fmt(f.hi)} | "
                     f"{('at the ' + result.at_bound[f.key] + ' bound') if result.at_bound[f.key] else ''} |")
    if result.derived_after:
        lines += ["", "Greenwood–Williamson groups (σ = surface.roughness, β = asperity radius, "
                  "D = asperity density):", ""]
        ranges = {"sigma_beta_D": (0.03, 0.05), "sigma_over_beta": (0.01, 0.1)}
        for name, after in result.derived_after.items():
            rng = ranges.get(name)
            flag = ""
            if rng is not None:
                flag = (f" (typical {rng[0]:g}–{rng[1]:g}" +
                        ("" if rng[0] <= after <= rng[1] else ": OUTSIDE") + ")")
            lines.append(f"- {name}: {result.derived_before.get(name, math.nan):.4g} before, "
                         f"{after:.4g} after{flag}")
    lines += ["", "Uncertainty: linearised, (JᵀJ)⁻¹ s² with s² the residual variance of the targets "
              "that could be evaluated; it says how well the targets pin each value down, "
              "not how right the model is.", "", "## Correlations", ""]
    keys = [f.key for f in result.free]
    lines.append("| | " + " | ".join(f"`{k}`" for k in keys) + " |")
    lines.append("|---|" + "---|" * len(keys))
    for k, row in zip(keys, np.asarray(result.correlations), strict=True):
        lines.append(f"| `{k}` | " + " | ".join(_fmt(float(v), '.2f') for v in row) + " |")
    lines += ["", "## Targets", "",
              "| # | source | quantity | value | before | after | r before | r after | met |",
              "|---|---|---|---|---|---|---|---|---|"]
    for t, b, a in zip(result.targets, result.before.outcomes, result.after.outcomes, strict=True):
        value = _fmt(t.value) if not t.is_stable else _fmt(bool(t.value))
        lines.append(f"| {t.index} | {t.source} | {t.label} | {value} | {_model_text(t, b)} | "
                     f"{_model_text(t, a)} | {b.residual:+.2f} | {a.residual:+.2f} | "
                     f"{'yes' if a.met else 'no'} |")
    path = Path(path)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _ratios(result: CalibrationResult, ev: Evaluation) -> list[float]:
    return [(o.model / t.value) if (o.model is not None and not t.is_stable and o.model > 0) else math.nan
            for t, o in zip(result.targets, ev.outcomes, strict=True)]


def _tick(t: Target) -> str:
    """A short axis label: index, source (truncated) and quantity."""
    source = t.source if len(t.source) <= 44 else t.source[:43] + "…"
    return f"{t.index}: {source}"


def plot_calibration(result: CalibrationResult, path: str | Path) -> Path:
    """Model vs target: value targets as model/value (log scale, tolerance band), stable targets
    as λ_max [1/s] (symmetric log scale) with the verdict wanted, before and after."""
    from matplotlib.figure import Figure

    values = [i for i, t in enumerate(result.targets) if not t.is_stable]
    stables = [i for i, t in enumerate(result.targets) if t.is_stable]
    panels = [p for p in (values, stables) if p]
    fig = Figure(figsize=(9, 1.5 + 0.22 * (len(values) + len(stables)) + 1.5 * len(panels)))
    axs = fig.subplots(len(panels), 1, squeeze=False,
                       gridspec_kw={"height_ratios": [max(len(p), 1) for p in panels]})[:, 0]
    ai = 0
    if values:
        ax = axs[ai]
        ai += 1
        y = np.arange(len(values))
        rb, ra = _ratios(result, result.before), _ratios(result, result.after)
        tol = [result.targets[i].tolerance for i in values]
        ax.barh(y, [math.log10(1 + t) * 2 for t in tol], left=[-math.log10(1 + t) for t in tol],
                color="0.85", label="tolerance")
        ax.plot([math.log10(rb[i]) for i in values], y, "o", mfc="none", color="tab:red", label="before")
        ax.plot([math.log10(ra[i]) for i in values], y, "o", color="tab:blue", label="after")
        for i_row, i in enumerate(values):
            if result.after.outcomes[i].model is None:
                ax.plot(0, i_row, "x", color="magenta", ms=9, mew=2)
        ax.axvline(0, color="k", lw=0.8)
        ax.set_yticks(y, [_tick(result.targets[i]) for i in values], fontsize=6)
        ax.set_xlabel("log10(model / target)")
        ax.invert_yaxis()
        ax.legend(fontsize=7, loc="best")
        ax.set_title("value targets (x: did not converge)", fontsize=9)
    if stables:
        ax = axs[ai]
        y = np.arange(len(stables))
        for ev, style, label in ((result.before, {"mfc": "none", "color": "tab:red"}, "before"),
                                 (result.after, {"color": "tab:blue"}, "after")):
            lam = [math.nan if ev.outcomes[i].model is None else ev.outcomes[i].model for i in stables]
            ax.plot(lam, y, "o", label=label, **style)
        for i_row, i in enumerate(stables):
            want = "want stable" if result.targets[i].value else "want unstable"
            ax.annotate(want, (0, i_row), fontsize=6, xytext=(3, -2), textcoords="offset points")
        ax.axvline(0, color="k", lw=0.8)
        ax.set_xscale("symlog", linthresh=10.0)
        ax.set_yticks(y, [_tick(result.targets[i]) for i in stables], fontsize=6)
        ax.set_xlabel("λ_max [1/s] (> 0 unstable)")
        ax.invert_yaxis()
        ax.legend(fontsize=7, loc="best")
        ax.set_title("stable/unstable targets", fontsize=9)
    fig.subplots_adjust(left=0.38, right=0.95, top=0.94, bottom=0.08, hspace=0.5)
    path = Path(path)
    fig.savefig(path, dpi=120)
    return path
