"""What case.fidelity = 'auto' chooses for the pipe conveyor (coupler/case/fidelity.py).

The rules of the DEM bed carry over from the conveyor's (coupler/scenes/bed_fidelity.py,
each with its measurement there): the time step from the Rayleigh time, the swap margin and the
relaxation, the belt start and the averaging window from one transit of the periodic cell, two
independent beds and more until the roll forces and the sag meet the target error. What is the
pipe's own: the pours (fill_passes of them, each a fall across the pipe apart, then settling), ten
samples per window (each sample is one contact solve of the FE's active set for the error bars,
not a cheap re-application as on the conveyor) and two-way coupling always. What auto does not
choose for a pipe, because nothing was measured for it: the particle size and the mesh (the
case gives bulk.radius and pipe.element_size, pipe.n_circ).
"""
from __future__ import annotations

from ..poured_bed import choose as choose_poured
from .dem import pass_time, period


def choose(path, case, ch) -> None:
    choose_poured(ch, case, pass_time(case), period(case), "across the pipe",
                  "every roll force that is not zero within its error and the sag",
                  "the belt is the bulk's whole wall: the tube's ovality under the bulk moves the wall everywhere, and "
                  "no one-way range was measured for pipes")
