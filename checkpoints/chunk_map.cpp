#include "checkpoints/chunk_map.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include "checkpoints/h5.hpp"
#include "core/error.hpp"
#include "core/fnv.hpp"

namespace shearcell {

namespace {

constexpr char kMagic[8] = {'S', 'H', 'C', 'M', 'A', 'P', '0', '1'};
constexpr char kEnd[8] = {'S', 'H', 'C', 'M', 'E', 'N', 'D', '1'};

std::uint64_t fnv1a(const unsigned char* p, std::size_t n) { return shearcell::fnv1a(fnv1a_seed, p, n); }

void put(std::vector<unsigned char>& out, std::uint64_t v) {
  for (int b = 0; b < 8; ++b) out.push_back(static_cast<unsigned char>(v >> (8 * b)));
}

// Reads little-endian u64s from a record body; false past its end.
struct Cursor {
  const unsigned char* p;
  std::size_t n, at = 0;
  bool u64(std::uint64_t& v) {
    if (at + 8 > n) return false;
    v = 0;
    for (int b = 0; b < 8; ++b) v |= static_cast<std::uint64_t>(p[at + b]) << (8 * b);
    at += 8;
    return true;
  }
};

constexpr std::uint64_t RunLengths::*kLengths[] = {&RunLengths::walls, &RunLengths::series, &RunLengths::controller,
                                                   &RunLengths::profiles, &RunLengths::snapshots};

}  // namespace

std::filesystem::path chunk_map_path(const std::filesystem::path& run_file) {
  return std::filesystem::path(run_file.string() + ".chunks");
}

std::uint64_t rows_of(const ChunkMapDataset& d, const RunLengths& l) {
  switch (d.table) {
    case ChunkTable::walls: return l.walls;
    case ChunkTable::series: return l.series;
    case ChunkTable::controller: return l.controller;
    case ChunkTable::profiles: return l.profiles;
    case ChunkTable::snapshots: return l.snapshots;
    case ChunkTable::fixed: return d.fixed_rows;
  }
  return 0;
}

std::optional<ChunkMap> read_chunk_map(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  const std::vector<unsigned char> all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ChunkMap map;
  std::size_t pos = 0;
  bool schema = true;
  while (pos + 16 <= all.size() && std::memcmp(all.data() + pos, kMagic, 8) == 0) {
    Cursor head{all.data() + pos + 8, 8};
    std::uint64_t body = 0;
    head.u64(body);
    if (body > all.size() || pos + 16 + body + 16 > all.size()) break;
    const unsigned char* b = all.data() + pos + 16;
    Cursor tail{b + body, 16};
    std::uint64_t sum = 0;
    tail.u64(sum);
    if (sum != fnv1a(b, body) || std::memcmp(b + body + 8, kEnd, 8) != 0) break;
    Cursor c{b, static_cast<std::size_t>(body)};
    std::uint64_t count = 0;
    if (schema) {
      if (!c.u64(count) || count > body) return std::nullopt;
      for (std::uint64_t k = 0; k < count; ++k) {
        ChunkMapDataset d;
        std::uint64_t len = 0, table = 0;
        if (!c.u64(len) || c.at + len > c.n) return std::nullopt;
        d.path.assign(reinterpret_cast<const char*>(b + c.at), len);
        c.at += len;
        if (!c.u64(d.chunk_rows) || !c.u64(table) || !c.u64(d.fixed_rows) || table > 5) return std::nullopt;
        d.table = static_cast<ChunkTable>(table);
        map.datasets.push_back(std::move(d));
      }
      schema = false;
    } else {
      ChunkFlush f;
      bool ok = true;
      for (auto m : kLengths) ok = ok && c.u64(f.lengths.*m);
      if (!ok || !c.u64(count) || count > body / 40) break;
      f.entries.resize(count);
      for (ChunkEntry& e : f.entries)
        ok = ok && c.u64(e.dataset) && c.u64(e.chunk) && c.u64(e.address) && c.u64(e.size) && c.u64(e.filter_mask) &&
             e.dataset < map.datasets.size();
      if (!ok) break;
      f.end = pos + 16 + body + 16;
      map.flushes.push_back(std::move(f));
    }
    pos += 16 + body + 16;
  }
  if (schema) return std::nullopt;
  return map;
}

std::optional<std::vector<std::vector<ChunkEntry>>> chunks_at(const ChunkMap& map, const RunLengths& l) {
  std::size_t last = map.flushes.size();
  for (std::size_t k = 0; k < map.flushes.size(); ++k)
    if (map.flushes[k].lengths == l) last = k;
  if (last == map.flushes.size()) return std::nullopt;
  std::vector<std::vector<ChunkEntry>> out(map.datasets.size());
  for (std::size_t k = 0; k <= last; ++k)
    for (const ChunkEntry& e : map.flushes[k].entries) {
      auto& chunks = out[e.dataset];
      if (e.chunk >= (std::uint64_t{1} << 40)) continue;  // not a chunk index a run file reaches
      if (chunks.size() <= e.chunk) chunks.resize(e.chunk + 1);
      chunks[e.chunk] = e;
    }
  return out;
}

// ----------------------------------------------------------------------------------- writer

ChunkMapWriter ChunkMapWriter::create(const std::filesystem::path& path, const std::vector<ChunkMapDataset>& schema) {
  ChunkMapWriter w;
  w.path_ = path;
  w.fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (w.fd_ < 0) throw FileError(path.string() + ": cannot create the chunk map (" + std::strerror(errno) + ")");
  std::vector<unsigned char> body;
  put(body, schema.size());
  for (const ChunkMapDataset& d : schema) {
    put(body, d.path.size());
    body.insert(body.end(), d.path.begin(), d.path.end());
    put(body, d.chunk_rows);
    put(body, static_cast<std::uint64_t>(d.table));
    put(body, d.fixed_rows);
  }
  w.write_record(body);
  return w;
}

ChunkMapWriter ChunkMapWriter::reopen(const std::filesystem::path& path, std::uint64_t end) {
  ChunkMapWriter w;
  w.path_ = path;
  w.fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (w.fd_ < 0 || ::ftruncate(w.fd_, static_cast<off_t>(end)) != 0)
    throw FileError(path.string() + ": cannot reopen the chunk map (" + std::strerror(errno) + ")");
  w.size_ = end;
  return w;
}

ChunkMapWriter::ChunkMapWriter(ChunkMapWriter&& o) noexcept : path_(std::move(o.path_)), fd_(o.fd_), size_(o.size_) {
  o.fd_ = -1;
}

ChunkMapWriter& ChunkMapWriter::operator=(ChunkMapWriter&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(o.path_);
    fd_ = o.fd_;
    size_ = o.size_;
    o.fd_ = -1;
  }
  return *this;
}

