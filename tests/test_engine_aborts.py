"""LIGGGHTS 3.8 can end without an ERROR line: it segfaults on a truncated STL and calls
MPI_ABORT on a wall with collapsed facets. The EngineError then says so and points at the
input block it ran and the last wall file it read (its 'Reading STL file' line), not only
"the DEM run reported an error". A real LIGGGHTS for the segfault; a fake for MPI_ABORT."""
import pytest

from conftest import need

from adapters.engine_error import EngineError
from adapters.liggghts_process import LiggghtsProcess

SETUP = """atom_style granular
atom_modify map array sort 0 0
boundary f f f
newton off
communicate single vel yes
units si
region reg block -1 2 -1 2 -1 1 units box
create_box 1 reg
fix m1 all property/global youngsModulus peratomtype 5e6
fix m2 all property/global poissonsRatio peratomtype 0.45
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.3
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style gran model hertz tangential history
pair_coeff * *
timestep 1e-5""".splitlines()
FACET = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nendloop\nendfacet\n"


def test_a_segfault_on_a_truncated_wall_names_the_wall_and_the_block(tmp_path):
    need("liggghts")
    work = tmp_path / "dem"
    proc = LiggghtsProcess(work, "liggghts", silence_timeout=60.0)
    proc.run_block("setup", SETUP)
    (work / "belt_001.stl").write_text("solid belt\n" + FACET + "endsolid belt\n")
    proc.run_block("wall", ["fix wall1 all mesh/surface file belt_001.stl type 1"])  # a good wall first
    # cut inside a vertex line (as a full disk or a killed writer leaves a file): 3.8's reader segfaults
    (work / "belt_003.stl").write_text("solid belt\n" + FACET + "facet normal 0 0 1\nouter loop\nvertex 0 0 ")
    with pytest.raises(EngineError) as err:
        proc.run_block("swap", ["fix wall3 all mesh/surface file belt_003.stl type 1"])
    msg = str(err.value)
    assert "exit code -11 (SIGSEGV) without an ERROR line" in msg and "LIGGGHTS crashed" in msg
    assert f"the last wall it read: {work / 'belt_003.stl'}" in msg
    assert "input block 003_swap.in" in msg and err.value.input_path == work / "inputs" / "003_swap.in"
    assert "its last line before it stopped: 'Reading STL file 'belt_003.stl'" in msg
    assert "reported an error" not in msg
    proc.close()


def test_an_mpi_abort_without_an_error_line_names_the_wall(tmp_path):
    """Open MPI's banner as LIGGGHTS 3.8 left it on a wall with a collapsed facet (a fake binary)."""
    exe = tmp_path / "fake_liggghts"
    exe.write_text("#!/bin/sh\nread line\necho \"Reading STL file 'belt_003.stl' (mesh processing step 1/3) \"\n"
                   "echo 'Setting up run at Fri Dec 18 08:05:24 2026'\necho '-----------------------------------'\n"
                   "echo 'MPI_ABORT was invoked on rank 0 in communicator MPI_COMM_WORLD'\necho 'with errorcode 1.'\n"
                   "exit 1\n")
    exe.chmod(0o755)
    proc = LiggghtsProcess(tmp_path / "dem", str(exe), silence_timeout=10.0)
    with pytest.raises(EngineError) as err:
        proc.run_block("belt_start", ["run 1000"])
    msg = str(err.value)
    assert "exit code 1 without an ERROR line: LIGGGHTS called MPI_ABORT" in msg
    assert f"the last wall it read: {tmp_path / 'dem' / 'belt_003.stl'}" in msg
    assert "its last line before it stopped: 'Setting up run at" in msg and "001_belt_start.in" in msg


def test_an_error_line_is_still_reported_as_an_error(tmp_path):
    exe = tmp_path / "fake_liggghts"
    exe.write_text("#!/bin/sh\nread line\necho 'ERROR: Unknown command: bad (input.cpp:1)'\nexit 1\n")
    exe.chmod(0o755)
    proc = LiggghtsProcess(tmp_path / "dem", str(exe), silence_timeout=10.0)
    with pytest.raises(EngineError, match="reported an error") as err:
        proc.run_block("a", ["bad"])
    assert "without an ERROR line" not in str(err.value)
