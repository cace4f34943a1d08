#include <catch2/catch.hpp>

#include <zlib.h>

#include "core/error.h"
#include "io/binary.h"
#include "io/npy.h"
#include "io/zip.h"

using namespace nco;
using namespace nco::io;

namespace {

// A zip with one deflated entry whose local header carries a zip64 extra field, as numpy writes.
std::string deflated_zip_with_zip64_extra(const std::string& name, const std::string& data) {
  z_stream zs{};
  deflateInit2(&zs, Z_DEFAULT_COMPRESSION, Z_DEFLATED, -MAX_WBITS, 8, Z_DEFAULT_STRATEGY);
  std::string packed(deflateBound(&zs, data.size()), '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(data.size());
  zs.next_out = reinterpret_cast<Bytef*>(packed.data());
  zs.avail_out = static_cast<uInt>(packed.size());
  deflate(&zs, Z_FINISH);
  packed.resize(zs.total_out);
  deflateEnd(&zs);
  const uint32_t crc = static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(data.data()), static_cast<uInt>(data.size())));
  std::string extra;  // id 0x0001, 16 bytes: uncompressed and compressed size
  put_le16(extra, 1);
  put_le16(extra, 16);
  put_le64(extra, data.size());
  put_le64(extra, packed.size());
  std::string out;
  put_le32(out, 0x04034b50);
  put_le16(out, 45);
  put_le16(out, 0);
  put_le16(out, 8);
  put_le32(out, 0);
  put_le32(out, crc);
  put_le32(out, 0xffffffff);
  put_le32(out, 0xffffffff);
  put_le16(out, static_cast<uint16_t>(name.size()));
  put_le16(out, static_cast<uint16_t>(extra.size()));
  out += name + extra + packed;
  const auto cd = static_cast<uint32_t>(out.size());
  put_le32(out, 0x02014b50);
  put_le16(out, 45);
  put_le16(out, 45);
  put_le16(out, 0);
  put_le16(out, 8);
  put_le32(out, 0);
  put_le32(out, crc);
  put_le32(out, static_cast<uint32_t>(packed.size()));
  put_le32(out, static_cast<uint32_t>(data.size()));
  put_le16(out, static_cast<uint16_t>(name.size()));
  for (int i = 0; i < 4; ++i) put_le16(out, 0);  // extra, comment, disk, internal attributes
  put_le32(out, 0);
  put_le32(out, 0);
  out += name;
  const auto cd_size = static_cast<uint32_t>(out.size() - cd);
  put_le32(out, 0x06054b50);
  put_le16(out, 0);
  put_le16(out, 0);
  put_le16(out, 1);
  put_le16(out, 1);
  put_le32(out, cd_size);
  put_le32(out, cd);
  put_le16(out, 0);
  return out;
}

}  // namespace

TEST_CASE(".npy round trip keeps dtype, shape and values") {
  const auto a = NpyArray::from_floats({1.5f, -2.0f, 3.25f, 0.0f, 7.0f, 8.5f}, {2, 3});
  const std::string image = write_npy(a);
  CHECK(image.substr(0, 6) == "\x93NUMPY");
  CHECK((image.size() - a.data.size()) % 64 == 0);  // header padded like numpy's
  const NpyArray b = parse_npy(image, "a.npy");
  CHECK(b.dtype == DType::Float32);
  CHECK(b.shape == std::vector<int64_t>{2, 3});
  CHECK(b.as_doubles() == std::vector<double>{1.5, -2.0, 3.25, 0.0, 7.0, 8.5});
  const NpyArray flags = parse_npy(write_npy(NpyArray::from_bools({1, 0, 1}, {3})), "b.npy");
  CHECK(flags.dtype == DType::Bool);
  CHECK(flags.as_ints() == std::vector<int64_t>{1, 0, 1});
  const NpyArray scalar = parse_npy(write_npy(NpyArray::from_ints({42}, {})), "s.npy");
  CHECK(scalar.shape.empty());
  CHECK(scalar.numel() == 1);
  CHECK(scalar.as_ints() == std::vector<int64_t>{42});
}

