// Reading glTF accessors (glTF 2.0 section 3.6): component types, normalization, byteStride,
// bufferView-less accessors and sparse substitution, with every offset bounds-checked.
#include <cstring>

#include "core/scene/gltf_internal.h"

namespace nrlab::gltf {

namespace {

std::string component_type_name(int t) {
  switch (t) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
      return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT:
      return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_INT:
      return "INT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return "FLOAT";
    default:
      return format("component type {}", t);
  }
}

template <class T>
T load(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);  // glTF buffers are little-endian, as is every target of nrlab
  return v;
}

/// One component as a double (exact for every glTF component type). Normalized integers map to
/// [0, 1] (unsigned) or [-1, 1] (signed, with the most negative value clamped to -1).
double read_component(const unsigned char* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      double v = load<int8_t>(p);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      double v = load<uint8_t>(p);
      return normalized ? v / 255.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      double v = load<int16_t>(p);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      double v = load<uint16_t>(p);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_INT:
      return load<int32_t>(p);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return load<uint32_t>(p);
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return load<float>(p);
    default:
      return 0;  // rejected before reading
  }
}

/// Start of `n_bytes` bytes at `offset` in buffer view `view_index`, checked against the view
/// and its buffer; `what` names the reader for messages.
const unsigned char* view_bytes(Context& ctx, int view_index, size_t offset, size_t n_bytes,
                                const std::string& what) {
  const tinygltf::Model& m = ctx.model;
  ctx.check_index(view_index, m.bufferViews.size(), what + ": bufferView");
  const tinygltf::BufferView& view = m.bufferViews[static_cast<size_t>(view_index)];
  ctx.check_index(view.buffer, m.buffers.size(), format("bufferView {}: buffer", view_index));
  const tinygltf::Buffer& buffer = m.buffers[static_cast<size_t>(view.buffer)];
  if (view.byteOffset + view.byteLength > buffer.data.size())
    ctx.fail(format("bufferView {} (bytes {} to {}) is out of range of buffer {} ({} bytes)",
                    view_index, view.byteOffset, view.byteOffset + view.byteLength, view.buffer,
                    buffer.data.size()));
  if (offset + n_bytes > view.byteLength)
    ctx.fail(format(
        "{}: accessor is out of range: it needs bytes {} to {} of bufferView {}, which has {}",
        what, offset, offset + n_bytes, view_index, view.byteLength));
  return buffer.data.data() + view.byteOffset + offset;
}

