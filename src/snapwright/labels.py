"""Semantic labels of building parts, shared by synthesis, reconstruction and export."""

LABELS = ("ground", "wall", "roof", "window", "door", "balcony")
"""Label names; a label's code in per-point attributes is its index here."""

UNLABELLED = 255
"""Code of points that belong to no surface of the building (outliers, clutter)."""

LABEL_CODE = {name: code for code, name in enumerate(LABELS)}

LABEL_COLOR = {
    "ground": (120, 120, 118), "wall": (222, 212, 192), "roof": (168, 72, 52),
    "window": (70, 96, 130), "door": (116, 78, 44), "balcony": (196, 198, 200),
}
"""RGB of each label in synthetic scans and default renderings."""
