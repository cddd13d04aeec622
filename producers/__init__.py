"""Simulated sensors and users: seeded generators of events on a simulated clock."""