ChunkMapWriter::~ChunkMapWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void ChunkMapWriter::append(const RunLengths& lengths, const std::vector<ChunkEntry>& entries) {
  std::vector<unsigned char> body;
  body.reserve(56 + 40 * entries.size());
  for (auto m : kLengths) put(body, lengths.*m);
  put(body, entries.size());
  for (const ChunkEntry& e : entries) {
    put(body, e.dataset);
    put(body, e.chunk);
    put(body, e.address);
    put(body, e.size);
    put(body, e.filter_mask);
  }
  write_record(body);
}

void ChunkMapWriter::write_record(const std::vector<unsigned char>& body) {
  if (fd_ < 0) return;
  std::vector<unsigned char> rec(kMagic, kMagic + 8);
  put(rec, body.size());
  rec.insert(rec.end(), body.begin(), body.end());
  put(rec, fnv1a(body.data(), body.size()));
  rec.insert(rec.end(), kEnd, kEnd + 8);
  std::size_t done = 0;
  while (done < rec.size()) {
    const ssize_t w = ::pwrite(fd_, rec.data() + done, rec.size() - done, static_cast<off_t>(size_ + done));
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const int err = w < 0 ? errno : EIO;
      [[maybe_unused]] const int r = ::ftruncate(fd_, static_cast<off_t>(size_));  // the map ends at the record before
      throw FileError(path_.string() + ": cannot write the chunk map (" + std::strerror(err) + ")");
    }
    done += static_cast<std::size_t>(w);
  }
  if (!h5::fsync_disabled() && ::fdatasync(fd_) != 0)
    throw FileError(path_.string() + ": cannot sync the chunk map (" + std::strerror(errno) + ")");
  size_ += rec.size();
}

}  // namespace shearcell
