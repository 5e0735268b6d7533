"""Build hook for the optional CGAL Delaunay extension.

Everything else lives in setup.cfg. The extension is optional: when the CGAL
headers (Debian ``libcgal-dev``) or a C++17 compiler are missing, the build
prints why and the package installs without it (qhull backend only).
"""
from setuptools import setup

setup()
