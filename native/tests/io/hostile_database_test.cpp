// Hostile database folders: a FIFO among the materials is named instead of hanging the
// listing, and a material without one valid sample is named instead of entering the atlas.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "brdfmix/base/error.h"
#include "brdfmix/io/database.h"
#include "brdfmix/io/merl_io.h"
#include "hostile_util.h"
#include "test_util.h"

using namespace brdfmix;
using brdfmix_test::expect_throw;
using brdfmix_test::make_fifo;
using brdfmix_test::TempDir;
using brdfmix_test::write_constant_merl;

TEST(HostileDatabase, DatabaseFolderWithAFifoNamesItInsteadOfHanging) {
  TempDir dir("brdfmix-fifo-db");
  write_constant_merl(dir.file("b.binary"), 0.5);
  make_fifo(dir.file("a.binary"));
  expect_throw<IoError>([&] { Database::open(dir.path().u8string()); }, {"a.binary", "is a FIFO, not a regular file"});
}

TEST(HostileDatabase, AllInvalidFileInADatabaseIsNamed) {
  TempDir dir("brdfmix-merl-invalid");
  write_constant_merl(dir.file("a.binary"), 0.5);
  write_constant_merl(dir.file("b.binary"), 0.25);
  write_constant_merl(dir.file("c.binary"), 1e300);  // every sample beyond float32
  write_constant_merl(dir.file("d.binary"), -1.0);   // every sample marked missing
  const Database db = Database::open(dir.path().u8string());
  const SliceSpec spec{};
  std::vector<float> out(db.size() * spec.features());
  expect_throw<FormatError>([&] { db.slice_base(spec, out.data(), nullptr); },
                            {"material 'c'", "c.binary", "no valid sample"});
}
