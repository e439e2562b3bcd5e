"""Opens each FITS file given with astropy, turning every warning into an error:
checksums verified, the standard checked (verify 'exception'), and the WCS of
every 2-D image parsed; prints 'OK <file>' per file, exits 1 on the first problem."""
import sys
import warnings

import numpy as np
from astropy.io import fits
from astropy.wcs import WCS

warnings.simplefilter("error")
for path in sys.argv[1:]:
    with fits.open(path, checksum=True) as hdul:
        hdul.verify("exception")
        for hdu in hdul:
            if "CHECKSUM" not in hdu.header or "DATASUM" not in hdu.header:
                raise SystemExit(f"{path}: HDU {hdu.name}: no CHECKSUM/DATASUM")
            if isinstance(hdu, (fits.PrimaryHDU, fits.ImageHDU)) and hdu.header["NAXIS"] == 2:
                w = WCS(hdu.header)
                if w.naxis != 2:
                    raise SystemExit(f"{path}: WCS has {w.naxis} axes")
                ctype = list(w.wcs.ctype)
                x0, y0 = w.pixel_to_world_values(0, 0)
                if ctype[0] == "VELO":
                    # astropy gives spectral axes in SI: m/s.
                    expect = hdu.header["CRVAL1"] * 1e3
                    if not np.isclose(x0, expect):
                        raise SystemExit(f"{path}: VELO world {x0} != {expect}")
                    if ctype[1] != "PHASE":
                        raise SystemExit(f"{path}: CTYPE2 {ctype[1]}")
                elif ctype == ["VX", "VY"]:
                    if not np.isclose(x0, hdu.header["CRVAL1"]) or list(w.wcs.cunit) != ["km/s", "km/s"]:
                        raise SystemExit(f"{path}: VX/VY axes not in km/s")
                else:
                    raise SystemExit(f"{path}: unexpected CTYPEs {ctype}")
                if not np.all(np.isfinite(hdu.data)):
                    raise SystemExit(f"{path}: non-finite pixels")
            elif isinstance(hdu, fits.BinTableHDU):
                _ = hdu.data[:]  # the table reads
    print("OK", path)
