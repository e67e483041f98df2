"""File formats: MuJoCo's MJCF (:mod:`icubkin.io.mjcf`)."""
