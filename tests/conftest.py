"""Shared test setup."""

# Choose the headless OpenGL backend before any test module imports mujoco or dm_control.
import dressing_sim._gl  # noqa: F401
