#include "sphdisc/observe/export.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <vector>

#include "sphdisc/error.hpp"
#include "sphdisc/files.hpp"
#include "sphdisc/snapshot_layout.hpp"

namespace sphdisc::observe {
namespace {

using layout::GasDataset;

// The GADGET-2 header block (GADGET-2 user guide, "snapshot file format"): 256 bytes, its
// fields at fixed offsets, the rest zero.
constexpr std::size_t kHeaderBytes = 256;

template <class T>
void put(std::vector<char>& buf, std::size_t offset, T v) {
  std::memcpy(buf.data() + offset, &v, sizeof v);
}

std::vector<char> gadget_header(const Snapshot& s) {
  std::vector<char> h(kHeaderBytes, 0);
  const auto n = static_cast<std::uint64_t>(s.size());
  put<std::int32_t>(h, 0, static_cast<std::int32_t>(n));          // npart[0]: gas in this file
  // mass[6] at 24 stay 0: every particle's mass is in the MASS block.
  put<double>(h, 72, s.time);                                      // time
  put<double>(h, 80, 0.0);                                         // redshift (not cosmological)
  // flag_sfr (88), flag_feedback (92) = 0
  put<std::uint32_t>(h, 96, static_cast<std::uint32_t>(n));       // npartTotal[0], low word
  // flag_cooling (120) = 0: no Ne, Nh blocks before HSML (SPLASH reads them when set)
  put<std::int32_t>(h, 124, 1);                                    // num_files
  // BoxSize (128), Omega0 (136), OmegaLambda (144) = 0: not periodic, not comoving
  put<double>(h, 152, 1.0);                                        // HubbleParam: no h scaling
  put<std::uint32_t>(h, 168, static_cast<std::uint32_t>(n >> 32));  // npartTotalHighWord[0]
  return h;
}

// One Fortran unformatted sequential record: 4-byte length, data, length.
void record(std::ofstream& out, const void* data, std::size_t bytes, const std::string& path) {
  if (bytes > std::numeric_limits<std::uint32_t>::max())
    throw InputError(path + ": a GADGET block would exceed 4 GiB (too many particles for the format)");
  const auto len = static_cast<std::uint32_t>(bytes);
  out.write(reinterpret_cast<const char*>(&len), sizeof len);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
  out.write(reinterpret_cast<const char*>(&len), sizeof len);
}

std::vector<float> as_float(const std::vector<double>& v, double scale) {
  std::vector<float> f(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) f[i] = static_cast<float>(scale * v[i]);
  return f;
}

// Gas blocks of format 1 in their fixed order (the same guide),
// each filled from the snapshot dataset that holds it. The ID block sits
// between VEL and MASS and is written apart (integers).
struct Block {
  const char* label;  // the format-2 block name, for messages
  GasDataset data;
  double scale;
};
// GADGET's Hsml is the radius where the kernel reaches zero: 2h for sphdisc's
// kernels (support 2h, kernel.hpp).
constexpr Block kBeforeIds[] = {{"POS", GasDataset::kCoordinates, 1.0},
                                {"VEL", GasDataset::kVelocities, 1.0}};
constexpr Block kAfterIds[] = {{"MASS", GasDataset::kMasses, 1.0},
                               {"U", GasDataset::kInternalEnergy, 1.0},
                               {"RHO", GasDataset::kDensity, 1.0},
                               {"HSML", GasDataset::kSmoothingLength, 2.0}};

// What the format cannot do without, checked before anything is written.
void check_gadget(const Snapshot& s) {
  const std::size_t n = s.size();
  if (n > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
    throw InputError(s.source + ": " + std::to_string(n) + " particles: more than a GADGET-2 file holds");
  for (const Block& b : kAfterIds)
    if (snapshot_values(s, b.data).size() != n * layout::gas_dataset(b.data).columns)
      throw InputError(s.source + ": " + layout::kGas + "/" + layout::gas_dataset(b.data).name +
                       ": missing (the GADGET format needs it for the " + b.label + " block)");
}

void write_gadget(const Snapshot& s, const std::string& path) {
  const std::size_t n = s.size();
  const bool have_ids = s.id.size() == n;

  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(path + ": cannot be written (directory unwritable?)");
    const auto header = gadget_header(s);
    record(out, header.data(), header.size(), path);
    auto block = [&](const Block& b) {
      const auto f = as_float(snapshot_values(s, b.data), b.scale);
      record(out, f.data(), f.size() * sizeof(float), path);
    };
    for (const Block& b : kBeforeIds) block(b);
    // GADGET's default IDs are 32-bit; 64-bit (LONGIDS) only where an id needs it.
    // Readers tell the two apart by the record length. Without ParticleIDs in
    // the snapshot the particles are numbered 1..N in file order.
    std::uint64_t max_id = n;
    if (have_ids) max_id = s.id.empty() ? 0 : *std::max_element(s.id.begin(), s.id.end());
    if (max_id <= std::numeric_limits<std::uint32_t>::max()) {
      std::vector<std::uint32_t> ids(n);
      for (std::size_t i = 0; i < n; ++i) ids[i] = static_cast<std::uint32_t>(have_ids ? s.id[i] : i + 1);
      record(out, ids.data(), ids.size() * sizeof(std::uint32_t), path);
    } else {
      record(out, s.id.data(), s.id.size() * sizeof(std::uint64_t), path);
    }
    for (const Block& b : kAfterIds) block(b);
    out.flush();
    if (!out) throw IoError(path + ": write failed (disk full?)");
  }
  file.commit();
}

}  // namespace

ExportFormat parse_export_format(const std::string& name, const std::string& option) {
  if (name == "gadget") return ExportFormat::kGadget;
  throw InputError(option + " " + name + ": unknown export format (expected: gadget)");
}

void check_exportable(const Snapshot& s, ExportFormat format) {
  switch (format) {
    case ExportFormat::kGadget:
      check_gadget(s);
      break;
  }
}

void export_snapshot(const Snapshot& s, const std::string& path, ExportFormat format) {
  check_exportable(s, format);
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec || !std::filesystem::is_directory(parent))
      throw IoError(parent.string() + ": cannot create output directory");
  }
  switch (format) {
    case ExportFormat::kGadget:
      write_gadget(s, path);
      return;
  }
}

}  // namespace sphdisc::observe
