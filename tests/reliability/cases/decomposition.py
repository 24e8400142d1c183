# Bad rank grids (-decomp_grid): one line naming the option, exit status 2, nothing written.
CASES = [
    dict(name="decomp_grid_two_numbers", args=["{small}", "-decomp_grid", "2,1"],
         pattern=r"-decomp_grid needs three whole numbers px,py,pz"),
    dict(name="decomp_grid_fraction", args=["{small}", "-decomp_grid", "1.5,1,1"],
         pattern=r"-decomp_grid needs three whole numbers px,py,pz"),
    dict(name="decomp_grid_partly_automatic", args=["{small}", "-decomp_grid", "0,1,1"],
         pattern=r"-decomp_grid needs three whole numbers px,py,pz, each at least 1"),
    dict(name="decomp_grid_rank_count", args=["{small}", "-decomp_grid", "2,1,1"],
         pattern=r"option -decomp_grid: 2x1x1 is 2 ranks, but the run has 1"),
    dict(name="decomp_grid_too_thin_np2", ranks=2, args=["{small}", "-decomp_grid", "1,2,1"],
         pattern=r"option -decomp_grid 1x2x1: subdomain y width [0-9.]+ plus two halos [0-9.]+ "
                 r"exceeds the box side"),
    dict(name="decomp_grid_too_many_np3", ranks=3, args=["{small}", "-tess_halo", "5"],
         pattern=r"no rank grid of 3 ranks gives subdomains at least as wide as the halo .*"
                 r"use fewer ranks \(at most 2\)"),
]
