// The scene schema (scene_keys.hpp): every key of a scene file, one line each.
// To add a key: one line in kKeys below (and the Scene member it sets); the
// parser, the defaults, /Parameters and docs/scenes.md follow from it.
#include "sphdisc/scene_keys.hpp"

#include <algorithm>
#include <sstream>
#include <type_traits>

#include "sphdisc/scene.hpp"
#include "sphdisc/units.hpp"

namespace sphdisc {
namespace {

// ---- ranges ------------------------------------------------------------------
constexpr KeyRange closed(double lo, double hi) { return {lo, hi, false, false}; }  // [lo, hi]
constexpr KeyRange above(double lo, double hi) { return {lo, hi, true, false}; }    // (lo, hi]
constexpr KeyRange open(double lo, double hi) { return {lo, hi, true, true}; }      // (lo, hi)
constexpr KeyRange any() { return {}; }

// ---- binding a key to a Scene member ----------------------------------------
template <class T>
double code_of(T v) {
  if constexpr (std::is_enum_v<T>) return static_cast<double>(static_cast<long long>(v));
  else return static_cast<double>(v);
}
template <class T>
T from_code(double v) {
  if constexpr (std::is_enum_v<T>) return static_cast<T>(static_cast<long long>(v));
  else if constexpr (std::is_same_v<T, bool>) return v != 0;
  else return static_cast<T>(v);
}

template <auto M>
void set_member(Scene& s, const SceneKey&, const KeyValue& v) {
  using T = std::remove_reference_t<decltype(s.*M)>;
  if constexpr (std::is_same_v<T, std::vector<double>>) {
    s.*M = v.numbers;
  } else if constexpr (std::is_array_v<T>) {
    for (std::size_t k = 0; k < std::extent_v<T> && k < v.numbers.size(); ++k)
      (s.*M)[k] = from_code<std::remove_extent_t<T>>(v.numbers[k]);
  } else {
    s.*M = from_code<T>(v.number);
  }
}
template <auto M>
KeyValue get_member(const Scene& s, const SceneKey&) {
  using T = std::remove_reference_t<decltype(s.*M)>;
  KeyValue v;
  if constexpr (std::is_same_v<T, const std::vector<double>>) {
    v.numbers = s.*M;
  } else if constexpr (std::is_array_v<T>) {
    for (std::size_t k = 0; k < std::extent_v<T>; ++k) v.numbers.push_back(code_of((s.*M)[k]));
  } else {
    v.number = code_of(s.*M);
  }
  return v;
}

SceneKey line(const char* sec, const char* name, KeyType type, KeyValue def, KeyRange r,
              std::vector<KeyChoice> choices, const char* unit, const char* meaning,
              void (*set)(Scene&, const SceneKey&, const KeyValue&), KeyValue (*get)(const Scene&, const SceneKey&)) {
  return SceneKey{sec, name, type, std::move(def), r, 0, std::move(choices), unit, meaning, set, get};
}

template <auto M>
SceneKey number(const char* sec, const char* name, double def, KeyRange r, const char* unit, const char* meaning) {
  return line(sec, name, KeyType::kNumber, {def, {}}, r, {}, unit, meaning, &set_member<M>, &get_member<M>);
}
template <auto M>
SceneKey integer(const char* sec, const char* name, double def, double lo, double hi, const char* meaning) {
  return line(sec, name, KeyType::kInteger, {def, {}}, closed(lo, hi), {}, "", meaning, &set_member<M>,
              &get_member<M>);
}
template <auto M>
SceneKey boolean(const char* sec, const char* name, bool def, const char* meaning) {
  return line(sec, name, KeyType::kBoolean, {def ? 1.0 : 0.0, {}}, any(), {}, "", meaning, &set_member<M>,
              &get_member<M>);
}
// choices: {"name", value} pairs, value an enum or a bool.
template <class T>
KeyChoice opt(const char* name, T value) {
  return {name, code_of(value)};
}
// The kernels' choices, from their one list of names.
std::vector<KeyChoice> kernel_choices() {
  std::vector<KeyChoice> v;
  for (const KernelNaming& k : kKernelNames) v.push_back(opt(k.name, k.kind));
  return v;
}
template <auto M>
SceneKey choice(const char* sec, const char* name, const char* def, std::vector<KeyChoice> choices,
                const char* meaning) {
  double code = 0;
  for (const auto& c : choices)
    if (std::string(c.name) == def) code = c.code;
  return line(sec, name, KeyType::kChoice, {code, {}}, any(), std::move(choices), "", meaning, &set_member<M>,
              &get_member<M>);
}
template <auto M>
SceneKey numbers(const char* sec, const char* name, std::vector<double> def, KeyRange r, std::size_t length,
                 const char* unit, const char* meaning) {
  SceneKey k = line(sec, name, KeyType::kNumbers, {0, std::move(def)}, r, {}, unit, meaning, &set_member<M>,
                    &get_member<M>);
  k.length = length;
  return k;
}
template <auto M>
SceneKey booleans3(const char* sec, const char* name, const char* meaning) {
  return line(sec, name, KeyType::kBooleans3, {0, {0, 0, 0}}, any(), {}, "", meaning, &set_member<M>,
              &get_member<M>);
}
// Another way to give a recorded key: `set` turns it into that key's member.
SceneKey alias(const char* sec, const char* name, KeyRange r, const char* unit, const char* meaning,
               void (*set)(Scene&, const SceneKey&, const KeyValue&)) {
  return line(sec, name, KeyType::kNumber, {}, r, {}, unit, meaning, set, nullptr).recorded(KeyRecord::kAlias);
}
// [initial] numbers, kept by name in Scene::setup_params (the setups read them).
SceneKey setup_param(const char* name, double def, KeyRange r, const char* meaning) {
  return line("initial", name, KeyType::kNumber, {def, {}}, r, {}, "", meaning,
              [](Scene& s, const SceneKey& k, const KeyValue& v) { s.setup_params[k.name] = v.number; },
              [](const Scene& s, const SceneKey& k) {
                const auto it = s.setup_params.find(k.name);
                return KeyValue{it != s.setup_params.end() ? it->second : k.fallback.number, {}};
              })
      .only_where([](const Scene& s) { return s.setup != InitialSetup::kNone; });
}

bool paper_layout(const Scene& s) { return s.injector_layout == InjectorLayout::kPaper; }
bool nozzle_layout(const Scene& s) { return s.injector_layout == InjectorLayout::kNozzle; }

using S = Scene;
using K = KernelKind;
using F = Frame;
using L = InjectorLayout;
using V = ViscosityLaw;
using I = InitialSetup;

// In reading and documentation order. A key whose default or use depends on
// another (default_depends, only_where) is read after every plain key.
const std::vector<SceneKey> kKeys = {
    // [binary]: M1 and M2 (or q), the separation (or the period).
    number<&S::m1_msun>("binary", "m1_msun", 1.0, above(0, 1e3), "Msun", "primary (accretor) mass M1"),
    number<&S::m2_msun>("binary", "m2_msun", 1.0, above(0, 1e3), "Msun", "secondary (donor) mass M2; or give q"),
    alias("binary", "q", above(0, 1e3), "", "mass ratio M2/M1, instead of m2_msun (not both)",
          [](Scene& s, const SceneKey&, const KeyValue& v) { s.m2_msun = s.m1_msun * v.number; }),
    number<&S::separation_cm>("binary", "separation_cm", 1e11, above(0, 1e18), "cm",
                              "separation d12; or give one of period_hours, period_days"),
    alias("binary", "period_hours", above(0, 1e6), "h", "orbital period, instead of separation_cm (Kepler's law)",
          [](Scene& s, const SceneKey&, const KeyValue& v) {
            s.separation_cm = Units::separation_from_period(s.m1_msun, s.m2_msun, 3600.0 * v.number);
          }),
    alias("binary", "period_days", above(0, 1e6), "d", "orbital period, instead of separation_cm (Kepler's law)",
          [](Scene& s, const SceneKey&, const KeyValue& v) {
            s.separation_cm = Units::separation_from_period(s.m1_msun, s.m2_msun, cgs::day * v.number);
          }),
    // [gas]
    number<&S::gamma>("gas", "gamma", 1.01, above(1, 5.0 / 3.0 + 1e-12), "", "adiabatic index (at most 5/3)"),
    number<&S::mean_molecular_weight>("gas", "mean_molecular_weight", 1.0, above(0, 100), "",
                                      "mu in T0 and in the emitters' thermal widths"),
    number<&S::initial_temperature_K>("gas", "initial_temperature_K", 1e4, above(0, 1e10), "K",
                                      "temperature of constructed initial conditions"),
    // [injection]
    boolean<&S::injection>("injection", "enabled", true, "L1 injection (needs [physics] frame = \"binary\")")
        .default_depends([](const Scene& s) { return s.frame == Frame::kBinary ? 1.0 : 0.0; },
                         "true in the binary frame"),
    number<&S::injection_velocity_kms>("injection", "velocity_kms", 130.0, above(0, 1e5), "km/s",
                                       "v_inj, radially away from L1"),
    number<&S::injection_temperature_K>("injection", "temperature_K", 1e4, above(0, 1e10), "K", "T_inj"),
    choice<&S::injector_layout>("injection", "layout", "paper", {opt("paper", L::kPaper), opt("nozzle", L::kNozzle)},
                                "where the injectors sit (docs/physics.md, Boundaries): the paper's few injectors on a cap a few h inside L1 (the stream's width and mass flux scale with h), or a nozzle of fixed size in d12 filled with injectors ~h apart (width and mass flux independent of h); the default scene uses the nozzle"),
    number<&S::injector_aperture_deg>("injection", "aperture_deg", 57.0, open(0, 180), "deg",
                                      "cone aperture, vertex at L1, axis towards the primary"),
    integer<&S::injector_count>("injection", "injectors", 7, 1, 1000,
                                "paper layout only: number of injectors (axis + rings of 6, 12, ...)")
        .only_where(paper_layout, "applies to layout = \"paper\" only (the nozzle is sized by nozzle_radius)"),
    number<&S::injector_distance_h>("injection", "distance_h", 1.0, above(0, 100), "h",
                                    "paper layout only: the injectors' distance from L1 towards the primary (the paper's scenes: 2)")
        .only_where(paper_layout, "applies to layout = \"paper\" only (the nozzle is sized by nozzle_radius)"),
    number<&S::nozzle_radius>("injection", "nozzle_radius", 0.0074635, above(0, 0.1), "d12",
                              "nozzle layout only: radius R of the nozzle across the stream. The default, sqrt(7/pi) x 0.005, is the cross-section 7 h^2 the paper's 7 injectors feed at h = 0.005. The cap lies R / sin(aperture/2) from L1 (0.0156 d12 by default), within half the way to the primary")
        .only_where(nozzle_layout, "applies to layout = \"nozzle\" only"),
    number<&S::injection_density>("injection", "density", 1.0, above(0, 1e12), "rho0",
                                  "nozzle layout only: density of the injected gas; mass flux rho pi R^2 v_inj (2-D: rho 2R v_inj), particle mass rho pi R^2 h / (number of injectors)")
        .only_where(nozzle_layout, "applies to layout = \"nozzle\" only"),
    // [sph]
    choice<&S::kernel>("sph", "kernel", kernel_name(K::kM4CubicSpline), kernel_choices(),
                       "smoothing kernel (support 2h)"),
    number<&S::h>("sph", "h", 0.005, above(0, 1), "d12",
                  "smoothing length (fixed); with adaptive h the reference length (particle mass h^d, injectors, accretion radius, bounds)"),
    number<&S::alpha>("sph", "alpha", 1.0, closed(0, 10), "", "artificial viscosity alpha (Eq. 12)"),
    number<&S::beta>("sph", "beta", 2.0, closed(0, 20), "", "artificial viscosity beta (Eq. 12)"),
    number<&S::xi>("sph", "xi", 0.01, above(0, 1), "h^2", "xi of Eq. 13"),
    integer<&S::dimensions>("sph", "dimensions", 3, 1, 3, "number of space dimensions"),
    number<&S::particle_mass>("sph", "particle_mass", 0.0, closed(0, 1e30), "rho0 d12^3",
                              "0: h^d (rho ~ rho0 in the stream), or with the nozzle the mass that gives its flux; > 0 overrides either (the nozzle's flux then scales with it)"),
    integer<&S::max_particles>("sph", "max_particles", 10000000, 1, 2000000000,
                               "a run beyond this stops (runaway injection)"),
    choice<&S::adaptive_h>("sph", "smoothing", "fixed", {opt("fixed", false), opt("adaptive", true)},
                           "the paper's fixed h, or h_i = eta (m_i/rho_i)^(1/d) with the grad-h terms (docs/physics.md)"),
    number<&S::target_neighbours>("sph", "target_neighbours", 57.9, open(1, 10000), "",
                                  "adaptive h: neighbours inside 2h at uniform density, N = V_d (2 eta)^d (eta = 1.2)")
        .default_depends([](const Scene& s) { return s.dimensions == 1 ? 4.8 : s.dimensions == 2 ? 18.1 : 57.9; },
                         "4.8, 18.1, 57.9 in 1, 2, 3 D"),
    number<&S::h_min_h>("sph", "h_min", 0.0, closed(0, 1e6), "h", "adaptive h: lower bound on h_i"),
    number<&S::h_max_h>("sph", "h_max", 8.0, open(0, 1e6), "h", "adaptive h: upper bound on h_i (above h_min)"),
    number<&S::h_tolerance>("sph", "h_tolerance", 1e-4, open(1e-12, 0.1), "",
                            "adaptive h: relative change of h that ends the Newton iteration"),
    number<&S::list_skin>("sph", "list_skin", 0.2, closed(0, 10), "h",
                          "global steps: the pair lists hold the particles within 2h + list_skin (adaptive h: within (2.2 + list_skin) h_i, h_i at the build) and are kept until some particle has moved list_skin / 2 (adaptive h: until a gather, 2.2 h_i, or a support plus twice the largest displacement outgrows it); 0: the grid scanned at every evaluation (docs/performance.md, \"Kept pair lists\")")
        .default_depends([](const Scene& s) { return s.frame == F::kNone ? 0.2 : 0.0; },
                         "0.2 without gravity (frame = \"none\"), else 0 (an orbiting disc moves the skin in a step)")
        .only_where([](const Scene& s) { return !s.block_steps; },
                    "applies to global steps (time.stepping = \"global\")"),
    // [viscosity] (physical, Eqs. 15-22)
    boolean<&S::physical_viscosity>("viscosity", "enabled", false, "physical viscosity (Eqs. 15-22)"),
    choice<&S::viscosity_law>("viscosity", "law", "shakura_sunyaev",
                              {opt("shakura_sunyaev", V::kShakuraSunyaev), opt("constant", V::kConstant)},
                              "nu = alpha_ss c_s H (needs a central mass), or a constant nu"),
    number<&S::alpha_ss>("viscosity", "alpha_ss", 0.0, closed(0, 10), "", "Shakura-Sunyaev parameter"),
    number<&S::nu>("viscosity", "nu", 0.0, closed(0, 1e6), "d12 v0", "constant kinematic viscosity"),
    number<&S::zeta_v>("viscosity", "zeta_v", 0.0, closed(0, 1e6), "code units", "bulk viscosity coefficient (Eq. 16)"),
    choice<&S::viscous_integrator>("viscosity", "integrator", "explicit",
                                   {opt("explicit", ViscousIntegrator::kExplicit), opt("rkl2", ViscousIntegrator::kRKL2)},
                                   "explicit: in every force pass, the step bounded by C_v h^2 / nu; rkl2: split off and "
                                   "super-time-stepped, no viscous step limit (docs/physics.md, docs/tradeoff.md)"),
    // [boundaries]
    number<&S::accretion_radius_h>("boundaries", "accretion_radius_h", 4.0, closed(0, 1e6), "h", "accretion radius"),
    number<&S::outer_radius>("boundaries", "outer_radius", 0.6, above(0, 1e6), "d12",
                             "ejection radius (beyond the injectors' distance from the primary)"),
    booleans3<&S::periodic>("boundaries", "periodic", "periodic directions x, y, z (frame \"none\")")
        .recorded(KeyRecord::kWhenGiven),
    numbers<&S::box_min>("boundaries", "box_min", {0, 0, 0}, any(), 3, "d12",
                         "lower corner of the periodic box and lattice (wider than 6h where periodic)")
        .recorded(KeyRecord::kWhenGiven),
    numbers<&S::box_max>("boundaries", "box_max", {1, 1, 1}, any(), 3, "d12", "upper corner of the periodic box and lattice")
        .recorded(KeyRecord::kWhenGiven),
    // [time], code units (orbital period 2 pi)
    number<&S::end_time>("time", "end", 22.0, closed(0, 1e9), "code", "end time"),
    line("time", "snapshots", KeyType::kNumbers, {}, closed(0, 1e9), {}, "code",
         "snapshot times (the end is always written)",
         [](Scene& s, const SceneKey&, const KeyValue& v) {
           s.snapshot_times = v.numbers;
           std::sort(s.snapshot_times.begin(), s.snapshot_times.end());
         },
         &get_member<&S::snapshot_times>)
        .recorded(KeyRecord::kWhenGiven),
    number<&S::snapshot_interval>("time", "snapshot_interval", 0.0, closed(0, 1e9), "code",
                                  "or a snapshot every this much (0: only at the end)"),
    choice<&S::dissipation_output>(
        "time", "dissipation_rate", "auto",
        {opt("auto", DissipationOutput::kAuto), opt("on", DissipationOutput::kOn), opt("off", DissipationOutput::kOff)},
        "per-particle dissipation rate (snapshot DissipationRate): \"auto\" computes and writes it where the "
        "scene's [observe.emission] dissipation_exponent or [fit] asks for it, \"on\" always, \"off\" never"),
    number<&S::diagnostics_interval>("time", "diagnostics_interval", 0.1, above(0, 1e9), "code",
                                     "rows of diagnostics.csv"),
    number<&S::courant>("time", "courant", 0.3, above(0, 1), "", "Courant factor of the time-step"),
    number<&S::force_factor>("time", "force_factor", 0.25, above(0, 1), "", "time-step factor on sqrt(h / |a|)"),
    number<&S::energy_factor>("time", "energy_factor", 0.3, above(0, 1), "", "time-step factor on eps / |d eps/dt|"),
    number<&S::viscous_factor>("time", "viscous_factor", 0.25, above(0, 1), "", "time-step factor on h^2 / nu (integrator rkl2: sets the RKL2 stage count instead)"),
    number<&S::max_dt>("time", "max_dt", 0.05, above(0, 1e9), "code", "largest step"),
    integer<&S::reorder_every>("time", "reorder_every", 25, 0, 1000000,
                               "steps between cell-order sorts of the arrays (0: never)"),
    choice<&S::block_steps>("time", "stepping", "global", {opt("global", false), opt("block", true)},
                            "global or individual power-of-two time-steps (docs/physics.md); the default scene uses block"),
    boolean<&S::step_limiter>("time", "limiter", true,
                              "block steps: no step above 4x a neighbour's, a particle a neighbour's signal reaches is woken, and a particle with no neighbour steps at most C h over its speed (docs/physics.md); false only to show what it prevents"),
    boolean<&S::block_domains>("time", "block_domains", false,
                               "block steps under mpirun: each process holds its own domain and imports what each substep reads (fixed h; equal to the 1-process run to round-off, not bit for bit: docs/performance.md)"),
    number<&S::min_dt>("time", "min_dt", 1e-10, closed(0, 1e9), "code", "a step below this stops the run (collapse)"),
    number<&S::checkpoint_wall_s>("time", "checkpoint_wall_s", 900.0, closed(0, 1e9), "s",
                                  "restart checkpoint every this many wall-clock seconds, 0: off (docs/robustness.md)"),
    number<&S::checkpoint_interval>("time", "checkpoint_interval", 0.0, closed(0, 1e9), "code",
                                    "and every this much simulated time, 0: off"),
    // [physics]
    choice<&S::frame>("physics", "frame", "binary",
                      {opt("binary", F::kBinary), opt("point_mass", F::kPointMass), opt("none", F::kNone)},
                      "external field: the co-rotating Roche frame, a point mass M1 = 1 at the origin, or none (docs/physics.md)"),
    boolean<&S::artificial_viscosity>("physics", "artificial_viscosity", true, "artificial viscosity, Eqs. 12-14"),
    // [initial]: constructed initial particles; the numbers apply where a setup is chosen.
    choice<&S::setup>("initial", "setup", "none",
                      {opt("none", I::kNone), opt("sod", I::kSod), opt("shear_wave", I::kShearWave),
                       opt("ring", I::kRing), opt("lattice", I::kLattice)},
                      "constructed initial particles (none: only the L1 injectors)"),
    setup_param("spacing", 0.0, closed(0, 1e6),
                "lattice spacing, 0: h / 1.2 (ring: at the peak; elsewhere sqrt(m / Sigma), equal masses)"),
    setup_param("rho_left", 1.0, above(0, 1e12), "Sod tube: density left of x = 0"),
    setup_param("p_left", 1.0, above(0, 1e12), "Sod tube: pressure left"),
    setup_param("rho_right", 0.125, above(0, 1e12), "Sod tube: density right"),
    setup_param("p_right", 0.1, above(0, 1e12), "Sod tube: pressure right"),
    setup_param("x_min", -1.0, any(), "Sod tube: left end"),
    setup_param("x_max", 1.0, any(), "Sod tube: right end"),
    setup_param("amplitude", 1e-3, closed(0, 1e3), "shear wave v_y = A sin 2 pi x / L, or random velocities"),
    setup_param("density", 1.0, above(0, 1e12), "lattice / shear wave density"),
    setup_param("pressure", 1.0, above(0, 1e12), "lattice / shear wave pressure"),
    setup_param("radius", 1.0, above(0, 1e6), "Lynden-Bell & Pringle ring: radius"),
    setup_param("tau0", 0.016, above(0, 10), "ring: initial viscous time (with the viscous drift when the viscosity is on)"),
    setup_param("ring_mass", 1e-3, above(0, 1e6), "ring: mass"),
    setup_param("particles", 20000, closed(1, 1e8), "ring: number of particles"),
    setup_param("thickness", 0.0, closed(0, 1e6), "ring: vertical extent"),
    setup_param("seed", 1, closed(0, 1e12), "random velocities: seed"),
};

// [observe]: observe/src/products.cpp; [fit]: observe/src/fit_model.cpp.
const std::vector<std::string> kForeign = {"observe", "fit"};

std::string cell(std::string s) {
  for (std::size_t at = 0; (at = s.find('|', at)) != std::string::npos; at += 2) s.replace(at, 1, "\\|");
  return s;
}

}  // namespace

std::string scene_number_text(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

std::string KeyRange::text() const {
  std::string s = lo_open ? "(" : "[";
  s += std::isinf(lo) ? "-inf" : scene_number_text(lo);
  s += ", ";
  s += std::isinf(hi) ? "inf" : scene_number_text(hi);
  s += hi_open ? ")" : "]";
  return s;
}

std::string SceneKey::format(const KeyValue& v) const {
  switch (type) {
    case KeyType::kNumber: return scene_number_text(v.number);
    case KeyType::kInteger: return std::to_string(static_cast<long long>(v.number));
    case KeyType::kBoolean: return v.number != 0 ? "true" : "false";
    case KeyType::kChoice:
      for (const auto& c : choices)
        if (c.code == v.number) return c.name;
      return "?";
    case KeyType::kNumbers:
    case KeyType::kBooleans3: {
      std::string t;
      for (double x : v.numbers) {
        if (!t.empty()) t += ',';
        t += type == KeyType::kNumbers ? scene_number_text(x) : std::string(x != 0 ? "true" : "false");
      }
      return '[' + t + ']';
    }
  }
  return "?";
}

std::string SceneKey::allowed() const {
  switch (type) {
    case KeyType::kNumber:
    case KeyType::kInteger: return range.text();
    case KeyType::kBoolean: return "true, false";
    case KeyType::kChoice: {
      std::string list;
      for (const auto& c : choices) {
        if (!list.empty()) list += ", ";
        list.append(1, '"').append(c.name).append(1, '"');
      }
      return list;
    }
    case KeyType::kNumbers:
      return (length ? std::to_string(length) + " numbers" : std::string("numbers")) +
             (std::isinf(range.lo) && std::isinf(range.hi) ? "" : " in " + range.text());
    case KeyType::kBooleans3: return "3 booleans";
  }
  return "";
}

const char* SceneKey::type_name() const {
  switch (type) {
    case KeyType::kNumber: return "number";
    case KeyType::kInteger: return "integer";
    case KeyType::kBoolean: return "boolean";
    case KeyType::kChoice: return "string";
    case KeyType::kNumbers: return "array";
    case KeyType::kBooleans3: return "array";
  }
  return "";
}

const std::vector<SceneKey>& scene_keys() { return kKeys; }
const std::vector<std::string>& foreign_scene_sections() { return kForeign; }

const SceneKey* find_scene_key(const std::string& section, const std::string& name) {
  for (const auto& k : kKeys)
    if (section == k.section && name == k.name) return &k;
  return nullptr;
}

void apply_scene_defaults(Scene& s) {
  for (const auto& k : kKeys)
    if (k.record != KeyRecord::kAlias && !k.default_from) k.set(s, k, k.fallback);
  for (const auto& k : kKeys)
    if (k.record != KeyRecord::kAlias && k.default_from) k.set(s, k, KeyValue{k.default_from(s), {}});
}

std::string scene_keys_markdown() {
  std::ostringstream o;
  std::string section;
  for (const auto& k : kKeys) {
    if (section != k.section) {
      section = k.section;
      o << (o.tellp() > 0 ? "\n" : "") << "### [" << section << "]\n\n"
        << "| key | type | default | unit | allowed | meaning |\n|---|---|---|---|---|---|\n";
    }
    const std::string def = k.record == KeyRecord::kAlias ? "-"
                            : k.default_text               ? k.default_text
                            : k.type == KeyType::kChoice   ? '"' + k.format(k.fallback) + '"'
                                                           : k.format(k.fallback);
    o << "| `" << k.name << "` | " << k.type_name() << " | " << cell(def) << " | " << cell(k.unit) << " | "
      << cell(k.allowed()) << " | " << cell(k.meaning) << " |\n";
  }
  return o.str();
}

}  // namespace sphdisc
