"""File formats: URDF (:mod:`icubkin.io.urdf`) and MuJoCo's MJCF (:mod:`icubkin.io.mjcf`)."""
