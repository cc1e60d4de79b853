r"""ROS ``map_server`` maps: a YAML file and its PGM or PNG image, read as nav2's map_server does.

The YAML names the ``image`` (relative to the YAML file, or absolute), the ``resolution`` [m per
cell], the ``origin`` ``[x, y, yaw]`` (the world pose of the image's BOTTOM-LEFT corner; yaw
[rad] counter-clockwise), ``occupied_thresh`` and ``free_thresh`` (in [0, 1]), ``negate`` (0 or
1) and an optional ``mode`` (``trinary``, the default, ``scale`` or ``raw``).

A pixel's lightness ``v`` in [0, 255] is the mean of its colour channels (a grey pixel: its
value; RGB: (R + G + B) / 3; with an alpha channel in ``trinary`` mode the alpha is averaged in
too, as map_server does). Its occupancy is ``p = (255 - v) / 255`` (``p = v / 255`` when
``negate``); the cell is occupied when ``p > occupied_thresh``, free when ``p < free_thresh``,
unknown otherwise. In ``scale`` mode a pixel that is not opaque is unknown. In ``raw`` mode the
value itself is the occupancy in percent (``p = round(v) / 100``, neither negated nor averaged
with alpha; above 100: unknown) and is compared with the same thresholds.

Arrays are indexed like the image: row 0 is the TOP row, so cell ``(i, j)`` has its centre at
``origin + R(yaw) ((j + 1/2) r, (H - i - 1/2) r)`` in the world (``H`` rows, ``r`` the
resolution). :meth:`OccupancyMap.rectangles` merges the occupied cells into few rectangles whose
union is exactly those cells, the shapes the planner takes as box obstacles.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from ..exceptions import GeometryError, excerpt

#: cells a map may have at most (a larger image is refused before it is decoded)
MAX_CELLS = 10**8
#: bytes a map's YAML file may have at most (map_server writes a few hundred)
MAX_YAML_BYTES = 1_000_000
#: the map modes map_server knows
MODES = ("trinary", "scale", "raw")
#: RGBA of occupied, free and unknown cells in :meth:`OccupancyMap.image_rgba`
OCCUPIED_RGBA = (40, 40, 40, 255)
FREE_RGBA = (248, 248, 248, 255)
UNKNOWN_RGBA = (170, 170, 170, 255)


class OccupancyMap:
    """An occupancy grid in the plane: which cells are occupied, free or unknown, and where.

    Args:
        occupied: ``(H, W)`` bool, row 0 the top row of the image.
        resolution: cell size [m], > 0.
        origin: ``(x, y, yaw)``: the world pose of the grid's bottom-left corner.
        free: ``(H, W)`` bool, disjoint from ``occupied``; default: every cell not occupied.
        source: the file it was read from (for messages), or ``""``.

    Raises:
        GeometryError: arrays of the wrong shape or overlapping, a resolution that is not a
            positive number, an origin that is not three finite numbers.
    """

    def __init__(self, occupied, resolution, origin=(0.0, 0.0, 0.0), free=None, source=""):
        occ = np.asarray(occupied)
        if occ.ndim != 2 or occ.size == 0 or occ.dtype != bool:
            raise GeometryError("occupied", "an (H, W) bool array", f"{occ.dtype} {occ.shape}")
        fr = ~occ if free is None else np.asarray(free)
        if fr.shape != occ.shape or fr.dtype != bool:
            raise GeometryError("free", f"a bool array of shape {occ.shape}", str(fr.shape))
        if np.any(fr & occ):
            raise GeometryError("free", "cells disjoint from the occupied ones", "an overlap")
        self.occupied = occ.copy()
        self.free = fr.copy()
        self.unknown = ~(self.occupied | self.free)
        for a in (self.occupied, self.free, self.unknown):
            a.setflags(write=False)
        self.resolution = _resolution(resolution)
        self.origin = _origin(origin)
        self.source = str(source)
        c, s = math.cos(self.origin[2]), math.sin(self.origin[2])
        self._R = np.array([[c, -s], [s, c]])

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)``: rows and columns of cells."""
        return self.occupied.shape

    @property
    def label(self) -> str:
        """Short text for messages, e.g. ``"map corridor.yaml (120 x 200 cells of 0.05 m)"``."""
        name = Path(self.source).name if self.source else "of cells"
        h, w = self.shape
        return f"map {name} ({h} x {w} cells of {self.resolution:g} m)"

    def _to_world(self, local: np.ndarray) -> np.ndarray:
        """Points ``(..., 2)`` in the map frame (origin at the bottom-left corner) to the world."""
        return local @ self._R.T + np.asarray(self.origin[:2])

    def cell_center(self, i, j) -> np.ndarray:
        """World centre ``(..., 2)`` of cell(s) ``(i, j)``: row ``i`` from the top, column ``j``."""
        i = np.asarray(i, dtype=float)
        j = np.asarray(j, dtype=float)
        h = self.shape[0]
        r = self.resolution
        local = np.stack(np.broadcast_arrays((j + 0.5) * r, (h - i - 0.5) * r), axis=-1)
        return self._to_world(local)

    def cell_of(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Row and column ``(i, j)`` (integer arrays) of the cells holding world ``points``
        ``(..., 2)``; a point outside the grid gets indices outside ``[0, H) x [0, W)``."""
        local = (np.asarray(points, dtype=float) - np.asarray(self.origin[:2])) @ self._R
        j = np.floor(local[..., 0] / self.resolution).astype(np.int64)
        i = self.shape[0] - 1 - np.floor(local[..., 1] / self.resolution).astype(np.int64)
        return i, j

    def corners(self) -> np.ndarray:
        """``(4, 2)`` world corners of the grid, counter-clockwise from the bottom-left (the
        origin)."""
        h, w = self.shape
        r = self.resolution
        local = np.array([[0.0, 0.0], [w * r, 0.0], [w * r, h * r], [0.0, h * r]])
        return self._to_world(local)

    def extent(self) -> tuple[float, float, float, float]:
        """``(left, right, bottom, top)`` of the image in the world, for matplotlib's
        ``imshow(image_rgba(), extent=...)``: exact when the origin's yaw is 0; otherwise the
        image is to be rotated by the yaw about the origin (:meth:`corners` has the corners)."""
        h, w = self.shape
        x0, y0, _ = self.origin
        r = self.resolution
        return (x0, x0 + w * r, y0, y0 + h * r)

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)``: the world bounding box of the grid (any yaw)."""
        c = self.corners()
        return (*(float(v) for v in c.min(axis=0)), *(float(v) for v in c.max(axis=0)))

    def occupied_bounds(self) -> tuple[float, float, float, float] | None:
        """``(xmin, ymin, xmax, ymax)`` of the occupied cells in the world, None if none is."""
        rows = np.flatnonzero(self.occupied.any(axis=1))
        if rows.size == 0:
            return None
        cols = np.flatnonzero(self.occupied.any(axis=0))
        h = self.shape[0]
        r = self.resolution
        x0, x1 = cols[0] * r, (cols[-1] + 1) * r
        y0, y1 = (h - rows[-1] - 1) * r, (h - rows[0]) * r
        c = self._to_world(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))
        return (*(float(v) for v in c.min(axis=0)), *(float(v) for v in c.max(axis=0)))

    def rectangle_cells(self) -> list[tuple[int, int, int, int]]:
        """The occupied cells merged into rectangles ``(i0, i1, j0, j1)`` of rows ``i0..i1`` and
        columns ``j0..j1`` (inclusive), in the order of :meth:`rectangles`.

        Greedy: the maximal runs of occupied cells in each row, then a run continued by the
        same run (same first and last column) in the next row grows the rectangle above it.
        The rectangles do not overlap and their union is exactly the occupied cells.
        """
        occ = self.occupied
        h, w = occ.shape
        pad = np.zeros((h, w + 2), dtype=np.int8)
        pad[:, 1:-1] = occ
        steps = np.diff(pad, axis=1)  # +1 where a run starts, -1 one past where it ends
        done: list[tuple[int, int, int, int]] = []
        open_: dict[tuple[int, int], int] = {}  # (j0, j1) -> first row
        for i in range(h):
            starts = np.flatnonzero(steps[i] == 1)
            ends = np.flatnonzero(steps[i] == -1) - 1
            runs = set(zip(starts.tolist(), ends.tolist(), strict=True))
            for key in [k for k in open_ if k not in runs]:
                done.append((open_.pop(key), i - 1, *key))
            for key in sorted(runs):
                open_.setdefault(key, i)
        done.extend((i0, h - 1, *key) for key, i0 in open_.items())
        done.sort()
        return done

    def rectangles(self) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """The occupied cells as few rectangles ``(center (2,), size (2,), yaw)`` in the world,
        axis-aligned in the map frame (``yaw`` is the origin's), whose union is exactly the
        occupied cells (:meth:`rectangle_cells`); a :class:`Box` each."""
        h = self.shape[0]
        r = self.resolution
        yaw = self.origin[2]
        out = []
        for i0, i1, j0, j1 in self.rectangle_cells():
            local = np.array([0.5 * (j0 + j1 + 1) * r, (h - 0.5 * (i0 + i1 + 1)) * r])
            size = np.array([(j1 - j0 + 1) * r, (i1 - i0 + 1) * r])
            out.append((self._to_world(local), size, yaw))
        return out

    def image_rgba(self) -> np.ndarray:
        """``(H, W, 4)`` uint8 for drawing, row 0 the top: occupied dark, free light, unknown
        grey."""
        img = np.empty((*self.shape, 4), dtype=np.uint8)
        img[...] = UNKNOWN_RGBA
        img[self.occupied] = OCCUPIED_RGBA
        img[self.free] = FREE_RGBA
        return img

    def shifted(self, offset) -> OccupancyMap:
        """The same map with its origin moved by ``-offset`` (a 2-vector): world -> local frame."""
        off = np.asarray(offset, dtype=float).reshape(-1)
        if off.shape != (2,) or not np.all(np.isfinite(off)):
            raise GeometryError("offset", "two finite numbers", excerpt(offset))
        x, y, yaw = self.origin
        return OccupancyMap(
            self.occupied, self.resolution, (x - off[0], y - off[1], yaw), self.free, self.source
        )

    def __repr__(self) -> str:
        h, w = self.shape
        return (
            f"OccupancyMap({h} x {w} cells, resolution={self.resolution}, "
            f"origin={list(self.origin)}, occupied={int(self.occupied.sum())})"
        )


