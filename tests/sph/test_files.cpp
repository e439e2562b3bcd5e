// The file helpers every library uses (sphdisc/files.hpp) and the HDF5 wrapper
// (sphdisc/internal/h5.hpp): atomic writes leave either the finished file or
// nothing, the CSV rules are the documented ones, the sniffer goes by the
// first bytes, and what the wrapper writes it reads back unchanged.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/process.hpp"
#include "sphdisc/error.hpp"
#include "sphdisc/files.hpp"
#include "sphdisc/internal/h5.hpp"

namespace fs = std::filesystem;
using namespace sphdisc;

namespace {

fs::path work_dir() { return test::scratch_root(); }
using test::slurp;

void spit(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

std::size_t temporaries(const fs::path& dir) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) ++n;
  return n;
}

template <class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(AtomicFile, WritesReplacesAndLeavesNoTemporary) {
  const fs::path dir = work_dir() / "atomic";
  fs::create_directories(dir);
  const fs::path p = dir / "a.csv";
  write_file_atomically(p.string(), "first\n");
  write_file_atomically(p.string(), std::string("second\0with a NUL\n", 18));
  EXPECT_EQ(slurp(p), std::string("second\0with a NUL\n", 18));
  EXPECT_EQ(temporaries(dir), 0u);
}

TEST(AtomicFile, UncommittedLeavesTheOldFileAndNoTemporary) {
  const fs::path dir = work_dir() / "uncommitted";
  fs::create_directories(dir);
  const fs::path p = dir / "map.fits";
  spit(p, "old");
  {
    AtomicFile out(p.string());
    EXPECT_EQ(fs::path(out.temp_path()).parent_path(), dir);  // same directory: rename is atomic
    spit(out.temp_path(), "half-written");
    EXPECT_EQ(temporaries(dir), 1u);
  }  // an error before commit(): the destructor removes the temporary file
  EXPECT_EQ(slurp(p), "old");
  EXPECT_EQ(temporaries(dir), 0u);
  {
    AtomicFile out(p.string());
    spit(out.temp_path(), "new");
    out.commit();
  }
  EXPECT_EQ(slurp(p), "new");
  EXPECT_EQ(temporaries(dir), 0u);
}

TEST(AtomicFile, MissingDirectoryIsOneLineNamingTheFile) {
  const std::string p = (work_dir() / "no-such-dir" / "x.csv").string();
  const std::string m = message_of([&] { write_file_atomically(p, "x"); });
  EXPECT_EQ(m.rfind(p + ": cannot write (", 0), 0u) << m;
  EXPECT_NE(m.find("directory missing or unwritable?"), std::string::npos) << m;
  EXPECT_FALSE(fs::exists(p));
}

TEST(Csv, RulesCommentsQuotesTrailingCommaAndLineNumbers) {
  const fs::path p = work_dir() / "t.csv";
  spit(p, "# made by hand\n\n time , \"name\",x\r\n1,\"a b\",2.5\n  # an indented comment\n2, c ,\n");
  const CsvTable t = read_csv(p.string());
  EXPECT_EQ(t.header, (std::vector<std::string>{"time", "name", "x"}));
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0], (std::vector<std::string>{"1", "a b", "2.5"}));
  EXPECT_EQ(t.rows[1], (std::vector<std::string>{"2", "c", ""}));  // a trailing comma is one more cell
  EXPECT_EQ(t.line, (std::vector<std::size_t>{4, 6}));
  EXPECT_EQ(t.comments.size(), 2u);
  EXPECT_EQ(t.column("x"), 2u);
  EXPECT_EQ(t.column("y"), CsvTable::npos);
  EXPECT_DOUBLE_EQ(t.number(0, 2), 2.5);
  EXPECT_EQ(message_of([&] { t.number(1, 2); }),
            p.string() + ": line 6: column x: expected a number, got ''");
  EXPECT_EQ(message_of([&] { t.require("y"); }), p.string() + ": column y: missing from the header");
}

