#pragma once
// The scene schema: one table of every scene key (section.key, type, default,
// unit, allowed values, meaning, and the Scene member it sets). The table
// drives the parser and its validation (scene.cpp), the defaults of a Scene,
// the /Parameters record written into snapshots (Scene::flat) and the key
// reference in docs/scenes.md (scene_keys_markdown, `sphdisc scene --keys
// --markdown`). The table itself is in scene_keys.cpp: a key is one line there.
//
// What one key cannot say alone (give q or m2_msun, not both; the injectors
// must lie inside the ejection sphere; ...) stays as rules in parse_scene.
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace sphdisc {

struct Scene;

enum class KeyType {
  kNumber,     // a TOML float or integer, in `range`
  kInteger,    // a TOML integer, in `range`
  kBoolean,    // true / false
  kChoice,     // a string, one of `choices`
  kNumbers,    // an array of numbers, each in `range`
  kBooleans3,  // an array of 3 booleans (x, y, z)
};

struct KeyRange {
  double lo = -HUGE_VAL, hi = HUGE_VAL;
  bool lo_open = false, hi_open = false;
  bool contains(double v) const {
    return std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string text() const;  // "(0, 1]", "[0, inf]"
};

// One allowed string of a choice and the value it stands for (an enum's or a
// bool's, as a number).
struct KeyChoice {
  const char* name;
  double code;
};

// A key's value: a number (numbers, integers, booleans 0/1, a choice's code)
// or, for the array types, a list.
struct KeyValue {
  double number = 0;
  std::vector<double> numbers;
};

// Which keys go into /Parameters.
enum class KeyRecord {
  kAlways,     // whenever the key applies (see SceneKey::applies)
  kWhenGiven,  // only when the scene gives it (lists whose absence means "none")
  kAlias,      // another way to give a key (q for m2_msun): read, and recorded
               // as given, only when given
};

struct SceneKey {
  const char* section;
  const char* name;
  KeyType type;
  KeyValue fallback;               // the default
  KeyRange range;                  // kNumber, kInteger, kNumbers
  std::size_t length = 0;          // kNumbers: the number of values (0: any)
  std::vector<KeyChoice> choices;  // kChoice
  const char* unit;                // "" when none
  const char* meaning;             // one line for docs/scenes.md
  // How the key binds to the Scene (`get` null for kAlias keys: recorded as read).
  void (*set)(Scene&, const SceneKey&, const KeyValue&) = nullptr;
  KeyValue (*get)(const Scene&, const SceneKey&) = nullptr;
  // A default that depends on other keys (read first), and its doc text.
  double (*default_from)(const Scene&) = nullptr;
  const char* default_text = nullptr;
  // Where the key applies (null: always); given where it does not, the scene
  // is refused with `elsewhere` (null: the value is read anyway).
  bool (*applies)(const Scene&) = nullptr;
  const char* elsewhere = nullptr;
  KeyRecord record = KeyRecord::kAlways;

  std::string dotted() const { return std::string(section) + "." + name; }
  // The value as /Parameters and docs print it (a choice by its name).
  std::string format(const KeyValue& v) const;
  std::string allowed() const;  // "(0, 1]", "\"m4\", \"wendland_c2\"", "true, false"
  const char* type_name() const;

  // ---- building a table line -------------------------------------------------
  SceneKey& default_depends(double (*f)(const Scene&), const char* text) {
    default_from = f;
    default_text = text;
    return *this;
  }
  SceneKey& only_where(bool (*f)(const Scene&), const char* refusal = nullptr) {
    applies = f;
    elsewhere = refusal;
    return *this;
  }
  SceneKey& recorded(KeyRecord r) {
    record = r;
    return *this;
  }
};

// Every key, in the order they are read and documented.
const std::vector<SceneKey>& scene_keys();
// Sections of a scene that other consumers parse (passed on as Scene::foreign_toml).
const std::vector<std::string>& foreign_scene_sections();
// The key or nullptr.
const SceneKey* find_scene_key(const std::string& section, const std::string& name);

// Sets every key of s to its default (Scene's constructor).
void apply_scene_defaults(Scene& s);
// A number as scene messages, /Parameters and docs print it (10 significant digits).
std::string scene_number_text(double v);

// The key reference of docs/scenes.md, one table per section (GitHub markdown).
std::string scene_keys_markdown();

}  // namespace sphdisc
