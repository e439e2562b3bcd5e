// The scene parser: any bytes, as a scene file. Only sphdisc::Error (a one-line
// message) may come out; anything else (another exception, a crash, UB) is a bug.
#include <cstdint>
#include <string>

#include "sphdisc/error.hpp"
#include "sphdisc/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const sphdisc::Scene s = sphdisc::parse_scene(text, "fuzz.toml");
    (void)s.output_times();
  } catch (const sphdisc::Error&) {
  }
  return 0;
}
