"""Linear pre-tensioned orthotropic Reissner–Mindlin (Naghdi) shell in DOLFINx (0.5.2 and 0.9).

Formulation, quadrature choices, supports and the measured validity of the
linearisation: ``docs/shell-theory.md``. Public API (SI units: m, N, Pa, kg)::

    from adapters.dolfinx_shell import ShellMaterial, ShellSection, Support, ShellModel

    mat = ShellMaterial(E_L, E_T, G_LT, G_13, G_23, nu_LT, thickness, mass_per_area)
    sec = ShellSection(A, B, D, S, thickness, mass_per_area)   # or coupler.case.belt_section
    sup = [Support(nodes, (1, 2)), Support(nodes2, (0, 1, 2), rotations=(0,)),
           Support(roll.nodes, direction=radial_direction(roll))]  # meshes.belt_geometry
    model = ShellModel(shell_mesh, mat or sec, sup, tension=10e3, axis=(1, 0, 0),
                       gravity=(0, 0, -9.81), comm=MPI.COMM_SELF)
    sol = model.solve(nodal_forces, self_weight=True)   # nodal_forces: (N, 3) [N]
    sol.u           # (N, 3) displacement [m] in the INPUT node order of shell_mesh
    sol.reactions   # (N, 3) support forces K u - f [N] (zero where no constraint; along d
                    #   at direction-supported nodes) = force of the support ON the belt
    sol.moments     # (N, 3) support moments [N m] at rotation-constrained nodes
    sol.timings     # {"rhs", "solve", "reactions"} [s]
    # options (docs/shell-theory.md, "Unilateral supports, ties and forming prestress"):
    Support(nodes, direction=d, unilateral=True, gap=g0)  # pushes only; sol.contact (ContactState)
    ShellModel(..., ties=[Tie(pairs, normal, "sliding" | "welded" | "periodic", unilateral=True)])  # sol.ties
    ShellModel(..., initial_curvature=k0)  # k0 (n_cells, 3) [1/m] per input cell, frame of the
                    #   input cell's right-hand corner-order normal; cylinder_forming_curvature(...)
    ShellModel(..., initial_curvature=k0, initial_strain=e0)  # e0 (n_cells, 3) membrane strain, same frame
    model.write("out.xdmf" or "out.pvd", sol)
    model.n_dofs, model.timings   # {"mesh", "compile", "assembly", "factorisation"} [s]
    model.section, model.material # the ShellSection used; the material/section passed in
    model.weight                 # (3,) total self-weight force vector [N]
    model.area_load(p)           # (N, 3) consistent nodal forces of a uniform traction p [Pa]
    mf = model.membrane_forces(sol)  # MembraneForces per cell: centroid, N (N11, N22, N12) [N/m]
                                 #   with the prestress, n_min / n_max principal, angle_min
    st = model.strains(sol)      # StrainSample at every cell's Gauss points: points (C, n, 3) [m],
                                 #   strains (C, n, 8) (eps11, eps22, 2eps12, k11, k22, 2k12, g13, g23)
                                 #   in the e1 (axis), e2 frame, weights (C, n) [m^2] of the area

Energy per area: eps.A.eps + 2 eps.B.kappa + kappa.D.kappa + gamma.S.gamma (section
stiffness about the mid-surface, :class:`~adapters.interfaces.ShellSection`), plus the
pre-tension's geometric stiffness and a small drilling penalty.
"""
from __future__ import annotations

import time

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI
from petsc4py import PETSc

from meshes.shell_mesh import ShellMesh

from . import contact_supports, friction_supports
from . import dolfinx_compat as compat
from . import lu_solver
from .interfaces import KAPPA_SHEAR, ShellMaterial, ShellSection, Support, Tie  # noqa: F401  (re-exported)
from .interfaces import cylinder_forming_curvature, input_cell_normals  # noqa: F401  (re-exported)
from .interfaces import G, MembraneForces, ShellSolution, StrainSample, membrane_prestress  # noqa: F401  (re-exported)

Q_FULL = 4  # quadrature degree of membrane, bending, prestress and loads
Q_REDUCED = 2  # transverse shear (3-point rule / 2x2 Gauss)
# drilling penalty: exact for the theta_z mass (P2+B3: cubic^2; Q9: 3x3 Gauss is exact);
# the 6-point degree-4 triangle rule leaves one zero-energy theta_z mode (docs/shell-theory.md)
Q_DRILL = {"triangle6": 6, "quad9": 4}
# The prestress's geometric stiffness (see ShellModel.__init__): quad9 on the reduced rule; triangle6
# (quadratic + cubic bubble) needs its full rule for the string (1 % off the tensioned strip on the
# degree-2 rule) and keeps the spurious compressive mode (tests/test_wrinkling.py): use quad9 in compression
Q_GEOMETRIC = {"triangle6": Q_FULL, "quad9": Q_REDUCED}
LIFT_BLOCK = 256  # lifting solves per multi-right-hand-side solve: 256 x 1e5 dofs = 200 MB dense


def as_section(material_or_section) -> ShellSection:
    """The :class:`ShellSection` of a ShellMaterial (homogeneous) or a ShellSection, validated."""
    if isinstance(material_or_section, ShellSection):
        return material_or_section.validate()
    if isinstance(material_or_section, ShellMaterial):
        return material_or_section.section().validate()
    raise TypeError(f"expected a ShellMaterial or a ShellSection, got {type(material_or_section).__name__}")


def _frame(msh, axis):
    """Orthonormal (e1, e2, e3) at each point: e3 normal, e1 = axis in the tangent plane."""
    J = ufl.Jacobian(msh)
    n = ufl.cross(ufl.as_vector([J[i, 0] for i in range(3)]), ufl.as_vector([J[i, 1] for i in range(3)]))
    e3 = n / ufl.sqrt(ufl.dot(n, n))
    t = axis - ufl.dot(axis, e3) * e3
    e1 = t / ufl.sqrt(ufl.dot(t, t))
    e2 = ufl.cross(e3, e1)
    return e1, e2, e3


