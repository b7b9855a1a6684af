"""The pybullet scene of docs/worlds.md: plane, Kuka iiwa, four 5 cm cubes, and pick-and-place moves.

DIRECT mode, no GUI. The tool tip (the end of the last link, pointing down) is driven to inverse-kinematics targets by position control;
a grasp is a fixed constraint between the end effector and the cube (as in Diffuser's Kuka
environment), created at the cube's current offset so nothing jumps; after a release the scene is
stepped until every cube is at rest.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet as p
import pybullet_data

from adapters.kuka.episodes import CUBE
from adapters.pybullet_client import PybulletClient

COLOUR_RGBA = {"red": (0.9, 0.1, 0.1, 1), "green": (0.1, 0.75, 0.2, 1), "blue": (0.1, 0.3, 0.9, 1),
               "yellow": (0.95, 0.85, 0.1, 1)}
EE_LINK = 6
DOWN = p.getQuaternionFromEuler([0.0, -math.pi, 0.0])  # the flange points at the table
TOOL_OFFSET = 0.048  # the last link's tip lies this far past its frame (its collision box, pointing down)
GRIP_GAP = 0.003  # tip to cube top while holding
REST_POSE = [0.0, 0.4, 0.0, -1.6, 0.0, 1.1, 0.0]


@dataclass
class SimStats:
    physics_steps: int = 0
    physics_seconds: float = 0.0


class KukaScene(PybulletClient):
    """One pybullet client holding the robot and the cubes of an episode."""

    def __init__(self, time_step: float = 1.0 / 240.0):
        super().__init__()
        self.time_step = time_step
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.client)
        p.setGravity(0, 0, -9.81, physicsClientId=self.client)
        p.setTimeStep(time_step, physicsClientId=self.client)
        self.plane = p.loadURDF("plane.urdf", physicsClientId=self.client)
        self.robot = p.loadURDF("kuka_iiwa/model.urdf", [0, 0, 0], useFixedBase=True, physicsClientId=self.client)
        self.joints = list(range(p.getNumJoints(self.robot, physicsClientId=self.client)))
        self.cubes: dict[str, int] = {}
        self.grasp: int | None = None
        self.held: str | None = None
        self.stats = SimStats()
        self.film: Callable[[np.ndarray], None] | None = None  # set to film every ``frame_every`` steps
        self.frame_every = 60

    # -- scene ---------------------------------------------------------------------------------
    def reset(self, blocks: dict[str, tuple[float, float]]) -> None:
        if self.grasp is not None:
            p.removeConstraint(self.grasp, physicsClientId=self.client)
            self.grasp, self.held = None, None
        for body in self.cubes.values():
            p.removeBody(body, physicsClientId=self.client)
        self.cubes = {}
        for j, q in zip(self.joints, REST_POSE):
            p.resetJointState(self.robot, j, q, physicsClientId=self.client)
            p.setJointMotorControl2(self.robot, j, p.POSITION_CONTROL, targetPosition=q, force=500,
                                    physicsClientId=self.client)
        half = CUBE / 2
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[half] * 3, physicsClientId=self.client)
        for name, (x, y) in blocks.items():
            visual = p.createVisualShape(p.GEOM_BOX, halfExtents=[half] * 3, rgbaColor=COLOUR_RGBA[name],
                                         physicsClientId=self.client)
            body = p.createMultiBody(0.1, shape, visual, [x, y, half], physicsClientId=self.client)
            p.changeDynamics(body, -1, lateralFriction=1.0, spinningFriction=0.01, physicsClientId=self.client)
            self.cubes[name] = body
        self.settle()

    def block_positions(self) -> dict[str, tuple[float, float, float]]:
        return {n: tuple(float(v) for v in p.getBasePositionAndOrientation(b, physicsClientId=self.client)[0])
                for n, b in self.cubes.items()}

    def ee_position(self) -> np.ndarray:
        """The tool tip: the end-effector frame moved ``TOOL_OFFSET`` along its axis (down)."""
        frame = np.array(p.getLinkState(self.robot, EE_LINK, computeForwardKinematics=True,
                                        physicsClientId=self.client)[4])
        return frame - (0.0, 0.0, TOOL_OFFSET)

    # -- dynamics ------------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        import time

        started = time.perf_counter()
        for _ in range(n):
            p.stepSimulation(physicsClientId=self.client)
        self.stats.physics_steps += n
        self.stats.physics_seconds += time.perf_counter() - started
        if self.film is not None and self.stats.physics_steps % self.frame_every < n:
            self.film(self.render())

    def settle(self, max_steps: int = 480, tol: float = 1e-3) -> None:
        """Step until every free cube is at rest (or ``max_steps``)."""
        for _ in range(max_steps // 12):
            self.step(12)
            moving = [b for n, b in self.cubes.items() if n != self.held and np.linalg.norm(
                p.getBaseVelocity(b, physicsClientId=self.client)[0]) > tol]
            if not moving:
                return

    def move_ee(self, target, max_steps: int = 720, tol: float = 0.004) -> bool:
        """Drive the tool tip to ``target`` (x, y, z), pointing down. True when it got there."""
        target = [float(v) for v in target]
        frame_target = [target[0], target[1], target[2] + TOOL_OFFSET]
        for _ in range(max_steps // 8):
            q = p.calculateInverseKinematics(self.robot, EE_LINK, frame_target, DOWN, maxNumIterations=100,
                                             residualThreshold=1e-5, physicsClientId=self.client)
            for j, qj in zip(self.joints, q):
                p.setJointMotorControl2(self.robot, j, p.POSITION_CONTROL, targetPosition=qj, force=500,
                                        maxVelocity=2.0, physicsClientId=self.client)
            self.step(8)
            if np.linalg.norm(self.ee_position() - target) < tol:
                return True
        return False

    def grip(self, name: str) -> None:
        """Hold ``name`` by a fixed constraint at its current offset from the end effector."""
        body = self.cubes[name]
        ee_pos, ee_orn = p.getLinkState(self.robot, EE_LINK, physicsClientId=self.client)[4:6]
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        inv_pos, inv_orn = p.invertTransform(ee_pos, ee_orn)
        rel_pos, rel_orn = p.multiplyTransforms(inv_pos, inv_orn, pos, orn)
        self.grasp = p.createConstraint(self.robot, EE_LINK, body, -1, p.JOINT_FIXED, [0, 0, 0], rel_pos, [0, 0, 0],
                                        rel_orn, physicsClientId=self.client)
        p.changeConstraint(self.grasp, maxForce=200, physicsClientId=self.client)
        self.held = name

    def release(self) -> None:
        if self.grasp is not None:
            p.removeConstraint(self.grasp, physicsClientId=self.client)
        self.grasp, self.held = None, None
        self.settle()

    def render(self, width: int = 320, height: int = 240) -> np.ndarray:
        """An RGB frame from a fixed camera in front of the robot (TinyRenderer)."""
        view = p.computeViewMatrix(cameraEyePosition=[1.25, 0.0, 0.75], cameraTargetPosition=[0.5, 0.0, 0.05],
                                   cameraUpVector=[0, 0, 1], physicsClientId=self.client)
        proj = p.computeProjectionMatrixFOV(fov=50, aspect=width / height, nearVal=0.05, farVal=5.0,
                                            physicsClientId=self.client)
        _, _, rgba, _, _ = p.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER,
                                            physicsClientId=self.client)
        return np.asarray(rgba, np.uint8).reshape(height, width, 4)[..., :3].copy()
