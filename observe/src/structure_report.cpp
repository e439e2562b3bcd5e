// CSV files and text summary of the disc-structure measurements.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <string>
#include <tuple>

#include "sphdisc/error.hpp"
#include "sphdisc/files.hpp"
#include "sphdisc/observe/structure.hpp"
#include "sphdisc/output_claim.hpp"
#include "sphdisc/units.hpp"

namespace sphdisc::observe {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

void append(std::string& s, const char* fmt, auto... args) {
  char b[512];
  const int n = std::snprintf(b, sizeof b, fmt, args...);
  s.append(b, static_cast<std::size_t>(std::max(0, std::min(n, static_cast<int>(sizeof b) - 1))));
}

std::string pct(double f) {
  char b[16];
  std::snprintf(b, sizeof b, "%g%%", 100 * f);
  return b;
}

}  // namespace

std::vector<SummaryRow> summary_rows(const StructureResult& r, const AccretionSummary& a) {
  std::vector<SummaryRow> v;
  auto add = [&](const std::string& k, const std::string& l, double x) { v.push_back({k, l, x}); };
  add("time", "time (code units; orbital period 2 pi)", r.time);
  add("q", "mass ratio q = M2/M1", r.q);
  add("gamma", "adiabatic index gamma", r.gamma);
  add("alpha_ss", "alpha_ss used in Eq. 23", r.alpha_ss);
  add("n_total", "particles, all", static_cast<double>(r.n_total));
  add("n_disc", "particles, disc", static_cast<double>(r.n_disc));
  add("n_stream", "particles, stream", static_cast<double>(r.n_stream));
  add("n_halo", "particles, halo", static_cast<double>(r.n_halo));
  add("disc_mass", "disc mass (code units, rho0 d12^3)", r.mass_disc);
  add("disc_mass_g", "disc mass (g)", r.disc_mass_g());
  add("disc_mass_fraction", "disc mass / all gas mass", r.mass_total > 0 ? r.mass_disc / r.mass_total : NAN);
  add("r_mean", "mean disc radius: mass-weighted mean r_xy (d12)", r.r_mean);
  add("r_median", "disc radius enclosing 50% of disc mass (d12)", r.r_median);
  add("r_enclosing", "disc radius enclosing " + pct(r.enclosed_fraction) + " of disc mass (d12)",
      r.r_enclosing);
  add("r_eq23_printed", "Eq. 23 as printed, 0.1 alpha_ss + 0.0062 q^3 - 0.0227 q^2 - 0.0769 q + 0.2933",
      r.r_eq23_printed);
  add("r_eq23_cubic", "cubic through the paper's 4 points (inviscid, no alpha term)",
      r.r_eq23_cubic);
  add("r_eq23_cubic_alpha", "cubic through the paper's 4 points + 0.1 alpha_ss (Eq. 23's alpha term)", r.r_eq23_cubic_alpha);
  add("r_mean_over_eq23_printed", "mean disc radius / Eq. 23 as printed", r.r_mean / r.r_eq23_printed);
  add("r_mean_over_cubic_alpha", "mean disc radius / (cubic through the paper's 4 points + 0.1 alpha_ss)",
      r.r_mean / r.r_eq23_cubic_alpha);
  add("opening_angle_deg",
      "latitudinal spread, full opening 2 theta_" + pct(r.spread_fraction) + " (deg; paper ~25 inviscid, ~15 viscous)",
      r.opening_angle_deg);
  add("latitude_quantile_deg", "latitude |atan(z/r_xy)| containing " + pct(r.spread_fraction) + " of disc mass (deg)",
      r.latitude_quantile_deg);
  add("latitude_rms_deg", "rms latitude (deg)", r.latitude_rms_deg);
  add("scale_height_ratio", "rms z / r_xy (H/r)", r.scale_height_ratio);
  add("mach_t_mean", "mean tangential Mach number M_t of the disc", r.mach_t_mean);
  add("mach_r_rms", "rms radial Mach number M_r of the disc", r.mach_r_rms);
  for (const auto& s : r.selections) {
    add("n_mach_r_" + s.name, "particles with |M_r| " + (s.name == "supersonic" ? std::string("> 1") : "in " + s.name) + ", all",
        static_cast<double>(s.count_all));
    add("n_disc_mach_r_" + s.name, "particles with |M_r| " + (s.name == "supersonic" ? std::string("> 1") : "in " + s.name) + ", disc",
        static_cast<double>(s.count_disc));
  }
  add("j_slope", "slope of log J vs log r_xy (paper: close to 1/2)", r.j_fit.slope);
  add("j_slope_stderr", "standard error of that slope", r.j_fit.slope_stderr);
  add("temperature_slope", "slope of log T vs log r_xy", r.temperature_fit.slope);
  add("temperature_mean_K", "mass-weighted mean disc temperature (K)", r.temperature_mean_K);
  for (std::size_t k = 0; k < r.shells.size(); ++k) {
    char key[48], lab[96];
    std::snprintf(key, sizeof key, "mach_t_shell_%zu", k);
    std::snprintf(lab, sizeof lab, "mean M_t, shell %.2f-%.2f (Fig. 9)", r.shells[k].r_lo, r.shells[k].r_hi);
    add(key, lab, r.shells[k].mach_t_mean);
  }
  {
    const auto& t = r.transport_summary;
    add("bulk_r_lo", "bulk: inner edge of the bins between the radii enclosing 10% and 90% of disc mass (d12)",
        t.bulk_r_lo);
    add("bulk_r_hi", "bulk: outer edge of those bins (d12)", t.bulk_r_hi);
    add("alpha_eff", "effective alpha_ss from the torque balance of the measured flows, bulk mean", t.alpha_eff);
    add("alpha_steady", "effective alpha_ss of a steady disc fed at the mean accretion rate, bulk mean",
        t.alpha_steady);
    add("alpha_reynolds", "Reynolds-stress alpha <dv_r dv_phi> / <c_s^2>, bulk mean", t.alpha_reynolds);
    add("alpha_av_estimate",
        "artificial viscosity's alpha_ss, continuum estimate for approaching pairs: the next two, bulk mean",
        t.alpha_av_estimate);
    add("alpha_av_linear", "its linear term (1/20)(2 alpha/gamma) h / H, bulk mean", t.alpha_av_linear);
    add("alpha_av_beta", "its beta term (3/(35 pi))(2 beta/gamma)(h / H)^2, bulk mean", t.alpha_av_beta);
    add("av_alpha", "alpha of Eq. 12 used for that estimate (0: artificial viscosity off)", r.av_alpha);
    add("av_beta", "beta of Eq. 12 used for that estimate (0: artificial viscosity off)", r.av_beta);
    add("smoothing_h", "the scene's smoothing length h (d12; the estimate takes the particles' own where the snapshot has them)", r.smoothing_h);
    add("aspect_ratio", "H / r = c_s / v_K, bulk mean", t.aspect_ratio);
    add("fourier_a2", "m = 2 Fourier amplitude of the surface density, bulk mean", t.fourier_a2);
    add("fourier_a2_supersonic", "m = 2 Fourier amplitude of the supersonic radial flux (|M_r| > 1), bulk mean",
        t.fourier_a2_supersonic);
    for (const auto& [suffix, what, f] : {std::tuple{"", "surface density", &t.pitch},
                                          std::tuple{"_supersonic", "supersonic radial flux", &t.pitch_supersonic}}) {
      const std::string sfx = suffix, of = std::string(" of the ") + what + "'s m = 2 pattern";
      add("pitch_bins" + sfx, "bulk bins with a significant m = 2 amplitude used for the pitch angle" + of,
          static_cast<double>(f->bins));
      add("phase2_slope" + sfx + "_deg", "d (m = 2 phase) / d ln r (deg; < 0 trailing)" + of, f->phase2_slope_deg);
      add("pitch_angle" + sfx + "_deg", "pitch angle (deg)" + of, f->pitch_angle_deg);
      add("pitch_angle" + sfx + "_err_deg", "its standard error from the phases' noise (deg)", f->pitch_angle_err_deg);
    }
  }
  if (a.present) {
    add("accretion_time", "diagnostics row used: time", a.time);
    add("accreted", "particles accreted by then", a.accreted);
    add("accretion_rate", "accretion rate at that time (particles per unit time)", a.rate);
    add("accretion_rate_g_s", "accretion rate at that time (g/s)", a.rate_g_s);
    add("accretion_rate_mean", "mean accretion rate over the last orbital period (particles per unit time)",
        a.mean_rate);
    add("accretion_rate_mean_g_s", "mean accretion rate over the last orbital period (g/s)", a.mean_rate_g_s);
  }
  return v;
}

