// sphdisc export SNAPSHOT --format gadget --out FILE: the snapshot in a form that
// SPH tools without an HDF5 reader open (Debian's splash: `splash -f gadget FILE`).
// The work is observe::export_snapshot; this file only maps options onto it.
#include <cstdio>
#include <memory>

#include "command.hpp"
#include "output_options.hpp"
#include "sphdisc/observe/export.hpp"
#include "sphdisc/observe/snapshot.hpp"

namespace {
namespace ob = sphdisc::observe;

struct Options {
  std::string snapshot, format, out;
  bool overwrite = false;
};

int run(const Options& o) {
  const ob::ExportFormat format = ob::parse_export_format(o.format);  // before reading anything
  const ob::Snapshot s = ob::read_snapshot(o.snapshot);
  ob::check_exportable(s, format);
  // The output file is locked and never silently replaced, as every command's.
  auto claim = sphdisc::OutputClaim::file(o.out, {"export", o.snapshot, sphdisc::new_or_overwrite(o.overwrite)});
  ob::export_snapshot(s, o.out, format);
  claim.finish();
  std::printf("%s: %zu gas particles, t = %.6g -> %s (%s)\n", o.snapshot.c_str(), s.size(), s.time,
              o.out.c_str(), o.format.c_str());
  return 0;
}

const sphdisc::app::Register reg{
    {"export", "Snapshot in a format other SPH tools read (gadget: GADGET-2 binary, for splash)",
     [](CLI::App& sub) {
       auto o = std::make_shared<Options>();
       sub.add_option("snapshot", o->snapshot, "snapshot .h5 (GADGET-4 layout HDF5)")->required();
       sub.add_option("--format", o->format, "gadget (GADGET-2 binary, format 1)")->required();
       sub.add_option("--out", o->out, "output file")->required();
       sphdisc::app::add_overwrite_flag(sub, o->overwrite);
       return [o] { return run(*o); };
     }}};
}  // namespace
