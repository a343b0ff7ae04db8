// All parameters of a network in ONE contiguous buffer, plus a gradient buffer of the same
// layout, so a network is copied, Polyak-averaged, sent or saved as one block.
//
// Two phases: layers declare their blocks into a ParamLayout (name, shape, layer kind), then
// a ParamBuffer<T> allocates values and grads once. Layers keep the block index and view it
// with value(i) / grad(i) (Eigen::Map, free to construct), so copying a buffer never leaves
// a layer pointing into the old one.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cemrrl/base/result.h"
#include "cemrrl/nn/types.h"

namespace cemrrl::nn {

// One named block: rows x cols column-major at [offset, offset + rows*cols).
struct ParamSpec {
  std::string name;  // e.g. "actor.l0.weight"
  std::string kind;  // layer kind, e.g. "Linear", "LayerNorm"
  int64_t offset = 0;
  int rows = 0;
  int cols = 0;
  int64_t size() const { return static_cast<int64_t>(rows) * cols; }
};

class ParamLayout {
 public:
  // Appends a block; names must be unique (CHECK). Returns the block index.
  int Add(std::string name, std::string kind, int rows, int cols);
  // Records a parameter-free layer (e.g. "LeakyReLU") in the fingerprint, in order.
  void AddTag(std::string tag);

  const std::vector<ParamSpec>& specs() const { return specs_; }
  const ParamSpec& spec(int index) const { return specs_.at(index); }
  int64_t size() const { return size_; }
  // Index of the block with this name, or -1.
  int Find(std::string_view name) const;
  // 64-bit FNV-1a hash of the ordered (kind, name, shape) entries and tags; independent of
  // the scalar type and of the parameter values.
  uint64_t Fingerprint() const;

 private:
  std::vector<ParamSpec> specs_;
  std::vector<std::string> signature_;  // one entry per Add / AddTag, in order
  int64_t size_ = 0;
};

// FailedPrecondition naming `what` and both hashes when expected != actual.
Status CheckFingerprint(uint64_t expected, uint64_t actual, std::string_view what);

template <typename T>
class ParamBuffer {
 public:
  ParamBuffer() = default;
  // Values and grads zero-initialised (layers' Init functions fill the values).
  explicit ParamBuffer(ParamLayout layout);

  const ParamLayout& layout() const { return layout_; }
  uint64_t fingerprint() const { return fingerprint_; }
  int64_t size() const { return layout_.size(); }

  // The flat blocks: what Adam, Polyak, checkpoints and weight messages work on.
  Vector<T>& values() { return values_; }
  const Vector<T>& values() const { return values_; }
  Vector<T>& grads() { return grads_; }
  const Vector<T>& grads() const { return grads_; }

  // Views of block `index` as its [rows, cols] matrix.
  MatrixMap<T> value(int index);
  ConstMatrixMap<T> value(int index) const;
  MatrixMap<T> grad(int index);
  ConstMatrixMap<T> grad(int index) const;

  void ZeroGrad() { grads_.setZero(); }
  // Copies values from `src` (same fingerprint, CHECK); grads untouched.
  void CopyValuesFrom(const ParamBuffer& src);
  // Loads a flat value block received/saved elsewhere: checks the fingerprint and the size.
  Status LoadValues(std::span<const T> flat, uint64_t fingerprint);

 private:
  ParamLayout layout_;
  uint64_t fingerprint_ = 0;
  Vector<T> values_;
  Vector<T> grads_;
};

// target <- tau * online + (1 - tau) * target on the flat values (same fingerprint, CHECK).
template <typename T>
void PolyakUpdate(const ParamBuffer<T>& online, double tau, ParamBuffer<T>* target);

extern template class ParamBuffer<float>;
extern template class ParamBuffer<double>;

}  // namespace cemrrl::nn
