// Cloud file and buffer conversions. This is the only place that knows the PointCloud2 byte layout.
#include "objrec/cloud_io.hpp"

#include "objrec/error.hpp"

#include <pcl/PCLPointCloud2.h>
#include "pcl_quiet.hpp"
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace objrec {

namespace {

std::size_t typeSize(std::uint8_t datatype) {
  switch (static_cast<PointFieldType>(datatype)) {
    case PointFieldType::Int8: case PointFieldType::Uint8: return 1;
    case PointFieldType::Int16: case PointFieldType::Uint16: return 2;
    case PointFieldType::Int32: case PointFieldType::Uint32: case PointFieldType::Float32: return 4;
    case PointFieldType::Float64: return 8;
  }
  return 0;
}

// Reads one scalar of `datatype` at `p` as double, swapping bytes for big-endian data.
double readScalar(const std::uint8_t* p, std::uint8_t datatype, bool swap) {
  std::uint8_t buf[8];
  const std::size_t n = typeSize(datatype);
  std::memcpy(buf, p, n);
  if (swap) std::reverse(buf, buf + n);
  switch (static_cast<PointFieldType>(datatype)) {
    case PointFieldType::Int8: { std::int8_t v; std::memcpy(&v, buf, 1); return v; }
    case PointFieldType::Uint8: return buf[0];
    case PointFieldType::Int16: { std::int16_t v; std::memcpy(&v, buf, 2); return v; }
    case PointFieldType::Uint16: { std::uint16_t v; std::memcpy(&v, buf, 2); return v; }
    case PointFieldType::Int32: { std::int32_t v; std::memcpy(&v, buf, 4); return v; }
    case PointFieldType::Uint32: { std::uint32_t v; std::memcpy(&v, buf, 4); return v; }
    case PointFieldType::Float32: { float v; std::memcpy(&v, buf, 4); return v; }
    case PointFieldType::Float64: { double v; std::memcpy(&v, buf, 8); return v; }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

std::string fieldList(const std::vector<PointFieldDesc>& fields) {
  std::string s;
  for (const auto& f : fields) s += (s.empty() ? "" : ", ") + f.name;
  return s.empty() ? "(none)" : s;
}

const PointFieldDesc* findField(const std::vector<PointFieldDesc>& fields, std::initializer_list<const char*> names) {
  for (const char* name : names)
    for (const auto& f : fields)
      if (f.name == name) return &f;
  return nullptr;
}

void checkField(const PointFieldDesc& f, std::uint32_t point_step) {
  const std::size_t size = typeSize(f.datatype);
  if (size == 0)
    throw Error(ErrorCode::InvalidInput, "field '" + f.name + "' has unknown datatype " + std::to_string(f.datatype) +
                                             " (expected 1..8, as in sensor_msgs/PointField)");
  const std::size_t end = f.offset + size * std::max<std::uint32_t>(f.count, 1);
  if (end > point_step)
    throw Error(ErrorCode::InvalidInput, "field '" + f.name + "' (offset " + std::to_string(f.offset) + ", " +
                                             std::to_string(size * std::max<std::uint32_t>(f.count, 1)) +
                                             " bytes) does not fit in point_step " + std::to_string(point_step));
}

PointCloud2View viewOf(const pcl::PCLPointCloud2& blob) {
  PointCloud2View v;
  v.height = blob.height;
  v.width = blob.width;
  for (const auto& f : blob.fields) v.fields.push_back({f.name, f.offset, f.datatype, f.count});
  v.is_bigendian = blob.is_bigendian;
  v.point_step = blob.point_step;
  v.row_step = blob.row_step;
  v.data = blob.data.data();
  v.data_size = blob.data.size();
  return v;
}

std::string extensionOf(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}


std::size_t fileSize(const std::string& path) {
  std::error_code ec;
  const auto n = std::filesystem::file_size(path, ec);
  return ec ? 0 : std::size_t(n);
}

// A PCD header as objrec validated it: PCL is given only this text and then the body, never the file.
struct PcdHeader {
  std::string text;             // the header's keyword lines up to and including DATA (comments dropped)
  std::string data;             // "ascii", "binary" or "binary_compressed"
  std::size_t body_offset = 0;  // where the body starts in the file
  std::size_t body_bytes = 0;   // binary: exactly the body's size; ascii: 0 (read up to the end)
};

// PCL's readers trust their input (a text file named .pcd crashed PCDReader here), so the header is checked
// first: every keyword present and consistent, the size within `limits`, and the payload long enough for what
// the header promises -- PCL allocates the whole cloud from the header before it reads a byte of data.
// PCL's own header parser does not stop at DATA: it reads on into the body while lines look like keywords, so
// binary data starting with "COLUMNS" (v0.5's FIELDS) redefined the fields (a 100 TB allocation found by the
// fuzzer). Hence the validated text is returned, and loadPcd hands PCL that and the body separately.
PcdHeader readPcdHeader(const std::string& path, const InputLimits& limits) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::Io, "cannot open '" + path + "'");
  std::vector<std::string> fields, sizes, types, counts;
  long long width = -1, height = -1, points = -1;
  PcdHeader header;
  std::string& data = header.data;
  std::string line;
  std::size_t header_bytes = 0;
  while (header_bytes < 65536 && std::getline(in, line)) {
    header_bytes += line.size() + (in.eof() ? 0 : 1);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    // The header is text: a control byte (a NUL in a comment line too) means it is not a PCD header.
    for (const char c : line)
      if (static_cast<unsigned char>(c) < 0x20 && c != '\t')
        throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "': control byte " +
                                                 std::to_string(int(static_cast<unsigned char>(c))) +
                                                 " in the header: not a PCD header");
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string key;
    ss >> key;
    std::vector<std::string> values;
    for (std::string v; ss >> v;) values.push_back(v);
    const auto number = [&](const char* what) {
      try {
        if (values.size() != 1) throw std::invalid_argument(what);
        std::size_t used = 0;
        const long long v = std::stoll(values[0], &used);
        if (used != values[0].size() || v < 0) throw std::invalid_argument(what);
        // Bounded here so that WIDTH x HEIGHT cannot overflow below.
        if (std::uint64_t(v) > limits.max_points)
          throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "': " + what + " " + values[0] +
                                                   " is more than the limit of " + std::to_string(limits.max_points) + " points");
        return v;
      } catch (const Error&) {
        throw;
      } catch (const std::exception&) {
        throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "': bad " + what + " line '" + line + "'");
      }
    };
    header.text += line + "\n";
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS") fields = values;
    else if (key == "SIZE") sizes = values;
    else if (key == "TYPE") types = values;
    else if (key == "COUNT") counts = values;
    else if (key == "WIDTH") width = number("WIDTH");
    else if (key == "HEIGHT") height = number("HEIGHT");
    else if (key == "POINTS") points = number("POINTS");
    else if (key == "DATA") { data = values.empty() ? "" : values[0]; break; }
    else throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "': unexpected header line '" + line.substr(0, 60) + "': not a PCD file");
  }
  if (data.empty()) throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "' has no DATA line: not a PCD file");
  if (fields.empty() || sizes.size() != fields.size() || types.size() != fields.size() ||
      (!counts.empty() && counts.size() != fields.size()))
    throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "': FIELDS, SIZE, TYPE and COUNT do not match");
  if (width < 0 || height < 0) throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "': WIDTH or HEIGHT missing");
  if (points < 0) points = width * height;
  if (points != width * height)
    throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "': POINTS " + std::to_string(points) + " is not WIDTH x HEIGHT");
  if (std::uint64_t(points) > limits.max_points)
    throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "': WIDTH x HEIGHT = " + std::to_string(points) +
                                             " points, more than the limit of " + std::to_string(limits.max_points));
  std::size_t point_bytes = 0, point_values = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const std::string& sz = sizes[i];
    const std::string& ty = types[i];
    // PCL knows F only as float (4) and double (8); other sizes leave a field PCL cannot type.
    const bool valid_size = ty == "F" ? (sz == "4" || sz == "8") : (sz == "1" || sz == "2" || sz == "4" || sz == "8");
    if (!valid_size || !(ty == "F" || ty == "I" || ty == "U"))
      throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "': field '" + fields[i] + "' has SIZE " + sz + " TYPE " + ty);
    long long count = 1;
    if (!counts.empty()) {
      try { count = std::stoll(counts[i]); } catch (const std::exception&) { count = -1; }
    }
    if (count < 1 || count > 4096) throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "': bad COUNT for '" + fields[i] + "'");
    point_bytes += std::size_t(std::stoi(sz)) * std::size_t(count);
    point_values += std::size_t(count);
  }
  const std::size_t total = fileSize(path);
  const std::size_t payload = total > header_bytes ? total - header_bytes : 0;
  header.body_offset = header_bytes;
  if (data == "binary") {
    header.body_bytes = std::size_t(points) * point_bytes;
    if (payload < std::size_t(points) * point_bytes)
      throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "' is truncated: " + std::to_string(payload) + " bytes of data, " +
                                               std::to_string(std::size_t(points) * point_bytes) + " expected");
  } else if (data == "binary_compressed") {
    std::uint32_t sizes_le[2] = {0, 0};
    if (payload < 8 || !in.read(reinterpret_cast<char*>(sizes_le), 8))
      throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "' is truncated (no compressed block)");
    if (sizes_le[1] != std::size_t(points) * point_bytes || sizes_le[0] > payload - 8)
      throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "': compressed block sizes do not match the header");
    header.body_bytes = 8 + std::size_t(sizes_le[0]);
    // PCL allocates the uncompressed size before decompressing. LZF turns at most 3 bytes into 264 (a
    // back-reference), so a block that claims more than 88 times its size is corrupt.
    if (std::uint64_t(sizes_le[1]) > 88ull * sizes_le[0] + 64)
      throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "': compressed block of " + std::to_string(sizes_le[0]) +
                                               " bytes claims " + std::to_string(sizes_le[1]) + " bytes uncompressed, more than LZF can expand");
  } else if (data == "ascii") {
    // Each value takes at least one character: fewer bytes than values means the header lies about the size
    // (and PCL would allocate it all first).
    if (payload < std::size_t(points) * point_values)
      throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "' is truncated: " + std::to_string(payload) +
                                               " bytes of ascii data cannot hold " + std::to_string(points) + " points of " +
                                               std::to_string(point_values) + " values");
  } else {
    throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "': unknown DATA '" + data + "'");
  }
  return header;
}

