#include "io/binary.h"
#include "io/pickle.h"

namespace nco::io::pickle {

Writer::Writer() {
  out_ += static_cast<char>(0x80);
  out_ += static_cast<char>(4);
}

Writer& Writer::none() {
  out_ += 'N';
  return *this;
}

Writer& Writer::boolean(bool v) {
  out_ += static_cast<char>(v ? 0x88 : 0x89);
  return *this;
}

Writer& Writer::integer(int64_t v) {
  if (v >= 0 && v < 256) {
    out_ += 'K';
    out_ += static_cast<char>(v);
  } else if (v >= INT32_MIN && v <= INT32_MAX) {
    out_ += 'J';
    put_le32(out_, static_cast<uint32_t>(static_cast<int32_t>(v)));
  } else {
    out_ += static_cast<char>(0x8a);  // LONG1, 8 bytes two's complement
    out_ += static_cast<char>(8);
    put_le64(out_, static_cast<uint64_t>(v));
  }
  return *this;
}

Writer& Writer::number(double v) {
  out_ += 'G';
  put_be_f64(out_, v);
  return *this;
}

Writer& Writer::str(std::string_view v) {
  if (v.size() < 256) {
    out_ += static_cast<char>(0x8c);
    out_ += static_cast<char>(v.size());
  } else {
    out_ += 'X';
    put_le32(out_, static_cast<uint32_t>(v.size()));
  }
  out_.append(v.data(), v.size());
  return *this;
}

Writer& Writer::bytes(std::string_view v) {
  if (v.size() < 256) {
    out_ += 'C';
    out_ += static_cast<char>(v.size());
  } else {
    out_ += 'B';
    put_le32(out_, static_cast<uint32_t>(v.size()));
  }
  out_.append(v.data(), v.size());
  return *this;
}

Writer& Writer::mark() {
  out_ += '(';
  return *this;
}

Writer& Writer::empty_list() {
  out_ += ']';
  return *this;
}

Writer& Writer::appends() {
  out_ += 'e';
  return *this;
}

Writer& Writer::tuple() {
  out_ += 't';
  return *this;
}

Writer& Writer::empty_tuple() {
  out_ += ')';
  return *this;
}

Writer& Writer::empty_dict() {
  out_ += '}';
  return *this;
}

Writer& Writer::setitems() {
  out_ += 'u';
  return *this;
}

Writer& Writer::global(std::string_view module, std::string_view name) {
  str(module);
  str(name);
  out_ += static_cast<char>(0x93);  // STACK_GLOBAL
  return *this;
}

Writer& Writer::reduce() {
  out_ += 'R';
  return *this;
}

Writer& Writer::build() {
  out_ += 'b';
  return *this;
}

Writer& Writer::persistent_id() {
  out_ += 'Q';
  return *this;
}

Writer& Writer::float_list(const double* values, std::size_t n) {
  empty_list();
  // APPENDS batches of at most 1000, as CPython does, keep the stack small for any reader.
  for (std::size_t start = 0; start < n; start += 1000) {
    mark();
    for (std::size_t i = start; i < n && i < start + 1000; ++i) number(values[i]);
    appends();
  }
  return *this;
}

std::string Writer::finish() {
  out_ += '.';
  return std::move(out_);
}

}  // namespace nco::io::pickle
