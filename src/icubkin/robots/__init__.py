"""Robot models built from published tables."""
