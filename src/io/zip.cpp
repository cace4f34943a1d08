#include "io/zip.h"

#include <zlib.h>

#include <algorithm>

#include "core/error.h"
#include "io/binary.h"

namespace nco::io {

namespace {

constexpr uint32_t kLocalSig = 0x04034b50;
constexpr uint32_t kCentralSig = 0x02014b50;
constexpr uint32_t kEndSig = 0x06054b50;
constexpr uint32_t kZip64EndSig = 0x06064b50;
constexpr uint32_t kZip64LocatorSig = 0x07064b50;
constexpr uint32_t k32Max = 0xffffffffu;

// Deflate cannot expand data by more than ~1032x; anything claiming more is corrupt (or a bomb).
constexpr uint64_t kMaxDeflateRatio = 1032;

uint32_t crc_of(std::string_view data) {
  uLong crc = ::crc32(0L, Z_NULL, 0);
  std::size_t pos = 0;
  while (pos < data.size()) {
    const uInt chunk = static_cast<uInt>(std::min<std::size_t>(data.size() - pos, 1u << 30));
    crc = ::crc32(crc, reinterpret_cast<const Bytef*>(data.data() + pos), chunk);
    pos += chunk;
  }
  return static_cast<uint32_t>(crc);
}

}  // namespace

ZipReader::ZipReader(std::string_view archive, std::string context) : archive_(archive), context_(std::move(context)) {
  ByteReader in(archive_, context_);
  if (archive_.size() < 22) in.fail("not a zip archive (too short)");
  // The end-of-central-directory record sits in the last 22 + 65535 (comment) bytes.
  std::size_t end = std::string_view::npos;
  const std::size_t lowest = archive_.size() > 22 + 65535 ? archive_.size() - 22 - 65535 : 0;
  for (std::size_t p = archive_.size() - 22 + 1; p-- > lowest;) {
    in.seek(p);
    if (in.le32() == kEndSig) {
      end = p;
      break;
    }
  }
  if (end == std::string_view::npos) in.fail("not a zip archive (no end-of-central-directory record)");
  in.seek(end + 10);
  uint64_t count = in.le16();
  uint64_t cd_size = in.le32();
  uint64_t cd_offset = in.le32();
  if ((count == 0xffff || cd_size == k32Max || cd_offset == k32Max) && end >= 20) {
    in.seek(end - 20);
    if (in.le32() == kZip64LocatorSig) {
      in.le32();  // disk
      const uint64_t z64_end = in.le64();
      in.seek(z64_end);
      if (in.le32() != kZip64EndSig) in.fail("corrupt zip64 end-of-central-directory record");
      in.le64();  // record size
      in.le16();  // version made by
      in.le16();  // version needed
      in.le32();  // disk
      in.le32();  // disk with cd
      in.le64();  // entries on this disk
      count = in.le64();
      cd_size = in.le64();
      cd_offset = in.le64();
    }
  }
  if (cd_offset > archive_.size() || cd_size > archive_.size() - cd_offset) {
    in.fail("corrupt zip: the central directory lies outside the file");
  }
  // Each central entry takes at least 46 bytes; a larger count is corrupt.
  if (count > cd_size / 46) in.fail("corrupt zip: " + std::to_string(count) + " entries cannot fit in the central directory");
  in.seek(cd_offset);
  for (uint64_t i = 0; i < count; ++i) {
    if (in.le32() != kCentralSig) in.fail("corrupt zip: bad central directory entry " + std::to_string(i));
    ZipEntry e;
    in.le16();  // version made by
    in.le16();  // version needed
    const uint16_t flags = in.le16();
    e.method = in.le16();
    in.le16();  // time
    in.le16();  // date
    e.crc32 = in.le32();
    e.compressed_size = in.le32();
    e.uncompressed_size = in.le32();
    const uint16_t name_len = in.le16();
    const uint16_t extra_len = in.le16();
    const uint16_t comment_len = in.le16();
    in.le16();  // disk start
    in.le16();  // internal attributes
    in.le32();  // external attributes
    e.local_header_offset = in.le32();
    e.name = std::string(in.bytes(name_len));
    ByteReader extra(in.bytes(extra_len), context_ + " (zip extra field of '" + e.name + "')");
    while (extra.remaining() >= 4) {
      const uint16_t id = extra.le16();
      const uint16_t size = extra.le16();
      ByteReader field(extra.bytes(size), extra.context());
      if (id != 0x0001) continue;  // zip64 extended information, fields present only where saturated
      if (e.uncompressed_size == k32Max) e.uncompressed_size = field.le64();
      if (e.compressed_size == k32Max) e.compressed_size = field.le64();
      if (e.local_header_offset == k32Max) e.local_header_offset = field.le64();
    }
    in.bytes(comment_len);
    if (flags & 0x1) in.fail("zip entry '" + e.name + "' is encrypted");
    if (e.method != 0 && e.method != 8) {
      in.fail("zip entry '" + e.name + "' uses compression method " + std::to_string(e.method) + " (only stored and deflate)");
    }
    entries_.push_back(std::move(e));
  }
}

const ZipEntry* ZipReader::find(std::string_view name) const {
  for (const auto& e : entries_) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

std::string ZipReader::read(const ZipEntry& e) const {
  ByteReader in(archive_, context_ + " (zip entry '" + e.name + "')");
  in.seek(e.local_header_offset);
  if (in.le32() != kLocalSig) in.fail("corrupt zip: bad local header");
  in.bytes(22);  // version, flags, method, time, date, crc, sizes (the central directory is authoritative)
  const uint16_t name_len = in.le16();
  const uint16_t extra_len = in.le16();  // numpy writes a 20-byte zip64 extra field here
  in.bytes(name_len);
  in.bytes(extra_len);
  if (e.compressed_size > in.remaining()) in.fail("truncated: the entry's data runs past the end of the file");
  const std::string_view packed = in.bytes(static_cast<std::size_t>(e.compressed_size));
  std::string data;
  if (e.method == 0) {
    if (e.compressed_size != e.uncompressed_size) in.fail("corrupt zip: stored entry with differing sizes");
    data.assign(packed.data(), packed.size());
  } else {
    if (e.uncompressed_size > kMaxDeflateRatio * e.compressed_size + 1024) {
      in.fail("corrupt zip: implausible uncompressed size " + std::to_string(e.uncompressed_size));
    }
    if (packed.size() >= k32Max || e.uncompressed_size >= k32Max) in.fail("deflated entries above 4 GiB are not supported");
    data.resize(static_cast<std::size_t>(e.uncompressed_size));
    z_stream zs{};
    if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) in.fail("zlib initialisation failed");
    zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(packed.data()));
    zs.avail_in = static_cast<uInt>(packed.size());
    zs.next_out = reinterpret_cast<Bytef*>(data.data());
    zs.avail_out = static_cast<uInt>(data.size());
    const int rc = inflate(&zs, Z_FINISH);
    const uint64_t produced = zs.total_out;
    inflateEnd(&zs);
    if (rc != Z_STREAM_END || produced != e.uncompressed_size) {
      in.fail("corrupt zip: deflate stream is damaged or has the wrong length");
    }
  }
  if (crc_of(data) != e.crc32) in.fail("corrupt zip: CRC-32 mismatch");
  return data;
}

