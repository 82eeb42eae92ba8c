"""Metrics over simulation logs (residual vibration, tracking and path errors)."""

from .metrics import residual_vibration, tcp_positions, tracking_error

__all__ = ["residual_vibration", "tcp_positions", "tracking_error"]
