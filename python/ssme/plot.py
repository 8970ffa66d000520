"""The paper's figures with matplotlib (docs/python.md): the SSME_h curves of Fig. 4, the error-map
grids of Fig. 5 and Table 2. Figures are drawn on matplotlib's Agg canvas without pyplot, so
importing this module changes no global backend; each is saved as PNG, PDF and SVG.

The ranking, the order of entries and regions, the rounding and the bold best values are the
reports' (reports/leaderboard.h, reports/tables.h), taken from the C++ library.
"""

import math
import pathlib

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from . import _ssme
from ._data import _texts, leaderboard, table2

FORMATS = ("png", "pdf", "svg")

__all__ = ["FORMATS", "error_map_grid", "save_figure", "ssme_curves", "table2", "table2_figure"]


def save_figure(figure, out, formats=FORMATS):
    """Writes `figure` as out.<format> for each format (a suffix of `out` among them is dropped);
    returns the paths written."""
    out = pathlib.Path(out)
    if out.suffix.lstrip(".") in FORMATS:
        out = out.with_suffix("")
    out.parent.mkdir(parents=True, exist_ok=True)
    if figure.canvas is None or not isinstance(figure.canvas, FigureCanvasAgg):
        FigureCanvasAgg(figure)
    paths = []
    for fmt in formats:
        if fmt not in FORMATS:
            raise ValueError(f"formats: expected some of {FORMATS}, got {fmt!r}")
        path = out.with_name(f"{out.name}.{fmt}")
        figure.savefig(path, format=fmt, dpi=150, bbox_inches="tight")
        paths.append(path)
    return paths


def _category_titles(results):
    layout = _ssme.table_layout(_texts(results))
    return {column["category"]: column["category_title"] for column in layout["columns"]}


def _entry_label(entry):
    return entry["method"] + (" (smoothed)" if entry["temporal_sigma"] > 0 else "")


def ssme_curves(results, out, regions=None, categories=None, formats=FORMATS):
    """Fig. 4: SSME_h (px) over h = 1..N_H, one panel per region (rows) and category (columns),
    one curve per entry in leaderboard order (a method's colour in every panel, its smoothed entry
    dashed); the panels of a region share their y range.

    results: anything ssme.read_results accepts (an output folder, results files or dicts, the
    dict of ssme.evaluate). regions / categories: subsets to draw (default: all, in the
    leaderboard's order). Returns the paths written."""
    board = leaderboard(results)
    titles = _category_titles(results)
    regions = list(board["regions"] if regions is None else regions)
    present = [c for c in titles if any(e["category"] == c for e in board["entries"])]
    categories = list(present if categories is None else categories)
    for region in regions:
        if region not in board["regions"]:
            raise ValueError(f"regions: no region {region!r} in the results ({board['regions']})")
    figure = Figure(figsize=(4.2 * len(categories), 2.8 * len(regions)), layout="constrained")
    axes = figure.subplots(len(regions), len(categories), squeeze=False, sharex=True,
                           sharey="row")
    windows = board["config"]["windows"]
    h = np.arange(1, windows + 1)
    # One colour per method in every panel, so that a method and its smoothed entry match.
    palette = colormaps["tab10"].colors
    colour = {}
    for entry in board["entries"]:
        colour.setdefault(entry["method"], palette[len(colour) % len(palette)])
    for row, region in enumerate(regions):
        for column, category in enumerate(categories):
            ax = axes[row][column]
            for entry in board["entries"]:
                if entry["category"] != category:
                    continue
                values = [np.nan if v is None else v for v in entry["ssme_h"][region]]
                style = "--" if entry["temporal_sigma"] > 0 else "-"
                ax.plot(h, values, style, color=colour[entry["method"]], linewidth=1.4,
                        label=_entry_label(entry))
            ax.set_xlim(1, windows)
            ax.grid(True, alpha=0.3)
            if row == 0:
                ax.set_title(titles.get(category, category), fontsize=10)
            if row == len(regions) - 1:
                ax.set_xlabel("frame horizon h")
            if column == 0:
                ax.set_ylabel(f"{region}: SSME$_h$ (px)")
            if row == 0 and ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7, loc="upper left")
    return save_figure(figure, out, formats)


def _grid(maps, row_labels, column_labels):
    """Rows x columns of 2D arrays (None: an empty tile) from {row: {column: map}} or lists."""
    if isinstance(maps, dict):
        rows = list(maps)
        columns = []
        for row in rows:
            for column in maps[row]:
                if column not in columns:
                    columns.append(column)
        tiles = [[maps[row].get(column) for column in columns] for row in rows]
        row_labels = [str(r) for r in rows] if row_labels is None else list(row_labels)
        column_labels = [str(c) for c in columns] if column_labels is None else list(column_labels)
    else:
        tiles = [list(row) for row in maps]
        row_labels = [""] * len(tiles) if row_labels is None else list(row_labels)
        width = max((len(row) for row in tiles), default=0)
        column_labels = [""] * width if column_labels is None else list(column_labels)
        tiles = [row + [None] * (width - len(row)) for row in tiles]
    if not tiles or not any(tile is not None for row in tiles for tile in row):
        raise ValueError("maps: no error map given")
    if len(row_labels) != len(tiles) or len(column_labels) != len(tiles[0]):
        raise ValueError("row_labels / column_labels: one label per row / column")
    grid = []
    for row in tiles:
        converted = []
        for tile in row:
            if tile is not None:
                tile = np.asarray(tile, dtype=float)
                if tile.ndim != 2:
                    raise ValueError(f"maps: expected 2D error maps (H, W), got shape {tile.shape}")
            converted.append(tile)
        grid.append(converted)
    return grid, row_labels, column_labels


