#pragma once
// Storage recycling for the ABT solver: objects are never destroyed while the solver lives.
// A released slot keeps its object (and any heap capacity it owns), so a State holding a
// std::vector is overwritten in place on its next use instead of being reallocated.
//
// Storage is segmented (2 MiB segments, transparent huge pages advised on Linux): growing a
// pool adds segments and never moves or copies existing objects, so references stay valid and
// only the new memory is touched. (First-touch page faults are the dominant cost of a growing
// tree; see the benchmark notes in abt_solver.h.)

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace merge::abt::internal {

inline constexpr std::int32_t kNone = -1;

/// Raw memory for one segment: 2 MiB aligned (huge pages advised) when it is that large.
inline void* AllocateSegment(std::size_t bytes) {
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  const std::size_t alignment = bytes >= kHuge ? kHuge : alignof(std::max_align_t);
  void* memory = ::operator new(bytes, std::align_val_t{alignment});
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (bytes >= kHuge) madvise(memory, bytes, MADV_HUGEPAGE);
#endif
  return memory;
}

inline void FreeSegment(void* memory, std::size_t bytes) {
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  const std::size_t alignment = bytes >= kHuge ? kHuge : alignof(std::max_align_t);
  ::operator delete(memory, std::align_val_t{alignment});
}

/// An array of T in fixed-size segments of a power-of-two number of items. Items are copies of
/// a prototype until overwritten. Indices are stable; growth never moves items.
template <class T>
class SegmentedArray {
 public:
  static constexpr std::size_t kSegmentBytes = std::size_t{2} << 20;
  /// Items per segment: the largest power of two whose items fit in kSegmentBytes (>= 1).
  static constexpr std::size_t kPerSegment =
      std::bit_floor(std::max<std::size_t>(1, kSegmentBytes / sizeof(T)));
  static constexpr int kShift = std::countr_zero(kPerSegment);
  static constexpr std::size_t kMask = kPerSegment - 1;

  SegmentedArray() = default;
  SegmentedArray(const SegmentedArray&) = delete;
  SegmentedArray& operator=(const SegmentedArray&) = delete;
  ~SegmentedArray() {
    for (std::size_t s = 0; s < segments_.size(); ++s) {
      T* items = segments_[s];
      const std::size_t count = std::min(kPerSegment, size_ - s * kPerSegment);
      for (std::size_t i = 0; i < count; ++i) items[i].~T();
      FreeSegment(items, kPerSegment * sizeof(T));
    }
  }

  std::size_t size() const { return size_; }

  /// Appends copies of prototype until size() >= count.
  void GrowTo(std::size_t count, const T& prototype) {
    while (size_ < count) {
      const std::size_t offset = size_ & kMask;
      if (offset == 0) AddSegment();
      T* items = segments_.back();
      const std::size_t end = std::min(kPerSegment, offset + (count - size_));
      for (std::size_t i = offset; i < end; ++i) new (items + i) T(prototype);
      size_ += end - offset;
    }
  }

  T& operator[](std::size_t i) { return segments_[i >> kShift][i & kMask]; }
  const T& operator[](std::size_t i) const { return segments_[i >> kShift][i & kMask]; }

 private:
  void AddSegment() {
    segments_.push_back(static_cast<T*>(AllocateSegment(kPerSegment * sizeof(T))));
  }

  std::vector<T*> segments_;
  std::size_t size_ = 0;
};

/// Slots of T addressed by int32 ids, with a free list. Allocate() hands out the most recently
/// released slot first (it is likely still in cache).
template <class T>
class SlotPool {
 public:
  /// Ensures at least `count` slots exist (new ones are copies of prototype).
  void Reserve(std::size_t count, const T& prototype) {
    if (items_.size() < count) Grow(count - items_.size(), prototype);
  }

  /// Ensures at least `count` slots can be allocated without growing.
  void EnsureFree(std::size_t count, const T& prototype) {
    // Exactly what is missing (rounded up to 1024): doubling here grew a pool by a whole large
    // tree's states inside a timed belief update.
    if (free_.size() < count) {
      Grow((count - free_.size() + 1023) / 1024 * 1024, prototype);
    }
  }

  std::int32_t Allocate(const T& prototype) {
    // Grow by half the pool, but at most one segment at a time: constructing (and faulting in)
    // tens of megabytes in one step stalled a long search by a tenth of its budget, between two
    // of its clock reads.
    if (free_.empty()) {
      Grow(std::max<std::size_t>(
               std::min({items_.size() / 2, SegmentedArray<T>::kPerSegment, max_growth_}), 1024),
           prototype);
    }
    const std::int32_t id = free_.back();
    free_.pop_back();
    ++live_;
    return id;
  }

  /// Caps the slots added by one growth step of Allocate (e.g. to the segment of a parallel
  /// array of larger objects that grows with this pool).
  void SetMaxGrowth(std::size_t slots) { max_growth_ = slots; }

  void Release(std::int32_t id) {
    free_.push_back(id);  // never reallocates: capacity covers every slot
    --live_;
  }

  /// Releases every slot (objects are kept for reuse).
  void ReleaseAll() {
    free_.clear();
    for (std::size_t i = items_.size(); i-- > 0;) free_.push_back(static_cast<std::int32_t>(i));
    live_ = 0;
  }

  T& operator[](std::int32_t id) { return items_[static_cast<std::size_t>(id)]; }
  const T& operator[](std::int32_t id) const { return items_[static_cast<std::size_t>(id)]; }
  const SegmentedArray<T>& items() const { return items_; }
  std::size_t size() const { return items_.size(); }
  int live() const { return live_; }

 private:
  void Grow(std::size_t extra, const T& prototype) {
    const std::size_t old_size = items_.size();
    items_.GrowTo(old_size + extra, prototype);
    free_.reserve(items_.size());
    // Fresh slots go below the already free ones, lowest id on top: used in ascending order.
    std::vector<std::int32_t> fresh;
    fresh.reserve(extra);
    for (std::size_t i = items_.size(); i-- > old_size;) {
      fresh.push_back(static_cast<std::int32_t>(i));
    }
    free_.insert(free_.begin(), fresh.begin(), fresh.end());
  }

  SegmentedArray<T> items_;
  std::vector<std::int32_t> free_;
  int live_ = 0;
  std::size_t max_growth_ = SegmentedArray<T>::kPerSegment;
};

/// Fixed-width blocks of a trivially copyable T: block b holds `width` contiguous items (a
/// segment holds a power-of-two number of blocks). Used for the action nodes of a belief node
/// and for the particle chunks.
template <class T>
class BlockPool {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>);

 public:
  explicit BlockPool(int width = 1) { SetWidth(width); }
  BlockPool(const BlockPool&) = delete;
  BlockPool& operator=(const BlockPool&) = delete;
  ~BlockPool() {
    for (T* segment : segments_) FreeSegment(segment, SegmentBytes());
  }
  /// Only before the first allocation.
  void SetWidth(int width) {
    width_ = static_cast<std::size_t>(width);
    const std::size_t per = std::max<std::size_t>(
        1, SegmentedArray<T>::kSegmentBytes / (sizeof(T) * width_));
    shift_ = std::countr_zero(std::bit_floor(per));
    mask_ = (std::size_t{1} << shift_) - 1;
  }
  int width() const { return static_cast<int>(width_); }

  /// Returns a block id; its items hold stale values.
  std::int32_t Allocate() {
    // At most one segment per step (see SlotPool::Allocate).
    if (free_.empty()) Grow(std::max<std::size_t>(std::min(num_blocks_ / 2, mask_ + 1), 256));
    const std::int32_t id = free_.back();
    free_.pop_back();
    ++live_;
    return id;
  }
  void Release(std::int32_t id) {
    free_.push_back(id);
    --live_;
  }
  void ReleaseAll() {
    free_.clear();
    for (std::size_t i = num_blocks_; i-- > 0;) free_.push_back(static_cast<std::int32_t>(i));
    live_ = 0;
  }
  void Reserve(std::size_t blocks) {
    if (num_blocks_ < blocks) Grow(blocks - num_blocks_);
  }

  T* block(std::int32_t id) {
    const auto b = static_cast<std::size_t>(id);
    return segments_[b >> shift_] + (b & mask_) * width_;
  }
  const T* block(std::int32_t id) const {
    const auto b = static_cast<std::size_t>(id);
    return segments_[b >> shift_] + (b & mask_) * width_;
  }
  std::size_t num_blocks() const { return num_blocks_; }
  int live() const { return live_; }

 private:
  void Grow(std::size_t extra) {
    const std::size_t old = num_blocks_;
    const std::size_t per = mask_ + 1;
    while (segments_.size() * per < old + extra) {
      T* segment = static_cast<T*>(AllocateSegment(SegmentBytes()));
      const std::size_t count = per * width_;
      for (std::size_t i = 0; i < count; ++i) new (segment + i) T();
      segments_.push_back(segment);
    }
    num_blocks_ = segments_.size() * per;
    free_.reserve(num_blocks_);
    std::vector<std::int32_t> fresh;
    fresh.reserve(num_blocks_ - old);
    for (std::size_t i = num_blocks_; i-- > old;) fresh.push_back(static_cast<std::int32_t>(i));
    free_.insert(free_.begin(), fresh.begin(), fresh.end());
  }

  std::size_t SegmentBytes() const { return (mask_ + 1) * width_ * sizeof(T); }

  std::size_t width_ = 1;
  int shift_ = 0;
  std::size_t mask_ = 0;
  std::size_t num_blocks_ = 0;
  std::vector<T*> segments_;
  std::vector<std::int32_t> free_;
  int live_ = 0;
};

}  // namespace merge::abt::internal
