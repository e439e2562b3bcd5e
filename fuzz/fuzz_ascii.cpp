// The ASCII observed-data reader: the input is a list file and a spectrum file
// separated by the first NUL byte; the list may name "s.txt" (the spectrum).
// Only sphdisc::Error may come out.
#include <cstdint>
#include <cstring>

#include "fuzz_input_file.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/observed.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto* nul = static_cast<const std::uint8_t*>(std::memchr(data, 0, size));
  const std::size_t list_size = nul ? static_cast<std::size_t>(nul - data) : size;
  const std::string list = sphdisc::fuzz::write_input("list.txt", data, list_size);
  const std::size_t rest = nul ? size - list_size - 1 : 0;
  sphdisc::fuzz::write_input("s.txt", nul ? nul + 1 : data, rest);
  try {
    sphdisc::observe::ObservedOptions o;
    o.rest_wavelength_A = 6562.8;
    (void)sphdisc::observe::read_observed_ascii(list, o);
  } catch (const sphdisc::Error&) {
  }
  return 0;
}
