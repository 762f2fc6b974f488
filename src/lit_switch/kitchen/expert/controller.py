"""Tool-point controller: a Cartesian (or joint) target -> the env's 9-d velocity action.

FrankaKitchen-v1 turns an action a in [-1, 1]^9 into a position-servo target
``q_obs + 2 a dt`` (dt = 0.08 s) with no gravity compensation (shared notes, kitchen-env.md).
The controller solves damped least squares on the geometric Jacobian of a tool point, drops
joints that would cross their effective limits, adds a gravity feed-forward, saturates the arm
command without bending its direction, and adds temporally correlated (AR(1)) action noise.
"""

from __future__ import annotations

import mujoco
import numpy as np

DT = 0.08  # env step: frame_skip 40 x timestep 0.002
ACTION_SCALE = 2.0 * DT  # action 1.0 moves the servo target 0.16 rad (or m) per step
SERVO_FRACTION = 0.55  # a joint covers about half of each commanded step within one dt
DLS_LAMBDA = 0.05
LIMIT_MARGIN = 0.03
TOOL_OFFSET = 0.02  # tool point = end_effector site + 2 cm along the site's z axis
Q_POSTURE = np.array([0.0, -1.3, 1.6, -2.2, 0.3, 1.2, 1.6])
K_POST_FREE = 0.2  # posture pull in free space (pre-points, retreats, vias)
K_POST_CONTACT = 0.05
FREE_SPACE_VMAX = 0.0395  # a move at least this fast counts as free space
JOINT_STEP_MAX = 0.12  # rad per step in joint-space mode (transits)

# Reference orientation R_FWD (columns = site axes in world): site x = world +z (palm up),
# site y = world +x (finger separation), site z = world +y (approach toward the kitchen).
R_FWD = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])

OPEN = 1.0
CLOSED = -1.0


def rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_error(r_target: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Axis-angle vector (3,) of r_target @ r.T, the world-frame rotation still to go."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, (r_target @ r.T).reshape(-1))
    if quat[0] < 0.0:
        quat = -quat
    vec = quat[1:]
    sin_half = np.linalg.norm(vec)
    if sin_half < 1e-12:
        return np.zeros(3)
    angle = 2.0 * np.arctan2(sin_half, quat[0])
    return vec / sin_half * angle


def _cap(v: np.ndarray, limit: float) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v * (limit / n) if n > limit else v


class ToolController:
    """Maps targets to actions for one FrankaKitchen-v1 env (its unwrapped MuJoCo model/data).

    Args:
        env: the gymnasium env from ``kitchen.env.make_env``.
        rng: the expert's generator (action noise).
        noise: std of the arm action noise (action units).
        noise_corr: AR(1) coefficient of the noise (0 = white); the marginal std stays ``noise``.
    """

    def __init__(self, env, rng: np.random.Generator, noise: float = 0.05,
                 noise_corr: float = 0.5) -> None:
        base = env.unwrapped
        self.model = base.model
        self.data = base.data
        self.rng = rng
        self.noise = float(noise)
        self.noise_corr = float(noise_corr)
        self._noise_state = np.zeros(7)
        self.site_id = self.model.site("end_effector").id
        self.body_id = int(self.model.site_bodyid[self.site_id])
        bounds = base.robot_env.robot_pos_bound[:7]
        rng_model = self.model.jnt_range[:7]
        self.lo = np.maximum(bounds[:, 0], rng_model[:, 0]) + LIMIT_MARGIN
        self.hi = np.minimum(bounds[:, 1], rng_model[:, 1]) - LIMIT_MARGIN
        self.kp = self.model.actuator_gainprm[:7, 0].copy()
        self.last_intended: np.ndarray | None = None  # the latest action before its noise
        self.last_action: np.ndarray | None = None  # the latest action as returned (noise included)
        self._jacp = np.zeros((3, self.model.nv))
        self._jacr = np.zeros((3, self.model.nv))

    # ---- kinematics -------------------------------------------------------------------
    @property
    def q(self) -> np.ndarray:
        """Noise-free arm joint positions (7,)."""
        return self.data.qpos[:7].copy()

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Tool point (3,) and site orientation (3, 3) in world coordinates."""
        r = self.data.site_xmat[self.site_id].reshape(3, 3).copy()
        p = self.data.site_xpos[self.site_id] + TOOL_OFFSET * r[:, 2]
        return p, r

    def _jacobian(self, p: np.ndarray) -> np.ndarray:
        mujoco.mj_jac(self.model, self.data, self._jacp, self._jacr, p, self.body_id)
        return np.vstack([self._jacp[:, :7], self._jacr[:, :7]])

    # ---- actions ----------------------------------------------------------------------
    def cartesian_action(self, p_target: np.ndarray, r_target: np.ndarray | None,
                         grip: float, vmax: float, wmax: float,
                         k_post: float | None = None) -> np.ndarray:
        """One step toward (p_target, r_target): (9,) float64 action in [-1, 1]."""
        p, r = self.tool_pose()
        e_p = _cap(p_target - p, vmax)
        e_r = np.zeros(3) if r_target is None else _cap(rotation_error(r_target, r), wmax)
        if k_post is None:
            k_post = K_POST_FREE if vmax >= FREE_SPACE_VMAX else K_POST_CONTACT
        dq = self._dls(self._jacobian(p), np.concatenate([e_p, e_r]), k_post)
        return self._finish(dq, grip)

    def joint_action(self, q_ref: np.ndarray, grip: float,
                     step_max: float = JOINT_STEP_MAX) -> np.ndarray:
        """One joint-space step toward q_ref (7,), largest joint step <= step_max."""
        dq = np.clip(q_ref, self.lo, self.hi) - self.q
        m = float(np.max(np.abs(dq)))
        if m > step_max:
            dq *= step_max / m
        return self._finish(dq, grip)

    def _dls(self, jac: np.ndarray, err: np.ndarray, k_post: float) -> np.ndarray:
        """Joint-limit-aware damped least squares with a null-space posture pull."""
        q = self.q
        active = np.ones(7, dtype=bool)
        dq = np.zeros(7)
        for _ in range(4):
            ja = jac[:, active]
            jj = ja @ ja.T + DLS_LAMBDA**2 * np.eye(6)
            pinv = ja.T @ np.linalg.solve(jj, np.eye(6))
            null = np.eye(ja.shape[1]) - pinv @ ja
            dq = np.zeros(7)
            dq[active] = pinv @ err + null @ (k_post * (Q_POSTURE - q)[active])
            nxt = q + dq
            out = active & (((nxt < self.lo) & (dq < 0)) | ((nxt > self.hi) & (dq > 0)))
            if not out.any():
                break
            active &= ~out
            if not active.any():
                break
        # Dropped joints may only use the room left to their limit (none if already beyond).
        dq = np.clip(dq, np.minimum(self.lo - q, 0.0), np.maximum(self.hi - q, 0.0))
        dq[~active] = 0.0
        return dq

    def _finish(self, dq: np.ndarray, grip: float) -> np.ndarray:
        """Servo map, gravity feed-forward, direction-preserving saturation, noise, clip."""
        u = dq / (SERVO_FRACTION * ACTION_SCALE)
        f = self.data.qfrc_bias[:7] / (self.kp * ACTION_SCALE)
        # Largest s <= 1 with |s u_i + f_i| <= 1 for all joints: keeps the joint-space direction.
        moving = np.abs(u) > 1e-12
        room = (np.sign(u[moving]) - f[moving]) / u[moving]
        s = float(min(1.0, np.min(np.maximum(room, 0.0)))) if moving.any() else 1.0
        arm = s * u + f
        action = np.empty(9)
        action[7:] = grip
        action[:7] = arm
        self.last_intended = np.clip(action, -1.0, 1.0)  # the noise-free action (DART labels)
        if self.noise > 0.0:
            rho = self.noise_corr
            eps = self.rng.standard_normal(7)
            self._noise_state = rho * self._noise_state + np.sqrt(1.0 - rho**2) * eps
            action[:7] = arm + self.noise * self._noise_state
        self.last_action = np.clip(action, -1.0, 1.0)
        return self.last_action.copy()
