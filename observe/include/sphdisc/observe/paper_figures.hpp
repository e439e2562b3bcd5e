#pragma once
// Lanzafame (2003) Figs. 1-9 for its two models, side by side, drawn from the
// small files that `sphdisc structure` and `sphdisc observe` write (no
// snapshot needed), plus a figure of the measured transport (effective alpha)
// and m = 2 amplitude by radius. docs/paper.md lists the figures and the
// layout of a model's result directory:
//   DIR/structure/  sphdisc structure SNAPSHOT --out DIR/structure (with the
//                   per-particle files: particles.csv, profile.csv, fits.csv,
//                   transport.csv, summary.csv)
//   DIR/observe/    sphdisc observe SNAPSHOT --out DIR/observe (line_profiles.csv,
//                   doppler_map_fbp.fits, overlays.csv)
//   DIR/diagnostics.csv  the run's diagnostics
#include <string>
#include <vector>

namespace sphdisc::observe {

// Writes fig1_particles.png ... fig9_mach_t_shells.png and transport.png into
// out_dir (created if missing), each atomically, and returns their paths.
// A missing or malformed file throws InputError naming it (and the column).
std::vector<std::string> write_paper_figures(const std::string& out_dir, const std::string& inviscid_dir,
                                             const std::string& viscous_dir);

}  // namespace sphdisc::observe
