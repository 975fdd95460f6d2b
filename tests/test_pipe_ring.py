"""The pipe belt cross-section's closed form (coupler/scenes/pipe/ring.py): numpy only."""
import math

import numpy as np
import pytest

from coupler.scenes.pipe.ring import G, ring_solution

R, EI, MASS = 0.131, 8.0, 13.0  # m, N m, kg/m^2: an EP fabric pipe belt of D = 250 mm
PHI = 1.21  # rad, the overlap of a 1000 mm belt (geometry.pipe_mesh's default)
EA = 12 * EI / 0.0112 ** 2  # homogeneous section of 11.2 mm: 8 EI when welded


def test_ring_on_one_bottom_support_under_own_weight_matches_the_closed_form():
    # thin ring, weight w per length, one support at the bottom (Roark/Young table 9.2 case 15
    # with k1 = k2 = 1: M_top = w R^2 / 2, M_bottom = 3 w R^2 / 2, both flattening): from the
    # two compatibility integrals of the half ring, M(f) = w R^2 (f sin f + cos f / 2 - 1),
    # f the angle from the top; positive = the curvature grows. Restraints top and bottom
    # (tangential) only hold the rigid motion: zero by symmetry.
    s = ring_solution(R, EI, MASS, overlap_model="none", forming=False, roll_angles=[-math.pi / 2],
                      restraint_angles=[math.pi / 2, -math.pi / 2])
    w = MASS * G
    f = np.mod(s.psi - math.pi / 2, 2 * math.pi)
    f = np.where(f <= math.pi, f, 2 * math.pi - f)
    ref = w * R ** 2 * (f * np.sin(f) + np.cos(f) / 2 - 1)
    assert np.abs(s.moment_elastic - ref).max() < 1e-6 * w * R ** 2
    assert s.force[0] == pytest.approx(2 * math.pi * R * w, rel=1e-12)
    assert np.abs(s.restraint_force).max() < 1e-9 * w * R


CASES = {"none": {}, "sliding": {"overlap_angle": PHI},
         "welded": {"overlap_angle": PHI, "membrane_stiffness": EA}}


@pytest.mark.parametrize("model", sorted(CASES))
@pytest.mark.parametrize("load", ["forming", "weight", "both"])
def test_statics_and_unilateral_contact(model, load):
    s = ring_solution(R, EI, MASS, overlap_model=model, forming=load != "weight",
                      weight=load != "forming", **CASES[model])
    layers = 2 * math.pi + (0 if model == "none" else PHI)
    W = MASS * G * R * layers if load != "forming" else 0.0
    assert s.weight == pytest.approx(W, rel=1e-12, abs=1e-12)
    scale = MASS * G * R + EI / R ** 2  # a force per metre either load gives
    assert s.vertical_reaction() == pytest.approx(W, abs=1e-9 * scale)
    assert abs(np.sum(s.force * -np.cos(s.roll_angles)) + s.restraint_force[0]) < 1e-9 * scale  # bottom restraint: along y
    # rolls push, never pull; a released roll stands off
    assert (s.force >= -1e-9 * scale).all()
    assert np.all(s.roll_displacement[~s.active] >= -1e-12)
    assert np.allclose(s.force[~s.active], 0.0)
    if model == "sliding":  # the layers press or part, never pull
        assert (s.link_force >= -1e-9 * scale).all()


def test_seamless_ring_under_forming_alone_needs_no_contact_force():
    s = ring_solution(R, EI, MASS, overlap_model="none", forming=True, weight=False)
    assert np.abs(s.force).max() < 1e-9 * EI / R ** 2
    assert np.allclose(s.moment, EI / R, rtol=1e-12)  # the uniform forming moment, nothing else


def test_symmetric_loads_give_symmetric_reactions():
    # left/right pairs of the hexagon with a roll at the bottom: (1, 5) and (2, 4)
    for model, kw in (("none", dict(forming=False)), ("welded", dict(weight=False)),
                      ("welded", {}), ("sliding", dict(unilateral_links=False))):
        s = ring_solution(R, EI, MASS, overlap_model=model, **{**CASES[model], **kw})
        f = s.force
        assert f[1] == pytest.approx(f[5], rel=1e-9, abs=1e-9) and f[2] == pytest.approx(f[4], rel=1e-9, abs=1e-9)
    # the unilateral overlap is not mirror-symmetric: the inner edge presses, the outer lifts
    s = ring_solution(R, EI, MASS, overlap_model="sliding", overlap_angle=PHI, weight=False)
    assert abs(s.force[2] - s.force[4]) > 0.1 * s.force.max()
    assert s.link_active[0] and not s.link_active[-1]


def test_the_overlap_model_matters_for_the_forming_forces():
    # forming alone: seamless 0; welded (8 EI) and sliding both press (the edges open the belt)
    f = {m: ring_solution(R, EI, MASS, overlap_model=m, weight=False, **CASES[m]).force.sum() for m in CASES}
    assert f["none"] == pytest.approx(0.0, abs=1e-9)
    assert f["welded"] > 2 * EI / R ** 2 and f["sliding"] > 2 * EI / R ** 2  # EI/R^2 = M0/R
    assert abs(f["welded"] - f["sliding"]) > 0.1 * f["sliding"]


