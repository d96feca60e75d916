#include "objrec/recording.hpp"

#include "objrec/error.hpp"

#include <cstring>
#include <filesystem>
#include <vector>

namespace objrec {

namespace {

constexpr char kMagic[8] = {'O', 'B', 'J', 'R', 'R', 'E', 'C', '1'};
constexpr std::uint32_t kMaxRecordBytes = 0xFFFFFFF0u;

// Little-endian encoding, whatever the host (x86 and arm64 are little-endian anyway).
class Out {
 public:
  template <class T>
  void num(T v) {
    for (std::size_t i = 0; i < sizeof(T); ++i) bytes.push_back(std::uint8_t((std::uint64_t(v) >> (8 * i)) & 0xff));
  }
  void str(const std::string& s) {
    num(std::uint32_t(s.size()));
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  std::vector<std::uint8_t> bytes;
};

class In {
 public:
  In(const std::vector<std::uint8_t>& b, const std::string& where) : b_(b), where_(where) {}
  template <class T>
  T num() {
    need(sizeof(T));
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v |= std::uint64_t(b_[pos_ + i]) << (8 * i);
    pos_ += sizeof(T);
    return T(v);
  }
  std::string str() {
    const auto n = num<std::uint32_t>();
    need(n);
    std::string s(reinterpret_cast<const char*>(b_.data() + pos_), n);
    pos_ += n;
    return s;
  }
  const std::uint8_t* take(std::size_t n) {
    need(n);
    const std::uint8_t* p = b_.data() + pos_;
    pos_ += n;
    return p;
  }

 private:
  void need(std::size_t n) const {
    // n - not pos_ + n - is compared, so a length near 2^64 cannot wrap around and pass.
    if (n > b_.size() - pos_) throw Error(ErrorCode::InvalidInput, where_ + ": record is shorter than its fields say");
  }
  const std::vector<std::uint8_t>& b_;
  std::string where_;
  std::size_t pos_ = 0;
};

}  // namespace

RecordingWriter::RecordingWriter(const std::string& path) : path_(path) {
  out_.open(path, std::ios::binary | std::ios::trunc);
  if (!out_) throw Error(ErrorCode::Io, "cannot write the recording '" + path + "'");
  out_.write(kMagic, sizeof kMagic);
  out_.flush();
}

void RecordingWriter::write(const RecordedCloud& r) {
  Out o;
  o.num(std::int64_t(r.received_ns));
  o.num(std::int32_t(r.stamp_sec));
  o.num(std::uint32_t(r.stamp_nanosec));
  o.str(r.cloud.frame_id);
  o.str(r.topic);
  o.num(r.cloud.height);
  o.num(r.cloud.width);
  o.num(r.cloud.point_step);
  o.num(r.cloud.row_step);
  o.num(std::uint8_t(r.cloud.is_dense ? 1 : 0));
  o.num(std::uint32_t(r.cloud.fields.size()));
  for (const auto& f : r.cloud.fields) {
    o.str(f.name);
    o.num(f.offset);
    o.num(f.datatype);
    o.num(f.count);
  }
  o.num(std::uint64_t(r.cloud.data.size()));
  if (o.bytes.size() + r.cloud.data.size() > kMaxRecordBytes)
    throw Error(ErrorCode::InvalidInput, "a cloud of " + std::to_string(r.cloud.data.size()) + " bytes is too large to record");
  Out len;
  len.num(std::uint32_t(o.bytes.size() + r.cloud.data.size()));
  out_.write(reinterpret_cast<const char*>(len.bytes.data()), std::streamsize(len.bytes.size()));
  out_.write(reinterpret_cast<const char*>(o.bytes.data()), std::streamsize(o.bytes.size()));
  out_.write(reinterpret_cast<const char*>(r.cloud.data.data()), std::streamsize(r.cloud.data.size()));
  out_.flush();
  if (!out_) throw Error(ErrorCode::Io, "writing the recording '" + path_ + "' failed");
  ++count_;
}

RecordingReader::RecordingReader(const std::string& path) : path_(path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(ErrorCode::NotFound, "recording '" + path + "' does not exist");
  in_.open(path, std::ios::binary);
  if (!in_) throw Error(ErrorCode::Io, "cannot read the recording '" + path + "'");
  char magic[sizeof kMagic] = {0};
  in_.read(magic, sizeof magic);
  if (in_.gcount() != std::streamsize(sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0)
    throw Error(ErrorCode::InvalidInput, "'" + path + "' is not an objrec recording (it does not start with OBJRREC1)");
}

std::optional<RecordedCloud> RecordingReader::next() {
  if (truncated_) return std::nullopt;
  unsigned char len_bytes[4];
  in_.read(reinterpret_cast<char*>(len_bytes), 4);
  if (in_.gcount() == 0) return std::nullopt;  // a clean end
  if (in_.gcount() != 4) {
    truncated_ = true;
    return std::nullopt;
  }
  const std::uint32_t n = std::uint32_t(len_bytes[0]) | std::uint32_t(len_bytes[1]) << 8 |
                          std::uint32_t(len_bytes[2]) << 16 | std::uint32_t(len_bytes[3]) << 24;
  // A record longer than the rest of the file is a truncated last record: say so before allocating n bytes
  // (a corrupt length could ask for 4 GB).
  const std::streamoff here = in_.tellg();
  in_.seekg(0, std::ios::end);
  const std::streamoff left = in_.tellg() - here;
  in_.seekg(here);
  if (here < 0 || left < std::streamoff(n)) {
    truncated_ = true;
    return std::nullopt;
  }
  std::vector<std::uint8_t> b(n);
  in_.read(reinterpret_cast<char*>(b.data()), std::streamsize(n));
  if (in_.gcount() != std::streamsize(n)) {
    truncated_ = true;
    return std::nullopt;
  }
  In in(b, "recording '" + path_ + "'");
  RecordedCloud r;
  r.received_ns = in.num<std::int64_t>();
  r.stamp_sec = in.num<std::int32_t>();
  r.stamp_nanosec = in.num<std::uint32_t>();
  r.cloud.frame_id = in.str();
  r.topic = in.str();
  r.cloud.height = in.num<std::uint32_t>();
  r.cloud.width = in.num<std::uint32_t>();
  r.cloud.point_step = in.num<std::uint32_t>();
  r.cloud.row_step = in.num<std::uint32_t>();
  r.cloud.is_dense = in.num<std::uint8_t>() != 0;
  const auto fields = in.num<std::uint32_t>();
  for (std::uint32_t i = 0; i < fields; ++i) {
    PointFieldDesc f;
    f.name = in.str();
    f.offset = in.num<std::uint32_t>();
    f.datatype = in.num<std::uint8_t>();
    f.count = in.num<std::uint32_t>();
    r.cloud.fields.push_back(std::move(f));
  }
  const auto data = in.num<std::uint64_t>();
  const std::uint8_t* p = in.take(std::size_t(data));
  r.cloud.data.assign(p, p + data);
  return r;
}

}  // namespace objrec
