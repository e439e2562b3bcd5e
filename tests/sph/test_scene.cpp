// Scene files: the shipped scenes parse; unknown keys and out-of-range values
// are refused with one line naming the file, the key and what is allowed;
// --set overrides are validated like the file; the one key table drives the
// defaults, the /Parameters record and docs/scenes.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "sphdisc/error.hpp"
#include "sphdisc/scene.hpp"
#include "sphdisc/scene_keys.hpp"
#include "sphdisc/snapshot_layout.hpp"

using namespace sphdisc;

namespace {
std::string error_of(const std::string& text, const std::vector<std::string>& ov = {}) {
  try {
    parse_scene(text, "bad.toml", ov);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Scene, ShippedScenesParse) {
  const std::string dir = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes";
  int n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.path().extension() != ".toml") continue;
    EXPECT_NO_THROW(load_scene(e.path().string())) << e.path();
    ++n;
  }
  EXPECT_GE(n, 4);
}

TEST(Scene, PaperValues) {
  const Scene s = load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/lanzafame2003-inviscid.toml");
  EXPECT_DOUBLE_EQ(s.m1_msun, 1.0);
  EXPECT_DOUBLE_EQ(s.q(), 1.0);
  EXPECT_DOUBLE_EQ(s.separation_cm, 1e11);
  EXPECT_DOUBLE_EQ(s.injection_velocity_kms, 130.0);
  EXPECT_DOUBLE_EQ(s.injection_temperature_K, 1e4);
  EXPECT_DOUBLE_EQ(s.gamma, 1.01);
  EXPECT_DOUBLE_EQ(s.h, 0.005);
  EXPECT_DOUBLE_EQ(s.alpha, 1.0);
  EXPECT_DOUBLE_EQ(s.beta, 2.0);
  EXPECT_DOUBLE_EQ(s.accretion_radius(), 0.02);
  EXPECT_DOUBLE_EQ(s.outer_radius, 0.6);
  EXPECT_DOUBLE_EQ(s.end_time, 22.0);
  EXPECT_FALSE(s.physical_viscosity);
  const Scene v = load_scene(std::string(SPHDISC_SOURCE_DIR) + "/data/scenes/lanzafame2003-viscous.toml");
  EXPECT_TRUE(v.physical_viscosity);
  EXPECT_DOUBLE_EQ(v.alpha_ss, 1.0);
}

TEST(Scene, PeriodGivesSeparation) {
  // Kepler: P = 3.387 h for 2 Msun at 1e11 cm (docs/conventions.md).
  const Scene s = parse_scene("[binary]\nm1_msun = 1\nq = 1\nperiod_hours = 3.38726\n", "p.toml");
  EXPECT_NEAR(s.separation_cm / 1e11, 1.0, 1e-4);
}

