// Checkpoint files: round trip, atomic save, the newest K kept, leftover .tmp files ignored, and
// truncated, corrupted, foreign or future-version checkpoints skipped in favour of older ones.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "checkpoints/checkpoint_file.hpp"
#include "checkpoints/h5.hpp"
#include "core/error.hpp"
#include "tests/support/scratch.hpp"

namespace fs = std::filesystem;
using namespace shearcell;

namespace {

fs::path test_dir() { return shearcell::testing::per_test_dir("shearcell_test_checkpoint_io"); }

template <class F> std::string file_error(F&& f) {
  try {
    f();
  } catch (const FileError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a FileError";
  return {};
}

// A payload shaped like the engine's, with values that depend on `seq`.
CheckpointData sample(std::uint64_t seq, std::size_t n = 500) {
  CheckpointData d;
  d.t = 1.25 * static_cast<double>(seq);
  d.config = "[run]\nseed = 3\n\n[cell]\ngeometry = couette\n";
  d.run_lengths = {1000 * seq, 10 * seq, seq, 2 * seq, seq / 2};
  std::vector<double> r(3 * n), v(3 * n), local_t(n);
  for (std::size_t i = 0; i < 3 * n; ++i) {
    r[i] = 0.001 * static_cast<double>(i) + static_cast<double>(seq);
    v[i] = -0.5 * static_cast<double>(i);
  }
  for (std::size_t i = 0; i < n; ++i) local_t[i] = d.t - 1e-6 * static_cast<double>(i);
  d.f64["r"] = r;
  d.f64["v"] = v;
  d.f64["local_t"] = local_t;
  d.f64["empty"] = {};
  d.i64["counters"] = {static_cast<std::int64_t>(seq), -1, 0, std::int64_t{1} << 62};
  d.u64["rng"] = {0xdeadbeefcafebabeULL * seq, ~std::uint64_t{0}, 0};
  d.strings["rng_text"] = std::string(7000, 'r') + std::to_string(seq);
  d.strings["scheduler"] = "calendar";
  return d;
}

// Flips bytes inside the stored values of `needle` (a run of doubles that occurs once in the file).
void corrupt_values(const fs::path& p, const std::vector<double>& needle) {
  std::ifstream in(p, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  const std::string pattern(reinterpret_cast<const char*>(needle.data()), needle.size() * sizeof(double));
  const std::size_t at = bytes.find(pattern);
  ASSERT_NE(at, std::string::npos) << "payload bytes not found in " << p;
  for (std::size_t k = 0; k < 8; ++k) bytes[at + pattern.size() / 2 + k] ^= static_cast<char>(0x5a);
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::vector<std::uint64_t> seqs(const std::vector<CheckpointEntry>& entries) {
  std::vector<std::uint64_t> s;
  for (const auto& e : entries) s.push_back(e.seq);
  return s;
}

}  // namespace

TEST(CheckpointIo, RoundTrip) {
  const fs::path p = test_dir() / "c.h5";
  const CheckpointData d = sample(7);
  write_checkpoint_file(p, d);
  const CheckpointData back = read_checkpoint_file(p);
  EXPECT_EQ(back, d);
  const h5::File f = h5::File::open_read(p);
  EXPECT_EQ(f.root().attr_int("format_version"), 2);
  EXPECT_EQ(f.root().attr_uint64("checksum"), checkpoint_checksum(d));
  EXPECT_EQ(f.root().attr_string("kind"), "shearcell checkpoint");
  EXPECT_EQ(f.group("run_lengths").attr_uint64("walls"), 7000u);
}

TEST(CheckpointIo, ChecksumCoversEveryPart) {
  const CheckpointData d = sample(2);
  const std::uint64_t h = checkpoint_checksum(d);
  auto changed = [&](auto mutate) {
    CheckpointData c = d;
    mutate(c);
    return checkpoint_checksum(c) != h;
  };
  EXPECT_TRUE(changed([](CheckpointData& c) { c.t += 1e-12; }));
  EXPECT_TRUE(changed([](CheckpointData& c) { c.config += " "; }));
  EXPECT_TRUE(changed([](CheckpointData& c) { c.run_lengths.snapshots += 1; }));
  EXPECT_TRUE(changed([](CheckpointData& c) { c.f64["r"][100] = -c.f64["r"][100]; }));
  EXPECT_TRUE(changed([](CheckpointData& c) { c.f64["empty2"] = {}; }));
  EXPECT_TRUE(changed([](CheckpointData& c) { c.i64["counters"][1] = 1; }));
  EXPECT_TRUE(changed([](CheckpointData& c) { c.u64["rng"].push_back(0); }));
  EXPECT_TRUE(changed([](CheckpointData& c) { c.strings["scheduler"] = "heap"; }));
  EXPECT_FALSE(changed([](CheckpointData&) {}));
}

TEST(CheckpointIo, SaveKeepsTheNewestK) {
  const fs::path dir = test_dir();
  CheckpointStore store(dir, 3);
  EXPECT_TRUE(store.list().empty());
  for (std::uint64_t k = 1; k <= 5; ++k) {
    const CheckpointEntry e = store.save(sample(k));
    EXPECT_EQ(e.seq, k);
    EXPECT_EQ(e.path, dir / "checkpoints" / ("ckpt-00000" + std::to_string(k) + ".h5"));
  }
  EXPECT_EQ(seqs(store.list()), (std::vector<std::uint64_t>{5, 4, 3}));
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(store.dir())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 3u);  // nothing else left behind
  const LoadedCheckpoint l = store.load_newest_valid();
  EXPECT_EQ(l.entry.seq, 5u);
  EXPECT_TRUE(l.skipped.empty());
  EXPECT_EQ(l.data, sample(5));
}

TEST(CheckpointIo, LeftoverTmpIsIgnoredAndCleanedUp) {
  const fs::path dir = test_dir();
  CheckpointStore store(dir, 2);
  store.save(sample(1));
  store.save(sample(2));
  // A save killed before its rename: a half-written .tmp of the next sequence number.
  const fs::path tmp = store.dir() / "ckpt-000003.h5.tmp";
  fs::copy_file(store.dir() / "ckpt-000002.h5", tmp);
  fs::resize_file(tmp, fs::file_size(tmp) / 3);
  EXPECT_EQ(seqs(store.list()), (std::vector<std::uint64_t>{2, 1}));
  const LoadedCheckpoint l = store.load_newest_valid();
  EXPECT_EQ(l.entry.seq, 2u);
  EXPECT_TRUE(l.skipped.empty());
  EXPECT_EQ(store.save(sample(3)).seq, 3u);
  EXPECT_FALSE(fs::exists(tmp));
  EXPECT_EQ(read_checkpoint_file(store.dir() / "ckpt-000003.h5"), sample(3));
}

TEST(CheckpointIo, CorruptedPayloadIsDetectedAndTheOlderOneUsed) {
  const fs::path dir = test_dir();
  CheckpointStore store(dir, 3);
  store.save(sample(1));
  const CheckpointEntry newest = store.save(sample(2));
  corrupt_values(newest.path, sample(2).f64.at("r"));
  const std::string msg = file_error([&] { (void)read_checkpoint_file(newest.path); });
  EXPECT_EQ(msg.rfind(newest.path.string() + ": checksum mismatch (stored 0x", 0), 0u) << msg;
  EXPECT_NE(msg.find("): file corrupted"), std::string::npos) << msg;
  const LoadedCheckpoint l = store.load_newest_valid();
  EXPECT_EQ(l.entry.seq, 1u);
  EXPECT_EQ(l.data, sample(1));
  ASSERT_EQ(l.skipped.size(), 1u);
  EXPECT_EQ(l.skipped[0].path, newest.path);
  EXPECT_EQ(l.skipped[0].reason, msg);
}

TEST(CheckpointIo, TruncatedForeignAndFutureCheckpointsAreSkipped) {
  const fs::path dir = test_dir();
  CheckpointStore store(dir, 10);
  for (std::uint64_t k = 1; k <= 4; ++k) store.save(sample(k, 20000));
  // 4: truncated to half; 3: a text file; 2: from a newer program.
  fs::resize_file(store.dir() / "ckpt-000004.h5", fs::file_size(store.dir() / "ckpt-000004.h5") / 2);
  std::ofstream(store.dir() / "ckpt-000003.h5", std::ios::trunc) << "not a checkpoint\n";
  {
    h5::File f = h5::File::open_write(store.dir() / "ckpt-000002.h5");
    f.root().set_attr("format_version", 3);
    f.close();
  }
  const LoadedCheckpoint l = store.load_newest_valid();
  EXPECT_EQ(l.entry.seq, 1u);
  EXPECT_EQ(l.data, sample(1, 20000));
  ASSERT_EQ(l.skipped.size(), 3u);
  for (const auto& s : l.skipped) EXPECT_EQ(s.reason.find('\n'), std::string::npos) << s.reason;
  EXPECT_EQ(l.skipped[0].reason.rfind((store.dir() / "ckpt-000004.h5").string() + ": cannot open (file truncated", 0),
            0u)
      << l.skipped[0].reason;
  EXPECT_EQ(l.skipped[1].reason, (store.dir() / "ckpt-000003.h5").string() + ": not an HDF5 file");
  EXPECT_EQ(l.skipped[2].reason, (store.dir() / "ckpt-000002.h5").string() +
                                     ": checkpoint format version 3 is newer than this program supports (2)");
}

TEST(CheckpointIo, NoValidCheckpointIsAnError) {
  const fs::path dir = test_dir();
  CheckpointStore store(dir, 3);
  EXPECT_EQ(file_error([&] { (void)store.load_newest_valid(); }),
            (dir / "checkpoints").string() + ": no checkpoint to resume from (the directory is missing)");
  store.save(sample(1));
  std::ofstream(store.dir() / "ckpt-000001.h5", std::ios::trunc) << "x";
  const std::string msg = file_error([&] { (void)store.load_newest_valid(); });
  EXPECT_EQ(msg, (dir / "checkpoints").string() + ": no valid checkpoint (ckpt-000001.h5: not an HDF5 file)");
}

TEST(CheckpointIo, OtherHdf5FilesAreNotCheckpoints) {
  const fs::path p = test_dir() / "x.h5";
  {
    h5::File f = h5::File::create(p);
    f.root().set_attr("format_version", 1);
    f.close();
  }
  EXPECT_EQ(file_error([&] { (void)read_checkpoint_file(p); }), p.string() + ": not a shearcell checkpoint");
}

TEST(CheckpointIo, BadNamesAndKeepAreRefused) {
  const fs::path dir = test_dir();
  CheckpointData d;
  d.f64["a/b"] = {1};
  EXPECT_THROW(write_checkpoint_file(dir / "c.h5", d), std::invalid_argument);
  CheckpointData e;
  e.strings[""] = "x";
  EXPECT_THROW(write_checkpoint_file(dir / "c.h5", e), std::invalid_argument);
  EXPECT_THROW(CheckpointStore(dir, 0), std::invalid_argument);
}

// A child saving checkpoints without pause is killed at different moments: whatever it leaves,
// the newest complete checkpoint always loads (the rename is atomic), with nothing skipped.
TEST(CheckpointIo, SaveKilledAtAnyMomentLeavesALoadableCheckpoint) {
  const fs::path dir = test_dir();
  for (int round = 0; round < 5; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const fs::path run = dir / ("run" + std::to_string(round));
    CheckpointStore store(run, 2);
    store.save(sample(1));
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      try {
        CheckpointStore s(run, 2);
        for (std::uint64_t k = 2;; ++k) s.save(sample(k, 50000));
      } catch (...) {
        _exit(2);
      }
    }
    usleep(static_cast<useconds_t>(20000 + 17000 * round));
    kill(child, SIGKILL);
    int status = 0;
    waitpid(child, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the saver exited by itself, status " << status;
    const LoadedCheckpoint l = store.load_newest_valid();
    EXPECT_TRUE(l.skipped.empty()) << l.skipped.front().reason;
    EXPECT_EQ(l.data, l.entry.seq == 1 ? sample(1) : sample(l.entry.seq, 50000));
  }
}
