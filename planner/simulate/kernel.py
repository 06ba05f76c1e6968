"""The integrator: velocity Verlet with the exponential-map attitude, run in
the compiled CasADi step map (or in numpy, the reference), window by window."""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, Optional, Union

import numpy as np
from numpy.typing import ArrayLike

from ..optimize import compiled
from .model import advance

if TYPE_CHECKING:
    from .model import Model

#: Steps whose tension-law constants are computed at once (numpy reference
#: integrator).
_CHUNK = 2048

#: Rows between two renormalisations of the quaternions, which are also the
#: points where a diverged simulation is caught.
RENORM_ROWS = 256

#: Steps unrolled into one call of the compiled step map (:func:`_step_block`):
#: long enough to hide the call (~1 us), short enough to build in ~30 ms and
#: stay in cache (128 and more run slower); divides ``RENORM_ROWS``, so a
#: block never straddles a renormalisation.
BLOCK = 32

#: Private switch: True runs the numpy reference integrator
#: (:func:`_reference_steps`) instead of the compiled CasADi step map
#: (:func:`_kernel_steps`); the tests compare the two.
_REFERENCE = False


#: Layout of one case's parameter vector of the compiled step map: the frame
#: exit points a_i and the attachment points b_i - delta (body frame, about G)
#: as 6 x 3 row-major, EA (N), beta (s), the inertia tensor and its inverse
#: (column-major), 1 / m, the weight -m g (N, along z) and the step dt (s).
_PARAM: dict[str, Union[int, slice]] = {
    "frame": slice(0, 18), "bc": slice(18, 36), "ea": slice(36, 42), "beta": 42,
    "inertia": slice(43, 52), "inertia_inv": slice(52, 61), "mass_inv": 61,
    "weight": 62, "dt": 63}
_N_PARAM = 64

#: The compiled step's state: x (3), q (4), the half-step velocities nu_half
#: (6) and the accelerations (6) of the step; its output at every step adds
#: the tensions (6) and the velocities at the step nu_half + dt acc / 2 (6).
_N_STATE, _N_OUT = 19, 31


def kernel_parameters(model: Model, dt: float) -> np.ndarray:
    """The (B, :data:`_N_PARAM`) parameter vectors of the compiled step
    map (layout :data:`_PARAM`), one row per case of ``model``, with the step dt (s)."""
    out = np.empty((model.shape, _N_PARAM))
    out[:, _PARAM["frame"]] = model.frame.ravel()
    out[:, _PARAM["bc"]] = model.bc.reshape(model.shape, 18)
    out[:, _PARAM["ea"]] = model.ea
    out[:, _PARAM["beta"]] = model.beta[:, 0]
    # Column-major, as casadi.reshape reads them.
    out[:, _PARAM["inertia"]] = model.inertia.transpose(0, 2, 1).reshape(model.shape, 9)
    out[:, _PARAM["inertia_inv"]] = \
        model.mass_inv[:, 3:, 3:].transpose(0, 2, 1).reshape(model.shape, 9)
    out[:, _PARAM["mass_inv"]] = model.mass_inv[:, 0, 0]
    out[:, _PARAM["weight"]] = model.gravity[:, 2]
    out[:, _PARAM["dt"]] = dt
    return out