/// The accessor's elements as doubles, `n` components each, sparse substitution applied.
std::vector<double> read_accessor(Context& ctx, int index, int n, const std::string& what) {
  const tinygltf::Model& m = ctx.model;
  ctx.check_index(index, m.accessors.size(), what + ": accessor");
  const tinygltf::Accessor& acc = m.accessors[static_cast<size_t>(index)];
  const std::string name = format("{} (accessor {})", what, index);

  // Type and component type.
  const int comp_size = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(acc.componentType));
  if (comp_size <= 0 || acc.componentType == TINYGLTF_COMPONENT_TYPE_DOUBLE)
    ctx.fail(format("{}: invalid componentType {}", name, acc.componentType));
  const int n_comp = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type));
  if (n_comp != n || acc.type == TINYGLTF_TYPE_MAT2)
    ctx.fail(format("{}: expected an accessor with {} components per element, got type {}", name, n,
                    acc.type));
  if (acc.normalized && (acc.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
                         acc.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT ||
                         acc.componentType == TINYGLTF_COMPONENT_TYPE_INT))
    ctx.fail(format("{}: 'normalized' is not allowed with {} components", name,
                    component_type_name(acc.componentType)));
  if (acc.count == 0) ctx.fail(format("{}: count is 0", name));
  const size_t elem_size = static_cast<size_t>(comp_size) * static_cast<size_t>(n);
  // Bound the count before allocating: at most 2^31 elements, and a dense accessor cannot
  // hold more elements than its bufferView has bytes (checked exactly below).
  if (acc.count > (size_t(1) << 31) ||
      (acc.bufferView >= 0 && static_cast<size_t>(acc.bufferView) < m.bufferViews.size() &&
       acc.count > m.bufferViews[static_cast<size_t>(acc.bufferView)].byteLength))
    ctx.fail(format("{}: accessor is out of range: count {} does not fit its bufferView", name,
                    acc.count));
  std::vector<double> out(acc.count * static_cast<size_t>(n), 0.0);

  // Dense part; an accessor without a bufferView is all zeros (then usually sparse).
  if (acc.bufferView >= 0) {
    ctx.check_index(acc.bufferView, m.bufferViews.size(), name + ": bufferView");
    const tinygltf::BufferView& view = m.bufferViews[static_cast<size_t>(acc.bufferView)];
    size_t stride = view.byteStride == 0 ? elem_size : view.byteStride;
    if (stride < elem_size || stride > 252)
      ctx.fail(format("{}: byteStride {} of bufferView {} is not in [element size {}, 252]", name,
                      view.byteStride, acc.bufferView, elem_size));
    const unsigned char* base =
        view_bytes(ctx, acc.bufferView, acc.byteOffset, (acc.count - 1) * stride + elem_size, name);
    for (size_t i = 0; i < acc.count; ++i)
      for (int c = 0; c < n; ++c)
        out[i * static_cast<size_t>(n) + static_cast<size_t>(c)] =
            read_component(base + i * stride + static_cast<size_t>(c * comp_size),
                           acc.componentType, acc.normalized);
  }

  // Sparse substitution: `count` (index, value) pairs, indices strictly increasing.
  if (acc.sparse.isSparse) {
    const auto& sp = acc.sparse;
    if (sp.count <= 0 || static_cast<size_t>(sp.count) > acc.count)
      ctx.fail(format("{}: sparse count {} is not in [1, {}]", name, sp.count, acc.count));
    const size_t n_sparse = static_cast<size_t>(sp.count);
    const int idx_type = sp.indices.componentType;
    if (idx_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
        idx_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        idx_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      ctx.fail(format("{}: sparse indices must be unsigned integers, got {}", name,
                      component_type_name(idx_type)));
    if (sp.indices.byteOffset < 0 || sp.values.byteOffset < 0)
      ctx.fail(format("{}: negative sparse byteOffset", name));
    const size_t idx_size =
        static_cast<size_t>(tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(idx_type)));
    const unsigned char* idx_base =
        view_bytes(ctx, sp.indices.bufferView, static_cast<size_t>(sp.indices.byteOffset),
                   n_sparse * idx_size, name + " sparse indices");
    const unsigned char* val_base =
        view_bytes(ctx, sp.values.bufferView, static_cast<size_t>(sp.values.byteOffset),
                   n_sparse * elem_size, name + " sparse values");
    double previous = -1;
    for (size_t k = 0; k < n_sparse; ++k) {
      double target = read_component(idx_base + k * idx_size, idx_type, false);
      if (target >= static_cast<double>(acc.count) || target <= previous)
        ctx.fail(format("{}: sparse index {} is out of range or not increasing (count {})", name,
                        target, acc.count));
      previous = target;
      const size_t i = static_cast<size_t>(target);
      for (int c = 0; c < n; ++c)
        out[i * static_cast<size_t>(n) + static_cast<size_t>(c)] =
            read_component(val_base + k * elem_size + static_cast<size_t>(c * comp_size),
                           acc.componentType, acc.normalized);
    }
  }
  return out;
}

}  // namespace

std::vector<float> read_floats(Context& ctx, int index, int n_components, const std::string& what) {
  std::vector<double> v = read_accessor(ctx, index, n_components, what);
  return std::vector<float>(v.begin(), v.end());
}

std::vector<uint32_t> read_indices(Context& ctx, int index, const std::string& what) {
  ctx.check_index(index, ctx.model.accessors.size(), what + ": accessor");
  const tinygltf::Accessor& acc = ctx.model.accessors[static_cast<size_t>(index)];
  if (acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
      acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      acc.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
    ctx.fail(format(
        "{} (accessor {}): indices must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT, got {}",
        what, index, component_type_name(acc.componentType)));
  if (acc.normalized)
    ctx.fail(format("{} (accessor {}): indices must not be normalized", what, index));
  std::vector<double> v = read_accessor(ctx, index, 1, what);
  std::vector<uint32_t> out(v.size());
  for (size_t i = 0; i < v.size(); ++i)
    out[i] = static_cast<uint32_t>(v[i]);  // exact: integers < 2^32
  return out;
}

}  // namespace nrlab::gltf