def test_hoop_strain_on_one_bottom_support_matches_the_closed_form():
    # with EA, the half ring's two compatibility conditions (rotation and horizontal displacement
    # at the top, bending + hoop terms) give the top moment C = -(w R^2 / 2)(1 - a)/(1 + a),
    # a = EI / (EA R^2), so M(f) = w R^2 (f sin f + cos f - 1) + C cos f: to first order in a
    # Roark's k2 = 1 - a (M_top = w R^2 (k2 - 1/2))
    for t in (0.0112, 0.03):
        ea = 12 * EI / t ** 2
        a = EI / (ea * R ** 2)
        s = ring_solution(R, EI, MASS, overlap_model="none", forming=False, roll_angles=[-math.pi / 2],
                          restraint_angles=[math.pi / 2, -math.pi / 2], membrane_stiffness=ea)
        w = MASS * G
        f = np.mod(s.psi - math.pi / 2, 2 * math.pi)
        f = np.where(f <= math.pi, f, 2 * math.pi - f)
        ref = w * R ** 2 * (f * np.sin(f) + np.cos(f) - 1 - np.cos(f) / 2 * (1 - a) / (1 + a))
        assert np.abs(s.moment_elastic - ref).max() < 1e-6 * w * R ** 2
    # on the hexagon, the hoop strain of the 11.2 mm section moves the small roll forces by a few
    # per cent (the ring on six rigid points is stiff in bending): keep EA when comparing a shell
    base = ring_solution(R, EI, MASS, overlap_model="none", forming=False).force
    ext = ring_solution(R, EI, MASS, overlap_model="none", forming=False, membrane_stiffness=EA).force
    assert 1e-3 < np.abs(ext - base).max() / base.max() < 5e-2


def test_transverse_shear_on_one_bottom_support_matches_the_closed_form():
    # with shear strain Q / S too, the half ring's compatibility condition for the horizontal displacement at the
    # top gains (1/S) int Q sin f df: the top moment becomes -(w R^2 / 2)(1 - a + b)/(1 + a + b), b = EI / (S R^2)
    # (Roark's beta); b = 0.05 and 0.5 (the EP800/4 preset's rubber shear: b = 0.02 with D22 = 8.16 N m)
    w = MASS * G
    for b in (0.05, 0.5):
        ea = 12 * EI / 0.0112 ** 2
        a = EI / (ea * R ** 2)
        s = ring_solution(R, EI, MASS, overlap_model="none", forming=False, roll_angles=[-math.pi / 2],
                          restraint_angles=[math.pi / 2, -math.pi / 2], membrane_stiffness=ea,
                          shear_stiffness=EI / (b * R ** 2))
        f = np.mod(s.psi - math.pi / 2, 2 * math.pi)
        f = np.where(f <= math.pi, f, 2 * math.pi - f)
        ref = w * R ** 2 * (f * np.sin(f) + np.cos(f) - 1 - np.cos(f) / 2 * (1 - a + b) / (1 + a + b))
        assert np.abs(s.moment_elastic - ref).max() < 1e-6 * w * R ** 2


LAYERED = dict(membrane_stiffness=2.006e6, coupling=2854.6, shear_stiffness=2.19e4)  # EP800/4: A22, -B22, S23


@pytest.mark.parametrize("model", sorted(CASES))
def test_layered_statics_and_forming(model):
    """The coupled section (B, S): statics for every overlap model and load; formed without membrane force
    (N0 = 0, M0 = D22* / R) the seamless ring needs no contact force, as with B = 0; bent about its mid-surface
    (N0 = B / R, the default) the seamless ring shrinks off its rolls and hangs on the bottom ones."""
    kw = {**CASES[model], **LAYERED}
    d_star = EI - LAYERED["coupling"] ** 2 / LAYERED["membrane_stiffness"]
    scale = MASS * G * R + EI / R ** 2
    for forming, weight in ((True, True), (False, True), (True, False)):
        free = ring_solution(R, EI, MASS, overlap_model=model, forming=forming, weight=weight,
                             forming_resultants=(0.0, d_star / R), **kw)
        assert free.vertical_reaction() == pytest.approx(free.weight, abs=1e-9 * scale)
        assert (free.force >= -1e-9 * scale).all() and np.allclose(free.force[~free.active], 0.0)
        if model == "none" and not weight:
            assert np.abs(free.force).max() < 1e-9 * EI / R ** 2
            assert np.allclose(free.moment, d_star / R, rtol=1e-9)
    if model == "none":
        bent = ring_solution(R, EI, MASS, overlap_model=model, **kw)
        assert np.all(bent.force[2:5] == 0.0) and not bent.active[2:5].any()
        assert bent.vertical_reaction() == pytest.approx(bent.weight, rel=1e-9)
