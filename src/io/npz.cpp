#include "io/npz.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <omp.h>
#include <isa-l/crc.h>
#include <isa-l/igzip_lib.h>
#include <zip.h>
#include <zlib.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>

#include "core/error.h"
#include "core/atomic_file.h"

// The .npy format is specified in numpy's numpy/lib/format.py ("NEP 1"): magic "\x93NUMPY",
// a major/minor version byte pair, a little-endian header length (uint16 in 1.0, uint32 in
// 2.0/3.0), then an ASCII Python dict literal with 'descr', 'fortran_order' and 'shape', padded
// with spaces and a final '\n' so that the data starts at a multiple of 64 bytes.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "npz.cpp copies array bytes as they are: little-endian hosts only");

namespace semfuse::io {

namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicSize = 6;
constexpr size_t kAlignment = 64;  // numpy's ARRAY_ALIGN
// Deflate level of ISA-L's igzip: volumes are tens to hundreds of MB, mostly runs of zeros and
// constant labels. Its level 1 deflates them 8-20x faster than zlib's level 1 into files 2-11 %
// smaller (docs/benchmarks.md); level 0 is no faster and larger, 3 several times slower.
constexpr uint32_t kDeflateLevel = 1;
// Entries are deflated in independent pieces of this many input bytes, in parallel: a fixed
// size, so that the archive's bytes do not depend on the thread count. (ISA-L picks its code
// for the CPU, so another kind of machine may encode the same arrays into other bytes.)
constexpr size_t kDeflatePiece = size_t(4) << 20;
// The first bytes of every piece are deflated by zlib, the rest by ISA-L with those bytes as its
// history. Debian's ISA-L 2.30 level 1 (its AVX2 body), starting a stream without history,
// hashes the third input position from the address of its isal_zstream instead of from the
// input (`shr rcx, 16; crc32` with rcx still the stream pointer): the match candidates near the
// start, and so the bytes, changed from one process to the next (address randomisation) for
// about one small array in 30 and, rarely, for pieces of 100 KiB. With history it never takes
// that path.
constexpr size_t kZlibHead = 64;

template <typename T>
struct DtypeOf;
template <>
struct DtypeOf<float> {
  static constexpr const char* kName = "<f4";
};
template <>
struct DtypeOf<double> {
  static constexpr const char* kName = "<f8";
};
template <>
struct DtypeOf<uint8_t> {
  static constexpr const char* kName = "<u1";
};
template <>
struct DtypeOf<uint16_t> {
  static constexpr const char* kName = "<u2";
};
template <>
struct DtypeOf<uint32_t> {
  static constexpr const char* kName = "<u4";
};
template <>
struct DtypeOf<int32_t> {
  static constexpr const char* kName = "<i4";
};

/// Bytes per element of a supported dtype, or 0.
size_t itemSize(const std::string& dtype) {
  if (dtype == "<f4" || dtype == "<u4" || dtype == "<i4") return 4;
  if (dtype == "<f8") return 8;
  if (dtype == "<u2") return 2;
  if (dtype == "<u1") return 1;
  return 0;
}

/// Product of the dimensions, or −1 on a negative dimension or overflow.
int64_t product(const std::vector<int64_t>& shape) {
  int64_t n = 1;
  for (const int64_t d : shape) {
    if (d < 0) return -1;
    if (d != 0 && n > std::numeric_limits<int64_t>::max() / 8 / d) return -1;
    n *= d;
  }
  return n;
}

std::string shapeRepr(const std::vector<int64_t>& shape) {
  // Python's repr of a tuple: "()", "(5,)", "(2, 3)".
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

/// The complete .npy file for one array.
/// The .npy preamble of an array: magic, version, header length and the padded header dict.
std::string npyPreamble(const std::string& dtype, const std::vector<int64_t>& shape) {
  // numpy writes single-byte types with the "not applicable" byte order '|'.
  const std::string descr = dtype == "<u1" ? "|u1" : dtype;
  // Same text numpy itself writes (keys sorted, trailing ", " before the brace).
  const std::string dict =
      "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shapeRepr(shape) + ", }";
  // Version 1.0 stores the header length in 16 bits; 2.0 (32 bits) only for huge headers.
  const auto padded = [&dict](size_t preamble) {
    std::string h = dict;
    h.append((kAlignment - (preamble + h.size() + 1) % kAlignment) % kAlignment, ' ');
    return h + '\n';
  };
  std::string header = padded(kMagicSize + 4);
  const bool version2 = header.size() > 0xFFFF;
  if (version2) header = padded(kMagicSize + 6);

  std::string out(kMagic, kMagicSize);
  const uint32_t len = uint32_t(header.size());
  out += version2 ? '\x02' : '\x01';
  out += '\x00';
  for (int b = 0; b < (version2 ? 4 : 2); ++b) out += char((len >> (8 * b)) & 0xFF);
  out += header;
  return out;
}

/// A recursive-descent reader for the Python dict literal of a .npy header. Stricter than
/// numpy's ast.literal_eval on what it accepts (only the three keys, with their types), so
/// that anything it does not understand is reported rather than misread.
class HeaderParser {
 public:
  explicit HeaderParser(const std::string& text) : s_(text) {}

