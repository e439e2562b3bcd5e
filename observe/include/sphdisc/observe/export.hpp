#pragma once
// Snapshots in a form that SPH tools without an HDF5 reader open: the GADGET-2
// binary snapshot (format 1, "SnapFormat 1" in GADGET-2's user guide), which
// SPLASH reads as `splash -f gadget FILE` with its columns recognised
// (docs/file-formats.md).
#include <string>

#include "sphdisc/observe/snapshot.hpp"

namespace sphdisc::observe {

enum class ExportFormat { kGadget };

// "gadget" -> kGadget; anything else is an InputError naming `option` and the
// accepted names.
ExportFormat parse_export_format(const std::string& name, const std::string& option = "--format");

// Writes the gas of `s` to `path` atomically (sphdisc/files.hpp), creating a
// missing parent folder. GADGET-2 format 1, native byte order, Fortran records:
// header (256 bytes), POS, VEL (float32, N x 3), ID (uint32, or uint64 where an
// id needs it), MASS, U, RHO, HSML (float32, N). HSML is the kernel's support
// radius 2h, as in GADGET (SPLASH halves it on reading). Positions, velocities
// and time are sphdisc's code units and co-rotating frame, as in the snapshot.
// Throws InputError when the snapshot lacks Density or SmoothingLength (the
// format has no way to leave them out), IoError when the file cannot be written.
void export_snapshot(const Snapshot& s, const std::string& path, ExportFormat format);

// The InputError export_snapshot would throw for `s`, without writing anything
// (so that a command can refuse bad input before it claims its output).
void check_exportable(const Snapshot& s, ExportFormat format);

}  // namespace sphdisc::observe
