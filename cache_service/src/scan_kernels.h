// Dot-product scan kernels behind FlatIndex (internal).
#ifndef ACTIONCACHE_CACHE_SRC_SCAN_KERNELS_H_
#define ACTIONCACHE_CACHE_SRC_SCAN_KERNELS_H_

#include <cstddef>

namespace actioncache::cache {

struct ScanBest {
  size_t row = 0;
  float score = -2.0f;
};

// Row of `keys` (rows x dim, row-major) with the largest dot product with
// `query`; ties go to the lowest row. REQUIRES: rows >= 1.
ScanBest ScanTopOne(const float* keys, size_t rows, int dim,
                    const float* query);

// Dot product of two dim-float vectors with the same kernel as the scans.
float ScanDot(const float* a, const float* b, int dim);

// ScanTopOne for n queries (n x dim) into best[0..n).
void ScanTopOneBatch(const float* keys, size_t rows, int dim,
                     const float* queries, size_t n, ScanBest* best);

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_SRC_SCAN_KERNELS_H_
