"""Ground truth for perception: layout of world states, a numpy ray caster, noise, clutter scenes."""
