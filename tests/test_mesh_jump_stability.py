"""Where the naive method fails: a belt shape change applied as one STL swap launches
particles (LIGGGHTS walls are re-imported whole, and a wall that jumps into a bed creates
overlaps of the jump's size); the coupler's staged swaps keep the bed at rest."""
import numpy as np

from adapters.liggghts_adapter import LiggghtsDEM
from coupler.coupling import jumps
from meshes.facets import facets_from_mesh
from meshes.plate_geometry import plate_mesh
from test_liggghts_adapter import R, scene


def max_speed_after_lift(tmp_path, lift: float, max_jump: float | None) -> float:
    mesh = plate_mesh(0.2, 0.1, 0.025, "quad9")
    tmp_path.mkdir(parents=True, exist_ok=True)
    fac = facets_from_mesh(mesh)
    dem = LiggghtsDEM(tmp_path, scene())
    try:
        dem.start(fac)
        dem.advance(0.3, "settle")
        u = np.zeros_like(mesh.nodes)
        u[:, 2] = lift  # the whole wall moves up into the bed
        stages = [u] if max_jump is None else jumps.stages(np.zeros_like(u), u, R, max_jump)
        for st in stages:
            dem.set_wall(facets_from_mesh(mesh.displaced(st)), relax=0.004)
        p = dem.particles()
    finally:
        dem.close()
    return float(np.linalg.norm(p.velocity, axis=1).max())


def test_staged_swaps_do_not_launch_particles(tmp_path):
    lift = 0.5 * R  # half a radius: the jump the reference notes saw launch particles
    v_jump = max_speed_after_lift(tmp_path / "a", lift, None)
    v_staged = max_speed_after_lift(tmp_path / "b", lift, 0.1)
    print(f"max particle speed after a {lift * 1e3:.1f} mm lift: one swap {v_jump:.3f} m/s, "
          f"staged (0.1 r per swap) {v_staged:.3f} m/s")
    # Hertzian contact energy grows as overlap^(5/2): five jumps of 0.1 r release at most
    # 5 * (1/5)^(5/2) = 1/11 of the energy of one 0.5 r jump (less, as the bed relaxes in
    # between), so the fastest particle is at least sqrt(11) = 3.3 times slower.
    assert v_jump > 3 * v_staged