// PCL parses only the validated header text (so it cannot read keywords past DATA) and then exactly the body
// that the header's sizes describe. Returns PCL's status (< 0: PCL refused the file).
int loadPcd(const std::string& path, const InputLimits& limits, pcl::PCLPointCloud2& blob, Eigen::Vector4f& origin,
            Eigen::Quaternionf& orientation) {
  const PcdHeader header = readPcdHeader(path, limits);
  pcl::PCDReader reader;
  std::istringstream text(header.text);
  int version = 0, data_type = -1;
  unsigned int data_idx = 0;
  if (reader.readHeader(text, blob, origin, orientation, version, data_type, data_idx) < 0) return -1;
  const int expected_type = header.data == "ascii" ? 0 : header.data == "binary" ? 1 : 2;
  if (data_type != expected_type)
    throw Error(ErrorCode::Internal, "PCD file '" + path + "': PCL read DATA as type " + std::to_string(data_type) +
                                         ", objrec as '" + header.data + "'");
  std::ifstream in(path, std::ios::binary);
  if (!in || !in.seekg(std::streamoff(header.body_offset))) throw Error(ErrorCode::Io, "cannot read '" + path + "'");
  if (data_type == 0) return reader.readBodyASCII(in, blob, version);
  // Never empty, so that data() is a valid pointer even for a cloud of no points.
  std::vector<unsigned char> body(std::max<std::size_t>(header.body_bytes, 1));
  if (!in.read(reinterpret_cast<char*>(body.data()), std::streamsize(header.body_bytes)))
    throw Error(ErrorCode::InvalidInput, "PCD file '" + path + "' is truncated: its body is shorter than " +
                                             std::to_string(header.body_bytes) + " bytes");
  return reader.readBodyBinary(body.data(), blob, version, data_type == 2, 0);
}

