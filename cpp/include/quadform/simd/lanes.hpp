// Vehicles in SIMD lanes (issue 13, item 5): `Lanes<N>`, N doubles stepped as one value, and the math that the
// step path's blocks call on their values, overloaded for a plain floating-point scalar and for lanes.
//
// A block templated on its value type (e.g. Eso3<double, Lanes<4>>) keeps its parameters as scalars, shared by
// every lane, and its state as lanes: N vehicles in structure-of-arrays form. Every operation is lane by lane,
// written as loops over N that the compiler turns into packed instructions (SSE2 for the default build, AVX2
// with -mavx2). Branches become selects (`select`, `choose`): both sides are computed, each lane takes its own
// (`choose` computes one side only when the mask is the same in every lane).
//
// For a scalar, each helper is the std:: function it names and `choose` is the branch itself, so a block
// instantiated on double runs exactly the code it ran before this header existed (bit for bit).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include <Eigen/Core>

#if defined(__SSE2__) || defined(__AVX__)
#include <immintrin.h>
#endif

#include "quadform/detail/finite.hpp"
#include "quadform/math.hpp"

// The lanes' operations are a few instructions each: inlined always, or a vehicle-step becomes calls.
#if defined(__GNUC__)
#define QUADFORM_LANE_OP inline __attribute__((always_inline))
#else
#define QUADFORM_LANE_OP inline
#endif