void write_structure_csvs(const std::string& dir, const Snapshot& s, const ParticleMeasures& pm,
                          const StructureResult& r, const AccretionHistory* history,
                          const AccretionSummary& a, bool per_particle_files) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) throw IoError(dir + ": output directory cannot be created");
  auto path = [&](const char* name) { return (fs::path(dir) / name).string(); };
  // Each table names the run that wrote it in a leading "# " line (output_claim.hpp).
  auto write_csv = [&](const char* name, const std::string& text) {
    write_file_atomically(path(name), csv_run_comment() + text);
  };

  if (per_particle_files) {  // Every particle, every quantity (Figs. 1, 4, 5, 9 are scatter plots).
    std::string t = "index,id,class,inside_lobe,x,y,z,r_xy,phi_deg,latitude_deg,v_r,v_phi,c_s,M_r,M_t,J,"
                    "energy,eccentricity,temperature_K,mass\n";
    t.reserve(t.size() + s.size() * 200);
    for (std::size_t i = 0; i < s.size(); ++i)
      append(t, "%zu,%llu,%s,%d,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g,%.9g,%.9g,%.9g,%.6g,%.6g,%.9g,%.9g,%.6g,%.6g,%.9g\n",
             i, static_cast<unsigned long long>(s.id.empty() ? i : s.id[i]), to_string(pm.cls[i]),
             pm.inside_lobe[i], s.x[i], s.y[i], s.z[i], pm.r_xy[i], pm.phi[i] * kDeg,
             pm.latitude[i] * kDeg, pm.v_r[i], pm.v_phi[i], pm.sound_speed[i], pm.mach_r[i],
             pm.mach_t[i], pm.j[i], pm.energy[i], pm.eccentricity[i], pm.temperature_K[i], s.mass[i]);
    write_csv("particles.csv", t);
  }
  {
    std::string t = "class,count,mass,mass_g\n";
    append(t, "disc,%zu,%.10g,%.10g\n", r.n_disc, r.mass_disc, r.mass_disc * r.unit_mass_g);
    append(t, "stream,%zu,%.10g,%.10g\n", r.n_stream, r.mass_stream, r.mass_stream * r.unit_mass_g);
    append(t, "halo,%zu,%.10g,%.10g\n", r.n_halo, r.mass_halo, r.mass_halo * r.unit_mass_g);
    append(t, "all,%zu,%.10g,%.10g\n", r.n_total, r.mass_total, r.mass_total * r.unit_mass_g);
    write_csv("classes.csv", t);
  }
  {
    std::string t = "selection,abs_mach_r_lo,abs_mach_r_hi,count_all,count_disc\n";
    for (const auto& sel : r.selections)
      append(t, "%s,%g,%g,%zu,%zu\n", sel.name.c_str(), sel.lo, sel.hi, sel.count_all, sel.count_disc);
    write_csv("radial_mach_counts.csv", t);
  }
  if (per_particle_files) {
    const auto sels = radial_mach_selections();
    std::string p = "selection,class,x,y,z,M_r\n";
    p.reserve(p.size() + s.size() * 80);
    for (std::size_t i = 0; i < s.size(); ++i)
      append(p, "%s,%s,%.9g,%.9g,%.9g,%.6g\n",
             sels[radial_mach_selection_index(std::abs(pm.mach_r[i]))].name.c_str(),
             to_string(pm.cls[i]), s.x[i], s.y[i], s.z[i], pm.mach_r[i]);
    write_csv("radial_mach_selections.csv", p);
  }
  {
    std::string t = "r_lo,r_hi,count,mass,surface_density,r_mean,J_mean,J_std,temperature_mean_K,"
                    "temperature_std_K,temperature_min_K,temperature_max_K,M_t_mean\n";
    for (const auto& b : r.profile)
      t += num(b.r_lo) + "," + num(b.r_hi) + "," + std::to_string(b.count) + "," + num(b.mass) + "," +
           num(b.surface_density) + "," + num(b.r_mean) + "," + num(b.j_mean) + "," + num(b.j_std) + "," +
           num(b.temperature_mean) + "," + num(b.temperature_std) + "," + num(b.temperature_min) + "," +
           num(b.temperature_max) + "," + num(b.mach_t_mean) + "\n";
    write_csv("profile.csv", t);
  }
  {
    std::string t = "quantity,n,slope,slope_stderr,intercept\n";
    t += "log10_J_vs_log10_r_xy," + std::to_string(r.j_fit.n) + "," + num(r.j_fit.slope) + "," +
         num(r.j_fit.slope_stderr) + "," + num(r.j_fit.intercept) + "\n";
    t += "log10_T_vs_log10_r_xy," + std::to_string(r.temperature_fit.n) + "," + num(r.temperature_fit.slope) +
         "," + num(r.temperature_fit.slope_stderr) + "," + num(r.temperature_fit.intercept) + "\n";
    write_csv("fits.csv", t);
  }
  {
    std::string t = "shell,r_lo,r_hi,phi_lo_deg,phi_hi_deg,count,M_t_mean,M_t_std,M_t_min,M_t_max\n";
    for (const auto& b : r.azimuth)
      t += std::to_string(b.shell) + "," + num(b.r_lo) + "," + num(b.r_hi) + "," + num(b.phi_lo_deg) + "," +
           num(b.phi_hi_deg) + "," + std::to_string(b.count) + "," + num(b.mach_t_mean) + "," +
           num(b.mach_t_std) + "," + num(b.mach_t_min) + "," + num(b.mach_t_max) + "\n";
    write_csv("azimuthal_mach_t.csv", t);
    std::string u = "shell,r_lo,r_hi,count,M_t_mean,M_t_min,M_t_max\n";
    for (std::size_t k = 0; k < r.shells.size(); ++k) {
      const auto& sh = r.shells[k];
      u += std::to_string(k) + "," + num(sh.r_lo) + "," + num(sh.r_hi) + "," + std::to_string(sh.count) + "," +
           num(sh.mach_t_mean) + "," + num(sh.mach_t_min) + "," + num(sh.mach_t_max) + "\n";
    }
    write_csv("shells.csv", u);
  }
  {
    std::string t = "r_lo,r_hi,r_c,count,surface_density,mass_flux,nu_sigma,nu_eff,sound_speed2,aspect_ratio,"
                    "alpha_eff,alpha_steady,alpha_reynolds,alpha_av_estimate,alpha_av_linear,alpha_av_beta,"
                    "fourier_a1,fourier_a2,fourier_phase2_deg,count_supersonic,fourier_a2_supersonic,"
                    "fourier_phase2_supersonic_deg\n";
    for (const auto& b : r.transport)
      t += num(b.r_lo) + "," + num(b.r_hi) + "," + num(b.r_c) + "," + std::to_string(b.count) + "," +
           num(b.surface_density) + "," + num(b.mass_flux) + "," + num(b.nu_sigma) + "," + num(b.nu_eff) + "," +
           num(b.sound_speed2) + "," + num(b.aspect_ratio) + "," + num(b.alpha_eff) + "," +
           num(b.alpha_steady) + "," + num(b.alpha_reynolds) + "," + num(b.alpha_av_estimate) + "," +
           num(b.alpha_av_linear) + "," + num(b.alpha_av_beta) + "," + num(b.fourier_a1) + "," +
           num(b.fourier_a2) + "," + num(b.fourier_phase2_deg) + "," + std::to_string(b.count_supersonic) + "," +
           num(b.fourier_a2_supersonic) + "," + num(b.fourier_phase2_supersonic_deg) + "\n";
    write_csv("transport.csv", t);
  }
  if (history) {
    std::string t = "time,accreted,accretion_rate,accretion_rate_g_s\n";
    for (std::size_t i = 0; i < history->time.size(); ++i)
      t += num(history->time[i]) + "," + num(history->accreted[i]) + "," + num(history->accretion_rate[i]) +
           "," + num(history->accretion_rate_g_s[i]) + "\n";
    write_csv("accretion.csv", t);
  }
  {
    std::string t = "key,value,label\n";
    for (const auto& row : summary_rows(r, a)) t += row.key + "," + num(row.value) + ",\"" + row.label + "\"\n";
    write_csv("summary.csv", t);
  }
}

