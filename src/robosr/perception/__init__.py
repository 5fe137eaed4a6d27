"""RGB-D perception: observations to robosr scene graphs."""
