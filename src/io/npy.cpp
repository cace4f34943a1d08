#include "io/npy.h"

#include <algorithm>
#include <cmath>
#include <cctype>
#include <cstring>
#include <limits>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"
#include "io/binary.h"

namespace nco::io {

std::size_t dtype_size(DType t) {
  switch (t) {
    case DType::Bool:
    case DType::Int8:
    case DType::UInt8: return 1;
    case DType::Int16:
    case DType::UInt16: return 2;
    case DType::Int32:
    case DType::UInt32:
    case DType::Float32: return 4;
    case DType::Int64:
    case DType::UInt64:
    case DType::Float64: return 8;
  }
  return 1;
}

std::string dtype_descr(DType t) {
  switch (t) {
    case DType::Bool: return "|b1";
    case DType::Int8: return "|i1";
    case DType::UInt8: return "|u1";
    case DType::Int16: return "<i2";
    case DType::UInt16: return "<u2";
    case DType::Int32: return "<i4";
    case DType::UInt32: return "<u4";
    case DType::Int64: return "<i8";
    case DType::UInt64: return "<u8";
    case DType::Float32: return "<f4";
    case DType::Float64: return "<f8";
  }
  return "?";
}

int64_t NpyArray::numel() const {
  int64_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

namespace {

template <class T>
T load(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

template <class Out>
std::vector<Out> convert(const NpyArray& a) {
  const std::size_t n = static_cast<std::size_t>(a.numel());
  std::vector<Out> out(n);
  const char* p = a.data.data();
  for (std::size_t i = 0; i < n; ++i) {
    switch (a.dtype) {
      case DType::Bool: out[i] = static_cast<Out>(p[i] != 0); break;
      case DType::Int8: out[i] = static_cast<Out>(load<int8_t>(p + i)); break;
      case DType::UInt8: out[i] = static_cast<Out>(load<uint8_t>(p + i)); break;
      case DType::Int16: out[i] = static_cast<Out>(load<int16_t>(p + 2 * i)); break;
      case DType::UInt16: out[i] = static_cast<Out>(load<uint16_t>(p + 2 * i)); break;
      case DType::Int32: out[i] = static_cast<Out>(load<int32_t>(p + 4 * i)); break;
      case DType::UInt32: out[i] = static_cast<Out>(load<uint32_t>(p + 4 * i)); break;
      case DType::Int64: out[i] = static_cast<Out>(load<int64_t>(p + 8 * i)); break;
      case DType::UInt64: out[i] = static_cast<Out>(load<uint64_t>(p + 8 * i)); break;
      case DType::Float32: out[i] = static_cast<Out>(load<float>(p + 4 * i)); break;
      case DType::Float64: out[i] = static_cast<Out>(load<double>(p + 8 * i)); break;
    }
  }
  return out;
}

// Tokens of the header dict literal: {'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), }
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& context) : s_(text), context_(context) {}

  void parse(std::string& descr, bool& fortran, std::vector<int64_t>& shape) {
    bool have_descr = false, have_order = false, have_shape = false;
    expect('{');
    while (true) {
      skip();
      if (peek() == '}') break;
      const std::string key = quoted();
      expect(':');
      if (key == "descr") {
        skip();
        if (peek() != '\'' && peek() != '"') fail("structured dtypes are not supported");
        descr = quoted();
        have_descr = true;
      } else if (key == "fortran_order") {
        fortran = word() == "True";
        have_order = true;
      } else if (key == "shape") {
        expect('(');
        while (true) {
          skip();
          if (peek() == ')') break;
          const auto d = parse_int(word());
          if (!d || *d < 0) fail("bad dimension in the shape");
          shape.push_back(*d);
          skip();
          if (peek() == ',') ++i_;
        }
        expect(')');
        have_shape = true;
      } else {
        fail("unexpected header key '" + key + "'");
      }
      skip();
      if (peek() == ',') ++i_;
    }
    if (!have_descr || !have_order || !have_shape) fail("header lacks descr, fortran_order or shape");
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw DataError(context_ + ": malformed .npy header: " + what); }
  void skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  char peek() {
    if (i_ >= s_.size()) fail("unexpected end");
    return s_[i_];
  }
  void expect(char c) {
    skip();
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++i_;
  }
  std::string quoted() {
    skip();
    const char q = peek();
    if (q != '\'' && q != '"') fail("expected a quoted string");
    const auto end = s_.find(q, i_ + 1);
    if (end == std::string_view::npos) fail("unterminated string");
    std::string out(s_.substr(i_ + 1, end - i_ - 1));
    i_ = end + 1;
    return out;
  }
  std::string word() {
    skip();
    const std::size_t start = i_;
    while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) || s_[i_] == '-')) ++i_;
    if (i_ == start) fail("expected a value");
    return std::string(s_.substr(start, i_ - start));
  }

  std::string_view s_;
  const std::string& context_;
  std::size_t i_ = 0;
};