  void parse(std::string& descr, bool& fortran_order, std::vector<int64_t>& shape) {
    bool have_descr = false, have_order = false, have_shape = false;
    expect('{');
    while (true) {
      skipSpace();
      if (peek() == '}') break;
      const std::string key = pyString();
      expect(':');
      if (key == "descr" && !have_descr) {
        descr = pyString();
        have_descr = true;
      } else if (key == "fortran_order" && !have_order) {
        fortran_order = pyBool();
        have_order = true;
      } else if (key == "shape" && !have_shape) {
        shape = pyTuple();
        have_shape = true;
      } else {
        fail("unexpected or repeated key '" + key + "'");
      }
      skipSpace();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      skipSpace();
      if (peek() != '}') fail("expected ',' or '}'");
    }
    expect('}');
    skipSpace();
    if (pos_ != s_.size()) fail("text after the closing '}'");
    if (!have_descr || !have_order || !have_shape) {
      fail("missing 'descr', 'fortran_order' or 'shape'");
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("malformed .npy header (" + what + " at offset " +
                             std::to_string(pos_) + ")");
  }
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void skipSpace() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  void expect(char c) {
    skipSpace();
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string pyString() {
    skipSpace();
    const char quote = peek();
    if (quote != '\'' && quote != '"') fail("expected a string");
    const size_t end = s_.find(quote, pos_ + 1);
    if (end == std::string::npos) fail("unterminated string");
    std::string value = s_.substr(pos_ + 1, end - pos_ - 1);
    pos_ = end + 1;
    return value;
  }
  bool pyBool() {
    skipSpace();
    if (s_.compare(pos_, 4, "True") == 0) {
      pos_ += 4;
      return true;
    }
    if (s_.compare(pos_, 5, "False") == 0) {
      pos_ += 5;
      return false;
    }
    fail("expected True or False");
  }
  std::vector<int64_t> pyTuple() {
    std::vector<int64_t> values;
    expect('(');
    while (true) {
      skipSpace();
      if (peek() == ')') break;
      if (!std::isdigit(static_cast<unsigned char>(peek()))) fail("expected a dimension");
      int64_t v = 0;
      while (std::isdigit(static_cast<unsigned char>(peek()))) {
        if (v > (std::numeric_limits<int64_t>::max() - 9) / 10) fail("dimension too large");
        v = 10 * v + (s_[pos_++] - '0');
      }
      if (peek() == 'L') ++pos_;  // Python 2 long literals, as old numpy wrote them
      values.push_back(v);
      skipSpace();
      if (peek() == ',') {
        ++pos_;
      } else if (peek() != ')') {
        fail("expected ',' or ')'");
      }
    }
    expect(')');
    return values;
  }

  const std::string& s_;
  size_t pos_ = 0;
};

}  // namespace

NpyHeader parseNpyHeader(const uint8_t* file, size_t size) {
  if (size < kMagicSize + 4 || std::memcmp(file, kMagic, kMagicSize) != 0) {
    throw std::runtime_error("not a .npy array (bad magic)");
  }
  const uint8_t major = file[kMagicSize];
  size_t header_len = 0, preamble = 0;
  if (major == 1) {
    header_len = size_t(file[8]) | size_t(file[9]) << 8;
    preamble = 10;
  } else if (major == 2 || major == 3) {  // 3.0 only allows UTF-8 in the header
    if (size < 12) throw std::runtime_error("truncated .npy header");
    header_len =
        size_t(file[8]) | size_t(file[9]) << 8 | size_t(file[10]) << 16 | size_t(file[11]) << 24;
    preamble = 12;
  } else {
    throw std::runtime_error("unsupported .npy format version " + std::to_string(major) + "." +
                             std::to_string(file[kMagicSize + 1]));
  }
  if (size < preamble + header_len) throw std::runtime_error("truncated .npy header");
  const std::string header(reinterpret_cast<const char*>(file) + preamble, header_len);

  NpyHeader h;
  bool fortran_order = false;
  HeaderParser(header).parse(h.dtype, fortran_order, h.shape);
  if (fortran_order) throw std::runtime_error("Fortran-ordered arrays are not supported");
  if (h.dtype == "|u1" || h.dtype == "=u1") h.dtype = "<u1";
  if (!h.dtype.empty() && h.dtype[0] == '>' && h.dtype != ">u1") {
    throw std::runtime_error("big-endian dtype '" + h.dtype + "' is not supported");
  }
  if (h.dtype == ">u1") h.dtype = "<u1";
  const size_t item = itemSize(h.dtype);
  if (item == 0) {
    throw std::runtime_error("unsupported dtype '" + h.dtype +
                             "' (supported: <f4, <f8, <u1, <u2, <u4, <i4)");
  }
  const int64_t n = product(h.shape);
  if (n < 0) throw std::runtime_error("shape " + shapeRepr(h.shape) + " is too large");
  h.data_offset = preamble + header_len;
  h.data_bytes = size_t(n) * item;
  const size_t have = size - h.data_offset;
  if (have != h.data_bytes) {
    throw std::runtime_error("shape " + shapeRepr(h.shape) + " of " + h.dtype + " needs " +
                             std::to_string(h.data_bytes) + " data bytes, the array has " +
                             std::to_string(have) + (have < h.data_bytes ? " (truncated)" : ""));
  }
  return h;
}

namespace {

/// Parses a .npy file held in memory; throws std::runtime_error with the reason.
NpyArray decodeNpy(const std::vector<uint8_t>& file) {
  const NpyHeader h = parseNpyHeader(file.data(), file.size());
  NpyArray a;
  a.dtype = h.dtype;
  a.shape = h.shape;
  a.bytes.assign(file.begin() + std::ptrdiff_t(h.data_offset), file.end());
  return a;
}

std::string zipErrorText(int code) {
  zip_error_t error;
  zip_error_init_with_code(&error, code);
  std::string text = zip_error_strerror(&error);
  zip_error_fini(&error);
  return text;
}

struct ZipDiscard {
  void operator()(zip_t* z) const { zip_discard(z); }
};
using ZipHandle = std::unique_ptr<zip_t, ZipDiscard>;


}  // namespace

int64_t NpyArray::numElements() const { return product(shape); }

template <typename T>
std::vector<T> NpyArray::as() const {
  if (dtype != DtypeOf<T>::kName) {
    throw std::invalid_argument(std::string("NpyArray::as: array has dtype ") + dtype +
                                ", requested " + DtypeOf<T>::kName);
  }
  if (bytes.size() % sizeof(T) != 0) {
    throw std::invalid_argument("NpyArray::as: byte count is not a multiple of the item size");
  }
  std::vector<T> out(bytes.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

template std::vector<float> NpyArray::as<float>() const;
template std::vector<double> NpyArray::as<double>() const;
template std::vector<uint8_t> NpyArray::as<uint8_t>() const;
template std::vector<uint16_t> NpyArray::as<uint16_t>() const;
template std::vector<uint32_t> NpyArray::as<uint32_t>() const;
template std::vector<int32_t> NpyArray::as<int32_t>() const;

template <typename T>
void NpzWriter::insert(const std::string& name, const std::vector<int64_t>& shape, const std::vector<T>& data,
                       std::shared_ptr<const void> owner) {
  if (name.empty()) throw std::invalid_argument("NpzWriter::add: empty array name");
  const int64_t n = product(shape);
  if (n < 0 || uint64_t(n) != data.size()) {
    throw std::invalid_argument("NpzWriter::add('" + name + "'): shape " + shapeRepr(shape) +
                                " does not match " + std::to_string(data.size()) + " values");
  }
  entries_[name] = Entry{DtypeOf<T>::kName, shape, std::move(owner), reinterpret_cast<const uint8_t*>(data.data()),
                         data.size() * sizeof(T), {}};
}

template <typename T>
void NpzWriter::add(const std::string& name, const std::vector<int64_t>& shape, std::vector<T> data) {
  auto owned = std::make_shared<const std::vector<T>>(std::move(data));
  insert(name, shape, *owned, owned);
}

template <typename T>
void NpzWriter::addView(const std::string& name, const std::vector<int64_t>& shape, const std::vector<T>& data) {
  insert(name, shape, data, nullptr);
}

template <typename T>
void NpzWriter::addGenerated(const std::string& name, const std::vector<int64_t>& shape,
                             std::shared_ptr<const SliceFill<T>> fill) {
  if (name.empty()) throw std::invalid_argument("NpzWriter::addGenerated: empty array name");
  const int64_t n = product(shape);
  if (n < 0 || shape.empty() || !fill)
    throw std::invalid_argument("NpzWriter::addGenerated('" + name + "'): shape " + shapeRepr(shape) +
                                " has no slices, or no fill");
  const SliceFill<T>* f = fill.get();
  // The generator's address identifies it: entries sharing one are deflated once (its bytes
  // stand in for the data pointer of a viewed entry).
  entries_[name] = Entry{DtypeOf<T>::kName, shape, fill, reinterpret_cast<const uint8_t*>(f), size_t(n) * sizeof(T),
                         [f](int64_t first, int64_t count, uint8_t* out) { (*f)(first, count, reinterpret_cast<T*>(out)); }};
}

#define SEMFUSE_NPZ_WRITER_TYPE(T)                                                                 \
  template void NpzWriter::add<T>(const std::string&, const std::vector<int64_t>&, std::vector<T>); \
  template void NpzWriter::addView<T>(const std::string&, const std::vector<int64_t>&, const std::vector<T>&); \
  template void NpzWriter::addGenerated<T>(const std::string&, const std::vector<int64_t>&,         \
                                           std::shared_ptr<const SliceFill<T>>);
SEMFUSE_NPZ_WRITER_TYPE(float)
SEMFUSE_NPZ_WRITER_TYPE(double)
SEMFUSE_NPZ_WRITER_TYPE(uint8_t)
SEMFUSE_NPZ_WRITER_TYPE(uint16_t)
SEMFUSE_NPZ_WRITER_TYPE(uint32_t)
SEMFUSE_NPZ_WRITER_TYPE(int32_t)
#undef SEMFUSE_NPZ_WRITER_TYPE

void writeNpy(const std::string& path, const std::vector<int64_t>& shape, const std::vector<float>& data) {
  const int64_t n = product(shape);
  if (n < 0 || uint64_t(n) != data.size())
    throw std::invalid_argument("writeNpy('" + path + "'): shape " + shapeRepr(shape) + " does not match " +
                                std::to_string(data.size()) + " values");
  const std::string preamble = npyPreamble(DtypeOf<float>::kName, shape);
  core::writeAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(preamble.data(), static_cast<std::streamsize>(preamble.size()));
    out.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size() * sizeof(float)));
    out.close();
    if (!out) throw core::IoError(path, "cannot write file");
  });
}

