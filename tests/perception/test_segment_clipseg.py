"""The optional transformers segmenter: loading and running a tiny randomly initialised CLIPSeg."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from robosr.errors import ConfigError, FrameError
from robosr.perception.frame import Frame
from robosr.perception.segment import SEGMENTERS

torch = pytest.importorskip("torch")
transformers = pytest.importorskip("transformers")


def _tiny_clipseg(path: Path) -> None:
    from transformers import (
        CLIPSegConfig,
        CLIPSegForImageSegmentation,
        CLIPSegProcessor,
        CLIPTokenizer,
        ViTImageProcessorPil,
    )

    chars = [chr(c) for c in range(33, 127)]
    vocab = {c: i for i, c in enumerate(chars)}
    vocab.update({c + "</w>": len(chars) + i for i, c in enumerate(chars)})
    vocab["<|startoftext|>"], vocab["<|endoftext|>"] = len(vocab), len(vocab) + 1
    path.mkdir()
    (path / "vocab.json").write_text(json.dumps(vocab))
    (path / "merges.txt").write_text("#version: 0.2\n")
    tok = CLIPTokenizer(str(path / "vocab.json"), str(path / "merges.txt"))
    proc = CLIPSegProcessor(image_processor=ViTImageProcessorPil(size={"height": 32, "width": 32}), tokenizer=tok)
    eos = vocab["<|endoftext|>"]
    cfg = CLIPSegConfig(
        text_config={"vocab_size": len(vocab), "hidden_size": 16, "intermediate_size": 32, "num_hidden_layers": 1,
                     "num_attention_heads": 2, "max_position_embeddings": 32, "bos_token_id": eos - 1,
                     "eos_token_id": eos, "pad_token_id": eos},
        vision_config={"hidden_size": 16, "intermediate_size": 32, "num_hidden_layers": 2, "num_attention_heads": 2,
                       "image_size": 32, "patch_size": 8},
        projection_dim=16, reduce_dim=8, extract_layers=[1], decoder_num_attention_heads=2,
        decoder_intermediate_size=16)
    torch.manual_seed(0)
    CLIPSegForImageSegmentation(cfg).save_pretrained(path)
    proc.save_pretrained(path)


def test_clipseg_backend_loads_a_local_model_and_gives_labelled_masks(tmp_path: Path) -> None:
    _tiny_clipseg(tmp_path / "m")
    seg = SEGMENTERS.get("clipseg")(model_path=str(tmp_path / "m"), prompts=("cube", "mug"),  # type: ignore[call-arg]
                                    threshold=0.0, min_pixels=1).build()
    rgb = np.zeros((24, 32, 3), dtype=np.uint8)
    rgb[4:12, 4:12] = (200, 40, 40)
    frame = Frame(np.ones((24, 32)), np.zeros((24, 32), dtype=np.int64), {}, rgb)
    masks, labels = seg.segment(frame)
    assert masks.shape == (24, 32) and labels  # threshold 0: every pixel belongs to some prompt
    assert set(np.unique(masks)) - {0} == set(labels)
    assert {lb.category for lb in labels.values()} <= {"cube", "mug"}
    assert all(0.0 <= lb.score <= 1.0 and lb.colour for lb in labels.values())
    with pytest.raises(FrameError, match="needs the RGB image"):
        seg.segment(Frame(frame.depth, frame.masks, {}))


def test_clipseg_backend_errors_name_the_problem(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="model_path is required"):
        SEGMENTERS.get("clipseg")().build()
    with pytest.raises(ConfigError, match="cannot load a CLIPSeg model"):
        SEGMENTERS.get("clipseg")(model_path=str(tmp_path / "nothing")).build()  # type: ignore[call-arg]
