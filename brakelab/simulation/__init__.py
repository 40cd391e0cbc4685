"""Simulation: joins vehicle data, physics and control into one time-stepped run."""
