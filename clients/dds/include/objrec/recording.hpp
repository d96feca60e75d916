// Recordings of point clouds (objrec-record writes them, objrec-replay and the tests read them): a simple,
// documented, length-prefixed binary file, one record per cloud, in the order received.
//
// File:   "OBJRREC1" (8 bytes), then records until the end of the file.
// Record (all integers little-endian):
//   u32 record_bytes                   bytes of the record after this field (so a reader can skip or stop cleanly)
//   i64 received_ns                    wall clock (system_clock, ns since the epoch) when the recorder took it
//   i32 stamp_sec, u32 stamp_nanosec   the message header's stamp
//   str frame_id, str topic            str = u32 length + bytes (no NUL)
//   u32 height, u32 width, u32 point_step, u32 row_step, u8 is_dense
//   u32 field_count, then per field: str name, u32 offset, u8 datatype, u32 count
//   u64 data_bytes + data              the PointCloud2 data exactly as received (little-endian only)
// A truncated last record (a recorder killed mid-write) is reported by the reader and ignored.
#pragma once

#include "objrec/cloud_io.hpp"

#include <cstdint>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

namespace objrec {

struct RecordedCloud {
  std::int64_t received_ns = 0;
  std::int32_t stamp_sec = 0;
  std::uint32_t stamp_nanosec = 0;
  std::string topic;
  PointCloud2Buffer cloud;  ///< frame_id is the header's
};

class RecordingWriter {
 public:
  /// Creates (truncates) `path`. Throws Error(Io) when it cannot be written.
  explicit RecordingWriter(const std::string& path);
  /// Appends one record and flushes it, so a killed recorder loses at most the record being written.
  void write(const RecordedCloud& r);
  std::size_t count() const { return count_; }

 private:
  std::string path_;
  std::ofstream out_;
  std::size_t count_ = 0;
};

class RecordingReader {
 public:
  /// Opens `path`. Throws Error(NotFound) for a missing file, Error(InvalidInput) for a file that is not a
  /// recording.
  explicit RecordingReader(const std::string& path);
  /// The next record, or nullopt at the end. Throws Error(InvalidInput) for a corrupt record; a truncated last
  /// record ends the recording (truncated() is then true).
  std::optional<RecordedCloud> next();
  bool truncated() const { return truncated_; }

 private:
  std::string path_;
  std::ifstream in_;
  bool truncated_ = false;
};

}  // namespace objrec
