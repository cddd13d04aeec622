"""A pybullet DIRECT client with deterministic settings, one per consumer (never the shared default)."""

from __future__ import annotations

import pybullet as pb
import pybullet_data

GRAVITY = 9.81
SOLVER_RESIDUAL = 1e-4
"""The constraint solver stops iterating once no constraint's velocity error exceeds this (m/s or rad/s):
0.1 mm/s is far below anything a grasp can feel; pybullet's default 1e-7 keeps iterating resting contacts."""


def connect(time_step: float, solver_iterations: int = 50) -> int:
    """A new DIRECT client: fixed time step, fixed solver iterations, ordered pair processing, gravity."""
    client = pb.connect(pb.DIRECT)
    configure(client, time_step, solver_iterations)
    return client


def configure(client: int, time_step: float, solver_iterations: int = 50) -> None:
    """Reset a client to an empty world with the deterministic settings."""
    pb.resetSimulation(physicsClientId=client)
    pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    pb.setPhysicsEngineParameter(
        fixedTimeStep=time_step, numSolverIterations=solver_iterations, solverResidualThreshold=SOLVER_RESIDUAL,
        numSubSteps=0, deterministicOverlappingPairs=1, physicsClientId=client,
    )
    pb.setGravity(0.0, 0.0, -GRAVITY, physicsClientId=client)


def disconnect(client: int | None) -> None:
    """Close a client if it is still connected."""
    if client is not None and pb.isConnected(client):
        pb.disconnect(physicsClientId=client)