def _step_expressions(s, c, p):
    """One velocity-Verlet step as CasADi SX expressions: the formulas of
    :func:`_reference_steps` (:func:`advance`, :meth:`Model.coefficients`,
    :meth:`Model.forces`, :meth:`Model.acceleration`) for one case.

    Parameters
    ----------
    s : SX (19,)
        State before the step (:data:`_N_STATE`).
    c : SX (12,)
        The unstretched lengths l0 (m) and their rates (m/s) at the new step.
    p : SX (64,)
        The case's parameters (:data:`_PARAM`).

    Returns
    -------
    SX (31,)
        The state after the step, its tensions (N) and velocities.
    """
    import casadi as ca
    x, q, nu_half, acc = s[0:3], s[3:7], s[7:13], s[13:19]
    l0, l0_dot = c[0:6], c[6:12]
    frame = ca.reshape(p[_PARAM["frame"]], 3, 6)                     # columns a_i
    bc = ca.reshape(p[_PARAM["bc"]], 3, 6)
    ea, beta = p[_PARAM["ea"]], p[_PARAM["beta"]]
    inertia = ca.reshape(p[_PARAM["inertia"]], 3, 3)
    inertia_inv = ca.reshape(p[_PARAM["inertia_inv"]], 3, 3)
    mass_inv, weight, dt = p[_PARAM["mass_inv"]], p[_PARAM["weight"]], p[_PARAM["dt"]]
    half = 0.5 * dt
    x, q = _sx_advance(x, q, nu_half, dt)
    nu_pred = nu_half + half * acc
    # Tension-law constants (Model.coefficients).
    k = ea / l0
    kb = beta * k
    c0 = -k * l0 - kb * l0_dot
    # Cable wrench (Model.forces).
    rot = _sx_rotation(q)
    u = ca.mtimes(rot.T, frame - ca.repmat(x, 1, 6)) - bc           # B_i -> A_i, body
    length = ca.sqrt(ca.sum1(u * u)).T
    u = u / ca.repmat(length.T, 3, 1)
    moment = ca.cross(bc, u, 1)                                       # b_i x u_i
    v_body = ca.mtimes(rot.T, nu_pred[0:3])
    l_dot = -(ca.mtimes(u.T, v_body) + ca.mtimes(moment.T, nu_pred[3:6]))
    tension = ca.fmax(k * length + kb * l_dot + c0, 0.0) * (length > l0)
    force = ca.mtimes(rot, ca.mtimes(u, tension)) + ca.vertcat(0.0, 0.0, weight)
    torque = ca.mtimes(moment, tension)
    # Newton-Euler (Model.acceleration).
    omega = nu_pred[3:6]
    gyro = ca.cross(omega, ca.mtimes(inertia, omega))
    acc = ca.vertcat(mass_inv * force, ca.mtimes(inertia_inv, torque - gyro))
    nu = nu_half + half * acc
    nu_half = nu_half + dt * acc
    return ca.vertcat(x, q, nu_half, acc, tension, nu)


def _sx_advance(x, q, nu_half, dt):
    """The drift of :func:`_step_expressions`: (x, q) after ``dt`` at the
    half-step velocity ``nu_half``, the attitude by the exponential map
    (:func:`advance`)."""
    import casadi as ca
    x = x + dt * nu_half[0:3]
    phi = nu_half[3:6] * dt
    angle = 0.5 * ca.sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2])
    scale = ca.sin(angle) / ca.fmax(2.0 * angle, 1e-300)
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    p1, p2, p3 = phi[0], phi[1], phi[2]
    q_phi = ca.vertcat(-qx * p1 - qy * p2 - qz * p3, qw * p1 + qy * p3 - qz * p2,
                       qw * p2 - qx * p3 + qz * p1, qw * p3 + qx * p2 - qy * p1)
    return x, ca.cos(angle) * q + scale * q_phi


def _sx_rotation(q):
    """The rotation matrix (SX 3 x 3) of the quaternion ``q`` (w, x, y, z),
    from q q^T: exact for |q| = 1."""
    import casadi as ca
    w, a, b, d = q[0], q[1], q[2], q[3]
    return ca.vertcat(
        ca.horzcat(w * w + a * a - b * b - d * d, 2 * (a * b - w * d), 2 * (a * d + w * b)),
        ca.horzcat(2 * (a * b + w * d), w * w - a * a + b * b - d * d, 2 * (b * d - w * a)),
        ca.horzcat(2 * (a * d - w * b), 2 * (b * d + w * a), w * w - a * a - b * b + d * d))


