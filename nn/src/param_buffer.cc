#include "cemrrl/nn/param_buffer.h"

#include <cinttypes>
#include <cstdio>
#include <utility>

#include "cemrrl/base/check.h"
#include "cemrrl/base/hash.h"

namespace cemrrl::nn {
namespace {

uint64_t FnvMix(uint64_t h, std::string_view s) {
  h = Fnv1a64(s.data(), s.size(), h);
  // Separator so ("ab","c") and ("a","bc") hash differently.
  const unsigned char separator = 0xff;
  return Fnv1a64(&separator, 1, h);
}

std::string Hex(uint64_t v) {
  char buf[19];
  std::snprintf(buf, sizeof(buf), "0x%016" PRIx64, v);
  return buf;
}

}  // namespace

int ParamLayout::Add(std::string name, std::string kind, int rows, int cols) {
  CEMRRL_CHECK_MSG(rows > 0 && cols > 0, "param %s: shape %dx%d", name.c_str(), rows, cols);
  CEMRRL_CHECK_MSG(Find(name) < 0, "duplicate param name %s", name.c_str());
  signature_.push_back("param:" + kind + ":" + name + ":" + std::to_string(rows) + "x" +
                       std::to_string(cols));
  ParamSpec spec{std::move(name), std::move(kind), size_, rows, cols};
  size_ += spec.size();
  specs_.push_back(std::move(spec));
  return static_cast<int>(specs_.size()) - 1;
}

void ParamLayout::AddTag(std::string tag) { signature_.push_back("tag:" + std::move(tag)); }

int ParamLayout::Find(std::string_view name) const {
  for (size_t i = 0; i < specs_.size(); ++i) {
    if (specs_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

uint64_t ParamLayout::Fingerprint() const {
  uint64_t h = kFnv1aOffset;
  for (const std::string& entry : signature_) h = FnvMix(h, entry);
  return h;
}

Status CheckFingerprint(uint64_t expected, uint64_t actual, std::string_view what) {
  if (expected == actual) return OkStatus();
  return FailedPrecondition(std::string(what) + ": architecture fingerprint " + Hex(actual) +
                            " does not match the expected " + Hex(expected) +
                            " (different layer names, shapes or kinds)");
}

template <typename T>
ParamBuffer<T>::ParamBuffer(ParamLayout layout)
    : layout_(std::move(layout)),
      fingerprint_(layout_.Fingerprint()),
      values_(Vector<T>::Zero(layout_.size())),
      grads_(Vector<T>::Zero(layout_.size())) {}

template <typename T>
MatrixMap<T> ParamBuffer<T>::value(int index) {
  const ParamSpec& s = layout_.spec(index);
  return MatrixMap<T>(values_.data() + s.offset, s.rows, s.cols);
}

template <typename T>
ConstMatrixMap<T> ParamBuffer<T>::value(int index) const {
  const ParamSpec& s = layout_.spec(index);
  return ConstMatrixMap<T>(values_.data() + s.offset, s.rows, s.cols);
}

template <typename T>
MatrixMap<T> ParamBuffer<T>::grad(int index) {
  const ParamSpec& s = layout_.spec(index);
  return MatrixMap<T>(grads_.data() + s.offset, s.rows, s.cols);
}

template <typename T>
ConstMatrixMap<T> ParamBuffer<T>::grad(int index) const {
  const ParamSpec& s = layout_.spec(index);
  return ConstMatrixMap<T>(grads_.data() + s.offset, s.rows, s.cols);
}

template <typename T>
void ParamBuffer<T>::CopyValuesFrom(const ParamBuffer& src) {
  CEMRRL_CHECK(src.fingerprint_ == fingerprint_);
  values_ = src.values_;
}

template <typename T>
Status ParamBuffer<T>::LoadValues(std::span<const T> flat, uint64_t fingerprint) {
  CEMRRL_RETURN_IF_ERROR(CheckFingerprint(fingerprint_, fingerprint, "ParamBuffer::LoadValues"));
  if (static_cast<int64_t>(flat.size()) != size()) {
    return InvalidArgument("ParamBuffer::LoadValues: " + std::to_string(flat.size()) +
                           " values for a buffer of " + std::to_string(size()));
  }
  values_ = ConstVectorMap<T>(flat.data(), size());
  return OkStatus();
}

template <typename T>
void PolyakUpdate(const ParamBuffer<T>& online, double tau, ParamBuffer<T>* target) {
  CEMRRL_CHECK(online.fingerprint() == target->fingerprint());
  const T t = static_cast<T>(tau);
  // target <- tau * online + (1 - tau) * target
  target->values() = t * online.values() + (T(1) - t) * target->values();
}

template class ParamBuffer<float>;
template class ParamBuffer<double>;
template void PolyakUpdate<float>(const ParamBuffer<float>&, double, ParamBuffer<float>*);
template void PolyakUpdate<double>(const ParamBuffer<double>&, double, ParamBuffer<double>*);

}  // namespace cemrrl::nn
