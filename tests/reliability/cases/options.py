# Bad options, options files and output directories: each refused before any file is created
# (the table asserts no new or changed file in the working directory), in one line, exit 2.
import os

MANIFEST = "# wetpack output manifest 1: what wetpack wrote here; -overwrite removes only these\n"


def write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)


def wetpack_dir(tmp, name="prev"):
    """A previous wetpack output directory (with its manifest) holding a user's note too."""
    d = os.path.join(tmp, name)
    write(os.path.join(d, "wetpack-manifest.txt"), MANIFEST + "snapshots/\nretention.csv\nrun.log\nsnapshots/state_0000.h5\n")
    write(os.path.join(d, "snapshots", "state_0000.h5"), "not really HDF5, but listed\n")
    write(os.path.join(d, "user_notes.txt"), "mine\n")


def opts_file(name, text):
    return lambda tmp: write(os.path.join(tmp, name), text)


CASES = [
    # wetpack's own options
    dict(name="misspelt_wetpack", args=["{small}", "-packing_porosty", "0.4"],
         pattern=r"unknown option -packing_porosty .did you mean -packing_porosity"),
    dict(name="choice", args=["{small}", "-bridge_rupture", "sometimes"], pattern=r"-bridge_rupture: unknown value"),
    dict(name="bridge_law", args=["{small}", "-bridge_law", "garbage"], pattern=r"-bridge_law: unknown value"),
    dict(name="area_neck_unused", args=["{small}", "-water_area_neck", "exact"], pattern=r"-water_area_neck"),
    dict(name="scene_unknown", args=["{small}", "-scene", "fig9"], pattern=r"-scene: unknown value 'fig9'"),
    dict(name="no_such_option", args=["{small}", "-no_such_option", "3"], pattern=r"unknown option -no_such_option"),
    dict(name="quite", args=["{small}", "-quite"], pattern=r"unknown option -quite .did you mean -quiet"),
    dict(name="seeed", args=["{small}", "-seeed", "3"], pattern=r"unknown option -seeed .did you mean -seed"),
    dict(name="value_missing_last", args=["{small}", "-packing_n"], pattern=r"option -packing_n needs a value"),
    dict(name="value_missing_before_option", args=["{small}", "-scan_cycles", "-output_plots", "0"],
         pattern=r"option -scan_cycles needs a value"),
    dict(name="text_value_missing", args=["{small}", "-initial_state"], pattern=r"option -initial_state needs a value"),
    dict(name="scene_run_negative", args=["{small}", "-scene_run", "-3"], pattern=r"-scene_run -3: must be an integer in \[-1,"),
    dict(name="packing_tile_two", args=["{small}", "-packing_tile", "1,2"],
         pattern=r"option -packing_tile needs three whole numbers nx,ny,nz"),
    dict(name="packing_tile_four", args=["{small}", "-packing_tile", "2,2,2,2"],
         pattern=r"option -packing_tile needs three whole numbers nx,ny,nz"),
    dict(name="packing_tile_fraction", args=["{small}", "-packing_tile", "1.5,1,1"],
         pattern=r"option -packing_tile needs three whole numbers nx,ny,nz"),
    dict(name="packing_tile_zero", args=["{small}", "-packing_tile", "0,1,1"],
         pattern=r"option -packing_tile 0,1,1: must be a list of values in \[1, 1000\]"),
    dict(name="packing_tile_huge", args=["{small}", "-packing_tile", "1e9,1,1"],
         pattern=r"option -packing_tile 1e9,1,1: must be a list of values in \[1, 1000\]"),
    dict(name="packing_tile_garbage", args=["{small}", "-packing_tile", "a,b,c"],
         pattern=r"option -packing_tile a,b,c: expected a comma-separated list of reals"),
    dict(name="packing_tile_nan", args=["{small}", "-packing_tile", "nan,1,1"],
         pattern=r"option -packing_tile nan,1,1: expected a comma-separated list of reals"),
    dict(name="packing_tile_shell", args=["{small}", "-packing_tile", "2,2,2;touch pwned"],
         pattern=r"option -packing_tile 2,2,2;touch pwned: expected a comma-separated list of reals"),
    dict(name="packing_tile_value_missing", args=["{small}", "-packing_tile"], pattern=r"option -packing_tile needs a value"),
    dict(name="packing_tile_relax_small", args=["{small}", "-packing_tile_relax", "0.3"],
         pattern=r"option -packing_tile_relax must be 0 \(no relaxation\) or between 0.5 and 0.99"),
    dict(name="packing_tile_relax_one", args=["{small}", "-packing_tile_relax", "1"],
         pattern=r"option -packing_tile_relax 1: must be in \[0, 0.99\]"),
    dict(name="packing_tile_speed_zero", args=["{small}", "-packing_tile_speed", "0"],
         pattern=r"option -packing_tile_speed 0: must be in"),
    dict(name="dem_stall_steps_negative", args=["{small}", "-dem_stall_steps", "-5"],
         pattern=r"option -dem_stall_steps -5: must be an integer in \[0,"),
    dict(name="dem_rolling_unknown", args=["{small}", "-dem_rolling", "sds"],
         pattern=r"option -dem_rolling: unknown value 'sds' \(choose none\|spring\)"),
    dict(name="dem_rolling_friction_negative", args=["{small}", "-dem_rolling", "spring", "-dem_rolling_friction", "-0.1"],
         pattern=r"option -dem_rolling_friction -0.1: must be in \[0, 10\]"),
    dict(name="dem_rolling_stiffness_zero", args=["{small}", "-dem_rolling_stiffness", "0"],
         pattern=r"option -dem_rolling_stiffness 0: must be in \(0, 100\]"),
    dict(name="dem_rolling_friction_without_rolling", args=["{small}", "-dem_rolling_friction", "0.2"],
         pattern=r"option -dem_rolling_friction has no effect without -dem_rolling spring"),
    dict(name="dem_twisting_unknown", args=["{small}", "-dem_twisting", "spring"],
         pattern=r"option -dem_twisting: unknown value 'spring' \(choose none\|marshall\)"),
    dict(name="packing_protocol_unknown", args=["{small}", "-packing_protocol", "fluffy"],
         pattern=r"option -packing_protocol: unknown value 'fluffy' \(choose dense\|loose\)"),
    dict(name="packing_n_wraps", args=["{small}", "-packing_n", "4294967796"], pattern=r"-packing_n 4294967796: must be an integer in \[1,"),
    dict(name="packing_n_zero", args=["{small}", "-packing_n", "0"], pattern=r"-packing_n 0"),
    dict(name="packing_n_text", args=["{small}", "-packing_n", "many"], pattern=r"-packing_n many: must be an integer"),
    dict(name="max_time_negative", args=["{small}", "-scan_max_time", "-5"], pattern=r"-scan_max_time -5: must be >= 0"),
    dict(name="dt_initial_above_max", args=["{small}", "-dt_initial", "100", "-dt_max", "1"],
         pattern=r"-dt_initial 100: must lie within \[-dt_min, -dt_max\]"),
    dict(name="dt_zero", args=["{small}", "-dt_initial", "0"], pattern=r"-dt_initial 0: must be > 0"),
    dict(name="dt_range", args=["{small}", "-dt_min", "1", "-dt_max", "0.1"], pattern=r"-dt_max"),
    dict(name="target_ds", args=["{small}", "-dt_target_dS", "1.5"], pattern=r"-dt_target_dS 1.5: must be in \(0, 1\)"),
    dict(name="pc_reuse_below_one", args=["{small}", "-transport_pc_reuse", "0.5"],
         pattern=r"option -transport_pc_reuse 0.5: must be 0 \(off\) or at least 1"),
    dict(name="pc_reuse_negative", args=["{small}", "-transport_pc_reuse", "-1"], pattern=r"-transport_pc_reuse -1: must be >= 0"),
    dict(name="pc_reuse_nan", args=["{small}", "-transport_pc_reuse", "nan"], pattern=r"-transport_pc_reuse nan: expected a real number"),
    dict(name="pc_reuse_with_lag", args=["{small}", "-transport_pc_reuse", "2", "-flow_snes_lag_preconditioner", "2"],
         pattern=r"option -flow_snes_lag_preconditioner: needs -transport_pc_reuse 0"),
    dict(name="porosity", args=["{small}", "-packing_porosity", "0.3"], pattern=r"-packing_porosity"),
    dict(name="radii", args=["{small}", "-packing_radius_min", "0.6"], pattern=r"-packing_radius_max"),
    dict(name="box_small", args=["{small}", "-packing_n", "50"], pattern=r"under 4 mean diameters"),
    dict(name="theta_order", args=["{small}", "-water_theta_min", "70", "-water_theta_max", "60"],
         pattern=r"-water_theta_min .* -water_theta_max"),
    dict(name="gamma_zero", args=["{small}", "-water_gamma", "0"], pattern=r"-water_gamma 0: must be > 0"),
    dict(name="gamma_nan", args=["{small}", "-water_gamma", "nan"], pattern=r"-water_gamma nan: expected a real number"),
    dict(name="alpha_inf", args=["{small}", "-water_alpha", "inf"], pattern=r"-water_alpha inf: expected a real number"),
    dict(name="s_rc", args=["{small}", "-water_s_rc", "1.2"], pattern=r"-water_s_rc 1.2: must be in \(0, 1\)"),
    dict(name="window_order", args=["{small}", "-scan_s_min", "0.8", "-scan_s_max", "0.2"], pattern=r"-scan_s_min"),
    dict(name="window_outside", args=["{small}", "-scan_s_max", "1.2"], pattern=r"-scan_s_max 1.2: must be in \(0, 1\)"),
    dict(name="s_initial", args=["{small}", "-scan_s_min", "0.6", "-scan_s_max", "0.9"], pattern=r"-scan_s_initial"),
    dict(name="limit_fill_order", args=["{small}", "-transport_limit_fill", "0.995,0.99"],
         pattern=r"-transport_limit_fill needs two saturations S0,S1 with 0 < S0 < S1 < 1"),
    dict(name="limit_link_negative", args=["{small}", "-transport_limit_link", "-0.05"], pattern=r"-transport_limit_link"),
    dict(name="scene_zip_counts", args=["{small}", "-scene_windows", "0.4,0.6,0.3,0.7", "-scene_angles", "5,60", "-scene_zip"],
         pattern=r"-scene_zip: -scene_windows has 2 windows but -scene_angles has 1 angle pairs"),
    dict(name="windows_list", args=["{small}", "-scene_windows", "0.2,abc"], pattern=r"-scene_windows 0.2,abc: expected a comma-separated list"),
    dict(name="material", args=["{small}", "-scene_materials", "heinse_sand"], pattern=r"unknown material.*heinse_profile"),
    dict(name="late_bool", args=["{small}", "-options_left", "maybe"], pattern=r"-options_left: expected true or false"),
    # PETSc options of the flow solver, refused before the packing is built
    dict(name="petsc_typo", args=["{small}", "-flow_snes_typo", "1"], pattern=r"unknown option -flow_snes_typo"),
    dict(name="petsc_unused", args=["{small}", "-run", "dry", "-flow_snes_bogus", "3"], pattern=r"-flow_snes_bogus"),
    dict(name="petsc_no_prefix", args=["{small}", "-snes_monitor"], pattern=r"unknown option -snes_monitor .*-flow_snes_monitor"),
    dict(name="ksp_type", args=["{small}", "-flow_ksp_type", "foo"], pattern=r"PETSc options .*KSP type foo"),
    dict(name="solver_package", args=["{small}", "-flow_pc_type", "lu", "-flow_pc_factor_mat_solver_type", "nosuch"],
         pattern=r"PETSc options .*solver type nosuch"),
    # options files, checked before PETSc reads them
    dict(name="optfile_missing", args=["-options_file", "{tmp}/no_such.opts", "{small}"],
         pattern=r"option -options_file: cannot open options file .*no_such.opts"),
    dict(name="optfile_no_name", args=["{small}", "-options_file"], pattern=r"option -options_file needs a file name"),
    dict(name="optfile_garbage", setup=opts_file("g.opts", "# fine\n-scan_cycles 1\nthis is garbage\n"),
         args=["-options_file", "{tmp}/g.opts", "{small}"], pattern=r"g.opts:3: unexpected 'this'"),
    dict(name="optfile_two_options", setup=opts_file("t.opts", "-scan_cycles -quiet\n"),
         args=["-options_file", "{tmp}/t.opts", "{small}"], pattern=r"t.opts:1: two options on one line"),
    dict(name="optfile_extra_value", setup=opts_file("e.opts", "\n-scan_s_min 0.2 0.3\n"),
         args=["-options_file", "{tmp}/e.opts", "{small}"], pattern=r"e.opts:2: option -scan_s_min has more than one value"),
    dict(name="optfile_self", setup=opts_file("s.opts", "-scan_cycles 1\n-options_file s.opts\n"),
         args=["-options_file", "s.opts", "{small}"], pattern=r"s.opts:2: options file s.opts includes itself"),
    dict(name="optfile_cycle", setup=lambda tmp: (write(os.path.join(tmp, "a.opts"), "-options_file b.opts\n"),
                                                  write(os.path.join(tmp, "b.opts"), "-quiet\n-options_file a.opts\n")),
         args=["-options_file", "a.opts", "{small}"], pattern=r"b.opts:2: options file a.opts includes itself"),
    dict(name="optfile_nested_missing", setup=opts_file("n.opts", "-options_file inputs/none.opts\n"),
         args=["-options_file", "n.opts", "{small}"], pattern=r"n.opts:1: cannot open options file inputs/none.opts"),
    dict(name="optfile_bad_name", setup=opts_file("k.opts", "-5x 3\n"),
         args=["-options_file", "k.opts", "{small}"], pattern=r"k.opts:1: '-5x' is not an option name"),
    dict(name="optfile_value_missing", setup=opts_file("v.opts", "-scan_cycles\n"),
         args=["{small}", "-options_file", "v.opts"], pattern=r"option -scan_cycles needs a value"),
    # output directories: never lose a user's file
    dict(name="outdir_not_ours", args=["{small}", "-output_dir", "{tmp}/prev", "-overwrite"],
         pattern=r"output directory .*prev exists and was not written by this wetpack"),
    dict(name="outdir_exists", setup=wetpack_dir, args=["{small}", "-output_dir", "{tmp}/prev"],
         pattern=r"output directory .*prev exists; pass -overwrite"),
    dict(name="outdir_overwrite_then_bad_option", setup=wetpack_dir,
         args=["{small}", "-output_dir", "{tmp}/prev", "-overwrite", "-flow_ksp_type", "foo"], pattern=r"KSP type foo"),
    dict(name="outdir_overwrite_initial_state", setup=wetpack_dir,
         args=["{small}", "-output_dir", "{tmp}/prev", "-overwrite", "-initial_state", "{tmp}/prev/snapshots/state_0000.h5"],
         pattern=r"-overwrite would delete .*state_0000.h5, which this run reads"),
    dict(name="outdir_symlink", setup=lambda tmp: (wetpack_dir(tmp), os.symlink("prev", os.path.join(tmp, "link"))),
         args=["{small}", "-output_dir", "{tmp}/link", "-overwrite"], pattern=r"output directory .*link is a symbolic link"),
    dict(name="outdir_is_file", args=["{small}", "-output_dir", "{tmp}/notes.txt"],
         pattern=r"output directory .*notes.txt exists and is not a directory"),
    dict(name="outdir_empty", args=["{small}", "-output_dir", ""], pattern=r"-output_dir needs a value"),
    # no stub output directory after a late input error
    dict(name="stub_packing_file", args=["{small}", "-packing_file", "{tmp}/no_such.csv"], pattern=r"no_such.csv"),
    dict(name="stub_packing_n", args=["{small}", "-packing_n", "3"], pattern=r"-packing_n|under 4 mean diameters"),
    # input files named by options (the packing CSV checks have their own table, files.py)
    dict(name="csv_malformed", args=["{small}", "-packing_file", "{src}/tests/regression/data/bad_packing.csv"],
         pattern=r"bad_packing.csv:4:"),
    dict(name="csv_outside", args=["{small}", "-packing_file", "{src}/tests/regression/data/outside_packing.csv"],
         pattern=r"outside_packing.csv:3: grain outside the box"),
    dict(name="state_missing", args=["{small}", "-initial_state", "{tmp}/no_such_state.h5"], pattern=r"no_such_state.h5"),
    dict(name="measured_malformed", args=["{small}", "-scene_materials", "dury_water", "-scene_measured",
                                          "{src}/tests/regression/data/measured_bad.csv", "-scan_s_min", "0.45",
                                          "-scan_s_max", "0.55", "-scan_cycles", "1"], pattern=r"measured_bad.csv:3:"),
    # under MPI: agreed on every rank, printed once
    dict(name="mpi_ksp_type", ranks=2, args=["{small}", "-flow_ksp_type", "foo"], pattern=r"KSP type foo"),
    dict(name="mpi_optfile_missing", ranks=2, args=["-options_file", "{tmp}/none.opts", "{small}"],
         pattern=r"cannot open options file"),
    dict(name="mpi_unknown", ranks=2, args=["{small}", "-seeed", "3"], pattern=r"did you mean -seed"),
]
