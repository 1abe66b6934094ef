"""The cart base of the bundled model: a track (prismatic q1) carrying a pan (q2, about the
vertical Z0) and tilt (q3) platform, η = (q1, q2, q3)."""

#: Platform rotational axes: name → index into η = (q1, q2, q3).
CART_ROTATION_AXES: dict[str, int] = {"pan": 1, "tilt": 2}