@functools.lru_cache(maxsize=None)
def _step_block(n: int):
    """The compiled map of n steps (CasADi SX function, unrolled): (state
    (19,), commands (12 n,), parameters (64,)) -> the 31 outputs of every
    step, (31 n,).  Built once per process and n."""
    import casadi as ca
    s = ca.SX.sym("s", _N_STATE)
    c = ca.SX.sym("c", 12 * n)
    p = ca.SX.sym("p", _N_PARAM)
    if n == 1:
        return ca.Function("sim_step", [s, c, p], [_step_expressions(s, c, p)])
    one = _step_block(1)
    out, state = [], s
    for j in range(n):
        y = one(state, c[12 * j:12 * j + 12], p)
        out.append(y)
        state = y[:_N_STATE]
    return ca.Function(f"sim_block_{n}", [s, c, p], [ca.vertcat(*out)])


@functools.lru_cache(maxsize=None)
def _compiled_block(n: int):
    """:func:`_step_block` (n) compiled to C (:mod:`planner.optimize.compiled`: the
    same doubles), or None when it cannot be.  A loop over the compiled step
    (a CasADi ``mapaccum``), which compiles far faster than the unrolled
    block and runs several times faster than the virtual machine (the
    figures: docs/simulation.md, "Speed")."""
    import casadi as ca
    from ..optimize.compiled import compile_functions
    one = _step_block(1)
    s, c, p = ca.SX.sym("s", _N_STATE), ca.SX.sym("c", 12), ca.SX.sym("p", _N_PARAM)
    y = one(s, c, p)
    loop = ca.Function("sim_step_state", [s, c, p], [y[:_N_STATE], y]).mapaccum("sim_steps", n)
    ms, mc, mp = ca.MX.sym("s", _N_STATE), ca.MX.sym("c", 12 * n), ca.MX.sym("p", _N_PARAM)
    outputs = loop(ms, ca.reshape(mc, 12, n), ca.repmat(mp, 1, n))[1]
    name = f"sim_block_{n}"
    done = compile_functions({name: ca.Function(name, [ms, mc, mp], [ca.vec(outputs)])},
                             "the elastic simulation's steps")
    return None if done is None else done[name]


class Integrator:
    """Velocity Verlet (leapfrog form) with the exponential-map attitude, run
    window by window: the state (G, q, the half-step velocities and the
    accelerations of every case) carries over from one :meth:`advance` to
    the next, so any split of the steps gives the same run.

    The steps run in the compiled CasADi step map (:func:`_kernel_steps`,
    :data:`BLOCK` steps a call), or in numpy (:func:`_reference_steps`,
    the reference) when :data:`_REFERENCE` is set; both evaluate the same
    formulas and agree to rounding.  The quaternions are renormalised, and
    a diverged state refused, every :data:`RENORM_ROWS` rows (counted from
    the start, so a window of a multiple of that many rows does not move
    them).

    Parameters
    ----------
    model : Model
        B cases.
    dt : float
        s.
    n_sub : int
        Steps per recorded row.
    """

    def __init__(self, model: Model, dt: float, n_sub: int):
        self.model, self.dt, self.n_sub = model, dt, n_sub
        self.state: Optional[np.ndarray] = None
        self.step = 0

    def start(self, x0: ArrayLike, q0: ArrayLike, nu0: ArrayLike, l0: np.ndarray,
              l0_dot: np.ndarray) -> np.ndarray:
        """Set the state at step 0: G x0 (B, 3) m, attitude q0 (B, 4),
        velocities nu0 (B, 6) (of G, m/s, world; body rate, rad/s) under
        the unstretched lengths l0 (B, 6), m, and their rates l0_dot (m/s).
        Returns the tensions (B, 6), N."""
        model = self.model
        x, q, nu = (np.array(a, dtype=float) for a in (x0, q0, nu0))
        coef = model.coefficients(l0[None], l0_dot[None])
        wrench, tension = model.forces(x, q, nu, l0, *(c[0] for c in coef))
        acc = model.acceleration(wrench, nu)
        self.state = np.concatenate([x, q, nu + 0.5 * self.dt * acc, acc], axis=1)
        self.step = 0
        return tension

    def advance(self, l0: np.ndarray, l0_dot: np.ndarray) -> tuple:
        """The next M steps (M a multiple of n_sub), under the unstretched
        lengths l0 (M, B, 6), m, and their rates (m/s) at those steps.

        Returns
        -------
        rec_x : (M / n_sub, B, 3); rec_q : (..., B, 4); rec_nu : (..., B, 6)
            The state at every n_sub-th of these steps.
        tension_steps : (M, B, 6)
            N, at every step.

        Raises
        ------
        FloatingPointError
            When the state is not finite at a renormalisation.
        """
        nb, n_steps = self.model.shape, len(l0)
        n_rows = n_steps // self.n_sub
        out = (np.empty((n_rows, nb, 3)), np.empty((n_rows, nb, 4)), np.empty((n_rows, nb, 6)),
               np.empty((n_steps, nb, 6)))
        steps = _reference_steps if _REFERENCE else _kernel_steps
        self.state = steps(self.model, self.state, l0, l0_dot, self.dt, self.n_sub,
                           self.step, out)
        self.step += n_steps
        return out


