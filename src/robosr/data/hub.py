"""``robosr data push``: upload a finished, intact build to the Hugging Face Hub (``huggingface_hub``).

Uploads the card, the Parquet file sets and the manifest (so ``robosr data verify`` can check the
checksums of a downloaded copy); the dedup keys and JSONL copies stay local.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from robosr.errors import ConfigError, DataError

UPLOAD = ["README.md", "data/*.parquet", ".robosr/manifest.json"]


def push(out: str | Path, repo_id: str, *, private: bool = False, token: str | None = None,
         revision: str | None = None, api: Any = None) -> str:
    """Create (if needed) the dataset repo ``repo_id`` and upload the build; returns the commit URL."""
    from robosr.data.engine import chunk_damage, load_manifest

    out = Path(out)
    if not out.is_dir():
        raise DataError(f"{out} is not a directory; expected a dataset built by 'robosr data build'")
    if repo_id.count("/") != 1 or not all(repo_id.split("/")):
        raise ConfigError(f"--repo {repo_id!r}: expected 'user_or_org/name'")
    man = load_manifest(out)
    if man is None:
        raise DataError(f"{out} has no .robosr/manifest.json; build it with 'robosr data build'")
    if not man["complete"]:
        raise DataError(f"{out} is an unfinished build; rerun the same 'robosr data build' command first")
    damaged = [d for e in man["chunks"] for d in chunk_damage(out, e)]
    if damaged:
        raise DataError(f"{out}: {len(damaged)} damaged file(s), e.g. {damaged[0]}; rerun 'robosr data build' to "
                        "rebuild them before pushing")
    if api is None:
        try:
            from huggingface_hub import HfApi
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ConfigError("robosr data push needs huggingface_hub: pip install 'robosr[data]'") from exc
        api = HfApi(token=token)
    api.create_repo(repo_id, repo_type="dataset", private=private, exist_ok=True)
    info = api.upload_folder(folder_path=str(out), repo_id=repo_id, repo_type="dataset", revision=revision,
                             allow_patterns=UPLOAD, commit_message=f"robosr data build ({sum(man['counts'].values())} "
                                                                   "samples)")
    return str(getattr(info, "commit_url", info))