// The same for PLY: PCL's PLY reader has crashed on malformed headers (OSS-Fuzz) and, like the PCD reader,
// allocates the vertex element's size from the header.
void checkPlyHeader(const std::string& path, const InputLimits& limits) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::Io, "cannot open '" + path + "'");
  std::string line;
  std::getline(in, line);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "ply") throw Error(ErrorCode::InvalidInput, "PLY file '" + path + "' does not start with 'ply': not a PLY file");
  std::string format;
  long long vertices = -1;
  bool in_vertex = false, in_element = false, ended = false;
  std::size_t vertex_bytes = 0, vertex_props = 0, header_bytes = line.size() + 1;
  std::vector<std::pair<std::string, std::string>> vertex_properties;  // (type, name), in order
  // Every element's count and the fewest bytes (binary) or values (ascii) one of its items can take: PCL's reader
  // loops over every declared item, so a face element of 5e10 items without data kept it busy for minutes.
  struct Element {
    std::string name;
    long long count = 0;
    std::size_t min_bytes = 0, values = 0;
  };
  std::vector<Element> elements;
  const auto scalar = [](const std::string& t) -> std::size_t {
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
    if (t == "double" || t == "float64") return 8;
    return 0;
  };
  const auto bad = [&](const std::string& what) {
    throw Error(ErrorCode::InvalidInput, "PLY file '" + path + "': " + what + " in header line '" + line.substr(0, 60) + "'");
  };
  // The grammar is checked line by line, strictly: PCL's parser skips lines it does not know, which can leave a
  // property under the wrong element (a face list read as a vertex property tripped an assertion in PCL).
  while (header_bytes < 65536 && std::getline(in, line)) {
    header_bytes += line.size() + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ss(line);
    std::string key;
    ss >> key;
    std::vector<std::string> words;
    for (std::string w; ss >> w;) words.push_back(w);
    if (key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      if (!format.empty() || words.size() != 2 || words[1] != "1.0") bad("expected one 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
      format = words[0];
    } else if (key == "element") {
      long long n = -1;
      try {
        std::size_t used = 0;
        if (words.size() == 2) {
          n = std::stoll(words[1], &used);
          if (used != words[1].size()) n = -1;
        }
      } catch (const std::exception&) {
        n = -1;
      }
      if (words.size() != 2 || n < 0) bad("expected 'element <name> <count>'");
      elements.push_back({words[0].substr(0, 30), n, 0, 0});
      in_element = true;
      in_vertex = words[0] == "vertex";
      if (in_vertex) {
        if (vertices >= 0) bad("a second vertex element");
        vertices = n;
      }
    } else if (key == "property") {
      if (!in_element) bad("a property before any element");
      if (!words.empty() && words[0] == "list") {
        if (words.size() != 4 || !scalar(words[1]) || !scalar(words[2])) bad("expected 'property list <count type> <item type> <name>'");
        if (words[1] == "float" || words[1] == "float32" || words[1] == "double" || words[1] == "float64") bad("a list count must be an integer type");
        if (in_vertex) bad("a list property in the vertex element (objrec reads scalar vertex properties only)");
        elements.back().min_bytes += scalar(words[1]);  // an empty list holds its count only
        ++elements.back().values;
      } else {
        if (words.size() != 2) bad("expected 'property <type> <name>'");
        if (!scalar(words[0])) bad("unknown property type '" + words[0] + "'");
        elements.back().min_bytes += scalar(words[0]);
        ++elements.back().values;
        if (in_vertex) {
          vertex_bytes += scalar(words[0]);
          ++vertex_props;
          vertex_properties.emplace_back(words[0], words[1]);
        }
      }
    } else if (key == "end_header") {
      ended = true;
      break;
    } else {
      bad("unknown keyword '" + key.substr(0, 20) + "'");
    }
  }
  if (!ended) throw Error(ErrorCode::InvalidInput, "PLY file '" + path + "' has no end_header");
  // PCL packs red, green and blue into one field when it reads blue, at the offset it noted at red: a blue without
  // the red before it wrote out of range and tripped an assertion in PCL (found by fuzzing). So colours come as
  // a whole: red, green, blue (or diffuse_red, diffuse_green, diffuse_blue), in that order, each uchar.
  for (std::size_t i = 0; i < vertex_properties.size(); ++i) {
    const std::string& name = vertex_properties[i].second;
    const bool diffuse = name.rfind("diffuse_", 0) == 0;
    const std::string colour = diffuse ? name.substr(8) : name;
    if (colour != "red" && colour != "green" && colour != "blue") continue;
    const std::string prefix = diffuse ? "diffuse_" : "";
    bool whole = colour == "red" && i + 2 < vertex_properties.size();
    for (std::size_t k = 0; whole && k < 3; ++k) {
      const auto& [type, n] = vertex_properties[i + k];
      whole = n == prefix + (k == 0 ? "red" : k == 1 ? "green" : "blue") && (type == "uchar" || type == "uint8");
    }
    if (!whole)
      throw Error(ErrorCode::InvalidInput, "PLY file '" + path + "': vertex colours must be the uchar properties " + prefix + "red, " +
                                               prefix + "green, " + prefix + "blue, in that order (property '" + name.substr(0, 30) + "')");
    i += 2;
  }
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
    throw Error(ErrorCode::InvalidInput, "PLY file '" + path + "': unknown format '" + format + "'");
  if (vertices < 0) throw Error(ErrorCode::InvalidInput, "PLY file '" + path + "' has no vertex element");
  if (std::uint64_t(vertices) > limits.max_points)
    throw Error(ErrorCode::InvalidInput, "PLY file '" + path + "': element vertex " + std::to_string(vertices) +
                                             " is more than the limit of " + std::to_string(limits.max_points) + " points");
  const std::size_t total = fileSize(path);
  const std::size_t payload = total > header_bytes ? total - header_bytes : 0;
  if (format != "ascii" && payload < std::size_t(vertices) * vertex_bytes)
    throw Error(ErrorCode::InvalidInput, "PLY file '" + path + "' is truncated: " + std::to_string(payload) + " bytes of data, " +
                                             std::to_string(std::size_t(vertices) * vertex_bytes) + " expected");
  // Each ascii value takes at least one character (see readPcdHeader).
  if (format == "ascii" && payload < std::size_t(vertices) * vertex_props)
    throw Error(ErrorCode::InvalidInput, "PLY file '" + path + "' is truncated: " + std::to_string(payload) +
                                             " bytes of ascii data cannot hold " + std::to_string(vertices) + " vertices of " +
                                             std::to_string(vertex_props) + " values");
  // The other elements must fit too, and one without properties may not declare more items than a cloud's limit.
  long double needed = 0;
  for (const Element& e : elements) {
    if (e.values == 0 && std::uint64_t(e.count) > limits.max_points)
      throw Error(ErrorCode::InvalidInput, "PLY file '" + path + "': element " + e.name + " declares " + std::to_string(e.count) +
                                               " items without properties, more than the limit of " +
                                               std::to_string(limits.max_points));
    needed += (long double)(e.count) * (long double)(format == "ascii" ? e.values : e.min_bytes);
  }
  if (needed > (long double)(payload))
    throw Error(ErrorCode::InvalidInput, "PLY file '" + path + "' is truncated: " + std::to_string(payload) +
                                             " bytes of data cannot hold the elements its header declares");
}

}  // namespace