MappedNpy::MappedNpy(const std::string& path) : path_(path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw core::IoError(path, std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || st.st_size <= 0) {
    ::close(fd);
    throw core::IoError(path, "cannot read its size, or it is empty");
  }
  size_ = static_cast<size_t>(st.st_size);
  map_ = ::mmap(nullptr, size_, PROT_READ, MAP_SHARED, fd, 0);
  ::close(fd);  // the mapping keeps the file open
  if (map_ == MAP_FAILED) {
    map_ = nullptr;
    throw core::IoError(path, std::string("cannot map: ") + std::strerror(errno));
  }
  try {
    header_ = parseNpyHeader(static_cast<const uint8_t*>(map_), size_);
  } catch (const std::runtime_error& e) {
    ::munmap(map_, size_);
    map_ = nullptr;
    throw core::IoError(path, e.what());
  }
  if (header_.dtype != "<f4" || header_.data_offset % alignof(float) != 0) {
    ::munmap(map_, size_);
    map_ = nullptr;
    throw core::IoError(path, "expected an aligned float32 (<f4) array, got " + header_.dtype);
  }
}

MappedNpy::~MappedNpy() {
  if (map_) ::munmap(map_, size_);
}

const float* MappedNpy::data() const {
  return reinterpret_cast<const float*>(static_cast<const uint8_t*>(map_) + header_.data_offset);
}

