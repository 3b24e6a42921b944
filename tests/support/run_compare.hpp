#pragma once
// Comparing two run directories' run files, record by record (restart and fault tests).
#include <gtest/gtest.h>

#include <filesystem>

#include "checkpoints/run_file.hpp"

namespace shearcell::testing {

// The whole wall log, series, profiles and snapshots of DIR_A/run.h5 and DIR_B/run.h5 are equal
// bit for bit, and so are their end times.
inline void expect_same_log(const std::filesystem::path& a, const std::filesystem::path& b) {
  RunFileReader ra(a / "run.h5"), rb(b / "run.h5");
  const RunLengths la = ra.lengths(), lb = rb.lengths();
  ASSERT_EQ(la, lb) << a << " vs " << b;
  ASSERT_GT(la.walls, 1000u);
  const WallColumns ca = ra.read_walls(0, la.walls), cb = rb.read_walls(0, lb.walls);
  for (std::size_t i = 0; i < ca.size(); ++i) ASSERT_EQ(ca[i], cb[i]) << "wall record " << i;
  const auto sa = ra.series(), sb = rb.series();
  ASSERT_EQ(sa.size(), sb.size());
  for (std::size_t i = 0; i < sa.size(); ++i) ASSERT_EQ(sa[i], sb[i]) << "series row " << i;
  const Profiles pa = ra.profiles(), pb = rb.profiles();
  ASSERT_EQ(pa.windows.size(), pb.windows.size());
  for (std::size_t i = 0; i < pa.windows.size(); ++i) ASSERT_EQ(pa.windows[i], pb.windows[i]) << "profile " << i;
  for (std::uint64_t k = 0; k < la.snapshots; ++k) {
    const Snapshot x = ra.snapshot(k), y = rb.snapshot(k);
    ASSERT_EQ(x.t, y.t);
    ASSERT_EQ(x.r, y.r) << "snapshot " << k;
    ASSERT_EQ(x.v, y.v) << "snapshot " << k;
  }
  EXPECT_EQ(ra.header().t_end, rb.header().t_end);
}

}  // namespace shearcell::testing