PointCloud2View PointCloud2Buffer::view() const {
  PointCloud2View v;
  v.height = height;
  v.width = width;
  v.fields = fields;
  v.point_step = point_step;
  v.row_step = row_step;
  v.data = data.data();
  v.data_size = data.size();
  v.frame_id = frame_id;
  return v;
}

PointCloud fromPointCloud2(const PointCloud2View& msg, const InputLimits& limits) {
  const std::uint64_t n = std::uint64_t(msg.width) * msg.height;
  if (n == 0)
    throw Error(ErrorCode::InvalidInput, "cloud is empty (width " + std::to_string(msg.width) + " x height " +
                                             std::to_string(msg.height) + ")");
  if (n > limits.max_points)
    throw Error(ErrorCode::InvalidInput, "cloud has " + std::to_string(n) + " points (" + std::to_string(msg.width) +
                                             " x " + std::to_string(msg.height) + "), more than the limit of " +
                                             std::to_string(limits.max_points));
  if (msg.point_step == 0) throw Error(ErrorCode::InvalidInput, "point_step is 0");
  const PointFieldDesc* fx = findField(msg.fields, {"x"});
  const PointFieldDesc* fy = findField(msg.fields, {"y"});
  const PointFieldDesc* fz = findField(msg.fields, {"z"});
  if (!fx || !fy || !fz)
    throw Error(ErrorCode::InvalidInput, "cloud has no x, y and z fields; its fields are: " + fieldList(msg.fields));
  for (const PointFieldDesc* f : {fx, fy, fz}) {
    checkField(*f, msg.point_step);
    if (f->datatype != std::uint8_t(PointFieldType::Float32) && f->datatype != std::uint8_t(PointFieldType::Float64))
      throw Error(ErrorCode::InvalidInput, "field '" + f->name + "' has datatype " + std::to_string(f->datatype) +
                                               "; coordinates must be float32 (7) or float64 (8)");
  }
  const PointFieldDesc* frgb = findField(msg.fields, {"rgb", "rgba"});
  const PointFieldDesc* fint = findField(msg.fields, {"intensity", "i"});
  if (frgb) {
    checkField(*frgb, msg.point_step);
    if (typeSize(frgb->datatype) != 4)
      throw Error(ErrorCode::InvalidInput, "field '" + frgb->name + "' must be packed in 4 bytes (float32 or uint32)");
  }
  if (fint) checkField(*fint, msg.point_step);

  const std::uint64_t min_row = std::uint64_t(msg.width) * msg.point_step;
  if (msg.row_step < min_row)
    throw Error(ErrorCode::InvalidInput, "row_step " + std::to_string(msg.row_step) + " is smaller than width x point_step = " +
                                             std::to_string(min_row));
  const std::uint64_t needed = std::uint64_t(msg.height - 1) * msg.row_step + min_row;
  if (msg.data_size < needed)
    throw Error(ErrorCode::InvalidInput, "data holds " + std::to_string(msg.data_size) + " bytes, but " +
                                             std::to_string(msg.width) + " x " + std::to_string(msg.height) +
                                             " points of point_step " + std::to_string(msg.point_step) + " need " +
                                             std::to_string(needed));
  if (!msg.data) throw Error(ErrorCode::InvalidInput, "cloud data is missing");

  PointCloud cloud;
  cloud.width = msg.width;
  cloud.height = msg.height;
  cloud.frame_id = msg.frame_id;
  cloud.points.resize(n);
  if (frgb) cloud.rgb.resize(n);
  if (fint) cloud.intensity.resize(n);
  const bool swap = msg.is_bigendian;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::uint32_t r = 0; r < msg.height; ++r) {
    const std::uint8_t* row = msg.data + std::uint64_t(r) * msg.row_step;
    for (std::uint32_t c = 0; c < msg.width; ++c) {
      const std::uint8_t* pt = row + std::uint64_t(c) * msg.point_step;
      const std::size_t i = std::size_t(r) * msg.width + c;
      // Checked as double before the cast: a float64 beyond float's range would make the cast undefined.
      const Eigen::Vector3d pd(readScalar(pt + fx->offset, fx->datatype, swap), readScalar(pt + fy->offset, fy->datatype, swap),
                               readScalar(pt + fz->offset, fz->datatype, swap));
      cloud.points[i] = pd.cwiseAbs().maxCoeff() <= limits.max_abs_coordinate ? Eigen::Vector3f(pd.cast<float>())
                                                                             : Eigen::Vector3f::Constant(nan);  // also catches NaN
      if (frgb) {
        std::uint32_t packed;
        std::memcpy(&packed, pt + frgb->offset, 4);
        if (swap) packed = __builtin_bswap32(packed);
        cloud.rgb[i] = {std::uint8_t((packed >> 16) & 0xff), std::uint8_t((packed >> 8) & 0xff),
                        std::uint8_t(packed & 0xff)};
      }
      if (fint) {
        const double v = readScalar(pt + fint->offset, fint->datatype, swap);
        cloud.intensity[i] = std::abs(v) <= std::numeric_limits<float>::max() ? float(v) : nan;  // no undefined cast
      }
    }
  }
  return cloud;
}

