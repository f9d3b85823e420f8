"""Procedural albedo textures for synthetic photos: plaster, brick, roof tiles, windows, doors, ground.

Every texture lives in the 2D frame of a plane (``u``, ``v`` in metres: ``u`` horizontal,
``v`` up the wall or up the roof slope, see :func:`snapwright.geometry.plane_frame`) and is
baked once per network into an 8-bit RGB image with a mip pyramid, so that rendering a photo
is a lookup (trilinear, by the pixel's footprint on the surface) and the true albedo of any
surface point is known exactly (the truth that texturing, issue 11, is measured against).

Line patterns (mortar, tile gaps, window frames, slab joints) are box-filtered analytically
over each texel, so the baked images do not alias; noise is value noise made by OpenCV's
bicubic upscaling of seeded random lattices.

Materials (:data:`MATERIALS`): ``plaster`` (a mid-tone paint with low-frequency noise only:
almost no image features, the holes real photogrammetry has on uniform walls), ``brick`` (running
bond with mortar), ``reveal`` (the smooth light plaster of the inner sides of window and door
openings: the wall is a mid-tone paint of it, so light frames and reveals stand out against it
as on painted facades), ``tiles`` (staggered rows of roof tiles with the shadow line of each
overlapping row), ``flat_roof`` (gravel), ``window`` (frame, mullion and transom around glass that
reflects a sky gradient), ``door`` (wooden door with frame, panels and a handle), ``balcony``
(concrete), ``paving`` (slabs around the building), ``grass`` (beyond); on the occluders in front
of the facades (:mod:`snapwright.synth.occluders`): ``bark`` (tree trunks), ``foliage`` (leafy crowns),
``car`` (paint of a given ``paint`` colour), ``car_glass`` (dark glass with a soft reflection),
``metal`` (painted poles and street lamps).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

MATERIALS = ("plaster", "brick", "reveal", "tiles", "flat_roof", "window", "door", "balcony", "paving", "grass",
             "bark", "foliage", "car", "car_glass", "metal")

#: the material's size of detail, metres per texel it is baked at
TEXEL = {"plaster": 0.02, "brick": 0.01, "reveal": 0.01, "tiles": 0.01, "flat_roof": 0.01, "window": 0.005,
         "door": 0.005, "balcony": 0.01, "paving": 0.02, "grass": 0.05, "bark": 0.01, "foliage": 0.01,
         "car": 0.01, "car_glass": 0.01, "metal": 0.005}

MAX_TEXELS = 4_000_000   # per texture: a larger region is baked coarser
PAINT = 0.72             # plaster walls: this fraction of the light plaster of the reveals


@dataclass(frozen=True)
class Palette:
    """The colours of one building (RGB in [0, 1]), drawn from its seed."""

    plaster: np.ndarray
    brick: np.ndarray
    mortar: np.ndarray
    tiles: np.ndarray
    frame: np.ndarray
    door: np.ndarray
    brick_axis: int          # walls whose normal is mostly along this world axis (0: x, 1: y) are brick
    reveal: np.ndarray       # the light plaster of openings' reveals (plaster walls are PAINT times it)

    @staticmethod
    def from_seed(seed: int) -> "Palette":
        rng = np.random.default_rng([seed, 7100])
        plasters = [(0.90, 0.86, 0.76), (0.93, 0.91, 0.86), (0.86, 0.80, 0.68), (0.88, 0.84, 0.80)]
        bricks = [(0.62, 0.30, 0.20), (0.55, 0.26, 0.18), (0.70, 0.42, 0.28), (0.48, 0.28, 0.22)]
        tiles = [(0.62, 0.26, 0.16), (0.36, 0.30, 0.30), (0.52, 0.22, 0.14)]
        frames = [(0.94, 0.94, 0.92), (0.86, 0.84, 0.76), (0.78, 0.80, 0.80)]
        doors = [(0.42, 0.26, 0.14), (0.20, 0.30, 0.24), (0.50, 0.14, 0.12)]
        pick = lambda options: np.array(options[int(rng.integers(len(options)))], dtype=np.float32)  # noqa: E731
        light = pick(plasters)
        # the walls a mid-tone paint of that plaster, the reveals the light plaster itself: light
        # window frames stand out against such walls, as on most painted facades (against a
        # near-white wall a light frame leaves the window's outline without an edge in a photo)
        return Palette(light * PAINT, pick(bricks), np.array([0.74, 0.72, 0.68], np.float32), pick(tiles),
                       pick(frames), pick(doors), int(rng.integers(2)), light)


@dataclass
class Texture:
    """One baked texture: a region of a plane, (u, v) in metres, sampled at ``texel`` metres.

    ``levels[0]`` is (rows, columns, 3) uint8 RGB; row i, column j is the texel centred at
    (u0 + (j + 0.5) texel, v0 + (i + 0.5) texel); ``levels[k]`` halves the resolution k times.
    ``mask`` (rows, columns) bool: texels inside the faces that use the texture.
    """

    material: str
    normal: np.ndarray        # (3,) the plane's unit normal
    offset: float             # the plane: normal . x = offset
    u_axis: np.ndarray        # (3,)
    v_axis: np.ndarray        # (3,)
    u0: float
    v0: float
    texel: float
    levels: list[np.ndarray]
    mask: np.ndarray
    faces: list[int] = field(default_factory=list)   # scene faces that use it

    def uv(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) plane coordinates in metres of (N, 3) points."""
        return np.column_stack([points @ self.u_axis, points @ self.v_axis])

    def point(self, uv: np.ndarray) -> np.ndarray:
        """(N, 3) points on the plane at (N, 2) plane coordinates."""
        return self.normal * self.offset + uv[:, :1] * self.u_axis + uv[:, 1:2] * self.v_axis

    def sample(self, uv: np.ndarray, footprint: np.ndarray | float = 0.0) -> np.ndarray:
        """(N, 3) float32 albedo in [0, 1] at (N, 2) plane coordinates, filtered to ``footprint``
        metres (a pixel's size on the surface): trilinear between mip levels; 0 is level 0, bilinear."""
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        x = (uv[:, 0] - self.u0) / self.texel
        y = (uv[:, 1] - self.v0) / self.texel
        level = np.log2(np.maximum(np.broadcast_to(np.asarray(footprint, np.float64), len(uv)) / self.texel, 1.0))
        level = np.minimum(level, len(self.levels) - 1)
        low = np.floor(level).astype(np.int64)
        frac = (level - low).astype(np.float32)[:, None]
        out = np.zeros((len(uv), 3), dtype=np.float32)
        for k in np.unique(low):
            at = np.flatnonzero(low == k)
            colour = _lookup(self.levels[k], x[at], y[at], k)
            if k + 1 < len(self.levels):
                upper = _lookup(self.levels[k + 1], x[at], y[at], k + 1)
                colour = colour * (1 - frac[at]) + upper * frac[at]
            out[at] = colour
        return out


