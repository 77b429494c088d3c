"""Figures of a fitted response surface, each written to a PNG file.

Figures are drawn on :class:`matplotlib.figure.Figure` objects rendered by the Agg
canvas, never through ``pyplot``: no global backend is switched, nothing is shown, and
each file is written atomically (:func:`bpmpipe.data.atomic.atomic_path`).  Every
function returns the path it wrote.

The files are palette PNG at :data:`DPI` (:mod:`bpmpipe.viz.png`): a one-panel figure is
576 px wide, the width the campaign report shows it at, and about 15 kB.  Responses in
Pa are drawn in engineering units (:data:`RESPONSE_AXIS_UNITS`: UCS in MPa, E in GPa).
"""

import io
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter
from scipy import stats

from bpmpipe.data.atomic import atomic_path
from bpmpipe.rsm.effects import (
    DEFAULT_SIGNIFICANCE,
    contour_data,
    critical_t,
    interaction_data,
    main_effect_data,
    standardized_effects,
    strongest_factors,
)
from bpmpipe.viz.png import compact_png

#: resolution of the PNG files (a 6.4-inch one-panel figure: 576 px, its size in the report)
DPI = 90

#: axis unit and scale from SI of the responses in Pa (the campaign report's
#: bpmpipe.campaign.report.DISPLAY_UNITS: stress in MPa, modulus in GPa)
RESPONSE_AXIS_UNITS = {"ucs": ("MPa", 1e-6), "young": ("GPa", 1e-9)}

#: most interaction panels drawn by :func:`interaction_plot`
MAX_INTERACTION_PANELS = 6

#: number of filled contour levels
CONTOUR_LEVELS = 15

#: |studentized residual| beyond which a run is flagged in the residual plots
OUTLIER_STUDENTIZED = 3.0


def pareto_chart(fit, path, significance=DEFAULT_SIGNIFICANCE):
    """Horizontal bars of |t| per term, largest on top, with the critical |t| line."""
    effects = standardized_effects(fit)
    figure, axes = _figure()
    positions = np.arange(len(effects))[::-1]
    axes.barh(positions, effects["abs_t"], color="tab:blue")
    axes.set_yticks(positions, effects.index)
    axes.axvline(critical_t(fit, significance), color="tab:red", linestyle="--",
                 label=f"t critical ({significance:g})")
    axes.set_xlabel("standardized effect |t|")
    axes.set_title(f"Pareto chart of effects: {fit.model.response}")
    axes.legend(loc="lower right")
    return _save(figure, path)


def main_effects_plot(fit, path, span=1.0):
    """Predicted response along each coded factor, the others at the centre."""
    data = main_effect_data(fit.model, span=span)
    figure, axes = _figure()
    for name, curve in data.groupby("factor", sort=False):
        axes.plot(curve["coded"], curve["mean"], label=name)
    axes.set_xlabel("coded factor level (others at centre)")
    _response_axis(axes.yaxis, fit.model.response)
    axes.set_title(f"Main effects: {fit.model.response}")
    axes.legend(fontsize="small")
    return _save(figure, path)


def interaction_plot(fit, path, pairs=None, span=1.0):
    """One panel per factor pair: response along the first factor at -1/+1 of the second.

    Parameters
    ----------
    pairs : sequence of (str, str), optional
        Factor pairs to draw.  Default: the interaction terms left in the model, by
        decreasing |t|, at most :data:`MAX_INTERACTION_PANELS`; if none is left, the
        two strongest factors.
    """
    model = fit.model
    if pairs is None:
        abs_t = np.abs(fit.coefficients["t"].to_numpy())
        order = np.argsort(-abs_t, kind="stable")
        pairs = [(model.factors[model.terms[j][0]], model.factors[model.terms[j][1]])
                 for j in order if len(model.terms[j]) == 2
                 and model.terms[j][0] != model.terms[j][1]][:MAX_INTERACTION_PANELS]
        pairs = pairs or [tuple(strongest_factors(fit, 2))]
    figure, axes_list = _figure(panels=len(pairs))
    for axes, (factor, other) in zip(axes_list, pairs, strict=True):
        data = interaction_data(model, factor, other, span=span)
        for level, curve in data.groupby("other_level"):
            axes.plot(curve["coded"], curve["mean"], label=f"{other} = {level:+g}")
        axes.set_xlabel(f"{factor} (coded)")
        _response_axis(axes.yaxis, model.response)
        axes.legend(fontsize="small")
    figure.suptitle(f"Interactions: {model.response}")
    return _save(figure, path)


