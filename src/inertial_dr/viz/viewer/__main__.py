"""``python -m inertial_dr.viz.viewer --serve HOST PORT``: the meshcat server child."""

import sys

from inertial_dr.viz.viewer.server import main

sys.exit(main(sys.argv[1:]))
