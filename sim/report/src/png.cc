#include "actioncache/report/png.h"

#include <zlib.h>

#include <cstdint>

#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/report/table.h"

namespace actioncache::report {
namespace {

constexpr absl::string_view kSignature("\x89PNG\r\n\x1a\n", 8);

void AppendU32(std::string* out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) {
    out->push_back(static_cast<char>((v >> shift) & 0xFF));
  }
}

// Length, type, data, then the CRC-32 of type and data.
void AppendChunk(std::string* out, absl::string_view type,
                 absl::string_view data) {
  AppendU32(out, static_cast<uint32_t>(data.size()));
  const std::string body = absl::StrCat(type, data);
  out->append(body);
  uLong crc = crc32(0L, Z_NULL, 0);
  crc = crc32(crc, reinterpret_cast<const Bytef*>(body.data()),
              static_cast<uInt>(body.size()));
  AppendU32(out, static_cast<uint32_t>(crc));
}

std::string Header(const Image& image) {
  std::string ihdr;
  AppendU32(&ihdr, static_cast<uint32_t>(image.width()));
  AppendU32(&ihdr, static_cast<uint32_t>(image.height()));
  // Bit depth 8, colour type 2 (RGB), compression 0, filter 0, interlace 0.
  ihdr.append({8, 2, 0, 0, 0});
  return ihdr;
}

// Each scanline is a filter-type byte (0: none) and the row's RGB bytes.
std::string Scanlines(const Image& image) {
  const size_t row_bytes = static_cast<size_t>(image.width()) * 3;
  std::string raw;
  raw.reserve((row_bytes + 1) * image.height());
  const char* pixels = reinterpret_cast<const char*>(image.pixels().data());
  for (int y = 0; y < image.height(); ++y) {
    raw.push_back('\0');
    raw.append(pixels + y * row_bytes, row_bytes);
  }
  return raw;
}

absl::StatusOr<std::string> Deflate(const std::string& raw) {
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::string out(size, '\0');
  const int rc = compress2(reinterpret_cast<Bytef*>(out.data()), &size,
                           reinterpret_cast<const Bytef*>(raw.data()),
                           static_cast<uLong>(raw.size()), Z_BEST_COMPRESSION);
  if (rc != Z_OK) {
    return absl::InternalError(absl::StrCat("zlib compress2 failed: ", rc));
  }
  out.resize(size);
  return out;
}

}  // namespace

absl::StatusOr<std::string> EncodePng(const Image& image) {
  if (image.width() < 1 || image.height() < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("PNG needs a non-empty image, got ", image.width(), "x",
                     image.height()));
  }
  ASSIGN_OR_RETURN(const std::string idat, Deflate(Scanlines(image)));
  std::string png(kSignature);
  AppendChunk(&png, "IHDR", Header(image));
  AppendChunk(&png, "IDAT", idat);
  AppendChunk(&png, "IEND", "");
  return png;
}

absl::Status WritePng(const std::string& path, const Image& image) {
  ASSIGN_OR_RETURN(const std::string png, EncodePng(image));
  return WriteFile(path, png);
}

}  // namespace actioncache::report
