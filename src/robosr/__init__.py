"""robosr: robot task reasoning over structured scene graphs.

Importing the core package stays light (no torch/transformers/ray): heavy
dependencies are imported only inside ``robosr.training`` and friends.
"""

from robosr.errors import RobosrError

__version__ = "0.1.0"

__all__ = ["RobosrError", "__version__"]
