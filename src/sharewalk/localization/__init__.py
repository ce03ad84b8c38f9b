"""Localization: odometry (§3.2) with covariance; EKF with landmarks comes with chapter 8."""

from .odometry import OdometryEstimator, OdometryParams, OdometryState, odometry_update

__all__ = ["OdometryEstimator", "OdometryParams", "OdometryState", "odometry_update"]
