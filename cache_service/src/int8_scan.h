// Int8 pre-scan behind FlatIndex (internal).
//
// A lookup reads every key, so its cost is the bytes it reads. Int8 keys
// are a quarter of fp32 (C = 30,000 x 512 B = 15 MB, about what a
// last-level cache holds, where fp32's 60 MB and fp16's 30 MB are not), and
// AVX-512 VNNI multiplies 64 of them per instruction. The approximate
// scores only choose which keys to rescore from the fp32 matrix, so the
// answer stays the exact fp32 top-1.
//
// Exactness. For key k (fp32) the pre-scan stores a per-key scale
// s = max|k_j| / 127 and codes c_j = round(k_j / s) in [-127, 127], so
// k' = s c; the query q is coded as q' = t (256 d + g) with two int8 codes
// per element (Int8Query); the first pass uses only q'' = 256 t d, and
// everything below holds for it with g = 0 and its own f, so the second
// pass runs it again, with the tighter f, on the first one's survivors.
// Computed once, in double, rounded up to float:
//   e_k >= ||k - k'||,  n_k >= ||k|| + e_k >= ||k'||,
//   f   >= ||q - q'||,  n_q >= ||q||.
// Then q.k - q'.k' = q.(k - k') + (q - q').k', so by Cauchy-Schwarz
//   |q.k - q'.k'| <= n_q e_k + f n_k.
// I = sum_j c_j (256 d_j + g_j) = 256 I_d + I_g with I_d, I_g exact int32
// sums (the u8 x s8 sums stay below 255 * 127 * stride < 2^31), and
// q'.k' = s t I. S_k,
// the fp32 scan's score (ScanDot), differs from the real q.k by at most
// d 2^-23 n_q n_k (the float dot-product bound d u / (1 - d u), u = 2^-24,
// for any summation order, covered twice over). So with the approximate
// score A_k = fl(fl(s t) fl(I)) and
//   W_k = n_q e_k + (f + d 2^-23 n_q) n_k + 2^-18,
// |S_k - A_k| <= W_k - 2^-18 for the real A_k, and the 2^-18 covers, on
// each side of the comparison below, the four roundings in A_k and the
// one of A_k +- W_k (all below 4 in magnitude: under 2^-20 in all); the
// 2^-20 relative inflation of f and n_q covers the rounding of W_k. Let
//   LB = max_k (A_k - W_k) <= S_k* for the key k* attaining it,
// so the fp32 maximum S_max >= LB. Every key with A_k + W_k < LB has
// S_k < LB <= S_max: it is not the fp32 argmax, nor tied with it. Every
// other key is rescored with ScanDot, bit-identical to the fp32 scan's
// score of that row, keeping the maximum and, among exact ties, the lowest
// slot: the same entry and the same similarity as the full fp32 scan
// (which keeps the first strict maximum), so the same hit / miss at any
// T_hit. Every LB above, in either pass and over any prefix of the rows,
// is a lower bound on S_max, so dropping a row whenever its A + W falls
// below the best LB so far is safe. (FlatIndex takes the plain fp32 scan
// for a query whose norm is not in (0, 2], where the magnitudes above
// would not hold; keys have unit norm by FlatIndex's contract.)
//
// Thread-safety: the functions below work on caller-owned data and keep
// no state; Int8ScanSupported() is resolved once and safe from any thread.
#ifndef ACTIONCACHE_CACHE_SRC_INT8_SCAN_H_
#define ACTIONCACHE_CACHE_SRC_INT8_SCAN_H_

#include <cstddef>
#include <cstdint>
#include <vector>