TEST(Scene, BadValuesAreRefusedNamingFileAndKey) {
  struct Case { std::string text, expect; };
  const std::vector<Case> cases = {
      {"[gas]\ngamma = 1.0\n", "bad.toml: [gas] gamma: expected a number in (1, "},
      {"[gas]\ngamma = 0.5\n", "[gas] gamma"},
      {"[sph]\nh = 0\n", "[sph] h: expected a number in (0, 1]"},
      {"[sph]\nh = -0.1\n", "[sph] h"},
      {"[binary]\nq = 0\n", "[binary] q: expected a number in (0, "},
      {"[binary]\nq = -1\n", "[binary] q"},
      {"[injection]\naperture_deg = 180\n", "[injection] aperture_deg: expected a number in (0, 180)"},
      {"[injection]\naperture_deg = 0\n", "[injection] aperture_deg"},
      {"[time]\nend = -1\n", "[time] end: expected a number in [0, "},
      {"[sph]\nh = \"big\"\n", "[sph] h: expected a number"},
      {"[sph]\nkernel = \"gauss\"\n", "[sph] kernel: expected one of \"m4\", \"wendland_c2\""},
      {"[sph]\nsmoothness = 1\n", "bad.toml: [sph] smoothness: unknown key"},
      {"[sph]\nsmoothing = \"variable\"\n", "[sph] smoothing: expected one of \"fixed\", \"adaptive\""},
      {"[sph]\ntarget_neighbours = 0.5\n", "[sph] target_neighbours: expected a number in (1, "},
      {"[sph]\nh_min = 2\nh_max = 1\n", "[sph] h_max: must exceed [sph] h_min"},
      {"[foo]\nx = 1\n", "bad.toml: [foo]: unknown section"},
      {"[binary]\nq = 1\nm2_msun = 1\n", "give either q or m2_msun"},
      {"[sph]\nh = 0.1\nh = 0.2\n", "bad.toml:"},  // TOML syntax error (duplicate key)
      {"[injection]\ninjectors = 1.5\n", "[injection] injectors: expected an integer"},
      {"[binary]\nq = 0.05\n", "[boundaries] outer_radius: must exceed the injectors' distance"},
      {"[injection]\nlayout = \"jet\"\n", "[injection] layout: expected one of \"paper\", \"nozzle\""},
      {"[injection]\nlayout = \"nozzle\"\ninjectors = 7\n", "[injection] injectors: applies to layout = \"paper\" only"},
      {"[injection]\nlayout = \"nozzle\"\ndistance_h = 2\n", "[injection] distance_h: applies to layout = \"paper\""},
      {"[injection]\nnozzle_radius = 0.01\n", "[injection] nozzle_radius: applies to layout = \"nozzle\" only"},
      {"[injection]\ndensity = 2\n", "[injection] density: applies to layout = \"nozzle\" only"},
      {"[injection]\nlayout = \"nozzle\"\nnozzle_radius = 0\n", "[injection] nozzle_radius: expected a number in (0, 0.1]"},
      {"[injection]\nlayout = \"nozzle\"\ndensity = -1\n", "[injection] density: expected a number in (0, "},
      {"[injection]\nlayout = \"nozzle\"\naperture_deg = 1\n", "[injection] nozzle_radius: the nozzle's cap"},
      {"[injection]\nlayout = \"nozzle\"\nnozzle_radius = 0.1\n[sph]\nh = 1e-5\n", "injectors at [sph] h = 1e-05 (at most 1e6)"},
      {"[boundaries]\nbox_min = [0, 0]\n", "[boundaries] box_min: expected 3 numbers"},
      {"[boundaries]\nbox_max = [1, 1, 1, 1]\n", "[boundaries] box_max: expected 3 numbers"},
      {"[boundaries]\nperiodic = [true]\n", "[boundaries] periodic: expected an array of 3 booleans"},
  };
  for (const auto& c : cases) {
    const std::string msg = error_of(c.text);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "input:\n" << c.text << "message: " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
  }
}

TEST(Scene, OverridesAreValidatedLikeTheFile) {
  EXPECT_DOUBLE_EQ(parse_scene("", "x.toml", {"sph.h=0.02"}).h, 0.02);
  EXPECT_EQ(parse_scene("", "x.toml", {"sph.kernel=wendland_c2"}).kernel, KernelKind::kWendlandC2);
  EXPECT_NE(error_of("", {"sph.h=-1"}).find("[sph] h"), std::string::npos);
  EXPECT_NE(error_of("", {"sph.nonsense=1"}).find("[sph] nonsense: unknown key"), std::string::npos);
  EXPECT_NE(error_of("", {"justtext"}).find("expected section.key=value"), std::string::npos);
}

// ---- the key table (scene_keys.hpp) -------------------------------------------

