"""The data engine: Manip-Cognition-style training data verified by the world model.

Sources (``robosr.data.sources``) turn work units into episodes; :mod:`robosr.data.decompose`
cuts episodes into the paper's six sample types; :mod:`robosr.data.engine` builds sharded,
deduplicated, split Parquet datasets; :mod:`robosr.data.verify` re-checks them.  pyarrow, ray and
the optional source packages are imported only where used.
"""

from robosr.data.config import BuildConfig, preset
from robosr.data.records import COLUMNS, Dynamics, Episode, TaskType

__all__ = ["COLUMNS", "BuildConfig", "Dynamics", "Episode", "TaskType", "preset"]
