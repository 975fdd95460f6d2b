"""Geometrically nonlinear variant of the pre-tensioned shell of :mod:`adapters.dolfinx_shell`.

Same mesh, material or section, frame, supports (global and direction constraints), prestress, loads
and output as :class:`~adapters.dolfinx_shell.ShellModel` (it is a subclass: ``weight``,
``area_load``, ``write``, ``node_dofs`` ... are inherited), but the membrane strain is the
full Green–Lagrange strain of the mid-surface (total Lagrangian, reference = the
pre-tensioned shape, frame e1, e2, e3 of the reference)::

    E_ab = sym(e_a . grad u . e_b) + 1/2 (grad u e_a) . (grad u e_b)

(von Kármán type: bending, transverse shear and drilling strains stay linear; they are
what a tension-dominated belt barely uses). The prestress is the 2nd Piola–Kirchhoff
membrane force S = N0 e1 (x) e1 + A E + B kappa, N0 = T / width (A, B of the section;
A = t Q, B = 0 for a homogeneous material), and it is in equilibrium with a
dead traction T (fixed direction +-e1, fixed magnitude) at the belt ends (take-up),
exactly as in the linear model: the prestress's virtual work N0 dE_11 minus that dead end
traction is  int N0 (grad u e1).(grad v e1) dA  for every u - the linear model's
geometric stiffness term, now exact for large rotations of the string. A flexible strip
pinned at one end and pulled by the dead T at its sliding other end therefore tends to the
exact (elastic) catenary with horizontal tension H = T.

Residual  R(u) = a(u, .) + int [A eps(u) . dEta + A Eta(u) . eps(v) + A Eta . dEta
                               + B kappa(u) . dEta + B Eta(u) . kappa(v)] dA - f
with ``a`` the linear model's bilinear form (``ShellModel.a_ufl``, reused), Eta the
quadratic part of E and dEta its variation: the variation of the energy
1/2 E.A.E + E.B.kappa + 1/2 kappa.D.kappa beyond the linear part. Tangent by
``ufl.derivative``. Newton on the assembled PETSc
objects, in the constraint basis of the linear model (T^T J T, constrained dofs
eliminated), LU each iteration, with load stepping (dead loads scaled by lambda; a step
that fails is halved). The first Newton iterate from u = 0 is the linear solution.

The take-up (``take_up=True``): a conveyor's rolls stay where they are and its take-up feeds the
sagging belt the length its arc needs, at the belt tension. A Lagrangian mesh whose ends slide in
under the dead traction (above) instead solves a strip of fixed *material* span: its sag is the
catenary of a span shortened by the arc's excess, further from the conveyor's fixed-span catenary
than the linear model's (-1.3 % against -0.3 % at a sag ratio of 5 %, mean tension T;
docs/shell-theory.md). With ``take_up`` the stations are held along the belt (the caller's u_x
supports) and one more unknown, a uniform strain eps_t along e1 fed by the take-up, is taken off
the membrane strain, E -> E - eps_t e1 (Voigt), with its own equation: the mean membrane force
along the belt stays N0,  int e1 . (A (E - eps_t e1) + B kappa) dA = 0. Newton solves the bordered
system [J b; b^T c] (b = dR/d eps_t, c = int A11 dA) by two back-substitutions of J's LU.

Unilateral supports and ties (a roll that pushes only, layers that may open): an active set around
the Newton (``_equilibrium``): the components in contact are held at their gap, the released free,
and after each Newton the contact problem linearised about the state reached (the linear model's
condensed stiffness and exact active set, adapters/contact_supports.py) predicts the next set, which
the next Newton checks against Signorini's conditions; a cold solve starts from the linear model's
solution and set. The forming prestress (``initial_curvature``, ``initial_strain``): its moment and
membrane force are the linear model's load, and its membrane force N_f = A e0 + B k0 works on the
Green-Lagrange strain too (zero for a belt formed without membrane force, the pipe's). Friction
supports are refused. Rotations stay moderate (bending and drilling strains are linear): a free edge
that springs back by a large angle (a sliding overlap's flap, formed and let go) is beyond it and the
Newton says so (docs/shell-theory.md).

API::

    model = NonlinearShellModel(shell_mesh, mat_or_section, supports, tension=T, ...)  # as ShellModel
    sol = model.solve(nodal_forces, self_weight=True)   # -> ShellSolution (same fields)
    sol.timings["newton_iterations"], sol.timings["load_steps"]
    model.newton_log   # [(lambda, iterations, final residual norm), ...] of the last solve
    model.solve_linear(nodal_forces, self_weight)       # the linear model (factorised once)
    model.solve_many(loads, self_weight)  # the error bars' samples: the tangent at the mean's state

Solutions carry ``dofs`` (``strains`` re-reads them) and ``take_up_strain`` (eps_t, 0 without
take-up), ``ties`` (TieForces) and with unilateral constraints ``contact`` (ContactState);
``membrane_forces`` adds the Green-Lagrange part A eta and takes eps_t off.

Reactions are R_int(u) - f at the constrained dofs (incremental over the pre-tensioned
state, like the linear model's K u - f).
"""
from __future__ import annotations