PointCloud2Buffer toPointCloud2(const PointCloud& cloud) {
  PointCloud2Buffer out;
  out.width = cloud.organized() ? cloud.width : std::uint32_t(cloud.size());
  out.height = cloud.organized() ? cloud.height : 1;
  out.frame_id = cloud.frame_id;
  const auto f32 = std::uint8_t(PointFieldType::Float32);
  out.fields = {{"x", 0, f32, 1}, {"y", 4, f32, 1}, {"z", 8, f32, 1}};
  std::uint32_t step = 12;
  if (cloud.hasRgb()) { out.fields.push_back({"rgb", step, f32, 1}); step += 4; }
  if (cloud.hasIntensity()) { out.fields.push_back({"intensity", step, f32, 1}); step += 4; }
  out.point_step = step;
  out.row_step = step * out.width;
  out.data.resize(std::size_t(out.row_step) * out.height);
  bool dense = true;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    std::uint8_t* p = out.data.data() + i * step;
    std::memcpy(p, cloud.points[i].data(), 12);
    dense = dense && cloud.points[i].allFinite();
    std::uint32_t off = 12;
    if (cloud.hasRgb()) {
      const auto& c = cloud.rgb[i];
      const std::uint32_t packed = (std::uint32_t(c[0]) << 16) | (std::uint32_t(c[1]) << 8) | c[2];
      std::memcpy(p + off, &packed, 4);
      off += 4;
    }
    if (cloud.hasIntensity()) std::memcpy(p + off, &cloud.intensity[i], 4);
  }
  out.is_dense = dense;
  return out;
}