namespace actioncache::cache {

// True when the CPU has AVX-512 VNNI (and F, BW, VL), which the kernels
// need.
bool Int8ScanSupported();

// Int8 rows are padded to a multiple of 64 codes (one zmm register).
inline int Int8Stride(int dim) { return (dim + 63) / 64 * 64; }

// Per-key quantisation record (see the proof above).
struct Int8KeyInfo {
  float scale = 0;  // s
  float err = 0;    // e_k >= ||k - s c||
  float norm = 0;   // n_k >= ||k|| + e_k
};

// Writes the codes of `key` (dim floats) into out[0..stride) as unsigned
// bytes c_j + 128 (padding 128, i.e. code 0) and returns s, e_k, n_k. The
// residual k_j - s c_j is one fused multiply-add. Eight elements at a
// time where Int8ScanSupported(), with the same codes as
// QuantizeKeyScalar and bounds that differ only in the order of their
// sums.
Int8KeyInfo QuantizeKey(const float* key, int dim, int stride, uint8_t* out);
// The same, one element at a time: the reference definition.
Int8KeyInfo QuantizeKeyScalar(const float* key, int dim, int stride,
                              uint8_t* out);

// A quantised query, two signed int8 codes per element so that its own
// rounding can be made 256 times finer than the keys': with
// t = max|q_j| / (127 * 256), the coarse code d_j = round(q_j / 256 t) and
// the fine code g_j = clamp(round((q_j - 256 t d_j) / t), -127, 127).
// The first pass scores every key against q'' = 256 t d; the second
// rescores its survivors against q' = t (256 d + g).
struct Int8Query {
  float unit = 0;         // t
  float err_coarse = 0;   // f >= ||q - q''||, inflated by 2^-20 relative
  float err = 0;          // f >= ||q - q'||, inflated by 2^-20 relative
  float norm = 0;         // n_q >= ||q||, inflated by 2^-20 relative
  int32_t offset_d = 0;   // 128 * sum_j d_j, removed from the u8 x s8 sums
  int32_t offset_g = 0;   // 128 * sum_j g_j
};

// Quantises `query` (dim floats) into codes[0..2 stride): d, then g, each
// padded with 0. The residuals q_j - 256 t d_j and q_j - t (256 d_j + g_j)
// are each one fused multiply-add (one rounding). Eight elements at a time
// where Int8ScanSupported(), with the same codes as QuantizeQueryScalar
// and bounds that differ only in the order of their sums.
Int8Query QuantizeQuery(const float* query, int dim, int stride,
                        int8_t* codes);
// The same, one element at a time: the reference definition.
Int8Query QuantizeQueryScalar(const float* query, int dim, int stride,
                              int8_t* codes);

// units[r] = float(sum_j c_rj d_j) for rows [0, rows) of u8 codes at
// `stride` bytes (the integer sum is exact), so q''.k'_r = s_r 256 t
// units[r]. REQUIRES: Int8ScanSupported().
void DotInt8(const uint8_t* keys, size_t rows, int stride,
             const int8_t* codes, const Int8Query& q, float* units);

// DotInt8 for n queries (codes n x 2 stride, queries q[0..n)) into
// units[i * rows + r]; each block of key rows is loaded once for a group
// of queries, and every value equals DotInt8's (exact integer sums).
// REQUIRES: Int8ScanSupported().
void DotInt8Batch(const uint8_t* keys, size_t rows, int stride,
                  const int8_t* codes, const Int8Query* q, size_t n,
                  float* units);

// The per-key quantisation records, one array each, indexed by row.
struct Int8Keys {
  const uint8_t* codes = nullptr;  // rows x stride
  int stride = 0;
  const float* scale = nullptr;
  const float* err = nullptr;
  const float* norm = nullptr;
};

// The keys that may still be the top-1 of one query, with the best lower
// bound on the fp32 maximum seen so far.
struct Int8Survivors {
  std::vector<uint32_t> rows;
  std::vector<float> units;  // DotInt8's value of each row
  std::vector<float> hi;     // its upper bound A + W
  float lb = -8.0f;
};

// Folds DotInt8's units for rows [r0, r0 + m) into `s`: raises s->lb to
// max (A - W) and keeps the rows with A + W >= s->lb. `scratch` holds m
// floats. REQUIRES: Int8ScanSupported().
void Int8Fold(const float* units, size_t r0, size_t m, const Int8Keys& keys,
              int dim, const Int8Query& q, float* scratch, Int8Survivors* s);

// The second pass: drops the survivors below s->lb, rescores the rest
// against the fine codes (`codes` as QuantizeQuery wrote them), raises
// s->lb and drops again. What remains in s->rows are the keys to rescore
// in fp32. REQUIRES: Int8ScanSupported().
void Int8Refine(const Int8Keys& keys, int dim, const int8_t* codes,
                const Int8Query& q, Int8Survivors* s);

}  // namespace actioncache::cache

#endif  // ACTIONCACHE_CACHE_SRC_INT8_SCAN_H_
