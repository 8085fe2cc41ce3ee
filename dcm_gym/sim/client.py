"""The simulator wrapper: the one object that owns a PyBullet physics client.

Every PyBullet call of dcm_gym goes through :class:`Simulation` (or the :attr:`Simulation.physics`
client it owns). It runs in ``DIRECT`` mode (no GUI) with a fixed time step, keeps a name -> body
id map of what it built, renders RGB frames with the software renderer and closes idempotently.
"""

from __future__ import annotations

import numpy as np
import pybullet
from pybullet_utils import bullet_client

from dcm_gym._validation import as_float_array, as_point, finite_scalar, positive_scalar
from dcm_gym.errors import InvalidArgumentError

__all__ = ["Simulation"]


class Simulation:
    """A PyBullet world in DIRECT mode: static bodies, a time step, rendering.

    Args:
        time_step: physics step in s (default 1 ms, 1 kHz).
        gravity: gravitational acceleration magnitude in m/s^2, acting along world -z.
        solver_iterations: constraint-solver iterations per step.

    Attributes:
        physics: the ``BulletClient`` (use only inside ``dcm_gym.sim``).
        bodies: name -> PyBullet body id of every body added.
        time: simulated time since construction, in s.
    """

    def __init__(
        self, time_step: float = 1e-3, gravity: float = 9.81, solver_iterations: int = 50
    ) -> None:
        self.time_step = positive_scalar("time_step", time_step)
        self.gravity = positive_scalar("gravity", gravity)
        if int(solver_iterations) < 1:
            raise InvalidArgumentError(f"solver_iterations: must be >= 1, got {solver_iterations}")
        self.physics = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)
        self.physics.resetSimulation()
        self.physics.setGravity(0.0, 0.0, -self.gravity)
        self.physics.setPhysicsEngineParameter(
            fixedTimeStep=self.time_step,
            numSolverIterations=int(solver_iterations),
            numSubSteps=0,
            deterministicOverlappingPairs=1,
        )
        self.bodies: dict[str, int] = {}
        self.time = 0.0
        self._closed = False

    # ------------------------------------------------------------------ world building
    def _register(self, name: str, body: int) -> int:
        if name in self.bodies:
            raise InvalidArgumentError(f"name: a body called {name!r} already exists")
        self.bodies[name] = body
        return body

    def add_ground(self, friction: float = 1.0, name: str = "ground", height: float = 0.0) -> int:
        """Add the static ground plane ``z = height`` (m) with the given friction coefficient."""
        shape = self.physics.createCollisionShape(pybullet.GEOM_PLANE)
        visual = self.physics.createVisualShape(
            pybullet.GEOM_BOX, halfExtents=[5.0, 5.0, 0.001], rgbaColor=[0.85, 0.85, 0.8, 1.0]
        )
        body = self.physics.createMultiBody(
            0.0, shape, visual, [0.0, 0.0, finite_scalar("height", height)]
        )
        self.physics.changeDynamics(body, -1, lateralFriction=positive_scalar("friction", friction))
        return self._register(name, body)

    def add_box(
        self,
        name: str,
        center,
        half_extents,
        friction: float = 1.0,
        rgba=(0.6, 0.5, 0.4, 1.0),
        quaternion=(0.0, 0.0, 0.0, 1.0),
    ) -> int:
        """Add a static box: centre and half extents in m, orientation ``(x, y, z, w)``."""
        center = as_point("center", center)
        half = as_float_array("half_extents", half_extents, (3,))
        if np.any(half <= 0.0):
            raise InvalidArgumentError(f"half_extents: must be > 0, got {half.tolist()}")
        shape = self.physics.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half.tolist())
        visual = self.physics.createVisualShape(
            pybullet.GEOM_BOX, halfExtents=half.tolist(), rgbaColor=list(rgba)
        )
        quat = as_float_array("quaternion", quaternion, (4,))
        body = self.physics.createMultiBody(
            0.0, shape, visual, center.tolist(), (quat / np.linalg.norm(quat)).tolist()
        )
        self.physics.changeDynamics(body, -1, lateralFriction=positive_scalar("friction", friction))
        return self._register(name, body)

    def add_sphere(
        self, name: str, center, radius: float, friction: float = 1.0, rgba=(0.7, 0.3, 0.3, 1.0)
    ) -> int:
        """Add a static sphere; centred on the ground it acts as a hemisphere obstacle."""
        center = as_point("center", center)
        radius = positive_scalar("radius", radius)
        shape = self.physics.createCollisionShape(pybullet.GEOM_SPHERE, radius=radius)
        visual = self.physics.createVisualShape(
            pybullet.GEOM_SPHERE, radius=radius, rgbaColor=list(rgba)
        )
        body = self.physics.createMultiBody(0.0, shape, visual, center.tolist())
        self.physics.changeDynamics(body, -1, lateralFriction=positive_scalar("friction", friction))
        return self._register(name, body)

    def load_urdf(self, name: str, path: str, position, flags: int = 0) -> int:
        """Load a URDF file at a base position (m) and register it under ``name``."""
        position = as_point("position", position)
        body = self.physics.loadURDF(
            str(path),
            position.tolist(),
            [0.0, 0.0, 0.0, 1.0],
            useFixedBase=False,
            flags=flags | pybullet.URDF_USE_INERTIA_FROM_FILE,
        )
        return self._register(name, body)

    # ------------------------------------------------------------------ running
    def step(self, count: int = 1) -> None:
        """Advance the physics by ``count`` fixed time steps."""
        for _ in range(int(count)):
            self.physics.stepSimulation()
        self.time += int(count) * self.time_step

    def contact_points(self, body_a: int, body_b: int | None = None, link_a: int | None = None):
        """PyBullet contact points of ``body_a`` (optionally with ``body_b`` / on ``link_a``)."""
        kwargs = {"bodyA": body_a}
        if body_b is not None:
            kwargs["bodyB"] = body_b
        if link_a is not None:
            kwargs["linkIndexA"] = link_a
        return self.physics.getContactPoints(**kwargs)

    def render(
        self,
        width: int = 320,
        height: int = 240,
        target=(0.3, 0.0, 0.6),
        distance: float = 2.4,
        yaw: float = 30.0,
        pitch: float = -20.0,
    ) -> np.ndarray:
        """Render an RGB frame with the software (tiny) renderer.

        Args:
            width: image width in pixels.
            height: image height in pixels.
            target: camera target point in the world frame, in m.
            distance: camera distance from the target, in m.
            yaw: camera yaw in degrees.
            pitch: camera pitch in degrees.

        Returns:
            ``(height, width, 3)`` uint8 array.
        """
        width, height = int(width), int(height)
        if width < 1 or height < 1:
            raise InvalidArgumentError(f"width, height: must be >= 1, got {width}x{height}")
        view = self.physics.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=list(as_point("target", target)),
            distance=positive_scalar("distance", distance),
            yaw=float(yaw),
            pitch=float(pitch),
            roll=0.0,
            upAxisIndex=2,
        )
        proj = self.physics.computeProjectionMatrixFOV(
            fov=50.0, aspect=width / height, nearVal=0.05, farVal=20.0
        )
        _, _, rgba, _, _ = self.physics.getCameraImage(
            width, height, view, proj, renderer=pybullet.ER_TINY_RENDERER
        )
        image = np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))
        return np.ascontiguousarray(image[:, :, :3])

    @property
    def connected(self) -> bool:
        """True until :meth:`close`."""
        return not self._closed and self.physics.isConnected()

    def close(self) -> None:
        """Disconnect from the physics server (idempotent)."""
        if not self._closed:
            self._closed = True
            try:
                if self.physics.isConnected():
                    self.physics.disconnect()
            except pybullet.error:  # pragma: no cover - already gone
                pass

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - best effort at interpreter exit
        try:
            self.close()
        except Exception:
            pass