PointCloud loadCloud(const std::string& path, const InputLimits& limits) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(ErrorCode::NotFound, "cloud file '" + path + "' does not exist");
  if (std::filesystem::is_directory(path, ec)) throw Error(ErrorCode::Io, "cloud file '" + path + "' is a directory");
  const std::string ext = extensionOf(path);
  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin = Eigen::Vector4f::Zero();
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
  int rc = -1;
  {
    silencePcl();
    try {
      if (ext == ".pcd") {
        rc = loadPcd(path, limits, blob, origin, orientation);
      } else if (ext == ".ply") {
        checkPlyHeader(path, limits);
        pcl::PLYReader reader;
        int version = 0;
        rc = reader.read(path, blob, origin, orientation, version);
      } else {
        throw Error(ErrorCode::InvalidInput, "cloud file '" + path + "': unknown extension '" + ext + "' (expected .pcd or .ply)");
      }
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      throw Error(ErrorCode::Io, "cloud file '" + path + "' could not be read: " + e.what());
    }
  }
  if (rc < 0) throw Error(ErrorCode::Io, "cloud file '" + path + "' could not be read: not a valid " + ext.substr(1) + " file");
  PointCloud cloud;
  try {
    cloud = fromPointCloud2(viewOf(blob), limits);
  } catch (const Error& e) {
    throw Error(e.code(), "cloud file '" + path + "': " + e.what());
  }
  if (origin.head<3>().norm() > 0 || !orientation.isApprox(Eigen::Quaternionf::Identity()))
    cloud.sensor_origin = origin.head<3>();
  return cloud;
}

