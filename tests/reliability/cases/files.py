# Bad packing files, bad state files and output paths that cannot be written (issue 8, items 8,
# 9 and 13): each ends in one line naming the file (and line) and what is wrong.
# Data files are in tests/reliability/data: a sparse 8-grain lattice in an 8 x 8 x 8 box with one
# defect each (the comment on their first line says which line is wrong).
import glob
import os
import shutil
import sys


def _cache_dir():
    """The packing cache given to bad_input_table.py (its second positional argument)."""
    args, positional = sys.argv[1:], []
    i = 0
    while i < len(args):
        if args[i] in ("-k", "-j"):
            i += 2
            continue
        positional.append(args[i])
        i += 1
    return os.path.abspath(positional[1])


def _real_h5():
    """A real wetpack HDF5 file: the cached 500-grain packing of the regress_packing fixture."""
    files = sorted(glob.glob(os.path.join(_cache_dir(), "packing-*.h5")))
    if not files:
        raise SystemExit("no cached packing in " + _cache_dir() + " (run the regress_packing fixture)")
    return files[0]


def truncated_state(tmp):
    with open(_real_h5(), "rb") as f:
        data = f.read()
    with open(os.path.join(tmp, "truncated.h5"), "wb") as f:
        f.write(data[: len(data) // 2])


def corrupt_state(tmp):
    # 1000 bytes of 'Z' over the root group's attribute heap (offset 800 of the file).
    path = os.path.join(tmp, "corrupt.h5")
    shutil.copyfile(_real_h5(), path)
    with open(path, "r+b") as f:
        f.seek(800)
        f.write(b"Z" * 1000)


def packing(name):
    return ["{small}", "-run", "dry", "-packing_file", "{data}/" + name]


SPACE = r"[Nn]o space left"

CASES = [
    # Packing CSV files: one defect each, named with file and line.
    dict(name="csv_duplicated_grain", args=packing("dup_grain.csv"),
         pattern=r"dup_grain\.csv:5: grain has the same centre as the grain of line 6 \(a duplicated row\?\)"),
    dict(name="csv_overlapping_pair", args=packing("overlap_pair.csv"),
         pattern=r"overlap_pair\.csv:3: grain overlaps the grain of line 11 by 80 % of the smaller radius "
                 r"\(at most 5 % allowed, -packing_overlap_tol\)"),
    dict(name="csv_overlap_tolerance_option", args=packing("overlap_pair.csv") + ["-packing_overlap_tol", "0.5"],
         pattern=r"overlap_pair\.csv:3: grain overlaps the grain of line 11 by 80 % .*at most 50 % allowed"),
    dict(name="csv_overlap_across_slabs_np2", args=packing("overlap_slab.csv"), ranks=2,
         pattern=r"overlap_slab\.csv:11: grain overlaps the grain of line 12 by 100 %"),
    dict(name="csv_overlap_across_cut_np3", args=packing("overlap_cut.csv"), ranks=3,
         pattern=r"overlap_cut\.csv:3: grain overlaps the grain of line 12 by 100 %"),
    dict(name="csv_grain_too_large", args=packing("large_grain.csv"),
         pattern=r"large_grain\.csv:11: grain of radius 2\.5 is too large for the box 8 x 8 x 8 "
                 r"\(a diameter may be at most half the smallest side, 4\)"),
    # Read in parallel (each rank its share of the lines): the first bad row of the file is
    # reported with its line, whichever rank read it, and a later one on another rank is not.
    dict(name="csv_bad_rows_spread_np3", args=packing("bad_rows_spread.csv"), ranks=3,
         pattern=r"bad_rows_spread\.csv:9: expected four numbers 'x,y,z,radius'"),
    dict(name="csv_late_bad_row_np3", args=packing("late_bad_row.csv"), ranks=3,
         pattern=r"late_bad_row\.csv:44: radius -1 is not positive"),
    # The same for x y z r files (read_rows_parallel serves both).
    dict(name="xyzr_bad_rows_spread_np3", args=packing("bad_rows_spread.xyzr") + ["-packing_box", "8,8,24"], ranks=3,
         pattern=r"bad_rows_spread\.xyzr:9: expected four numbers 'x y z r'"),
    dict(name="xyzr_late_bad_row_np3", args=packing("late_bad_row.xyzr") + ["-packing_box", "8,8,24"], ranks=3,
         pattern=r"late_bad_row\.xyzr:44: radius must be positive"),
    # LAMMPS dumps: each rank parses its share of the lines; ids meet on rank id mod P; the
    # first problem of the file wins.
    dict(name="lammps_late_bad_row_np3", args=packing("lammps_late_bad_row.dump"), ranks=3,
         pattern=r"lammps_late_bad_row\.dump:54: radius must be positive"),
    dict(name="lammps_dup_id_np3", args=packing("lammps_dup_id.dump"), ranks=3,
         pattern=r"lammps_dup_id\.dump:56: atom ids must be 1\.\.48, each once"),
    dict(name="lammps_short_snapshot_np3", args=packing("lammps_short_snapshot.dump"), ranks=3,
         pattern=r"lammps_short_snapshot\.dump:57: the snapshot lists 47 atoms, not 48"),
    dict(name="lammps_row_before_bad_header_np3", args=packing("lammps_row_before_bad_header.dump"), ranks=3,
         pattern=r"lammps_row_before_bad_header\.dump:12: expected a number in column 5"),
    dict(name="csv_nan_coordinate", args=packing("nan_coordinate.csv"),
         pattern=r"nan_coordinate\.csv:4: x is not a finite number \(nan\)"),
    dict(name="csv_inf_radius", args=packing("inf_radius.csv"),
         pattern=r"inf_radius\.csv:8: radius is not a finite number \(inf\)"),
    dict(name="csv_negative_radius", args=packing("negative_radius.csv"),
         pattern=r"negative_radius\.csv:5: radius -0\.5 is not positive"),
    dict(name="csv_box_below_halo", args=packing("sparse_ok.csv") + ["-tess_halo", "10"],
         pattern=r"box height 8 is below the ghost halo 10 .*too large for this box"),
    # State files (-initial_state): one line, no HDF5 error stack.
    dict(name="state_truncated", args=["{small}", "-initial_state", "{tmp}/truncated.h5"], setup=truncated_state,
         pattern=r"truncated\.h5: cannot open HDF5 file for reading \(corrupt or truncated\?\): truncated file"),
    dict(name="state_corrupt", args=["{small}", "-initial_state", "{tmp}/corrupt.h5"], setup=corrupt_state,
         pattern=r"corrupt\.h5: corrupt or unreadable HDF5 file \(H5Aexists: "),
    dict(name="state_garbage", args=["{small}", "-initial_state", "{tmp}/garbage_state.h5"],
         setup=lambda tmp: open(os.path.join(tmp, "garbage_state.h5"), "wb").write(
             b"\x89HDF\r\n\x1a\n" + bytes((37 * k + 11) % 256 for k in range(1016))),
         pattern=r"garbage_state\.h5: cannot open HDF5 file for reading \(corrupt or truncated\?\)"),
    # -packing_export: checked when the options are read, before any work.
    dict(name="export_missing_directory", args=["{small}", "-run", "dry", "-packing_export", "{tmp}/no_dir/p.csv"],
         pattern=r"no_dir/p\.csv: cannot write the packing \(option -packing_export\): directory .*no_dir does not exist"),
    dict(name="export_existing_file", args=["{small}", "-run", "dry", "-packing_export", "{tmp}/notes.txt"],
         pattern=r"notes\.txt: exists; refusing to overwrite it \(option -packing_export\)"),
    dict(name="export_is_directory", args=["{small}", "-run", "dry", "-packing_export", "{tmp}/prev"],
         pattern=r"prev: cannot write the packing \(option -packing_export\): it is a directory"),
    dict(name="export_disk_full", args=["{small}", "-run", "dry", "-packing_export", "/dev/full"], rc=1,
         allow_new=["out", "out/*", "out/*/*"], pattern=r"/dev/full: cannot write: " + SPACE),
    # A sample far beyond this machine's memory is refused at once with the estimate.
    dict(name="memory_estimate", args=["-packing_n", "100000000", "-quiet", "-output_dir", "{tmp}/out"],
         pattern=r"option -packing_n 100000000: the run needs about 1000\.\d GB .*10000 bytes per grain.* available"),
]
