"""Reads a GADGET-2 format-1 file (as `sphdisc export --format gadget` writes it)
with numpy, independently of sphdisc, and compares every block with the HDF5
snapshot it came from (read with h5py):

    check_gadget_export.py SNAPSHOT.h5 FILE.gadget

Floats must equal the snapshot's doubles rounded to float32 (HSML: twice the
smoothing length), IDs must be equal, and the header must say N gas particles,
per-particle masses (MassTable 0), one file, no cooling or star formation
flags. Prints 'OK ...' and exits 0, or names the first mismatch and exits 1."""
import struct
import sys

import h5py
import numpy as np


def records(path):
    data = open(path, "rb").read()
    out, pos = [], 0
    while pos < len(data):
        (n,) = struct.unpack_from("<I", data, pos)
        body = data[pos + 4 : pos + 4 + n]
        (m,) = struct.unpack_from("<I", data, pos + 4 + n)
        if m != n:
            sys.exit(f"{path}: record {len(out)}: trailing length {m} != leading {n}")
        out.append(body)
        pos += 8 + n
    return out


def main(h5_path, gadget_path):
    with h5py.File(h5_path, "r") as f:
        g = f["PartType0"]
        n = g["Coordinates"].shape[0]
        want = {
            "POS": g["Coordinates"][...].astype(np.float32).ravel(),
            "VEL": g["Velocities"][...].astype(np.float32).ravel(),
            "MASS": g["Masses"][...].astype(np.float32),
            "U": g["InternalEnergy"][...].astype(np.float32),
            "RHO": g["Density"][...].astype(np.float32),
            "HSML": (2.0 * g["SmoothingLength"][...]).astype(np.float32),
        }
        ids = g["ParticleIDs"][...].astype(np.uint64)
        time = float(np.asarray(f["Header"].attrs["Time"]).ravel()[0])

    rec = records(gadget_path)
    if len(rec) != 8:
        sys.exit(f"{gadget_path}: {len(rec)} records, expected 8 (header, POS, VEL, ID, MASS, U, RHO, HSML)")
    hdr = rec[0]
    if len(hdr) != 256:
        sys.exit(f"{gadget_path}: header is {len(hdr)} bytes, expected 256")
    npart = struct.unpack_from("<6i", hdr, 0)
    massarr = struct.unpack_from("<6d", hdr, 24)
    t, z = struct.unpack_from("<2d", hdr, 72)
    flag_sfr, flag_feedback = struct.unpack_from("<2i", hdr, 88)
    nall = struct.unpack_from("<6I", hdr, 96)
    flag_cooling, num_files = struct.unpack_from("<2i", hdr, 120)
    checks = [
        (npart == (n, 0, 0, 0, 0, 0), f"npart {npart}, expected ({n}, 0, ...)"),
        (nall == (n, 0, 0, 0, 0, 0), f"npartTotal {nall}"),
        (massarr == (0.0,) * 6, f"massarr {massarr}: masses belong in the MASS block"),
        (t == time, f"time {t} != snapshot Time {time}"),
        (z == 0.0, f"redshift {z}"),
        ((flag_sfr, flag_feedback, flag_cooling) == (0, 0, 0), "sfr/feedback/cooling flags set"),
        (num_files == 1, f"num_files {num_files}"),
    ]
    for ok, what in checks:
        if not ok:
            sys.exit(f"{gadget_path}: header: {what}")

    blocks = dict(zip(["POS", "VEL", "ID", "MASS", "U", "RHO", "HSML"], rec[1:]))
    for name, expected in want.items():
        got = np.frombuffer(blocks[name], dtype="<f4")
        if got.shape != expected.shape:
            sys.exit(f"{gadget_path}: {name}: {got.size} values, expected {expected.size}")
        bad = np.flatnonzero(got != expected)
        if bad.size:
            i = bad[0]
            sys.exit(f"{gadget_path}: {name}[{i}] = {got[i]!r}, snapshot gives {expected[i]!r}")
    id_bytes = len(blocks["ID"])
    if id_bytes not in (4 * n, 8 * n):
        sys.exit(f"{gadget_path}: ID block of {id_bytes} bytes for {n} particles")
    got_ids = np.frombuffer(blocks["ID"], dtype="<u4" if id_bytes == 4 * n else "<u8").astype(np.uint64)
    if not np.array_equal(got_ids, ids):
        sys.exit(f"{gadget_path}: ID differs from ParticleIDs")
    print(f"OK {gadget_path}: {n} particles, {id_bytes // max(n, 1) * 8}-bit IDs, every block matches {h5_path}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
