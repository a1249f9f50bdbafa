"""Live widgets for the notebooks: a figure redrawn as the reader moves a slider.

:func:`explore` turns a plotting function into a small explorer -- one control per parameter
(a slider, a drop-down) above the figure, redrawn whenever a control is released -- where a
reader would explore a parameter: the slant and the 70 % threshold of chapter 2, the box of
chapter 3, the tolerance ``n`` of eq. 8.5, the classification threshold CT.

How an explorer behaves, and why:

* **The figure is an image widget, not captured output.** Each redraw renders the figure the
  plotting function returns to PNG (matplotlib's Agg) and puts it into an
  ``ipywidgets.Image``; the figure is then closed, so the inline backend does not show it a
  second time. No output is printed or displayed while a control moves, so the cell's only
  output is the widget itself, the same under ``pytest --nbval`` (which has no widget manager
  and would otherwise collect a captured figure as an extra output) as in JupyterLab.
* **The text is the same on every run.** The widget's ``text/plain`` form is
  :meth:`Explorer.__repr__`, the function's name and each control's value and range; nbval
  compares it and skips the widget-view data, whose model id is random. A widget cell
  therefore needs no ``nbval-ignore-output``.
* **In the static book** a widget needs a kernel, so a chapter tags the widget cell
  ``remove-output`` and shows beside it a static figure of a few parameter values, drawn by
  the same function (CONTRIBUTING.md, "Widgets").

>>> import matplotlib.pyplot as plt
>>> def line(slope=1.0):
...     fig, ax = plt.subplots()
...     ax.plot([0, 1], [0, slope])
...     return fig
>>> ex = explore(line, slope=(0.0, 2.0, 0.5))
>>> ex
explore(line): slope = 1.0 (0.0 to 2.0, step 0.5)
>>> ex.set(slope=2.0).values
{'slope': 2.0}
"""

from __future__ import annotations

import inspect
import io
from collections.abc import Callable, Mapping
from typing import Any

import ipywidgets as widgets
import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from recoglib.validation import positive

__all__ = ["Explorer", "explore", "render_png"]


def render_png(figure: Figure | Axes, dpi: float = 100.0) -> bytes:
    """The figure (or an axes' figure) as PNG bytes, rendered with Agg; the figure is then closed.

    Closing it keeps the inline backend of a notebook from showing the same figure again at
    the end of the cell.
    """
    fig = figure.figure if isinstance(figure, Axes) else figure
    if not isinstance(fig, Figure):
        raise ValueError(f"a plot function must return a matplotlib Figure or Axes, got {type(figure).__name__}")
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=positive("dpi", dpi), bbox_inches="tight")
    finally:
        plt.close(fig)
    return buf.getvalue()


def _control(name: str, spec: Any, default: Any) -> widgets.ValueWidget:
    """The widget for one control: a given widget as is, else ipywidgets' abbreviation of ``spec``."""
    if isinstance(spec, widgets.ValueWidget):
        widget = spec
    else:
        if isinstance(spec, tuple) and not (2 <= len(spec) <= 3 and all(isinstance(v, (int, float)) for v in spec)):
            raise ValueError(f"control {name!r}: a slider is (min, max) or (min, max, step) numbers, got {spec!r}")
        if isinstance(spec, tuple) and spec[0] >= spec[1]:
            raise ValueError(f"control {name!r}: the slider's min must be below its max, got {spec!r}")
        if isinstance(spec, (list, tuple)) and not spec:
            raise ValueError(f"control {name!r} has no options")
        widget = widgets.interactive.widget_from_abbrev(spec, default)
        if widget is None:
            raise ValueError(
                f"control {name!r}: give a widget, a (min, max[, step]) tuple or a list of options, got {spec!r}"
            )
    widget.description = widget.description or name
    if hasattr(widget, "continuous_update"):
        widget.continuous_update = False  # redraw when the slider is released, not at every pixel
    return widget


def _describe(name: str, widget: widgets.ValueWidget) -> str:
    value = widget.value
    if isinstance(widget, (widgets.FloatSlider, widgets.IntSlider)):
        return f"{name} = {value} ({widget.min} to {widget.max}, step {widget.step})"
    options = getattr(widget, "options", None)
    if options is not None:
        labels = [str(o[0] if isinstance(o, tuple) else o) for o in options]
        return f"{name} = {value!r} (one of {', '.join(labels)})"
    return f"{name} = {value!r}"


