"""Open-vocabulary segmentation through transformers (CLIPSeg), registered as the ``clipseg`` backend.

The model comes from a local folder (``model_path``: a ``CLIPSegForImageSegmentation`` checkpoint with
its processor, e.g. ``CIDAS/clipseg-rd64-refined`` downloaded beforehand — nothing is fetched at run
time).  For each category prompt the model gives a per-pixel logit map; a pixel belongs to the
most likely prompt above ``threshold``; instances are the connected components of each category
(scipy) with at least ``min_pixels`` pixels; the score is the mean probability over the instance and
the colour the GSR palette colour nearest to its mean RGB.  Only masks, categories, colours and
scores come out — robosr names the objects.  Needs ``pip install 'robosr[training,perception]'``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from robosr.errors import ConfigError, FrameError
from robosr.perception.frame import Label
from robosr.perception.segment import SEGMENTERS, SegmenterConfig

if TYPE_CHECKING:
    import numpy as np

    from robosr.perception.frame import Frame

PALETTE = {"red": (200, 40, 40), "yellow": (230, 200, 40), "blue": (40, 90, 210), "green": (50, 170, 60),
           "white": (235, 235, 235), "black": (30, 30, 30)}
DEFAULT_PROMPTS = ("cube", "mug", "box", "lid_box", "short_cabinet", "drawer", "milk", "popcorn", "yellow_book",
                   "ketchup", "plate", "bowl")


def nearest_colour(rgb: Any) -> str:
    r, g, b = (float(x) for x in rgb)
    return min(PALETTE, key=lambda c: (PALETTE[c][0] - r) ** 2 + (PALETTE[c][1] - g) ** 2 + (PALETTE[c][2] - b) ** 2)


class ClipSegSegmenter:
    def __init__(self, cfg: ClipSegConfig) -> None:
        if not cfg.model_path:
            raise ConfigError("clipseg: model_path is required (a local CLIPSeg checkpoint folder)")
        try:
            import torch
            from transformers import CLIPSegForImageSegmentation, CLIPSegProcessor
        except ImportError as exc:
            raise ConfigError(f"clipseg needs torch and transformers ({exc}); pip install 'robosr[training]'") \
                from None
        try:
            self.model = CLIPSegForImageSegmentation.from_pretrained(cfg.model_path, local_files_only=True)
            self.processor = CLIPSegProcessor.from_pretrained(cfg.model_path, local_files_only=True)
        except (OSError, ValueError) as exc:
            raise ConfigError(f"clipseg: cannot load a CLIPSeg model from {cfg.model_path!r}: {exc}") from None
        self.model.eval().to(cfg.device)
        self.cfg = cfg
        self._torch = torch

    def segment(self, frame: Frame) -> tuple[np.ndarray, dict[int, Label]]:
        import numpy as np
        from scipy import ndimage

        if frame.rgb is None:
            raise FrameError("the clipseg segmenter needs the RGB image of the frame")
        torch = self._torch
        prompts = list(self.cfg.prompts)
        h, w = frame.rgb.shape[:2]
        inputs = self.processor(text=prompts, images=[frame.rgb] * len(prompts), return_tensors="pt", padding=True)
        with torch.no_grad():
            logits = self.model(**{k: v.to(self.cfg.device) for k, v in inputs.items()}).logits
        if logits.ndim == 2:
            logits = logits[None]
        prob = torch.sigmoid(torch.nn.functional.interpolate(logits[:, None].float(), size=(h, w), mode="bilinear",
                                                             align_corners=False))[:, 0].cpu().numpy()
        best = prob.argmax(0)
        best_p = prob.max(0)
        masks = np.zeros((h, w), dtype=np.int64)
        labels: dict[int, Label] = {}
        next_id = 1
        for k, cat in enumerate(prompts):
            comp, n = ndimage.label((best == k) & (best_p >= self.cfg.threshold))
            for c in range(1, n + 1):
                sel = comp == c
                if int(sel.sum()) < self.cfg.min_pixels:
                    continue
                masks[sel] = next_id
                labels[next_id] = Label(cat, nearest_colour(frame.rgb[sel].mean(0)), float(best_p[sel].mean()))
                next_id += 1
        return masks, labels


@SEGMENTERS.register("clipseg")
@dataclass(frozen=True)
class ClipSegConfig(SegmenterConfig):
    """Open-vocabulary masks from a local CLIPSeg checkpoint (see the module docstring)."""

    name: ClassVar[str] = "clipseg"
    model_path: str = ""
    prompts: tuple[str, ...] = DEFAULT_PROMPTS
    threshold: float = 0.5
    min_pixels: int = 20
    device: str = "cpu"

    def build(self) -> ClipSegSegmenter:
        return ClipSegSegmenter(self)


__all__ = ["DEFAULT_PROMPTS", "ClipSegConfig", "ClipSegSegmenter", "nearest_colour"]