void ZipWriter::add(const std::string& name, std::string_view data) {
  if (data.size() >= k32Max || out_.size() >= k32Max) throw Error("zip writer: entries above 4 GiB are not supported");
  const uint32_t crc = crc_of(data);
  const uint32_t offset = static_cast<uint32_t>(out_.size());
  auto common = [&](std::string& s) {
    put_le16(s, 20);  // version needed
    put_le16(s, 0);   // flags
    put_le16(s, 0);   // stored
    put_le16(s, 0);   // time
    put_le16(s, 0x21);  // date: 1980-01-01
    put_le32(s, crc);
    put_le32(s, static_cast<uint32_t>(data.size()));
    put_le32(s, static_cast<uint32_t>(data.size()));
    put_le16(s, static_cast<uint16_t>(name.size()));
    put_le16(s, 0);  // extra
  };
  put_le32(out_, kLocalSig);
  common(out_);
  out_ += name;
  out_.append(data.data(), data.size());

  put_le32(central_, kCentralSig);
  put_le16(central_, 20);  // version made by
  common(central_);
  put_le16(central_, 0);  // comment
  put_le16(central_, 0);  // disk
  put_le16(central_, 0);  // internal attributes
  put_le32(central_, 0);  // external attributes
  put_le32(central_, offset);
  central_ += name;
  ++count_;
}

std::string ZipWriter::finish() {
  const uint32_t cd_offset = static_cast<uint32_t>(out_.size());
  out_ += central_;
  put_le32(out_, kEndSig);
  put_le16(out_, 0);
  put_le16(out_, 0);
  put_le16(out_, count_);
  put_le16(out_, count_);
  put_le32(out_, static_cast<uint32_t>(central_.size()));
  put_le32(out_, cd_offset);
  put_le16(out_, 0);
  return std::move(out_);
}

}  // namespace nco::io