class Explorer(widgets.VBox):
    """Controls above a figure that :attr:`plot_fn` redraws when a control changes (see :func:`explore`).

    Attributes
    ----------
    plot_fn
        The plotting function: called with every control's value as a keyword argument, it
        returns a matplotlib ``Figure`` (or an ``Axes`` of one).
    controls
        Parameter name -> its widget, in the order given.
    image
        The ``ipywidgets.Image`` holding the current figure as PNG.
    message
        An ``ipywidgets.HTML`` that shows the error of a redraw that failed (empty otherwise).
    """

    def __init__(self, plot_fn: Callable[..., Figure | Axes], controls: Mapping[str, widgets.ValueWidget], dpi=100.0):
        self.plot_fn = plot_fn
        self.controls = dict(controls)
        self.dpi = positive("dpi", dpi)
        self.image = widgets.Image(format="png")
        self.message = widgets.HTML("")
        # the first figure is drawn here, so that a function that fails says so at once
        self.image.value = render_png(plot_fn(**self.values), self.dpi)
        super().__init__(children=[*self.controls.values(), self.message, self.image])
        for widget in self.controls.values():
            widget.observe(self.update, names="value")

    @property
    def values(self) -> dict[str, Any]:
        """The controls' current values, by parameter name."""
        return {name: widget.value for name, widget in self.controls.items()}

    def update(self, *_change) -> None:
        """Redraw the figure for the current values (the controls call this when they change).

        A redraw that fails leaves the last figure and shows the error in :attr:`message`.
        """
        try:
            self.image.value = render_png(self.plot_fn(**self.values), self.dpi)
        except Exception as err:  # shown to the reader; the widget stays usable
            self.message.value = f"<pre>{type(err).__name__}: {err}</pre>"
        else:
            self.message.value = ""

    def set(self, **values) -> Explorer:
        """Move controls to ``values`` (as a reader would) and return the explorer."""
        unknown = sorted(set(values) - set(self.controls))
        if unknown:
            raise ValueError(f"no control named {unknown}; the controls are {list(self.controls)}")
        for name, value in values.items():
            self.controls[name].value = value
        return self

    def _repr_mimebundle_(self, **kwargs):
        # ipywidgets cuts the text form at 110 characters; the explorer's is short enough whole
        bundle = super()._repr_mimebundle_(**kwargs)
        if bundle is not None:
            bundle["text/plain"] = repr(self)
        return bundle

    def __repr__(self) -> str:
        name = getattr(self.plot_fn, "__name__", None) or getattr(
            getattr(self.plot_fn, "func", None), "__name__", type(self.plot_fn).__name__
        )
        return f"explore({name}): " + "; ".join(_describe(n, w) for n, w in self.controls.items())


def explore(plot_fn: Callable[..., Figure | Axes], *, dpi: float = 100.0, **controls) -> Explorer:
    """An :class:`Explorer`: one control per keyword of ``controls`` above the figure ``plot_fn`` draws.

    Parameters
    ----------
    plot_fn
        Called as ``plot_fn(**values)`` with the value of every control, it returns a matplotlib
        ``Figure`` or ``Axes``. Bind its other arguments first (``functools.partial``).
    dpi
        Resolution of the figure's PNG.
    **controls
        Parameter name of ``plot_fn`` -> its control: ``(min, max)`` or ``(min, max, step)``
        gives a slider (integer if all three are integers), a list of options a drop-down, an
        ``ipywidgets`` value widget is used as it is. A slider starts at the parameter's
        default in ``plot_fn`` when it has one. Sliders redraw when released.

    Raises
    ------
    ValueError
        If ``plot_fn`` is not callable, no control is given, a control names no parameter of
        ``plot_fn``, a control cannot be made from its spec, or ``plot_fn`` returns no figure.
    """
    if not callable(plot_fn):
        raise ValueError(f"plot_fn must be callable, got {plot_fn!r}")
    if not controls:
        raise ValueError("explore needs at least one control, e.g. slant_deg=(0, 90, 10)")
    params = inspect.signature(plot_fn).parameters
    takes_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())
    unknown = [name for name in controls if name not in params and not takes_any]
    if unknown:
        raise ValueError(f"{unknown} are not parameters of {getattr(plot_fn, '__name__', plot_fn)!r}: {list(params)}")
    built = {}
    for name, spec in controls.items():
        default = params[name].default if name in params else inspect.Parameter.empty
        built[name] = _control(name, spec, default)
    return Explorer(plot_fn, built, dpi=dpi)