namespace {

/// One archive entry, deflated: raw deflate data (no zlib or gzip wrapper), as zip stores it.
struct DeflatedEntry {
  std::string name;
  uint64_t size = 0;  ///< uncompressed bytes
  uint32_t crc = 0;
  std::vector<uint8_t> data;
};

/// One array to archive: its .npy preamble and its bytes, held or generated slice by slice.
struct NpyEntry {
  std::string name;
  std::string preamble;  ///< npyPreamble: deflated as the entry's first piece
  const uint8_t* data;   ///< the array's bytes, not copied (a generated entry: its generator)
  size_t size;
  /// A generated entry: writes the bytes of slices [first, first + count) (NpzWriter::Entry).
  std::function<void(int64_t first, int64_t count, uint8_t* out)> generate = {};
  size_t slice_bytes = 0;
};

/// Raw-deflates `in` with zlib, ending with `flush`; returns the bytes written to `out`, or 0
/// with `failure` set.
size_t deflateWithZlib(const uint8_t* in, size_t size, int flush, uint8_t* out, size_t bound, std::string& failure) {
  z_stream z{};
  int rc = deflateInit2(&z, int(kDeflateLevel), Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY);
  if (rc == Z_OK) {
    z.next_in = const_cast<Bytef*>(in);
    z.avail_in = uInt(size);
    z.next_out = out;
    z.avail_out = uInt(bound);
    rc = deflate(&z, flush);
    // Output left pending for want of room shows as a full buffer.
    if (rc == (flush == Z_FINISH ? Z_STREAM_END : Z_OK) && z.avail_in == 0 && z.avail_out != 0)
      rc = Z_OK;
    else if (rc == Z_OK || rc == Z_STREAM_END)
      rc = Z_BUF_ERROR;
    deflateEnd(&z);
  }
  if (rc == Z_OK) return bound - z.avail_out;
  failure = "zlib cannot deflate it (error " + std::to_string(rc) + ")";
  return 0;
}

/// Deflates one piece of an entry on its own into `out` (at most `bound` bytes) and returns
/// the bytes written, or 0 with `failure` set. Each piece but the entry's last ends with a full
/// flush (byte-aligned, no history carried over), so that the next piece's blocks follow it
/// directly; the last ends the stream.
size_t deflatePiece(const uint8_t* in, size_t size, bool last, std::vector<uint8_t>& level_buf, uint8_t* out,
                    size_t bound, std::string& failure) {
  const int head_flush = size <= kZlibHead && last ? Z_FINISH : Z_FULL_FLUSH;
  const size_t head = deflateWithZlib(in, std::min(size, kZlibHead), head_flush, out, bound, failure);
  if (head == 0 || size <= kZlibHead) return head;
  isal_zstream z{};
  isal_deflate_init(&z);
  z.level = kDeflateLevel;
  z.level_buf = level_buf.data();
  z.level_buf_size = uint32_t(level_buf.size());
  z.gzip_flag = IGZIP_DEFLATE;
  int rc = isal_deflate_set_dict(&z, const_cast<uint8_t*>(in), uint32_t(kZlibHead));
  z.flush = last ? NO_FLUSH : FULL_FLUSH;
  z.end_of_stream = last;
  z.next_in = const_cast<uint8_t*>(in + kZlibHead);
  z.avail_in = uint32_t(size - kZlibHead);
  z.next_out = out + head;
  z.avail_out = uint32_t(bound - head);
  // The bound holds the whole output, so one call ends the piece; a call that leaves input or
  // an unfinished block behind has run out of room.
  const uint32_t done = last ? ZSTATE_END : ZSTATE_NEW_HDR;
  if (rc == COMP_OK) rc = isal_deflate(&z);
  if (rc == COMP_OK && (z.avail_in != 0 || z.internal_state.state != done)) rc = STATELESS_OVERFLOW;
  if (rc == COMP_OK) return head + z.total_out;
  failure = "ISA-L cannot deflate it (error " + std::to_string(rc) + ")";
  return 0;
}

/// Deflates every entry, its pieces in parallel; the concatenated pieces are one valid deflate
/// stream, and their CRCs combine.
std::vector<DeflatedEntry> deflateEntries(const std::vector<NpyEntry>& files) {
  struct Piece {
    size_t file, offset, size;
    bool last;
    std::vector<uint8_t> out;
    uint32_t crc = 0;
    std::string failure;  ///< what a generator threw, or why deflating failed
  };
  // An entry that views the same bytes as an earlier one (the fused data term of a single
  // sensor is that sensor's own) is deflated once and stored twice.
  std::vector<size_t> source(files.size());
  for (size_t f = 0; f < files.size(); ++f) {
    source[f] = f;
    for (size_t g = 0; g < f; ++g)
      if (source[g] == g && files[g].data == files[f].data && files[g].size == files[f].size &&
          files[g].preamble == files[f].preamble) {
        source[f] = g;
        break;
      }
  }
  // Piece offsets count from the start of the array's bytes; the preamble is piece "−1".
  constexpr size_t kPreamble = std::numeric_limits<size_t>::max();
  std::vector<Piece> pieces;
  for (size_t f = 0; f < files.size(); ++f) {
    if (source[f] != f) continue;
    const size_t n = files[f].size;
    pieces.push_back({f, kPreamble, files[f].preamble.size(), n == 0, {}, 0, {}});
    // A generated entry's pieces are whole slices.
    const size_t step = files[f].generate && files[f].slice_bytes > 0
                            ? std::max<size_t>(1, kDeflatePiece / files[f].slice_bytes) * files[f].slice_bytes
                            : kDeflatePiece;
    for (size_t off = 0; off < n; off += step)
      pieces.push_back({f, off, std::min(step, n - off), off + step >= n, {}, 0, {}});
  }
#pragma omp parallel
  {
    // Each piece deflates into this thread's buffer and keeps only its compressed bytes: a
    // bound-sized buffer per piece would fault in a fresh page for every input byte.
    std::vector<uint8_t> scratch, generated, level_buf(ISAL_DEF_LVL1_DEFAULT);
#pragma omp for schedule(dynamic, 1)
    for (int64_t p = 0; p < int64_t(pieces.size()); ++p) {
      Piece& piece = pieces[size_t(p)];
      const NpyEntry& file = files[piece.file];
      const uint8_t* in = piece.offset == kPreamble ? reinterpret_cast<const uint8_t*>(file.preamble.data())
                                                  : file.data + piece.offset;
      if (file.generate && piece.offset != kPreamble) {
        generated.resize(piece.size);
        try {
          file.generate(int64_t(piece.offset / file.slice_bytes), int64_t(piece.size / file.slice_bytes), generated.data());
        } catch (const std::exception& e) {
          piece.failure = e.what();
          continue;
        }
        in = generated.data();
      }
      piece.crc = crc32_gzip_refl(0, in, piece.size);
      // Incompressible input becomes stored blocks (5 bytes per 64 KiB); the bound leaves room
      // for them and the headers.
      const size_t bound = piece.size + piece.size / 16 + 4096;
      if (scratch.size() < bound) scratch.resize(bound);
      const size_t written = deflatePiece(in, piece.size, piece.last, level_buf, scratch.data(), bound, piece.failure);
      piece.out.assign(scratch.begin(), scratch.begin() + written);
    }
  }
  std::vector<DeflatedEntry> entries(files.size());
  for (size_t f = 0; f < files.size(); ++f) {
    entries[f].name = files[f].name;
    entries[f].size = files[f].preamble.size() + files[f].size;
  }
  for (Piece& piece : pieces) {
    if (!piece.failure.empty())
      throw std::runtime_error("cannot produce " + files[piece.file].name + ": " + piece.failure);
    DeflatedEntry& e = entries[piece.file];
    e.crc = piece.offset == kPreamble ? piece.crc : uint32_t(crc32_combine(e.crc, piece.crc, z_off_t(piece.size)));
    e.data.insert(e.data.end(), piece.out.begin(), piece.out.end());
    std::vector<uint8_t>().swap(piece.out);
  }
  for (size_t f = 0; f < files.size(); ++f)
    if (source[f] != f) {
      entries[f].crc = entries[source[f]].crc;
      entries[f].data = entries[source[f]].data;
    }
  return entries;
}

struct DeflatedReader {
  const DeflatedEntry* entry;
  size_t pos;
};

/// A libzip source over an already deflated entry: its stat names the method, sizes and CRC, so
/// that libzip stores the bytes as they are instead of compressing them again.
zip_int64_t deflatedSource(void* user, void* data, zip_uint64_t len, zip_source_cmd_t cmd) {
  auto* r = static_cast<DeflatedReader*>(user);
  switch (cmd) {
    case ZIP_SOURCE_OPEN:
      r->pos = 0;
      return 0;
    case ZIP_SOURCE_READ: {
      const size_t n = std::min<size_t>(len, r->entry->data.size() - r->pos);
      std::memcpy(data, r->entry->data.data() + r->pos, n);
      r->pos += n;
      return zip_int64_t(n);
    }
    case ZIP_SOURCE_CLOSE:
      return 0;
    case ZIP_SOURCE_STAT: {
      auto* st = static_cast<zip_stat_t*>(data);
      zip_stat_init(st);
      st->size = r->entry->size;
      st->comp_size = r->entry->data.size();
      st->crc = r->entry->crc;
      st->comp_method = ZIP_CM_DEFLATE;
      st->valid = ZIP_STAT_SIZE | ZIP_STAT_COMP_SIZE | ZIP_STAT_CRC | ZIP_STAT_COMP_METHOD;
      return sizeof(*st);
    }
    case ZIP_SOURCE_ERROR:
      return 0;
    case ZIP_SOURCE_FREE:
      delete r;
      return 0;
    case ZIP_SOURCE_SUPPORTS:
      return zip_source_make_command_bitmap(ZIP_SOURCE_OPEN, ZIP_SOURCE_READ, ZIP_SOURCE_CLOSE,
                                            ZIP_SOURCE_STAT, ZIP_SOURCE_ERROR, ZIP_SOURCE_FREE, -1);
    default:
      return -1;
  }
}

zip_source_t* deflatedSourceFor(const DeflatedEntry& entry, zip_t* zip) {
  auto reader = std::make_unique<DeflatedReader>(DeflatedReader{&entry, 0});
  zip_source_t* source = zip_source_function(zip, deflatedSource, reader.get());
  if (source) reader.release();  // the source's ZIP_SOURCE_FREE deletes it
  return source;
}

}  // namespace

