"""What case.fidelity = 'auto' chooses for the pouch conveyor (coupler/case/fidelity.py): the pipe's
choices (coupler/scenes/poured_bed.py: the conveyor's measured rules of the DEM bed, the pours a
fall into the pouch apart, ten samples per window, two-way coupling). What auto does not choose for
a pouch, because nothing was measured for it: the particle size and the mesh (bulk.radius,
pouch.element_size, pouch.n_across), and the shell (always the nonlinear one: the pouch hangs)."""
from __future__ import annotations

from ..poured_bed import choose as choose_poured
from .dem import pass_time, period


def choose(path, case, ch) -> None:
    choose_poured(ch, case, pass_time(case), period(case), "into the pouch",
                  "every edge roller's force and the pouch's depth at mid-span",
                  "the belt is the bulk's whole wall and hangs: the pouch's shape under the bulk moves the wall "
                  "everywhere, and no one-way range was measured for pouches")