namespace quadform {
namespace simd {

namespace pack {
// The packed instructions lanes are stepped in: AVX (4 doubles) where the build has it and N is a multiple of 4,
// SSE2 (2 doubles, every x86-64) where N is even, else one double at a time. A mask lane is a double whose
// bits are all ones (true) or all zeros (false), as the compare instructions give them.
QUADFORM_LANE_OP double bits_as_double(std::uint64_t b) noexcept {
  double d;
  std::memcpy(&d, &b, sizeof d);
  return d;
}
QUADFORM_LANE_OP std::uint64_t double_as_bits(double d) noexcept {
  std::uint64_t b;
  std::memcpy(&b, &d, sizeof b);
  return b;
}

struct One {
  using T = double;
  static constexpr int kWidth = 1;
  static QUADFORM_LANE_OP T load(const double* p) noexcept { return *p; }
  static QUADFORM_LANE_OP void store(double* p, T x) noexcept { *p = x; }
  static QUADFORM_LANE_OP T set1(double x) noexcept { return x; }
  static QUADFORM_LANE_OP T add(T a, T b) noexcept { return a + b; }
  static QUADFORM_LANE_OP T sub(T a, T b) noexcept { return a - b; }
  static QUADFORM_LANE_OP T mul(T a, T b) noexcept { return a * b; }
  static QUADFORM_LANE_OP T div(T a, T b) noexcept { return a / b; }
  static QUADFORM_LANE_OP T sqrt(T a) noexcept { return std::sqrt(a); }
  static QUADFORM_LANE_OP T min(T a, T b) noexcept { return a < b ? a : b; }  // as MINPD: a < b ? a : b
  static QUADFORM_LANE_OP T max(T a, T b) noexcept { return a > b ? a : b; }  // as MAXPD: a > b ? a : b
  static QUADFORM_LANE_OP T truth(bool m) noexcept { return bits_as_double(m ? ~std::uint64_t(0) : 0); }
  static QUADFORM_LANE_OP T lt(T a, T b) noexcept { return truth(a < b); }
  static QUADFORM_LANE_OP T le(T a, T b) noexcept { return truth(a <= b); }
  static QUADFORM_LANE_OP T gt(T a, T b) noexcept { return truth(a > b); }
  static QUADFORM_LANE_OP T ge(T a, T b) noexcept { return truth(a >= b); }
  static QUADFORM_LANE_OP T eq(T a, T b) noexcept { return truth(a == b); }
  static QUADFORM_LANE_OP T ne(T a, T b) noexcept { return truth(a != b); }
  static QUADFORM_LANE_OP T and_(T a, T b) noexcept { return bits_as_double(double_as_bits(a) & double_as_bits(b)); }
  static QUADFORM_LANE_OP T or_(T a, T b) noexcept { return bits_as_double(double_as_bits(a) | double_as_bits(b)); }
  static QUADFORM_LANE_OP T xor_(T a, T b) noexcept { return bits_as_double(double_as_bits(a) ^ double_as_bits(b)); }
  static QUADFORM_LANE_OP T andnot(T a, T b) noexcept { return bits_as_double(~double_as_bits(a) & double_as_bits(b)); }
  static QUADFORM_LANE_OP int movemask(T a) noexcept { return int(double_as_bits(a) >> 63); }
};

#if defined(__SSE2__)
struct Sse2 {
  using T = __m128d;
  static constexpr int kWidth = 2;
  static QUADFORM_LANE_OP T load(const double* p) noexcept { return _mm_load_pd(p); }
  static QUADFORM_LANE_OP void store(double* p, T x) noexcept { _mm_store_pd(p, x); }
  static QUADFORM_LANE_OP T set1(double x) noexcept { return _mm_set1_pd(x); }
  static QUADFORM_LANE_OP T add(T a, T b) noexcept { return _mm_add_pd(a, b); }
  static QUADFORM_LANE_OP T sub(T a, T b) noexcept { return _mm_sub_pd(a, b); }
  static QUADFORM_LANE_OP T mul(T a, T b) noexcept { return _mm_mul_pd(a, b); }
  static QUADFORM_LANE_OP T div(T a, T b) noexcept { return _mm_div_pd(a, b); }
  static QUADFORM_LANE_OP T sqrt(T a) noexcept { return _mm_sqrt_pd(a); }
  static QUADFORM_LANE_OP T min(T a, T b) noexcept { return _mm_min_pd(a, b); }
  static QUADFORM_LANE_OP T max(T a, T b) noexcept { return _mm_max_pd(a, b); }
  static QUADFORM_LANE_OP T lt(T a, T b) noexcept { return _mm_cmplt_pd(a, b); }
  static QUADFORM_LANE_OP T le(T a, T b) noexcept { return _mm_cmple_pd(a, b); }
  static QUADFORM_LANE_OP T gt(T a, T b) noexcept { return _mm_cmpgt_pd(a, b); }
  static QUADFORM_LANE_OP T ge(T a, T b) noexcept { return _mm_cmpge_pd(a, b); }
  static QUADFORM_LANE_OP T eq(T a, T b) noexcept { return _mm_cmpeq_pd(a, b); }
  static QUADFORM_LANE_OP T ne(T a, T b) noexcept { return _mm_cmpneq_pd(a, b); }
  static QUADFORM_LANE_OP T and_(T a, T b) noexcept { return _mm_and_pd(a, b); }
  static QUADFORM_LANE_OP T or_(T a, T b) noexcept { return _mm_or_pd(a, b); }
  static QUADFORM_LANE_OP T xor_(T a, T b) noexcept { return _mm_xor_pd(a, b); }
  static QUADFORM_LANE_OP T andnot(T a, T b) noexcept { return _mm_andnot_pd(a, b); }
  static QUADFORM_LANE_OP int movemask(T a) noexcept { return _mm_movemask_pd(a); }
};
#endif

#if defined(__AVX__)
struct Avx {
  using T = __m256d;
  static constexpr int kWidth = 4;
  static QUADFORM_LANE_OP T load(const double* p) noexcept { return _mm256_load_pd(p); }
  static QUADFORM_LANE_OP void store(double* p, T x) noexcept { _mm256_store_pd(p, x); }
  static QUADFORM_LANE_OP T set1(double x) noexcept { return _mm256_set1_pd(x); }
  static QUADFORM_LANE_OP T add(T a, T b) noexcept { return _mm256_add_pd(a, b); }
  static QUADFORM_LANE_OP T sub(T a, T b) noexcept { return _mm256_sub_pd(a, b); }
  static QUADFORM_LANE_OP T mul(T a, T b) noexcept { return _mm256_mul_pd(a, b); }
  static QUADFORM_LANE_OP T div(T a, T b) noexcept { return _mm256_div_pd(a, b); }
  static QUADFORM_LANE_OP T sqrt(T a) noexcept { return _mm256_sqrt_pd(a); }
  static QUADFORM_LANE_OP T min(T a, T b) noexcept { return _mm256_min_pd(a, b); }
  static QUADFORM_LANE_OP T max(T a, T b) noexcept { return _mm256_max_pd(a, b); }
  static QUADFORM_LANE_OP T lt(T a, T b) noexcept { return _mm256_cmp_pd(a, b, _CMP_LT_OQ); }
  static QUADFORM_LANE_OP T le(T a, T b) noexcept { return _mm256_cmp_pd(a, b, _CMP_LE_OQ); }
  static QUADFORM_LANE_OP T gt(T a, T b) noexcept { return _mm256_cmp_pd(a, b, _CMP_GT_OQ); }
  static QUADFORM_LANE_OP T ge(T a, T b) noexcept { return _mm256_cmp_pd(a, b, _CMP_GE_OQ); }
  static QUADFORM_LANE_OP T eq(T a, T b) noexcept { return _mm256_cmp_pd(a, b, _CMP_EQ_OQ); }
  static QUADFORM_LANE_OP T ne(T a, T b) noexcept { return _mm256_cmp_pd(a, b, _CMP_NEQ_UQ); }
  static QUADFORM_LANE_OP T and_(T a, T b) noexcept { return _mm256_and_pd(a, b); }
  static QUADFORM_LANE_OP T or_(T a, T b) noexcept { return _mm256_or_pd(a, b); }
  static QUADFORM_LANE_OP T xor_(T a, T b) noexcept { return _mm256_xor_pd(a, b); }
  static QUADFORM_LANE_OP T andnot(T a, T b) noexcept { return _mm256_andnot_pd(a, b); }
  static QUADFORM_LANE_OP int movemask(T a) noexcept { return _mm256_movemask_pd(a); }
};
#endif

template <int N>
struct For {
#if defined(__AVX__)
  using type = std::conditional_t<N % 4 == 0, Avx, std::conditional_t<N % 2 == 0, Sse2, One>>;
#elif defined(__SSE2__)
  using type = std::conditional_t<N % 2 == 0, Sse2, One>;
#else
  using type = One;
#endif
};
}  // namespace pack

inline constexpr std::size_t lanes_alignment(int n) noexcept {
  return n * 8 >= 32 ? 32 : n % 2 == 0 ? 16 : 8;
}

/// N lanes' booleans, the result of comparing lanes (each lane's bits all ones or all zeros).
template <int N>
struct alignas(lanes_alignment(N)) LaneMask {
  using P = typename pack::For<N>::type;
  double m[N];