void NpzWriter::write(const std::string& path) const {
  std::vector<NpyEntry> files;
  files.reserve(entries_.size());
  for (const auto& [name, e] : entries_) {
    files.push_back({name + ".npy", npyPreamble(e.dtype, e.shape), e.data, e.bytes});
    if (e.generate) {
      files.back().generate = e.generate;
      files.back().slice_bytes = e.shape[0] > 0 ? e.bytes / size_t(e.shape[0]) : 0;
    }
  }
  std::vector<DeflatedEntry> entries;
  try {
    entries = deflateEntries(files);
  } catch (const std::runtime_error& e) {
    throw core::IoError(path, e.what());
  }
  files.clear();

  core::writeAtomically(path, [&](const std::string& tmp) {
    if (entries.empty()) {
      // libzip deletes an archive without entries instead of writing it; an empty zip is just
      // the 22-byte end-of-central-directory record (PKWARE APPNOTE 4.3.16), all counts zero.
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      const char eocd[22] = {'P', 'K', 5, 6};
      out.write(eocd, sizeof(eocd));
      out.close();
      if (!out) throw core::IoError(path, "cannot write file");
      return;
    }
    int err = 0;
    ZipHandle zip(zip_open(tmp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err));
    if (!zip) throw core::IoError(path, "cannot create zip archive: " + zipErrorText(err));
    for (const DeflatedEntry& entry : entries) {
      zip_source_t* source = deflatedSourceFor(entry, zip.get());
      if (!source) throw core::IoError(path, std::string("zip: ") + zip_strerror(zip.get()));
      const zip_int64_t index =
          zip_file_add(zip.get(), entry.name.c_str(), source, ZIP_FL_ENC_UTF_8 | ZIP_FL_OVERWRITE);
      if (index < 0) {
        zip_source_free(source);
        throw core::IoError(path, "cannot add " + entry.name + ": " + zip_strerror(zip.get()));
      }
      // A fixed timestamp (1980-01-01 00:00, the DOS epoch) makes the output reproducible.
      if (zip_file_set_dostime(zip.get(), zip_uint64_t(index), 0, (1 << 5) | 1, 0) != 0)
        throw core::IoError(path, "cannot set up " + entry.name + ": " + zip_strerror(zip.get()));
    }
    if (zip_close(zip.get()) != 0) {
      throw core::IoError(path,
                          std::string("cannot write zip archive: ") + zip_strerror(zip.get()));
    }
    zip.release();  // zip_close freed it
  });
}

