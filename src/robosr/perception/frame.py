"""An RGB-D frame: depth, an instance-mask image with per-instance labels, optional RGB; files and checks.

Files: depth as ``.npy`` (float, camera z in scene units, 0 = no measurement) or 16-bit ``.png``
(counts times the camera's ``depth_png_scale``); masks as a PNG of instance ids (0 = background)
with a ``<masks>.json`` sidecar ``{"format": "robosr.masks", "version": 1, "instances": [{"id",
"category", "colour", "score"}]}`` — what a segmenter gives: masks with category, colour and score,
never names.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from robosr.errors import FrameError

if TYPE_CHECKING:
    import numpy as np

    from robosr.perception.camera import Camera

MASKS_FORMAT = "robosr.masks"


@dataclass(frozen=True, slots=True)
class Label:
    """What a segmenter says about one instance."""

    category: str
    colour: str | None = None
    score: float = 1.0


@dataclass(frozen=True, slots=True)
class Frame:
    depth: np.ndarray  # (H, W) float camera z
    masks: np.ndarray  # (H, W) int instance ids, 0 = background
    labels: Mapping[int, Label]
    rgb: np.ndarray | None = None  # (H, W, 3) uint8

    def validate(self, camera: Camera | None = None) -> None:
        """Raise :class:`FrameError` naming the first inconsistency."""
        import numpy as np

        if self.depth.ndim != 2:
            raise FrameError(f"depth must be a 2-D image, got shape {self.depth.shape}")
        h, w = self.depth.shape
        if self.masks.shape != (h, w):
            raise FrameError(f"mask image is {self.masks.shape[1]}x{self.masks.shape[0]} but depth is {w}x{h}")
        if self.rgb is not None and self.rgb.shape[:2] != (h, w):
            raise FrameError(f"RGB image is {self.rgb.shape[1]}x{self.rgb.shape[0]} but depth is {w}x{h}")
        if camera is not None and (camera.width, camera.height) != (w, h):
            raise FrameError(f"camera is {camera.width}x{camera.height} but the images are {w}x{h}")
        bad = 0 if np.isfinite(self.depth).all() else int(np.count_nonzero(~np.isfinite(self.depth)))
        if bad:
            raise FrameError(f"depth has {bad} NaN/inf pixel(s); mark missing depth with 0")
        if np.any(self.depth < 0):
            raise FrameError("depth has negative values; depth is camera z (>= 0, 0 = missing)")
        if self.masks.size and int(self.masks.min()) < 0:
            raise FrameError("mask image has negative ids; ids are 0 (background) or positive instance ids")
        counts = np.bincount(self.masks.ravel()) if self.masks.size else np.zeros(1, dtype=np.int64)
        present = {int(i): int(counts[i]) for i in np.flatnonzero(counts) if i != 0}
        unlabelled = sorted(set(present) - set(self.labels))
        if unlabelled:
            raise FrameError(f"mask ids {unlabelled[:10]} have no label in the masks sidecar")
        empty = sorted(set(self.labels) - set(present))
        if empty:
            raise FrameError(f"instance(s) {empty[:10]} have a label but an empty mask")


def load_depth(path: str | Path, camera: Camera) -> np.ndarray:
    import numpy as np

    p = Path(path)
    if not p.exists():
        raise FrameError(f"depth file not found: {p}")
    if p.suffix == ".npy":
        try:
            d = np.load(p, allow_pickle=False)
            return np.asarray(d, dtype=np.float64)
        except (OSError, ValueError, EOFError, TypeError) as exc:  # a folder, a truncated or foreign file
            raise FrameError(f"{p}: not a readable .npy depth array ({type(exc).__name__}: {exc})") from None
    if p.suffix == ".png":
        raw = _image(p, "depth")
        if raw.dtype not in (np.uint16, np.int32, np.uint8):
            raise FrameError(f"{p}: depth PNG must be 16-bit, got {raw.dtype}")
        return raw.astype(np.float64) * camera.depth_png_scale
    raise FrameError(f"{p}: depth must be .npy or .png")


def save_depth_png(path: str | Path, depth: np.ndarray, camera: Camera) -> None:
    import numpy as np
    from PIL import Image

    counts = np.clip(np.round(depth / camera.depth_png_scale), 0, 65535).astype(np.uint16)
    Image.fromarray(counts).save(path)


def load_masks(path: str | Path) -> tuple[np.ndarray, dict[int, Label]]:
    """Instance ids from a PNG and labels from its ``.json`` sidecar."""
    import numpy as np

    p = Path(path)
    if not p.exists():
        raise FrameError(f"mask file not found: {p}")
    ids = _image(p, "mask").astype(np.int64)
    if ids.ndim != 2:
        raise FrameError(f"{p}: mask PNG must be single-channel instance ids, got shape {ids.shape}")
    side = p.with_suffix(".json")
    if not side.exists():
        raise FrameError(f"{p}: no label sidecar {side.name} (instances need category, colour, score)")
    from robosr.textio import load_json

    return ids, labels_from_json(load_json(side, FrameError), str(side))


def _image(p: Path, what: str) -> np.ndarray:
    import numpy as np
    from PIL import Image

    try:
        with Image.open(p) as im:
            return np.asarray(im)
    except (OSError, ValueError) as exc:  # PIL.UnidentifiedImageError is an OSError
        raise FrameError(f"{p}: not a readable {what} PNG ({type(exc).__name__}: {exc})") from None


def labels_to_json(labels: Mapping[int, Label]) -> dict[str, Any]:
    return {"format": MASKS_FORMAT, "version": 1, "instances": [
        {"id": i, "category": lb.category, "colour": lb.colour, "score": lb.score} for i, lb in sorted(labels.items())]}


def labels_from_json(doc: Any, source: str = "masks.json") -> dict[int, Label]:
    if not isinstance(doc, Mapping) or doc.get("format") != MASKS_FORMAT or set(doc) != {"format", "version",
                                                                                          "instances"}:
        raise FrameError(f"{source}: expected {{format: {MASKS_FORMAT!r}, version: 1, instances: [...]}}")
    if doc["version"] != 1:
        raise FrameError(f"{source}: cannot read masks version {doc['version']!r}")
    out: dict[int, Label] = {}
    for k, inst in enumerate(doc["instances"]):
        if not isinstance(inst, Mapping) or set(inst) - {"id", "category", "colour", "score"}:
            raise FrameError(f"{source}: instances[{k}] must have only id, category, colour, score")
        i, cat = inst.get("id"), inst.get("category")
        if not isinstance(i, int) or i <= 0 or not isinstance(cat, str) or not cat:
            raise FrameError(f"{source}: instances[{k}] needs a positive integer id and a category")
        if i in out:
            raise FrameError(f"{source}: instance id {i} appears twice")
        out[i] = Label(cat, inst.get("colour"), float(inst.get("score", 1.0)))
    return out


def save_masks(path: str | Path, masks: np.ndarray, labels: Mapping[int, Label]) -> None:
    import numpy as np
    from PIL import Image

    from robosr.fsio import atomic_write_json

    Image.fromarray(masks.astype(np.uint16)).save(path)
    atomic_write_json(Path(path).with_suffix(".json"), labels_to_json(labels))


__all__ = ["MASKS_FORMAT", "Frame", "Label", "labels_from_json", "labels_to_json", "load_depth", "load_masks",
           "save_depth_png", "save_masks"]