def error_map_grid(maps, out, vmax=None, row_labels=None, column_labels=None, formats=FORMATS):
    """Fig. 5: error maps (the "mean_epe" arrays of ssme.compute_ssme's "error_maps") side by side
    on one colour scale [0, vmax] px (default: the largest finite value of all maps) with one
    colour bar; undefined pixels are black, as in the PNG maps of ssme_eval (protocol 2.11).

    maps: {row label: {column label: (H, W) array}} (e.g. rows = sequence and frame, columns =
    trackers) or a list of rows of arrays (None leaves a tile empty). Returns the paths written."""
    grid, row_labels, column_labels = _grid(maps, row_labels, column_labels)
    finite = [tile[np.isfinite(tile)] for row in grid for tile in row if tile is not None]
    largest = max((float(values.max()) for values in finite if values.size), default=0.0)
    if vmax is None:
        vmax = largest if largest > 0 else 1.0
    if not float(vmax) > 0 or not math.isfinite(float(vmax)):
        raise ValueError(f"vmax: expected a number of pixels > 0, got {vmax}")
    cmap = colormaps["turbo"].copy()
    cmap.set_bad("black")
    rows, columns = len(grid), len(grid[0])
    first = next(tile for row in grid for tile in row if tile is not None)
    aspect = first.shape[0] / first.shape[1]
    figure = Figure(figsize=(2.0 * columns + 1.2, 2.0 * aspect * rows + 0.4), layout="constrained")
    axes = figure.subplots(rows, columns, squeeze=False)
    image = None
    for r, row in enumerate(grid):
        for c, tile in enumerate(row):
            ax = axes[r][c]
            ax.set_xticks([])
            ax.set_yticks([])
            if tile is None:
                ax.set_axis_off()
                continue
            image = ax.imshow(np.ma.masked_invalid(tile), cmap=cmap, vmin=0, vmax=float(vmax),
                              interpolation="nearest")
            if r == 0 and column_labels[c]:
                ax.set_title(column_labels[c], fontsize=9)
            if c == 0 and row_labels[r]:
                ax.set_ylabel(row_labels[r], fontsize=9)
    bar = figure.colorbar(image, ax=axes.ravel().tolist(), shrink=0.9)
    bar.set_label("mean |f - f'| over h (px)")
    return save_figure(figure, out, formats)


def table2_figure(results, out, formats=FORMATS):
    """Table 2 drawn as a figure: the cells of leaderboard.md (reports/tables.h: two decimals,
    "-" for null, the best value of each column in bold, a dagger on a value averaging fewer
    than all sequences) under a header of category blocks, metrics and regions. Returns the paths
    written."""
    layout = _ssme.table_layout(_texts(results))
    columns, rows = layout["columns"], layout["rows"]
    # Three header rows: the category title and the metric where a block or a metric starts,
    # then every column's region.
    titles, metrics = [], []
    for i, column in enumerate(columns):
        previous = columns[i - 1] if i else None
        new_block = previous is None or previous["category"] != column["category"]
        titles.append(column["category_title"] if new_block else "")
        new_metric = new_block or previous["metric"] != column["metric"]
        metrics.append(("CD (mm)" if column["metric"] == "cd" else "SSME (px)") if new_metric
                       else "")
    header = [titles, metrics, [column["region"] for column in columns]]
    cells = [[cell + ("\u2020" if partial else "") for cell, partial in
              zip(row["cells"], row["partial"])] for row in rows]
    figure = Figure(figsize=(0.75 * len(columns) + 1.6, 0.3 * (len(rows) + 3) + 0.6),
                    layout="constrained")
    ax = figure.add_subplot()
    ax.set_axis_off()
    table = ax.table(cellText=header + cells, rowLabels=["", "", ""] + [r["method"] for r in rows],
                     loc="center", cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(7)
    table.scale(1, 1.3)
    for (r, c), cell in table.get_celld().items():
        if r < 2:  # titles and metrics read across their block, left-aligned and without edges
            cell.visible_edges = "open"
            cell.get_text().set_horizontalalignment("left")
            cell.get_text().set_fontweight("bold" if r == 0 else "normal")
        elif r == 2 and c < 0:
            cell.visible_edges = "open"
        elif r >= 3 and c >= 0 and rows[r - 3]["best"][c]:
            cell.get_text().set_fontweight("bold")
    return save_figure(figure, out, formats)