  LaneMask() noexcept = default;
  explicit LaneMask(bool x) noexcept {
    for (int i = 0; i < N; ++i) m[i] = pack::One::truth(x);
  }
  QUADFORM_LANE_OP bool operator[](int i) const noexcept { return (pack::double_as_bits(m[i]) >> 63) != 0; }

  template <typename Op>
  static QUADFORM_LANE_OP LaneMask map(const LaneMask& x, const LaneMask& y, Op op) noexcept {
    LaneMask r;
    for (int k = 0; k < N; k += P::kWidth) P::store(r.m + k, op(P::load(x.m + k), P::load(y.m + k)));
    return r;
  }
  friend QUADFORM_LANE_OP LaneMask operator&(const LaneMask& x, const LaneMask& y) noexcept {
    return map(x, y, P::and_);
  }
  friend QUADFORM_LANE_OP LaneMask operator|(const LaneMask& x, const LaneMask& y) noexcept {
    return map(x, y, P::or_);
  }
  friend QUADFORM_LANE_OP LaneMask operator!(const LaneMask& x) noexcept { return map(x, LaneMask(true), P::xor_); }
  QUADFORM_LANE_OP LaneMask& operator&=(const LaneMask& y) noexcept { return *this = *this & y; }
  QUADFORM_LANE_OP LaneMask& operator|=(const LaneMask& y) noexcept { return *this = *this | y; }
  /// The lanes' truth as bits (bit i: lane i).
  QUADFORM_LANE_OP int bits() const noexcept {
    int b = 0;
    for (int k = 0; k < N; k += P::kWidth) b |= P::movemask(P::load(m + k)) << k;
    return b;
  }
};

/// N doubles, one per vehicle, stepped together. Arithmetic and comparisons are lane by lane (packed
/// instructions, pack::For); a double mixes in as the same value in every lane.
template <int N>
struct alignas(lanes_alignment(N)) Lanes {
  static_assert(N >= 1 && N <= 16, "Lanes<N>: 1 <= N <= 16");
  using P = typename pack::For<N>::type;
  double v[N];