DType parse_descr(const std::string& d, bool& big_endian, const std::string& context) {
  if (d.size() < 3) throw DataError(context + ": unsupported .npy dtype '" + d + "'");
  const char order = d[0];
  const std::string code = d.substr(1);
  big_endian = order == '>';
  if (order != '<' && order != '>' && order != '|' && order != '=') {
    throw DataError(context + ": unsupported .npy byte order in '" + d + "'");
  }
  static const std::pair<const char*, DType> table[] = {
      {"b1", DType::Bool},   {"i1", DType::Int8},   {"u1", DType::UInt8},   {"i2", DType::Int16},
      {"u2", DType::UInt16}, {"i4", DType::Int32},  {"u4", DType::UInt32},  {"i8", DType::Int64},
      {"u8", DType::UInt64}, {"f4", DType::Float32}, {"f8", DType::Float64}};
  for (const auto& [name, type] : table) {
    if (code == name) return type;
  }
  throw DataError(context + ": unsupported .npy dtype '" + d + "' (numbers and booleans only)");
}

}  // namespace

std::vector<double> NpyArray::as_doubles() const { return convert<double>(*this); }
std::vector<int64_t> NpyArray::as_ints() const {
  if (dtype == DType::Float32 || dtype == DType::Float64) {
    // Integer-valued float arrays (e.g. actions saved as floats) convert only if exact.
    const auto d = as_doubles();
    std::vector<int64_t> out(d.size());
    for (std::size_t i = 0; i < d.size(); ++i) {
      if (!(d[i] == std::floor(d[i])) || std::abs(d[i]) > 9e15) {
        throw DataError("array element " + std::to_string(i) + " = " + format_double(d[i]) + " is not an integer");
      }
      out[i] = static_cast<int64_t>(d[i]);
    }
    return out;
  }
  return convert<int64_t>(*this);
}