def _skew(r):
    """The matrix S with S @ v = r x v."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _strains(u, th, e1, e2, e3):
    """Membrane (Voigt, engineering shear), curvature, shear and drilling strains."""
    gu, gt = ufl.grad(u), ufl.grad(th)

    def c(a, G, b):  # component a . G . b of a 3x3 tangential gradient
        return ufl.dot(a, ufl.dot(G, b))

    eps = ufl.as_vector([c(e1, gu, e1), c(e2, gu, e2), c(e1, gu, e2) + c(e2, gu, e1)])
    # d(theta x n)/dx_b . e_a = (d theta/dx_b) . (n x e_a), with n x e1 = e2, n x e2 = -e1
    kap = ufl.as_vector([c(e2, gt, e1), -c(e1, gt, e2), c(e2, gt, e2) - c(e1, gt, e1)])
    gam = ufl.as_vector([c(e3, gu, e1) + ufl.dot(th, e2), c(e3, gu, e2) - ufl.dot(th, e1)])
    drill = ufl.dot(th, e3) - 0.5 * (c(e2, gu, e1) - c(e1, gu, e2))
    return eps, kap, gam, drill


class ShellModel:
    """Assembled and factorised shell; see the module docstring and docs/shell-theory.md.

    ``material``: a :class:`ShellMaterial` (homogeneous, converted by ``.section()``) or a
    :class:`ShellSection`; ``self.material`` keeps what was passed, ``self.section`` the
    section the forms use.

    ``ties``: :class:`~adapters.interfaces.Tie` lists, exact multipoint constraints between
    node pairs. ``initial_curvature``: (n_cells, 3) forming curvature (k11, k22, 2 k12) [1/m]
    of the meshed shape relative to the stress-free one, per input cell, in the frame
    e1 = ``axis`` on the cell's plane, e3 = the right-hand normal of the input cell's gmsh
    corner order (v0, v1, v2 of a triangle: (x1 - x0) x (x2 - x0); v0..v3 of a quad:
    (x2 - x0) x (x3 - x1); :func:`~adapters.interfaces.input_cell_normals`), e2 = e3 x e1;
    curvature positive when the fibres at +z (along e3) are the longer ones. Held whatever
    cell orientation DOLFINx keeps (per-cell sign). ``initial_strain`` (with ``initial_curvature``
    only): (n_cells, 3) membrane strain (eps11, eps22, 2 eps12) of the meshed shape relative to the
    stress-free one, same frame (default zero: the belt bent about its mid-surface). M = B (eps + e0)
    + D (kappa + k0), N = A (eps + e0) + B (kappa + k0); e0 = -A^-1 B k0 is a belt formed without
    membrane force (about its neutral surface)."""

    def __init__(self, mesh: ShellMesh, material: ShellMaterial | ShellSection, supports: list[Support],
                 tension: float = 0.0, axis=(1.0, 0.0, 0.0), gravity=(0.0, 0.0, -G),
                 comm=MPI.COMM_SELF, width: float | None = None, drill: float = 1e-3,
                 ties: list[Tie] | None = None, initial_curvature=None, initial_strain=None, solver_comm=None):
        if comm.size != 1:
            raise NotImplementedError("the shell's mesh and forms are serial (comm of size 1); its direct solver "
                                      "runs on solver_comm")
        self.solver_comm = solver_comm  # the ranks of the LU (adapters/lu_solver.py); None: this rank
        self.timings: dict = {}
        t0 = time.perf_counter()
        if len(mesh.blocks) != 1 or mesh.blocks[0].cell_type not in compat.CELLS:
            raise ValueError("one block of triangle6 or quad9 cells is required by DOLFINx")
        cell_type = mesh.blocks[0].cell_type
        self.mesh, self.material, self.supports = mesh, material, list(supports)
        self.section = sec = as_section(material)
        self.n_nodes = len(mesh.nodes)
        cells = mesh.blocks[0].cells[:, compat.gmsh_to_dolfinx_perm(cell_type)]
        self.msh = compat.create_manifold_mesh(comm, cells, mesh.nodes, cell_type)
        self.V = compat.shell_space(self.msh, bubble=(cell_type == "triangle6"))
        self.node_dofs = self._node_dofs()
        self.n_dofs = self.V.dofmap.index_map.size_local * self.V.dofmap.index_map_bs
        self.timings["mesh"] = time.perf_counter() - t0

        t0 = time.perf_counter()
        msh = self.msh
        const = lambda v: fem.Constant(msh, compat.SCALAR(v) if np.ndim(v) == 0 else np.asarray(v, dtype=compat.SCALAR))
        self.c_axis = const(np.asarray(axis, float) / np.linalg.norm(axis))
        self.c_A, self.c_B, self.c_D, self.c_S = (const(m) for m in (sec.A, sec.B, sec.D, sec.S))
        self.c_kd = const(drill * sec.A[2, 2])  # drilling penalty: drill x in-plane shear stiffness
        self.c_N0 = const(0.0)
        # PSRI weight from the bending thickness t_b = sqrt(12 D11 / A11) (D11 about the neutral
        # surface, = D11 when B = 0), not the geometric thickness: the weight (t/h)^2 stands for
        # the ratio of bending to shear stiffness at the element scale and was tuned
        # (tests/test_shell_plate.py) on homogeneous sections, where t_b = t exactly (old results
        # reproduce). A layered belt bends like a much thinner plate than its rubber covers
        # suggest (ST2500 preset: t_b = 2.8 mm vs t = 21 mm); the geometric t would put most of
        # its shear energy on the full rule, which locks in thin bending. t_b ignores S: a
        # section with S >> A66 gets too much full rule (docs/shell-theory.md).
        self.c_alpha = self._psri_weight(sec.bending_thickness)
        self.c_mg = const(sec.mass_per_area * np.asarray(gravity, float))
        e1, e2, e3 = _frame(msh, self.c_axis)
        self.frame = (e1, e2, e3)
        # one test function object for every form of this model (the nonlinear residual adds to a_ufl): UFL tells
        # arguments apart by equality of their spaces, and one object is the same argument whatever that compares
        self.test_function = ufl.TestFunction(self.V)
        (u, th), (v, ph) = ufl.TrialFunctions(self.V), ufl.split(self.test_function)
        eu, ku, gu, du = _strains(u, th, e1, e2, e3)
        ev, kv, gv, dv = _strains(v, ph, e1, e2, e3)
        dxF = ufl.dx(domain=msh, metadata={"quadrature_degree": Q_FULL})
        dxR = ufl.dx(domain=msh, metadata={"quadrature_degree": Q_REDUCED})
        dxD = ufl.dx(domain=msh, metadata={"quadrature_degree": Q_DRILL[cell_type]})
        dxG = ufl.dx(domain=msh, metadata={"quadrature_degree": Q_GEOMETRIC[cell_type]})
        A, B, D, S = self.c_A, self.c_B, self.c_D, self.c_S

        def q(x, M, y):  # x . M . y
            return ufl.dot(x, ufl.dot(M, y))

        a = (q(ev, A, eu) + q(ev, B, ku) + q(kv, B, eu) + q(kv, D, ku)) * dxF \
            + self.c_N0 * ufl.dot(ufl.dot(ufl.grad(v), e1), ufl.dot(ufl.grad(u), e1)) * dxG \
            + self.c_alpha * q(gv, S, gu) * dxF + (1 - self.c_alpha) * q(gv, S, gu) * dxR \
            + self.c_kd * du * dv * dxD
        # The prestress's geometric stiffness on quad9's reduced rule, like the transverse shear: on the
        # full rule it sees the w pattern of the reduced shear's (hourglass) mode, which a compression
        # then softens into a spurious buckling mode 13-82 % below the plate's (ST2500 at 0.005-0.02 m);
        # on the reduced rule FE buckling meets the closed form to 1e-4 (tests/test_wrinkling.py)
        self.a_ufl, self.dx_full, self.dx_geometric = a, dxF, dxG  # shared with shell_nonlinear
        self.a = compat.form(a)
        self._k0, self._e0, self._f_k0 = None, None, None
        if initial_strain is not None and initial_curvature is None:
            raise ValueError("initial_strain is the membrane part of a forming prestress: give initial_curvature too")
        if initial_curvature is not None:  # forming prestress M0 = B e0 + D k0, N0 = A e0 + B k0: a load
            self._k0 = self._curvature_field(initial_curvature)
            pre = q(ev, B, self._k0) + q(kv, D, self._k0)
            if initial_strain is not None:
                self._e0 = self._curvature_field(initial_strain, strain=True)
                pre = pre + q(ev, A, self._e0) + q(kv, B, self._e0)
            self.L_k0 = compat.form(-pre * dxF)
        self.L_sw = compat.form(ufl.dot(self.c_mg, v) * dxF)
        self.area = float(fem.assemble_scalar(compat.form(fem.Constant(msh, compat.SCALAR(1.0)) * dxF)))
        self.timings["compile"] = time.perf_counter() - t0

        xs = mesh.nodes @ (np.asarray(axis, float) / np.linalg.norm(axis))
        self.width = float(width) if width is not None else self.area / (xs.max() - xs.min())
        self.tension = float(tension)
        self.c_N0.value = membrane_prestress(self.tension, self.width)

        # constrained dofs (homogeneous) and the factorised operator
        bc = []
        cons: dict[int, list] = {}  # node -> constrained translation directions (direction supports)
        for s in self.supports:
            if np.any(self.node_dofs[s.nodes, 0] < 0):
                raise ValueError("a support names a node that belongs to no cell")
            if s.direction is not None:
                for n, d in zip(s.nodes, s.direction):
                    cons.setdefault(int(n), []).append(d)
        for s in self.supports:
            if s.direction is None and s.components:  # global components at direction nodes join the basis
                for n in s.nodes[np.isin(s.nodes, list(cons))] if cons else ():
                    cons[int(n)] += [np.eye(3)[c] for c in s.components]
        self._basis = self._local_bases(cons)
        self._ties = self._tie_setup(list(ties or []))
        for s in self.supports:
            keep = ~np.isin(s.nodes, list(self._basis)) if self._basis else np.ones(len(s.nodes), bool)
            cols = [3 + r for r in s.rotations]
            bc.append(self.node_dofs[np.ix_(s.nodes, cols)].ravel())
            bc.append(self.node_dofs[np.ix_(s.nodes[keep], list(s.components))].ravel())
        for n, (Q, k) in self._basis.items():  # the first k local components are fixed
            bc.append(self.node_dofs[n, :k])
        self._tie_dofs = np.zeros(0, np.int64)
        if self._ties is not None:  # dependent node of a tie: the opening (sliding) or all 6 dofs (welded)
            t = self._ties
            self._tie_dofs = np.concatenate([self.node_dofs[n, :6] if w else self.node_dofs[n, :1]
                                             for n, w in zip(t["dep"], t["welded"])])
            bc.append(self._tie_dofs)
        self.bc_dofs = np.unique(np.concatenate(bc)).astype(np.int32) if bc else np.zeros(0, np.int32)
        self._unilateral = self._unilateral_setup(cons)
        self._friction = self._friction_nodes()
        if self._unilateral is not None and self._friction is not None:
            self._hold_sliding()
        self._assemble_and_factorise()
        self._f_sw = None
        self._condensed = None  # (C, G) of the friction nodes, built at the first solve
        self._contact_condensed = None  # condensed stiffness of the unilateral dofs, at the first solve
        self._contact_start = None  # the last contact/friction solution: the next one's start

    def update_section(self, section: ShellSection) -> None:
        """Re-assemble and re-factorise with another section's stiffness (same mesh,
        supports, tension and PSRI weights; the compiled forms are kept): what a
        calibration's parameter sweep needs, ~1 s for 25k dofs instead of a new model."""
        sec = as_section(section)
        for c, m in ((self.c_A, sec.A), (self.c_B, sec.B), (self.c_D, sec.D), (self.c_S, sec.S)):
            c.value[...] = m
        self.c_kd.value = float(self.c_kd.value) * sec.A[2, 2] / self.section.A[2, 2]  # drill x A66
        self.section = sec
        self._condensed = self._contact_condensed = self._f_k0 = self._contact_start = None
        self._assemble_and_factorise()

    def update_tension(self, tension: float) -> None:
        """Re-assemble and re-factorise with another pre-tension [N] (same mesh, section,
        supports and width; the compiled forms are kept): a sweep over the take-up force."""
        self.tension = float(tension)
        self.c_N0.value = membrane_prestress(self.tension, self.width)
        self._condensed = self._contact_condensed = self._contact_start = None
        self._assemble_and_factorise()

    def buckling_prestress(self, modes: int = 1) -> np.ndarray:
        """Linear buckling under the membrane prestress: the ``modes`` smallest compressions
        N [N/m, > 0] along e1 at which K_mat - N K_g turns singular (K_mat: the shell's stiffness
        without prestress; K_g: the prestress's geometric stiffness per N/m, the form
        int (grad v e1).(grad u e1) dA of ``a_ufl``, on its reduced rule), with this model's supports and ties. The
        generalised eigenproblem K_g phi = mu K_mat phi, largest mu = 1 / N, by scipy's ARPACK
        (a few thousand dofs: the check of coupler/baselines/wrinkling.py, not a run's tool)."""
        import scipy.sparse as sp
        from scipy.sparse.linalg import eigsh

        (u, _), (v, _) = ufl.TrialFunctions(self.V), ufl.TestFunctions(self.V)
        e1 = self.frame[0]
        Kg = compat.assemble_matrix(compat.form(ufl.dot(ufl.dot(ufl.grad(v), e1), ufl.dot(ufl.grad(u), e1))
                                                * self.dx_geometric))
        Kg = Kg.PtAP(self.T) if self.T is not None else Kg
        Kg.zeroRowsColumns(self.bc_dofs, 0.0)

        def csr(M):
            indptr, indices, data = M.getValuesCSR()
            return sp.csr_matrix((data, indices, indptr), shape=M.getSize())

        g = csr(Kg)
        k = csr(self.K) - float(self.c_N0.value) * g  # the prestress's share out of K
        mu = eigsh(g, k=modes, M=k.tocsc(), which="LA", return_eigenvectors=False)
        return np.sort(1.0 / mu[mu > 0])

    # ------------------------------------------------------------------ setup
    def _node_dofs(self) -> np.ndarray:
        """(N, 6) mixed-space dof of (ux, uy, uz, thx, thy, thz) per input node, -1 if unused."""
        g = compat.geometry_dofmap(self.msh)
        inp = np.asarray(self.msh.geometry.input_global_indices, dtype=np.int64)[g]  # input node per cell slot
        k = g.shape[1]
        out = -np.ones((self.n_nodes, 6), dtype=np.int64)
        for f in range(2):
            for c in range(3):
                d = compat.cell_dofs(self.V.sub(f).sub(c).dofmap)[:, :k]  # P2 dofs come first, bubble last
                out[inp.ravel(), 3 * f + c] = d.ravel()
        return out

    @staticmethod
    def _local_bases(cons: dict) -> dict:
        """Per node with direction constraints: (Q, k), Q (3, 3) orthonormal with u = Q u_loc,
        its first k columns spanning the constrained directions (the rest stay free)."""
        out = {}
        for n, ds in cons.items():
            U, sv, _ = np.linalg.svd(np.array(ds, float).T)  # columns of U: constrained span first
            k = int(np.sum(sv > 1e-10 * sv[0]))
            Q = U.copy()
            if k == 1:  # keep the direction's sign (the reaction is then reported along +d)
                Q[:, 0] = ds[0] / np.linalg.norm(ds[0])
            out[n] = (Q, k)
        return out

    def _curvature_field(self, k0, strain: bool = False):
        """DG0 field of the forming curvature (k11, k22, 2 k12) [1/m], given per INPUT cell in
        the frame of the input cell's right-hand normal (interfaces.input_cell_normals); a
        DOLFINx cell whose Jacobian normal is the opposite gets (-k11, -k22, 2 k12) (e2 and
        e3 flip with it), so the convention holds whatever order DOLFINx keeps. ``strain``: the
        membrane strain (eps11, eps22, 2 eps12) instead, which becomes (eps11, eps22, -2 eps12)."""
        k0 = np.asarray(k0, dtype=float)
        n_cells = self.mesh.n_cells
        name = "initial_strain" if strain else "initial_curvature"
        if k0.shape != (n_cells, 3) or not np.all(np.isfinite(k0)):
            raise ValueError(f"{name} must be finite, shape ({n_cells}, 3){'' if strain else ' [1/m]'}, got {k0.shape}")
        g = compat.geometry_dofmap(self.msh)
        inp = np.asarray(self.msh.geometry.input_global_indices, dtype=np.int64)[g]
        cells = self.mesh.blocks[0].cells
        index = {np.sort(c).tobytes(): i for i, c in enumerate(cells)}
        which = np.array([index[np.sort(c).tobytes()] for c in inp])
        x = self.msh.geometry.x[g]  # DOLFINx order: corners 0, 1, 2 = reference (0,0), (1,0), (0,1)
        n_d = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
        if cells.shape[1] == 9:  # quad: the diagonals' cross, the centre's orientation
            n_d = np.cross(x[:, 3] - x[:, 0], x[:, 2] - x[:, 1])
        sign = np.sign(np.einsum("ij,ij->i", n_d, input_cell_normals(self.mesh)[which]))
        W = compat.dg0_space(self.msh, 3)
        k = fem.Function(W)
        blocks = compat.cell_dofs(W.dofmap)[:, 0]
        vals = k.x.array.reshape(-1, 3)
        flip = [np.ones_like(sign), np.ones_like(sign), sign] if strain else [sign, sign, np.ones_like(sign)]
        vals[blocks] = k0[which] * np.stack(flip, axis=1)
        k.x.scatter_forward()
        return k

    def _tie_setup(self, ties):
        """Per tie pair: the dependent node (b, or a when b carries a support) whose dofs are
        rewritten relative to the other (master) node, and its local basis. None if no ties."""
        if not ties:
            return None
        pairs = np.concatenate([t.pairs for t in ties])
        normal = np.concatenate([t.normal for t in ties])
        welded = np.concatenate([np.full(len(t.pairs), t.model in ("welded", "periodic")) for t in ties])
        armed = np.concatenate([np.full(len(t.pairs), t.model == "welded") for t in ties])  # periodic: no arm
        uni = np.concatenate([np.full(len(t.pairs), t.unilateral) for t in ties])
        if np.any(pairs < 0) or np.any(pairs >= self.n_nodes) or np.any(self.node_dofs[pairs.ravel(), 0] < 0):
            raise ValueError("a Tie names a node that is not in the mesh or belongs to no cell")
        if len(np.unique(pairs)) != pairs.size:
            raise ValueError("Tie: every node may be in at most one tie pair")
        held, turned = set(self._basis), set()  # translations held; rotations only held
        for s in self.supports:
            (held if s.components or s.direction is not None else turned).update(int(n) for n in s.nodes)
        # a sliding pair rewrites the dependent node's opening only: its rotations may be held
        taken = [held | turned if w else held for w in welded]
        dep_is_b = np.array([int(b) not in t for (_, b), t in zip(pairs, taken)])
        for (a, b), ok_b, t in zip(pairs, dep_is_b, taken):
            if not ok_b and int(a) in t:
                raise ValueError(f"Tie pair ({a}, {b}): both nodes carry supports; one node of each pair must be free "
                                 "(of a sliding pair: free to translate)")
        dep = np.where(dep_is_b, pairs[:, 1], pairs[:, 0])
        master = np.where(dep_is_b, pairs[:, 0], pairs[:, 1])
        Qs = np.zeros((len(pairs), 3, 3))
        for i, (n, w) in enumerate(zip(normal, welded)):
            if w:
                Qs[i] = np.eye(3)
                continue
            U = np.linalg.svd(n[:, None])[0]  # n and two tangents
            Qs[i] = U
            Qs[i][:, 0] = n if dep_is_b[i] else -n  # local dof 0 = the opening (u_b - u_a) . n
        return {"pairs": pairs, "normal": normal, "welded": welded, "armed": armed, "unilateral": uni,
                "dep": dep, "master": master, "dep_is_b": dep_is_b, "Q": Qs}

    def _unilateral_setup(self, cons):
        """The unilateral dofs (support nodes' u . d, then unilateral ties' openings): local
        dofs, initial gaps, and where they come from; None if there are none."""
        nodes, d, g0 = [], [], []
        for s in self.supports:
            if not s.unilateral:
                continue
            for n, dn, gn in zip(s.nodes, s.direction, s.gap):
                if len(cons[int(n)]) != 1 or np.isin(self.node_dofs[n, :3], self.bc_dofs).sum() != 1:
                    raise ValueError(f"node {int(n)} of a unilateral Support carries another translation "
                                     "constraint (a unilateral node may be held along its direction only)")
                nodes.append(int(n)); d.append(dn); g0.append(float(gn))
        ties = np.flatnonzero(self._ties["unilateral"]) if self._ties is not None else np.zeros(0, int)
        if not nodes and not len(ties):
            return None
        nodes = np.array(nodes, dtype=np.int64)
        dofs = np.concatenate([self.node_dofs[nodes, 0], self.node_dofs[self._ties["dep"][ties], 0]
                               if len(ties) else np.zeros(0, np.int64)]).astype(np.int64)
        return {"nodes": nodes, "d": np.array(d).reshape(-1, 3), "ties": ties, "dofs": dofs,
                "g0": np.concatenate([np.array(g0), np.zeros(len(ties))])}

    def _hold_sliding(self):
        """With unilateral constraints the friction nodes' sliding directions are held in the
        operator too (one active set over contact and stick/slip, contact_supports): the local
        basis of each gets the sliding direction as its next vector, and that dof is fixed.
        (A structure whose twist only friction holds is then no singular operator.)"""
        dofs = []
        for n, sl in zip(*self._friction[:2]):
            Q, k = self._basis[int(n)]
            Q = Q.copy()
            Q[:, k] = sl
            if k == 1:
                Q[:, 2] = np.cross(Q[:, 0], sl)
            self._basis[int(n)] = (Q, k)
            dofs.append(self.node_dofs[n, k])
        self._slide_dofs = np.array(dofs, dtype=np.int64)
        self.bc_dofs = np.unique(np.concatenate([self.bc_dofs, self._slide_dofs])).astype(np.int32)

    def _friction_nodes(self):
        """(nodes, slide s, radial d, mu) of the friction supports' nodes, or None.

        The sliding direction is made orthogonal to the node's constrained directions;
        a node whose sliding direction is constrained anyway (held by another support)
        has nothing to slide and is left out."""
        rows, seen = [], set()
        for sup in self.supports:
            if sup.friction is None:
                continue
            for n, d, sl in zip(sup.nodes, sup.direction, sup.slide):
                n = int(n)
                if n in seen:
                    continue
                Q, k = self._basis[n]
                s = sl - Q[:, :k] @ (Q[:, :k].T @ sl)
                if np.linalg.norm(s) < 1e-6 or np.isin(self.node_dofs[n, :3], self.bc_dofs).all():
                    continue
                seen.add(n)
                rows.append((n, s / np.linalg.norm(s), d, float(sup.friction)))
        if not rows:
            return None
        nodes, s, d, mu = zip(*rows)
        return np.array(nodes), np.array(s), np.array(d), np.array(mu)

    def _transform(self):
        """Sparse T (n_dofs x n_dofs): identity except the 3x3 translation block Q of each
        direction-constrained node and the tie rows (the dependent node's dofs from its
        master's: P and, welded, the rotations and the arm), so that u_global = T u_local."""
        n = self.n_dofs
        rows, cols, vals = [np.arange(n)], [np.arange(n)], [np.ones(n)]
        diag_keep = np.ones(n, bool)
        for node, (Q, _) in self._basis.items():
            d = self.node_dofs[node, :3]
            diag_keep[d] = False
            rows.append(np.repeat(d, 3)); cols.append(np.tile(d, 3)); vals.append(Q.ravel())
        t = self._ties
        for i in range(0 if t is None else len(t["dep"])):  # u_dep = P u_master (+ arm) + Q_dep u_loc
            s, m = t["dep"][i], t["master"][i]
            ds, dm = self.node_dofs[s, :3], self.node_dofs[m, :3]
            P = np.eye(3) if t["welded"][i] else np.outer(t["normal"][i], t["normal"][i])
            Qm = self._basis[int(m)][0] if int(m) in self._basis else np.eye(3)
            diag_keep[ds] = False
            rows += [np.repeat(ds, 3)] * 2; cols += [np.tile(ds, 3), np.tile(dm, 3)]
            vals += [t["Q"][i].ravel(), (P @ Qm).ravel()]
            if t["welded"][i]:  # rotations: theta_dep = theta_master + omega (the diagonal keeps omega)
                rows.append(self.node_dofs[s, 3:]); cols.append(self.node_dofs[m, 3:]); vals.append(np.ones(3))
                # the rigid arm: u_dep += theta_master x r, r = x_dep - x_master, so that a rigid
                # motion of the pair strains nothing (coincident nodes: no entries, as before)
                arm = -_skew(self.mesh.nodes[s] - self.mesh.nodes[m]) * t["armed"][i]
                nz = arm.ravel() != 0.0
                if nz.any():
                    rows.append(np.repeat(ds, 3)[nz]); cols.append(np.tile(self.node_dofs[m, 3:], 3)[nz])
                    vals.append(arm.ravel()[nz])
        rows[0], cols[0], vals[0] = rows[0][diag_keep], cols[0][diag_keep], vals[0][diag_keep]
        r, c, v = (np.concatenate(a) for a in (rows, cols, vals))
        o = np.lexsort((c, r))
        r, c, v = r[o], c[o], v[o]
        indptr = np.zeros(n + 1, dtype=PETSc.IntType)
        np.add.at(indptr, r + 1, 1)
        indptr = np.cumsum(indptr).astype(PETSc.IntType)
        T = PETSc.Mat().createAIJ(size=(n, n), csr=(indptr, c.astype(PETSc.IntType), v.astype(PETSc.ScalarType)),
                                  comm=MPI.COMM_SELF)
        T.assemble()
        return T

    def _psri_weight(self, thickness: float):
        """DG0 field alpha = min(1, (t/h)^2), h = cell diameter from the corner nodes,
        t = ``thickness`` (the section's bending thickness, see __init__).

        Partial selective reduced integration: shear energy = alpha * full rule +
        (1 - alpha) * reduced rule; thick cells (alpha -> 1) keep the consistent full
        rule, thin cells the lock-free reduced one (CellDiameter is not lowered for
        degree-2 geometry, hence the precomputed field)."""
        g = compat.geometry_dofmap(self.msh)
        x = self.msh.geometry.x[g[:, : (3 if g.shape[1] == 6 else 4)]]
        h = np.max([np.linalg.norm(x[:, i] - x[:, j], axis=1)
                    for i in range(x.shape[1]) for j in range(i)], axis=0)
        W = compat.dg0_space(self.msh)
        alpha = fem.Function(W)
        alpha.x.array[compat.cell_dofs(W.dofmap)[:, 0]] = np.minimum(1.0, (thickness / h) ** 2)
        return alpha

    def _assemble_and_factorise(self):
        t0 = time.perf_counter()
        self.K_full = compat.assemble_matrix(self.a)
        # direction supports and ties: exact change of basis K_loc = T^T K T at those nodes
        self.T = self._transform() if (self._basis or self._ties is not None) else None
        K = self.K_full.PtAP(self.T) if self.T is not None else self.K_full.copy()
        K.zeroRowsColumns(self.bc_dofs, 1.0)
        self.K = K
        self.timings["assembly"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        if getattr(self, "lu", None) is not None:  # a new section or tension: the old factor goes
            self.lu.close()
        self.lu = lu_solver.make(K, self.solver_comm)  # numeric factorisation happens here, once
        self.solver_name = self.lu.name
        self.timings["factorisation"] = time.perf_counter() - t0

    # ------------------------------------------------------------------ loads
    def self_weight_vector(self) -> np.ndarray:
        """Consistent self-weight load vector (mass_per_area * gravity), assembled once."""
        if self._f_sw is None:
            self._f_sw = compat.assemble_vector(self.L_sw)
        return self._f_sw

    @property
    def weight(self) -> np.ndarray:
        """Total self-weight force (3,) [N] = mass_per_area * area * gravity."""
        return self.area * np.asarray(self.c_mg.value, dtype=float)

    def area_load(self, traction) -> np.ndarray:
        """Consistent nodal forces (N, 3) [N] of a uniform traction ``traction`` (3,) [Pa].

        Lumps the P2 load onto the nodes (the bubble share goes to the element's nodes
        in proportion to its corner/edge weights, keeping the resultant exact)."""
        w = self._nodal_area()
        return w[:, None] * np.asarray(traction, float)[None, :]

    def _nodal_area(self) -> np.ndarray:
        if not hasattr(self, "_w_area"):
            g = self.self_weight_vector()
            mg = np.asarray(self.c_mg.value, float)
            c = int(np.argmax(np.abs(mg)))
            if abs(mg[c]) == 0.0:
                raise ValueError("area_load needs mass_per_area > 0 and gravity != 0")
            w = np.zeros(self.n_nodes)
            ok = self.node_dofs[:, c] >= 0
            w[ok] = g[self.node_dofs[ok, c]] / mg[c]
            self._w_area = w * self.area / w.sum()  # bubble share redistributed pro rata
        return self._w_area

    def load_vector(self, nodal_forces=None, self_weight: bool = False) -> np.ndarray:
        """Global load vector (dofs) of nodal forces (N, 3) [N], plus self-weight if asked."""
        f = self.self_weight_vector().copy() if self_weight else np.zeros(self.n_dofs)
        if nodal_forces is not None:
            F = np.asarray(nodal_forces, float).reshape(self.n_nodes, 3)
            used = self.node_dofs[:, 0] >= 0
            if np.any(F[~used] != 0.0):
                raise ValueError("nodal forces on nodes that belong to no cell")
            np.add.at(f, self.node_dofs[used, :3].ravel(), F[used].ravel())
        return f

    # ------------------------------------------------------------------ solve
    def solve(self, nodal_forces=None, self_weight: bool = False) -> ShellSolution:
        """Displacement and reactions for nodal forces (N, 3) [N] (+ self-weight).

        With friction supports: the solve with the sliding directions free, the Coulomb
        stick/slip of those nodes on the condensed system (adapters/friction_supports.py),
        and one more solve with the friction forces applied; they join the reactions, and
        ``solution.friction`` holds the stick/slip state (``.nodes``: the node indices).

        With unilateral supports or ties (adapters/contact_supports.py): the bilateral solve,
        the active set of contact (and friction) on the condensed system, one solve with
        those displacements prescribed; ``solution.contact`` (ContactState) and
        ``solution.ties`` (TieForces); MechanismError if what lifts or slips leaves a mechanism."""
        f = self._full_load(nodal_forces, self_weight)
        if self._unilateral is not None:
            return self._solve_contact(f)
        sol, r = self._solve_local(f)
        if self._friction is None:
            sol.ties = self._tie_forces(sol, r)
            return sol
        t0 = time.perf_counter()  # friction without unilateral constraints: sliding dofs free
        nodes, s, d, mu = self._friction
        C, G = self._condensation()
        res = friction_supports.solve(C, G, (sol.u[nodes] * s).sum(1), (sol.reactions[nodes] * d).sum(1), mu)
        res.nodes = nodes
        if np.any(res.force != 0.0):
            F = np.zeros((self.n_nodes, 3))
            F[nodes] = res.force[:, None] * s
            sol, r = self._solve_local(f + self.load_vector(F))
            sol.reactions[nodes] += F[nodes]  # friction is a support force on the belt
        sol.friction = res
        sol.ties = self._tie_forces(sol, r)
        sol.timings["friction"] = time.perf_counter() - t0
        return sol

    def forming_load(self) -> np.ndarray:
        """Load vector (dofs) of the forming prestress: -int ((A e0 + B k0) . eps(v) + (B e0 + D k0) . kappa(v)) dA."""
        if self._f_k0 is None:
            self._f_k0 = compat.assemble_vector(self.L_k0)
        return self._f_k0

    def _solve_contact(self, f: np.ndarray) -> ShellSolution:
        """Unilateral supports and ties (+ friction): the bilateral solve, the active set on
        the condensed system (adapters/contact_supports.py), one solve with the contact
        displacements prescribed (and the friction forces applied)."""
        t0 = time.perf_counter()
        U = self._unilateral
        dofs, g0 = U["dofs"], U["g0"]
        sol0, r0 = self._solve_local(f)
        K, Nz = self._contact_condensation()
        m_all = len(dofs)
        if self._friction is None:
            x, lam, its, ok = contact_supports.contact_qp(K, r0[dofs], g0, float(np.max(np.abs(sol0.u))),
                                                          start=self._contact_start)
            if ok:
                self._contact_start = x
            outer, res, held, z = 1, None, dofs, x
            fixed = np.zeros(0, np.int64), np.zeros(0)
        else:  # contact and stick/slip in one active set; the sliding dofs are held too
            nodes, s, d, mu = self._friction
            pos = {int(n): i for i, n in enumerate(U["nodes"])}
            ci = np.array([pos.get(int(n), -1) for n in nodes])
            held = np.concatenate([dofs, self._slide_dofs])
            z, r_all, res, its, outer, ok = contact_supports.contact_friction(
                K, r0[held], g0, mu, ci, (sol0.reactions[nodes] * d).sum(1), Nz, start=self._contact_start)
            if ok:
                self._contact_start = z  # the next solve starts from here: a quasi-static loading path
            res.nodes = nodes
            x = z[:m_all]
            known = (res.state != 0) | (res.limit == 0.0)  # slipping or lifted: at the limit exactly
            fixed = self._slide_dofs[known], res.force[known]
        rel = contact_supports._released(x, g0)
        xg, r, tm = self._solve_raw(f, (held, z))
        r[dofs[rel]] = 0.0  # a lifted node or an open tie carries nothing (round-off removed)
        touch = dofs[~rel]  # in contact: compressive; the round-off sign of a zero force removed
        tiny = (r[touch] < 0.0) & (r[touch] >= -contact_supports.ROUND_OFF * float(np.max(np.abs(r0[dofs]))))
        r[touch[tiny]] = 0.0
        r[fixed[0]] = fixed[1]
        sol = self._solution(xg, r, tm)
        if res is not None:
            sol.friction = res
        m = len(U["nodes"])
        if m:
            sol.contact = contact_supports.ContactState(
                nodes=U["nodes"], force=r[dofs[:m]], gap=g0[:m] + x[:m], in_contact=~rel[:m],
                iterations=its, outer_iterations=outer, converged=bool(ok))
        sol.ties = self._tie_forces(sol, r, rel[m:])
        sol.timings["contact"] = time.perf_counter() - t0
        return sol

    def _contact_condensation(self):
        """K (n, n): forces at the held unilateral dofs (then the friction nodes' sliding
        dofs) from a unit displacement of each (the others held); Nz (p, n): the friction
        nodes' normal forces from it. The lifting solves of all n dofs at once, in blocks
        (one multi-right-hand-side solve of the factor each), once per model."""
        if self._contact_condensed is None:
            t0 = time.perf_counter()
            fr = self._friction
            dofs = self._unilateral["dofs"] if fr is None else np.concatenate([self._unilateral["dofs"],
                                                                                self._slide_dofs])
            n = len(dofs)
            p = 0 if fr is None else len(fr[0])
            K, Nz = np.zeros((n, n)), np.zeros((p, n))
            Kl = self._local_stiffness()  # T^T K T, without the constrained rows and columns removed
            normal = self._normal_rows(fr) if p else None
            for lo in range(0, n, LIFT_BLOCK):
                cols = dofs[lo:lo + LIFT_BLOCK]
                k = len(cols)
                B = -Kl[:, cols].toarray()  # the unit displacements moved to the right-hand side
                B[self.bc_dofs] = 0.0
                B[cols, np.arange(k)] = 1.0
                X = self.lu.solve_block(B)
                R = Kl @ X  # the residual in the constraint basis: the held dofs' forces
                K[:, lo:lo + k] = R[dofs]
                if p:
                    Nz[:, lo:lo + k] = normal @ R
            self._contact_condensed = (0.5 * (K + K.T), Nz)  # K is symmetric; round-off removed
            self.timings["contact_condensation"] = time.perf_counter() - t0
        return self._contact_condensed

    def _local_stiffness(self):
        """The stiffness in the constraint basis (scipy CSR), constrained dofs kept."""
        from scipy import sparse

        A = self.K_full.PtAP(self.T) if self.T is not None else self.K_full
        ai, aj, av = A.getValuesCSR()
        out = sparse.csr_matrix((av.copy(), aj.copy(), ai.copy()), shape=A.getSize())
        if A is not self.K_full:
            A.destroy()  # PETSc's copy: freed here, not when the garbage collector gets to it
        return out

    def _normal_rows(self, fr):
        """(p, n_dofs): the friction nodes' normal reactions (reactions . d) from a residual in the
        constraint basis, as _nodal_solution forms the reactions (constrained dofs, rotated back)."""
        from scipy import sparse

        nodes, _, d, _ = fr
        mask = self._reaction_mask()
        rows, cols, vals = [], [], []
        for i, (node, di) in enumerate(zip(nodes, d)):
            nd = self.node_dofs[node, :3]
            Q = self._basis[int(node)][0] if int(node) in self._basis else np.eye(3)
            w = (Q.T @ di) * mask[nd]  # reaction . d = sum_k r_k (Q e_k . d) over the constrained k
            rows += [i] * 3
            cols += list(nd)
            vals += list(w)
        return sparse.csr_matrix((vals, (rows, cols)), shape=(len(nodes), self.n_dofs))

    def _tie_forces(self, sol: ShellSolution, r: np.ndarray, released=None):
        """TieForces of a solution from its residual in the constraint basis, or None;
        ``released``: which unilateral ties opened."""
        t = self._ties
        if t is None:
            return None
        P = len(t["dep"])
        nd = self.node_dofs[t["dep"]]
        sgn = np.where(t["dep_is_b"], 1.0, -1.0)[:, None]  # residual at a dependent a = minus the force on b
        force, moment = np.zeros((P, 3)), np.zeros((P, 3))
        w = t["welded"]
        force[w], moment[w] = sgn[w] * r[nd[w, :3]], sgn[w] * r[nd[w, 3:]]
        # a dependent a: its moment is about a; the tie's moment on b is about b (the arm's share)
        arm = self.mesh.nodes[t["pairs"][:, 1]] - self.mesh.nodes[t["pairs"][:, 0]]
        on_a = w & ~t["dep_is_b"] & t["armed"]
        moment[on_a] -= np.cross(arm[on_a], force[on_a])
        fn = np.where(w, np.einsum("ij,ij->i", force, t["normal"]), r[nd[:, 0]])
        force[~w] = fn[~w, None] * t["normal"][~w]
        a, b = t["pairs"][:, 0], t["pairs"][:, 1]
        opening = np.einsum("ij,ij->i", sol.u[b] - sol.u[a], t["normal"])
        closed = np.ones(P, bool)
        if released is not None:
            closed[self._unilateral["ties"]] = ~released
        return contact_supports.TieForces(pairs=t["pairs"], welded=w, normal_force=fn, force=force,
                                          moment=moment, opening=opening, in_contact=closed)

    def _condensation(self):
        """C (n, n): displacement along s_i from a unit force along s_j; G (n, n): radial
        force at i from it. One solve per friction node, once per model."""
        if self._condensed is None:
            t0 = time.perf_counter()
            nodes, s, d, _ = self._friction
            C, G = np.zeros((len(nodes), len(nodes))), np.zeros((len(nodes), len(nodes)))
            for j, (n, sj) in enumerate(zip(nodes, s)):
                F = np.zeros((self.n_nodes, 3))
                F[n] = sj
                sol = self._solve_vector(self.load_vector(F))
                C[:, j] = (sol.u[nodes] * s).sum(1)
                G[:, j] = (sol.reactions[nodes] * d).sum(1)
            self._condensed = (0.5 * (C + C.T), G)  # C is symmetric; round-off removed
            self.timings["friction_condensation"] = time.perf_counter() - t0
        return self._condensed

    def _solve_vector(self, f: np.ndarray) -> ShellSolution:
        """The linear solve for a global load vector f (dofs)."""
        return self._solve_local(f)[0]

    def solve_many(self, loads, self_weight: bool = False, for_noise: bool = False) -> list:
        """``solve`` for each of a list of nodal-force arrays (N, 3): one multi-right-hand-side
        solve of the LU factor per block of loads (a window's samples through the error-bar chain,
        coupler/statistics/uncertainty.py) where the supports are bilateral and frictionless; one
        ``solve`` each otherwise (the contact and friction iterations are per load)."""
        loads = list(loads)
        # a subclass with a solve of its own (the geometrically nonlinear shell) keeps it
        if (type(self).solve is not ShellModel.solve or self._unilateral is not None or self._friction is not None
                or not loads):
            return [self.solve(f, self_weight) for f in loads]
        out = []
        for lo in range(0, len(loads), LIFT_BLOCK):
            t0 = time.perf_counter()
            F = [self._full_load(f, self_weight) for f in loads[lo:lo + LIFT_BLOCK]]
            B = np.stack([self._to_local(f) for f in F], axis=1)
            B[self.bc_dofs] = 0.0
            t_rhs = time.perf_counter() - t0
            t0 = time.perf_counter()
            X = self.lu.solve_block(B)
            t_solve = (time.perf_counter() - t0) / len(F)
            for j, f in enumerate(F):
                t0 = time.perf_counter()
                x = self._to_global(X[:, j])
                r = self._residual(x, f)
                sol = self._solution(x, r, {"rhs": t_rhs / len(F), "solve": t_solve,
                                            "reactions": time.perf_counter() - t0})
                sol.ties = self._tie_forces(sol, r)
                out.append(sol)
        return out

    def _full_load(self, nodal_forces, self_weight: bool) -> np.ndarray:
        """The load vector (dofs) of a solve: the nodal forces (+ self-weight) and the forming prestress."""
        f = self.load_vector(nodal_forces, self_weight)
        return f + self.forming_load() if self._k0 is not None else f

    def _residual(self, x: np.ndarray, f: np.ndarray) -> np.ndarray:
        """K x - f in the constraint basis: the support reactions at the constrained dofs."""
        return self._to_local(self._k_full_mult(x) - f)

    def _solve_local(self, f: np.ndarray, prescribed=None):
        """(solution, residual K u - f in the constraint basis) for a load vector f (dofs);
        ``prescribed`` = (local constrained dofs, values): those held at the values instead of 0."""
        x, r, tm = self._solve_raw(f, prescribed)
        return self._solution(x, r, tm), r

    def _solution(self, x, r, tm) -> ShellSolution:
        u, th, R, M = self._nodal_solution(x, r)
        return ShellSolution(u, R, M, th, tm, dofs=x)

    def _solve_raw(self, f: np.ndarray, prescribed=None):
        tm = {}
        t0 = time.perf_counter()
        b = self._to_local(f)
        if prescribed is not None:  # lifting: move the known values to the right-hand side
            z = np.zeros(self.n_dofs)
            z[prescribed[0]] = prescribed[1]
            b -= self._to_local(self._k_full_mult(self._to_global(z)))
        b[self.bc_dofs] = 0.0
        if prescribed is not None:
            b[prescribed[0]] = prescribed[1]
        tm["rhs"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        y = self.lu.solve(b)
        if y is None:
            raise RuntimeError("LU solve failed (a zero pivot: a mechanism the supports leave free)")
        x = self._to_global(y)
        tm["solve"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        r = self._residual(x, f)
        tm["reactions"] = time.perf_counter() - t0
        return x, r, tm

    def _k_full_mult(self, x: np.ndarray) -> np.ndarray:
        r_vec, x_vec = self.K_full.createVecLeft(), self.K_full.createVecRight()
        x_vec.setArray(x)
        self.K_full.mult(x_vec, r_vec)
        out = r_vec.getArray().copy()
        r_vec.destroy(); x_vec.destroy()
        return out

    def _reaction_mask(self) -> np.ndarray:
        """The dofs whose residual is a support reaction: the constrained ones, not the ties' (tie
        forces are internal, TieForces)."""
        mask = np.zeros(self.n_dofs, bool)
        mask[self.bc_dofs] = True
        mask[self._tie_dofs] = False
        return mask

    def _nodal_solution(self, x: np.ndarray, r: np.ndarray):
        """(u, rotations, reactions, reaction moments), each (N, 3), from the global dof vector
        ``x`` and the residual ``r`` in the constraint basis: the reactions are the residual at
        the constrained dofs only, back in x, y, z (zero elsewhere and at unused nodes)."""
        mask = self._reaction_mask()
        nd = self.node_dofs
        used = nd[:, 0] >= 0
        u, th, R, M = (np.zeros((self.n_nodes, 3)) for _ in range(4))
        u[used], th[used] = x[nd[used, :3]], x[nd[used, 3:]]
        rr = self._apply_basis(np.where(mask, r, 0.0), False)  # forces: the nodes' rotations only
        R[used], M[used] = rr[nd[used, :3]], rr[nd[used, 3:]]
        return u, th, R, M

    # ------------------------------------------------------------------ stress recovery
    def membrane_forces(self, solution: ShellSolution) -> MembraneForces:
        """Membrane force resultants per cell [N/m] of a linear solution of this model.

        What the linear model carries in its membrane: the pre-tension's prestress
        N0 e1 (x) e1 (N0 = tension / width, in equilibrium with the dead take-up traction at
        the belt ends, which is no load of the solve) plus the increment A eps + B kappa of
        the solution (the section's membrane and coupling stiffness; kappa matters when
        B != 0). Each cell's value is its average over the cell (the full quadrature rule);
        principal values of the 2x2 tensor [[N11, N12], [N12, N22]] in the e1, e2 frame.
        Left out, being beyond a linearisation about the pre-tensioned state: the
        second-order stretching A eta of the sag (adapters/shell_nonlinear.py has it) and
        the in-plane part N0 eps11 of the geometric stiffness that separates the nominal
        from this 2nd Piola-Kirchhoff force (relative size N0 / A11 of the increment)."""
        x = getattr(solution, "dofs", None)
        if x is None or len(x) != self.n_dofs:
            raise ValueError("membrane_forces needs a solution of this linear model's solve (it re-reads its dofs)")
        if not hasattr(self, "_membrane"):
            self._membrane = self._membrane_form()
        form, W, z = self._membrane
        z.x.array[:] = x
        z.x.scatter_forward()
        blocks = compat.cell_dofs(W.dofmap)[:, 0]
        v = compat.assemble_vector(form).reshape(-1, 7)[blocks]  # per cell: int N, int x, area
        area = v[:, 6]
        N = v[:, :3] / area[:, None]
        N[:, 0] += float(self.c_N0.value)
        mean, half = 0.5 * (N[:, 0] + N[:, 1]), 0.5 * (N[:, 0] - N[:, 1])
        r = np.hypot(half, N[:, 2])
        return MembraneForces(centroid=v[:, 3:6] / area[:, None], area=area, N=N, prestress=float(self.c_N0.value),
                              n_min=mean - r, n_max=mean + r,
                              angle_min=0.5 * np.arctan2(-2.0 * N[:, 2], -(N[:, 0] - N[:, 1])))

    def strains(self, solution: ShellSolution, reference_points=None, reference_weights=None,
                degree: int = Q_FULL) -> StrainSample:
        """The solution's strains at ``reference_points`` (n, 2) of every cell (default: the
        ``degree`` Gauss rule, the membrane and bending forms' own; reference_weights default to
        the rule's, or ones). The strains of the P2 fields are polynomials on each cell: the
        points see them exactly, without a projection."""
        x = getattr(solution, "dofs", None)
        if x is None or len(x) != self.n_dofs:
            raise ValueError("strains needs a solution of this linear model's solve (it re-reads its dofs)")
        if reference_points is None:
            reference_points, reference_weights = compat.quadrature(str(self.msh.ufl_cell().cellname()), degree)
        X = np.asarray(reference_points, float)
        w = np.ones(len(X)) if reference_weights is None else np.asarray(reference_weights, float)
        cache = self.__dict__.setdefault("_strain_exprs", {})
        key = X.tobytes()
        if key not in cache:  # one compiled kernel per set of points (per-sample calls reuse it)
            z = fem.Function(self.V)
            u, th = ufl.split(z)
            eps, kap, gam, _ = _strains(u, th, *self.frame)
            J = ufl.Jacobian(self.msh)
            n = ufl.cross(ufl.as_vector([J[i, 0] for i in range(3)]), ufl.as_vector([J[i, 1] for i in range(3)]))
            e = ufl.as_vector([*eps, *kap, *gam, *ufl.SpatialCoordinate(self.msh), ufl.sqrt(ufl.dot(n, n))])
            cache[key] = (z, compat.expression(e, X))
        z, compiled = cache[key]
        z.x.array[:] = x
        z.x.scatter_forward()
        v = compat.eval_expression(self.msh, compiled, len(X))
        return StrainSample(points=v[..., 8:11], strains=v[..., :8], weights=v[..., 11] * w[None, :])

    def _membrane_form(self):
        """(compiled form, its DG0 space, the Function it reads): per cell the integrals of
        A eps + B kappa (3), of the position (3) and of 1, in one assembly."""
        W = compat.dg0_space(self.msh, 7)
        z = fem.Function(self.V)
        u, th = ufl.split(z)
        eps, kap = _strains(u, th, *self.frame)[:2]
        N = ufl.dot(self.c_A, eps) + ufl.dot(self.c_B, kap)
        if self._k0 is not None:
            N = N + ufl.dot(self.c_B, self._k0)  # forming prestress B k0 (zero for B = 0) + A e0
            if self._e0 is not None:
                N = N + ufl.dot(self.c_A, self._e0)
        X = ufl.SpatialCoordinate(self.msh)
        w = ufl.TestFunction(W)
        f = ufl.as_vector([N[0], N[1], N[2], X[0], X[1], X[2], 1.0])
        return compat.form(ufl.dot(f, w) * self.dx_full), W, z

    def _apply_basis(self, a: np.ndarray, transpose: bool) -> np.ndarray:
        """Rotate the translation triples of direction-constrained nodes: T^T a or T a."""
        a = np.array(a, dtype=float)  # always a copy
        for node, (Q, _) in self._basis.items():
            d = self.node_dofs[node, :3]
            a[d] = (Q.T if transpose else Q) @ a[d]
        return a

    def _to_local(self, a):
        if self._ties is not None:
            return self._t_mult(a, True)
        return self._apply_basis(a, True)

    def _to_global(self, a):
        if self._ties is not None:
            return self._t_mult(a, False)
        return self._apply_basis(a, False)

    def _t_mult(self, a, transpose: bool) -> np.ndarray:
        """T^T a or T a with the sparse T (ties couple nodes: not a per-node rotation)."""
        v, w = self.T.createVecRight(), self.T.createVecLeft()
        v.setArray(np.asarray(a, dtype=float))
        (self.T.multTranspose if transpose else self.T.mult)(v, w)
        out = w.getArray().copy()
        v.destroy(); w.destroy()
        return out

    # ------------------------------------------------------------------ output
    def close(self) -> None:
        """The factorisations' memory (and, distributed, the other ranks' shares) given back."""
        for name in ("lu", "_nl_lu"):
            lu = getattr(self, name, None)
            if lu is not None:
                lu.close()
                setattr(self, name, None)

    def write(self, path: str, solution: ShellSolution) -> None:
        """Write the displacement field (degree 2, on the shell mesh) to ``.xdmf`` or ``.pvd``."""
        W = compat.vector_p2_space(self.msh)
        w = fem.Function(W, name="displacement")
        g = compat.geometry_dofmap(self.msh)
        inp = np.asarray(self.msh.geometry.input_global_indices, dtype=np.int64)[g]
        blocks = compat.cell_dofs(W.dofmap)
        vals = w.x.array.reshape(-1, 3)
        vals[blocks.ravel()] = solution.u[inp.ravel()]
        w.x.scatter_forward()
        compat.write_function(path, self.msh, w)
