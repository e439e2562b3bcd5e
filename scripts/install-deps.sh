#!/usr/bin/env bash
# Installs the Debian 12 packages sphdisc needs, only those missing.
set -euo pipefail
pkgs=(cmake g++ make pkg-config git libeigen3-dev libhdf5-dev libfftw3-dev libcfitsio-dev
      libgtest-dev libbenchmark-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libpng-dev
      libplplot-dev plplot-driver-cairo fonts-dejavu-core liblbfgspp-dev
      libopenmpi-dev openmpi-bin
      hdf5-tools fitsverify python3-numpy python3-scipy python3-astropy python3-h5py splash)
# --fuzz: also clang, libFuzzer (libclang-rt-14-dev) and clang's OpenMP, for
# scripts/fuzz.sh only.
if [[ "${1:-}" == "--fuzz" ]]; then pkgs+=(clang libclang-rt-14-dev libomp-dev); fi
# --parallel-hdf5: also parallel HDF5, for bench/parallel_write's
# write_parallel_hdf5 only (docs/performance.md); it installs beside the serial
# library, which the build keeps finding (CMake's FindHDF5 asks h5cc first).
# Its package points the hdf5.pc alternative at the MPI library; pkg-config
# users can point it back with: update-alternatives --set hdf5.pc
# /usr/lib/x86_64-linux-gnu/pkgconfig/hdf5-serial.pc
if [[ "${1:-}" == "--parallel-hdf5" ]]; then pkgs+=(libhdf5-openmpi-dev); fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  if [[ $(id -u) -ne 0 ]]; then SUDO=sudo; else SUDO=; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