namespace {
template <typename CloudT>
void writeCloud(const std::string& path, const CloudT& pc) {
  const std::string ext = extensionOf(path);
  int rc = -1;
  silencePcl();
  if (ext == ".pcd") rc = pcl::io::savePCDFileBinary(path, pc);
  else if (ext == ".ply") rc = pcl::io::savePLYFileBinary(path, pc);
  else throw Error(ErrorCode::InvalidInput, "cannot write '" + path + "': unknown extension (use .pcd or .ply)");
  if (rc < 0) throw Error(ErrorCode::Io, "could not write '" + path + "'");
}
}  // namespace

void saveCloud(const std::string& path, const Points3f& points, const Points3f& normals) {
  if (!normals.empty() && normals.size() != points.size())
    throw Error(ErrorCode::Internal, "saveCloud: normals do not match points");
  if (normals.empty()) {
    pcl::PointCloud<pcl::PointXYZ> pc;
    pc.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) pc[i].getVector3fMap() = points[i];
    writeCloud(path, pc);
  } else {
    pcl::PointCloud<pcl::PointNormal> pc;
    pc.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      pc[i].getVector3fMap() = points[i];
      pc[i].getNormalVector3fMap() = normals[i];
    }
    writeCloud(path, pc);
  }
}

void saveCloud(const std::string& path, const PointCloud& cloud) {
  pcl::PointCloud<pcl::PointXYZRGB> pc;
  pc.resize(cloud.size());
  if (cloud.organized()) { pc.width = cloud.width; pc.height = cloud.height; }
  pc.is_dense = countFinite(cloud.points) == cloud.size();
  if (cloud.sensor_origin) pc.sensor_origin_.head<3>() = *cloud.sensor_origin;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    pc[i].getVector3fMap() = cloud.points[i];
    if (cloud.hasRgb()) { pc[i].r = cloud.rgb[i][0]; pc[i].g = cloud.rgb[i][1]; pc[i].b = cloud.rgb[i][2]; }
  }
  if (cloud.hasRgb()) {
    writeCloud(path, pc);
  } else {
    pcl::PointCloud<pcl::PointXYZ> xyz;
    xyz.resize(pc.size());
    xyz.width = pc.width; xyz.height = pc.height; xyz.is_dense = pc.is_dense;
    xyz.sensor_origin_ = pc.sensor_origin_;
    for (std::size_t i = 0; i < pc.size(); ++i) xyz[i].getVector3fMap() = cloud.points[i];
    writeCloud(path, xyz);
  }
}

}  // namespace objrec
