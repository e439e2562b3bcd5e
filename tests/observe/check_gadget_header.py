"""Checks with h5py that a snapshot's /Header carries what GADGET readers read
(GADGET-4's read_header_fields, SPLASH's GADGET HDF5 reader, yt's and
pynbody's GADGET HDF5 frontends), with the types and shapes they read:

    check_gadget_header.py SNAPSHOT.h5

Prints 'OK ...' and exits 0, or names the first problem and exits 1."""
import sys

import h5py
import numpy as np

NTYPES = 6


def fail(path, what):
    sys.exit(f"{path}: /Header: {what}")


def main(path):
    with h5py.File(path, "r") as f:
        if "Header" not in f or "PartType0" not in f:
            fail(path, "missing /Header or /PartType0")
        h = f["Header"].attrs
        n = f["PartType0/Coordinates"].shape[0]

        def get(name):
            if name not in h:
                fail(path, f"attribute {name} missing")
            return np.asarray(h[name])

        def vector(name, kind):
            v = get(name)
            if v.shape != (NTYPES,):
                fail(path, f"{name} has shape {v.shape}, expected ({NTYPES},)")
            if v.dtype.kind not in kind:
                fail(path, f"{name} has type {v.dtype}, expected kind {kind}")
            return v

        def scalar(name, kind, value=None):
            v = get(name)
            if v.shape != ():
                fail(path, f"{name} has shape {v.shape}, expected a scalar")
            if v.dtype.kind not in kind:
                fail(path, f"{name} has type {v.dtype}, expected kind {kind}")
            if value is not None and v != value:
                fail(path, f"{name} = {v}, expected {value}")
            return v

        this_file = vector("NumPart_ThisFile", "ui")
        total = vector("NumPart_Total", "ui")
        high = vector("NumPart_Total_HighWord", "ui")
        counts = (n, 0, 0, 0, 0, 0)
        if tuple(this_file) != counts:
            fail(path, f"NumPart_ThisFile = {this_file}, expected {counts}")
        combined = total.astype(np.uint64) + (high.astype(np.uint64) << np.uint64(32))
        if tuple(combined) != counts:
            fail(path, f"NumPart_Total (+ HighWord) = {combined}, expected {counts}")
        mass_table = vector("MassTable", "f")
        if np.any(mass_table != 0):
            fail(path, f"MassTable = {mass_table}: gas masses are per particle (Masses), expected zeros")
        scalar("Time", "f")
        scalar("Redshift", "f", 0.0)
        scalar("BoxSize", "f")
        scalar("Omega0", "f", 0.0)
        scalar("OmegaLambda", "f", 0.0)
        scalar("HubbleParam", "f", 1.0)
        scalar("NumFilesPerSnapshot", "i", 1)
        for flag in ("Flag_Sfr", "Flag_Cooling", "Flag_StellarAge", "Flag_Metals", "Flag_Feedback"):
            scalar(flag, "i", 0)
        dtype = f["PartType0/Coordinates"].dtype
        scalar("Flag_DoublePrecision", "i", 1 if dtype == np.float64 else 0)
    print(f"OK {path}: /Header has every GADGET attribute ({n} gas particles)")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