def _finite(what: str, value, expected: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise GeometryError(what, expected, value)
    x = float(value)
    if not math.isfinite(x):
        raise GeometryError(what, expected, value)
    return x


def _resolution(value) -> float:
    x = _finite("resolution", value, "a number > 0 (meters per cell)")
    if x <= 0.0:
        raise GeometryError("resolution", "a number > 0 (meters per cell)", value)
    return x


def _origin(value) -> tuple[float, float, float]:
    expected = "three numbers [x, y, yaw] (meters, meters, radians)"
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise GeometryError("origin", expected, value)
    x, y, yaw = (_finite(f"origin[{k}]", v, "a finite number") for k, v in enumerate(value))
    return (x, y, yaw)


def _threshold(doc: dict, key: str) -> float:
    expected = "a number in [0, 1]"
    if key not in doc:
        raise GeometryError(key, f"{expected} (the key is missing)")
    x = _finite(key, doc[key], expected)
    if not 0.0 <= x <= 1.0:
        raise GeometryError(key, expected, doc[key])
    return x


def _negate(doc: dict) -> bool:
    expected = "0 or 1 (or false / true)"
    if "negate" not in doc:
        raise GeometryError("negate", f"{expected} (the key is missing)")
    v = doc["negate"]
    if isinstance(v, bool):
        return v
    if isinstance(v, int) and v in (0, 1):
        return bool(v)
    raise GeometryError("negate", expected, v)


def _is_file(path: Path) -> bool:
    """``path.is_file()``, False too where the OS refuses the name (too long, a loop)."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def _read_yaml(path: Path) -> dict:
    """The map's YAML file as a mapping."""
    import yaml

    expected = "a ROS map_server map: an existing YAML file"
    if not _is_file(path):
        raise GeometryError("", expected, f"{path}: no such file")
    try:
        size = path.stat().st_size
        if size > MAX_YAML_BYTES:
            raise GeometryError("", f"{expected} of at most {MAX_YAML_BYTES} bytes", f"{size}")
        text = path.read_bytes().decode("utf-8")
        doc = yaml.safe_load(text)
    except UnicodeDecodeError:
        raise GeometryError("", f"{expected} (UTF-8 text)", f"{path}: not text") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise GeometryError("", f"{expected} that parses", f"{where}{problem}") from None
    except OSError as exc:
        raise GeometryError("", expected, f"{path}: {exc.strerror or exc}") from None
    if not isinstance(doc, dict):
        raise GeometryError("", f"{expected} holding a mapping (image, resolution, ...)", doc)
    return doc


def _image_path(doc: dict, yaml_path: Path) -> Path:
    expected = "the image file's name (relative to the map's YAML file, or absolute)"
    if "image" not in doc:
        raise GeometryError("image", f"{expected} (the key is missing)")
    name = doc["image"]
    if not isinstance(name, str) or not name.strip():
        raise GeometryError("image", expected, name)
    path = Path(name).expanduser()
    if not path.is_absolute():
        path = yaml_path.parent / path
    if not _is_file(path):
        raise GeometryError("image", "an existing PGM or PNG image file", f"{path}: no such file")
    return path


def _read_image(path: Path, mode: str) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """The image's pixels as :func:`_levels` gives them, row 0 the top row."""
    from PIL import Image, UnidentifiedImageError

    expected = "a PGM or PNG image (grey, RGB or RGBA)"
    too_big = f"an image of at most {MAX_CELLS:.0e} cells"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(path) as im:
                w, h = im.size
                if w * h > MAX_CELLS:
                    raise GeometryError("image", too_big, f"{w} x {h} cells")
                im.load()
                return _levels(im, mode)
    except GeometryError:
        raise
    except Image.DecompressionBombError as exc:  # Pillow's own limit, above MAX_CELLS
        raise GeometryError("image", too_big, str(exc)) from None
    except UnidentifiedImageError as exc:
        raise GeometryError("image", expected, f"{path.name}: {exc}") from None
    except (OSError, ValueError, SyntaxError) as exc:
        raise GeometryError("image", expected, f"{path.name}: {exc}") from None


def _levels(im, mode: str) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """A loaded Pillow image as ``(level, lightness, opaque)``: ``level`` ``(H, W)`` integers
    (the sum of the channels map_server averages), ``lightness[level]`` their mean in [0, 255]
    (a table, so that a large map needs no float per cell) and ``opaque`` ``(H, W)`` bool (None
    without an alpha channel). In ``trinary`` mode the alpha is averaged in, as map_server
    does; a grey pixel counts as R = G = B."""
    if im.mode == "P":
        im = im.convert("RGBA" if "transparency" in im.info else "RGB")
    elif im.mode == "1":
        im = im.convert("L")
    elif im.mode not in ("L", "LA", "RGB", "RGBA", "I", "I;16", "I;16B", "I;16L"):
        im = im.convert("RGBA")
    a = np.asarray(im)
    if im.mode.startswith("I"):  # 16-bit grey: Pillow scales it to 65535
        return np.clip(a, 0, 65535), np.arange(65536) * (255.0 / 65535.0), None
    if a.ndim == 2:
        return a, np.arange(256.0), None
    alpha = im.mode in ("LA", "RGBA")
    colour = a[..., :-1] if alpha else a
    if colour.shape[-1] == 1:  # LA: grey and alpha
        level, n = colour[..., 0].astype(np.uint16) * 3, 3
    else:
        level, n = colour.sum(axis=-1, dtype=np.uint16), colour.shape[-1]
    if not alpha:
        return level, np.arange(255 * n + 1) / n, None
    if mode == "trinary":  # map_server averages the opacity in with R, G, B
        level += a[..., -1]
        n += 1
    return level, np.arange(255 * n + 1) / n, a[..., -1] == 255


def classify(
    lightness: np.ndarray,
    occupied_thresh: float,
    free_thresh: float,
    negate: bool = False,
    mode: str = "trinary",
) -> tuple[np.ndarray, np.ndarray]:
    """Occupied and free (bool, the shape of ``lightness``) of pixels of lightness in [0, 255]
    as map_server reads them (module doc); opacity aside."""
    if mode == "raw":
        value = np.rint(lightness)
        known = value <= 100.0
        occ = np.where(known, value, 0.0) / 100.0
    else:
        occ = lightness / 255.0 if negate else (255.0 - lightness) / 255.0
        known = np.ones(occ.shape, dtype=bool)
    return known & (occ > occupied_thresh), known & (occ < free_thresh)


def _mode(doc: dict) -> str:
    mode = doc.get("mode", "trinary")
    if not isinstance(mode, str) or mode not in MODES:
        raise GeometryError("mode", "one of " + ", ".join(MODES), mode)
    return mode


def load_map(path) -> OccupancyMap:
    """Read a ROS map_server map: its YAML file and the image it names (module doc).

    Args:
        path: the map's YAML file.

    Returns:
        The :class:`OccupancyMap`, its ``source`` the YAML file's absolute path.

    Raises:
        GeometryError: ``what`` is the YAML key at fault (``image``, ``resolution``,
            ``origin``, ``origin[1]``, ``occupied_thresh``, ``free_thresh``, ``negate``,
            ``mode``), or ``""`` for the YAML file itself (missing, not YAML, not a mapping).
    """
    yaml_path = Path(path).expanduser().absolute()
    doc = _read_yaml(yaml_path)
    for key, expected in (
        ("resolution", "a number > 0 (meters per cell)"),
        ("origin", "three numbers [x, y, yaw] (meters, meters, radians)"),
    ):
        if key not in doc:
            raise GeometryError(key, f"{expected} (the key is missing)")
    resolution = _resolution(doc["resolution"])
    origin = _origin(doc["origin"])
    occupied_thresh = _threshold(doc, "occupied_thresh")
    free_thresh = _threshold(doc, "free_thresh")
    if free_thresh >= occupied_thresh:
        raise GeometryError(
            "free_thresh",
            f"a number below occupied_thresh ({occupied_thresh:g})",
            doc["free_thresh"],
        )
    negate = _negate(doc)
    mode = _mode(doc)
    level, lightness, opaque = _read_image(_image_path(doc, yaml_path), mode)
    occupied, free = classify(lightness, occupied_thresh, free_thresh, negate, mode)
    occupied, free = occupied[level], free[level]
    if mode == "scale" and opaque is not None:  # a pixel that is not opaque is unknown
        occupied &= opaque
        free &= opaque
    return OccupancyMap(occupied, resolution, origin, free, source=str(yaml_path))