namespace {
template <class T>
NpyArray from_values(DType dtype, const std::vector<T>& values, std::vector<int64_t> shape) {
  NpyArray a;
  a.dtype = dtype;
  a.shape = std::move(shape);
  a.data.assign(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
  return a;
}
}  // namespace

NpyArray NpyArray::from_floats(const std::vector<float>& values, std::vector<int64_t> shape) {
  return from_values(DType::Float32, values, std::move(shape));
}

NpyArray NpyArray::from_ints(const std::vector<int64_t>& values, std::vector<int64_t> shape) {
  return from_values(DType::Int64, values, std::move(shape));
}

NpyArray NpyArray::from_bools(const std::vector<uint8_t>& values, std::vector<int64_t> shape) {
  NpyArray a;
  a.dtype = DType::Bool;
  a.shape = std::move(shape);
  a.data.reserve(values.size());
  for (auto v : values) a.data += static_cast<char>(v ? 1 : 0);
  return a;
}

NpyArray parse_npy(std::string_view bytes, const std::string& context) {
  ByteReader in(bytes, context);
  if (bytes.size() < 10 || bytes.substr(0, 6) != std::string_view("\x93NUMPY", 6)) {
    throw DataError(context + ": not a .npy array (bad magic)");
  }
  in.seek(6);
  const uint8_t major = in.u8();
  in.u8();  // minor
  uint64_t header_len = 0;
  if (major == 1) {
    header_len = in.le16();
  } else if (major == 2 || major == 3) {
    header_len = in.le32();
  } else {
    in.fail("unsupported .npy format version " + std::to_string(major));
  }
  if (header_len > in.remaining()) in.fail("truncated .npy header");
  const std::string_view header = in.bytes(static_cast<std::size_t>(header_len));
  std::string descr;
  bool fortran = false;
  NpyArray a;
  HeaderParser(header, context).parse(descr, fortran, a.shape);
  if (fortran && a.shape.size() > 1) throw DataError(context + ": Fortran-ordered .npy arrays are not supported");
  bool big_endian = false;
  a.dtype = parse_descr(descr, big_endian, context);
  // Overflow-safe element count.
  uint64_t n = 1;
  for (auto d : a.shape) {
    if (d != 0 && n > std::numeric_limits<uint64_t>::max() / static_cast<uint64_t>(d)) in.fail("array shape overflows");
    n *= static_cast<uint64_t>(d);
  }
  const std::size_t item = dtype_size(a.dtype);
  if (n > in.remaining() / item) {
    in.fail("truncated .npy data: shape needs " + std::to_string(n) + " elements of " + std::to_string(item) +
            " bytes, " + std::to_string(in.remaining()) + " bytes left");
  }
  a.data = std::string(in.bytes(static_cast<std::size_t>(n * item)));
  if (big_endian && item > 1) {
    for (std::size_t i = 0; i < a.data.size(); i += item) std::reverse(a.data.begin() + i, a.data.begin() + i + item);
  }
  return a;
}

std::string write_npy(const NpyArray& a) {
  std::string shape = "(";
  for (std::size_t i = 0; i < a.shape.size(); ++i) shape += std::to_string(a.shape[i]) + (a.shape.size() == 1 ? "," : (i + 1 < a.shape.size() ? ", " : ""));
  shape += ")";
  std::string header = "{'descr': '" + dtype_descr(a.dtype) + "', 'fortran_order': False, 'shape': " + shape + ", }";
  // magic(6) + version(2) + length(2) + header + '\n' is padded to a multiple of 64.
  const std::size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  put_le16(out, static_cast<uint16_t>(header.size()));
  out += header;
  out += a.data;
  return out;
}

NpzFile NpzFile::open(const std::string& path) { return from_bytes(read_file(path), path); }

NpzFile NpzFile::from_bytes(std::string bytes, std::string context) {
  NpzFile f;
  f.bytes_ = std::make_shared<const std::string>(std::move(bytes));
  f.context_ = std::move(context);
  f.zip_ = std::make_shared<const ZipReader>(*f.bytes_, f.context_);
  return f;
}

std::vector<std::string> NpzFile::names() const {
  std::vector<std::string> out;
  for (const auto& e : zip_->entries()) {
    out.push_back(ends_with(e.name, ".npy") ? e.name.substr(0, e.name.size() - 4) : e.name);
  }
  return out;
}

bool NpzFile::has(const std::string& name) const { return zip_->find(name + ".npy") != nullptr; }

NpyArray NpzFile::get(const std::string& name) const {
  const ZipEntry* e = zip_->find(name + ".npy");
  if (!e) throw DataError(context_ + ": no array '" + name + "' (has: " + join(names(), ", ") + ")");
  return parse_npy(zip_->read(*e), context_ + ": array '" + name + "'");
}

std::string write_npz(const std::vector<std::pair<std::string, NpyArray>>& arrays) {
  ZipWriter zip;
  for (const auto& [name, array] : arrays) zip.add(name + ".npy", write_npy(array));
  return zip.finish();
}

}  // namespace nco::io