namespace {
std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

// docs/scenes.md holds, between its markers, exactly what the table prints.
TEST(Scene, DocsMatchTheKeyTable) {
  const std::string doc = read_text(std::string(SPHDISC_SOURCE_DIR) + "/docs/scenes.md");
  const std::string begin = "<!-- scene keys: begin (generated by `sphdisc scene --keys --markdown`) -->\n";
  const std::string end = "<!-- scene keys: end -->";
  const auto b = doc.find(begin), e = doc.find(end);
  ASSERT_NE(b, std::string::npos) << "docs/scenes.md: no begin marker";
  ASSERT_NE(e, std::string::npos) << "docs/scenes.md: no end marker";
  const std::string in_doc = doc.substr(b + begin.size(), e - b - begin.size());
  const std::string table = scene_keys_markdown();
  if (in_doc == table) return;
  std::istringstream a(in_doc), t(table);
  std::string la, lt;
  for (int line = 1;; ++line) {
    const bool ga = static_cast<bool>(std::getline(a, la)), gt = static_cast<bool>(std::getline(t, lt));
    if (!ga && !gt) break;
    if (la != lt || ga != gt) {
      ADD_FAILURE() << "docs/scenes.md differs from the key table at line " << line << " of the generated part:\n"
                    << "  doc:   " << (ga ? la : "(end)") << "\n  table: " << (gt ? lt : "(end)")
                    << "\nregenerate it with build/apps/sphdisc scene --keys --markdown";
      return;
    }
  }
}

// The table's defaults are the paper's inviscid model where the paper gives
// them (Lanzafame 2003, Sects. 2-3), and a scene that gives nothing gets
// exactly the defaults a Scene is constructed with.
TEST(Scene, DefaultsAreThePapersAndTheConstructorsAlike) {
  const Scene d;
  EXPECT_DOUBLE_EQ(d.m1_msun, 1.0);
  EXPECT_DOUBLE_EQ(d.q(), 1.0);
  EXPECT_DOUBLE_EQ(d.separation_cm, 1e11);
  EXPECT_DOUBLE_EQ(d.gamma, 1.01);
  EXPECT_DOUBLE_EQ(d.injection_velocity_kms, 130.0);
  EXPECT_DOUBLE_EQ(d.injection_temperature_K, 1e4);
  EXPECT_DOUBLE_EQ(d.h, 0.005);
  EXPECT_DOUBLE_EQ(d.alpha, 1.0);
  EXPECT_DOUBLE_EQ(d.beta, 2.0);
  EXPECT_DOUBLE_EQ(d.accretion_radius(), 0.02);  // 4h
  EXPECT_DOUBLE_EQ(d.outer_radius, 0.6);
  EXPECT_DOUBLE_EQ(d.end_time, 22.0);
  EXPECT_EQ(d.frame, Frame::kBinary);
  EXPECT_TRUE(d.injection);  // the binary frame's default
  EXPECT_FALSE(d.physical_viscosity);
  EXPECT_TRUE(d.artificial_viscosity);
  EXPECT_EQ(d.kernel, KernelKind::kM4CubicSpline);
  EXPECT_DOUBLE_EQ(d.target_neighbours, 57.9);  // eta = 1.2 in 3-D: (4 pi / 3) 2.4^3
  const Scene p = parse_scene("[physics]\n", "x.toml");
  for (const auto& k : scene_keys()) {
    if (k.record == KeyRecord::kAlias) continue;
    EXPECT_EQ(k.format(k.get(p, k)), k.format(k.get(d, k))) << k.dotted();
  }
  // Dependent defaults follow the key they depend on.
  EXPECT_DOUBLE_EQ(parse_scene("[sph]\ndimensions = 2\n", "x.toml").target_neighbours, 18.1);
  EXPECT_FALSE(parse_scene("[physics]\nframe = \"none\"\n[initial]\nsetup = \"lattice\"\n", "x.toml").injection);
}

// Every numeric key binds to its own member: changing one key changes that
// key's record alone (a key bound to another key's member, or a getter that
// reads the wrong member, fails here). Keys whose defaults depend on the one
// changed may follow it.
TEST(Scene, EachKeySetsItsOwnValue) {
  const std::vector<std::vector<std::string>> bases = {{}, {"injection.layout=nozzle"}};
  int checked = 0;
  for (const auto& k : scene_keys()) {
    if (k.record == KeyRecord::kAlias || (k.type != KeyType::kNumber && k.type != KeyType::kInteger)) continue;
    double v = k.fallback.number;
    if (k.type == KeyType::kInteger) v = k.range.contains(v + 1) ? v + 1 : v - 1;
    else v = v != 0 ? v * 1.01 : std::min(0.5, k.range.hi / 2);
    ASSERT_TRUE(k.range.contains(v)) << k.dotted();
    bool done = false;
    for (const auto& base : bases) {
      const Scene before = parse_scene("[physics]\n", "x.toml", base);
      if (k.applies && !k.applies(before) && k.elsewhere) continue;
      auto ov = base;
      ov.push_back(k.dotted() + "=" + scene_number_text(v));
      const Scene after = parse_scene("[physics]\n", "x.toml", ov);
      EXPECT_EQ(after.flat.at(k.dotted()), k.format({v, {}})) << k.dotted();
      EXPECT_EQ(k.get(after, k).number, v) << k.dotted();
      for (const auto& [key, text] : after.flat) {
        if (key == k.dotted()) continue;
        const auto dot = key.find('.');
        const SceneKey* other = find_scene_key(key.substr(0, dot), key.substr(dot + 1));
        ASSERT_NE(other, nullptr) << key;
        if (other->default_from) continue;
        EXPECT_EQ(before.flat.count(key) ? before.flat.at(key) : "(absent)", text)
            << "setting " << k.dotted() << " changed " << key;
      }
      done = true;
      break;
    }
    EXPECT_TRUE(done) << k.dotted();
    ++checked;
  }
  EXPECT_GE(checked, 50);
}

// The record of every shipped scene (its snapshots' /Parameters), read back as
// a scene, is the same scene: the table's formatting and parsing agree.
TEST(Scene, RecordReadsBackAsTheSameScene) {
  const std::string dir = std::string(SPHDISC_SOURCE_DIR) + "/data/scenes";
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.path().extension() != ".toml") continue;
    const Scene s = load_scene(e.path().string());
    std::map<std::string, std::string> sections;
    for (const auto& [key, text] : s.flat) {
      const auto dot = key.find('.');
      const SceneKey* k = find_scene_key(key.substr(0, dot), key.substr(dot + 1));
      ASSERT_NE(k, nullptr) << key;
      if (k->record == KeyRecord::kAlias) continue;  // its key is recorded too
      sections[k->section] += std::string(k->name) + " = " + (k->type == KeyType::kChoice ? "\"" + text + "\"" : text) + "\n";
    }
    std::string toml;
    for (const auto& [sec, body] : sections) toml += "[" + sec + "]\n" + body;
    if (!s.foreign_toml.empty()) toml += s.foreign_toml + "\n";
    const Scene back = parse_scene(toml, "record.toml");
    for (const auto& [key, text] : s.flat) {
      if (!back.flat.count(key)) {
        const auto dot = key.find('.');
        EXPECT_EQ(find_scene_key(key.substr(0, dot), key.substr(dot + 1))->record, KeyRecord::kAlias) << key;
        continue;
      }
      EXPECT_EQ(back.flat.at(key), text) << e.path() << ": " << key;
    }
    EXPECT_EQ(back.flat.size() + std::count_if(s.flat.begin(), s.flat.end(), [](const auto& kv) {
                const auto dot = kv.first.find('.');
                return find_scene_key(kv.first.substr(0, dot), kv.first.substr(dot + 1))->record == KeyRecord::kAlias;
              }),
              s.flat.size())
        << e.path();
    EXPECT_EQ(back.foreign_toml, s.foreign_toml) << e.path();
  }
}

