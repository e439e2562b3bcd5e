#pragma once
// The two independent readers every FITS product must satisfy: NASA's
// fitsverify (no warning, no error) and astropy (tests/observe/check_fits_astropy.py:
// opens every HDU and parses the WCS).
#include <gtest/gtest.h>

#include <string>

#include "common/process.hpp"

namespace test {

inline void expect_fitsverify_clean(const std::string& file) {
  const Result r = shell("fitsverify '" + file + "'", Streams::kMerged);
  EXPECT_NE(r.out.find("Verification found 0 warning(s) and 0 error(s)"), std::string::npos) << file << "\n"
                                                                                             << r.out;
}

inline void expect_astropy_reads(const std::string& file) {
  const Result r = shell(std::string("/usr/bin/python3 ") + SPHDISC_SOURCE_DIR +
                             "/tests/observe/check_fits_astropy.py '" + file + "'",
                         Streams::kMerged);
  EXPECT_EQ(r.rc, 0) << file << "\n" << r.out;
}

inline void expect_valid_fits(const std::string& file) {
  expect_fitsverify_clean(file);
  expect_astropy_reads(file);
}

}  // namespace test
