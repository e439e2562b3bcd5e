// The FITS readers: our trailed-spectra layout and observed trailed spectra.
// Only sphdisc::Error may come out.
#include <cstdint>

#include "fuzz_input_file.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/observe/fits_io.hpp"
#include "sphdisc/observe/observed.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = sphdisc::fuzz::write_input("spectra.fits", data, size);
  try {
    (void)sphdisc::observe::read_trailed_spectra_fits(path);
  } catch (const sphdisc::Error&) {
  }
  try {
    sphdisc::observe::ObservedOptions o;
    o.rest_wavelength_A = 6562.8;
    (void)sphdisc::observe::read_observed_fits(path, o);
  } catch (const sphdisc::Error&) {
  }
  return 0;
}