  Lanes() noexcept = default;  // like a double: left unset until written
  QUADFORM_LANE_OP Lanes(double x) noexcept {  // NOLINT(google-explicit-constructor): a scalar in every lane
    for (int i = 0; i < N; ++i) v[i] = x;
  }
  double operator[](int i) const noexcept { return v[i]; }
  double& operator[](int i) noexcept { return v[i]; }

  template <typename Op>
  static QUADFORM_LANE_OP Lanes map(const Lanes& x, Op op) noexcept {
    Lanes r;
    for (int k = 0; k < N; k += P::kWidth) P::store(r.v + k, op(P::load(x.v + k)));
    return r;
  }
  template <typename Op>
  static QUADFORM_LANE_OP Lanes map(const Lanes& x, const Lanes& y, Op op) noexcept {
    Lanes r;
    for (int k = 0; k < N; k += P::kWidth) P::store(r.v + k, op(P::load(x.v + k), P::load(y.v + k)));
    return r;
  }
  template <typename Op>
  static QUADFORM_LANE_OP LaneMask<N> compare(const Lanes& x, const Lanes& y, Op op) noexcept {
    LaneMask<N> r;
    for (int k = 0; k < N; k += P::kWidth) P::store(r.m + k, op(P::load(x.v + k), P::load(y.v + k)));
    return r;
  }

  friend QUADFORM_LANE_OP Lanes operator+(const Lanes& x, const Lanes& y) noexcept { return map(x, y, P::add); }
  friend QUADFORM_LANE_OP Lanes operator-(const Lanes& x, const Lanes& y) noexcept { return map(x, y, P::sub); }
  friend QUADFORM_LANE_OP Lanes operator*(const Lanes& x, const Lanes& y) noexcept { return map(x, y, P::mul); }
  friend QUADFORM_LANE_OP Lanes operator/(const Lanes& x, const Lanes& y) noexcept { return map(x, y, P::div); }
  QUADFORM_LANE_OP Lanes& operator+=(const Lanes& y) noexcept { return *this = *this + y; }
  QUADFORM_LANE_OP Lanes& operator-=(const Lanes& y) noexcept { return *this = *this - y; }
  QUADFORM_LANE_OP Lanes& operator*=(const Lanes& y) noexcept { return *this = *this * y; }
  QUADFORM_LANE_OP Lanes& operator/=(const Lanes& y) noexcept { return *this = *this / y; }
  friend QUADFORM_LANE_OP Lanes operator-(const Lanes& x) noexcept { return map(x, Lanes(-0.0), P::xor_); }
  friend QUADFORM_LANE_OP Lanes operator+(const Lanes& x) noexcept { return x; }