// The /Parameters names that readers of snapshots look up (snapshot_layout.hpp)
// are keys of the table, so renaming a key cannot silently orphan a reader.
TEST(Scene, ParametersReadersLookUpTableKeys) {
  for (const char* name : layout::kReadSceneKeys) {
    const std::string n = name;
    const auto dot = n.find('.');
    ASSERT_NE(dot, std::string::npos) << n;
    EXPECT_NE(find_scene_key(n.substr(0, dot), n.substr(dot + 1)), nullptr) << n;
    EXPECT_EQ(parse_scene("[physics]\n", "x.toml").flat.count(n), 1u) << n << " is always recorded";
  }
}

TEST(Scene, ViscousIntegrator) {
  // Explicit by default; "rkl2" splits the viscosity off; anything else is one
  // line naming the file, the key and the choices.
  EXPECT_EQ(parse_scene("[viscosity]\nenabled = false\n", "a.toml").viscous_integrator, ViscousIntegrator::kExplicit);
  EXPECT_EQ(parse_scene("[viscosity]\nintegrator = \"rkl2\"\n", "a.toml").viscous_integrator, ViscousIntegrator::kRKL2);
  const std::string e = error_of("[viscosity]\nintegrator = \"implicit\"\n");
  EXPECT_NE(e.find("bad.toml"), std::string::npos) << e;
  EXPECT_NE(e.find("integrator"), std::string::npos) << e;
  EXPECT_NE(e.find("rkl2"), std::string::npos) << e;
}
