// The arrays of a batch that keeps them (simulate_*_batch with keep_arrays=True): each worker thread records
// into one buffer that it reuses, then copies the rows of the finished run into slabs, large blocks asked to
// be backed by huge pages, which the run's NumPy arrays view.
//
// Why: a record allocated per run is fresh memory, and every 4 kB page of it faults the first time it is
// written. On the project's VM a batch of 200 Simulation-1 runs (1.06 MB each) took 54,000 such faults, 27 %
// of a one-thread batch, and on two threads the faults and the allocator's mmap/munmap calls (which lock the
// address space) serialised the workers: two threads ran that batch no faster than one. A slab is one mapping
// of 2 MB pages where the system allows it (Linux transparent huge pages in "always" or "madvise" mode): a
// fault per 2 MB, a mapping per slab.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "quadform/sim/formation_sim.hpp"
#include "quadform/sim/tracking_sim.hpp"

namespace quadform {
namespace bindings {

namespace py = pybind11;

/// One block of memory for arrays: `size()` bytes from `data()`, 2 MB aligned, zero-filled, freed with the
/// last array that views it. Throws std::bad_alloc when the system has no room.
class Slab {
 public:
  static constexpr std::size_t kHugePage = std::size_t(2) << 20;

  explicit Slab(std::size_t bytes) : size_(round_up(std::max<std::size_t>(bytes, 1), kHugePage)) {
#if defined(__linux__)
    map_size_ = size_ + kHugePage;  // room to align the start to a huge page
    map_ = ::mmap(nullptr, map_size_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (map_ == MAP_FAILED) throw std::bad_alloc();
    data_ = reinterpret_cast<std::byte*>(round_up(reinterpret_cast<std::uintptr_t>(map_), kHugePage));
#if defined(MADV_HUGEPAGE)
    ::madvise(data_, size_, MADV_HUGEPAGE);  // advice: without huge pages the slab works with 4 kB ones
#endif
#else
    data_ = static_cast<std::byte*>(::operator new(size_, std::align_val_t(kHugePage)));
    std::memset(data_, 0, size_);
#endif
  }
  Slab(const Slab&) = delete;
  Slab& operator=(const Slab&) = delete;
  ~Slab() {
#if defined(__linux__)
    ::munmap(map_, map_size_);
#else
    ::operator delete(data_, std::align_val_t(kHugePage));
#endif
  }

  std::byte* data() const noexcept { return data_; }
  std::size_t size() const noexcept { return size_; }

  template <typename T>
  static T round_up(T x, T to) noexcept {
    return (x + to - 1) / to * to;
  }

 private:
  std::size_t size_;
  std::byte* data_{nullptr};
#if defined(__linux__)
  void* map_{nullptr};
  std::size_t map_size_{0};
#endif
};

/// One thread's place in its slabs: `take(bytes)` hands out 64-byte aligned pieces of the current slab and
/// starts a new one (kSlabBytes, or the piece's size if larger) when it is full.
class SlabCursor {
 public:
  static constexpr std::size_t kSlabBytes = std::size_t(8) << 20;

  std::pair<std::byte*, std::shared_ptr<Slab>> take(std::size_t bytes) {
    bytes = Slab::round_up<std::size_t>(bytes, 64);
    if (!slab_ || used_ + bytes > slab_->size()) {
      slab_ = std::make_shared<Slab>(std::max(bytes, kSlabBytes));
      used_ = 0;
    }
    std::byte* p = slab_->data() + used_;
    used_ += bytes;
    return {p, slab_};
  }

 private:
  std::shared_ptr<Slab> slab_;
  std::size_t used_{0};
};

/// Every array of a record, by the name Python sees it under: `fn(name, array)`; each a column vector or a
/// row-major matrix, so that its first `rows` rows are contiguous. First those both records have.
template <typename Record, typename Fn>
void for_each_common_array(Record& rec, Fn& fn) {
  fn("t", rec.t);
  fn("state", rec.state);
  fn("measured", rec.measured);
  fn("reference", rec.reference);
  fn("control", rec.control);
  fn("rotor_speed", rec.rotor_speed);
}
template <typename Fn>
void for_each_array(TrackingRecord<double>& rec, Fn&& fn) {
  for_each_common_array(rec, fn);
  fn("disturbance_estimate_x", rec.disturbance_estimate_x);
}
template <typename Fn>
void for_each_array(FormationRecord<double>& rec, Fn&& fn) {
  for_each_common_array(rec, fn);
  fn("lam", rec.lambda);
  fn("lam_ref", rec.lambda_ref);
  fn("leader", rec.leader);
  fn("separation", rec.separation);
  fn("failsafe", rec.failsafe);
}

/// A run's arrays (moved into NumPy, no copy) added to its dict `out`.
template <typename Record>
void add_arrays(py::dict& out, Record&& rec) {
  for_each_array(rec, [&](const char* name, auto& array) { out[name] = std::move(array); });
}

/// One array copied into a slab: where it is, its NumPy type and shape, and the slab it keeps alive.
struct SlabArray {
  const char* name;
  std::string format;  // py::format_descriptor's
  py::ssize_t itemsize;
  std::vector<py::ssize_t> shape;
  std::byte* data;
  std::shared_ptr<Slab> slab;
};

/// The first `rec.rows` rows of every array of `rec`, copied into `slabs` (on the worker thread, no GIL).
template <typename Record>
std::vector<SlabArray> copy_into_slabs(Record& rec, SlabCursor& slabs) {
  std::vector<SlabArray> out;
  const auto rows = static_cast<py::ssize_t>(rec.rows);
  for_each_array(rec, [&](const char* name, const auto& array) {
    using Array = std::decay_t<decltype(array)>;
    using T = typename Array::Scalar;
    static_assert(Array::IsVectorAtCompileTime || Array::IsRowMajor, "the first rows must be contiguous");
    const py::ssize_t cols = Array::IsVectorAtCompileTime ? 1 : static_cast<py::ssize_t>(array.cols());
    const std::size_t bytes = std::size_t(rows) * std::size_t(cols) * sizeof(T);
    auto [data, slab] = slabs.take(bytes);
    if (bytes > 0) std::memcpy(data, array.data(), bytes);
    std::vector<py::ssize_t> shape{rows};
    if (!Array::IsVectorAtCompileTime) shape.push_back(cols);
    out.push_back({name, py::format_descriptor<T>::format(), py::ssize_t(sizeof(T)), std::move(shape), data,
                   std::move(slab)});
  });
  return out;
}

/// `arrays` as NumPy arrays in `out` (the GIL held): views of their slabs, each keeping its slab alive.
inline void add_arrays(py::dict& out, std::vector<SlabArray>&& arrays) {
  for (SlabArray& a : arrays) {
    auto keep = std::make_unique<std::shared_ptr<Slab>>(std::move(a.slab));
    py::capsule base(keep.get(), [](void* p) { delete static_cast<std::shared_ptr<Slab>*>(p); });
    keep.release();  // the capsule owns it now
    std::vector<py::ssize_t> strides{a.itemsize};
    if (a.shape.size() == 2) strides = {a.shape[1] * a.itemsize, a.itemsize};
    out[a.name] = py::array(py::dtype(a.format), a.shape, strides, a.data, base);
  }
}

}  // namespace bindings
}  // namespace quadform