  friend QUADFORM_LANE_OP LaneMask<N> operator<(const Lanes& x, const Lanes& y) noexcept {
    return compare(x, y, P::lt);
  }
  friend QUADFORM_LANE_OP LaneMask<N> operator<=(const Lanes& x, const Lanes& y) noexcept {
    return compare(x, y, P::le);
  }
  friend QUADFORM_LANE_OP LaneMask<N> operator>(const Lanes& x, const Lanes& y) noexcept {
    return compare(x, y, P::gt);
  }
  friend QUADFORM_LANE_OP LaneMask<N> operator>=(const Lanes& x, const Lanes& y) noexcept {
    return compare(x, y, P::ge);
  }
  friend QUADFORM_LANE_OP LaneMask<N> operator==(const Lanes& x, const Lanes& y) noexcept {
    return compare(x, y, P::eq);
  }
  friend QUADFORM_LANE_OP LaneMask<N> operator!=(const Lanes& x, const Lanes& y) noexcept {
    return compare(x, y, P::ne);
  }
};

template <typename T>
struct IsLanes : std::false_type {};
template <int N>
struct IsLanes<Lanes<N>> : std::true_type {};
template <typename T>
inline constexpr bool kIsLanes = IsLanes<T>::value;

/// What comparing two values gives: bool for a scalar, a LaneMask for lanes.
template <typename T>
struct MaskOf {
  using type = bool;
};
template <int N>
struct MaskOf<Lanes<N>> {
  using type = LaneMask<N>;
};
template <typename T>
using Mask = typename MaskOf<T>::type;

template <typename T>
using if_scalar = std::enable_if_t<std::is_floating_point_v<T>, T>;

// ---- masks -------------------------------------------------------------------------------------------------

inline bool any(bool m) noexcept { return m; }
inline bool all(bool m) noexcept { return m; }
inline bool none(bool m) noexcept { return !m; }
template <int N>
QUADFORM_LANE_OP bool any(const LaneMask<N>& m) noexcept {
  return m.bits() != 0;
}
template <int N>
QUADFORM_LANE_OP bool all(const LaneMask<N>& m) noexcept {
  return m.bits() == (1 << N) - 1;
}
template <int N>
QUADFORM_LANE_OP bool none(const LaneMask<N>& m) noexcept {
  return !any(m);
}

/// `m ? a : b`, lane by lane.
template <typename T>
std::enable_if_t<std::is_arithmetic_v<T>, T> select(bool m, T a, T b) noexcept {
  return m ? a : b;
}
template <int N>
QUADFORM_LANE_OP Lanes<N> select(const LaneMask<N>& m, const Lanes<N>& a, const Lanes<N>& b) noexcept {
  using P = typename Lanes<N>::P;
  Lanes<N> r;
  for (int k = 0; k < N; k += P::kWidth) {
    const auto mk = P::load(m.m + k);
    P::store(r.v + k, P::or_(P::and_(mk, P::load(a.v + k)), P::andnot(mk, P::load(b.v + k))));
  }
  return r;
}
/// `if (m) x = value`, lane by lane.
template <typename T>
void assign_where(bool m, T& x, const T& value) noexcept {
  if (m) x = value;
}
template <int N>
QUADFORM_LANE_OP void assign_where(const LaneMask<N>& m, Lanes<N>& x, const Lanes<N>& value) noexcept {
  x = select(m, value, x);
}
template <typename Derived, typename Other>
void assign_where(const Mask<typename Derived::Scalar>& m, Eigen::MatrixBase<Derived>& x,
                  const Eigen::MatrixBase<Other>& value) noexcept {
  for (Eigen::Index i = 0; i < x.size(); ++i) assign_where(m, x.coeffRef(i), value.coeff(i));
}

/// Sixteen flags per vehicle (e.g. which states a gate rejected): a std::uint16_t, or one per lane.
template <typename T>
struct BitsOf {
  using type = std::uint16_t;
};
template <int N>
struct BitsOf<Lanes<N>> {
  using type = std::array<std::uint16_t, std::size_t(N)>;
};
template <typename T>
using Bits = typename BitsOf<T>::type;
/// Sets bit i where m.
inline void set_bit(std::uint16_t& bits, bool m, int i) noexcept {
  if (m) bits = static_cast<std::uint16_t>(bits | (1u << i));
}
template <int N>
QUADFORM_LANE_OP void set_bit(std::array<std::uint16_t, std::size_t(N)>& bits, const LaneMask<N>& m, int i) noexcept {
  for (int l = 0; l < N; ++l) {
    const std::size_t k = std::size_t(l);
    bits[k] = static_cast<std::uint16_t>(bits[k] | (unsigned(m[l]) << i));
  }
}

/// The branch `m ? if_true() : if_false()`: a scalar evaluates one side only; lanes whose mask is the same in
/// every lane evaluate that side only, mixed lanes both and select (each lane's value is the same either way).
template <typename F, typename G>
auto choose(bool m, const F& if_true, const G& if_false) noexcept {
  return m ? if_true() : if_false();
}
template <int N, typename F, typename G>
QUADFORM_LANE_OP auto choose(const LaneMask<N>& m, const F& if_true, const G& if_false) noexcept {
  using Result = decltype(select(m, if_true(), if_false()));
  if (all(m)) return Result(if_true());
  if (none(m)) return Result(if_false());
  return select(m, if_true(), if_false());
}

// ---- lane-by-lane math -------------------------------------------------------------------------------------

#define QUADFORM_LANES_UNARY(name, expr)                  \
  template <typename T>                                   \
  if_scalar<T> name(T x) noexcept {                       \
    return expr;                                          \
  }                                                       \
  template <int N>                                        \
  Lanes<N> name(const Lanes<N>& a) noexcept {             \
    Lanes<N> r;                                           \
    for (int i = 0; i < N; ++i) {                         \
      const double x = a.v[i];                            \
      r.v[i] = (expr);                                    \
    }                                                     \
    return r;                                             \
  }
// One lane at a time (libm): used a few times per step at most.
QUADFORM_LANES_UNARY(asin, std::asin(x))
QUADFORM_LANES_UNARY(exp2, std::exp2(x))
QUADFORM_LANES_UNARY(log2, std::log2(x))
#undef QUADFORM_LANES_UNARY

template <typename T>
if_scalar<T> abs(T x) noexcept {
  return std::abs(x);
}
template <int N>
QUADFORM_LANE_OP Lanes<N> abs(const Lanes<N>& x) noexcept {
  return Lanes<N>::map(Lanes<N>(-0.0), x, Lanes<N>::P::andnot);
}
template <typename T>
if_scalar<T> sqrt(T x) noexcept {
  return std::sqrt(x);
}
template <int N>
QUADFORM_LANE_OP Lanes<N> sqrt(const Lanes<N>& x) noexcept {
  return Lanes<N>::map(x, Lanes<N>::P::sqrt);
}
/// std::min / std::max, lane by lane (`b < a ? b : a` and `a < b ? b : a`: a NaN in b gives a).
template <typename T>
if_scalar<T> min(T a, T b) noexcept {
  return std::min(a, b);
}
template <typename T>
if_scalar<T> max(T a, T b) noexcept {
  return std::max(a, b);
}
template <int N>
QUADFORM_LANE_OP Lanes<N> min(const Lanes<N>& a, const Lanes<N>& b) noexcept {
  return Lanes<N>::map(b, a, Lanes<N>::P::min);  // MINPD(b, a) = b < a ? b : a
}
template <int N>
QUADFORM_LANE_OP Lanes<N> max(const Lanes<N>& a, const Lanes<N>& b) noexcept {
  return Lanes<N>::map(b, a, Lanes<N>::P::max);  // MAXPD(b, a) = b > a ? b : a
}
/// std::clamp, lane by lane (`x < lo ? lo : hi < x ? hi : x`: a NaN stays NaN).
template <typename T>
if_scalar<T> clamp(T x, T lo, T hi) noexcept {
  return std::clamp(x, lo, hi);
}
template <int N>
QUADFORM_LANE_OP Lanes<N> clamp(const Lanes<N>& x, const Lanes<N>& lo, const Lanes<N>& hi) noexcept {
  return select(x < lo, lo, select(hi < x, hi, x));
}
template <typename T>
if_scalar<T> copysign(T magnitude, T sign_of) noexcept {
  return std::copysign(magnitude, sign_of);
}
template <int N>
QUADFORM_LANE_OP Lanes<N> copysign(const Lanes<N>& magnitude, const Lanes<N>& sign_of) noexcept {
  using P = typename Lanes<N>::P;
  const Lanes<N> sign_bit(-0.0);
  return Lanes<N>::map(Lanes<N>::map(sign_bit, magnitude, P::andnot), Lanes<N>::map(sign_bit, sign_of, P::and_),
                       P::or_);
}
/// Han's sign, 0 at 0 (quadform::sign), lane by lane.
template <typename T>
if_scalar<T> sign(T x) noexcept {
  return quadform::sign(x);
}
template <int N>
QUADFORM_LANE_OP Lanes<N> sign(const Lanes<N>& x) noexcept {
  const Lanes<N> zero(0.0), one(1.0);
  return select(zero < x, one, zero) - select(x < zero, one, zero);
}
/// Neither NaN nor infinite.
template <typename T>
std::enable_if_t<std::is_floating_point_v<T>, bool> isfinite(T x) noexcept {
  return std::isfinite(x);
}
template <int N>
QUADFORM_LANE_OP LaneMask<N> isfinite(const Lanes<N>& x) noexcept {
  return abs(x) <= Lanes<N>(std::numeric_limits<double>::max());
}
/// Every coefficient of a vector finite, lane by lane (detail::all_finite for a scalar vector).
template <typename Derived>
Mask<typename Derived::Scalar> all_finite(const Eigen::MatrixBase<Derived>& x) noexcept {
  if constexpr (kIsLanes<typename Derived::Scalar>) {
    Mask<typename Derived::Scalar> ok(true);
    for (Eigen::Index i = 0; i < x.size(); ++i) ok &= simd::isfinite(x.coeff(i));
    return ok;
  } else {
    return quadform::detail::all_finite(x);
  }
}
/// Angle wrapped to (-pi, pi] (quadform::wrap_angle), lane by lane.
template <typename T>
if_scalar<T> wrap_angle(T a) noexcept {
  return quadform::wrap_angle(a);
}
template <int N>
QUADFORM_LANE_OP Lanes<N> wrap_angle(const Lanes<N>& a) noexcept {
  constexpr double pi = 3.14159265358979323846;
  if (all((a > Lanes<N>(-pi)) & (a <= Lanes<N>(pi)))) return a;  // the common case, exact
  Lanes<N> r;
  for (int i = 0; i < N; ++i) r.v[i] = quadform::wrap_angle(a.v[i]);
  return r;
}

/// sin and cos together. A scalar: std::sin and std::cos. Lanes: a quadrant reduction by pi/2 in three parts
/// (Cody and Waite) and the Taylor polynomials of sin (to z^15) and cos (to z^16) on |z| <= pi/4, whose
/// truncation error is below 5e-17: within 2 ulp of std::sin and std::cos, except within about 1e-15 of a
/// multiple of pi/2, where the result itself is below 1e-15 and the reduction's error (below 1e-29 absolute)
/// can be tens of its ulp (tests pin both). A lane beyond |x| > 1e5 (or not finite) takes std::sin and std::cos;
/// each lane's result depends on that lane alone.
template <typename T>
void sincos(T x, if_scalar<T>* s, T* c) noexcept {
  *s = std::sin(x);
  *c = std::cos(x);
}
template <int N>
QUADFORM_LANE_OP void sincos(const Lanes<N>& x, Lanes<N>* s, Lanes<N>* c) noexcept {
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double kPio2Hi = 1.570796325802803;       // pi/2 to 30 bits: j * kPio2Hi exact for |j| < 2^23
  constexpr double kPio2Mid = 9.920935791635221e-10;  // the next 30 bits
  constexpr double kPio2Lo = 5.170182981794105e-19;   // the rest
  using L = Lanes<N>;
  // A far lane (also a NaN or an infinity) is reduced from 0 here and takes libm's values at the end: what a
  // lane gets never depends on the other lanes of its pack.
  const LaneMask<N> far = !(abs(x) <= L(1e5));
  const bool any_far = any(far);
  const L xr = any_far ? select(far, L(0.0), x) : x;
  const L shift(6755399441055744.0);  // 1.5 * 2^52: (y + shift) - shift is y rounded to an integer, |y| < 2^51
  const L j = (xr * L(kTwoOverPi) + shift) - shift;
  const L z = ((xr - j * L(kPio2Hi)) - j * L(kPio2Mid)) - j * L(kPio2Lo);
  const L z2 = z * z;
  // sin z = z (1 - z^2/3! + z^4/5! - ... - z^14/15!), cos z = 1 - z^2/2! + ... + z^16/16!, by Horner.
  L ps(-1.0 / 1307674368000.0);
  ps = ps * z2 + L(1.0 / 6227020800.0);
  ps = ps * z2 - L(1.0 / 39916800.0);
  ps = ps * z2 + L(1.0 / 362880.0);
  ps = ps * z2 - L(1.0 / 5040.0);
  ps = ps * z2 + L(1.0 / 120.0);
  ps = ps * z2 - L(1.0 / 6.0);
  const L sz = z + z * (z2 * ps);
  L pc(1.0 / 20922789888000.0);
  pc = pc * z2 - L(1.0 / 87178291200.0);
  pc = pc * z2 + L(1.0 / 479001600.0);
  pc = pc * z2 - L(1.0 / 3628800.0);
  pc = pc * z2 + L(1.0 / 40320.0);
  pc = pc * z2 - L(1.0 / 720.0);
  pc = pc * z2 + L(1.0 / 24.0);
  const L cz = (L(1.0) - L(0.5) * z2) + z2 * (z2 * pc);
  // The quadrant j mod 4 as q = j - 4 round(j / 4), in {-2, -1, 0, 1, 2} (exact for these integers): q = +-1
  // swaps sin and cos; sin is negated in quadrants 2 and 3 (q = +-2, -1), cos in 1 and 2 (q = 1, +-2).
  const L q = j - L(4.0) * ((j * L(0.25) + shift) - shift);
  const LaneMask<N> swap = abs(q) == L(1.0);
  const L sv = select(swap, cz, sz), cv = select(swap, sz, cz);
  *s = select((q < L(-0.5)) | (q > L(1.5)), L(-sv), sv);
  *c = select((q > L(0.5)) | (q < L(-1.5)), L(-cv), cv);
  *s = select(x == L(0.0), x, *s);  // sin(-0) = -0 (the polynomial's -0 + 0 would give +0)
  if (any_far) {
    for (int i = 0; i < N; ++i) {
      if (far[i]) {
        s->v[i] = std::sin(x.v[i]);
        c->v[i] = std::cos(x.v[i]);
      }
    }
  }
}
template <typename T>
if_scalar<T> sin(T x) noexcept {
  return std::sin(x);
}
template <typename T>
if_scalar<T> cos(T x) noexcept {
  return std::cos(x);
}
template <int N>
QUADFORM_LANE_OP Lanes<N> sin(const Lanes<N>& x) noexcept {
  Lanes<N> s, c;
  simd::sincos(x, &s, &c);
  return s;
}
template <int N>
QUADFORM_LANE_OP Lanes<N> cos(const Lanes<N>& x) noexcept {
  Lanes<N> s, c;
  simd::sincos(x, &s, &c);
  return c;
}

}  // namespace simd

using simd::LaneMask;
using simd::Lanes;

}  // namespace quadform

// Lanes as an Eigen scalar: State12<Lanes<N>> is a vehicle state for N vehicles, and a matrix of doubles (the
// mixer's) multiplies a vector of lanes.
namespace Eigen {
template <int N>
struct NumTraits<quadform::simd::Lanes<N>> : GenericNumTraits<double> {
  using Real = quadform::simd::Lanes<N>;
  using NonInteger = quadform::simd::Lanes<N>;
  using Nested = quadform::simd::Lanes<N>;
  using Literal = double;
  enum { IsComplex = 0, IsInteger = 0, IsSigned = 1, RequireInitialization = 0, ReadCost = N, AddCost = N,
         MulCost = N };
};
template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<quadform::simd::Lanes<N>, double, BinaryOp> {
  using ReturnType = quadform::simd::Lanes<N>;
};
template <int N, typename BinaryOp>
struct ScalarBinaryOpTraits<double, quadform::simd::Lanes<N>, BinaryOp> {
  using ReturnType = quadform::simd::Lanes<N>;
};
}  // namespace Eigen
