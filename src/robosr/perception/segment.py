"""Segmentation backends: registered config classes whose ``build()`` gives a segmenter.

A segmenter turns a frame into instance masks with category, colour and score — never names
(robosr names objects and keeps their identities, :mod:`robosr.perception.track`).  ``masks`` (the
default) passes through masks that come with the frame (a simulator's, or any external segmenter's
``masks.png`` + ``masks.json``); ``clipseg`` (:mod:`robosr.perception.segment_clipseg`, optional, needs
torch and transformers) segments RGB with an open-vocabulary model from a local folder.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, Protocol

from robosr.errors import FrameError
from robosr.registry import Registry

if TYPE_CHECKING:
    import numpy as np

    from robosr.perception.frame import Frame, Label


class Segmenter(Protocol):
    def segment(self, frame: Frame) -> tuple[np.ndarray, dict[int, Label]]:
        """``(instance id image, labels)`` for the frame."""
        ...


@dataclass(frozen=True)
class SegmenterConfig:
    name: ClassVar[str] = ""

    def build(self) -> Segmenter:  # pragma: no cover - abstract
        raise NotImplementedError


SEGMENTERS: Registry[type[SegmenterConfig]] = Registry("segmenter")


class GivenMasks:
    """Uses the frame's own masks, dropping instances below ``min_score``."""

    def __init__(self, min_score: float) -> None:
        self.min_score = min_score

    def segment(self, frame: Frame) -> tuple[np.ndarray, dict[int, Label]]:
        if frame.masks is None:
            raise FrameError("the 'masks' segmenter needs a mask image with the frame")
        labels = {i: lb for i, lb in frame.labels.items() if lb.score >= self.min_score}
        masks = frame.masks
        if len(labels) != len(frame.labels):
            import numpy as np

            masks = np.where(np.isin(masks, list(labels)), masks, 0)
        return masks, dict(labels)


@SEGMENTERS.register("masks")
@dataclass(frozen=True)
class MasksConfig(SegmenterConfig):
    """Given masks (the default backend)."""

    name: ClassVar[str] = "masks"
    min_score: float = 0.0

    def build(self) -> GivenMasks:
        return GivenMasks(self.min_score)


__all__ = ["SEGMENTERS", "GivenMasks", "MasksConfig", "Segmenter", "SegmenterConfig"]

# optional backends register themselves; their heavy imports happen only in ``build()``
import robosr.perception.segment_clipseg  # noqa: E402, F401