def integrate(model: Model, x0: np.ndarray, q0: np.ndarray, nu0: np.ndarray, l0_all: np.ndarray,
              l0_dot_all: np.ndarray, dt: float, n_sub: int) -> tuple:
    """One :class:`Integrator` run over every step at once.

    Parameters
    ----------
    model : Model
        B cases.
    x0 : (B, 3) m; q0 : (B, 4); nu0 : (B, 6) m/s and rad/s (body)
        Start state: G, attitude, velocity of G and body angular velocity.
    l0_all, l0_dot_all : (M + 1, B, 6)
        Unstretched lengths (m) and their rates (m/s) at the M + 1 step
        times j dt.
    dt : float
        s.
    n_sub : int
        Steps per recorded row; M must be a multiple.

    Returns
    -------
    rec_x : (M / n_sub + 1, B, 3); rec_q : (..., B, 4); rec_nu : (..., B, 6)
        The state at every n_sub-th step.
    tension_steps : (M + 1, B, 6)
        N, at every step.
    """
    run = Integrator(model, dt, n_sub)
    tension = run.start(x0, q0, nu0, l0_all[0], l0_dot_all[0])
    rec = run.advance(l0_all[1:], l0_dot_all[1:])
    return tuple(np.concatenate([np.asarray(a, dtype=float)[None], r])
                 for a, r in zip((x0, q0, nu0, tension), rec))


def _diverged(x, time):
    """Raise FloatingPointError unless every position x is finite."""
    if not np.all(np.isfinite(x)):
        raise FloatingPointError(f"the simulation diverged before t = {time:.4f} s")