TEST_CASE(".npy headers as other numpy versions write them") {
  // Version 2.0 header, big-endian int32, no trailing comma.
  std::string header = "{'descr': '>i4', 'fortran_order': False, 'shape': (2,)}";
  header += std::string(64 - (12 + header.size() + 1) % 64, ' ') + "\n";
  std::string image("\x93NUMPY\x02\x00", 8);
  put_le32(image, static_cast<uint32_t>(header.size()));
  image += header;
  image += std::string("\x00\x00\x00\x05\xff\xff\xff\xfe", 8);
  CHECK(parse_npy(image, "be.npy").as_ints() == std::vector<int64_t>{5, -2});
}

TEST_CASE("bad .npy images are data errors") {
  const std::string good = write_npy(NpyArray::from_floats({1, 2, 3, 4}, {4}));
  CHECK_THROWS_WITH(parse_npy("not numpy", "x.npy"), Catch::Contains("bad magic"));
  CHECK_THROWS_WITH(parse_npy(good.substr(0, good.size() - 1), "x.npy"), Catch::Contains("truncated .npy data"));
  std::string bad_dtype = good;
  bad_dtype.replace(bad_dtype.find("<f4"), 3, "<U4");
  CHECK_THROWS_WITH(parse_npy(bad_dtype, "x.npy"), Catch::Contains("unsupported .npy dtype '<U4'"));
  std::string fortran = write_npy(NpyArray::from_floats({1, 2, 3, 4}, {2, 2}));
  fortran.replace(fortran.find("False"), 5, "True ");
  CHECK_THROWS_WITH(parse_npy(fortran, "x.npy"), Catch::Contains("Fortran"));
  std::string huge = good;
  huge.replace(huge.find("(4,)"), 4, "(9999999999999,)");
  CHECK_THROWS_AS(parse_npy(huge, "x.npy"), DataError);
}

TEST_CASE(".npz round trip through our writer") {
  const std::string image =
      write_npz({{"locs", NpyArray::from_floats({0.1f, 0.2f}, {1, 1, 2})}, {"costs", NpyArray::from_floats({-3.5f}, {1})}});
  const NpzFile f = NpzFile::from_bytes(image, "rt.npz");
  CHECK(f.names() == std::vector<std::string>{"locs", "costs"});
  CHECK(f.has("costs"));
  CHECK_FALSE(f.has("actions"));
  CHECK(f.get("costs").as_doubles() == std::vector<double>{-3.5});
  CHECK_THROWS_WITH(f.get("actions"), Catch::Contains("no array 'actions' (has: locs, costs)"));
}

TEST_CASE("deflated entries with numpy's zip64 local extra field") {
  const std::string npy = write_npy(NpyArray::from_ints({1, 2, 3, 4, 5, 6, 7, 8}, {8}));
  const std::string image = deflated_zip_with_zip64_extra("actions.npy", npy);
  const NpzFile f = NpzFile::from_bytes(image, "deflated.npz");
  CHECK(f.get("actions").as_ints() == std::vector<int64_t>{1, 2, 3, 4, 5, 6, 7, 8});
}

TEST_CASE("truncated, corrupt or foreign zips are data errors") {
  const std::string image = write_npz({{"x", NpyArray::from_floats({1, 2, 3}, {3})}});
  for (std::size_t n : {std::size_t{0}, std::size_t{10}, image.size() / 2, image.size() - 1}) {
    CHECK_THROWS_AS(NpzFile::from_bytes(image.substr(0, n), "cut.npz").get("x"), DataError);
  }
  std::string flipped = image;
  flipped[40] ^= 0x55;  // inside the stored .npy payload -> CRC mismatch (or a broken header)
  CHECK_THROWS_AS(NpzFile::from_bytes(flipped, "flip.npz").get("x"), DataError);
  CHECK_THROWS_WITH(NpzFile::from_bytes("PK\x03\x04 definitely not a zip archive", "junk.npz"),
                    Catch::Contains("junk.npz"));
  const std::string deflated = deflated_zip_with_zip64_extra("a.npy", write_npy(NpyArray::from_ints({1}, {1})));
  std::string bomb = deflated;
  // Claim a 4 GB uncompressed size in the central directory: rejected before allocating.
  const auto cd = bomb.find(std::string("\x50\x4b\x01\x02", 4));
  bomb.replace(cd + 24, 4, std::string("\xfe\xff\xff\xff", 4));
  CHECK_THROWS_AS(NpzFile::from_bytes(bomb, "bomb.npz").get("a"), DataError);
}
