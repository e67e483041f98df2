"""Reproductions of the seed's experiments (chapter 6), as data and as text."""
