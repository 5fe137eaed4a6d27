"""The ``robosr`` command line (thin: every command imports its package lazily)."""