TEST(Csv, MissingFileAndMissingHeader) {
  const std::string none = (work_dir() / "none.csv").string();
  EXPECT_EQ(message_of([&] { read_csv(none, "the diagnostics CSV"); }),
            none + ": file: cannot be opened (expected the diagnostics CSV)");
  const fs::path empty = work_dir() / "empty.csv";
  spit(empty, "# only a comment\n\n");
  EXPECT_EQ(message_of([&] { read_csv(empty.string()); }),
            empty.string() + ": header: missing (expected a CSV header line)");
}

TEST(FileKind, FromTheFirstBytes) {
  const fs::path h = work_dir() / "x.h5", f = work_dir() / "x.fits", a = work_dir() / "x.list",
                 s = work_dir() / "short";
  spit(h, std::string("\x89HDF\r\n\x1a\n", 8) + "rest");
  spit(f, "SIMPLE  =                    T");
  spit(a, "spectrum_01.txt 0.05\n");
  spit(s, "SIMP");
  EXPECT_EQ(sniff_file_kind(h.string()), FileKind::kHdf5);
  EXPECT_EQ(sniff_file_kind(f.string()), FileKind::kFits);
  EXPECT_EQ(sniff_file_kind(a.string()), FileKind::kText);
  EXPECT_EQ(sniff_file_kind(s.string()), FileKind::kText);
  EXPECT_THROW(sniff_file_kind((work_dir() / "absent").string()), InputError);
}

TEST(H5Wrapper, WhatItWritesReadsBack) {
  h5::quiet();
  const std::string p = (work_dir() / "w.h5").string();
  {
    const h5::Handle f(H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    ASSERT_TRUE(f);
    const h5::Handle g = h5::create_group(f.id(), "/Parameters");
    ASSERT_TRUE(g);
    EXPECT_GE(h5::write_attribute(g.id(), "alpha", 0.1), 0);
    EXPECT_GE(h5::write_attribute(g.id(), "name", std::string("ring \"A\"")), 0);
    EXPECT_GE(h5::write_attribute(g.id(), "empty", std::string()), 0);
    EXPECT_GE(h5::write_attribute(g.id(), "counts", std::vector<unsigned int>{3, 0, 7}), 0);
    const std::vector<double> xyz{1, 2, 3, 4, 5, 6};
    herr_t s = 0;
    const h5::Handle d = h5::write_dataset(f.id(), "xyz", xyz.data(), 2, 3, &s);
    EXPECT_GE(s, 0);
    ASSERT_TRUE(d);
  }
  ASSERT_TRUE(h5::is_hdf5(p));
  const h5::Handle f = h5::open_file(p);
  ASSERT_TRUE(f);
  EXPECT_TRUE(h5::exists(f.id(), "/Parameters"));
  EXPECT_FALSE(h5::exists(f.id(), "/Header"));
  const h5::Handle g = h5::open_group(f.id(), "/Parameters");
  const auto text = h5::attributes_text(g.id());
  // One-value attributes only; numbers printed to round trip.
  EXPECT_EQ(text, (std::map<std::string, std::string>{{"alpha", "0.10000000000000001"},
                                                      {"empty", ""},
                                                      {"name", "ring \"A\""}}));
  const h5::Handle c = h5::open_attribute(g.id(), "counts");
  std::vector<double> counts;
  EXPECT_GE(h5::read_attribute(c.id(), counts), 0);
  EXPECT_EQ(counts, (std::vector<double>{3, 0, 7}));
  const h5::Handle d = h5::open_dataset(f.id(), "xyz");
  const h5::Shape sh = h5::dataset_shape(d.id());
  EXPECT_EQ(sh.rank, 2);
  EXPECT_EQ(sh.dims[0], 2u);
  EXPECT_EQ(sh.dims[1], 3u);
  std::vector<double> back(6);
  EXPECT_GE(h5::read_dataset(d.id(), back), 0);
  EXPECT_EQ(back, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  // Fletcher32 on every dataset: HDF5 verifies it on each read.
  const h5::Handle plist(H5Dget_create_plist(d.id()), H5Pclose);
  ASSERT_EQ(H5Pget_nfilters(plist.id()), 1);
  unsigned flags = 0;
  std::size_t nelem = 0;
  EXPECT_EQ(H5Pget_filter2(plist.id(), 0, &flags, &nelem, nullptr, 0, nullptr, nullptr), H5Z_FILTER_FLETCHER32);
}
