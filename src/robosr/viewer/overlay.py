"""``robosr draw --rgb IMAGE --masks MASKS.png``: instance masks and labels over the camera image.

Reads the perception front end's mask files directly (a 16-bit PNG of
instance ids, 0 = background, and its ``.json`` sidecar ``{"format":
"robosr.masks", "instances": [{"id", "category", "colour", "score"}]}``), so
it works on any segmenter output without importing perception. With a graph,
its edges (the relations perception detected) are listed beside the image.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from robosr.errors import ConfigError

_TINTS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
          (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207))


def _labels(masks: Path) -> dict[int, str]:
    side = masks.with_suffix(".json")
    if not side.is_file():
        return {}
    try:
        doc = json.loads(side.read_text(encoding="utf-8"))
        out = {}
        for inst in doc["instances"]:
            text = " ".join(str(inst[k]) for k in ("colour", "category") if inst.get(k))
            if "score" in inst:
                text += f" {float(inst['score']):.2f}"
            out[int(inst["id"])] = text
        return out
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise ConfigError(f"{side}: not a robosr.masks sidecar ({exc})") from None


def write_overlay(rgb: Path, masks: Path, out: Path, edges: Sequence[str] = (), *, alpha: float = 0.45) -> Path:
    """Tint every instance, outline it, write its label at its centre; list ``edges`` on the right."""
    try:
        import numpy as np
        from PIL import Image, ImageDraw
    except ModuleNotFoundError:
        raise ConfigError("--rgb needs numpy and pillow (pip install 'robosr[bench]')") from None
    for p in (rgb, masks):
        if not p.is_file():
            raise ConfigError(f"file not found: {p}")
    image = np.asarray(Image.open(rgb).convert("RGB")).astype(np.float64)
    ids = np.asarray(Image.open(masks)).astype(np.int64)
    if ids.ndim != 2 or ids.shape != image.shape[:2]:
        raise ConfigError(f"{masks}: expected a single-channel id image of {image.shape[1]}x{image.shape[0]}, "
                          f"got shape {ids.shape}")
    labels = _labels(masks)
    canvas = image.copy()
    edge = np.zeros(ids.shape, dtype=bool)
    edge[1:, :] |= ids[1:, :] != ids[:-1, :]
    edge[:, 1:] |= ids[:, 1:] != ids[:, :-1]
    found = [int(i) for i in np.unique(ids) if i > 0]
    for k, i in enumerate(found):
        m = ids == i
        tint = np.array(_TINTS[k % len(_TINTS)], dtype=np.float64)
        canvas[m] = (1 - alpha) * canvas[m] + alpha * tint
        canvas[m & edge] = tint
    pad = 260 if edges else 0
    img = Image.new("RGB", (ids.shape[1] + pad, ids.shape[0]), "white")
    img.paste(Image.fromarray(canvas.clip(0, 255).astype(np.uint8)), (0, 0))
    draw = ImageDraw.Draw(img)
    for k, i in enumerate(found):
        ys, xs = np.nonzero(ids == i)
        text = f"{i}: {labels.get(i, '?')}"
        x, y = int(xs.mean()), int(ys.mean())
        draw.rectangle((x - 2, y - 6, x + 6 * len(text) + 2, y + 8), fill=(255, 255, 255))
        draw.text((x, y - 5), text, fill=_TINTS[k % len(_TINTS)])
    for n, e in enumerate(edges):
        draw.text((ids.shape[1] + 8, 8 + 14 * n), e, fill=(0, 0, 0))
    img.save(out)
    return out


def overlay_args(rgb: Path | None, masks: Path | None, out: Path) -> dict[str, Any]:
    if rgb is None or masks is None:
        raise ConfigError("--rgb needs --masks MASKS.png (instance ids; labels in MASKS.json)")
    if out.suffix.lower() != ".png":
        raise ConfigError(f"--rgb writes a PNG; --out must end in .png, got {out.name!r}")
    return {"rgb": rgb, "masks": masks, "out": out}