def _reference_steps(model, state, l0, l0_dot, dt, n_sub, step0, out):
    """The steps of :meth:`Integrator.advance` in numpy, all cases at once,
    from ``state`` (B, 19) at step ``step0``, filling ``out`` = (rec_x,
    rec_q, rec_nu, tension_steps); returns the state after them."""
    rec_x, rec_q, rec_nu, tension_steps = out
    x, q, nu_half, acc = state[:, 0:3], state[:, 3:7], state[:, 7:13], state[:, 13:19]
    half = 0.5 * dt
    chunk = _CHUNK
    for n in range(len(l0)):
        if n % chunk == 0:                  # tension-law constants of the next steps
            k_all, kb_all, c0_all = model.coefficients(l0[n:n + chunk], l0_dot[n:n + chunk])
        j = n % chunk
        x = x + dt * nu_half[:, :3]
        q = advance(q, nu_half[:, 3:], dt)
        # Damping and the gyroscopic term see the velocities predicted at the new step.
        nu_pred = nu_half + half * acc
        wrench, tension = model.forces(x, q, nu_pred, l0[n], k_all[j], kb_all[j], c0_all[j])
        acc = model.acceleration(wrench, nu_pred)
        tension_steps[n] = tension
        if (n + 1) % n_sub == 0:
            r = (n + 1) // n_sub
            rec_x[r - 1], rec_q[r - 1], rec_nu[r - 1] = x, q, nu_half + half * acc
            if (step0 // n_sub + r) % RENORM_ROWS == 0:
                q /= np.sqrt((q * q).sum(axis=1))[:, None]
                _diverged(x, (step0 + n + 1) * dt)
        nu_half = nu_half + dt * acc
    return np.concatenate([x, q, nu_half, acc], axis=1)


def _kernel_steps(model, state, l0, l0_dot, dt, n_sub, step0, out):
    """The steps of :meth:`Integrator.advance` in the compiled CasADi step
    map: as :func:`_reference_steps`, a case at a time over each stretch of
    :data:`RENORM_ROWS` rows (the cases are independent), :data:`BLOCK`
    steps a call through a :meth:`casadi.Function.buffer` on numpy memory
    (the blocks compiled to C, the same doubles, wherever
    :func:`planner.optimize.compiled.available`: one library for every
    robot, built once and kept on disk)."""
    rec_x, rec_q, rec_nu, tension_steps = out
    nb, n_steps = len(state), len(l0)
    period = RENORM_ROWS * n_sub           # steps between two renormalisations
    params = kernel_parameters(model, dt)
    state = np.array(state, dtype=float)
    block = ((_compiled_block(BLOCK) if compiled.available() else None)
             or _step_block(BLOCK)).buffer()
    single = _step_block(1).buffer()
    # The first stretch ends at the next renormalisation of the whole run.
    first = period - step0 % period
    for start in [0, *range(first, n_steps, period)]:
        size = min(first if start == 0 else period, n_steps - start)
        if size <= 0:
            continue
        steps = slice(start, start + size)
        cmd = np.empty((nb, size, 12))
        cmd[:, :, :6] = l0[steps].transpose(1, 0, 2)
        cmd[:, :, 6:] = l0_dot[steps].transpose(1, 0, 2)
        res = np.empty((nb, size, _N_OUT))
        for k in range(nb):
            _run_case(block, single, state[k], cmd[k].reshape(-1), params[k],
                      res[k].reshape(-1), size)
        tension_steps[steps] = res[:, :, 19:25].transpose(1, 0, 2)
        rows = res[:, n_sub - 1::n_sub].transpose(1, 0, 2)           # (size / n_sub, B, 31)
        r = slice(start // n_sub, start // n_sub + len(rows))
        rec_x[r], rec_q[r], rec_nu[r] = rows[..., 0:3], rows[..., 3:7], rows[..., 25:31]
        state = np.ascontiguousarray(res[:, -1, :_N_STATE])
        if (step0 + start + size) % period == 0:     # at a multiple of RENORM_ROWS rows
            q = state[:, 3:7]
            q /= np.sqrt((q * q).sum(axis=1))[:, None]
            _diverged(state[:, :3], (step0 + start + size) * dt)
    return state


def _run_case(block, single, state, cmd, param, res, size):
    """``size`` steps of one case from ``state`` (19,) with the commands
    ``cmd`` (12 size,) and parameters ``param`` (64,), the outputs into
    ``res`` (31 size,): blocks of :data:`BLOCK` steps, then single steps.
    ``block`` and ``single`` are (FunctionBuffer, evaluate) pairs of
    :func:`_step_block`; the buffers point into these arrays, which stay
    alive for the call."""
    src, done = state, 0
    for (buf, run), n in ((block, BLOCK), (single, 1)):
        if size - done < n:
            continue
        buf.set_arg(2, memoryview(param))
        while size - done >= n:
            buf.set_arg(0, memoryview(src))
            buf.set_arg(1, memoryview(cmd[12 * done:12 * (done + n)]))
            buf.set_res(0, memoryview(res[_N_OUT * done:_N_OUT * (done + n)]))
            run()
            done += n
            src = res[_N_OUT * (done - 1):_N_OUT * (done - 1) + _N_STATE]
        if buf.ret():                       # set by the evaluations above
            raise RuntimeError("the compiled step map failed")
