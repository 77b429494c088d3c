"""Compact PNG: figures rendered at a moderate resolution and stored as palette PNG.

A matplotlib figure holds few colours (lines, markers, a colour map of a few levels);
stored as 8-bit palette PNG (at most 256 colours, no dithering) it takes about a third of
the bytes of the full-colour file, with no visible change (fast octree quantisation:
smaller and twice as fast as median cut on these figures).  Pillow (a dependency of
matplotlib) does the quantisation; without it the PNG is kept as matplotlib wrote it.
"""

import io

#: resolution of the figures of the campaign report [dots per inch]: a 6.4-inch wide
#: figure is 576 px, the width it is shown at (two figures side by side on a laptop)
REPORT_DPI = 90

#: most colours of a palette PNG
PALETTE_COLOURS = 256


def compact_png(png, max_width=None):
    """``png`` (bytes) as a palette PNG, at most ``max_width`` pixels wide.

    Returns the compacted bytes, or the original when it is smaller and needs no
    scaling down.
    """
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - Pillow comes with matplotlib
        return png
    with Image.open(io.BytesIO(png)) as image:
        scaled = bool(max_width and image.width > max_width)
        if image.mode == "P" and not scaled:  # compact already (a stage's figure)
            return png
        image = image.convert("RGB")
        if scaled:
            height = round(image.height * max_width / image.width)
            image = image.resize((max_width, height), Image.Resampling.LANCZOS)
        palette = image.quantize(colors=PALETTE_COLOURS, method=Image.Quantize.FASTOCTREE,
                                 dither=Image.Dither.NONE)
        buffer = io.BytesIO()
        palette.save(buffer, format="PNG", optimize=True)
    compacted = buffer.getvalue()
    return compacted if scaled or len(compacted) < len(png) else png


def figure_png(figure, dpi=REPORT_DPI):
    """A matplotlib figure as compact PNG bytes (:func:`compact_png`) at ``dpi``."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi)
    return compact_png(buffer.getvalue())
