// libjpeg reports errors through a callback that must not return; it
// longjmps back to the decode or encode function. Those functions hold
// only trivially destructible state between setjmp and the library calls,
// so the jump skips no destructor.
#include "actioncache/policy_grpc/jpeg.h"

#include <csetjmp>
#include <cstdio>
#include <cstring>

#include <jpeglib.h>

#include "absl/strings/str_cat.h"

namespace actioncache::policy_grpc {
namespace {

struct ErrorManager {
  jpeg_error_mgr pub;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void OnError(j_common_ptr cinfo) {
  auto* err = reinterpret_cast<ErrorManager*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, err->message);
  std::longjmp(err->jump, 1);
}

void Silence(j_common_ptr, int) {}

}  // namespace

absl::StatusOr<engine::HostTensor> DecodeJpeg(const std::string& bytes) {
  jpeg_decompress_struct cinfo;
  ErrorManager err;
  cinfo.err = jpeg_std_error(&err.pub);
  err.pub.error_exit = OnError;
  err.pub.emit_message = Silence;
  engine::HostTensor out;
  out.dtype = engine::DType::kUInt8;
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&cinfo);
    return absl::InvalidArgumentError(
        absl::StrCat("bad JPEG: ", err.message));
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, reinterpret_cast<const unsigned char*>(bytes.data()),
               bytes.size());
  jpeg_read_header(&cinfo, TRUE);
  if (cinfo.image_width > kMaxJpegSide || cinfo.image_height > kMaxJpegSide) {
    jpeg_destroy_decompress(&cinfo);
    return absl::InvalidArgumentError("JPEG is larger than 4096 pixels a side");
  }
  cinfo.out_color_space = JCS_RGB;
  jpeg_start_decompress(&cinfo);
  const size_t stride = static_cast<size_t>(cinfo.output_width) * 3;
  out.shape = {cinfo.output_height, cinfo.output_width, 3};
  out.data.resize(stride * cinfo.output_height);
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = reinterpret_cast<JSAMPROW>(&out.data[cinfo.output_scanline *
                                                         stride]);
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  return out;
}

absl::StatusOr<std::string> EncodeJpeg(const engine::HostTensor& rgb,
                                       int quality) {
  if (rgb.dtype != engine::DType::kUInt8 || rgb.shape.size() != 3 ||
      rgb.shape[2] != 3 ||
      rgb.data.size() != static_cast<size_t>(rgb.shape[0] * rgb.shape[1] * 3)) {
    return absl::InvalidArgumentError("EncodeJpeg needs uint8 [H, W, 3]");
  }
  jpeg_compress_struct cinfo;
  ErrorManager err;
  cinfo.err = jpeg_std_error(&err.pub);
  err.pub.error_exit = OnError;
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  if (setjmp(err.jump)) {
    jpeg_destroy_compress(&cinfo);
    std::free(buffer);
    return absl::InternalError(absl::StrCat("JPEG encode: ", err.message));
  }
  jpeg_create_compress(&cinfo);
  jpeg_mem_dest(&cinfo, &buffer, &size);
  cinfo.image_width = static_cast<JDIMENSION>(rgb.shape[1]);
  cinfo.image_height = static_cast<JDIMENSION>(rgb.shape[0]);
  cinfo.input_components = 3;
  cinfo.in_color_space = JCS_RGB;
  jpeg_set_defaults(&cinfo);
  jpeg_set_quality(&cinfo, quality, TRUE);
  jpeg_start_compress(&cinfo, TRUE);
  const size_t stride = static_cast<size_t>(rgb.shape[1]) * 3;
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = reinterpret_cast<JSAMPROW>(
        const_cast<char*>(&rgb.data[cinfo.next_scanline * stride]));
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  std::string out(reinterpret_cast<char*>(buffer), size);
  std::free(buffer);
  return out;
}

}  // namespace actioncache::policy_grpc