std::string summary_text(const StructureResult& r, const AccretionSummary& a) {
  std::string t = "sphdisc structure: " + r.source + "\n";
  t += "Definitions: docs/structure.md. Disc = bound to the primary, inside its Roche lobe,\n"
       "near-circular orbit; velocities about the primary in a non-rotating frame; r_xy cylindrical.\n";
  if (a.present)
    t += "Accretion from " + a.source + "\n";
  else
    t += "Accretion: no diagnostics CSV (give --diagnostics, or put diagnostics.csv beside the snapshot)\n";
  t += "\n";
  for (const auto& row : summary_rows(r, a)) append(t, "%-92s %.6g\n", row.label.c_str(), row.value);
  return t;
}

namespace {
// B/A where it means something: NaN when A is 0 or either is not finite.
double ratio(double a, double b) { return (a != 0 && std::isfinite(a) && std::isfinite(b)) ? b / a : NAN; }

std::vector<std::tuple<std::string, std::string, double, double>> paired(const StructureResult& a,
                                                                         const AccretionSummary& aa,
                                                                         const StructureResult& b,
                                                                         const AccretionSummary& ab) {
  const auto ra = summary_rows(a, aa), rb = summary_rows(b, ab);
  std::map<std::string, double> vb;
  for (const auto& row : rb) vb[row.key] = row.value;
  std::vector<std::tuple<std::string, std::string, double, double>> out;
  std::map<std::string, bool> seen;
  for (const auto& row : ra) {
    seen[row.key] = true;
    out.emplace_back(row.key, row.label, row.value, vb.count(row.key) ? vb[row.key] : NAN);
  }
  for (const auto& row : rb)
    if (!seen.count(row.key)) out.emplace_back(row.key, row.label, NAN, row.value);
  return out;
}
}  // namespace

std::string comparison_text(const StructureResult& a, const AccretionSummary& aa, const StructureResult& b,
                            const AccretionSummary& ab) {
  std::string t = "Comparison (the paper's inviscid / viscous table)\n";
  t += "  A: " + a.source + "\n  B: " + b.source + "\n\n";
  append(t, "%-92s %12s %12s %10s\n", "quantity", "A", "B", "B/A");
  for (const auto& [key, label, va, vb] : paired(a, aa, b, ab))
    if (std::isnan(ratio(va, vb)))
      append(t, "%-92s %12.6g %12.6g %10s\n", label.c_str(), va, vb, "-");
    else
      append(t, "%-92s %12.6g %12.6g %10.4g\n", label.c_str(), va, vb, ratio(va, vb));
  return t;
}

std::string comparison_csv(const StructureResult& a, const AccretionSummary& aa, const StructureResult& b,
                           const AccretionSummary& ab) {
  std::string t = "key,A,B,B_over_A,label\n";
  for (const auto& [key, label, va, vb] : paired(a, aa, b, ab))
    t += key + "," + num(va) + "," + num(vb) + "," + num(ratio(va, vb)) + ",\"" + label + "\"\n";
  return t;
}

}  // namespace sphdisc::observe
