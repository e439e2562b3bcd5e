// The snapshot reader (HDF5, GADGET-4 layout) on any bytes. Only sphdisc::Error
// may come out. (Crashes inside libhdf5 itself on malformed files are possible
// and are reported upstream; scripts/fuzz.sh says which library a crash is in.)
#include <cstdint>

#include "fuzz_input_file.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/snapshot.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = sphdisc::fuzz::write_input("snapshot.h5", data, size);
  try {
    (void)sphdisc::observe::read_snapshot(path);
  } catch (const sphdisc::Error&) {
  }
  return 0;
}
