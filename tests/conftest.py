"""Puts tests/ on the import path (pytest's prepend mode adds a conftest's folder), so that helpers shared
across test folders live in uniquely named ``*_support.py`` modules here (never imported from a conftest)."""
