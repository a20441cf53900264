"""Nonlinear analyses: run-ups by IMEX Runge-Kutta with nonlinear films and dynamic rings."""
