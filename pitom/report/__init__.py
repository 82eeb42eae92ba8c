"""Figures and reports; the only package that imports matplotlib (lazily, inside functions)."""

from .figures import plot_step_response

__all__ = ["plot_step_response"]
