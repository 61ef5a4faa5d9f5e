"""Looking at a jump: the meshcat viewer, its loopback-only server, and the figures.

Optional at import time of :mod:`sim`: meshcat and matplotlib are imported where used.
"""