def contour_plot(fit, path, factors=None, span=1.0):
    """Filled contours over two factors (default: the two strongest), others at centre.

    The design runs are overlaid at their coded values of the two factors.
    """
    x_factor, y_factor = factors if factors is not None else strongest_factors(fit, 2)
    x_levels, y_levels, mean = contour_data(fit.model, x_factor, y_factor, span=span)
    figure, axes = _figure()
    filled = axes.contourf(x_levels, y_levels, mean, levels=CONTOUR_LEVELS, cmap="viridis")
    axes.contour(x_levels, y_levels, mean, levels=CONTOUR_LEVELS, colors="k",
                 linewidths=0.4)
    figure.colorbar(filled, ax=axes, label=_response_label(fit.model.response),
                    format=_response_formatter(fit.model.response))
    axes.scatter(fit.coded[x_factor], fit.coded[y_factor], color="w", edgecolors="k",
                 s=18, label="runs")
    axes.set_xlim(-span, span)
    axes.set_ylim(-span, span)
    axes.set_xlabel(f"{x_factor} (coded)")
    axes.set_ylabel(f"{y_factor} (coded)")
    axes.set_title(f"{fit.model.response}, other factors at centre")
    return _save(figure, path)


def predicted_vs_actual_plot(fit, path):
    """Fitted against observed response (natural scale) with the 1:1 line."""
    observed = fit.diagnostics["observed"]
    fitted = fit.diagnostics["fitted"]
    figure, axes = _figure()
    axes.scatter(observed, fitted, color="tab:blue", s=18)
    limits = [min(observed.min(), fitted.min()), max(observed.max(), fitted.max())]
    axes.plot(limits, limits, color="k", linewidth=0.8)
    _response_axis(axes.xaxis, fit.model.response, "observed ")
    _response_axis(axes.yaxis, fit.model.response, "predicted ")
    axes.set_title(f"Predicted vs actual (R² = {fit.statistics['r_squared']:.3f})")
    return _save(figure, path)


def residual_plots(fit, path):
    """Studentized residuals against fitted values and table order, and a normal Q-Q plot."""
    diagnostics = fit.diagnostics
    studentized = diagnostics["studentized_residual"].to_numpy()
    figure, (versus_fitted, versus_order, qq) = _figure(panels=3)
    panels = ((versus_fitted, diagnostics["fitted"], None),
              (versus_order, np.arange(1, len(studentized) + 1), "run (table order)"))
    for axes, x, label in panels:
        axes.scatter(x, studentized, color="tab:blue", s=14)
        for level in (-OUTLIER_STUDENTIZED, 0.0, OUTLIER_STUDENTIZED):
            axes.axhline(level, color="k" if level == 0 else "tab:red", linewidth=0.8)
        if label is None:
            _response_axis(axes.xaxis, fit.model.response, "fitted ")
        else:
            axes.set_xlabel(label)
        axes.set_ylabel("studentized residual")
    (theoretical, ordered), (slope, intercept, _) = stats.probplot(studentized)
    qq.scatter(theoretical, ordered, color="tab:blue", s=14)
    qq.plot(theoretical, slope * theoretical + intercept, color="k", linewidth=0.8)
    qq.set_xlabel("normal quantile")
    qq.set_ylabel("studentized residual")
    qq.set_title(f"Shapiro-Wilk p = {fit.statistics['normality_p']:.3g}")
    figure.suptitle(f"Residuals: {fit.model.response}")
    return _save(figure, path)


def _figure(panels=None):
    """A figure with one axes (``panels=None``) or a row/grid of ``panels`` axes."""
    if panels is None:
        figure = Figure(figsize=(6.4, 4.8), layout="constrained")
        FigureCanvasAgg(figure)
        return figure, figure.add_subplot()
    columns = min(panels, 3)
    rows = -(-panels // columns)
    figure = Figure(figsize=(4.2 * columns, 3.6 * rows), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(rows, columns, squeeze=False).ravel()
    for unused in axes[panels:]:
        unused.set_visible(False)
    return figure, axes[:panels]


def _response_label(response, prefix=""):
    """Axis label of ``response`` with its unit: "observed ucs [MPa]"."""
    unit = RESPONSE_AXIS_UNITS.get(response)
    return f"{prefix}{response}" + (f" [{unit[0]}]" if unit else "")


def _response_formatter(response):
    """Tick labels of ``response`` (values in SI) in its axis unit; None for a ratio."""
    if response not in RESPONSE_AXIS_UNITS:
        return None
    scale = RESPONSE_AXIS_UNITS[response][1]
    return FuncFormatter(lambda value, _position: f"{value * scale:.4g}")


def _response_axis(axis, response, prefix=""):
    """Label ``axis`` (an x or y axis) with ``response`` and its unit, ticks scaled."""
    axis.set_label_text(_response_label(response, prefix))
    formatter = _response_formatter(response)
    if formatter is not None:
        axis.set_major_formatter(formatter)


def _save(figure, path):
    """Write ``figure`` to ``path`` as palette PNG (:func:`compact_png`), atomically;
    return the path."""
    path = Path(path)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI)
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(compact_png(buffer.getvalue()))
    return path