std::map<std::string, NpyArray> readNpz(const std::string& path, const std::set<std::string>& only) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw core::IoError(path, "no such file");
  if (std::filesystem::is_directory(path, ec)) throw core::IoError(path, "is a directory");
  // libzip opens a zero-length file as an empty archive; it is no zip (no end record).
  if (std::filesystem::file_size(path, ec) == 0 && !ec) {
    throw core::IoError(path, "empty file (not an .npz archive)");
  }
  int err = 0;
  ZipHandle zip(zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &err));
  if (!zip) {
    if (err == ZIP_ER_NOZIP) throw core::IoError(path, "not an .npz file (not a zip archive)");
    throw core::IoError(path, "cannot open as .npz (zip): " + zipErrorText(err));
  }
  std::map<std::string, NpyArray> arrays;
  const zip_int64_t count = zip_get_num_entries(zip.get(), 0);
  for (zip_int64_t i = 0; i < count; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(zip.get(), zip_uint64_t(i), 0, &st) != 0 || !(st.valid & ZIP_STAT_NAME) ||
        !(st.valid & ZIP_STAT_SIZE)) {
      throw core::IoError(path, std::string("corrupt zip entry: ") + zip_strerror(zip.get()));
    }
    const std::string entry = st.name;
    if (!entry.empty() && entry.back() == '/') continue;  // a directory entry
    if (entry.size() < 4 || entry.compare(entry.size() - 4, 4, ".npy") != 0) {
      throw core::IoError(path, "entry '" + entry + "' is not a .npy array");
    }
    if (!only.empty() && !only.count(entry.substr(0, entry.size() - 4))) continue;
    // Deflate cannot expand data by more than ~1032:1; a larger claim is a corrupt directory,
    // and believing it would attempt a huge allocation.
    if ((st.valid & ZIP_STAT_COMP_SIZE) && st.size > st.comp_size * 1100 + 4096) {
      throw core::IoError(path, "entry '" + entry + "' has an implausible size (corrupt file)");
    }
    std::vector<uint8_t> content(size_t(st.size));
    zip_file_t* file = zip_fopen_index(zip.get(), zip_uint64_t(i), 0);
    if (!file) {
      throw core::IoError(path, "cannot read entry '" + entry + "': " + zip_strerror(zip.get()));
    }
    const zip_int64_t got = content.empty() ? 0 : zip_fread(file, content.data(), st.size);
    // One more read must hit the end; that is when libzip checks the CRC.
    uint8_t extra;
    const zip_int64_t more = zip_fread(file, &extra, 1);
    std::string file_error = zip_file_strerror(file);
    const int close_rc = zip_fclose(file);
    if (got != zip_int64_t(st.size) || more != 0 || close_rc != 0) {
      throw core::IoError(path, "entry '" + entry + "' is corrupt or truncated: " + file_error);
    }
    const std::string key = entry.substr(0, entry.size() - 4);
    if (arrays.count(key)) throw core::IoError(path, "duplicate array '" + key + "'");
    try {
      arrays.emplace(key, decodeNpy(content));
    } catch (const std::runtime_error& e) {
      throw core::IoError(path, "array '" + key + "': " + e.what());
    }
  }
  return arrays;
}

}  // namespace semfuse::io