import time

import numpy as np
import ufl
from dolfinx import fem

from . import contact_supports, friction_supports
from . import dolfinx_compat as compat
from . import lu_solver
from .contact_supports import MechanismError
from .dolfinx_shell import ShellModel, ShellSolution, _strains
from .engine_error import NewtonError  # noqa: F401  (re-exported)

MAX_SETS = 60  # contact sets per load step before the set is said not to settle
MAX_FRICTION_PASSES = 30  # friction supports: passes of the stick/slip fixed point
FRICTION_TOLERANCE = 1e-8  # ... until the friction forces change by less than this share of the largest
FLIP_ALL = 12  # sets with every violator flipped at once; then the worst one at a time


class NonlinearShellModel(ShellModel):
    """Green–Lagrange membrane variant of :class:`ShellModel`; see the module docstring."""

    def __init__(self, *args, rtol: float = 1e-10, max_iter: int = 25, n_steps: int = 1,
                 min_step: float = 1.0 / 256, take_up: bool = False, warm_start: bool = True, **kwargs):
        super().__init__(*args, **kwargs)
        if self._friction is not None and self._unilateral is not None:
            # friction on unilateral supports is one active set of the linear model's: not here; refused, not ignored
            raise NotImplementedError("NonlinearShellModel: Coulomb friction supports together with unilateral "
                                      "supports or ties are a linear-model option (ShellModel); either works alone")
        self._friction_force = None  # the last solve's friction forces (their fixed point starts there)
        t0 = time.perf_counter()
        self.rtol, self.max_iter, self.n_steps, self.min_step = rtol, max_iter, n_steps, min_step
        self.take_up, self.warm_start = bool(take_up), bool(warm_start)
        self.c_eps_t = fem.Constant(self.msh, compat.SCALAR(0.0))
        self.last_x, self.last_eps_t, self.last_f = None, 0.0, None
        self.w = fem.Function(self.V)
        u, th = ufl.split(self.w)
        v, ph = ufl.split(self.test_function)  # a_ufl's own (ShellModel)
        e1, e2, e3 = self.frame
        g1, g2 = ufl.dot(ufl.grad(u), e1), ufl.dot(ufl.grad(u), e2)
        h1, h2 = ufl.dot(ufl.grad(v), e1), ufl.dot(ufl.grad(v), e2)

        def c(a, G, b):
            return ufl.dot(a, ufl.dot(G, b))

        def eps(z):  # linear membrane strain (Voigt, engineering shear), as in _strains
            gz = ufl.grad(z)
            return ufl.as_vector([c(e1, gz, e1), c(e2, gz, e2), c(e1, gz, e2) + c(e2, gz, e1)])

        eta = ufl.as_vector([0.5 * ufl.dot(g1, g1), 0.5 * ufl.dot(g2, g2), ufl.dot(g1, g2)])
        deta = ufl.as_vector([ufl.dot(g1, h1), ufl.dot(g2, h2), ufl.dot(g1, h2) + ufl.dot(g2, h1)])
        A, B = self.c_A, self.c_B
        kap_u, kap_v = _strains(u, th, e1, e2, e3)[1], _strains(v, ph, e1, e2, e3)[1]
        F = ufl.action(self.a_ufl, self.w) \
            + (ufl.dot(ufl.dot(A, eps(u)), deta) + ufl.dot(ufl.dot(A, eta), eps(v))
               + ufl.dot(ufl.dot(A, eta), deta)
               + ufl.dot(ufl.dot(B, kap_u), deta) + ufl.dot(ufl.dot(B, eta), kap_v)) * self.dx_geometric
        if self._k0 is not None:
            # the forming prestress's membrane force N_f = A e0 + B k0 works on the Green-Lagrange strain too
            # (its M_f on the linear curvature is the forming load of the linear model); zero for a belt
            # formed without membrane force (e0 = -A^-1 B k0, the pipe's), where nonlinear = linear at small load
            N_f = ufl.dot(B, self._k0) if self._e0 is None else ufl.dot(B, self._k0) + ufl.dot(A, self._e0)
            F = F + ufl.dot(N_f, deta) * self.dx_geometric
        self._eta = lambda z: (lambda gz1, gz2: ufl.as_vector([0.5 * ufl.dot(gz1, gz1), 0.5 * ufl.dot(gz2, gz2),
                                                                ufl.dot(gz1, gz2)]))(ufl.dot(ufl.grad(z), e1),
                                                                                    ufl.dot(ufl.grad(z), e2))
        if self.take_up:
            e1v = ufl.as_vector([1.0, 0.0, 0.0])
            # dR/d eps_t (a vector over the test functions) and the take-up's own equation (a scalar)
            b = -(ufl.dot(ufl.dot(A, e1v), eps(v)) + ufl.dot(ufl.dot(B, e1v), kap_v)) * self.dx_full \
                - ufl.dot(ufl.dot(A, e1v), deta) * self.dx_geometric
            F = F + self.c_eps_t * b
            self.b_t = compat.form(b)
            self.g_t = compat.form(-(ufl.dot(e1v, ufl.dot(A, eps(u) - self.c_eps_t * e1v))
                                     + ufl.dot(e1v, ufl.dot(B, kap_u))) * self.dx_full
                                   - ufl.dot(e1v, ufl.dot(A, eta)) * self.dx_geometric)
            self.c_t = float(self.section.A[0, 0]) * self.area
        self.F = compat.form(F)
        self.J = compat.form(ufl.derivative(F, self.w, ufl.TrialFunction(self.V)))
        self.newton_log: list = []
        # unilateral components in contact (held at their gap) or released; the Newton holds
        # self._held: the bilateral model's constrained dofs minus the released ones
        U = self._unilateral
        self._closed = None if U is None else np.ones(len(U["dofs"]), bool)
        self._held = self.bc_dofs
        self.last_y = None
        self.timings["compile_nonlinear"] = time.perf_counter() - t0

    # ------------------------------------------------------------------ pieces

    def _state(self, x: np.ndarray, eps_t: float = 0.0) -> None:
        self.w.x.array[:] = x
        self.w.x.scatter_forward()
        self.c_eps_t.value = eps_t

    def _internal(self, x: np.ndarray, eps_t: float = 0.0) -> np.ndarray:
        """Internal force vector R_int(x) (global basis)."""
        self._state(x, eps_t)
        return compat.assemble_vector(self.F)

    def _take_up_terms(self, x: np.ndarray, eps_t: float):
        """(b in the constraint basis, constrained rows zeroed; g) at (x, eps_t)."""
        self._state(x, eps_t)
        b = self._to_local(compat.assemble_vector(self.b_t))
        b[self._held] = 0.0
        return b, float(fem.assemble_scalar(self.g_t))

    def _tangent(self, x: np.ndarray, eps_t: float = 0.0):
        self._state(x, eps_t)
        J = compat.assemble_matrix(self.J)
        if self.T is not None:
            Jl = J.PtAP(self.T)
            J.destroy()
            J = Jl
        J.zeroRowsColumns(self._held, 1.0)
        return J

    def _tangent_action(self, y: np.ndarray, eps_t: float, z: np.ndarray) -> np.ndarray:
        """T^T J T z at the state y (constraint basis), constrained rows and columns kept."""
        self._state(self._to_global(y), eps_t)
        J = compat.assemble_matrix(self.J)
        vin, vout = J.createVecRight(), J.createVecLeft()
        vin.setArray(self._to_global(z))
        J.mult(vin, vout)
        out = self._to_local(vout.getArray().copy())
        vin.destroy(); vout.destroy(); J.destroy()
        return out

    def _factor(self, J):
        """The Newton LU set to the operator J and factorised (adapters/lu_solver.py)."""
        if getattr(self, "_nl_lu", None) is None:
            self._nl_lu = lu_solver.make(J, self.solver_comm)
        else:
            self._nl_lu.refactor(J)
        return self._nl_lu

    def _back(self, rhs: np.ndarray):
        """J^-1 rhs through the factor; None if the solve failed."""
        d = self._nl_lu.solve(rhs)
        return d if d is not None and np.all(np.isfinite(d)) else None

    def _newton(self, y: np.ndarray, f: np.ndarray, scale: float, eps_t: float = 0.0, target=None):
        """Newton from (y, eps_t) for R_int(T y) = f (and, with take-up, the take-up's equation);
        y: the dofs in the constraint basis (x = T y), the held ones (``self._held``) kept by the
        increments; ``target`` = (held dofs, values) moves those to the values in the first
        iteration, through the tangent (the step is the linearised solve with those displacements
        prescribed: the whole structure follows them, not the held nodes alone, which from a far
        start would kink the belt beyond what the Newton recovers from). Returns (y, eps_t,
        iterations, |r|) or None if it fails.

        The tangent's LU is kept from the last iteration (of this or the last solve) while the
        residual falls at least threefold per iteration (a coupling iteration's load is near the
        last one's: its tangent is nearly exact, and a back-substitution costs ~1/30 of an
        assembly and factorisation); else the tangent is built and factorised afresh."""
        y = y.copy()
        fresh = not getattr(self, "_factored", False)
        rn_prev = None
        for it in range(1, self.max_iter + 1):
            r = self._to_local(self._internal(self._to_global(y), eps_t) - f)
            r[self._held] = 0.0
            rn = np.linalg.norm(r)
            if rn_prev is not None and rn > 0.3 * rn_prev:
                fresh = True  # too slow with the kept tangent (or diverging): a new one
            if fresh:
                J = self._tangent(self._to_global(y), eps_t)
                self._factor(J)
                J.destroy()
                self._factored, fresh = True, False
            rhs = -r
            if target is not None and it == 1:
                delta = np.zeros(self.n_dofs)
                delta[target[0]] = target[1] - y[target[0]]
                if np.any(delta != 0.0):  # lifting: the prescribed step's forces on the free dofs
                    rhs = rhs - self._tangent_action(y, eps_t, delta)
                    rhs[self._held] = 0.0
                    rhs[target[0]] = delta[target[0]]
            d = self._back(rhs)
            de = 0.0
            if d is not None and self.take_up:  # the bordered system, by elimination of d eps_t
                b, g = self._take_up_terms(self._to_global(y), eps_t)
                y2 = self._back(b)
                if y2 is None:
                    d = None
                else:
                    de = (-g - b @ d) / (self.c_t - b @ y2)
                    d = d - y2 * de
            if d is None:
                self._factored = False
                return None
            rn_prev = rn
            y += d
            eps_t += de
            # converged when the increment is at round-off level of the displacement, or
            # the residual (before this step) already was at round-off of the load
            small_t = abs(de) <= self.rtol * max(abs(eps_t), 1e-12)
            if small_t and (np.linalg.norm(d) <= self.rtol * max(np.linalg.norm(y), 1e-300) or rn <= self.rtol * scale):
                r = self._to_local(self._internal(self._to_global(y), eps_t) - f)
                r[self._held] = 0.0
                return y, eps_t, it, float(np.linalg.norm(r))
        self._factored = False
        return None

    # ------------------------------------------------------------------ contact
    def _hold(self, closed: np.ndarray) -> None:
        """The Newton's held dofs for a contact set: the bilateral model's minus the released
        unilateral components (a new set is a new operator: the kept LU goes)."""
        held = np.setdiff1d(self.bc_dofs, self._unilateral["dofs"][~closed]).astype(np.int32)
        if not np.array_equal(held, self._held):
            self._held, self._factored = held, False

    def _equilibrium(self, y: np.ndarray, f: np.ndarray, scale: float, eps_t: float = 0.0):
        """Newton for the load f; with unilateral supports or ties, inside an active set: the
        components in contact are held at their gap, x_i = -g0_i, the released ones are free, and
        after each Newton a component whose contact force pulls (lam_i < 0) is released and one that
        penetrates (g0_i + x_i < 0) is held (Signorini's conditions: lam >= 0, gap >= 0, lam gap = 0,
        as the linear model's adapters/contact_supports.py). The set starts from the last solve's (a
        coupling iteration's or a load step's load is near the last). The next set is the exact
        active set of the contact problem linearised about the state reached (the linear model's
        condensed stiffness: a predictor, which the next Newton checks); after FLIP_ALL sets,
        should that revisit a set, or should its Newton fail, the worst violator only, from the last
        equilibrium. Decisions at ROUND_OFF of the force and displacement scales. Returns (y, eps_t,
        iterations, |r|), or None if the start's Newton failed (the caller halves the load step);
        MechanismError if one component released from an equilibrium leaves nothing to hold the
        structure, or the set does not settle."""
        if self._unilateral is None:
            return self._newton(y, f, scale, eps_t)
        U = self._unilateral
        dofs, g0 = U["dofs"], U["g0"]
        closed, its, seen, last = self._closed.copy(), 0, set(), None
        one = False  # one flip at a time (after FLIP_ALL sets, a revisited set, or a set whose Newton failed)
        for k in range(MAX_SETS):
            self._hold(closed)
            out = self._newton(y, f, scale, eps_t, target=(dofs[closed], -g0[closed]))
            if out is None:
                if last is None:
                    return None  # the start's set: the load step is too large for the Newton
                if one:  # one component released from an equilibrium leaves nothing to hold the belt
                    raise MechanismError(
                        f"unilateral constraints: {int((~closed).sum())} of {len(closed)} lift or open under this "
                        f"load (e.g. entry {int(np.flatnonzero(~closed)[0])}) and the nonlinear shell finds no "
                        "equilibrium with them released: a mechanism (nothing holds the belt against the load) or a "
                        "rotation beyond the shell's moderate rotations (a free edge springing back; docs/shell-theory.md); "
                        "add a bilateral support or change the load")
                closed, y, eps_t, score = last  # all at once overshot: back, and the worst one only
                one = True
                closed = closed.copy()
                closed[np.argmax(score)] = ~closed[np.argmax(score)]
                continue
            y, eps_t, it, rn = out
            its += it
            r = self._to_local(self._internal(self._to_global(y), eps_t) - f)
            lam, gap = r[dofs], y[dofs] + g0
            fs = max(float(np.max(np.abs(lam[closed]), initial=0.0)), 1e-300)
            xs = max(float(np.max(np.abs(self._to_global(y)[self.node_dofs[self.node_dofs[:, 0] >= 0, :3]]),
                                  initial=0.0)), float(np.max(np.abs(g0), initial=0.0)), 1e-300)
            pull = closed & (lam < -contact_supports.ROUND_OFF * fs)
            press = ~closed & (gap < -contact_supports.ROUND_OFF * xs)
            flip = pull | press
            if not flip.any():
                self._closed = closed
                self.contact_sets = k + 1
                return y, eps_t, its, rn
            score = np.where(pull, -lam / fs, 0.0) + np.where(press, -gap / xs, 0.0)
            last = (closed, y, eps_t, score)
            seen.add(closed.tobytes())
            nxt = None
            if not one and k + 1 < FLIP_ALL:
                # the next set predicted by the contact problem linearised about this state: the forces
                # lam0 + K dx at the components held here, their gaps gap + dx, K the condensed stiffness
                # of the linear model (adapters/contact_supports.py; its exact active set, where flipping
                # every violator at once cycles on the pipe's overlap ties)
                K = self._contact_condensation()[0]
                dx = contact_supports.contact_qp(K, np.where(closed, lam, 0.0), gap, xs)[0]
                nxt = ~contact_supports._released(dx, gap)
            if nxt is None or nxt.tobytes() in seen:
                one = True
                nxt = closed.copy()
                nxt[np.argmax(score)] = ~nxt[np.argmax(score)]
            closed = nxt
        raise MechanismError(f"unilateral constraints: the contact set did not settle in {MAX_SETS} sets "
                             "(nonlinear shell); change the load or the supports")

    # ------------------------------------------------------------------ solve
    def solve_linear(self, nodal_forces=None, self_weight: bool = False) -> ShellSolution:
        """The linearised model's solution (one substitution with the factorised K; its contact
        active set on the condensed system)."""
        return ShellModel.solve(self, nodal_forces, self_weight)

    def _from_global(self, x: np.ndarray) -> np.ndarray:
        """y with T y = x: T^T x where T is a rotation per node; with ties, a sparse solve."""
        if self._ties is None:
            return self._apply_basis(x, True)
        from scipy.sparse import csr_matrix
        from scipy.sparse.linalg import spsolve

        ai, aj, av = self.T.getValuesCSR()
        return spsolve(csr_matrix((av, aj, ai), shape=self.T.getSize()).tocsc(), np.asarray(x, float))

    def solve(self, nodal_forces=None, self_weight: bool = False, initial=None) -> ShellSolution:
        """Geometrically nonlinear equilibrium (``_solve_dead``); with friction supports, their Coulomb
        stick/slip as a fixed point on the friction forces: each pass the nonlinear solve under the forces so
        far (dead loads along the sliding directions), then the stick/slip problem linearised about that state
        on the linear model's condensed flexibility C and radial coupling G (adapters/friction_supports.py:
        u_s(t) = u_s + C (t - t_k), N(t) = N + G (t - t_k)), whose exact solution is the next forces; at the
        fixed point the linearisation is about the answer itself, so its Coulomb conditions hold for the
        nonlinear state. Passes until the forces change by less than FRICTION_TOLERANCE of the largest one."""
        if self._friction is None:
            return self._solve_dead(nodal_forces, self_weight, initial)
        nodes, sl, d, mu = self._friction
        C, G = self._condensation()
        base = np.zeros((self.n_nodes, 3)) if nodal_forces is None else np.asarray(nodal_forces, float).reshape(-1, 3)
        t = np.zeros(len(nodes)) if self._friction_force is None else self._friction_force.copy()
        passes = 0
        for passes in range(1, MAX_FRICTION_PASSES + 1):
            F = base.copy()
            F[nodes] += t[:, None] * sl
            sol = self._solve_dead(F, self_weight, initial if passes == 1 else None)
            u_s = np.einsum("ij,ij->i", sol.u[nodes], sl)
            N = np.einsum("ij,ij->i", sol.reactions[nodes], d)
            res = friction_supports.solve(C, G, u_s - C @ t, N - G @ t, mu)
            step = float(np.max(np.abs(res.force - t), initial=0.0))
            t = res.force
            if step <= FRICTION_TOLERANCE * float(np.max(np.abs(t), initial=0.0)):  # (no friction force: 0 <= 0)
                break
        else:
            raise NewtonError(f"the friction supports' stick/slip did not settle in {MAX_FRICTION_PASSES} passes "
                              f"(forces still changing by {step:.3g} N)")
        F = base.copy()
        F[nodes] += t[:, None] * sl
        sol = self._solve_dead(F, self_weight)  # at the settled forces (a warm start: one or two Newton steps)
        sol.reactions[nodes] += t[:, None] * sl  # friction is a support force on the belt
        res.nodes = nodes
        sol.friction = res
        sol.timings["friction_passes"] = passes
        self._friction_force = t
        return sol

    def _solve_dead(self, nodal_forces=None, self_weight: bool = False, initial=None) -> ShellSolution:
        """Geometrically nonlinear equilibrium under dead nodal forces (N, 3) [N] (+ self-weight,
        + the forming prestress's load); with unilateral supports or ties in their active set.

        ``initial``: optional (n_dofs,) start vector; default the last solution (``warm_start``: a
        coupling iteration's load is near the last one's, 2-4 Newton iterations instead of 7-11 from
        u = 0 on the quick belt; the equilibrium does not depend on the start, to the Newton
        tolerance), else u = 0 and eps_t = 0.
        """
        start_load = None  # the load the start state is in equilibrium with: the steps go from it
        y = None
        if initial is None and self.warm_start and self.last_y is not None:
            y, start_load = self.last_y, self.last_f
        elif initial is not None:
            y = self._from_global(initial)
        tm = {}
        t0 = time.perf_counter()
        f = self._full_load(nodal_forces, self_weight)
        cold = y is None
        eps_t = 0.0 if y is None else float(self.last_eps_t)
        y = np.zeros(self.n_dofs) if y is None else np.array(y, float)
        f0 = np.zeros_like(f) if start_load is None else start_load
        lam, dlam = 0.0, 1.0 / max(1, int(self.n_steps))
        self.newton_log = []
        iters = sets = 0
        if cold and self._unilateral is not None:
            # from the linear model's solution and its exact active set: the nonlinear answer is near it
            # where the belt moves little (the pipe), and a Newton through far contact sets can lose its
            # way (releasing the overlap's ties from everything held unrolls the free flap, linearly, by
            # metres); where it moves much, the load steps from rest below
            lin = ShellModel.solve(self, nodal_forces, self_weight)
            U = self._unilateral
            self._closed = np.concatenate([lin.contact.in_contact if len(U["nodes"]) else np.zeros(0, bool),
                                           lin.ties.in_contact[U["ties"]] if len(U["ties"]) else np.zeros(0, bool)])
            out = self._equilibrium(self._from_global(lin.dofs), f, max(np.linalg.norm(self._to_local(f)), 1e-30))
            if out is not None:
                y, eps_t, it, rn = out
                lam, iters, sets = 1.0, it, self.contact_sets
                self.newton_log.append((lam, it, rn))
            else:
                self._closed[:] = True
        while lam < 1.0 - 1e-14:
            step = min(dlam, 1.0 - lam)
            target = f0 + (lam + step) * (f - f0)
            out = self._equilibrium(y, target, max(np.linalg.norm(self._to_local(target)), 1e-30), eps_t)
            if out is None:
                if step <= self.min_step:
                    raise NewtonError(f"Newton failed at load factor {lam + step:.4g} (step {step:.3g})")
                dlam = step / 2
                continue
            y, eps_t, it, rn = out
            lam += step
            iters += it
            sets += getattr(self, "contact_sets", 0)
            self.newton_log.append((lam, it, rn))
        tm["newton"] = time.perf_counter() - t0
        tm["newton_iterations"] = iters
        tm["load_steps"] = len(self.newton_log)
        if self._unilateral is not None:
            tm["contact_sets"] = sets
        x = self._to_global(y)
        self.last_x, self.last_y, self.last_eps_t, self.last_f = x, y, eps_t, f
        t0 = time.perf_counter()
        sol = self._solution_at(x, eps_t, f, tm, y)
        tm["reactions"] = time.perf_counter() - t0
        return sol

    def _solution_at(self, x, eps_t, f, tm, y=None, closed=None) -> ShellSolution:
        """The solution at the state x (y in the constraint basis) with its reactions, contact state
        (``closed``: the set in contact, default the last solve's) and tie forces."""
        r = self._to_local(self._internal(x, eps_t) - f)
        released = None
        if self._unilateral is not None:
            U = self._unilateral
            closed = self._closed if closed is None else closed
            r[U["dofs"][~closed]] = 0.0  # a lifted node or an open tie carries nothing (round-off removed)
            touch = U["dofs"][closed]  # in contact: compressive; the round-off sign of a zero force removed
            tiny = (r[touch] < 0.0) & (r[touch] >= -contact_supports.ROUND_OFF * float(np.max(np.abs(r[touch]),
                                                                                              initial=0.0)))
            r[touch[tiny]] = 0.0
        u, th, R, M = self._nodal_solution(x, r)
        sol = ShellSolution(u, R, M, th, tm, dofs=x)
        sol.take_up_strain = eps_t
        if self._unilateral is not None:
            m = len(U["nodes"])
            y = self._from_global(x) if y is None else y
            if m:
                sol.contact = contact_supports.ContactState(
                    nodes=U["nodes"], force=r[U["dofs"][:m]], gap=U["g0"][:m] + y[U["dofs"][:m]],
                    in_contact=closed[:m].copy(), iterations=int(tm.get("contact_sets", 1)), outer_iterations=1,
                    converged=True)
            released = ~closed[m:]
        sol.ties = self._tie_forces(sol, r, released)
        return sol

    def solve_many(self, loads, self_weight: bool = False, for_noise: bool = False) -> list:
        """The error bars' samples (coupler/statistics/uncertainty.py): the nonlinear solution of
        the loads' mean, then each load through the tangent there, x_k = x + J^-1 (f_k - f) (one
        LU, one multi-right-hand-side solve; with take-up the bordered system). A sample differs
        from the mean by the window's noise, a few % of the load: the tangent's error is of second
        order in that (tests/test_shell_nonlinear.py bounds it). The reactions are the linearised
        problem's, so each sample's balance its load exactly.

        With unilateral supports or ties a sample may touch or lift where the mean does not: each
        sample is then its own nonlinear solve in its active set, started from the mean's state and
        set and through the mean's kept tangent (a few back-substitutions each); the last solve's
        state stays the mean's."""
        loads = [np.asarray(f, float) for f in loads]
        if not loads:
            return []
        kept = for_noise and self.last_y is not None and getattr(self, "_factored", False)
        if self._friction is not None or self._unilateral is not None:
            # each sample its own contact set or stick/slip, from the mean's state; the last state stays the mean's
            if not kept:
                self.solve(np.mean(loads, axis=0), self_weight)
            names = ("last_x", "last_y", "last_eps_t", "last_f", "_closed", "_friction_force")
            state = {k: np.copy(getattr(self, k)) if getattr(self, k) is not None else None for k in names}
            out = []
            for f in loads:
                out.append(self.solve(f, self_weight))
                for k, v in state.items():
                    setattr(self, k, None if v is None else np.copy(v))
            return out
        if kept:
            y0, e0, f0 = self.last_y, float(self.last_eps_t), self.last_f
        else:
            self.solve(np.mean(loads, axis=0), self_weight)
            y0, e0 = self.last_y, float(self.last_eps_t)
        x0 = self._to_global(y0)
        t0 = time.perf_counter()
        F = [self._full_load(f, self_weight) for f in loads]
        if not kept:
            f0 = np.mean(F, axis=0)
            J = self._tangent(x0, e0)
            self._factor(J)
            J.destroy()
            self._factored = True
        B = np.stack([self._to_local(f - f0) for f in F], axis=1)
        B[self._held] = 0.0
        Y = self._nl_lu.solve_block(B)
        de = np.zeros(len(F))
        if self.take_up:
            b, _ = self._take_up_terms(x0, e0)
            y2 = self._back(b)
            de = -(b @ Y) / (self.c_t - b @ y2)
            Y = Y - np.outer(y2, de)
        t_solve = (time.perf_counter() - t0) / len(F)
        # reactions of the linearised problem, R(x0) + J dx + b d eps_t - f_k: its equilibrium is exact
        # (a rigid translation strains nothing, so J's rows sum to zero), the reactions balance each load
        self._state(x0, e0)
        Jf = compat.assemble_matrix(self.J)
        R0 = compat.assemble_vector(self.F)
        bf = compat.assemble_vector(self.b_t) if self.take_up else None
        vin, vout = Jf.createVecRight(), Jf.createVecLeft()
        out = []
        for k, f in enumerate(F):
            t0 = time.perf_counter()
            dx = self._to_global(Y[:, k])
            vin.setArray(dx)
            Jf.mult(vin, vout)
            r = R0 + vout.getArray() - f + (bf * de[k] if bf is not None else 0.0)
            x = x0 + dx
            r = self._to_local(r)
            u, th, R, M = self._nodal_solution(x, r)
            sol = ShellSolution(u, R, M, th, {"solve": t_solve, "reactions": time.perf_counter() - t0}, dofs=x)
            sol.take_up_strain = e0 + de[k]
            sol.ties = self._tie_forces(sol, r)
            out.append(sol)
        vin.destroy(); vout.destroy(); Jf.destroy()
        return out

    def membrane_forces(self, solution):
        """As the linear model's, with the Green-Lagrange part A eta and without the take-up's eps_t."""
        self.c_eps_t.value = float(getattr(solution, "take_up_strain", 0.0))
        return super().membrane_forces(solution)

    def _membrane_form(self):
        """Per cell the integrals of A (eps + eta - eps_t e1) + B kappa (+ the forming N_f), the position and 1."""
        W = compat.dg0_space(self.msh, 7)
        z = fem.Function(self.V)
        u, th = ufl.split(z)
        eps, kap = _strains(u, th, *self.frame)[:2]
        E = eps + self._eta(u) - self.c_eps_t * ufl.as_vector([1.0, 0.0, 0.0])
        N = ufl.dot(self.c_A, E) + ufl.dot(self.c_B, kap)
        if self._k0 is not None:  # the forming prestress's membrane force, as the linear model's
            N = N + ufl.dot(self.c_B, self._k0)
            if self._e0 is not None:
                N = N + ufl.dot(self.c_A, self._e0)
        X = ufl.SpatialCoordinate(self.msh)
        w = ufl.TestFunction(W)
        f = ufl.as_vector([N[0], N[1], N[2], X[0], X[1], X[2], 1.0])
        return compat.form(ufl.dot(f, w) * self.dx_full), W, z
