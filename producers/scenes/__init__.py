"""Pure pybullet scene builders: the table, the laser paper's objects and the polo shirt."""