def _lookup(image: np.ndarray, x: np.ndarray, y: np.ndarray, level: int) -> np.ndarray:
    """Bilinear samples of mip ``level`` at level-0 texel coordinates (x, y) (0 = the first texel's
    edge). cv2.pyrDown centres texel j of a level on texel 2 j of the level below, so texel j of
    level k is centred at level-0 coordinate 2^k j + 0.5."""
    scale = 0.5 ** level
    mx = ((x - 0.5) * scale).astype(np.float32)
    my = ((y - 0.5) * scale).astype(np.float32)
    n = len(mx)
    width = 4096
    rows = max(1, -(-n // width))
    pad = rows * width - n
    mx = np.pad(mx, (0, pad)).reshape(rows, width)
    my = np.pad(my, (0, pad)).reshape(rows, width)
    sampled = cv2.remap(image, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT_101)
    return sampled.reshape(-1, 3)[:n].astype(np.float32) / 255.0


# ---------------------------------------------------------------------------------------------
# building blocks: box-filtered lines, noise, per-cell random values

def _grid(u0: float, v0: float, rows: int, columns: int, texel: float) -> tuple[np.ndarray, np.ndarray]:
    """Texel-centre coordinates: u (1, columns) and v (rows, 1), metres."""
    u = u0 + (np.arange(columns, dtype=np.float64) + 0.5) * texel
    v = v0 + (np.arange(rows, dtype=np.float64) + 0.5) * texel
    return u[None, :], v[:, None]


def _stripes(x: np.ndarray, period: float, width: float, texel: float) -> np.ndarray:
    """Coverage in [0, 1] of the texel centred at ``x`` by stripes [k period, k period + width)."""
    def integral(t: np.ndarray) -> np.ndarray:
        k = np.floor(t / period)
        return k * width + np.minimum(t - k * period, width)

    return ((integral(x + texel / 2) - integral(x - texel / 2)) / texel).astype(np.float32)


def _interval(x: np.ndarray, low: float, high: float, texel: float) -> np.ndarray:
    """Coverage in [0, 1] of the texel centred at ``x`` by the interval [low, high]."""
    return (np.clip(np.minimum(high, x + texel / 2) - np.maximum(low, x - texel / 2), 0, texel) / texel
            ).astype(np.float32)


def _noise(rows: int, columns: int, texel: float, cell: float | tuple[float, float], rng: np.random.Generator
           ) -> np.ndarray:
    """(rows, columns) float32 value noise, about unit standard deviation, with features of ``cell``
    metres (or (along u, along v) metres); per-texel white noise when the cell is below a texel."""
    cu, cv_ = (cell, cell) if np.isscalar(cell) else cell
    su, sv = max(1, int(round(cu / texel))), max(1, int(round(cv_ / texel)))
    lattice = rng.standard_normal((rows // sv + 4, columns // su + 4)).astype(np.float32)
    if su == 1 and sv == 1:
        return lattice[:rows, :columns].copy()
    big = cv2.resize(lattice, (lattice.shape[1] * su, lattice.shape[0] * sv), interpolation=cv2.INTER_CUBIC)
    return big[sv:sv + rows, su:su + columns] / 0.8


def _cell_random(i: np.ndarray, j: np.ndarray, salt: int) -> np.ndarray:
    """A reproducible value in [-1, 1) per integer cell (i, j): brick and tile colour variation."""
    h = (i.astype(np.int64) * 73856093) ^ (j.astype(np.int64) * 19349663) ^ (salt * 83492791)
    h = (h ^ (h >> 13)) * 1274126177
    h = h ^ (h >> 16)
    return ((h & 0xFFFF).astype(np.float32) / 32768.0 - 1.0)


def _mix(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """a where t = 0, b where t = 1; a and b (…, 3) or (3,), t (rows, columns)."""
    return a * (1 - t[..., None]) + b * t[..., None]


# ---------------------------------------------------------------------------------------------
# the materials: each takes texel-centre u (1, C), v (R, 1), the texel, the texture's extent and
# a generator, and returns (R, C, 3) float32 albedo in [0, 1]

def _plaster(u, v, texel, extent, palette, rng):
    rows, columns = v.shape[0], u.shape[1]
    shade = 0.025 * _noise(rows, columns, texel, 1.6, rng) + 0.012 * _noise(rows, columns, texel, 0.4, rng)
    return palette.plaster * (1 + shade[..., None])


def _reveal(u, v, texel, extent, palette, rng):
    rows, columns = v.shape[0], u.shape[1]
    return np.minimum(palette.reveal * 1.04, 1) * (1 + 0.01 * _noise(rows, columns, texel, 0.3, rng)[..., None])


def _brick(u, v, texel, extent, palette, rng):
    rows, columns = v.shape[0], u.shape[1]
    course, length, joint = 0.075, 0.225, 0.012
    row = np.floor(v / course)
    shifted = u + (row % 2) * length / 2
    column = np.floor(shifted / length)
    mortar = _stripes(v + joint / 2, course, joint, texel)
    vertical = _stripes(shifted + joint / 2, length, joint, texel)
    mortar = mortar + vertical - mortar * vertical
    variation = _cell_random(np.broadcast_to(row, (rows, columns)), np.broadcast_to(column, (rows, columns)), 11)
    tint = _cell_random(np.broadcast_to(row, (rows, columns)), np.broadcast_to(column, (rows, columns)), 12)
    brick = palette.brick * (1 + 0.13 * variation[..., None])
    brick = brick + np.array([0.03, 0.0, -0.02], np.float32) * tint[..., None]
    brick = brick * (1 + 0.05 * _noise(rows, columns, texel, 0.02, rng)[..., None])
    grain = palette.mortar * (1 + 0.04 * _noise(rows, columns, texel, 0.05, rng)[..., None])
    return _mix(brick, grain, mortar) * (1 + 0.04 * _noise(rows, columns, texel, 2.0, rng)[..., None])


def _tiles(u, v, texel, extent, palette, rng):
    rows, columns = v.shape[0], u.shape[1]
    course, width, gap = 0.30, 0.22, 0.014
    vv = v - extent[1]                       # rows start at the eave (the lowest v)
    row = np.floor(vv / course)
    shifted = u + (row % 2) * width / 2
    column = np.floor(shifted / width)
    across = (shifted - column * width) / width            # 0..1 across a tile: its curved profile
    up = (vv - row * course) / course                      # 0 at the lower edge, 1 under the next row
    profile = 0.92 + 0.12 * np.sin(np.pi * across)
    shadow = 1 - 0.45 * _interval(vv - row * course, course - 0.035, course, texel)   # under the row above
    gaps = _stripes(shifted + gap / 2, width, gap, texel)
    lines = _stripes(vv + 0.006, course, 0.012, texel)                               # the lower edges
    tone = 1 + 0.12 * _cell_random(np.broadcast_to(row, (rows, columns)), np.broadcast_to(column, (rows, columns)), 21)
    light = profile * shadow * tone * (0.96 + 0.06 * up)
    tile = palette.tiles * light[..., None]
    dark = palette.tiles * 0.35
    tile = _mix(tile, dark, np.maximum(gaps, lines))
    return tile * (1 + 0.05 * _noise(rows, columns, texel, 1.5, rng)[..., None])


def _flat_roof(u, v, texel, extent, palette, rng):
    rows, columns = v.shape[0], u.shape[1]
    base = np.array([0.46, 0.44, 0.41], np.float32)
    stones = 0.14 * _noise(rows, columns, texel, 0.02, rng) + 0.05 * _noise(rows, columns, texel, 0.6, rng)
    return base * (1 + stones[..., None])


def _balcony(u, v, texel, extent, palette, rng):
    rows, columns = v.shape[0], u.shape[1]
    base = np.array([0.66, 0.66, 0.64], np.float32)
    shade = 0.05 * _noise(rows, columns, texel, 0.3, rng) + 0.06 * _noise(rows, columns, texel, 0.02, rng)
    return base * (1 + shade[..., None])


def _window(u, v, texel, extent, palette, rng):
    """A window pane face: frame along its border, a mullion and a transom when it is large enough."""
    rows, columns = v.shape[0], u.shape[1]
    u_lo, v_lo, u_hi, v_hi = extent
    frame, bar = 0.07, 0.055
    columns_at = [u_lo + frame, u_hi - frame]
    if u_hi - u_lo > 1.0:
        middle = (u_lo + u_hi) / 2
        columns_at = [u_lo + frame, middle - bar / 2, middle + bar / 2, u_hi - frame]
    rows_at = [v_lo + frame, v_hi - frame]
    if v_hi - v_lo > 1.3:
        transom = v_lo + 0.7 * (v_hi - v_lo)
        rows_at = [v_lo + frame, transom - bar / 2, transom + bar / 2, v_hi - frame]
    glass = np.zeros((rows, columns), np.float32)
    for a, b in zip(columns_at[::2], columns_at[1::2]):
        cover_u = _interval(u, a, b, texel)
        for c, d in zip(rows_at[::2], rows_at[1::2]):
            glass += cover_u * _interval(v, c, d, texel)
    height = np.clip((v - v_lo) / max(v_hi - v_lo, 1e-6), 0, 1)
    sky = np.array([0.16, 0.21, 0.28], np.float32) + np.array([0.22, 0.24, 0.26], np.float32) * (height ** 2)[..., None]
    streak = np.exp(-(((u - u_lo) - 0.6 * (v - v_lo)) % 0.9 - 0.45) ** 2 / 0.01)   # a soft diagonal reflection
    sky = sky * (1 + 0.25 * streak[..., None]) * (1 + 0.04 * _noise(rows, columns, texel, 0.25, rng)[..., None])
    wood = palette.frame * (1 + 0.02 * _noise(rows, columns, texel, 0.05, rng)[..., None])
    return _mix(wood, sky, np.clip(glass, 0, 1))


def _door(u, v, texel, extent, palette, rng):
    rows, columns = v.shape[0], u.shape[1]
    u_lo, v_lo, u_hi, v_hi = extent
    grain = 0.06 * _noise(rows, columns, texel, (0.006, 0.5), rng) + 0.03 * _noise(rows, columns, texel, 0.2, rng)
    wood = palette.door * (1 + grain[..., None])
    frame = 0.08
    inside = _interval(u, u_lo + frame, u_hi - frame, texel) * _interval(v, v_lo + frame, v_hi - frame, texel)
    tone = 1 - 0.25 * (1 - inside)                              # the frame is darker
    # 2 x 2 panels: grooves around each
    w, h = (u_hi - u_lo - 2 * frame), (v_hi - v_lo - 2 * frame)
    groove = np.zeros((rows, columns), np.float32)
    for i in range(2):
        for k in range(2):
            a, b = u_lo + frame + w * (0.08 + 0.5 * i), u_lo + frame + w * (0.42 + 0.5 * i)
            c, d = v_lo + frame + h * (0.06 + 0.5 * k), v_lo + frame + h * (0.44 + 0.5 * k)
            outer = _interval(u, a, b, texel) * _interval(v, c, d, texel)
            inner = _interval(u, a + 0.025, b - 0.025, texel) * _interval(v, c + 0.025, d - 0.025, texel)
            groove += outer - inner
    tone = tone * (1 - 0.45 * np.clip(groove, 0, 1))
    door = wood * tone[..., None]
    hx = u_hi - frame - 0.1
    handle = _interval(u, hx - 0.02, hx + 0.02, texel) * _interval(v, v_lo + 0.95, v_lo + 1.1, texel)
    return _mix(door, np.array([0.75, 0.72, 0.62], np.float32), handle)


def _paving(u, v, texel, extent, palette, rng):
    """Concrete slabs in running bond, from the extent's corner."""
    rows, columns = v.shape[0], u.shape[1]
    slab_u, slab_v, joint = 0.6, 0.4, 0.015
    row = np.floor((v - extent[1]) / slab_v)
    shifted = u - extent[0] + (row % 2) * slab_u / 2
    column = np.floor(shifted / slab_u)
    joints = _stripes(v - extent[1] + joint / 2, slab_v, joint, texel)
    vertical = _stripes(shifted + joint / 2, slab_u, joint, texel)
    joints = joints + vertical - joints * vertical
    tone = 1 + 0.10 * _cell_random(np.broadcast_to(row, (rows, columns)), np.broadcast_to(column, (rows, columns)), 31)
    tone = tone * (1 + 0.05 * _noise(rows, columns, texel, 0.05, rng))
    slabs = np.array([0.60, 0.58, 0.55], np.float32) * tone[..., None]
    return _mix(slabs, np.array([0.30, 0.29, 0.27], np.float32), joints)


def _grass(u, v, texel, extent, palette, rng):
    rows, columns = v.shape[0], u.shape[1]
    lush = 0.10 * _noise(rows, columns, texel, 1.5, rng) + 0.03 * _noise(rows, columns, texel, 0.3, rng)
    return np.array([0.30, 0.42, 0.18], np.float32) * (1 + lush[..., None])


def _bark(u, v, texel, extent, palette, rng):
    """Brown bark with vertical furrows (noise stretched along v)."""
    rows, columns = v.shape[0], u.shape[1]
    furrows = 0.18 * _noise(rows, columns, texel, (0.02, 0.25), rng) + 0.06 * _noise(rows, columns, texel, 0.05, rng)
    return np.array([0.30, 0.23, 0.17], np.float32) * (1 + furrows[..., None])


def _foliage(u, v, texel, extent, palette, rng):
    """Leaves: blotches of light and dark green at leaf and twig scale, dark gaps between them."""
    rows, columns = v.shape[0], u.shape[1]
    leaves = _noise(rows, columns, texel, 0.06, rng) + 0.5 * _noise(rows, columns, texel, 0.02, rng)
    lit = np.clip(0.5 + 0.35 * leaves, 0, 1)
    dark, light = np.array([0.07, 0.15, 0.05], np.float32), np.array([0.30, 0.46, 0.16], np.float32)
    return _mix(dark, light, lit) * (1 + 0.08 * _noise(rows, columns, texel, 0.5, rng)[..., None])


def _car(u, v, texel, extent, palette, rng, paint=(0.55, 0.08, 0.07)):
    """Car paint: one colour with a faint orange-peel noise."""
    rows, columns = v.shape[0], u.shape[1]
    return np.asarray(paint, np.float32) * (1 + 0.03 * _noise(rows, columns, texel, 0.2, rng)[..., None])


def _car_glass(u, v, texel, extent, palette, rng):
    """Tinted car glass, lighter towards its top edge (the sky it reflects)."""
    rows, columns = v.shape[0], u.shape[1]
    height = np.clip((v - extent[1]) / max(extent[3] - extent[1], 1e-6), 0, 1)
    glass = np.array([0.08, 0.10, 0.13], np.float32) + np.array([0.10, 0.12, 0.14], np.float32) * height[..., None]
    return glass * (1 + 0.03 * _noise(rows, columns, texel, 0.3, rng)[..., None])


def _metal(u, v, texel, extent, palette, rng):
    """Painted grey metal of poles and street lamps."""
    rows, columns = v.shape[0], u.shape[1]
    return np.array([0.36, 0.38, 0.37], np.float32) * (1 + 0.04 * _noise(rows, columns, texel, 0.1, rng)[..., None])


_BAKERS = {"plaster": _plaster, "brick": _brick, "reveal": _reveal, "tiles": _tiles, "flat_roof": _flat_roof,
           "window": _window, "door": _door, "balcony": _balcony, "paving": _paving, "grass": _grass,
           "bark": _bark, "foliage": _foliage, "car": _car, "car_glass": _car_glass, "metal": _metal}


def bake(material: str, normal: np.ndarray, offset: float, u_axis: np.ndarray, v_axis: np.ndarray,
         rings_uv: list[np.ndarray], palette: Palette, rng: np.random.Generator, *,
         extent: tuple[float, float, float, float] | None = None, texel: float | None = None,
         **options) -> Texture:
    """Bake ``material`` over the faces ``rings_uv`` ((k, 2) rings in plane metres) of one plane.

    ``extent`` (u_lo, v_lo, u_hi, v_hi) is the region to cover (default: the rings' bounding box);
    a margin of a few texels is added. ``texel``: metres per texel (default the material's, coarser
    where the region would exceed MAX_TEXELS). ``options`` go to the material.
    """
    if material not in _BAKERS:
        raise ValueError(f"unknown material {material!r}")
    flat = np.concatenate(rings_uv)
    lo, hi = flat.min(axis=0), flat.max(axis=0)
    face_extent = (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))
    if extent is None:
        extent = face_extent
    texel = TEXEL[material] if texel is None else texel
    area = (extent[2] - extent[0]) * (extent[3] - extent[1])
    texel = max(texel, float(np.sqrt(area / MAX_TEXELS)))
    margin = 4 * texel
    u0, v0 = extent[0] - margin, extent[1] - margin
    columns = int(np.ceil((extent[2] - extent[0] + 2 * margin) / texel))
    rows = int(np.ceil((extent[3] - extent[1] + 2 * margin) / texel))
    u, v = _grid(u0, v0, rows, columns, texel)
    albedo = _BAKERS[material](u, v, texel, face_extent, palette, rng, **options)
    image = np.clip(np.round(np.broadcast_to(albedo, (rows, columns, 3)) * 255), 0, 255).astype(np.uint8)
    mask = np.zeros((rows, columns), np.uint8)
    shift = 4
    for ring in rings_uv:
        pixels = np.round(((ring - [u0, v0]) / texel - 0.5) * (1 << shift)).astype(np.int32)
        cv2.fillPoly(mask, [pixels], 1, lineType=cv2.LINE_8, shift=shift)
    levels = [np.ascontiguousarray(image)]
    while min(levels[-1].shape[:2]) >= 2 and len(levels) < 12:
        levels.append(cv2.pyrDown(levels[-1]))
    return Texture(material, np.asarray(normal, np.float64), float(offset), np.asarray(u_axis, np.float64),
                   np.asarray(v_axis, np.float64), u0, v0, texel, levels, mask.astype(bool))
